"""``smpid-mujoco tune CAMPAIGN.toml --fields F,... --budget N --out DIR``: the named fields of the campaign's
scenario chosen to maximise its success rate (then to lower its error integral), every evaluation the
campaign's runs as one batch of lanes, and the result reported on draws it was not tuned on.

The optimiser (``--optimizer``) is CMA-ES by default (N. Hansen, "The CMA evolution strategy: a
tutorial", arXiv:1604.00772, 2016; the ``cmaes`` package's ``CMA`` with box bounds), or scipy's
differential evolution (R. Storn, K. Price, "Differential evolution — a simple and efficient heuristic for
global optimization over continuous spaces", J. Global Optimization 11, 1997): both derivative-free, for
the piecewise-constant success rate a gradient cannot see, both drawing a whole generation of candidates at
a time, each candidate's runs one batch of lanes (a generation as one batch is no faster: the lanes cost per
lane-step). CMA-ES is the default because it reached as low or lower a training objective on the same
budget in 10 of the 12 task × controller pairs measured (docs/bench.md, scripts/optimizer_comparison.py).
The search is in the unit cube of the fields' ranges; fields whose bounds span more than a decade are
searched on a log scale. CMA-ES starts at the cube's centre (or at the base values: ``start``) with a step
of :data:`CMA_SIGMA` of each range; differential evolution's first generation is a Latin hypercube (with the
base values one of its candidates: ``start``). Seeded (``--seed``): the same command gives the same
candidates and the same result.

The objective of a candidate, minimised: (1 - success rate) + c / (1 + c) / (runs + 1), with c the mean
over the runs of both axes' integral of |error| (IAE; a run that diverges counts pi rad from then to its
end: :func:`run_iae`) — the cost term is worth less than one run's success, so
the success rate comes first. The candidates' values are laid over the campaign's ``[set]``, so they reach
the scenario before its draws, and the controller's model is what the base and [set] fix
(docs/campaigns.md).

More training campaigns (``--also FILE``, ``also=``) join every evaluation: each with its own base, [set],
draws and [success] rule, the named fields laid over each one's [set]; the success rate and the cost are
then over all their runs pooled (a design for several machines at once: a tuning can then not trade one
campaign's runs for another's unseen). Held-out: each at its own seed moved by the same offset.

DIR gets ``evaluations.jsonl`` (every candidate evaluated: its values, success, cost, objective — written as
it goes, so a stopped tuning started again with the same command reads back what it had and goes on from
there; a line that is not a whole record is left out), ``tune.json`` (what was asked, the base scenarios'
every field and the code's versions: a second tuning into DIR must be the same, as a resumed sweep),
``tuned.toml`` (the base scenario with [set] and the tuned values: it loads in ``simulate``) and
``report.md`` (success against evaluations, the tuned values, and the base and tuned values' success on
the training draws and on fresh draws of the held-out seed).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import check_value, dict_to_toml, field_rule, nested
from ..errors import InputError, OutputError
from ..outputs import Output, check_apart
from ..scenarios import controller_model, scenario_data
from ..schema import Scenario
from .report import rate_text
from .run import rows_of
from .spec import Campaign, check_controller_fields, input_files, load_campaign, with_cases

# the fields' defaults without bounds: a decade either side of the base value (a positive number)
DECADE = 10.0


@dataclass(frozen=True)
class Field:
    name: str
    low: float
    high: float
    base: float
    integer: bool = False  # a whole-number field (sensors.delay, plant.dac_bits): its values rounded

    @property
    def log(self) -> bool:
        """Searched on a log scale: bounds of one sign spanning more than a decade."""
        return self.low > 0.0 and self.high / self.low > DECADE

    def unit(self, value: float) -> float:
        """Where ``value`` sits in [0, 1] of the range (the inverse of :meth:`value`)."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (value - self.low) / (self.high - self.low)

    def value(self, u: float) -> float | int:
        """The field's value at u in [0, 1] of its range (the nearest whole number for an integer field)."""
        if self.log:
            v = float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        else:
            v = float(self.low + u * (self.high - self.low))
        return int(round(min(max(v, self.low), self.high))) if self.integer else v


