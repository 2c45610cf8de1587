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


# --- no import circle (issue 30 item 1) ----------------------------------------------

PACKAGES = ("analysis", "cli", "experiments", "shipdata", "sim", "specs", "ui")


def _module_files() -> dict[str, Path]:
    """Every project module by its installed name (``shiphandling.experiments.lifecycle``)."""
    out = {"shiphandling.main": ROOT / "main.py"}
    for pkg in PACKAGES:
        for f in (ROOT / pkg).rglob("*.py"):
            parts = list(f.relative_to(ROOT).with_suffix("").parts)
            if parts[-1] == "__init__":
                parts = parts[:-1]
            out[".".join(["shiphandling", *parts])] = f
    return out


def import_graph() -> dict[str, set[str]]:
    """Module -> the project modules it imports, deferred imports (inside functions)
    included. ``from pkg import name`` is an edge to the submodule ``pkg.name`` when that
    is a module, else to ``pkg`` itself (its ``__init__`` defines the name)."""
    files = _module_files()
    graph = {}
    for name, path in files.items():
        package = name if path.name == "__init__.py" else name.rsplit(".", 1)[0]
        edges = set()
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                edges |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = package.split(".")
                    base = base[:len(base) - (node.level - 1)]
                    module = ".".join(base + ([node.module] if node.module else []))
                else:
                    module = node.module or ""
                for a in node.names:
                    edges.add(f"{module}.{a.name}" if f"{module}.{a.name}" in files else module)
        graph[name] = {e for e in edges if e in files and e != name}
    return graph


def import_circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index, low, stack, on, out, counter = {}, {}, [], set(), [], [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                out.append(sorted(part))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def test_no_import_circle_anywhere_deferred_imports_included():
    """Ten modules of experiments/ imported each other in a circle through deferred
    imports (catalogue -> kinds -> kinds/course/kind -> lifecycle -> catalogue;
    kinds -> protocol; lifecycle -> nmea -> kinds)."""
    circles = import_circles(import_graph())
    assert not circles, "import circles: " + "; ".join(" <-> ".join(c) for c in circles)


def test_the_circle_finder_finds_a_circle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert import_circles(graph) == [["a", "b", "c"]]


# ------------------------------------------------ one place sequences a trial (issue 30 item 2)
LIFE_STEPS = {"claim", "open", "finish", "index_running"}


def _step_calls(path: Path):
    """(receiver, step, line) of each call of a life-cycle step or of a log's opening."""
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute):
            receiver = ast.unparse(node.func.value)
            if node.func.attr in LIFE_STEPS and (receiver.endswith("life") or
                                                 "TrialLifecycle(" in receiver):
                yield receiver, node.func.attr, node.lineno
            elif node.func.attr == "open" and not node.args and (
                    receiver.endswith("session") or receiver.endswith("writer")):
                yield receiver, "open", node.lineno


def sequencing_calls() -> dict[str, list[str]]:
    """Module -> the life-cycle steps it calls itself (claim, open, finish, index_running
    of a TrialLifecycle; ``session.open()`` / ``writer.open()`` of a trial log)."""
    out = {}
    for name, path in _module_files().items():
        calls = [f"{r}.{s}() line {n}" for r, s, n in _step_calls(path)]
        if calls:
            out[name] = calls
    return out


def test_one_place_sequences_a_trial():
    """The life cycle was sequenced in run_trial, the grouped runner, the station and the
    import, each on its own: every runner now goes through experiments.trial_run.TrialRun,
    which alone calls the life cycle's steps; only TrialLifecycle.open opens a session,
    and only the session opens its log writer."""
    allowed = {"shiphandling.experiments.trial_run": {"claim", "open", "finish", "index_running"},
               "shiphandling.experiments.lifecycle": {"open"},
               "shiphandling.experiments.session": {"open"}}
    calls = sequencing_calls()
    for module, found in calls.items():
        steps = {c.split("(")[0].rsplit(".", 1)[1] for c in found}
        assert module in allowed and steps <= allowed[module], (module, found)
    assert set(calls) == set(allowed)


def test_the_sequencing_scan_finds_a_second_sequencer(tmp_path):
    planted = tmp_path / "runner.py"
    planted.write_text("def go(life, spec):\n    claim = life.claim(spec)\n"
                       "    s = life.open(claim, None)\n    s.writer.open()\n")
    assert [(r, s) for r, s, _ in _step_calls(planted)] == [
        ("life", "claim"), ("life", "open"), ("s.writer", "open")]


def test_sim_holds_no_table_loaders():
    """``thruster_from_table`` (a [[thruster]] table's keys checked, degrees turned into
    radians) was a loader in the physics; it is in shipdata now, and sim neither defines a
    ``*_from_table`` nor checks a table's keys."""
    for path in (ROOT / "sim").rglob("*.py"):
        text = path.read_text(encoding="utf-8")
        tree = ast.parse(text)
        loaders = [n.name for n in ast.walk(tree)
                   if isinstance(n, ast.FunctionDef) and n.name.endswith("_from_table")]
        assert not loaders, (path, loaders)
        assert "unknown key" not in text, path


# ------------------------------------------------ floors inside experiments/ (issue 30 item 1)
def floor_violations(graph, floor_of) -> list[str]:
    """'a (floor i) imports b (floor j > i)' for every upward import inside experiments/."""
    out = []
    for a, deps in sorted(graph.items()):
        if not a.startswith("shiphandling.experiments."):
            continue
        for b in sorted(deps):
            if b.startswith("shiphandling.experiments.") and floor_of(b) > floor_of(a):
                out.append(f"{a} (floor {floor_of(a)}) imports {b} (floor {floor_of(b)})")
    return out


