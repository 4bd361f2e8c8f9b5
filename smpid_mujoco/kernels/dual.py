"""Forward-mode automatic differentiation of the kernels themselves: dual numbers a + b eps (eps^2 = 0).

:func:`differentiable` makes a copy of a kernel whose ``math`` is :data:`DUAL_MATH` and whose kernel
callees (and the kernel modules it reads functions of) are made differentiable the same way — the way
kernels.jit makes compiled copies — so the very text of a model's right-hand side is differentiated,
exactly (to rounding: no step size, no truncation error), never a second copy of it. Branches (``if``,
``abs``, ``min``, ``max``, ``copysign``) take the value's side: at a kink the one-sided derivative of the
side taken. linearization.py uses it for its Jacobians (tests compare them with central differences).
"""

from __future__ import annotations

import math
import types


class Dual:
    """a + b eps: the value and its derivative along one direction."""

    __slots__ = ("a", "b")

    def __init__(self, a: float, b: float = 0.0):
        self.a, self.b = a, b

    @staticmethod
    def _parts(x):
        return (x.a, x.b) if isinstance(x, Dual) else (x, 0.0)

    def __add__(self, o):
        a, b = self._parts(o)
        return Dual(self.a + a, self.b + b)

    __radd__ = __add__

    def __sub__(self, o):
        a, b = self._parts(o)
        return Dual(self.a - a, self.b - b)

    def __rsub__(self, o):
        a, b = self._parts(o)
        return Dual(a - self.a, b - self.b)

    def __mul__(self, o):
        a, b = self._parts(o)
        return Dual(self.a * a, self.b * a + self.a * b)

    __rmul__ = __mul__

    def __truediv__(self, o):
        a, b = self._parts(o)
        return Dual(self.a / a, (self.b * a - self.a * b) / (a * a))

    def __rtruediv__(self, o):
        a, b = self._parts(o)
        return Dual(a / self.a, (b * self.a - a * self.b) / (self.a * self.a))

    def __pow__(self, n):
        if isinstance(n, Dual):
            raise TypeError("a dual power of a dual: not in the kernels")
        return Dual(self.a**n, n * self.a ** (n - 1) * self.b if n != 0 else 0.0)

    def __neg__(self):
        return Dual(-self.a, -self.b)

    def __pos__(self):
        return self

    def __abs__(self):
        return Dual(abs(self.a), self.b if self.a > 0.0 else (-self.b if self.a < 0.0 else 0.0))

    def _cmp(self, o):
        return self.a, self._parts(o)[0]

    def __lt__(self, o):
        x, y = self._cmp(o)
        return x < y

    def __le__(self, o):
        x, y = self._cmp(o)
        return x <= y

    def __gt__(self, o):
        x, y = self._cmp(o)
        return x > y

    def __ge__(self, o):
        x, y = self._cmp(o)
        return x >= y

    def __eq__(self, o):
        x, y = self._cmp(o)
        return x == y

    def __ne__(self, o):
        x, y = self._cmp(o)
        return x != y

    __hash__ = None

    def __repr__(self) -> str:
        return f"Dual({self.a!r}, {self.b!r})"


def _lift(f, df):
    def g(x):
        if isinstance(x, Dual):
            return Dual(f(x.a), df(x.a) * x.b)
        return f(x)

    return g


def _copysign(x, y):
    """|x| sgn(y): its derivative in x is sgn(x) sgn(y) (y's sign is constant almost everywhere)."""
    xa, xb = Dual._parts(x)
    ya = Dual._parts(y)[0]
    value = math.copysign(xa, ya)
    if not isinstance(x, Dual):
        return value
    return Dual(value, xb * math.copysign(1.0, xa) * math.copysign(1.0, ya))


def _real(f):
    return lambda x, *rest: f(Dual._parts(x)[0], *(Dual._parts(r)[0] for r in rest))


DUAL_MATH = types.SimpleNamespace(
    sin=_lift(math.sin, math.cos),
    cos=_lift(math.cos, lambda a: -math.sin(a)),
    tanh=_lift(math.tanh, lambda a: 1.0 - math.tanh(a) ** 2),
    sqrt=_lift(math.sqrt, lambda a: 0.5 / math.sqrt(a)),
    exp=_lift(math.exp, math.exp),
    atan=_lift(math.atan, lambda a: 1.0 / (1.0 + a * a)),
    copysign=_copysign,
    isinf=_real(math.isinf),
    isnan=_real(math.isnan),
    isfinite=_real(math.isfinite),
    pi=math.pi,
    inf=math.inf,
    nan=math.nan,
)

_DONE: dict = {}


def _is_kernel(value) -> bool:
    return isinstance(value, types.FunctionType) and value.__module__.startswith(__package__ + ".")


def differentiable(f):
    """A copy of kernel ``f`` that takes dual numbers (module docstring); f's compiled form (a numba
    dispatcher) is differentiated through its plain function."""
    f = getattr(f, "py_func", f)
    if f not in _DONE:
        _DONE[f] = None  # (a recursive reference resolves to the copy being made)
        names = dict(f.__globals__)
        for name in f.__code__.co_names:
            callee = names.get(name)
            callee = getattr(callee, "py_func", callee)
            if callee is math:
                names[name] = DUAL_MATH
            elif _is_kernel(callee):
                names[name] = differentiable(callee)
            elif isinstance(callee, types.ModuleType) and callee.__name__.startswith(__package__ + "."):
                names[name] = _module(callee)
        closure = f.__closure__ and tuple(_cell(c) for c in f.__closure__)  # a lambda holding a kernel
        clone = types.FunctionType(f.__code__, names, f.__name__, f.__defaults__, closure)
        _DONE[f] = clone
    return _DONE[f] or f


def _cell(cell):
    try:
        value = getattr(cell.cell_contents, "py_func", cell.cell_contents)
    except ValueError:  # an empty cell
        return cell
    return types.CellType(differentiable(value)) if _is_kernel(value) else cell


def _module(module: types.ModuleType) -> types.SimpleNamespace:
    key = ("module", module.__name__)
    if key not in _DONE:
        _DONE[key] = types.SimpleNamespace()
        for k, v in vars(module).items():
            if k.startswith("__"):
                continue
            setattr(_DONE[key], k, differentiable(v) if _is_kernel(v) and v.__module__ == module.__name__ else v)
    return _DONE[key]
