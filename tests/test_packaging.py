"""Installed like a scientific library (issue 29 items 4-5): one name in site-packages,
a researcher's own ``analysis.py`` does not hide the project's API, the checkout runs
without an install, a licence, a valid CITATION.cff and metadata that ``pip show`` shows."""
from __future__ import annotations

import json
import subprocess
import sys
import tomllib
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest
from helpers import ROOT, run_cli

GENERIC = ("main", "sim", "analysis", "experiments", "ui", "cli", "specs", "shipdata")
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text())


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel ``pip install .`` would install, built from a copy of the checkout (a
    build in place would leave build/ in it)."""
    import shutil

    out, src = tmp_path_factory.mktemp("wheel"), tmp_path_factory.mktemp("src") / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".venv", ".git", "build", "dist", "*.egg-info", "__pycache__", "runs", ".pytest_cache",
        ".hypothesis"))
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                        "-q", "-w", str(out), str(src)], capture_output=True, text=True,
                       timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    (path,) = out.glob("shiphandling-*.whl")
    return path


def test_the_wheel_claims_no_generic_top_level_name(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    tops = {n.split("/")[0] for n in names}
    assert tops == {"shiphandling", f"shiphandling-{version('shiphandling')}.dist-info"}
    assert not tops & set(GENERIC) and not any(n in GENERIC for n in
                                               (t.removesuffix(".py") for t in tops))
    # the subpackages, the data files and the licence are inside it
    for must in ("shiphandling/main.py", "shiphandling/sim/core.py",
                 "shiphandling/shipdata/files/", "shiphandling/experiments/data/",
                 "shiphandling/analysis/autopilot/data/evaluation_weights.toml"):
        assert any(n.startswith(must) for n in names), must
    assert any(n.endswith("licenses/LICENSE") for n in names)
    entry = zipfile.ZipFile(wheel).read(
        f"shiphandling-{version('shiphandling')}.dist-info/entry_points.txt").decode()
    assert "shiphandling = shiphandling.main:main" in entry


def test_every_package_folder_of_the_checkout_is_installed():
    folders = {".".join(("shiphandling", *p.parent.relative_to(ROOT).parts))
               for p in ROOT.rglob("__init__.py")
               if not {".venv", "tests", "benchmarks", "build"} & set(p.parts)}
    assert set(PYPROJECT["tool"]["setuptools"]["packages"]) == folders


NOTEBOOK_SCRIPT = """
import analysis, sim                        # the researcher's own modules, beside the script
assert analysis.MINE == "mine" and sim.MINE == "sim"
from shiphandling.analysis.control_interop import plant_tf
from shiphandling.shipdata.ships import load_ship
from shiphandling.analysis.ship_response import ship_summary
ship = load_ship("A10-10")
print(ship_summary(ship)["theta_c_deg"], type(plant_tf(ship)).__name__)
"""


def test_a_folder_with_its_own_analysis_py_still_uses_the_project(tmp_path):
    """The issue's repro: ``analysis.py`` beside a notebook broke ``from
    analysis.control_interop import ...`` ("'analysis' is not a package")."""
    (tmp_path / "analysis.py").write_text('MINE = "mine"\n')
    (tmp_path / "sim.py").write_text('MINE = "sim"\n')
    (tmp_path / "notebook.py").write_text(NOTEBOOK_SCRIPT)
    r = subprocess.run([sys.executable, "notebook.py"], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    theta_c_deg, kind = r.stdout.split()
    ships = json.loads(run_cli("ships", "--json").stdout)
    (a10,) = [s for s in ships if s["name"] == "A10-10"]
    assert float(theta_c_deg) == pytest.approx(a10["theta_c_deg"], rel=1e-12)
    assert kind == "TransferFunction"


def test_main_py_runs_from_a_checkout_that_is_not_installed():
    """``python main.py`` maps the checkout to the package itself when no install does
    (here the editable install's finder is taken away first)."""
    code = ("import sys, runpy\n"
            "sys.meta_path[:] = [f for f in sys.meta_path\n"
            "                    if 'editable' not in type(f).__module__.lower()\n"
            "                    and 'editable' not in getattr(f, '__name__', '').lower()]\n"
            "sys.argv = ['main.py', 'ships']\n"
            "import importlib.util\n"
            "assert importlib.util.find_spec('shiphandling') is None, 'still installed'\n"
            "runpy.run_path('main.py', run_name='__main__')\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout == run_cli("ships").stdout


def test_pip_show_displays_licence_authors_and_classifiers():
    r = subprocess.run([sys.executable, "-m", "pip", "show", "--verbose", "shiphandling"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    assert "License-Expression: BSD-3-Clause" in r.stdout
    assert "Author-email: The shiphandling developers" in r.stdout
    assert "Intended Audience :: Science/Research" in r.stdout
    assert (ROOT / "LICENSE").read_text().startswith("BSD 3-Clause License")


def test_the_extras_split_the_station_and_the_cluster_from_the_analysis():
    project = PYPROJECT["project"]
    core = " ".join(project["dependencies"])
    assert "pygame" not in core and "dask" not in core
    extras = project["optional-dependencies"]
    assert any(d.startswith("pygame") for d in extras["station"])
    assert any(d.startswith("dask") for d in extras["cluster"])
    make = (ROOT / "Makefile").read_text()
    assert "'.[all,test]'" in make         # make installs everything


def test_the_citation_file_validates_against_the_cff_schema():
    import jsonschema
    import yaml

    cff = yaml.safe_load((ROOT / "CITATION.cff").read_text())
    schema = json.loads((ROOT / "tests" / "fixtures" / "cff" / "schema-1.2.0.json").read_text())
    jsonschema.validate(cff, schema, format_checker=jsonschema.FormatChecker())
    assert cff["version"] == version("shiphandling")
    assert cff["license"] == PYPROJECT["project"]["license"]
    with pytest.raises(jsonschema.ValidationError):          # the check can fail
        jsonschema.validate({**cff, "license": "not-a-licence"}, schema)


@pytest.mark.parametrize("missing, argv, extra", [
    ("pygame", ["monitor", "{study}", "--png", "{tmp}/m.png"], "station"),
    ("dask", ["batch", "--protocol", "{proto}", "--participants", "2", "--scheduler",
              "tcp://127.0.0.1:1", "--out", "{tmp}/b"], "cluster")], ids=["station", "cluster"])
def test_a_command_that_needs_an_extra_says_which(tmp_path, missing, argv, extra):
    """An analysis-only install (no extras) gave a ModuleNotFoundError traceback for the
    station, the monitor and batch --scheduler."""
    from helpers import write_protocol

    proto = write_protocol(tmp_path / "p.toml", '[[block.trial]]\nname = "a"\nship = "A10-10"\n'
                           'sea = "heavy"\nduration_s = 60.0\n')
    study = tmp_path / "s"
    assert run_cli("simulate", "--protocol", proto, "--out", study).returncode == 0
    args = [a.format(study=study, tmp=tmp_path, proto=proto) for a in argv]
    code = (f"import sys\nsys.modules[{missing!r}] = None\n"      # as if not installed
            f"from shiphandling.main import main\nsys.exit(main({args!r}))\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr, r.stderr
    assert f"pip install 'shiphandling[{extra}]'" in r.stderr and missing in r.stderr