def parse_fields(text: str, campaign: Campaign, option: str = "--fields") -> list[Field]:
    """``name[=low:high],...``: each a number of the campaign's scenario (base and [set]); without bounds, a
    decade either side of its (positive) base value. Each bound is checked against the field's own allowed
    range before anything runs (a candidate that breaks a rule between fields, an inertia no rigid body
    has, is a failed candidate: every one of its runs refused); an integer field takes whole-number bounds
    and its candidates are rounded."""
    if not isinstance(text, str):
        raise InputError(option, f"must be text, name[=low:high],...; got {type(text).__name__}")
    base = scenario_data(campaign.base, [nested(campaign.fixed)], option=option)
    fields = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        name, _, bounds = item.partition("=")
        name = name.strip()
        node = base
        for part in name.split("."):
            if not isinstance(node, dict) or part not in node:
                raise InputError(option, f"{name}: the campaign's scenario has no such field")
            node = node[part]
        if isinstance(node, bool) or not isinstance(node, int | float):
            raise InputError(option, f"{name}: only numbers can be tuned; it is {node!r}")
        try:
            hint, meta = field_rule(Scenario, name, base)
        except KeyError:
            raise InputError(option, f"{name}: the campaign's scenario has no such field") from None
        integer = hint is int
        value = float(node)
        if bounds:
            try:
                low, high = (float(b) for b in bounds.split(":"))
            except ValueError:
                raise InputError(option, f"{name}: bounds must be low:high, got {bounds!r}") from None
        elif value > 0.0:
            low, high = value / DECADE, value * DECADE
            if integer:
                low, high = float(max(math.floor(low), 0)), float(math.ceil(high))
        else:
            raise InputError(option, f"{name} = {value:g}: give its bounds as {name}=low:high")
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise InputError(option, f"{name}: bounds must be finite with low < high, got {low:g}:{high:g}")
        if integer and not (low.is_integer() and high.is_integer()):
            raise InputError(option, f"{name}: a whole-number field; give whole bounds, got {low:g}:{high:g}")
        for bound in (low, high):
            try:
                check_value(int(bound) if integer else bound, hint, name, meta)
            except InputError as exc:
                raise InputError(option, f"{name}={low:g}:{high:g}: the bound {bound:g} is outside the field's "
                                 f"range: {exc}") from None  # fmt: skip
        fields.append(Field(name, low, high, value, integer))
    if not fields:
        raise InputError(option, "name at least one field, e.g. controller.yaw.lam=1:50")
    if len({f.name for f in fields}) != len(fields):
        raise InputError(option, "a field is named twice")
    kinds = {base["controller"]["kind"], *campaign.grid.get("controller.kind", ())}
    choice = campaign.vary.get("controller.kind")
    kinds |= set(choice.args) if choice is not None else set()
    check_controller_fields(kinds, {option: [f.name for f in fields]})  # a field no controller reads: refused
    return fields


def evaluate(campaign: Campaign | list[Campaign], values: list[dict]) -> list[tuple[float, float]]:
    """(success rate, cost) of each candidate (a {field: value} dict laid over [set]) on the campaign's
    runs — or on the runs of several campaigns pooled — every candidate's runs as lanes of the same batches
    where they can be (run.rows_of)."""
    campaigns = campaign if isinstance(campaign, list | tuple) else [campaign]
    runs, owners = [], []
    for j, v in enumerate(values):
        for member in campaigns:
            c = dataclasses.replace(member, fixed={**member.fixed, **v})
            runs += [(c, k) for k in range(c.runs)]
            owners += [(j, _duration(c, member))] * c.runs
    rows = rows_of(runs, batch=True)  # a run whose scenario breaks a rule: refused, failed
    successes: list[list[bool]] = [[] for _ in values]
    iae: list[list[float]] = [[] for _ in values]
    for r, (j, duration) in zip(rows, owners):
        successes[j].append(bool(r["success"]))
        iae[j].append(run_iae(r, duration))
    return [(sum(s) / len(s), float(np.mean(e))) for s, e in zip(successes, iae)]


AX = ("yaw", "pitch")
TUNE_ENGINES = ("local", "dask")  # where the candidates' runs go: this process, or a Dask cluster
OPTIMIZERS = {"cma-es": "CMA-ES", "differential-evolution": "differential evolution"}  # --optimizer: its name
# CMA-ES's first step, a share of each field's range in the unit cube: Hansen's tutorial advises a quarter
# to a third of the domain for a first search; the value scripts/optimizer_comparison.py measured
CMA_SIGMA = 0.3


