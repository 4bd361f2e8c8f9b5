"""The lab-rotor scenario (issue 23, item 6) and its study, scripts/lab_rotor.py (make lab-rotor), reduced:
the shipped scenario is what the committed tunings chose, the goal table's analytic rows and the first
cases of the +-20 % campaign recompute to the published figures, and the belief stays the standard model
whatever plant --model names."""

from __future__ import annotations

import dataclasses
import json
import sys
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq

from smpid_mujoco import load_scenario
from smpid_mujoco.campaign import load_campaign, sweep

ROOT = Path(__file__).resolve().parents[1]
RESULTS = ROOT / "results" / "lab_rotor"
sys.path.insert(0, str(ROOT / "scripts"))
import lab_rotor  # noqa: E402  (scripts/ is not a package)


def _best_objective(kind: str) -> float:
    rows = (RESULTS / kind / "evaluations.jsonl").read_text().splitlines()
    return min(json.loads(r)["objective"] for r in rows if r.strip())


def test_the_shipped_scenario_is_the_best_tuning_written_out(tmp_path):
    # the tunings' budgets are equal (the fair comparison) and the best on the training draws is shipped
    asked = {k: json.loads((RESULTS / k / "tune.json").read_text()) for k in lab_rotor.VARIANTS}
    assert {a["budget"] for a in asked.values()} == {16128}
    # each pooled with the same +-20 % draws of the standard plant (what the script asks for now)
    tuning = load_campaign(ROOT / "campaigns" / "lab_rotor_tuning.toml")
    for k, a in asked.items():
        uncertain = lab_rotor.uncertain_training(
            dataclasses.replace(tuning, fixed={**tuning.fixed, **lab_rotor.VARIANTS[k][0]})
        )
        assert a["also"] == [json.loads(json.dumps(uncertain.to_toml_dict()))], k
    best = min(lab_rotor.VARIANTS, key=_best_objective)
    lab_rotor.write_scenario(best, RESULTS / best, ROOT / "campaigns" / "lab_rotor_tuning.toml", tmp_path / "s.toml")
    assert (tmp_path / "s.toml").read_text() == (ROOT / "scenarios" / "lab_rotor.toml").read_text()


def test_the_controller_believes_the_standard_model_on_every_plant():
    for model in ("rotondo2013", "tastemirov2017"):
        s = load_scenario("lab-rotor", overrides={"plant.model": model})
        assert s.plant.model == model and s.controller.model.name == "standard"
        assert s.initial.yaw == 0.4 and s.initial.pitch == 0.0  # from the yaw reference's centre, pitch at rest
        assert s.sensors.encoder_counts_yaw == 4096 and s.sensors.noise_pitch == 1e-3 and s.sensors.delay == 1


def test_the_goal_table_recomputes_on_the_analytic_plants():
    published = (RESULTS / "summary.md").read_text().splitlines()
    rows = lab_rotor.goal_rows(ROOT / "scenarios" / "lab_rotor.toml", plants=("analytic",))
    rows = [r for r in rows if "| analytic |" in r]
    assert len(rows) == 3 and all(r in published for r in rows)
    assert all(r.endswith("**yes** |") for r in rows)  # met on every model (the MuJoCo rows: make lab-rotor)


def test_the_uncertainty_campaign_recomputes_its_first_cases(tmp_path):
    # the same draws (per-case seeds): the first 24 cases' verdicts and errors are the published ones
    c = dataclasses.replace(load_campaign(ROOT / "campaigns" / "lab_rotor.toml"), cases=24)
    mine = sweep(c, tmp_path / "out", quiet=True, report=False).table.to_pydict()
    stored = pq.read_table(RESULTS / "uncertainty.parquet").to_pydict()
    assert list(mine["success"]) == stored["success"][:24]
    a = np.array([np.nan if v is None else v for v in mine["max_error_after_settle"]], dtype=float)
    b = np.array([np.nan if v is None else v for v in stored["max_error_after_settle"][:24]], dtype=float)
    np.testing.assert_allclose(a, b, rtol=1e-9, equal_nan=True)
    rate = np.mean(stored["success"])
    assert f"success **{100 * rate:.1f} %" in (RESULTS / "summary.md").read_text()


def test_the_docs_quote_the_study_as_it_is():
    # docs/results.md's lab-rotor tables are summary.md's, row for row, and its rate is the summary's
    summary = (RESULTS / "summary.md").read_text()
    docs = (ROOT / "docs" / "results.md").read_text()
    rows = [r for r in summary.splitlines() if r.startswith("| ") and not r.startswith("|---")]
    assert len(rows) == 2 + 4 + 6 and all(r in docs.splitlines() for r in rows)
    rate = summary.split("success **")[1].split("**")[0]
    assert f"**{rate}**" in docs
    # the rate, and the paper's law's held-out rate, where docs/usage.md and docs/campaigns.md quote them
    smpid = next(r for r in rows if r.startswith("| smpid |")).split(" | ")[-1].split(" (")[0]
    campaigns = (ROOT / "docs" / "campaigns.md").read_text()
    assert f"in {rate.split(' (')[0]} of ±20 % draws" in campaigns and f"in {smpid} of its" in campaigns
    assert f"{rate.split(' (')[0]} under ±20 % uncertainty" in (ROOT / "docs" / "usage.md").read_text()
