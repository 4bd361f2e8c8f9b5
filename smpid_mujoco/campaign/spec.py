"""A campaign: many closed-loop runs of one base scenario under drawn uncertainty, crossed with a grid.

A campaign file (TOML) names::

    base = "paper"            # a built-in scenario, or a scenario file (relative to the campaign file)
    cases = 1000              # draws per grid point
    seed = 1
    shard_size = 256          # runs per stored shard (and per Dask task)
    worst = 5                 # the k worst runs replayed into worst.rrd (0: none)

    [vary]                    # scenario fields drawn per case
    params.I1 = {relative = 0.2}                      # base value x (1 + U(-0.2, 0.2))
    initial.pitch = {uniform = [-0.1, 0.1]}          # U(low, high)
    params.B1_yaw = {normal = [0.0095, 0.001]}        # N(mean, std)
    params.Kgy = {loguniform = [0.01, 0.1]}           # exp U(ln low, ln high)
    plant.model = {choice = ["standard", "rotondo2013"]}
    sensors.seed = {integer = [1, 1000000]}           # a whole number in [low, high]

    [set]                     # fields fixed for every run (on top of the base)
    plant.kind = "analytic"

    [grid]                    # fields crossed with every draw: the same draws at every grid point
    controller.kind = ["smpid", "pid"]

    [success]                 # per run
    tolerance = 0.02          # rad: both axes within it of the reference ...
    settle_by = 5.0           # ... from this time on (s; default: half the run)
    unsaturated_last = 1.0    # and no actuator saturated over the run's last seconds (0: not checked)

Draws are reproducible and independent of everything but (seed, case, field): case i's value of a field
comes from ``numpy.random.default_rng(SeedSequence(seed, spawn_key=(i, crc32(field))))`` — the same
whatever the engine, the shard size or the number of workers, and adding a field changes no other
field's draws. Choices are applied first, so a ``relative`` draw is relative to the value of the case's
own model (``plant.model`` chosen, then ``params.I1`` of that model's set).
"""

from __future__ import annotations

import dataclasses
import functools
import itertools
import math
import os
import zlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .. import config, registry
from ..config import merge, nested, to_dict
from ..errors import InputError
from ..scenarios import builtin_names, read_toml, scenario_data
from ..schema import Scenario

DISTRIBUTIONS = ("uniform", "normal", "relative", "loguniform", "choice", "integer")
KEYS = ("base", "cases", "seed", "shard_size", "worst", "set", "vary", "grid", "success", "name")
MAX_CASES = 10_000_000
MAX_RUNS = 10_000_000  # cases x grid points: a campaign's table and its shards are held and listed whole


@dataclass(frozen=True)
class Distribution:
    """One [vary] entry: ``kind`` with its arguments (see the module docstring)."""

    kind: str
    args: tuple

    def draw(self, rng: np.random.Generator, base_value: Any = None) -> Any:
        a = self.args
        if self.kind == "uniform":
            return float(rng.uniform(a[0], a[1]))
        if self.kind == "normal":
            return float(rng.normal(a[0], a[1]))
        if self.kind == "loguniform":
            return float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        if self.kind == "relative":
            return float(base_value) * (1.0 + float(rng.uniform(-a[0], a[0])))
        if self.kind == "integer":
            return int(rng.integers(a[0], a[1], endpoint=True))
        return a[int(rng.integers(len(a)))]  # choice

    def text(self) -> Any:
        return {self.kind: list(self.args) if self.kind != "relative" else self.args[0]}


@dataclass(frozen=True)
class Success:
    tolerance: float = 0.02  # rad
    settle_by: float | None = None  # s; None: half the run's duration
    unsaturated_last: float = 1.0  # s

    def settled_from(self, duration: float) -> float:
        return 0.5 * duration if self.settle_by is None else self.settle_by


