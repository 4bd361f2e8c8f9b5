"""An excitation for identification: what to apply to the machine so that a fit can see its parameters.

Per motor a pseudo-random binary sequence (PRBS: two levels, switching or not with probability 1/2 every
``hold`` seconds, so its spectrum is flat up to about 1/(2 hold)) or a Schroeder-phased multisine
(``kind="multisine"``: equal-amplitude harmonics of 1/duration over 0.05..1/(2 hold) Hz with Schroeder's
phases, low crest factor; M. R. Schroeder, IEEE Trans. Inf. Theory 16, 1970), the two motors from
independent streams of one seed. The main motor swings around a lifting level, the tail around the level
that keeps yaw from drifting on the model (found by bisection on the final yaw), and the amplitude is
the largest (of 1, 0.8, 0.6, ... of ``amplitude`` x u_max) that keeps the beam within ``pitch_range``
and ``yaw_range`` of its start on the chosen model — checked by running it (``simulate --inputs``).
The file is an inputs CSV: ``t, u_main, u_tail`` in volts.
"""

from __future__ import annotations

import math

import numpy as np

from ..config import override
from ..engines.loop import simulate
from ..errors import InputError
from ..inputs import InputSequence
from ..schema import Scenario

KINDS = ("prbs", "multisine")
SCALES = (1.0, 0.8, 0.6, 0.4, 0.3, 0.2, 0.1)  # the amplitudes tried, largest first
BISECTIONS = 12  # trial runs at most per amplitude to find the tail level that keeps yaw near its start
TRIALS = len(SCALES) * (BISECTIONS + 1)  # trial runs at most in all


def _waveform(kind: str, n: int, dt: float, hold: float, rng: np.random.Generator) -> np.ndarray:
    """A unit waveform in [-1, 1], n samples of dt."""
    if kind == "prbs":
        per = max(1, round(hold / dt))
        bits = rng.integers(0, 2, size=n // per + 1)
        levels = np.where(np.cumsum(bits) % 2 == 0, -1.0, 1.0)  # a switch where a bit is 1
        return np.repeat(levels, per)[:n]
    f0 = 1.0 / (n * dt)
    ks = np.arange(max(1, math.ceil(0.05 / f0)), max(2, math.floor(1.0 / (2.0 * hold) / f0)) + 1)
    ks = ks[ks < (n + 1) // 2]  # below Nyquist
    phases = -np.pi * ks * (ks - 1) / len(ks) + rng.uniform(0, 2 * np.pi)  # Schroeder's
    # sum_k sin(2 pi k i / n + phase_k) as one inverse real FFT (memory n, not n x harmonics):
    # irfft of X_k = (n / 2) exp(i (phase_k - pi / 2)) is sum_k cos(2 pi k i / n + phase_k - pi / 2)
    spectrum = np.zeros(n // 2 + 1, dtype=complex)
    spectrum[ks] = 0.5 * n * np.exp(1j * (phases - 0.5 * np.pi))
    wave = np.fft.irfft(spectrum, n)
    return wave / np.max(np.abs(wave))


def design(
    scenario: Scenario,
    duration: float,
    *,
    kind: str = "prbs",
    hold: float = 0.5,
    amplitude: float = 0.5,
    seed: int = 0,
    pitch_range: float = 1.0,
    yaw_range: float = 2.0,
    sample: float = 0.01,
    progress=None,
) -> InputSequence:
    """An excitation of ``duration`` seconds for the scenario's model and plant (module docstring);
    ``progress``: called with the seconds simulated after each trial run (a bar: at most TRIALS runs)."""
    if kind not in KINDS:
        raise InputError("--kind", f"must be one of {', '.join(KINDS)}; got {kind!r}")
    for option, v, lo, hi in (
        ("--duration", duration, 1.0, 3600.0),
        ("--hold", hold, 0.01, 60.0),
        ("--amplitude", amplitude, 0.01, 1.0),
        ("--pitch-range", pitch_range, 0.05, 3.0),
        ("--yaw-range", yaw_range, 0.05, 10.0),
    ):
        if not (isinstance(v, int | float) and lo <= v <= hi):
            raise InputError(option, f"must be within {lo:g}..{hi:g}; got {v!r}")
    if hold > duration / 4.0:
        raise InputError(
            "--hold",
            f"{hold:g} s in a {duration:g} s excitation leaves it fewer than 4 clock periods (a PRBS that hardly "
            f"switches, a multisine of one tone): at most duration / 4 = {duration / 4.0:g} s",
        )
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed < 2**63:
        raise InputError("--seed", f"must be a whole number in 0..{2**63 - 1}; got {seed!r}")
    if scenario.plant.actuation != "rotor":
        raise InputError("plant.actuation", "an excitation is in motor voltages: use rotor actuation")
    u_max = scenario.params.u_tail_max if hasattr(scenario.params, "u_tail_max") else scenario.params.u_max
    u_main_max = getattr(scenario.params, "u_main_max", u_max)
    n = round(duration / sample) + 1
    rng_main, rng_tail = (np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(k,))) for k in (0, 1))
    w_main = _waveform(kind, n, sample, hold, rng_main)
    w_tail = _waveform(kind, n, sample, hold, rng_tail)
    t = np.arange(n) * sample
    run = override(scenario, {"run": {"duration": duration, "max_abs_angle": 1e3, "max_abs_rate": 1e4}})

    def inputs(scale: float, tail_level: float) -> InputSequence:
        a = scale * amplitude
        main = np.clip(a * u_main_max * (1.0 + w_main), -u_main_max, u_main_max)  # 0 .. 2a: lift and drop
        tail = np.clip(tail_level + a * u_max * w_tail, -u_max, u_max)
        return InputSequence(tuple(t.tolist()), tuple(tail.tolist()), tuple(main.tolist()), source="excitation")

    def excursion(seq: InputSequence) -> tuple[float, float, float]:
        tr = simulate(run, inputs=seq)
        if progress is not None:
            progress(duration)
        yaw, pitch = tr["yaw"] - tr["yaw"][0], tr["pitch"] - tr["pitch"][0]
        return float(np.max(np.abs(yaw))), float(np.max(np.abs(pitch))), float(yaw[-1])

    for scale in SCALES:
        lo, hi = -u_max, u_max  # bisection on the tail level: the final yaw changes sign across it
        level = 0.0
        for _ in range(BISECTIONS):
            level = 0.5 * (lo + hi)
            _, _, final = excursion(inputs(scale, level))
            if abs(final) < 0.05 * yaw_range:
                break
            lo, hi = (lo, level) if final > 0.0 else (level, hi)
        seq = inputs(scale, level)
        yaw_max, pitch_max, _ = excursion(seq)
        if yaw_max <= yaw_range and pitch_max <= pitch_range:
            return seq
    raise InputError(
        "--duration",
        f"no {kind} excitation of {duration:g} s keeps the beam within yaw {yaw_range:g} rad and pitch "
        f"{pitch_range:g} rad on the {scenario.plant.model} model; shorten it or widen the ranges",
    )


def to_csv(seq: InputSequence) -> str:
    lines = ["t,u_main,u_tail"]
    lines += [f"{t:.6g},{m:.9g},{u:.9g}" for t, m, u in zip(seq.t, seq.u_main, seq.u_tail)]
    return "\n".join(lines) + "\n"
