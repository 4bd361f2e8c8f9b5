"""smpid-mujoco: the sliding-mode self-tuning PID of the paper on a Twin Rotor MIMO System.

The Python API (the command line is a thin layer over it)::

    import smpid_mujoco as sm

    scenario = sm.load_scenario("paper", overrides={"run.duration": 2.0})
    trajectory = sm.simulate(scenario)            # closed loop; inputs=CSV or InputSequence: open loop
    table = sm.metrics(trajectory)                # {"yaw": {...}, "pitch": {...}}
    model = sm.compile_model(scenario.params)     # the mujoco.MjModel of the TRMS
    result = sm.sweep("campaign.toml", "out/")    # a campaign: cases.parquet, summary.md, ... in out/
    lin = sm.linearize("paper-rotor")             # python-control StateSpace: lin.continuous, lin.discrete

Bad input raises :class:`InputError` naming the field; a diverging run returns its
rows with ``trajectory.diverged`` saying when and why. Loading a scenario and
running the analytic or second-order plant never import mujoco: names are
imported on first use.

Layers (docs/architecture.md; tests/test_architecture.py enforces them): foundation, kernels (the
arithmetic, written once), models, plants, control, engines, applications — each importing only from its
own layer and those below.
"""

from importlib import import_module
from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("smpid-mujoco")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0+unknown"

# public name -> (module, attribute), imported on first access (PEP 562)
_API = {
    "load_scenario": ("scenarios", "load_scenario"),
    "simulate": ("engines.loop", "simulate"),
    "metrics": ("summary", "summary"),
    "compile_model": ("plants", "compile_model"),
    "Scenario": ("schema", "Scenario"),
    "Trajectory": ("trajectory", "Trajectory"),
    "InputSequence": ("inputs", "InputSequence"),
    "read_inputs": ("inputs", "read_inputs"),
    "InputError": ("errors", "InputError"),
    "TRMSParams": ("params", "TRMSParams"),
    "sweep": ("campaign", "sweep"),
    "load_campaign": ("campaign", "load_campaign"),
    "linearize": ("linearization", "linearize"),
    "Controller": ("control.interface", "Controller"),
    "KernelController": ("control.interface", "KernelController"),
}

__all__ = ["__version__", *_API]


def __getattr__(name: str):
    if name in _API:
        module, attr = _API[name]
        value = getattr(import_module(f".{module}", __name__), attr)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