def run_iae(row: dict, duration: float) -> float:
    """A run's IAE of both axes as tune's cost and the bench's criterion count it: each axis's integral of
    |error| over what was run, plus pi rad held from where the run stopped (diverged, or refused: from 0) to
    ``duration`` — so a run that diverges early costs more than one that diverges late, and more than one
    that holds within pi rad throughout (a run's rows keep the IAE of its part before a divergence, which
    alone would reward diverging early)."""
    stopped = row.get("diverged_time")
    rest = 0.0 if stopped is None else max(duration - float(stopped), 0.0)
    total = 0.0
    for a in AX:
        v = row.get(f"{a}.iae")
        kept = v is not None and math.isfinite(v)
        total += (v if kept else 0.0) + math.pi * (rest if kept else duration)
    return total


def _duration(candidate: Campaign, member: Campaign) -> float:
    """The run length of a candidate's first run, or the campaign's where the candidate breaks a rule."""
    for c in (candidate, member):
        try:
            return c.scenario(0, 0)[0].run.duration
        except InputError:
            continue
    return 0.0


def objective(success: float, cost: float, runs: int) -> float:
    """Minimised (module docstring): the failure rate first, the cost a tie-break worth less than one run."""
    return (1.0 - success) + cost / (1.0 + cost) / (runs + 1)


@dataclass
class TuneResult:
    fields: list[Field]
    tuned: dict
    evaluations: list[dict]
    training: dict  # {"base": (success, cost), "tuned": ...}
    held_out: dict
    out: Path
    stopped: str = "cap"  # "plateau": the plateau rule stopped it; "cap": it ran its budget's generations


def _whole(value, option: str, *, none: bool = False) -> int | None:
    """A seed or a budget: a whole number >= 0 (None where ``none``), else an InputError naming ``option``."""
    if value is None and none:
        return None
    if isinstance(value, bool) or not isinstance(value, int) or value < 0:
        raise InputError(option, f"must be a whole number >= 0; got {value!r}")
    return value


OUTPUTS = ("tune.json", "evaluations.jsonl", "tuned.toml", "report.md")


