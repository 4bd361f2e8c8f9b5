"""``smpid-mujoco tune CAMPAIGN.toml --fields F,... --budget N --out DIR``: the named fields of the campaign's
scenario chosen to maximise its success rate (then to lower its error integral), every evaluation the
campaign's runs as one batch of lanes, and the result reported on draws it was not tuned on.

The optimiser is scipy's differential evolution (R. Storn, K. Price, "Differential evolution — a simple and
efficient heuristic for global optimization over continuous spaces", J. Global Optimization 11, 1997):
derivative-free, for the piecewise-constant success rate a gradient cannot see; a whole generation is one
call (``vectorized``), so a generation's candidates × the campaign's runs are lanes of one batch. Fields
whose bounds span more than a decade are searched on a log scale. Seeded (``--seed``): the same command
gives the same candidates and the same result.

The objective of a candidate, minimised: (1 - success rate) + c / (1 + c) / (runs + 1), with c the mean of
both axes' integral of |error| (IAE) over the runs — the cost term is worth less than one run's success, so
the success rate comes first. The candidates' values are laid over the campaign's ``[set]``, so they reach
the scenario before its draws, and the controller's model is what the base and [set] fix
(docs/campaigns.md).

More training campaigns (``--also FILE``, ``also=``) join every evaluation: each with its own base, [set],
draws and [success] rule, the named fields laid over each one's [set]; the success rate and the cost are
then over all their runs pooled (a design for several machines at once: a tuning can then not trade one
campaign's runs for another's unseen). Held-out: each at its own seed moved by the same offset.

DIR gets ``evaluations.jsonl`` (every candidate evaluated: its values, success, cost, objective — written as
it goes, so a stopped tuning started again with the same command reads back what it had and goes on from
there), ``tune.json`` (what was asked: a second tuning into DIR must ask the same), ``tuned.toml`` (the base
scenario with [set] and the tuned values: it loads in ``simulate``) and ``report.md`` (success against
evaluations, the tuned values, and the base and tuned values' success on the training draws and on fresh
draws of the held-out seed).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..config import dict_to_toml, nested
from ..errors import InputError
from ..outputs import Output
from ..scenarios import controller_model, scenario_data
from .report import rate_text
from .run import run_rows
from .spec import Campaign, load_campaign

# the fields' defaults without bounds: a decade either side of the base value (a positive number)
DECADE = 10.0


@dataclass(frozen=True)
class Field:
    name: str
    low: float
    high: float
    base: float

    @property
    def log(self) -> bool:
        """Searched on a log scale: bounds of one sign spanning more than a decade."""
        return self.low > 0.0 and self.high / self.low > DECADE

    def unit(self, value: float) -> float:
        """Where ``value`` sits in [0, 1] of the range (the inverse of :meth:`value`)."""
        if self.log:
            return (math.log(value) - math.log(self.low)) / (math.log(self.high) - math.log(self.low))
        return (value - self.low) / (self.high - self.low)

    def value(self, u: float) -> float:
        """The field's value at u in [0, 1] of its range."""
        if self.log:
            return float(math.exp(math.log(self.low) + u * (math.log(self.high) - math.log(self.low))))
        return float(self.low + u * (self.high - self.low))


def parse_fields(text: str, campaign: Campaign) -> list[Field]:
    """``name[=low:high],...``: each a number of the campaign's scenario (base and [set]); without bounds, a
    decade either side of its (positive) base value."""
    base = scenario_data(campaign.base, [nested(campaign.fixed)], option="--fields")
    fields = []
    for item in (t.strip() for t in text.split(",")):
        if not item:
            continue
        name, _, bounds = item.partition("=")
        name = name.strip()
        node = base
        for part in name.split("."):
            if not isinstance(node, dict) or part not in node:
                raise InputError("--fields", f"{name}: the campaign's scenario has no such field")
            node = node[part]
        if isinstance(node, bool) or not isinstance(node, int | float):
            raise InputError("--fields", f"{name}: only numbers can be tuned; it is {node!r}")
        value = float(node)
        if bounds:
            try:
                low, high = (float(b) for b in bounds.split(":"))
            except ValueError:
                raise InputError("--fields", f"{name}: bounds must be low:high, got {bounds!r}") from None
        elif value > 0.0:
            low, high = value / DECADE, value * DECADE
        else:
            raise InputError("--fields", f"{name} = {value:g}: give its bounds as {name}=low:high")
        if not (math.isfinite(low) and math.isfinite(high) and low < high):
            raise InputError("--fields", f"{name}: bounds must be finite with low < high, got {low:g}:{high:g}")
        fields.append(Field(name, low, high, value))
    if not fields:
        raise InputError("--fields", "name at least one field, e.g. controller.yaw.lam=1:50")
    if len({f.name for f in fields}) != len(fields):
        raise InputError("--fields", "a field is named twice")
    return fields


def evaluate(campaign: Campaign | list[Campaign], values: list[dict]) -> list[tuple[float, float]]:
    """(success rate, cost) of each candidate (a {field: value} dict laid over [set]) on the campaign's
    runs — or on the runs of several campaigns pooled — all candidates' runs as lanes where they can be
    (run.run_rows)."""
    campaigns = campaign if isinstance(campaign, list | tuple) else [campaign]
    out = []
    for v in values:
        successes, iae = [], []
        for member in campaigns:
            c = dataclasses.replace(member, fixed={**member.fixed, **v})
            rows = run_rows(c, range(c.runs), batch=True)
            successes += [bool(r["success"]) for r in rows]
            worst = c.scenario(0, 0)[0].run.duration * math.pi  # the IAE of a run that has none (diverged early)
            iae += [
                sum(
                    worst if r.get(f"{a}.iae") is None or not math.isfinite(r[f"{a}.iae"]) else r[f"{a}.iae"]
                    for a in AX
                )  # fmt: skip
                for r in rows
            ]
        out.append((sum(successes) / len(successes), float(np.mean(iae))))
    return out


