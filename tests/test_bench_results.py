"""results/bench (``make bench-short``) as the docs quote it: its leaderboard is the code's over its judged
records, a judged rate recomputes on fewer of the same fresh draws (on the analytic plants and, for one
controller, on MuJoCo), and each comparative sentence of docs/campaigns.md holds on the records."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from smpid_mujoco.bench import judge, judged_path
from smpid_mujoco.bench.leaderboard import leaderboard
from smpid_mujoco.bench.tasks import MODEL_NAMES
from smpid_mujoco.campaign.report import wilson

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "results" / "bench"
OUT_DE = ROOT / "results" / "bench-de"  # make bench-short-de: the same bench by differential evolution


def records(out: Path = OUT) -> tuple[dict, dict, dict]:
    """(bench.json, {task: {controller: each seed's record}}, {task: {controller: its MuJoCo record}})."""
    asked = json.loads((out / "bench.json").read_text())
    results = {t: {k: [json.loads(judged_path(out, t, k, s).read_text()) for s in range(asked["seeds"])]
                   for k in asked["controllers"]} for t in asked["tasks"]}  # fmt: skip
    mujoco = {t: {k: json.loads(judged_path(out, t, k).read_text()) for k in asked["controllers"]}
              for t in asked["tasks"]}  # fmt: skip
    return asked, results, mujoco


@pytest.mark.parametrize("out, optimizer", [(OUT, "cma-es"), (OUT_DE, "differential-evolution")])
def test_the_leaderboard_is_the_codes_over_its_records(out, optimizer):
    asked, results, mujoco = records(out)
    assert asked["optimizer"] == optimizer
    assert (out / "leaderboard.md").read_text() == leaderboard(results, asked, mujoco)
    assert asked["seeds"] >= 3 and asked["mujoco_cases"] >= 1  # the protocol's floor: three seeds
    for by_controller in results.values():
        for judged in by_controller.values():
            for j in judged:  # each tuning ran to the plateau rule or to the cap, within the budget
                assert j["stopped"] in ("plateau", "cap") and j["runs"] <= asked["budget"]
                assert j["runs"] == len(j["best_objective"]) * j["runs_per_evaluation"]
                assert all(a >= b for a, b in zip(j["best_objective"], j["best_objective"][1:]))


@pytest.mark.parametrize("task, kind", [("steps", "pid"), ("tracking", "smpid"), ("disturbance", "super-twisting")])
def test_a_judged_rate_recomputes_on_fewer_of_the_same_fresh_draws(task, kind):
    """Seed 0's tuned values judged on the first 4 of the same fresh draws per model: a subset of the
    record's runs, so its successes are at most the record's and its failures too — and the record's rate
    lies in the subset's 95 % interval."""
    asked, results, _ = records()
    record = results[task][kind][0]
    n = asked["held_out_cases"] * len(MODEL_NAMES)
    k = round(record["held_out"]["success"] * n / 100)
    few = judge(task, kind, record["tuned"], 4)
    m = few["runs"]
    j = round(few["success"] * m / 100)
    assert m == 4 * len(MODEL_NAMES) and record["held_out"]["runs"] == n
    assert j <= k and m - j <= n - k
    lo, hi = wilson(j, m)
    assert lo <= k / n <= hi


@pytest.mark.slow
def test_the_mujoco_column_recomputes():
    """The final column of steps' PID, judged again on each model's MuJoCo form: the same numbers."""
    asked, results, mujoco = records()
    record = mujoco["steps"]["pid"]
    assert record["tuned"] == results["steps"]["pid"][record["seed"]]["tuned"]
    again = judge("steps", "pid", record["tuned"], asked["mujoco_cases"], plant="mujoco")
    assert again == pytest.approx(record["held_out"])


def verdict_table(results: dict, mujoco: dict) -> list[str]:
    """docs/campaigns.md's table of the benchmark: per controller, its overall mean held-out success, each
    task's median over the seeds [range] and the MuJoCo column's success per task, in the overall order."""
    from smpid_mujoco.bench.leaderboard import cell, overall, spread

    tasks = list(results)
    lines = ["| controller | mean over the tasks [%] | " + " | ".join(f"{t} [%]" for t in tasks)
             + " | MuJoCo, per task [%] |", "|---|---|" + "---|" * len(tasks) + "---|"]  # fmt: skip
    for k, mean, _ in overall(results):
        cells = [cell(*spread(results[t][k], "success"), "%") for t in tasks]
        again = ", ".join(f"{mujoco[t][k]['held_out']['success']:.0f}" for t in tasks)
        lines.append(f"| `{k}` | {mean:.1f} | " + " | ".join(cells) + f" | {again} |")
    return lines


def rate(judged: list[dict], criterion: str = "success") -> tuple[int, int]:
    """(successes, runs) of the seeds' median held-out rate (a median of three is one seed's rate)."""
    from smpid_mujoco.bench.leaderboard import spread

    n = judged[0]["held_out"]["runs"]
    return round(spread(judged, criterion)[0] * n / 100), n


def apart(a: list[dict], b: list[dict]) -> bool:
    """Whether two controllers' median held-out rates are told apart: their 95 % Wilson intervals do not
    overlap (the measure's resolution at 48 runs a task: about +-14 points)."""
    (lo_a, hi_a), (lo_b, hi_b) = wilson(*rate(a)), wilson(*rate(b))
    return hi_a < lo_b or hi_b < lo_a


def pct(judged: list[dict]) -> str:
    k, n = rate(judged)
    return f"{100 * k / n:.0f}"


WORDS = {1: "one", 2: "two", 3: "three", 4: "four", 6: "six", 9: "nine"}


def verdicts(results: dict, mujoco: dict) -> list[str]:
    """docs/campaigns.md's sentences on the benchmark, each computed from the records and worded by what
    they show (asserted here: a sentence's wording is chosen by the same numbers it quotes)."""
    from smpid_mujoco.bench.leaderboard import overall, spread

    tasks = list(results)
    first = results[tasks[0]]
    runs = next(iter(first.values()))[0]["held_out"]["runs"]  # a task's held-out runs
    seeds = len(next(iter(first.values())))
    ranked = overall(results)
    out = []
    best_mean = ranked[0][1]
    tied = any(f"{x[1]:.1f}" == f"{y[1]:.1f}" for x, y in zip(ranked, ranked[1:]))
    out.append("Ranked by the mean held-out success over the four tasks"
               + (" (equal means ordered by the mean rank by IAE)" if tied else "") + ": "
               + ", ".join(f"`{k}` {m:.1f} %" for k, m, _ in ranked)
               + (" — none reaches half of the runs." if best_mean < 50 else "."))  # fmt: skip
    tops = []
    for t in tasks:
        top = max(spread(results[t][k], "success")[0] for k in results[t])
        names = [k for k in results[t] if spread(results[t][k], "success")[0] == top]
        tops.append(f"{t} " + " and ".join(f"`{k}`" for k in names) + f" ({top:.0f} %)")
    out.append("The highest median per task: " + ", ".join(tops) + ".")
    for a, b, what in (("smpid", "pid", "Against a PID tuned by the same protocol, on these tasks, the paper's "
                        "law (`smpid`)"),
                       ("smpid", "fixed-gains", "The adaptation (`smpid` against `fixed-gains`: the same "
                        "tuning space, the gains frozen)")):  # fmt: skip
        told = [t for t in tasks if apart(results[t][a], results[t][b])]
        pairs = ", ".join(f"{t} {pct(results[t][a])} against {pct(results[t][b])} %" for t in tasks)
        if not told:
            out.append(f"{what} is told apart from it on no task: on each, the two medians' 95 % intervals "
                       f"({runs} runs) overlap ({pairs}).")  # fmt: skip
        else:
            higher, lower = (join([t for t in told if (rate(results[t][a]) > rate(results[t][b])) is side])
                             for side in (True, False))  # fmt: skip
            ways = " and ".join(w for w in (higher and f"higher than it on {higher}",
                                            lower and f"lower than it on {lower}") if w)  # fmt: skip
            out.append(f"{what} is {ways} beyond the two medians' 95 % intervals ({runs} runs), and told apart on "
                       f"no other task ({pairs}).")  # fmt: skip
    zero = [t for t in tasks if all(j["held_out"]["success"] == 0 for j in results[t]["lqi"])]
    led = [t for t in tasks if spread(results[t]["lqi"], "success")[0]
           == max(spread(results[t][k], "success")[0] for k in results[t])]  # fmt: skip
    held = f" and holds no {' or '.join(zero)} run on any seed." if zero else "."
    out.append(f"LQI (a linear design on the believed model) has the highest median on {join(led) or 'no task'}{held}")
    widest = max(((spread(results[t][k], "success"), k, t) for t in tasks for k in results[t]),
                 key=lambda x: x[0][2] - x[0][1])  # fmt: skip
    (_, lo, hi), k, t = widest
    out.append(
        f"The seeds matter: the widest spread over the {WORDS[seeds]} seeds is `{k}` on {t}, {lo:.0f}–{hi:.0f} %."
    )
    all_runs = [j for t in tasks for k in results[t] for j in results[t][k]]
    capped = sum(j["stopped"] == "cap" for j in all_runs)
    out.append(f"Of the {len(all_runs)} tunings, {capped} ran to the cap: the figures are what this budget "
               "reaches, for every controller alike, not what tuning could reach.")  # fmt: skip
    m_runs = sum(mujoco[t][k]["held_out"]["runs"] for t in tasks for k in mujoco[t])
    m_won = sum(mujoco[t][k]["held_out"]["success"] * mujoco[t][k]["held_out"]["runs"] / 100
                for t in tasks for k in mujoco[t])  # fmt: skip
    a_runs = sum(results[t][k][mujoco[t][k]["seed"]]["held_out"]["runs"] for t in tasks for k in mujoco[t])
    a_won = sum(results[t][k][mujoco[t][k]["seed"]]["held_out"]["success"]
                * results[t][k][mujoco[t][k]["seed"]]["held_out"]["runs"] / 100
                for t in tasks for k in mujoco[t])  # fmt: skip
    cell_runs = next(iter(mujoco[tasks[0]].values()))["held_out"]["runs"]  # a task's MuJoCo runs
    draws = cell_runs // len(MODEL_NAMES)
    out.append(f"On the MuJoCo forms the same seeds' tuned values succeed in {m_won:.0f} of {m_runs} runs "
               f"({100 * m_won / m_runs:.0f} %; {WORDS[draws]} fresh draw{'s' if draws > 1 else ''} per model and "
               f"task) against {100 * a_won / a_runs:.0f} % on the analytic forms' held-out draws; "
               f"{WORDS[cell_runs]} runs a cell are too few to rank by.")  # fmt: skip

    # the paragraph that sums them up, worded by the same tests
    def better(b: str) -> list[str]:  # the tasks on which smpid is told apart from b, and higher
        return [t for t in tasks if apart(results[t]["smpid"], results[t][b])
                and rate(results[t]["smpid"]) > rate(results[t][b])]  # fmt: skip

    worse = [t for t in tasks if apart(results[t]["smpid"], results[t]["pid"])
             and rate(results[t]["smpid"]) < rate(results[t]["pid"])]  # fmt: skip
    standard = {"super-twisting", "lqi"} == {ranked[0][0], ranked[1][0]}
    if not better("pid") and not better("fixed-gains") and standard:
        out.append("So, of the paper's claims: on these tasks, by a protocol that tunes every controller alike, "
                   "the self-tuning sliding-mode PID is not shown better than a PID"
                   + (f" (it is worse on {join(worse)})" if worse else "")
                   + ", nor than the same law with its gains frozen; the field's standard laws (super-twisting, "
                   "LQI) have the two highest means.")  # fmt: skip
    return out


def join(names: list[str]) -> str:
    """a, b and c."""
    return ", ".join(names[:-1]) + (" and " if len(names) > 1 else "") + (names[-1] if names else "")


def test_the_docs_quote_the_benchmark_as_it_is():
    """docs/campaigns.md's table of the benchmark and each of its sentences, recomputed from results/bench."""
    _, results, mujoco = records()
    docs = " ".join((ROOT / "docs" / "campaigns.md").read_text().split())  # the sentences wrapped as they are
    table = verdict_table(results, mujoco)
    lines = (ROOT / "docs" / "campaigns.md").read_text().splitlines()
    start = lines.index(table[0])
    assert lines[start : start + len(table)] == table
    for sentence in verdicts(results, mujoco):
        assert sentence in docs, sentence


def optimiser_sentences(cma: dict, de: dict, de_mujoco: dict) -> list[str]:
    """docs/bench.md's sentences on the two optimisers at the benchmark's scale: results/bench (CMA-ES)
    against results/bench-de (differential evolution), the same tasks, controllers, seeds and budget."""
    import statistics

    from smpid_mujoco.bench.leaderboard import spread

    pairs = [(t, k) for t in cma for k in cma[t]]

    def final(judged: list[dict]) -> float:  # the median over the seeds of the best training objective
        return statistics.median(j["best_objective"][-1] for j in judged)

    lower = sum(final(cma[t][k]) < final(de[t][k]) for t, k in pairs)
    higher = sum(final(cma[t][k]) > final(de[t][k]) for t, k in pairs)
    held = [(spread(cma[t][k], "success")[0], spread(de[t][k], "success")[0]) for t, k in pairs]
    up, down = sum(a > b for a, b in held), sum(a < b for a, b in held)
    mean_c, mean_d = (statistics.mean(x[i] for x in held) for i in (0, 1))
    summary = [s for s in verdicts(de, de_mujoco) if s.startswith("So, of the paper's claims")]
    return [
        f"At the benchmark's own scale — `make bench-short` (CMA-ES) against `make bench-short-de` "
        f"(`results/bench-de/`, differential evolution), the same {len(pairs)} task × controller pairs, three "
        f"seeds each, 900 runs a tuning on two training draws per model — CMA-ES's median best training "
        f"objective is lower in {lower} of the {len(pairs)} pairs and higher in {higher}; its median held-out "
        f"success is higher in {up}, lower in {down} and equal in {len(pairs) - up - down}, {mean_c:.1f} % "
        f"against {mean_d:.1f} % averaged over the pairs.",
        "With differential evolution, the rules that word docs/campaigns.md's summary give: "
        + (f"“{summary[0]}”" if summary else "no summary (its conditions do not hold)."),
    ]


def test_the_docs_quote_the_optimisers_at_the_benchmarks_scale():
    docs = " ".join((ROOT / "docs" / "bench.md").read_text().split())
    _, de, de_mujoco = records(OUT_DE)
    for sentence in optimiser_sentences(records(OUT)[1], de, de_mujoco):
        assert sentence in docs, sentence
