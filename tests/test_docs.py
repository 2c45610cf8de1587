"""The documentation (issue 29 item 6): a README a newcomer can use, a MkDocs site built
with warnings as errors, a command reference generated from the parsers, and every
command in the docs either run here (``<!-- run -->``, its shown output checked) or
marked as an illustration (``<!-- illustration -->``, its command line still parsed by the
real parser, so a removed option fails)."""
from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
from helpers import ROOT

DOCS = sorted((ROOT / "docs").glob("*.md"))
PAGES = [ROOT / "README.md", ROOT / "CHANGES.md", *DOCS]
MARKS = ("<!-- run -->", "<!-- illustration -->")
COMMAND = re.compile(r"^\$?\s*(?:\.venv/bin/python main\.py|python main\.py|shiphandling)\s+(.*)$")


def blocks(path: Path) -> list[tuple[str | None, list[str], int]]:
    """(mark, lines, first line number) of every fenced block of a Markdown page."""
    out, lines, mark, inside, start = [], [], None, False, 0
    text = path.read_text(encoding="utf-8").split("\n")
    for i, line in enumerate(text):
        if line.startswith("```"):
            if inside:
                out.append((mark, lines, start))
                lines, inside = [], False
            else:
                prev = next((t.strip() for t in reversed(text[:i]) if t.strip()), "")
                mark = prev if prev in MARKS else None
                inside, start = True, i + 1
        elif inside:
            lines.append(line)
    return out


def commands(lines: list[str]) -> list[tuple[list[str], list[str]]]:
    """(argv after main.py, output lines shown after it) of each command in a block;
    backslash continuations joined, trailing ``# comments`` dropped."""
    out, i = [], 0
    while i < len(lines):
        line = lines[i]
        while line.rstrip().endswith("\\") and i + 1 < len(lines):
            i += 1
            line = line.rstrip()[:-1] + " " + lines[i].strip()
        m = COMMAND.match(line)
        i += 1
        if not m:
            if out and not line.startswith("$"):
                out[-1][1].append(line)
            continue
        out.append((shlex.split(re.sub(r"\s+#\s.*$", "", m.group(1))), []))
    return out


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_code_block_is_run_or_marked_as_an_illustration(page):
    unmarked = [start for mark, _, start in blocks(page) if mark is None]
    assert not unmarked, f"{page.name}: blocks at lines {unmarked} need {' or '.join(MARKS)}"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_documented_command_line_parses(page):
    """Illustrations are not run, but an option or command that no longer exists fails."""
    from shiphandling.main import build_parser

    bad = []
    for _, lines, start in blocks(page):
        for argv, _ in commands(lines):
            try:
                build_parser().parse_args(argv)
            except SystemExit:
                bad.append(f"line {start}: {' '.join(argv)}")
    assert not bad, f"{page.name}: " + "; ".join(bad)


def test_the_readme_is_short_and_opens_with_the_two_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert len(text.splitlines()) <= 300
    first = text.split("```")[1]
    assert "make run" in first and "make test" in first
    for page in DOCS:
        if page.name != "index.md":
            assert f"(docs/{page.name})" in text, f"the README does not link {page.name}"


def test_the_readme_tour_runs_as_shown(tmp_path):
    """The README's ``<!-- run -->`` blocks, from an empty folder, in order: each exits 0
    and prints the lines shown under it."""
    (tmp_path / "experiments").symlink_to(ROOT / "experiments")
    (tmp_path / "examples").symlink_to(ROOT / "examples")
    ran = 0
    for mark, lines, start in blocks(ROOT / "README.md"):
        if mark != "<!-- run -->":
            continue
        for argv, shown in commands(lines):
            r = subprocess.run([sys.executable, str(ROOT / "main.py"), *argv], cwd=tmp_path,
                               capture_output=True, text=True, timeout=300)
            assert r.returncode == 0, (start, argv, r.stderr)
            printed = [x.rstrip() for x in r.stdout.splitlines()]
            missing = [x for x in shown if x.strip() and x.rstrip() not in printed]
            assert not missing, (argv, missing, r.stdout)
            ran += 1
    assert ran >= 5


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("site")
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                        str(out)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "WARNING" not in r.stderr, r.stderr
    return out


def test_the_site_builds_strict_with_every_page(site):
    for page in DOCS:
        name = "index.html" if page.stem == "index" else f"{page.stem}/index.html"
        assert (site / name).exists(), name
    assert (site / "changes" / "index.html").exists()


def test_the_command_reference_is_generated_from_the_parsers(site):
    """Every command and subcommand has its section, with its options as --help prints
    them (the page is made from the parsers at build time, so it cannot drift)."""
    import html

    from shiphandling.cli.reference import command_parsers
    from shiphandling.main import build_parser

    page = html.unescape((site / "reference" / "cli" / "index.html").read_text())
    for words, sub in command_parsers(build_parser()):
        assert f"usage: main.py {words}" in page, words
        for action in sub._actions:
            for flag in action.option_strings:
                assert flag in page, (words, flag)


def test_the_data_dictionary_page_lists_every_column_with_its_unit(site):
    import html

    from shiphandling.experiments.data_dictionary import _SAMPLES, _STUDY, unit_of

    page = html.unescape((site / "reference" / "data-dictionary" / "index.html").read_text())
    for name in [*_SAMPLES, *_STUDY]:
        assert f"<code>{name}</code>" in page, name
    assert unit_of("crossover_rad_s") == "rad/s" and unit_of("rms_heading_deg") == "deg"


DOTTED = re.compile(r"(?<![\w./])((?:experiments|analysis|sim|ui|cli|specs|shipdata)"
                    r"(?:\.[A-Za-z_]\w*)+)")


def _resolves(ref: str) -> bool:
    """Whether ``ref`` (``sim.dp.vessel.ThrusterBank``) names a module of the package, or
    an attribute of one."""
    import importlib
    import importlib.util

    parts = ref.split(".")
    for k in range(len(parts), 0, -1):
        name = "shiphandling." + ".".join(parts[:k])
        try:
            if importlib.util.find_spec(name) is None:
                continue
        except (ImportError, ValueError):
            continue
        obj = importlib.import_module(name)
        for attr in parts[k:]:
            if not hasattr(obj, attr):
                return False
            obj = getattr(obj, attr)
        return True
    return False


def test_docstrings_name_modules_that_exist():
    """Docstrings named modules that had moved (experiments.dp_session, sim.vessel,
    experiments.lifecycle.run_trial): every dotted name of the package in a docstring
    now resolves to a module or one of its attributes."""
    import ast

    stale = []
    for package in ("analysis", "cli", "experiments", "shipdata", "sim", "specs", "ui"):
        for path in sorted((ROOT / package).rglob("*.py")):
            tree = ast.parse(path.read_text(encoding="utf-8"))
            for node in ast.walk(tree):
                if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef,
                                     ast.AsyncFunctionDef)):
                    doc = ast.get_docstring(node, clean=False) or ""
                    stale += [f"{path.relative_to(ROOT)}: {ref}" for ref in DOTTED.findall(doc)
                              if not _resolves(ref.rstrip("."))]
    assert not stale, stale
