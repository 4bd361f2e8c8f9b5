"""The arithmetic of the project written once, as plain scalar functions (floats, tuples; no classes).

Serial paths call them as plain Python; the batch engine's lanes call the same functions compiled by
numba through :func:`jit` (the ``batch`` extra), so a fast path is never a second copy of a formula.

- law.py: the sliding-mode self-tuning PID's output and update (and so the PID baseline's), one axis;
- rotor.py: the standard model's rotor moment curves and their inverse;
- standard.py: the standard model's right-hand side (rotors, motors, cross-reaction, both axes);
- conditions.py: the real-machine conditions (encoder, rate estimators, delay line, disturbance moment);
- reference.py: the reference waveforms, held set-points and the C^2 prefilter.
"""

from __future__ import annotations

import types

_COMPILED: dict = {}


def jit(f):
    """``f`` compiled by numba (``njit(cache=True)``: compiled once, cached on disk) where numba is
    installed, else ``f`` itself. The kernels ``f`` calls are compiled with it: ``f`` is compiled as a
    copy whose globals name their compiled forms, so the module keeps its plain functions for the serial
    code. numba compiles without fast-math, so every operation rounds as CPython's does and the compiled
    function equals the plain one bit for bit (tests/test_kernels.py)."""
    try:
        from numba import njit
    except ImportError:
        return f
    if f not in _COMPILED:
        names = dict(f.__globals__)
        for name in f.__code__.co_names:
            callee = names.get(name)
            if isinstance(callee, types.FunctionType) and callee.__module__.startswith(__name__ + "."):
                names[name] = jit(callee)
        clone = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, f.__closure__)
        clone.__module__, clone.__qualname__, clone.__doc__ = f.__module__, f.__qualname__, f.__doc__
        _COMPILED[f] = njit(cache=True)(clone)
    return _COMPILED[f]
