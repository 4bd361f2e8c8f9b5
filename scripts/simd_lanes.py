"""SIMD across lanes, measured (issue 32's second lever; docs/speed.md): the lanes' own control step
(kernels/step.py ``control``: the paper's law on both axes, the rotor actuation with its feed-forwards) and
the plant's control period (kernels/standard.py ``advance``) of ``trms-rotor``'s lanes, compiled twice
from the same functions in two loop orders:

- lanes one after another, each through all its steps (the shipped kernel's order, ``batch_kernel._lanes``);
- lanes side by side: the loop over lanes inside the loop over steps, each lane's state in arrays of lanes
  (one row per state variable), so that LLVM's loop vectorizer can run four lanes in one AVX2 instruction.

Each order with the C library's sine and cosine (the serial code's, so the lanes equal serial runs bit for
bit) and with a polynomial sine and cosine of our own that vectorises (Cody-Waite reduction by pi/2, Cephes'
minimax polynomials: within 1 ulp of the C library's, not the same bits); then the plant alone (1 V held on
each motor) the same four ways. What the prototype leaves out of the shipped lane: the sensors and the delay
(``conditioned`` off), the prefilter of the references (held set-points), the rows and the bound check; the
plant's and the law's arithmetic are the package's own functions, whole.

Three things stand between numba and a vectorised lane loop, all found here. numba's Python error model
checks every division for zero (a branch to an exception: no loop with a division is vectorised): the
prototype compiles with ``error_model="numpy"`` (IEEE: x/0 is inf, as C has it). LLVM gives up on a loop
over many arrays, or over the rows of one array of run-time width, that needs more than 8 run-time overlap
checks: the prototype keeps a block of ``W`` lanes in one flat array, row k of lane i at k W + i, W a
compile-time constant, so that every pair of rows is a known distance apart and no check is needed. And
only the innermost loop is vectorised: the state goes back one statement a row, and the plant's substeps
(one here) are the constant 1. Both orders are compiled alike and read the same array.

    .venv/bin/python scripts/simd_lanes.py [--blocks 4] [--seconds 5] [--repeat 5]
"""

from __future__ import annotations

import argparse
import math
import statistics
import time
import types

import numpy as np
from numba import njit

from smpid_mujoco.engines import batch
from smpid_mujoco.engines.batch_kernel import MOTORS
from smpid_mujoco.kernels import standard, step
from smpid_mujoco.kernels.actuation import ROW as ACTUATION_ROW
from smpid_mujoco.kernels.conditions import SENSORS
from smpid_mujoco.kernels.identified import NAMES as identified_names
from smpid_mujoco.kernels.law import LAW, start
from smpid_mujoco.scenarios import load

W = 64  # lanes in a block: the rows' stride in the block's flat array, a constant of the compiled loops

PIO2 = (1.57079632673412561417e00, 6.07710050650619224932e-11, 2.02226624879595063154e-21)  # pi/2 in 3 parts
SIN = (1.58962301576546568060e-10, -2.50507477628578072866e-8, 2.75573136213857245213e-6,
       -1.98412698295895385996e-4, 8.33333333332211858878e-3, -1.66666666666666307295e-1)  # fmt: skip
COS = (-1.13585365213876817300e-11, 2.08757008419747316778e-9, -2.75573141792967388112e-7,
       2.48015872888517045348e-5, -1.38888888888730564116e-3, 4.16666666666665929218e-2)  # fmt: skip


@njit(inline="always", error_model="numpy")
def _sincos(x):
    """(sin x, cos x) without a branch or a table: x = j pi/2 + r, |r| <= pi/4, the quadrant j mod 4 chosen
    by selects on a float (an integer's would not vectorise)."""
    j = math.floor(x * 0.63661977236758134308 + 0.5)
    r = ((x - j * PIO2[0]) - j * PIO2[1]) - j * PIO2[2]
    z = r * r
    s = r + r * z * (((((SIN[0] * z + SIN[1]) * z + SIN[2]) * z + SIN[3]) * z + SIN[4]) * z + SIN[5])
    c = 1.0 - 0.5 * z + z * z * (((((COS[0] * z + COS[1]) * z + COS[2]) * z + COS[3]) * z + COS[4]) * z + COS[5])
    q = j - 4.0 * math.floor(j * 0.25)
    odd = q == 1.0 or q == 3.0
    sn, cs = (c, s) if odd else (s, c)
    if q >= 2.0:
        sn = -sn
    if q == 1.0 or q == 2.0:
        cs = -cs
    return sn, cs


@njit(inline="always", error_model="numpy")
def _sin(x):
    return _sincos(x)[0]


@njit(inline="always", error_model="numpy")
def _cos(x):
    return _sincos(x)[1]