def test_every_experiments_module_has_one_floor():
    from shiphandling.experiments.floors import FLOORS, floor_of

    modules = {m for m in _module_files() if m.startswith("shiphandling.experiments.")}
    placed = [m for _, ms in FLOORS for m in ms]
    assert len(placed) == len(set(placed)), "a module is on two floors"
    missing = sorted(m for m in modules if floor_of(m) is None)
    assert not missing, f"modules with no floor in experiments/floors.py: {missing}"
    stale = sorted(set(placed) - {m.removeprefix('shiphandling.experiments.') for m in modules})
    assert not stale, f"floors name modules that do not exist: {stale}"


def test_experiments_imports_only_its_own_floor_or_below():
    from shiphandling.experiments.floors import floor_of

    bad = floor_violations(import_graph(), lambda m: floor_of(m) or 0)
    assert not bad, "\n".join(bad)


def test_the_floor_check_finds_an_upward_import():
    """A log module importing the catalogue (the old lifecycle -> catalogue -> kinds
    kind of reach) is told."""
    from shiphandling.experiments.floors import floor_of

    graph = {"shiphandling.experiments.trial_log": {"shiphandling.experiments.catalogue"},
             "shiphandling.experiments.catalogue": {"shiphandling.experiments.trial_log"}}
    assert floor_violations(graph, floor_of) == [
        "shiphandling.experiments.trial_log (floor 1) imports "
        "shiphandling.experiments.catalogue (floor 3)"]


INLINE_WRAPS = (r"np\.angle\(np\.exp\(1j", r"\+ 180(\.0)?\) % 360", r"% \(2 \* (np|math)\.pi\) - ")


def inline_wraps(text: str) -> list[str]:
    import re

    return [p for p in INLINE_WRAPS if re.search(p, text)]


def test_angles_are_wrapped_by_sim_units_only():
    """Angles were wrapped inline eight more times in three conventions; sim.units holds
    one function per convention (wrap_angle, wrap_angles, wrap_arg, wrap_deg) and nothing
    else writes one out."""
    found = {}
    for package in FORBIDDEN:
        for f in (ROOT / package).rglob("*.py"):
            if f.relative_to(ROOT).as_posix() != "sim/units.py":
                hits = inline_wraps(f.read_text(encoding="utf-8"))
                if hits:
                    found[f.relative_to(ROOT).as_posix()] = hits
    assert not found, found
    assert inline_wraps("wrap = lambda a: np.angle(np.exp(1j * a))\nr = ((b - h + 180) % 360) - 180")


def test_the_wrap_functions_are_the_expressions_they_replaced():
    """Bit for bit (the DP log's thruster angles and replays depend on it)."""
    import numpy as np

    from shiphandling.sim.units import wrap_arg, wrap_deg, wrapped_deg

    a = np.random.default_rng(3).uniform(-20, 20, 1000)
    assert np.array_equal(wrap_arg(a), np.angle(np.exp(1j * a)))
    assert np.array_equal(wrapped_deg(a), np.degrees(np.angle(np.exp(1j * a))))
    d = np.degrees(a)
    assert np.array_equal(wrap_deg(d), ((d + 180) % 360) - 180)
    assert all(wrap_deg(float(x)) == ((float(x) + 180) % 360) - 180 for x in d[:50])


def dt_literals(tree) -> list[str]:
    """``dt=0.1`` as a parameter default or a call's keyword (any name starting dt)."""
    hits = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            a = node.args
            pos = a.posonlyargs + a.args
            pairs = list(zip(pos[len(pos) - len(a.defaults):], a.defaults))
            pairs += [(k, d) for k, d in zip(a.kwonlyargs, a.kw_defaults) if d is not None]
            hits += [f"{node.name}({arg.arg}={ast.unparse(d)}) line {node.lineno}"
                     for arg, d in pairs if arg.arg.startswith("dt")
                     and isinstance(d, ast.Constant) and isinstance(d.value, float)]
        elif isinstance(node, ast.Call):
            hits += [f"{ast.unparse(node.func)}({k.arg}={ast.unparse(k.value)}) line {node.lineno}"
                     for k in node.keywords if k.arg and k.arg.startswith("dt")
                     and isinstance(k.value, ast.Constant)]
    return hits


def test_no_dt_literals_outside_the_core_and_the_specs():
    """sim/maneuvers.py, analysis/control_interop.py and run_dp(dt=0.1) had their own
    steps; a step is the spec's dt or a named constant (sim.core.DEFAULT_DT,
    sim.maneuvers.SPIRAL_DT, ...). The log writer's dt=0.0 means "no step" (a log of
    events only)."""
    allowed = {"experiments/trial_log.py": ["__init__(dt=0.0)"]}
    found = {}
    for package in FORBIDDEN:
        for f in (ROOT / package).rglob("*.py"):
            rel = f.relative_to(ROOT).as_posix()
            hits = [h.rsplit(" line", 1)[0] for h in dt_literals(ast.parse(f.read_text()))]
            if hits and hits != allowed.get(rel):
                found[rel] = hits
    assert not found, found
    planted = ast.parse("def run_dp(a, dt: float = 0.1):\n    pass\nx = f(dt=0.05)\n")
    assert [h.rsplit(" line", 1)[0] for h in dt_literals(planted)] == [
        "run_dp(dt=0.1)", "f(dt=0.05)"]
