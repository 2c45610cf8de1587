"""What made a log (issue 29 items 1-2): the sidecar's environment, replay exactness on
the same machine, and the reason a replay is only within tolerance elsewhere."""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import ROOT, run_cli

from shiphandling.experiments.provenance import LIBRARIES, environment, environment_differences
from shiphandling.experiments.trial_log import SAMPLES, SIDECAR


def _simulate(tmp_path, *extra):
    p = run_cli("simulate", "--ship", "A10-10", "--sea", "heavy", "--duration", 120,
                "--seed", 3, "--out", tmp_path / "s", "--json", *extra)
    assert p.returncode == 0, p.stderr
    return Path(json.loads(p.stdout)[0]["path"])


@pytest.fixture(scope="module")
def course_log(tmp_path_factory):
    return _simulate(tmp_path_factory.mktemp("prov"))


def test_a_sidecar_written_now_records_its_environment(course_log):
    meta = json.loads((course_log / SIDECAR).read_text())
    env = meta["environment"]
    assert meta["format_version"] == 3
    assert env["numpy"] == np.__version__
    import scipy
    assert env["scipy"] == scipy.__version__
    assert set(LIBRARIES) <= set(env) and env["python"].count(".") == 2
    assert env["cpu"] and env["platform"]
    assert any(b.get("user_api") == "blas" for b in env["blas"]), env["blas"]
    head = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "HEAD"], capture_output=True,
                          text=True)
    if head.returncode == 0:            # run from a checkout (make test always is)
        assert env["git_commit"] == head.stdout.strip()
        assert isinstance(env["git_dirty"], bool)


def test_trials_list_and_the_export_carry_the_environment(course_log, tmp_path):
    study = course_log.parents[1]
    rows = json.loads(run_cli("trials", "list", study, "--json").stdout)
    assert rows[0]["environment"]["numpy"] == np.__version__
    out = tmp_path / "export"
    r = run_cli("export", study, "--out", out)
    assert r.returncode == 0, r.stderr
    import pandas as pd
    table = pd.read_csv(out / "trials.csv")
    assert table["env_numpy"].iloc[0] == np.__version__
    assert table["env_git_commit"].notna().all()
    package = json.loads((out / "datapackage.json").read_text())
    assert package["environment"]["numpy"] == np.__version__


def test_a_replay_on_the_machine_that_wrote_the_log_is_bit_exact(course_log):
    r = run_cli("replay", course_log, "--check", "--json")
    assert r.returncode == 0, r.stderr
    e = json.loads(r.stdout)["exactness"]
    assert e["verdict"] == "exact" and e["max_difference"] == 0.0
    assert e["environment_differences"] == []
    text = run_cli("replay", course_log, "--check")
    assert "replay exact: bit for bit" in text.stdout


def test_a_dp_replay_on_the_same_machine_is_bit_exact(tmp_path):
    from test_dp_trials import dp_protocol

    p = run_cli("simulate", "--protocol", dp_protocol(tmp_path, duration=40.0),
                "--out", tmp_path / "s", "--json")
    assert p.returncode == 0, p.stderr
    for trial in json.loads(p.stdout):
        r = run_cli("replay", trial["path"], "--check", "--json")
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout)["exactness"]["verdict"] == "exact"


def test_a_log_from_another_environment_is_within_tolerance_and_says_why(course_log, tmp_path):
    """A log whose last bits differ (as another CPU kernel gives) and whose sidecar names
    another numpy and OPENBLAS_CORETYPE: the check passes within tolerance and names both.
    The other values are chosen unlike this machine's (one sets OPENBLAS_CORETYPE=Haswell
    in its environment, and the difference the test looked for was then none)."""
    import os
    import shutil
    other = tmp_path / "other" / course_log.parent.name / course_log.name     # same key
    shutil.copytree(course_log, other)
    meta = json.loads((other / SIDECAR).read_text())
    numpy_there = "1.26.4" if np.__version__ != "1.26.4" else "1.25.2"
    kernel_there = "SkylakeX" if os.environ.get("OPENBLAS_CORETYPE") == "Haswell" else "Haswell"
    meta["environment"].update(numpy=numpy_there, openblas_coretype=kernel_there)
    (other / SIDECAR).write_text(json.dumps(meta))
    lines = (other / SAMPLES).read_text().split("\n")
    col = lines[0].split(",").index("heading_rad")
    fields = lines[400].split(",")
    fields[col] = repr(float(fields[col]) * (1 + 1e-14) + 1e-15)
    lines[400] = ",".join(fields)
    (other / SAMPLES).write_text("\n".join(lines))
    import hashlib                     # the other machine recorded the file it wrote
    meta["samples_sha256"] = hashlib.sha256((other / SAMPLES).read_bytes()).hexdigest()
    (other / SIDECAR).write_text(json.dumps(meta))
    r = run_cli("replay", other, "--check")
    assert r.returncode == 0, r.stderr
    assert "replay within tolerance" in r.stdout
    assert f"numpy {numpy_there} -> {np.__version__}" in r.stdout
    assert f"openblas_coretype {kernel_there} -> " in r.stdout
    e = json.loads(run_cli("replay", other, "--check", "--json").stdout)["exactness"]
    assert e["verdict"] == "within_tolerance" and 0 < e["max_difference"] <= e["tolerance"]


def test_environment_differences_name_each_change():
    now = environment()
    assert environment_differences(now, now) == []
    old = dict(now, scipy="1.0.0", cpu="Another CPU", blas=[])
    diffs = environment_differences(old, now)
    assert f"scipy 1.0.0 -> {now['scipy']}" in diffs
    assert f"cpu Another CPU -> {now['cpu']}" in diffs
    assert any(d.startswith("BLAS none found -> ") for d in diffs)
    assert environment_differences(None, now) == [
        "the log records no environment (written before sidecar format 3)"]