POLY = types.ModuleType("math")  # the math module with the polynomial sine and cosine
POLY.__dict__.update({k: getattr(math, k) for k in dir(math) if not k.startswith("__")})
POLY.sin, POLY.cos = _sin, _cos


def compiled(f, trig, done: dict):
    """``f`` and the kernels it calls, compiled inlined with ``math`` read as ``trig``."""
    if f not in done:
        done[f] = None  # being compiled (kernels.jit's rule: a name it reads as an attribute is no callee)
        names = dict(f.__globals__)
        for name in f.__code__.co_names:
            v = names.get(name)
            if _kernel(v) and done.get(v, 0) is not None:
                names[name] = compiled(v, trig, done)
            elif isinstance(v, types.ModuleType) and v.__name__.startswith("smpid_mujoco.kernels."):
                copy = types.ModuleType(v.__name__)
                copy.__dict__.update({k: w for k, w in vars(v).items() if not k.startswith("__")})
                for k, w in vars(v).items():
                    if _kernel(w) and w.__module__ == v.__name__:
                        setattr(copy, k, compiled(w, trig, done))
                names[name] = copy
            elif v is math:
                names[name] = trig
        clone = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, f.__closure__)
        # the identified models' kernels not inlined: this lane's plant and actuation are the standard
        # model's, so LLVM drops their calls with the branch that holds them (inlined, they would only
        # lengthen the compilation, by minutes)
        identified = f.__module__.rsplit(".", 1)[1] in ("identified", *identified_names)
        done[f] = njit(inline="never" if identified else "always", error_model="numpy")(clone)
    return done[f]


def _kernel(v) -> bool:
    return isinstance(v, types.FunctionType) and v.__module__.startswith("smpid_mujoco.kernels")


def _tuple(start: int, n: int) -> str:
    return "(" + "".join(f"A[{start + k} * W + i], " for k in range(n)) + ")"


def _stores(start: int, name: str, n: int) -> str:
    """Its state back into the block: one statement each (a loop over k in the loop over lanes would keep the
    lanes' loop from being the innermost, the one LLVM vectorises)."""
    return "".join(f"            A[{start + k} * W + i] = {name}[{k}]\n" for k in range(n))


# a block's rows, W lanes each: the lane's state — the plant (7), the law on both axes (2 x 10), the
# actuation (4) —, then its constants — the plant's parameters, the law's rows, the actuation's row — and the
# two set-points
PLANT, LAW_X, ACT = 7, 10, 4
STATE = PLANT + 2 * LAW_X + ACT
PP, LL, RR = STATE, STATE + len(standard.PARAMS), STATE + len(standard.PARAMS) + 2 * len(LAW)
QQ = RR + len(ACTUATION_ROW)
ROWS = QQ + 2
BODY = f"""
            c = ({_tuple(LL, len(LAW))}, {_tuple(LL + len(LAW), len(LAW))})
            x_law = ({_tuple(PLANT, LAW_X)}, {_tuple(PLANT + LAW_X, LAW_X)})
            a_s = {_tuple(PLANT + 2 * LAW_X, ACT)}
            x = {_tuple(0, PLANT)}
            pp = {_tuple(PP, len(standard.PARAMS))}
            row = {_tuple(RR, len(ACTUATION_ROW))}
            ref_yaw, ref_pitch = (A[{QQ} * W + i], 0.0, 0.0), (A[{QQ + 1} * W + i], 0.0, 0.0)
            out = control(c, x_law, ref_yaw, ref_pitch, False, sensors, zero2, zero3, zero3, 0, K0, m0, e0, row,
                          a_s, dt, 0, line, 0, dist, step * dt, zero2, (x[2], x[0], x[3], x[1]), motors, zero2)
            ut, um = out[3], out[4]
            x_next = out[10]
            a_s = out[14]
            x, failed = advance(pp, True, friction, vs, um, ut, 0.0, 0.0, x, h, 1, low, high)
{_stores(0, "x", PLANT)}{_stores(PLANT, "x_next[0]", LAW_X)}{_stores(PLANT + LAW_X, "x_next[1]", LAW_X)}{
    _stores(PLANT + 2 * LAW_X, "a_s", ACT)
}"""
PLANT_ALONE = f"""
            x = {_tuple(0, PLANT)}
            pp = {_tuple(PP, len(standard.PARAMS))}
            x, failed = advance(pp, True, friction, vs, 1.0, 1.0, 0.0, 0.0, x, h, 1, low, high)
{_stores(0, "x", PLANT)}"""
BODIES = {"the control step and the plant": BODY, "the plant alone, 1 V on each motor": PLANT_ALONE}
HEAD = """
def {name}(A, n_steps, dt, h, substeps, friction, vs, low, high, sensors, motors, dist, line, K0):
    zero2, zero3 = (0.0, 0.0), (0.0, 0.0, 0.0)
    m0, e0 = (0.0, 0.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
"""
LOOPS = {
    "lanes one after another": "    for i in range(W):\n        for step in range(n_steps):\n",
    "lanes side by side": "    for step in range(n_steps):\n        for i in range(W):\n",
}


