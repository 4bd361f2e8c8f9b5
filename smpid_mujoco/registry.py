"""What a scenario's ``controller.kind`` names: the registered controllers, by name, and how to load one.

A new controller is its own file plus one line of :data:`CONTROLLERS` (or, from another package, one
entry point of the group ``smpid_mujoco.controllers`` in that package's metadata)::

    [project.entry-points."smpid_mujoco.controllers"]
    my-law = "my_package.my_law:MyLaw"

or, without registering anything, ``controller.kind = "my_package.my_law:MyLaw"`` (a module importable
from the current directory or ``PYTHONPATH``). The class is a :class:`smpid_mujoco.control.interface.Controller`
or a :class:`~smpid_mujoco.control.interface.KernelController` (docs/controllers.md). Names are resolved
here, by string, and imported on first use: loading a scenario imports only the controller it selects.
"""

from __future__ import annotations

import functools
import importlib
import os
import sys
from collections.abc import Iterator, Mapping
from importlib.metadata import entry_points

from .errors import InputError

# name -> "module:Class" of the built-in controllers (the paper's law and its variants first)
CONTROLLERS: dict[str, str] = {
    "smpid": "smpid_mujoco.control.controller:SMPID",
    "fixed-gains": "smpid_mujoco.control.controller:FixedGains",
    "smc": "smpid_mujoco.control.controller:ClassicSMC",
    "boundary-layer": "smpid_mujoco.control.controller:BoundaryLayer",
    "pid": "smpid_mujoco.control.controller:PoleplacementPID",
    "lqi": "smpid_mujoco.control.lqi:LQI",
    "super-twisting": "smpid_mujoco.control.super_twisting:SuperTwisting",
    "mpc": "smpid_mujoco.control.mpc:MPC",
}
GROUP = "smpid_mujoco.controllers"  # the entry-point group of other packages' controllers
KIND = "controller.kind"


def _plugins() -> dict[str, str]:
    """Other packages' registered controllers: entry-point name -> "module:Class"."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP) if ep.name not in CONTROLLERS}


def names() -> tuple[str, ...]:
    """Every registered controller's name: the built-ins, then the installed packages'."""
    return (*CONTROLLERS, *sorted(_plugins()))


def target(kind: str) -> str:
    """The "module:Class" that ``kind`` names (a registered name, or itself)."""
    if kind in CONTROLLERS:
        return CONTROLLERS[kind]
    plugins = _plugins() if ":" not in kind else {}
    if kind in plugins:
        return plugins[kind]
    if ":" not in kind:
        raise InputError(KIND, f'must be one of {", ".join(names())} or "package.module:Name"; got {kind!r}')
    return kind


@functools.cache
def _load(spec: str) -> type:
    module_name, _, attr = spec.partition(":")
    if not module_name or not attr.isidentifier():
        raise InputError(KIND, f'must be a registered name or "package.module:Name"; got {spec!r}')
    here = os.getcwd()
    if here not in sys.path and "" not in sys.path:  # "module:Name" from the current directory, as `python -m`
        sys.path.append(here)
    try:
        module = importlib.import_module(module_name)
    except ImportError as exc:
        raise InputError(KIND, f"cannot import {module_name!r} ({exc}); is it on PYTHONPATH?") from None
    except Exception as exc:  # the user's module itself fails: say where, in one line
        raise InputError(KIND, f"importing {module_name!r} failed: {type(exc).__name__}: {exc}") from None
    cls = getattr(module, attr, None)
    if not isinstance(cls, type):
        raise InputError(KIND, f"{module_name!r} has no class {attr!r}")
    check_class(cls, spec)
    return cls


# what the actuation step reads of [controller] for a controller that commands accelerations
ACTUATION_FIELDS = ("gravity_feedforward", "cross_reaction_feedforward", "friction_feedforward",
                    "motor_lag_compensation")  # fmt: skip
COMMANDS = ("acceleration", "voltage")  # what a controller's output is (Controller.commands)


def check_class(cls: type, spec: str) -> None:
    """The interface's rules a class must meet to be loaded (docs/controllers.md), each said in one line."""
    import dataclasses

    def bad(what: str):
        raise InputError(KIND, f"{spec}: {what} (docs/controllers.md)")

    options = getattr(cls, "Options", None)
    if not (isinstance(options, type) and dataclasses.is_dataclass(options)):
        bad("Options must be a dataclass of the controller's settings")
    if not options.__dataclass_params__.frozen:
        bad("Options must be a frozen dataclass")
    if getattr(cls, "commands", None) not in COMMANDS:
        bad(f"commands must be one of {', '.join(COMMANDS)}")
    signals = getattr(cls, "signals", None)
    if not isinstance(signals, tuple) or not all(
        isinstance(s, tuple) and len(s) == 2 and all(isinstance(x, str) for x in s) for s in signals
    ):
        bad("signals must be a tuple of (name, unit) string pairs")
    for name, _ in signals:
        if not name.isidentifier():
            bad(f"signal {name!r} must be an identifier")
    if not isinstance(getattr(cls, "reads", None), tuple):
        bad("reads must be a tuple of the [controller] fields it reads")
    needed = ("constants", "initial", "output") if getattr(cls, "kernel", False) else ("output",)
    for name in needed:
        if not callable(getattr(cls, name, None)):
            bad(f"has no {name}()")