@dataclass(frozen=True)
class Campaign:
    base: str | Scenario  # a built-in, a file, or (from Python) a Scenario
    cases: int
    seed: int
    vary: dict[str, Distribution] = field(default_factory=dict)
    grid: dict[str, tuple] = field(default_factory=dict)
    success: Success = Success()
    fixed: dict[str, Any] = field(default_factory=dict)  # [set]
    shard_size: int = 256
    worst: int = 5
    name: str = "campaign"

    @functools.cached_property
    def grid_points(self) -> list[dict[str, Any]]:
        """Every combination of the grid's values, in file order (one empty point without a grid); made
        once (each run asks for its point: a list made per call made validation quadratic in the grid)."""
        names = list(self.grid)
        return [dict(zip(names, values)) for values in itertools.product(*self.grid.values())]

    @property
    def runs(self) -> int:
        return self.cases * grid_size(self.grid)

    @property
    def shards(self) -> int:
        return -(-self.runs // self.shard_size)

    def run_index(self, k: int) -> tuple[int, int]:
        """Run k of the campaign: (case, grid point). Case-major, so a shard holds whole cases."""
        g = grid_size(self.grid)
        return k // g, k % g

    def draws(self, case: int) -> dict[str, Any]:
        """Case ``case``'s drawn values, relative ones still as their unit draw (see scenario())."""
        out = {}
        for name, dist in self.vary.items():
            rng = np.random.default_rng(np.random.SeedSequence(self.seed, spawn_key=(case, zlib.crc32(name.encode()))))
            out[name] = dist.draw(rng, 1.0) if dist.kind == "relative" else dist.draw(rng)
        return out

    def scenario(self, case: int, point: int) -> tuple[Scenario, dict[str, Any]]:
        """The scenario of run (case, grid point) and the values drawn for it (relative ones resolved).

        Layers, later ones winning: ``base``, ``[set]``, the grid point, the controller's model they fix
        (:meth:`controller_model`), the drawn values; a relative draw scales the value the other layers
        leave. The grid point's scenario is built once
        (:meth:`_point`) and each case builds and checks only the tables its draws change.
        """
        drawn = self.draws(case)
        fixed = {n: v for n, v in drawn.items() if self.vary[n].kind != "relative"}
        relative = {n: v for n, v in drawn.items() if self.vary[n].kind == "relative"}
        where = f"case {case}"
        point_data, reuse = self._point(point)
        if reuse is None:  # a draw picks the model, and with it the [params] table: layered from the base
            layers = [nested(self.fixed), nested(self.grid_points[point]), self.controller_model(point), nested(fixed)]
            data = scenario_data(self.base, layers, option=f"vary ({where})")
        else:
            data = merge(point_data, nested(fixed), Scenario)
        for n, factor in relative.items():
            relative[n] = _value_at(data, n, where) * factor
        if relative:
            data = merge(data, nested(relative), Scenario)
        return config.from_dict(Scenario, data, reuse=reuse), {**fixed, **relative}

    def controller_model(self, point: int) -> dict:
        """The layer that fixes what the controller believes ([controller.model], scenarios.controller_model)
        at grid point ``point`` from the base, [set] and the point, before any draw: a draw of ``params.*``
        or ``plant.model`` changes the plant only, one of ``controller.model.*`` the controller's model only
        (a grid value, like [set], is the machine both are built for). Made once per point."""
        cache = self.__dict__.setdefault("_beliefs", {})
        if point not in cache:
            layers = [nested(self.fixed), nested(self.grid_points[point])]
            data = scenario_data(self.base, layers, option="grid")
            # the second-order plant's controller believes no TRMS model: nothing to fix (scenarios refuses one)
            second_order = data["plant"]["kind"] == "second-order"
            cache[point] = {} if second_order else {"controller": {"model": data["controller"]["model"]}}
        return cache[point]

    def _point(self, point: int) -> tuple[dict, dict | None]:
        """Grid point ``point``'s scenario data (base, [set], the point) and its built tables (from_dict's
        ``reuse``), once per campaign and point. None for the tables when a [vary] field selects a
        model: merging a new model onto a built point would drop the [params] the base layers set."""
        cache = self.__dict__.setdefault("_points", {})
        if point not in cache:
            layers = [nested(self.fixed), nested(self.grid_points[point]), self.controller_model(point)]
            data = scenario_data(self.base, layers, option="grid")
            selects = any(f"{section}.{name}" in self.vary for section, name, _ in Scenario.__variants__.values())
            cache[point] = (data, None if selects else config.parts(data, config.from_dict(Scenario, data)))
        return cache[point]

    def __getstate__(self) -> dict:  # the built points stay in the process that built them
        return {k: v for k, v in self.__dict__.items() if k not in ("_points", "_beliefs", "grid_points")}

    def to_toml_dict(self) -> dict:
        return {
            "name": self.name,
            "base": self.base,
            "cases": self.cases,
            "seed": self.seed,
            "shard_size": self.shard_size,
            "worst": self.worst,
            "set": dict(self.fixed),
            "vary": {n: d.text() for n, d in self.vary.items()},
            "grid": {n: list(v) for n, v in self.grid.items()},
            "success": {k: v for k, v in to_dict(self.success).items() if v is not None},
        }


def grid_size(grid: dict[str, tuple]) -> int:
    """How many grid points: the product of the grid's lengths (without listing them)."""
    return math.prod(len(v) for v in grid.values())


def _value_at(data: dict, path: str, where: str) -> float:
    node: Any = data
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            raise InputError(f"vary.{path}", f"the scenario of {where} has no such field")
        node = node[part]
    if isinstance(node, bool) or not isinstance(node, int | float):
        raise InputError(f"vary.{path}", f"'relative' needs a number; the scenario of {where} has {node!r}")
    return float(node)


def _leaves(table: dict, prefix: str, is_leaf) -> dict[str, Any]:
    """A TOML table's dotted keys flattened: ``a.b = x`` parses as {"a": {"b": x}}."""
    out = {}
    for key, value in table.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict) and not is_leaf(value):
            out.update(_leaves(value, f"{name}.", is_leaf))
        else:
            out[name] = value
    return out