def tune(
    campaign: Campaign | str | os.PathLike,
    fields: str | list[Field],
    budget: int,
    out: str | os.PathLike,
    *,
    seed: int = 0,
    held_out_seed: int | None = None,
    quiet: bool = False,
    also: tuple = (),
    cases: int | None = None,
    start: bool = True,
    plateau: tuple[float, int, int] | None = None,
    engine: str = "local",
    address: str | None = None,
    workers: int | None = None,
    optimizer: str = "cma-es",
) -> TuneResult:
    """Tune ``fields`` of ``campaign`` (and of the ``also`` campaigns, their runs pooled with its) with at
    most ``budget`` runs (module docstring) into ``out``. Everything is checked before the first run: the
    arguments, each field's bounds, that no output is an input, that no pooled campaign is another's twin
    and that no training draws are held-out draws; DIR is another tuning's (refused) unless it was made
    by the same command on the same base scenario with the same code. ``cases``: draws per grid point of
    every campaign in place of their own (a quick try). ``start``: the base values are one of the first
    generation's candidates (False: the first generation is the Latin hypercube alone — no privileged
    start, as the bench tunes). ``plateau`` (eps, G, after): from generation ``after`` on, stop once the
    best objective so far has improved by less than eps over the last G generations (else the budget is
    the cap); TuneResult.stopped says which. ``engine`` "local": each candidate's runs one batch of lanes in
    this process; "dask": a generation's candidates as tasks of a Dask cluster (the scheduler at
    ``address``, or a local cluster of ``workers`` processes), each one batch of lanes on a worker — the
    same evaluations, so the same tuning (a candidate's runs depend on it and the draws alone).
    ``optimizer``: "cma-es" or "differential-evolution" (module docstring)."""
    from .sweep import resolved, versions

    budget, seed = _whole(budget, "--budget"), _whole(seed, "--seed")
    if optimizer not in OPTIMIZERS:
        raise InputError("--optimizer", f"must be one of {', '.join(OPTIMIZERS)}; got {optimizer!r}")
    try:
        __import__("cmaes" if optimizer == "cma-es" else "scipy.optimize")
    except ImportError as exc:
        raise InputError("--optimizer", f"{OPTIMIZERS[optimizer]} needs {exc.name}: pip install "
                         "'smpid-mujoco[campaign]'") from None  # fmt: skip
    if engine not in TUNE_ENGINES:
        raise InputError("--engine", f"must be one of {', '.join(TUNE_ENGINES)}; got {engine!r}")
    if engine != "dask" and (address is not None or workers is not None):
        raise InputError("--address" if address is not None else "--workers", "is the Dask cluster's: give it "
                         "with --engine dask")  # fmt: skip
    workers = _whole(workers, "--workers", none=True)
    if workers is not None and workers < 1:
        raise InputError("--workers", f"must be a whole number >= 1; got {workers}")
    if address is not None:
        from .engines import check_address

        address = check_address(address)
    held_out_seed = _whole(held_out_seed, "--held-out-seed", none=True)
    if not isinstance(out, str | os.PathLike):
        raise InputError("--out", f"must be a directory path; got {type(out).__name__}")
    if isinstance(also, str | os.PathLike | Campaign):
        also = (also,)
    source = None if isinstance(campaign, Campaign) else campaign
    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    campaign = with_cases(campaign, cases)
    others, reads = [], input_files(campaign, source)
    for c in also:
        other = with_cases(c if isinstance(c, Campaign) else load_campaign(c, option="--also"), cases)
        others.append(other)
        reads += input_files(other, None if isinstance(c, Campaign) else c, option=f"--also {other.name}")
    if isinstance(fields, str):
        fields = parse_fields(fields, campaign)
    for c, other in zip(also, others):  # every field is a number of each campaign's scenario
        named = c if isinstance(c, Campaign) else os.fspath(c)
        text = ",".join(f"{f.name}={f.low!r}:{f.high!r}" for f in fields)
        parse_fields(text, other, option=f"--also {named if isinstance(named, str) else other.name}")
    pooled = [campaign, *others]
    records = [resolved(c) for c in pooled]  # what decides each one's runs: twins are the same campaign
    for i, a in enumerate(records):
        for j in range(i):
            if a == records[j]:
                raise InputError("--also", f"campaign {pooled[i].name} is campaign {pooled[j].name} again: its runs "
                                 "would be pooled twice")  # fmt: skip
    from .engines import not_lanes

    reason = next((r for r in map(not_lanes, pooled) if r), None)
    if reason and not quiet:  # said before it starts, never a silent fallback
        print(f"smpid-mujoco: {reason.replace('on the process pool', 'in this process')}", file=sys.stderr)
    runs = sum(c.runs for c in pooled)
    d = len(fields)
    per_generation = max(5, 3 * d)  # candidates per generation
    generations = budget // runs // per_generation
    if generations < 2:
        raise InputError(
            "--budget",
            f"= {budget} runs is fewer than two generations of {per_generation} candidates × the campaigns' {runs} "
            f"runs; allowed: >= {2 * per_generation * runs} (or fewer cases)",
        )
    held_out_seed = campaign.seed + 1 if held_out_seed is None else held_out_seed
    offset = held_out_seed - campaign.seed
    if offset == 0:
        raise InputError("--held-out-seed", f"must differ from the campaign's seed {campaign.seed}")
    training, held = [c.seed for c in pooled], [c.seed + offset for c in pooled]
    if min(held) < 0:
        raise InputError("--held-out-seed", f"moves campaign {pooled[held.index(min(held))].name}'s seed below 0")
    shared = sorted(set(training) & set(held))
    if shared:
        raise InputError(
            "--held-out-seed" if not others else "--also",
            f"the held-out draws (seeds {', '.join(map(str, held))}) would include training draws (seeds "
            f"{', '.join(map(str, training))}): seed {shared[0]} is both; give the campaigns seeds apart",
        )
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    check_apart("--out", [out / name for name in OUTPUTS], reads)
    log = out / "evaluations.jsonl"
    if log.exists() and not log.is_file():
        raise InputError("--out", f"{log} is not a regular file; tune appends its evaluations there")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError("--out", f"cannot make {out}: {exc.strerror}") from None
    reserved = {name: Output(out / name, "--out") for name in ("tuned.toml", "report.md")}  # checked now
    asked = {"campaign": campaign.to_toml_dict(), "fields": [dataclasses.asdict(f) for f in fields],
             "budget": budget, "seed": seed, "held_out_seed": held_out_seed,
             "base_scenario": records[0]["base_scenario"], "versions": versions(), "optimizer": optimizer}  # fmt: skip
    if others:  # (absent without: an earlier tuning's directory still resumes)
        asked["also"] = [c.to_toml_dict() for c in others]
        asked["also_base_scenarios"] = [r["base_scenario"] for r in records[1:]]
    if not start:
        asked["start"] = False
    if plateau is not None:
        eps, last, after = plateau
        if not (isinstance(eps, int | float) and eps >= 0 and isinstance(last, int) and last >= 1
                and isinstance(after, int) and after >= 0):  # fmt: skip
            raise InputError("plateau", f"must be (eps >= 0, generations >= 1, after >= 0); got {plateau!r}")
        asked["plateau"] = [float(eps), last, after]
    try:
        check_asked(out / "tune.json", asked)
        known = _read_log(log)
        from .engines import dask_client

        with dask_client(workers, address) if engine == "dask" else contextlib.nullcontext() as client:
            return _tune(campaign, pooled, fields, budget, out, seed, held_out_seed, quiet, runs, per_generation,
                         generations, known, reserved, optimizer, start, plateau, client)  # fmt: skip
    finally:
        for r in reserved.values():
            r.discard()


