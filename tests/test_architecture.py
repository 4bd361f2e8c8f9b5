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
