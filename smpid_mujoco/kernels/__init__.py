"""The arithmetic of the project written once, as plain scalar functions (floats, tuples; no classes).

Serial paths call them as plain Python; the batch engine's lanes call the same functions compiled by
numba through :func:`jit` (the ``batch`` extra), so a fast path is never a second copy of a formula.

- law.py: the sliding-mode self-tuning PID's output and update (and so the PID baseline's), one axis;
- rotor.py: the standard model's rotor moment curves and their inverse.
"""

from __future__ import annotations


def jit(f):
    """``f`` compiled by numba (``njit(cache=True)``: compiled once, cached on disk) where numba is
    installed, else ``f`` itself. numba compiles without fast-math, so every operation rounds as
    CPython's does and the compiled function equals the plain one bit for bit (tests/test_kernels.py)."""
    try:
        from numba import njit
    except ImportError:
        return f
    return njit(cache=True)(f)
