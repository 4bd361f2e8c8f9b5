"""The controller interface: what every controller of the project is, the built-in ones included.

A controller sees at each sample what a real one sees and returns its command (docs/controllers.md):

========  ==========================================  ===================================================
argument  value                                       unit
========  ==========================================  ===================================================
``t``     the time of the sample                      s
``y``     (yaw, pitch, yaw_rate, pitch_rate): the     rad, rad, rad/s, rad/s
          measured angles and the estimated rates
          (the true ones where the scenario has no
          sensors)
``r``     (ry, ry', ry'', rp, rp', rp''): each        rad, rad/s, rad/s^2 (yaw, then pitch)
          axis's reference, its rate, its
          acceleration
``d``     (d_yaw, d_pitch): the observers' lumped     rad/s^2 (0 without an observer: sensors.rate =
          disturbance estimates                       kalman, eso)
return    (v_yaw, v_pitch): commanded accelerations   rad/s^2 (``commands = "acceleration"``: the
          — or (u_tail, u_main) where the controller  actuation step turns them into the plant's inputs,
          models its actuator itself                  with the feed-forwards); V (``"voltage"``)
========  ==========================================  ===================================================

It is built once per run from its settings (its ``Options`` dataclass: the scenario's
``[controller.options]``) and a :class:`Context`: the control period, the reference's settings and what
the controller *believes* the plant is (``[controller.model]``), never the plant's ``[params]``.
After the actuation it is told whether each motor saturated (``update``: anti-windup), and it may
declare named ``signals`` (its gains, its sliding variable, its states) that the run's rows, npz files and
recordings carry: a signal named like one of the law's columns (``s_yaw``, ``kp_yaw``, ... ``lm_pitch``:
:data:`LAW_SIGNALS`) fills that column, any other name is a column of its own.

Two forms (the example of python-control's ``nlsys``: a controller is a system with a state):

- :class:`Controller`, an ordinary Python class: runs serially (``simulate``, the process-pool engines,
  the Gymnasium env); a campaign's lanes say in one line that they cannot take it.
- :class:`KernelController`, plain functions over floats and tuples with an explicit state: the same
  functions run serially (through :class:`KernelRun`) and compiled by numba in the lanes
  (engines/batch.py), bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

from ..errors import InputError
from ..registry import load
from ..trajectory import POLICY_COLUMNS

if TYPE_CHECKING:  # (schema builds its default controller through the registry, which imports this module)
    from ..schema import ControllerConfig, ReferenceConfig, Scenario

__all__ = ["LAW_SIGNALS", "Context", "Controller", "KernelController", "KernelRun", "NoOptions", "make_controller"]

# the law's columns of a run's rows (trajectory.POLICY_COLUMNS between v_pitch and sat_tail), in order
LAW_SIGNALS: tuple[tuple[str, str], ...] = POLICY_COLUMNS[4:-2]
LAW_SIGNAL_NAMES = tuple(n for n, _ in LAW_SIGNALS)
KIND_FIELD = "controller.kind"


@dataclass(frozen=True)
class NoOptions:
    """A controller with no settings of its own (an empty ``[controller.options]``)."""


@dataclass(frozen=True)
class Context:
    """What a controller is built from (never the plant's truth): the control period, the [controller]
    table (the shared settings and the belief), the reference's settings, the actuation and the kind of
    plant; with the believed model's nominal inertias, voltage limits and gravity moment."""

    dt: float
    controller: ControllerConfig
    reference: ReferenceConfig
    actuation: str  # "torque" | "rotor"
    plant_kind: str  # "second-order": the accelerations are the plant's inputs (unit inertias, no TRMS model)

    @property
    def model(self):
        """The believed TRMS model (smpid_mujoco.trms.MODELS[controller.model.name])."""
        from ..trms import MODELS

        return MODELS[self.controller.model.name]

    @property
    def params(self):
        """The believed model's parameter set ([controller.model.params])."""
        return self.controller.model.params

    @property
    def inertias(self) -> tuple[float, float]:
        """(yaw, pitch) nominal inertias [kg m^2] at the believed rest pitch, as the actuation scales by
        (1, 1 on the second-order plant)."""
        if self.plant_kind == "second-order":
            return 1.0, 1.0
        m, p = self.model, self.params
        return m.inertias(p, m.rest_pitch(p) if m.rest_pitch is not None else 0.0)

    @property
    def limits(self) -> tuple[float, float]:
        """(|u_tail|, |u_main|) voltage limits of the believed model [V]."""
        return self.model.voltage_limits(self.params)

    def gravity(self, pitch: float) -> float:
        """The believed moment that holds the beam still at ``pitch`` (from rest, as runs report it) with the
        motors off [N m]: what gravity takes away there (0 on the second-order plant)."""
        if self.plant_kind == "second-order":
            return 0.0
        from ..trms.base import gravity_moment

        m, p = self.model, self.params
        return gravity_moment(m, p, pitch + (m.rest_pitch(p) if m.rest_pitch is not None else 0.0))

    @classmethod
    def of(cls, scenario: Scenario) -> Context:
        return cls(scenario.run.control_period, scenario.controller, scenario.reference, scenario.plant.actuation,
                   scenario.plant.kind)  # fmt: skip


class Controller:
    """A controller as an ordinary Python class (module docstring: the arguments' table).

    Class attributes: ``Options`` (a frozen dataclass of its settings, fields made with
    ``smpid_mujoco.config.setting``: unit, meaning, range), ``commands`` ("acceleration" or "voltage"),
    ``signals`` ((name, unit), ...: what :meth:`traces` returns), ``reads`` (the fields of [controller] it
    reads besides its options, e.g. "yaw.lam"; a commands-acceleration controller reads the actuation's
    feed-forwards too), ``tuning`` (the settings ``smpid-mujoco bench`` tunes: scenario field ->
    (low, high), e.g. {"controller.options.gain": (0.1, 10.0)}; a bound pair spanning more than a decade is
    searched on a log scale). A field set on the command line or by a campaign that the controller does not
    read is refused (exit 2)."""

    Options: type = NoOptions
    commands = "acceleration"
    signals: tuple[tuple[str, str], ...] = ()
    reads: tuple[str, ...] = ()
    tuning: dict[str, tuple[float, float]] = {}
    kernel = False

    def __init__(self, options, context: Context):
        self.options, self.context = options, context

    def reset(self) -> None:
        """Back to the state at t = 0."""

    def output(self, t: float, y: tuple, r: tuple, d: tuple) -> tuple[float, float]:
        raise NotImplementedError

    def update(self, saturated_tail: bool, saturated_main: bool) -> None:
        """After the actuation: whether each motor saturated at this sample."""

    def traces(self) -> tuple[float, ...]:
        """This sample's values of ``signals``, after :meth:`output`."""
        return ()


class KernelController:
    """A controller as plain functions over floats and tuples (static methods), its state explicit:

    - ``constants(options, context) -> tuple[float, ...]``: once per run, in Python (it may use numpy,
      python-control, the context's model);
    - ``initial(c) -> x``: the state at t = 0, a tuple of floats;
    - ``output(c, x, t, y, r, d) -> (v_yaw, v_pitch, x)``: the command and the state after it;
    - ``update(c, x, saturated_tail, saturated_main) -> x`` (default: x unchanged);
    - ``traces(c, x) -> tuple`` of the ``signals`` (default: none).

    numba compiles them for the lanes (so: only what numba's nopython mode takes: math, tuples, floats,
    ifs and loops); serially :class:`KernelRun` calls the same functions, so lanes equal serial runs bit
    for bit. Class attributes as :class:`Controller`'s (``Options``, ``commands``, ``signals``, ``reads``,
    ``tuning``)."""

    Options: type = NoOptions
    commands = "acceleration"
    signals: tuple[tuple[str, str], ...] = ()
    reads: tuple[str, ...] = ()
    tuning: dict[str, tuple[float, float]] = {}
    kernel = True

    @staticmethod
    def update(c, x, saturated_tail, saturated_main):
        return x

    @staticmethod
    def traces(c, x):
        return ()


class KernelRun(Controller):
    """A KernelController run serially: its constants, its state, its functions called in turn."""

    def __init__(self, cls: type, options, context: Context):
        super().__init__(options, context)
        self.cls = cls
        self.commands, self.signals = cls.commands, cls.signals
        self.c = tuple(float(v) for v in cls.constants(options, context))
        self._output, self._update, self._traces = cls.output, cls.update, cls.traces
        self.reset()

    def reset(self) -> None:
        self.x = self.cls.initial(self.c)

    def output(self, t, y, r, d):
        v_yaw, v_pitch, self.x = self._output(self.c, self.x, t, y, r, d)
        return v_yaw, v_pitch

    def update(self, saturated_tail, saturated_main):
        self.x = self._update(self.c, self.x, saturated_tail, saturated_main)

    def traces(self):
        return self._traces(self.c, self.x)


def controller_class(kind: str) -> type:
    """The class ``controller.kind`` names (smpid_mujoco.registry)."""
    return load(kind)


def make_controller(scenario: Scenario) -> Controller:
    """The scenario's controller, built from its options and its context (module docstring)."""
    c = scenario.controller
    cls = controller_class(c.kind)
    context = Context.of(scenario)
    if cls.commands == "voltage" and scenario.sensors.rate in ("kalman", "eso"):
        raise InputError(
            "sensors.rate",
            f"= {scenario.sensors.rate} predicts with the commanded accelerations; {c.kind} commands voltages "
            "(use difference, filtered or levant)",
        )
    if cls.commands == "voltage" and (scenario.plant.actuation != "rotor" or scenario.plant.kind == "second-order"):
        raise InputError("controller.kind", f"= {c.kind} commands motor voltages: it needs plant.actuation = rotor")
    from ..trajectory import CONDITION_COLUMNS, STATE_COLUMNS

    taken = {n for n, _ in STATE_COLUMNS + CONDITION_COLUMNS + POLICY_COLUMNS[:4] + POLICY_COLUMNS[-2:]}
    clash = [n for n, _ in cls.signals if n in taken]
    if clash:
        raise InputError(KIND_FIELD, f"= {c.kind}: its signal {clash[0]!r} is a column every run has already "
                         f"({', '.join(sorted(taken))}); name it otherwise")  # fmt: skip
    if getattr(cls, "kernel", False):
        return KernelRun(cls, c.options, context)
    return cls(c.options, context)


def policy_layout(signals: tuple[tuple[str, str], ...]):
    """Where a controller's traces go in a row: None when they are the law's columns in order (the built-in
    family's), else (for each law column the trace's index or -1, the indices of the other signals)."""
    names = tuple(n for n, _ in signals)
    if names == LAW_SIGNAL_NAMES:
        return None
    slots = tuple(names.index(n) if n in names else -1 for n in LAW_SIGNAL_NAMES)
    extra = tuple(i for i, n in enumerate(names) if n not in LAW_SIGNAL_NAMES)
    return slots, extra


def arrange(layout, traces: tuple) -> tuple:
    """A controller's traces as the row's law columns (NaN where it has none), then its own columns."""
    slots, extra = layout
    nan = math.nan
    return tuple(traces[i] if i >= 0 else nan for i in slots) + tuple(traces[i] for i in extra)


def extra_signals(signals: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
    """The signals that are columns of their own (not one of the law's)."""
    return tuple(s for s in signals if s[0] not in LAW_SIGNAL_NAMES)
