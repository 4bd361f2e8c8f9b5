"""The import rule of docs/architecture.md, as it holds now: the kernels import nothing of the project
but themselves (so that numba can compile them and every layer can call them); each formula has one
home that every engine calls (a kernel broken in a copy of the package moves every engine's numbers)."""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "smpid_mujoco"


def _project_imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.level > 0 or (node.module or "").startswith("smpid_mujoco")):
            out.add(("." * node.level) + (node.module or ""))
        elif isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("smpid_mujoco")}
    return out


def test_the_kernels_import_nothing_of_the_project_but_themselves():
    files = sorted((PACKAGE / "kernels").glob("*.py"))
    assert files
    for f in files:
        for name in _project_imports(f):
            assert name.startswith(".") and not name.startswith(".."), (f.name, name)  # kernels/ itself only


# Every engine's numbers, printed by a probe run against a copy of the package (the kernels uncompiled:
# the lanes' "python" kernels are the compiled ones' own functions, tests/test_kernels.py)
ENGINES_PROBE = """
import json, numpy as np
import smpid_mujoco.envs as envs
from smpid_mujoco.config import override
from smpid_mujoco.engines.batch import run_batch, run_mujoco_batch
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.envs.lanes import TRMSVectorEnv
from smpid_mujoco.scenarios import load

def total(tr):
    return float(np.sum(np.abs(tr["yaw"])) + np.sum(np.abs(tr["pitch"])))

out = {}
for plant in ("analytic", "mujoco"):
    s = load("trms-rotor", [{"plant": {"kind": plant}, "run": {"duration": 1.0}}])  # (the main motor saturated
    # over the first 0.3 s: the gravity feed-forward then changes no voltage)
    out[f"loop {plant}"] = total(simulate(s, fuse=False))
    if plant == "mujoco":
        out["fused mujoco"] = total(simulate(s))
        out["lanes mujoco"] = total(run_mujoco_batch([s], nthread=1, kernel="python")[0])
    else:
        out["lanes analytic"] = total(run_batch([s], kernel="python")[0])
env = envs.TRMSEnv("trms-rotor", plant="analytic")
env.scenario = override(env.scenario, {"run": {"duration": 1.0}})
pol, (obs, _), yaw = envs.policy("smpid", env), env.reset(seed=0), 0.0
for _ in range(1000):
    obs, *_ = env.step(pol(obs))
    yaw += abs(obs[0]) + abs(obs[1])
out["env analytic"] = yaw
vec = TRMSVectorEnv(2, kernel="python", scenario=env.scenario, plant="analytic")
obs, _ = vec.reset(seed=0)
for _ in range(300):
    obs, *_ = vec.step(np.full((2, 2), 0.6))
out["vector env lanes"] = float(np.sum(np.abs(obs[:, :2])))
print(json.dumps(out))
"""


def _engines(tmp_path, edit=None) -> dict[str, float]:
    """ENGINES_PROBE's numbers from a copy of the package with ``edit`` = (file, text, broken text) applied."""
    import json
    import os
    import shutil
    import subprocess
    import sys

    copy = tmp_path / ("broken" if edit else "intact")
    shutil.copytree(PACKAGE, copy / "smpid_mujoco", ignore=shutil.ignore_patterns("__pycache__"))
    if edit:
        path = copy / "smpid_mujoco" / edit[0]
        text = path.read_text()
        assert text.count(edit[1]) == 1, edit
        path.write_text(text.replace(edit[1], edit[2]))
    env = {**os.environ, "PYTHONPATH": str(copy), "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-c", ENGINES_PROBE], capture_output=True, text=True, env=env, timeout=600,
                       cwd=copy)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    return json.loads(r.stdout.strip().splitlines()[-1])


# (the kernel's line, broken): every engine that computes it must move — an engine with its own copy of the
# formula, under any name, would not
ONE_HOME = {
    "the law's sliding variable": ("kernels/law.py", "s = e2 + 2.0 * lam * e1", "s = e2 + 2.2 * lam * e1"),
    "the standard model's gravity moment": ("kernels/standard.py", "return Mg * math.sin(q)",
                                            "return 1.1 * Mg * math.sin(q)"),
}  # fmt: skip
MOVED = {  # the engines each kernel reaches: MuJoCo's own physics holds its gravity, the feed-forward not
    "the law's sliding variable": {"loop analytic", "loop mujoco", "fused mujoco", "lanes mujoco",
                                   "lanes analytic", "env analytic"},
    "the standard model's gravity moment": {"loop analytic", "loop mujoco", "fused mujoco", "lanes mujoco",
                                            "lanes analytic", "env analytic", "vector env lanes"},
}  # fmt: skip


@pytest.mark.parametrize("formula", list(ONE_HOME))
def test_each_formula_has_one_home_every_engine_calls(tmp_path, formula):
    """Semantic, not textual: break the kernel in a copy of the package and watch every engine that
    computes the formula change (the serial loop on both plants, the fused MuJoCo loop, the analytic and
    MuJoCo lanes, the environment driven by the policy and the vector environment's lanes); the intact
    copy's numbers equal the package's own. The gravity moment reaches the MuJoCo runs through the
    controller's gravity feed-forward (trms-rotor's), the analytic plants through their pitch equation."""
    intact = _engines(tmp_path)
    broken = _engines(tmp_path, ONE_HOME[formula])
    assert set(intact) == set(broken) >= MOVED[formula]
    unmoved = sorted(e for e in MOVED[formula] if broken[e] == intact[e])
    assert not unmoved, unmoved