AX = ("yaw", "pitch")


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
) -> TuneResult:
    """Tune ``fields`` of ``campaign`` (and of the ``also`` campaigns, their runs pooled with its) with at
    most ``budget`` runs (module docstring) into ``out``."""
    from scipy.optimize import differential_evolution

    if not isinstance(campaign, Campaign):
        campaign = load_campaign(campaign)
    others = [c if isinstance(c, Campaign) else load_campaign(c) for c in also]
    if isinstance(fields, str):
        fields = parse_fields(fields, campaign)
    for other in others:  # every field is a number of each campaign's scenario
        parse_fields(",".join(f"{f.name}={f.low!r}:{f.high!r}" for f in fields), other)
    pooled = [campaign, *others]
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
    if held_out_seed == campaign.seed:
        raise InputError("--held-out-seed", f"must differ from the campaign's seed {campaign.seed}")
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise InputError("--out", f"{out} is not a directory")
    out.mkdir(parents=True, exist_ok=True)
    asked = {"campaign": campaign.to_toml_dict(), "fields": [dataclasses.asdict(f) for f in fields],
             "budget": budget, "seed": seed, "held_out_seed": held_out_seed}  # fmt: skip
    if others:  # (absent without: an earlier tuning's directory still resumes)
        asked["also"] = [c.to_toml_dict() for c in others]
    _check_asked(out / "tune.json", asked)
    log = out / "evaluations.jsonl"
    known = _read_log(log)

    def values_of(u) -> dict:
        return {f.name: f.value(float(x)) for f, x in zip(fields, u)}

    evaluations: list[dict] = []
    bar = None
    if not quiet:
        from tqdm import tqdm

        bar = tqdm(total=generations * per_generation, unit="candidate", desc="tune", leave=False)

    def f(U: np.ndarray) -> np.ndarray:
        U = np.atleast_2d(U.T).T if U.ndim == 1 else U
        candidates = [values_of(U[:, j]) for j in range(U.shape[1])]
        keys = [json.dumps([candidate[k] for k in candidate]) for candidate in candidates]
        todo = [c for c, k in zip(candidates, keys) if k not in known]
        fresh = dict(zip((json.dumps(list(c.values())) for c in todo), evaluate(pooled, todo)))
        scores = []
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
        if bar is not None:
            bar.update(len(candidates))
        return np.array(scores)

    # the base values are one of the first generation's candidates (where inside the bounds): the tuned
    # values are then never worse than the base on the training draws
    inside = all(fl.low <= fl.base <= fl.high for fl in fields)
    x0 = [fl.unit(fl.base) for fl in fields] if inside else None
    try:
        result = differential_evolution(
            f, [(0.0, 1.0)] * d, popsize=max(1, per_generation // d), maxiter=generations - 1, rng=seed,
            vectorized=True, updating="deferred", polish=False, tol=0.0, init="latinhypercube", x0=x0,
        )  # fmt: skip
    finally:
        if bar is not None:
            bar.close()
    tuned = best_of(evaluations)  # the best evaluated (DE's own best is among them)
    base_values = {fl.name: fl.base for fl in fields}
    fresh_draws = [dataclasses.replace(c, seed=c.seed + held_out_seed - campaign.seed) for c in pooled]
    training = dict(zip(("base", "tuned"), evaluate(pooled, [base_values, tuned])))
    held_out = dict(zip(("base", "tuned"), evaluate(fresh_draws, [base_values, tuned])))
    _write(out / "tuned.toml", _tuned_toml(campaign, tuned))
    res = TuneResult(fields, tuned, evaluations, training, held_out, out)
    _write(out / "report.md", report(res, pooled, held_out_seed, per_generation, result.nit))
    return res


def _check_asked(path: Path, asked: dict) -> None:
    """A tuning resumed into DIR must be the same tuning (its evaluations would answer another question)."""
    text = json.dumps(asked, sort_keys=True, indent=1)
    if path.exists():
        if path.read_text() != text:
            raise InputError("--out", f"{path.parent} holds another tuning (see its tune.json); give another directory")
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
    """The evaluations a stopped tuning had made, by their values (a torn last line is left out)."""
    known = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                e = json.loads(line)
            except json.JSONDecodeError:
                continue
            known[json.dumps(list(e["values"].values()))] = e
    return known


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


def report(r: TuneResult, pooled: list[Campaign], held_out_seed: int, per_generation: int, generations: int) -> str:
    campaign, runs = pooled[0], sum(c.runs for c in pooled)
    also = "".join(f", with campaign {c.name}'s {c.runs} runs (seed {c.seed}) pooled" for c in pooled[1:])

    def seeds(offset: int) -> str:  # each pooled campaign's seed, moved by offset
        return ("s " if len(pooled) > 1 else " ") + ", ".join(str(c.seed + offset) for c in pooled)

    lines = [
        f"# Tuning of campaign {campaign.name}",
        "",
        f"Base scenario `{campaign.base if isinstance(campaign.base, str) else campaign.base.name}`, {runs} runs "
        f"per evaluation (seed {campaign.seed}{also}); differential evolution, {per_generation} candidates × "
        f"{generations + 1} generations = {len(r.evaluations)} evaluations, {len(r.evaluations) * runs} runs.",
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
