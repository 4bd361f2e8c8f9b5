"""Write the benchmark's tasks as campaign files, campaigns/bench/<task>-<model>.toml (make bench-tasks):
each smpid_mujoco/bench/tasks.py's campaign_toml, so that each task on each model runs alone in sweep and
tune. tests/test_bench.py holds the shipped files equal to what this writes."""

from __future__ import annotations

from pathlib import Path

from smpid_mujoco.bench.tasks import MODEL_NAMES, TASKS, campaign_toml
from smpid_mujoco.outputs import Output

OUT = Path(__file__).resolve().parents[1] / "campaigns" / "bench"

if __name__ == "__main__":
    OUT.mkdir(exist_ok=True)
    for task in TASKS.values():
        for model in MODEL_NAMES:
            path = OUT / f"{task.name}-{model}.toml"
            Output(path, "bench-tasks").write_text(campaign_toml(task, model))
            print(path)
