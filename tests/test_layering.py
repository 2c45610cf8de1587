"""The import rules of GUIDE.md: sim is pure physics; analysis never imports ui;
pygame lives only in ui."""
import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# sim is numpy/scipy only, with one exception: the allocation module's online QP
# reference (quadprog).
FORBIDDEN = {
    "sim": {"pygame", "control", "matplotlib", "pandas", "analysis", "ui", "experiments",
            "time", "random", "datetime"},
    "analysis": {"pygame", "ui", "experiments"},
    "experiments": {"pygame"},
}


def imported_roots(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    roots = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_package_imports_follow_the_layering(package):
    files = sorted((ROOT / package).rglob("*.py"))
    assert files, f"{package}/ has no modules"
    bad = {str(f.relative_to(ROOT)): sorted(imported_roots(f) & FORBIDDEN[package])
           for f in files}
    assert not {k: v for k, v in bad.items() if v}


def test_sim_uses_no_global_random_state():
    for f in (ROOT / "sim").rglob("*.py"):
        text = f.read_text(encoding="utf-8")
        for pattern in ("np.random.seed", "np.random.normal", "np.random.uniform",
                        "np.random.rand"):
            assert pattern not in text, f"{f.name} uses {pattern}"