def _tune(campaign, pooled, fields, budget, out, seed, held_out_seed, quiet, runs, per_generation, generations,
          known, reserved, optimizer, start=True, plateau=None, client=None) -> TuneResult:  # fmt: skip
    log = out / "evaluations.jsonl"
    d = len(fields)

    def values_of(u) -> dict:
        return {f.name: f.value(float(x)) for f, x in zip(fields, u)}

    evaluations: list[dict] = []
    bar = None
    if not quiet:
        from tqdm import tqdm

        bar = tqdm(total=generations * per_generation * runs, unit="run", desc="tune", leave=False)

    def f(U: np.ndarray) -> np.ndarray:
        U = np.atleast_2d(U.T).T if U.ndim == 1 else U
        candidates = [values_of(U[:, j]) for j in range(U.shape[1])]
        keys = [json.dumps([candidate[k] for k in candidate]) for candidate in candidates]
        todo = {}
        for c, k in zip(candidates, keys):
            if k not in known:
                todo.setdefault(k, c)  # (two candidates rounded to one integer: evaluated once)
        fresh = {}
        # one candidate at a time: its runs are one batch, the bar moves per candidate (a whole generation as
        # one batch is no faster: 0.94x, scripts/bench_benchmark.py — the lanes' cost is per lane-step); on
        # a Dask cluster each candidate is a task, the generation's at once
        if client is not None:
            from .engines import dask_calls

            done = dask_calls([(k, evaluate, (pooled, [c])) for k, c in todo.items()], key="tune", client=client)
        else:
            done = ((k, evaluate(pooled, [c])) for k, c in todo.items())
        for k, scores_of_one in done:
            fresh[k] = scores_of_one[0]
            if bar is not None:
                bar.update(runs)
        scores = []
        try:
            with open(log, "a") as fh:
                for candidate, key in zip(candidates, keys):
                    if key not in known:
                        success, cost = fresh[key]
                        known[key] = {"values": candidate, "success": success, "cost": cost,
                                      "objective": objective(success, cost, runs)}  # fmt: skip
                        fh.write(json.dumps(known[key]) + "\n")
                    evaluations.append(known[key])
                    scores.append(known[key]["objective"])
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as exc:
            raise OutputError("--out", f"cannot write {log}: {exc.strerror}; the evaluations before are kept") from None
        if bar is not None:
            bar.update(runs * (len(candidates) - len(todo)))
        return np.array(scores)

    # the base values are one of the first generation's candidates (where inside the bounds): the tuned
    # values are then never worse than the base on the training draws
    inside = all(fl.low <= fl.base <= fl.high for fl in fields)
    x0 = [fl.unit(fl.base) for fl in fields] if inside and start else None
    best: list[float] = []  # the best objective so far after each generation past the first

    def stop(best_so_far: float) -> bool:
        best.append(best_so_far)
        return plateau is not None and len(best) >= plateau[2] and plateaued(best, plateau[0], plateau[1])

    try:
        search = _cma_es if optimizer == "cma-es" else _differential_evolution
        ran = search(f, d, per_generation, generations, seed, x0, stop)
    finally:
        if bar is not None:
            bar.close()
    stopped = "plateau" if ran < generations else "cap"
    tuned = best_of(evaluations)  # the best evaluated (DE's own best is among them)
    base_values = {fl.name: fl.base for fl in fields}
    fresh_draws = [dataclasses.replace(c, seed=c.seed + held_out_seed - campaign.seed) for c in pooled]
    training = dict(zip(("base", "tuned"), evaluate(pooled, [base_values, tuned])))
    held_out = dict(zip(("base", "tuned"), evaluate(fresh_draws, [base_values, tuned])))
    reserved["tuned.toml"].write_text(_tuned_toml(campaign, tuned))
    res = TuneResult(fields, tuned, evaluations, training, held_out, out, stopped)
    reserved["report.md"].write_text(report(res, pooled, held_out_seed, per_generation, ran, optimizer))
    return res


