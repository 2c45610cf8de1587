"""`export` (issue 18 item 2): the study table round-trips through CSV, Parquet and MATLAB,
sample logs too, and the data packages validate with frictionless; every column the code
writes has a unit and a description."""

from __future__ import annotations

import json

import frictionless
import numpy as np
import pandas as pd
import pytest
from helpers import run_cli, write_protocol
from scipy.io import loadmat

from shiphandling.experiments.catalogue import Catalogue
from shiphandling.experiments.data_dictionary import describe, table_schema, unit_of
from shiphandling.experiments.kinds.course.session import COLUMNS
from shiphandling.experiments.kinds.dp.session import dp_columns
from shiphandling.experiments.trial_log import read_trial

MIXED = ('[[block.trial]]\nname = "course"\nship = "A10-4"\nsea = "heavy"\nduration_s = 30.0\n'
         'run_in_s = 5.0\n\n[[block.trial]]\nname = "dp"\nkind = "dp"\nallocator = "explicit"\n'
         'weather = "moderate"\nduration_s = 30.0\nrun_in_s = 5.0\n')


def _text(s) -> list[str]:
    return ["" if pd.isna(v) else str(v) for v in s]


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    proto = write_protocol(tmp / "p.toml", MIXED)
    s = tmp / "study"
    assert run_cli("batch", "--protocol", proto, "--participants", "2", "--out", s).returncode == 0
    assert run_cli("analyze", s).returncode == 0
    return s


def test_every_logged_and_catalogued_column_is_documented(study):
    with Catalogue(study) as cat:
        catalogue_columns = list(cat.frame().columns)
    for col in [*COLUMNS, *dp_columns(4), *catalogue_columns]:
        assert describe(col)                     # KeyError names an undocumented column
    assert unit_of("heading_error_deg") == "deg" and unit_of("thr3_thrust_N") == "N"
    assert unit_of("yaw_rate_degps") == "deg/s" and unit_of("N_cmd_Nm") == "N m"
    with pytest.raises(KeyError, match="no description"):
        describe("mystery_column")
    assert table_schema(["t_s"])["fields"][0]["unit"] == "s"


def test_export_round_trips_and_validates(study, tmp_path):
    out = tmp_path / "out"
    r = run_cli("export", study, "--format", "csv,parquet,mat", "--samples", "all", "--out", out,
                "--json")
    assert r.returncode == 0, r.stderr
    with Catalogue(study) as cat:
        truth = cat.frame().drop(columns=["scores_json"])
    parquet = pd.read_parquet(out / "trials.parquet")
    env = [c for c in parquet.columns if c.startswith("env_")]
    pd.testing.assert_frame_equal(parquet.drop(columns=env), truth)
    assert (parquet["env_numpy"] == np.__version__).all()      # what made each log
    csv = pd.read_csv(out / "trials.csv")
    for c in truth.columns:
        if pd.api.types.is_numeric_dtype(truth[c]):
            np.testing.assert_array_equal(csv[c].to_numpy(float), truth[c].to_numpy(float))
        else:
            assert _text(csv[c]) == _text(truth[c]), c
    mat = loadmat(out / "trials.mat")
    np.testing.assert_array_equal(mat["rms_heading_deg"].ravel(), truth["rms_heading_deg"].to_numpy(float))
    assert [str(v[0]) for v in mat["key"].ravel()] == list(truth["key"])
    # sample logs as recorded
    key = truth.loc[truth["kind"] == "dp", "key"].iloc[0]
    frame = read_trial(study / key).frame
    back = pd.read_parquet(out / "samples" / f"{key.replace('/', '__')}.parquet")
    pd.testing.assert_frame_equal(back, frame)
    np.testing.assert_array_equal(
        loadmat(out / "samples" / f"{key.replace('/', '__')}.mat")["north_m"].ravel(),
        frame["north_m"].to_numpy())
    # both data packages are valid Frictionless packages
    for pkg in (out / "datapackage.json", study / "datapackage.json"):
        report = frictionless.validate(str(pkg))
        assert report.valid, report.flatten(["rowNumber", "fieldName", "type", "note"])[:5]
    fields = json.loads((out / "datapackage.json").read_text())["resources"][0]["schema"]["fields"]
    assert {f["name"] for f in fields} == set(truth.columns) | set(env)


@pytest.mark.parametrize("args, message", [
    (["--format", "xlsx"], "--format must be"),
    (["--samples", "nobody/01-x"], "no trial 'nobody/01-x'"),
])
def test_bad_export_requests_are_refused(study, tmp_path, args, message):
    r = run_cli("export", study, "--out", tmp_path / "o", *args)
    assert r.returncode == 2 and message in r.stderr and "Traceback" not in r.stderr


def test_export_of_a_missing_or_empty_study_is_refused(tmp_path):
    r = run_cli("export", tmp_path / "none")
    assert r.returncode == 2 and "no study folder" in r.stderr