def kernels(trig, body: str) -> dict:
    """Both loop orders over ``body`` (the package's control step and plant, or its plant alone), with
    ``trig``'s sine and cosine."""
    done: dict = {}
    names = {"control": compiled(step.control, trig, done), "advance": compiled(standard.advance, trig, done)}
    out = {}
    for label, loop in LOOPS.items():
        namespace = {**names, "W": W}
        exec(HEAD.format(name="lanes") + loop + body, namespace)  # noqa: S102 - the loop's text, generated
        out[label] = njit(error_model="numpy")(namespace["lanes"])
    return out


def block(seconds: float, seed: int) -> tuple:
    """A block of W lanes of trms-rotor as the batch engine builds them (its tables caught on their way to
    the kernel), each lane's plant parameters drawn +-20 %: (the block's flat array, the run's constants)."""
    runs = [load("trms-rotor", [{"plant": {"kind": "analytic"}, "run": {"duration": seconds}}]) for _ in range(W)]
    caught = {}
    shipped = batch.lanes
    batch.lanes = lambda *a: caught.setdefault("a", a)
    try:
        batch.run_batch(runs)
    finally:
        batch.lanes = shipped
    a = caught["a"]  # batch_kernel._lanes's arguments
    (n_steps, dt, h, substeps, rotor, friction, vs, P, law, x0, refs), (act, act_state) = a[:11], a[17:19]
    conditioned, stops = a[23], a[-1]
    # one plant step a control step, written as the constant 1: advance's loop over a run-time count of substeps
    # would keep the lanes' loop from being the innermost
    assert rotor and not conditioned and substeps == 1, "trms-rotor: rotor actuation, no conditions, h = dt"
    P = P * np.random.default_rng(seed).uniform(0.8, 1.2, P.shape)  # each lane its own machine
    x_law = np.array([np.concatenate(start(tuple(law[0, i]), tuple(law[1, i]))) for i in range(W)])
    rows = np.hstack([x0, x_law, act_state, P, law[0], law[1], act, refs[0, :, :1], refs[1, :, :1]])
    assert rows.shape[1] == ROWS
    return rows.T.ravel(), (n_steps, dt, h, substeps, friction, vs, *stops[0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--blocks", type=int, default=2, help="blocks of W = 64 lanes")
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    blocks = [block(args.seconds, seed) for seed in range(args.blocks)]
    run = blocks[0][1]
    fixed = (np.zeros(len(SENSORS)), np.zeros(len(MOTORS)), np.zeros(9), np.zeros(0), np.zeros(1))  # unread
    lane_steps = run[0] * W * args.blocks
    print(f"trms-rotor, {args.blocks} blocks of {W} lanes of {args.seconds:g} s, medians of {args.repeat}:")
    print(
        "| what | loop order, sine and cosine | µs per lane-step | speed × one after another (C library) | "
        "packed AVX instructions | the lanes' final states against the shipped order's |"
    )
    print("|---|---|---|---|---|---|")
    for what, body in BODIES.items():
        ks = {f"{order}, {name}": f for name, trig in (("C library", math), ("polynomial", POLY))
              for order, f in kernels(trig, body).items()}  # fmt: skip
        for f in ks.values():  # compiled first
            f(blocks[0][0].copy(), 2, *run[1:], *fixed)
        times: dict = {k: [] for k in ks}
        finals: dict = {}
        for _ in range(args.repeat):
            for label, f in ks.items():
                arrays = [a.copy() for a, _ in blocks]
                t0 = time.perf_counter()
                for a in arrays:
                    f(a, *run, *fixed)
                times[label].append(time.perf_counter() - t0)
                finals[label] = np.concatenate([a[: STATE * W] for a in arrays])
        ref = finals["lanes one after another, C library"]
        base = statistics.median(times["lanes one after another, C library"])
        for label, f in ks.items():
            m = statistics.median(times[label])
            asm = f.inspect_asm(f.signatures[0])
            packed = sum(asm.count(op) for op in ("vmulpd", "vaddpd", "vsubpd", "vdivpd", "vsqrtpd"))
            diff = np.max(np.abs(finals[label] - ref) / np.maximum(np.abs(ref), 1e-300))
            same = "the same bits" if np.array_equal(finals[label], ref) else f"max relative difference {diff:.1e}"
            print(f"| {what} | {label} | {m / lane_steps * 1e6:.4f} | {base / m:.2f} | {packed} | {same} |")


if __name__ == "__main__":
    main()
