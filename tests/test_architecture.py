"""The import rule of docs/architecture.md, as it holds now: the kernels import nothing of the project
but themselves (so that numba can compile them and every layer can call them)."""

import ast
from pathlib import Path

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


def test_the_law_has_one_home():
    """No module but kernels/law.py computes the sliding variable (its text, as the law writes it)."""
    hits = [p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
            if "s = e2 + 2.0 * lam * e1" in p.read_text()]  # fmt: skip
    assert hits == ["kernels/law.py"], hits


def test_the_standard_model_has_one_home():
    """No module but kernels/standard.py writes the standard model's pitch equation (its gravity term)."""
    hits = [p.relative_to(PACKAGE).as_posix() for p in PACKAGE.rglob("*.py")
            if "Mg * math.sin(q)" in p.read_text() or "Mg * math.sin(psi)" in p.read_text()]  # fmt: skip
    assert hits == ["kernels/standard.py"], hits


# docs/architecture.md's layers, bottom up: a module imports from its own layer or the ones below, never
# up, and the import graph (lazy imports inside functions included) has no cycle
LAYERS = [
    ("foundation", ["__init__", "errors", "config", "resources", "inputs", "outputs", "sinks", "rows"]),
    ("kernels", ["kernels", "kernels.*"]),
    ("models", ["params", "trms", "trms.*", "rotor", "schema", "scenarios", "trajectory", "summary", "divergence"]),
    ("plants", ["model", "plants", "plants.*"]),
    ("control", ["control", "control.*"]),
    ("engines", ["engines", "engines.*"]),
    ("applications", ["campaign", "campaign.*", "fit", "fit.*", "envs", "envs.*", "compare", "recording",
                      "recorder_process", "paper", "cli", "__main__"]),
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
