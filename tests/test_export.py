"""`export` (issue 18 item 2, issue 33 item 2): the study table, with every field the
analysis adds, round-trips through CSV, Parquet and MATLAB with the data dictionary's
types and units, sample logs too, and the data packages validate with frictionless and
describe every file written; every column the code writes has a unit and a description."""

from __future__ import annotations

import json
import re

import frictionless
import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest
from helpers import run_cli, write_protocol
from scipy.io import loadmat

from shiphandling.experiments.catalogue import Catalogue
from shiphandling.analysis.helmsman.flags import QUALITY_FLAGS
from shiphandling.experiments.data_dictionary import declared_unit, describe, study_type, table_schema, unit_of
from shiphandling.experiments.export import study_table
from shiphandling.experiments.export_fields import export_columns
from shiphandling.experiments.kinds.course.session import COLUMNS
from shiphandling.experiments.kinds.dp.session import dp_columns
from shiphandling.experiments.trial_log import read_trial
from shiphandling.shipdata.ships import load_ship

MIXED = ('[[block.trial]]\nname = "course"\nship = "A10-4"\nsea = "heavy"\nduration_s = 30.0\n'
         'run_in_s = 5.0\n\n[[block.trial]]\nname = "long"\nship = "A10-10"\nsea = "heavy"\n'
         'duration_s = 600.0\n\n[[block.trial]]\nname = "dp"\nkind = "dp"\nallocator = "explicit"\n'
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


def _export(study, out, *extra):
    r = run_cli("export", study, "--format", "csv,parquet,mat", "--out", out, "--json", *extra)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_export_round_trips_and_validates(study, tmp_path):
    out = tmp_path / "out"
    _export(study, out, "--samples", "all")
    truth = study_table(study)
    with Catalogue(study) as cat:
        catalogue = cat.frame().drop(columns=["scores_json"])
    assert list(truth.columns[:len(catalogue.columns)]) == list(catalogue.columns)
    for c in ("key", "rms_heading_deg", "status", "sequence"):     # the catalogue's rows, as they are
        assert _text(truth[c]) == _text(catalogue[c]), c
    parquet = pd.read_parquet(out / "trials.parquet")
    pd.testing.assert_frame_equal(parquet, truth)
    assert (parquet["env_numpy"] == np.__version__).all()      # what made each log
    csv = pd.read_csv(out / "trials.csv")
    for c in truth.columns:
        if pd.api.types.is_bool_dtype(truth[c]) or pd.api.types.is_numeric_dtype(truth[c]):
            np.testing.assert_array_equal(csv[c].astype("Float64").to_numpy(float, na_value=np.nan),
                                          truth[c].astype("Float64").to_numpy(float, na_value=np.nan))
        elif isinstance(truth[c].dtype, pd.DatetimeTZDtype):
            assert (pd.to_datetime(csv[c], utc=True) == truth[c]).all(), c
        else:
            assert _text(csv[c]) == _text(truth[c]), c
    mat = loadmat(out / "trials.mat", simplify_cells=True)
    np.testing.assert_array_equal(mat["trials"]["rms_heading_deg"], truth["rms_heading_deg"].to_numpy(float))
    assert list(mat["trials"]["key"]) == list(truth["key"])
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
    assert [f["name"] for f in fields] == list(truth.columns)


def test_every_file_written_is_in_the_package_under_a_plain_name(study, tmp_path):
    """The package described only the CSVs, and a sample log's resource was called
    samples-samples-virtual-1--02-main-a10-10-csv."""
    out = tmp_path / "out"
    _export(study, out, "--samples", "all")
    package = json.loads((out / "datapackage.json").read_text())
    written = {str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()} - {"datapackage.json"}
    assert {r["path"] for r in package["resources"]} == written
    names = [r["name"] for r in package["resources"]]
    assert len(set(names)) == len(names)
    key = study_table(study)["key"].iloc[0]
    plain = "samples-" + key.lower().replace("/", "-")
    assert plain in names and f"{plain}-parquet" in names and f"{plain}-mat" in names
    assert not any("samples-samples" in n or n.endswith("-csv") or "--" in n for n in names)
    assert package["software_version"] and package["environment"]["numpy"] == np.__version__


def test_the_export_carries_every_field_the_analysis_adds(study, tmp_path):
    """scores_json was left out: flags, intervals, the McRuer fit, rms helm... were in no
    export. Every figure of `analyze --json` is now a column, equal to it."""
    analysed = {d["key"]: d for d in json.loads(run_cli("analyze", study, "--json").stdout)}
    table = study_table(study).set_index("key")
    course = next(k for k, d in analysed.items() if d.get("kind", "course") == "course"
                  and d["crossover_ci_rad_s"] is not None)
    row, d = table.loc[course], analysed[course]
    assert row["crossover_ci_low_rad_s"] == d["crossover_ci_rad_s"][0]
    assert row["phase_margin_ci_high_deg"] == d["phase_margin_ci_deg"][1]
    assert row["helmsman_lead_ci_low_deg"] == d["helmsman_lead_ci_deg"][0]
    assert bool(row["crossover_resolved"]) == d["crossover_resolved"]
    assert row["mcruer_Kp"] == d["mcruer_fit"]["params"]["Kp"]
    assert row["mcruer_TL_std_s"] == d["mcruer_fit"]["std"]["TL"]
    assert row["rms_helm_deg"] == d["scores"]["rms_helm_deg"]
    assert row["rms_yaw_rate_degps"] == d["scores"]["rms_yaw_rate_degps"]
    assert row["rudder_reversals_per_min"] == d["scores"]["rudder_reversals_per_min"]
    assert row["time_outside_tolerance_s"] == d["scores"]["time_outside_tolerance_s"]
    assert row["L_over_V_s"] == d["L_over_V"] and row["segment_s"] == d["segment_s"]
    assert row["omega_theta_c_rad_s"] == d["omega_theta_c"]
    assert row["ship_K_per_s"] == load_ship(d["ship"]).K
    assert (row["flags"] or "") == "|".join(d["flags"])
    for code in QUALITY_FLAGS:
        assert bool(row[f"flag_{code}"]) == (code in d["flags"]), code
    short = next(k for k, d in analysed.items() if "trial_too_short" in d.get("flags", []))
    assert table.loc[short, "needed_trial_s"] == analysed[short]["needed_trial_s"]
    dp = next(k for k, d in analysed.items() if d.get("kind") == "dp")
    assert table.loc[dp, "max_position_m"] == analysed[dp]["max_position_m"]
    assert pd.isna(table.loc[dp, "flag_nonlinear"])          # not checked, not "False"
    # nothing of the JSON is left out: each leaf is a column (or named here as not one)
    covered = {f.path[:i] for f in export_columns() for i in range(1, len(f.path) + 1)}
    covered |= {(c,) for c in table.reset_index().columns}       # (an absent fit or interval: None)
    missing = {path for d in analysed.values() for path in _leaves(d)
               if path not in covered and path[:1] not in _NOT_COLUMNS and path not in _NOT_COLUMNS}
    assert not missing


_NOT_COLUMNS = {
    *[(k,) for k in ("omega", "gain_db", "phase_deg", "coherence", "radius", "gain_lo_db",
                     "gain_hi_db", "phase_halfwidth_deg", "resolved")],  # per-bin: analyze --json
    ("thrusters",),                        # per thruster: analyze --json
    ("vessel",), ("weather",),             # the DP trial's condition: the ship and sea columns
    ("mcruer_fit", "aic"), ("mcruer_fit", "TN"), ("mcruer_fit", "params"), ("mcruer_fit", "std"),
    ("scores", "rms_heading_deg"), ("scores", "rms_rudder_deg"),    # columns of the catalogue
    ("linearity", "nonlinear"), ("stationarity", "time_varying"),   # flag_nonlinear, flag_time_varying
    ("estimator_options", "include_flagged"),
    *[("local_loop", k, end) for k in ("crossover_ci_rad_s", "phase_margin_ci_deg",
                                       "helmsman_lead_ci_deg")
      for end in (0, 1)],                  # the reported intervals when identified
}


def _leaves(d, prefix=()):
    for k, v in d.items():
        path = (*prefix, k)
        if isinstance(v, dict) and v and path not in _NOT_COLUMNS:
            yield from _leaves(v, path)
        elif isinstance(v, list) and len(v) == 2 and all(isinstance(x, (int, float)) for x in v):
            yield from ((*path, i) for i in range(2))
        else:
            yield path


def test_a_column_has_one_type_in_every_study(study, tmp_path):
    """Columns empty in a study (tlx_raw, rms_position_m, ...) became text in the schema,
    null in Parquet and char in .mat, so two studies disagreed on a column's type."""
    proto = write_protocol(tmp_path / "dp.toml", "[[block.trial]]" + MIXED.split("[[block.trial]]")[3])
    assert 'kind = "dp"' in proto.read_text()
    other = tmp_path / "dp-study"
    assert run_cli("batch", "--protocol", proto, "--participants", "1", "--out", other).returncode == 0
    assert run_cli("analyze", other).returncode == 0
    _export(study, tmp_path / "a")
    _export(other, tmp_path / "b")
    a, b = (pq.read_schema(tmp_path / x / "trials.parquet") for x in "ab")
    assert [(f.name, str(f.type)) for f in a] == [(f.name, str(f.type)) for f in b]
    assert str(a.field("tlx_raw").type) == "double" and str(a.field("start_utc").type).startswith("timestamp")
    ma, mb = (loadmat(tmp_path / x / "trials.mat")["trials"][0, 0] for x in "ab")
    assert [(n, ma[n].dtype.kind) for n in ma.dtype.names] == [(n, mb[n].dtype.kind) for n in mb.dtype.names]
    for empty in (ma["tlx_raw"], mb["crossover_rad_s"], mb["mcruer_Kp"]):    # NaN, not ''
        assert empty.dtype == np.float64 and np.isnan(empty).all()
    schemas = [json.loads((tmp_path / x / "datapackage.json").read_text())["resources"][0]["schema"]
               for x in "ab"]
    assert schemas[0] == schemas[1]


def test_units_agree_with_the_column_tables_and_travel_with_the_data(study, tmp_path):
    """crossover_rad_s had the unit 's'; Parquet and .mat carried no units; `load
    trials.mat` made 35 variables, one of them `path`, MATLAB's own function."""
    _export(study, tmp_path / "o")
    fields = json.loads((tmp_path / "o" / "datapackage.json").read_text())["resources"][0]["schema"]["fields"]
    for f in fields:
        assert f.get("unit", "") == declared_unit(f["name"]) == unit_of(f["name"]), f["name"]
        assert f["type"] == study_type(f["name"]) and f["description"]
    assert {f["name"]: f.get("unit") for f in fields}["crossover_rad_s"] == "rad/s"
    schema = pq.read_schema(tmp_path / "o" / "trials.parquet")
    for f in fields:
        meta = schema.field(f["name"]).metadata or {}
        assert meta.get(b"unit", b"").decode() == f.get("unit", ""), f["name"]
    mat = loadmat(tmp_path / "o" / "trials.mat", simplify_cells=True)
    assert sorted(k for k in mat if not k.startswith("__")) == [
        "trials", "trials_descriptions", "trials_units"]
    assert mat["trials_units"]["crossover_rad_s"] == "rad/s"
    assert all(re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,62}", f["name"]) for f in fields)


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


def test_every_flag_the_analysis_raises_has_a_column():
    """The flag_<code> columns come from analysis/helmsman/flags.py; a flag raised in the
    code but missing there would have no column (TrialAnalysis.flag refuses it)."""
    from pathlib import Path

    import shiphandling.analysis as analysis

    raised = {m for f in Path(analysis.__file__).parent.rglob("*.py")
              for m in re.findall(r"\.flag\(\s*\"([a-z_]+)\"", f.read_text())}
    assert raised and raised <= set(QUALITY_FLAGS), raised - set(QUALITY_FLAGS)
    from shiphandling.analysis.helmsman.trial import TrialAnalysis

    with pytest.raises(KeyError, match="flags.py"):
        TrialAnalysis.flag(TrialAnalysis.__new__(TrialAnalysis), "made_up", "")