def _differential_evolution(f, d, per_generation, generations, seed, x0, stop) -> int:
    """scipy's differential evolution over the unit cube: ``f`` maps a (d, n) array of candidates to their n
    objectives, a generation a call; ``stop(best so far)`` after each generation past the first says whether
    to stop there. The generations run."""
    from scipy.optimize import differential_evolution

    result = differential_evolution(
        f, [(0.0, 1.0)] * d, popsize=max(1, per_generation // d), maxiter=generations - 1, rng=seed,
        vectorized=True, updating="deferred", polish=False, tol=0.0, init="latinhypercube", x0=x0,
        callback=lambda intermediate_result: stop(float(intermediate_result.fun)),
    )  # fmt: skip
    return result.nit + 1


def _cma_es(f, d, per_generation, generations, seed, x0, stop) -> int:
    """CMA-ES (``cmaes.CMA``, bounded to the unit cube) as :func:`_differential_evolution` is called: the mean
    starts at the cube's centre, or at ``x0`` (then the first generation's first candidate is ``x0`` itself:
    the mean, so that telling it biases nothing); per_generation candidates a generation."""
    from cmaes import CMA

    mean = np.full(d, 0.5) if x0 is None else np.array(x0, dtype=float)
    opt = CMA(mean=mean.copy(), sigma=CMA_SIGMA, bounds=np.array([[0.0, 1.0]] * d), seed=seed,
              population_size=per_generation)  # fmt: skip
    best = math.inf
    for g in range(generations):
        xs = [opt.ask() for _ in range(per_generation)]
        if g == 0 and x0 is not None:
            xs[0] = mean
        scores = f(np.array(xs).T)
        opt.tell([(x, float(v)) for x, v in zip(xs, scores)])
        best = min(best, float(np.min(scores)))
        if g > 0 and stop(best):
            return g + 1
    return generations


def plateaued(best: list[float], eps: float, last: int) -> bool:
    """The plateau rule on the best objective so far after each generation: it improved by less than
    ``eps`` over the last ``last`` generations — and some candidate has succeeded on some run (an
    objective below 1): a search in which nothing has succeeded yet is not on a plateau, it has not begun."""
    return len(best) > last and best[-1] < 1.0 and best[-1 - last] - best[-1] < eps


def check_asked(path: Path, asked: dict, what: str = "tuning") -> None:
    """A tuning (or a bench: ``what``) resumed into DIR must be the same one (its records would answer
    another question): ``path`` holds what was asked; written here the first time."""
    text = json.dumps(asked, sort_keys=True, indent=1, default=str)
    if path.exists():
        try:
            previous = json.loads(path.read_text())
        except (OSError, ValueError) as exc:
            raise InputError("--out", f"{path} cannot be read as a {what}'s record ({exc}); remove {path.parent} "
                             "to start over, or give another directory") from None  # fmt: skip
        if previous != json.loads(text):
            differs = sorted(k for k in set(previous) | set(asked) if previous.get(k) != json.loads(text).get(k))
            raise InputError("--out", f"{path.parent} holds another {what} ({', '.join(differs)} differ: see its "
                             f"{path.name}); give another directory, or remove it to start over")  # fmt: skip
        return
    _write(path, text)


def best_of(evaluations) -> dict:
    """The values of the evaluation with the lowest objective (the first such, in the order evaluated): what
    a tuning chose. ``tuned_values(DIR)`` reads it back from a tuning's directory."""
    return min(evaluations, key=lambda e: e["objective"])["values"]


def tuned_values(out: str | os.PathLike) -> dict:
    """The values a tuning into ``out`` chose, from its ``evaluations.jsonl`` (in the order written)."""
    return best_of(_read_log(Path(out) / "evaluations.jsonl").values())


def _read_log(path: Path) -> dict:
    """The evaluations a stopped tuning had made, by their values. A line that is not a whole record (a
    torn last line, a line edited by hand) is left out: its candidate is evaluated again."""
    known = {}
    if path.exists():
        try:
            text = path.read_text(errors="replace")
        except OSError as exc:
            raise InputError("--out", f"cannot read {path}: {exc.strerror}") from None
        for line in text.splitlines():
            try:
                e = json.loads(line)
            except ValueError:
                continue
            if _whole_record(e):
                known[json.dumps(list(e["values"].values()))] = e
    return known


def _whole_record(e) -> bool:
    """An evaluation as tune writes it: its values (numbers by field) and its success, cost and objective."""

    def number(v) -> bool:
        return not isinstance(v, bool) and isinstance(v, int | float) and math.isfinite(v)

    return (
        isinstance(e, dict) and isinstance(e.get("values"), dict) and bool(e["values"])
        and all(number(v) for v in e["values"].values())
        and all(number(e.get(k)) for k in ("success", "cost", "objective"))
    )  # fmt: skip


def _write(path: Path, text: str) -> None:
    Output(path, "--out").write_text(text)  # atomic: the old file or the new one (outputs.Output)


def _tuned_toml(campaign: Campaign, tuned: dict) -> str:
    """The base scenario with [set] and the tuned values; [controller.model] left out where it is what
    loading resolves anyway (the plant's), so that the file's [params] keep deciding it."""
    data = scenario_data(campaign.base, [nested(campaign.fixed), nested(tuned)], option="tuned")
    if controller_model({**data}, None) == data["controller"]["model"]:
        del data["controller"]["model"]
    head = f"# {data['name']} tuned by smpid-mujoco tune: {', '.join(f'{k} = {v:.6g}' for k, v in tuned.items())}\n"
    return head + dict_to_toml(data)


def report(r: TuneResult, pooled: list[Campaign], held_out_seed: int, per_generation: int, generations: int,
           optimizer: str) -> str:  # fmt: skip
    campaign, runs = pooled[0], sum(c.runs for c in pooled)
    also = "".join(f", with campaign {c.name}'s {c.runs} runs (seed {c.seed}) pooled" for c in pooled[1:])

    def seeds(offset: int) -> str:  # each pooled campaign's seed, moved by offset
        return ("s " if len(pooled) > 1 else " ") + ", ".join(str(c.seed + offset) for c in pooled)

    lines = [
        f"# Tuning of campaign {campaign.name}",
        "",
        f"Base scenario `{campaign.base if isinstance(campaign.base, str) else campaign.base.name}`, {runs} runs "
        f"per evaluation (seed {campaign.seed}{also}); {OPTIMIZERS[optimizer]}, {per_generation} candidates × "
        f"{generations} generations = {len(r.evaluations)} evaluations, {len(r.evaluations) * runs} runs"
        + (" (stopped on the plateau rule)." if r.stopped == "plateau" else "."),
        "",
        "| field | base | tuned | bounds |",
        "|---|---|---|---|",
        *(
            f"| `{f.name}` | {f.base:.6g} | {r.tuned[f.name]:.6g} | {f.low:g} … {f.high:g}{' (log)' if f.log else ''} |"
            for f in r.fields
        ),  # fmt: skip
        "",
        f"| values | training draws (seed{seeds(0)}) | held-out draws (seed{seeds(held_out_seed - campaign.seed)}) |",
        "|---|---|---|",
        f"| base | {rate_text(r.training['base'][0], runs)} | {rate_text(r.held_out['base'][0], runs)} |",
        f"| tuned | {rate_text(r.training['tuned'][0], runs)} | {rate_text(r.held_out['tuned'][0], runs)} |",
        "",
        "Success (95 % Wilson interval) by the campaign's [success] rule. Best success so far against evaluations:",
        "",
        "| evaluations | best success |",
        "|---|---|",
    ]
    best = 0.0
    for k, e in enumerate(r.evaluations, 1):
        best = max(best, e["success"])
        if k % per_generation == 0 or k == len(r.evaluations):
            lines.append(f"| {k} | {100 * best:.1f} % |")
    return "\n".join(lines) + "\n"