def load(kind: str) -> type:
    """The controller class that ``kind`` names; InputError naming controller.kind where there is none."""
    if not isinstance(kind, str):
        raise InputError(KIND, f"must be a string; got {type(kind).__name__}")
    return _load(target(kind))


def reads(cls: type) -> frozenset[str]:
    """The [controller] fields (dotted below controller.) that a controller of class ``cls`` reads."""
    own = {"kind", "model", "options"}
    if cls.commands == "acceleration":
        own |= set(ACTUATION_FIELDS)
    return frozenset(own | set(cls.reads))


def check_read(kind: str, dotted: list[str], where: str = "") -> None:
    """InputError naming the first of ``dotted`` (full names: controller.yaw.lam, ...) that controller
    ``kind`` does not read: such a setting would change nothing."""
    read = reads(load(kind))
    for name in dotted:
        rest = name.removeprefix("controller.")
        if rest == name:
            continue
        head = rest.split(".")[0]
        if head in ("kind", "options", "model") or rest in read or head in read:
            continue
        path = f"{where}: {name}" if where else name
        table = rest.rpartition(".")[0]  # what it reads of the same table ("": [controller] itself)
        same = [r.rpartition(".")[2] for r in sorted(read) if r.rpartition(".")[0] == table and r != "kind"]
        where_in = f"[controller.{table}]" if table else "[controller]"
        raise InputError(
            path,
            f"is not read by controller.kind = {kind} (it would change nothing); of {where_in} it reads "
            f"{', '.join(same) if same else 'nothing'}",
        )


def dotted_names(tree: dict, prefix: str = "") -> list[str]:
    """The dotted names of a nested dict's leaves ({"controller": {"yaw": {"lam": 1}}} -> controller.yaw.lam)."""
    out = []
    for k, v in tree.items():
        name = f"{prefix}.{k}" if prefix else str(k)
        out += dotted_names(v, name) if isinstance(v, dict) else [name]
    return out


class _Options(Mapping):
    """kind -> the dataclass of its ``[controller.options]`` table: config.merge's variant classes for
    ControllerConfig.options (a name it cannot load raises the InputError that says why)."""

    def __contains__(self, kind) -> bool:
        return isinstance(kind, str) and load(kind) is not None

    def __getitem__(self, kind: str) -> type:
        return load(kind).Options

    def __iter__(self) -> Iterator[str]:
        return iter(names())

    def __len__(self) -> int:
        return len(names())


OPTIONS = _Options()