def _is_distribution(table: dict) -> bool:
    """A [vary] entry ({kind = args}), as against a table of further fields (a typo'd kind is an entry)."""
    return any(k in DISTRIBUTIONS or not isinstance(v, dict) for k, v in table.items())


def _number(value: Any, where: str, *, positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(where, f"must be a finite number, got {value!r}")
    if positive and value <= 0:
        raise InputError(where, f"must be > 0, got {value!r}")
    return float(value)


def _integer(data: dict, key: str, default: int | None, low: int, high: int) -> int:
    value = data.get(key, default)
    if value is None:
        raise InputError(key, "is required")
    if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
        raise InputError(key, f"must be an integer in {low}..{high}, got {value!r}")
    return value


def _distribution(name: str, spec: Any) -> Distribution:
    where = f"vary.{name}"
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in DISTRIBUTIONS:
        raise InputError(where, f"must be one of {{{' | '.join(f'{d} = ...' for d in DISTRIBUTIONS)}}}, got {spec!r}")
    kind, args = next(iter(spec.items()))
    if kind == "choice":
        if not isinstance(args, list) or not args:
            raise InputError(where, f"choice must be a non-empty list, got {args!r}")
        if any(isinstance(a, dict | list) for a in args):
            raise InputError(
                f"{where}.choice", "values must be numbers, strings or booleans (to choose tables, vary each field)"
            )
        return Distribution(kind, tuple(args))
    if kind == "integer":
        if not isinstance(args, list) or len(args) != 2 or not all(type(x) is int for x in args) or args[0] > args[1]:
            raise InputError(f"{where}.integer", f"must be [low, high], whole numbers with low <= high, got {args!r}")
        return Distribution(kind, tuple(args))
    if kind == "relative":
        f = _number(args, f"{where}.relative", positive=True)
        if f >= 1.0:
            raise InputError(f"{where}.relative", f"must be a fraction below 1 (the value keeps its sign), got {f!r}")
        return Distribution(kind, (f,))
    if isinstance(args, dict):  # {uniform = {low = .., high = ..}} too
        keys = ("mean", "std") if kind == "normal" else ("low", "high")
        if set(args) != set(keys):
            raise InputError(f"{where}.{kind}", f"needs exactly {' and '.join(keys)}, got {sorted(args)}")
        args = [args[k] for k in keys]
    if not isinstance(args, list) or len(args) != 2:
        raise InputError(f"{where}.{kind}", f"must be a pair [a, b], got {args!r}")
    a, b = (_number(x, f"{where}.{kind}") for x in args)
    if kind == "normal" and b <= 0:
        raise InputError(f"{where}.normal", f"the standard deviation must be > 0, got {b!r}")
    if kind in ("uniform", "loguniform") and not a < b:
        raise InputError(f"{where}.{kind}", f"needs low < high, got {a!r} and {b!r}")
    if kind == "uniform" and not math.isfinite(b - a):  # numpy draws low + (high - low) U: it must be a number
        raise InputError(f"{where}.uniform", f"high - low must be a finite number, got {a!r} and {b!r}")
    if kind == "loguniform" and a <= 0:
        raise InputError(f"{where}.loguniform", f"needs low > 0, got {a!r}")
    return Distribution(kind, (a, b))


def from_dict(data: dict, *, where: Path | None = None) -> Campaign:
    """A campaign from its parsed TOML; every error names the field (InputError). ``where`` is the
    campaign file's directory (a scenario file given as ``base`` is relative to it)."""
    unknown = sorted(set(data) - set(KEYS))
    if unknown:
        raise InputError(unknown[0], f"unknown campaign key; allowed: {', '.join(KEYS)}")
    base = data.get("base", "paper")
    if not isinstance(base, Scenario) and (not isinstance(base, str) or not base):
        raise InputError("base", f"must be a scenario name or file, got {base!r}")
    if isinstance(base, str) and base not in builtin_names() and where is not None and not Path(base).is_absolute():
        base = str(where / base)
    if isinstance(base, str) and base not in builtin_names() and not Path(base).is_file():
        raise InputError("base", f"no such scenario file: {base} (nor a built-in: {', '.join(builtin_names())})")
    cases = _integer(data, "cases", None, 1, MAX_CASES)
    seed = _integer(data, "seed", 0, 0, 2**63 - 1)
    shard_size = _integer(data, "shard_size", 256, 1, 1_000_000)
    worst = _integer(data, "worst", 5, 0, 100)
    name = data.get("name", "campaign")
    if not isinstance(name, str):
        raise InputError("name", f"must be a string, got {name!r}")
    vary_table = data.get("vary", {})
    if not isinstance(vary_table, dict):
        raise InputError("vary", "must be a table of field = {distribution = ...}")
    try:
        vary = {n: _distribution(n, s) for n, s in _leaves(vary_table, "", _is_distribution).items()}
    except RecursionError:
        raise InputError("vary", "is nested too deeply: a field's dotted name has at most a few parts") from None
    set_table = data.get("set", {})
    if not isinstance(set_table, dict):
        raise InputError("set", "must be a table of field = value")
    grid_table = data.get("grid", {})
    if not isinstance(grid_table, dict):
        raise InputError("grid", "must be a table of field = [values]")
    try:
        fixed = _leaves(set_table, "", lambda v: False)
        grid_leaves = _leaves(grid_table, "", lambda v: False)
    except RecursionError:
        raise InputError("set", "or grid is nested too deeply: a field's dotted name has at most a few parts") from None
    grid = {}
    for n, values in grid_leaves.items():
        if not isinstance(values, list) or not values:
            raise InputError(f"grid.{n}", f"must be a non-empty list of values, got {values!r}")
        if n in vary:
            raise InputError(f"grid.{n}", "is also drawn in [vary]; a field is either drawn or crossed")
        if len({type(v) for v in values} - {int, float} or {float}) > 1 or (
            any(type(v) in (int, float) for v in values) and any(type(v) not in (int, float) for v in values)
        ):
            raise InputError(f"grid.{n}", f"values must all be of one kind (numbers, strings, ...), got {values!r}")
        grid[n] = tuple(values)
    s = data.get("success", {})
    if not isinstance(s, dict):
        raise InputError("success", "must be a table (tolerance, settle_by, unsaturated_last)")
    extra = sorted(set(s) - {"tolerance", "settle_by", "unsaturated_last"})
    if extra:
        raise InputError(f"success.{extra[0]}", "unknown; allowed: tolerance, settle_by, unsaturated_last")
    success = Success(
        tolerance=_number(s.get("tolerance", 0.02), "success.tolerance", positive=True),
        settle_by=_number(s["settle_by"], "success.settle_by") if "settle_by" in s else None,
        unsaturated_last=_number(s.get("unsaturated_last", 1.0), "success.unsaturated_last"),
    )
    if (success.settle_by or 0.0) < 0 or success.unsaturated_last < 0:
        raise InputError("success", "settle_by and unsaturated_last must be >= 0")
    for n in fixed:
        if n in vary or n in grid:
            raise InputError(f"set.{n}", "is also drawn or crossed; a field is set, drawn or crossed")
    runs = cases * grid_size(grid)
    if runs > MAX_RUNS:
        raise InputError("cases", f"x the grid's {grid_size(grid):,} points is {runs:,} runs; at most {MAX_RUNS:,}")
    campaign = Campaign(
        base=base, cases=cases, seed=seed, vary=vary, grid=grid, success=success, fixed=fixed,
        shard_size=shard_size, worst=worst, name=name,
    )  # fmt: skip
    check(campaign)
    return campaign


def check(campaign: Campaign) -> None:
    """Each value the campaign can give a field — every grid value (the other grid fields at their
    first), every choice — with the first cases' draws, and the run's length against success: a field
    that does not exist or a value out of its bounds is found before anything runs. Linear in the values,
    not in the grid's points (a 10^6-point grid is checked in 10^6 / its width builds); a rule that only
    some combinations or draws break makes those runs refused runs (run.run_row), counted."""
    first = {n: (v[0],) for n, v in campaign.grid.items()}
    probes = [dataclasses.replace(campaign, grid=first)]
    for name, values in campaign.grid.items():
        probes += [dataclasses.replace(campaign, grid={**first, name: (v,)}) for v in values[1:]]
    for name, dist in campaign.vary.items():  # every value a choice can take, with the first cases' other draws
        if dist.kind == "choice" and len(dist.args) > 1:
            for value in dist.args:
                probes.append(
                    dataclasses.replace(
                        campaign, grid=first, vary={**campaign.vary, name: Distribution("choice", (value,))}
                    )
                )
    drawn = "run.duration" in campaign.vary  # then each run that ends too soon is refused (run.run_row)
    kinds = set()
    for one in probes:
        scenario = _a_valid_case(one, 0)
        kinds.add(scenario.controller.kind)
        if not drawn and campaign.success.settled_from(scenario.run.duration) > scenario.run.duration:
            raise InputError(
                "success.settle_by",
                f"{campaign.success.settle_by:g} s is after the run's end ({scenario.run.duration:g} s)",
            )
    # [set] is a base shared by the controllers a campaign's runs (or a script's variants) select, as a
    # scenario file is; what varies must move some run
    check_controller_fields(kinds, {"grid": campaign.grid, "vary": campaign.vary})


def check_controller_fields(kinds: set[str], tables: dict[str, Any]) -> None:
    """Each [controller] field a campaign grids, draws or tunes is read by one of the controllers its runs
    select (``kinds``); else its values would make the same runs: InputError naming the table and the field."""
    for table, names in tables.items():
        for name in names:
            errors = []
            for kind in sorted(kinds):
                try:
                    registry.check_read(kind, [name], table)
                except InputError as exc:
                    errors.append(exc)
            if errors and len(errors) == len(kinds):
                raise errors[0]


PROBE_CASES = 20  # cases tried before a grid point's error counts as the campaign's, not one draw's


def _a_valid_case(campaign: Campaign, point: int) -> Scenario:
    """The scenario of the first of the first PROBE_CASES cases that builds: an error every one of them
    meets is the campaign's (a field that does not exist, a value out of bounds); one that only some draws
    meet is those runs' (each a refused run, counted in the summary)."""
    first = None
    for case in range(min(campaign.cases, PROBE_CASES)):
        try:
            return campaign.scenario(case, point)[0]
        except InputError as exc:
            if not campaign.vary:
                raise
            first = first or exc
    raise first


def campaign_file(path: str | os.PathLike) -> Path:
    """The file :func:`load_campaign` reads for ``path``: the path, or a shipped campaign's file by name."""
    p = Path(path)
    if isinstance(path, str) and not p.exists():
        from ..resources import campaign_files

        shipped = campaign_files()
        if path in shipped or path.replace("_", "-") in shipped:  # a campaign the package carries, by name
            p = Path(str(shipped[path.replace("_", "-")]))
    return p


def load_campaign(path: str | Path, option: str = "CAMPAIGN") -> Campaign:
    """A campaign file, validated (InputError naming the field on anything wrong; ``option`` names the
    file where it cannot be read)."""
    if not isinstance(path, str | os.PathLike):
        raise InputError(option, f"must be a path to a campaign .toml file; got {type(path).__name__}")
    p = campaign_file(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputError(option, f"no such file: {path}") from None
    except OSError as exc:
        raise InputError(option, f"cannot read {path}: {exc.strerror or exc}") from None
    data = read_toml(raw, str(path), option)
    scenario_tables = set(data) & {f.name for f in dataclasses.fields(Scenario)} - set(KEYS)
    if scenario_tables and "base" not in data:
        shown = ", ".join(sorted(scenario_tables - {"name", "description"})[:3])
        raise InputError(
            option, f"{path} is a scenario ({shown}, ...), not a campaign: a campaign names it "
            f'as its base — base = "{p.name}", cases = 20 and a [vary] table (docs/campaigns.md), or a shipped '
            "campaign such as robustness with --cases",
        )  # fmt: skip
    data.setdefault("name", p.stem)
    return from_dict(data, where=p.parent)


def input_files(
    campaign: Campaign, source: str | os.PathLike | None, option: str = "CAMPAIGN"
) -> list[tuple[str, str]]:
    """Every file a campaign's runs read, as (what, path): its own file (``source``, where it came from one),
    its base scenario's file and the CSV references that base and [set] name. No output may be one."""
    files = []
    if source is not None:
        files.append((option, str(campaign_file(source))))
    if isinstance(campaign.base, str) and campaign.base not in builtin_names():
        files.append((f"{option}'s base", campaign.base))
    try:
        reference = scenario_data(campaign.base, [nested(campaign.fixed)], option="base")["reference"]
    except InputError:
        reference = {}
    for axis in ("yaw", "pitch"):
        f = (reference.get(axis) or {}).get("file")
        if isinstance(f, str) and f:
            files.append((f"reference.{axis}.file", f))
    return files


def with_cases(campaign: Campaign, cases: int | None, option: str = "--cases") -> Campaign:
    """``campaign`` with ``cases`` draws per grid point (None: its own): a shipped campaign shrunk for a
    quick try (its first draws: case i's draws do not depend on how many there are)."""
    if cases is None:
        return campaign
    if isinstance(cases, bool) or not isinstance(cases, int) or not 1 <= cases <= MAX_CASES:
        raise InputError(option, f"must be a whole number in 1..{MAX_CASES}; got {cases!r}")
    return dataclasses.replace(campaign, cases=cases)