# docs/architecture.md's layers, bottom up: a module imports from its own layer or the ones below, never
# up, and the import graph (lazy imports inside functions included) has no cycle
LAYERS = [
    ("foundation", ["__init__", "errors", "config", "resources", "inputs", "outputs", "sinks", "rows"]),
    ("kernels", ["kernels", "kernels.*"]),
    ("models", ["params", "trms", "trms.*", "rotor", "registry", "linearization", "schema", "scenarios",
                "trajectory", "summary", "divergence"]),
    ("plants", ["model", "plants", "plants.*"]),
    ("control", ["control", "control.*"]),
    ("engines", ["engines", "engines.*"]),
    ("applications", ["campaign", "campaign.*", "bench", "bench.*", "fit", "fit.*", "envs", "envs.*", "compare",
                      "recording", "recorder_process", "paper", "figures", "cli", "__main__"]),
]  # fmt: skip


def _modules() -> dict[str, Path]:
    out = {}
    for p in PACKAGE.rglob("*.py"):
        parts = list(p.relative_to(PACKAGE).with_suffix("").parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _graph() -> dict[str, set[str]]:
    """module -> the project's modules it imports (a ``from package import name`` names the submodule
    where ``name`` is one, else the package)."""
    mods = _modules()
    graph = {}
    for name, path in mods.items():
        package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
        if name == "__init__":
            package = []
        deps = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package[: len(package) - (node.level - 1)]
                    target = ".".join(base + ([node.module] if node.module else []))
                elif (node.module or "").startswith("smpid_mujoco"):
                    target = node.module.removeprefix("smpid_mujoco").lstrip(".")
                else:
                    continue
                for a in node.names:
                    sub = f"{target}.{a.name}" if target else a.name
                    deps.add(sub if sub in mods else (target or "__init__"))
            elif isinstance(node, ast.Import):
                deps |= {a.name.removeprefix("smpid_mujoco.") for a in node.names if a.name.startswith("smpid_mujoco.")}
        graph[name] = {d for d in deps if d in mods and d != name}
    return graph


def _layer(module: str) -> int:
    for i, (_, names) in enumerate(LAYERS):
        for n in names:
            if module == n or (n.endswith(".*") and module.startswith(n[:-1])):
                return i
    raise AssertionError(f"{module} is in no layer of docs/architecture.md")


def test_every_module_imports_only_from_its_layer_or_below():
    graph = _graph()
    assert len(graph) > 60
    up = [(m, d) for m, deps in graph.items() for d in deps if _layer(d) > _layer(m)]
    assert not up, up


def test_the_import_graph_has_no_cycle():
    """A package's __init__ importing its own modules is the package, not a cycle: those edges are left out
    (the root's __init__ names its API as strings, imported on first use: PEP 562)."""
    graph = {m: {d for d in deps if not m.startswith(d + ".") and not (d + ".").startswith(m + ".") or m == "__init__"}
             for m, deps in _graph().items()}  # fmt: skip
    state: dict[str, int] = {}
    cycles = []

    def visit(m, path):
        state[m] = 1
        for d in sorted(graph.get(m, ())):
            if state.get(d) == 1:
                cycles.append(path[path.index(d) :] + [d] if d in path else [m, d])
            elif d not in state:
                visit(d, path + [d])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert not cycles, cycles


NEW_MODEL_PROBE = """
import json
from smpid_mujoco.engines.batch import run_batch
from smpid_mujoco.engines.loop import simulate
from smpid_mujoco.scenarios import load
from smpid_mujoco.trms import MODELS
out = {"models": list(MODELS)}
for m in ("tastemirov2017", "twin2017"):
    s = load("trms-rotor-models", [{"plant": {"kind": "analytic", "model": m}, "controller": {"model": {"name": m}},
                                    "run": {"duration": 0.5}}])
    out[m] = [float(v) for v in simulate(s)["yaw"][-3:]] + [float(run_batch([s], kernel="python")[0]["yaw"][-1])]
print(json.dumps(out))
"""


def test_a_new_model_is_its_files_and_one_registry_line(tmp_path):
    """docs/architecture.md's claim, tried: a copy of the package given a twin of tastemirov2017 under
    another name — its kernel and trms files (copies, renamed) and its name in kernels/identified.NAMES,
    nothing else — runs it on the analytic plant and as a lane, as the controller's belief too,
    with tastemirov2017's numbers bit for bit."""
    import json
    import os
    import shutil
    import subprocess
    import sys

    copy = tmp_path / "smpid_mujoco"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(copy / "kernels" / "tastemirov2017.py", copy / "kernels" / "twin2017.py")
    text = (copy / "trms" / "tastemirov2017.py").read_text()
    (copy / "trms" / "twin2017.py").write_text(text.replace("tastemirov2017", "twin2017"))
    path, names = copy / "kernels" / "identified.py", '("rotondo2013", "tastemirov2017")'
    source = path.read_text()
    assert source.count(f"NAMES = {names}") == 1
    path.write_text(source.replace(f"NAMES = {names}", f'NAMES = {names[:-1]}, "twin2017")'))
    env = {**os.environ, "PYTHONPATH": str(tmp_path), "NUMBA_DISABLE_JIT": "1"}
    r = subprocess.run([sys.executable, "-c", NEW_MODEL_PROBE], capture_output=True, text=True, env=env, timeout=600,
                       cwd=tmp_path)  # fmt: skip
    assert r.returncode == 0, r.stderr[-2000:]
    out = json.loads(r.stdout.strip().splitlines()[-1])
    assert "twin2017" in out["models"]
    assert out["twin2017"] == out["tastemirov2017"] and out["twin2017"][-1] == out["twin2017"][-2]
