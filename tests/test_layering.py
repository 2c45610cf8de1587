"""The import rules of docs/development.md's "Layout": data flows protocol -> typed spec ->
simulation -> log -> analysis, and each package imports only what is below it.

- ``sim``: physics only (numpy, scipy; quadprog for the allocation QP reference): no
  files (no ``open``, tomllib, csv, json, pathlib), no wall clock, no global RNG, no
  loaders and nothing above it;
- ``shipdata``: the data files and their loaders, on top of sim only;
- ``specs``: typed trial specs, on sim and shipdata only;
- ``analysis``: never experiments, ui, cli or pygame;
- ``experiments``: never ui, cli or pygame (a kind names its screen as a string);
- ``ui``: the only package importing pygame; never cli;
- ``cli``: argparse and printing; never pygame.
"""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

ABOVE_SIM = {"shipdata", "specs", "analysis", "experiments", "ui", "cli", "main"}
FORBIDDEN = {
    "sim": ABOVE_SIM | {"pygame", "control", "matplotlib", "pandas", "time", "random",
                        "datetime", "tomllib", "csv", "json", "pathlib", "os"},
    "shipdata": ABOVE_SIM - {"shipdata"} | {"pygame", "control", "matplotlib", "pandas"},
    "specs": {"analysis", "experiments", "ui", "cli", "main", "pygame", "matplotlib", "pandas"},
    "analysis": {"pygame", "ui", "experiments", "cli", "main"},
    "experiments": {"pygame", "ui", "cli", "main"},
    "ui": {"cli", "main"},
    "cli": {"pygame"},
}


def _root(module: str) -> str:
    """The package a module name belongs to: ``shiphandling.sim.core`` -> ``sim``."""
    parts = module.split(".")
    return parts[1] if parts[0] == "shiphandling" and len(parts) > 1 else parts[0]


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {_root(a.name) for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(_root(node.module))
            if node.module == "shiphandling":
                roots |= {a.name for a in node.names}
    return roots


def test_the_project_is_imported_by_its_one_installed_name():
    """Issue 29 item 4: installed, the project claims only ``shiphandling``; a bare
    ``import analysis`` would load a researcher's own analysis.py (or a second copy)."""
    bare = {}
    for f in sorted(ROOT.rglob("*.py")):
        if ".venv" in f.parts or f.name == "__init__.py" and f.parent == ROOT:
            continue
        tree = ast.parse(f.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                     and node.module else [])
            hits = [n for n in names if n.split(".")[0] in ABOVE_SIM | {"sim"}]
            if hits:
                bare[str(f.relative_to(ROOT))] = hits
    assert not bare


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_follow_the_layering(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"{package}/ has no modules"
    bad = {str(f.relative_to(ROOT)): sorted(imported_roots(f) & FORBIDDEN[package])
           for f in files}
    assert not {k: v for k, v in bad.items() if v}


def test_every_package_has_a_rule():
    packages = {p.parent.name for p in ROOT.glob("*/__init__.py")} - {"tests", "benchmarks"}
    assert packages == set(FORBIDDEN), packages ^ set(FORBIDDEN)


def test_sim_opens_no_files_and_uses_no_global_random_state():
    for f in (ROOT / "sim").rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        calls = {n.func.id for n in ast.walk(ast.parse(text))
                 if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)}
        assert "open" not in calls, f"{f.name} opens a file"
        for pattern in ("np.random.seed", "np.random.normal", "np.random.uniform",
                        "np.random.rand", ".read_text(", ".write_text(", "np.load(", "np.savez("):
            assert pattern not in text, f"{f.name} uses {pattern}"


def test_one_definition_of_deg_and_wrap_angle():
    found = {"DEG": [], "wrap_angle": []}
    for package in FORBIDDEN:
        for f in (ROOT / package).rglob("*.py"):
            for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
                if isinstance(node, ast.Assign) and any(
                        isinstance(t, ast.Name) and t.id == "DEG" for t in node.targets):
                    found["DEG"].append(str(f.relative_to(ROOT)))
                if isinstance(node, ast.FunctionDef) and node.name == "wrap_angle":
                    found["wrap_angle"].append(str(f.relative_to(ROOT)))
    assert found == {"DEG": ["sim/units.py"], "wrap_angle": ["sim/units.py"]}
