"""The arithmetic of the project written once, as plain scalar functions (floats, tuples; no classes).

Serial paths call them as plain Python; the batch engine's lanes call the same functions compiled by
numba through :func:`jit` (the ``batch`` extra), so a fast path is never a second copy of a formula.

- law.py: the sliding-mode self-tuning PID's output and update (and so the PID baseline's), one axis;
- rotor.py: the standard model's rotor moment curves and their inverse;
- standard.py: the standard model's right-hand side (rotors, motors, cross-reaction, both axes);
- conditions.py: the real-machine conditions (encoder, rate estimators, delay line, disturbance moment);
- reference.py: the reference waveforms, held set-points and the C^2 prefilter;
- bounds.py: the run's bound check; step.py: the lanes' control step (sensors, law, actuation, delay,
  disturbances, update) between plant steps; identified.py, rotondo2013.py, tastemirov2017.py: the
  identified models; actuation.py, mujoco_inputs.py, episode.py: the actuation, MuJoCo's per-step
  inputs, the environment's action and reward.
"""

from __future__ import annotations

import hashlib
import os
import types
from pathlib import Path

_COMPILED: dict = {}


def _numba_cache_dir() -> None:
    """Keep numba's on-disk cache in a folder named by the kernels' own text (NUMBA_CACHE_DIR, set before
    numba is imported; a user's own setting wins). numba keys a cached function by its own file only, so a
    lane loop compiled with a kernel of another file inlined would outlive an edit of that kernel: named by
    the hash of every file whose code the compiled loops hold, a changed kernel is a new folder."""
    if "NUMBA_CACHE_DIR" in os.environ:
        return
    package = Path(__file__).resolve().parents[1]
    digest = hashlib.sha256()
    for path in [
        *sorted(package.glob("kernels/*.py")),
        package / "engines" / "batch_kernel.py",
        package / "envs" / "lanes.py",
    ]:
        try:
            digest.update(path.read_bytes())
        except OSError:
            return  # a package without its sources (a zip): numba's own place
    home = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    folder = home / "smpid-mujoco" / "numba" / digest.hexdigest()[:16]
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return  # not writable: numba's own place (next to the sources)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)


_numba_cache_dir()


def jit(f, inline: bool = False):
    """``f`` compiled by numba (``njit(cache=True)``: compiled once, cached on disk) where numba is
    installed, else ``f`` itself. The kernels ``f`` calls are compiled with it: ``f`` is compiled as a
    copy whose globals name their compiled forms (a kernel module it reads functions of, as
    ``rotondo2013.derivatives``, by a copy of the module holding them), so the modules keep their plain
    functions for the serial code. numba compiles without fast-math, so every operation rounds as CPython's
    does and the compiled function equals the plain one bit for bit (tests/test_kernels.py). ``inline``:
    numba inlines it into its callers' code (measured: the standard model's RK4 step inlined into the lane
    loop makes the lanes 15 % faster; elsewhere it only lengthens the compilation)."""
    try:
        from numba import njit
    except ImportError:
        return f
    if f not in _COMPILED:
        _COMPILED[f] = None  # being compiled: a global of the same name as an attribute it reads is not f's callee
        names = dict(f.__globals__)
        for name in f.__code__.co_names:
            callee = names.get(name)
            if _is_kernel(callee) and _COMPILED.get(callee, 0) is not None:
                names[name] = jit(callee)
            elif isinstance(callee, types.ModuleType) and callee.__name__.startswith(__name__ + "."):
                names[name] = _compiled_module(callee)
        clone = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, f.__closure__)
        clone.__module__, clone.__qualname__, clone.__doc__ = f.__module__, f.__qualname__, f.__doc__
        _COMPILED[f] = _recompiling(njit(cache=True, inline="always" if inline else "never")(clone))
    return _COMPILED[f]


def _recompiling(dispatcher):
    """``dispatcher`` with an on-disk cache entry that does not load (a file truncated by a full disk or a
    killed write: numba's unpickling raises, in every process, until the file goes) treated as no entry:
    its function's index is flushed, the function compiled again and its entry rewritten by numba."""
    cache = getattr(dispatcher, "_cache", None)  # numba's FunctionCache (NullCache where caching is off)
    load = getattr(cache, "load_overload", None)
    if load is None or not hasattr(cache, "flush"):
        return dispatcher

    def load_or_none(sig, target_context):
        try:
            return load(sig, target_context)
        except Exception:  # noqa: BLE001 - whatever a broken file raises (UnpicklingError, EOFError, ...)
            cache.flush()
            return None

    cache.load_overload = load_or_none
    return dispatcher


def _is_kernel(value) -> bool:
    return isinstance(value, types.FunctionType) and value.__module__.startswith(__name__ + ".")


def _compiled_module(module: types.ModuleType) -> types.ModuleType:
    """A copy of the kernel module ``module`` whose functions are their compiled forms."""
    key = ("module", module.__name__)
    if key not in _COMPILED:
        copy = types.ModuleType(module.__name__)
        copy.__dict__.update({k: v for k, v in vars(module).items() if not k.startswith("__")})
        _COMPILED[key] = copy
        for k, v in vars(module).items():
            if _is_kernel(v) and v.__module__ == module.__name__:
                setattr(copy, k, jit(v))
    return _COMPILED[key]
