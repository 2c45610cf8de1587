"""``export``: a study as tidy tables for R, MATLAB and pandas, with its data dictionary.

- ``trials.csv`` (always), ``trials.parquet`` and ``trials.mat`` (as asked): one row per
  trial attempt, the study catalogue's columns (identity, condition, status, scores, loop
  measures, describing-function summary, questionnaire answers), ``scores_json`` left out
  (the figures it holds beyond the columns are in ``analyze --json``);
- ``samples/<participant>__<trial folder>.csv`` (and ``.parquet`` / ``.mat``) for the trials
  asked for with ``samples``: their per-sample logs as recorded;
- ``datapackage.json``: a Frictionless Data package of the CSV resources, each with its Table
  Schema (experiments.data_dictionary: name, type, unit, description). The study folder
  gets one too, describing every trial's ``samples.csv`` where it lies.

MATLAB files hold one variable per column (``scipy.io.savemat``; text as cell arrays,
missing numbers as NaN), column names as they are (all valid MATLAB identifiers).
"""

from __future__ import annotations

import csv
import json
import math
import os
from pathlib import Path

import numpy as np
import pandas as pd

from .catalogue import Catalogue
from .provenance import ENV_COLUMNS, environment, environment_of, flat_environment
from .data_dictionary import sample_types, study_types, table_schema
from .trial_log import SAMPLES, read_trial, software_version

__all__ = ["FORMATS", "study_table", "export_study", "study_datapackage"]

FORMATS = ("csv", "parquet", "mat")
_DROP = ("scores_json",)


def study_table(study_dir: Path) -> pd.DataFrame:
    """The tidy one-row-per-trial table of a study (its catalogue), with the environment
    each trial's sidecar records as ``env_*`` columns (experiments.provenance)."""
    with Catalogue(study_dir) as cat:
        frame = cat.frame()
    frame = frame.drop(columns=[c for c in _DROP if c in frame]).reset_index(drop=True)
    env = pd.DataFrame([flat_environment(environment_of(Path(study_dir) / p))
                        for p in frame["path"]], index=frame.index,
                       columns=[f"env_{c}" for c in ENV_COLUMNS], dtype=object)
    return pd.concat([frame, env.astype("string")], axis=1)


def _write(frame: pd.DataFrame, stem: Path, formats) -> list[Path]:
    out = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        if fmt == "csv":
            frame.to_csv(path, index=False, na_rep="")
        elif fmt == "parquet":
            frame.to_parquet(path, index=False)
        elif fmt == "mat":
            from scipy.io import savemat

            savemat(path, {c: _mat_column(frame[c]) for c in frame.columns}, oned_as="column")
        out.append(path)
    return out


def _mat_column(s: pd.Series):
    if pd.api.types.is_numeric_dtype(s) or pd.api.types.is_bool_dtype(s):
        return s.to_numpy(dtype=float)
    values = np.empty(len(s), dtype=object)
    values[:] = ["" if (v is None or (isinstance(v, float) and math.isnan(v))) else str(v)
                 for v in s]
    return values


def _resource(name: str, path: str, schema: dict, description: str) -> dict:
    return {"name": name, "path": path, "profile": "tabular-data-resource", "format": "csv",
            "mediatype": "text/csv", "encoding": "utf-8", "description": description,
            "schema": schema}


def _sample_resource(rel: str, columns) -> dict:
    name = "samples-" + "".join(ch if ch.isalnum() else "-" for ch in rel.lower()).strip("-")
    return _resource(name[:120], rel, table_schema(columns, sample_types(columns)),
                     "per-sample log of one trial (columns: experiments/data_dictionary.py)")


def export_study(study_dir: Path, out_dir: Path, formats=("csv",), samples=()) -> dict:
    """Write the study table and the ``samples`` trials (keys as in the table, or
    ``["all"]``) into ``out_dir`` in ``formats``; returns what was written."""
    study_dir, out_dir = Path(study_dir), Path(out_dir)
    bad = [f for f in formats if f not in FORMATS]
    if bad or not formats:
        raise ValueError(f"--format must be a comma-separated list from {list(FORMATS)}, "
                         f"got {list(formats)}")
    if not study_dir.is_dir():
        raise ValueError(f"no study folder {str(study_dir)!r}")
    table = study_table(study_dir)
    if table.empty:
        raise ValueError(f"{study_dir} has no catalogued trials (run `analyze` or "
                         "`trials reindex` first)")
    if out_dir.resolve() == study_dir.resolve():
        raise ValueError("--out must not be the study folder itself")
    out_dir.mkdir(parents=True, exist_ok=True)
    formats = ("csv", *[f for f in formats if f != "csv"])
    written = _write(table, out_dir / "trials", formats)
    keys = list(table["key"]) if list(samples) == ["all"] else list(samples)
    unknown = [k for k in keys if k not in set(table["key"])]
    if unknown:
        raise ValueError(f"no trial {unknown[0]!r} in {study_dir}; keys are the `key` column of "
                         "trials.csv (e.g. virtual-1/02-main-A10-10)")
    resources = [_resource("trials", "trials.csv", table_schema(
        list(table.columns), study_types(dict(table.dtypes))), "one row per trial attempt")]
    for key in keys:
        log = read_trial(study_dir / key)
        stem = out_dir / "samples" / key.replace("/", "__")
        stem.parent.mkdir(parents=True, exist_ok=True)
        written += _write(log.frame, stem, formats)
        resources.append(_sample_resource(f"samples/{stem.name}.csv", list(log.frame.columns)))
    package = _package(study_dir.name, resources)
    package["environment"] = environment()
    package["software_version"] = software_version()
    (out_dir / "datapackage.json").write_text(json.dumps(package, indent=2) + "\n")
    study_datapackage(study_dir)
    return {"out": str(out_dir), "trials": len(table), "samples": len(keys),
            "files": [str(p) for p in written], "datapackage": str(out_dir / "datapackage.json")}


def _package(name: str, resources: list[dict]) -> dict:
    clean = "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in name.lower()) or "study"
    return {"name": clean, "profile": "tabular-data-package",
            "description": "Trials of a ship-handling study (shiphandling); units in each "
                           "field's 'unit', descriptions from experiments/data_dictionary.py",
            "resources": resources}


def study_datapackage(study_dir: Path) -> Path | None:
    """``STUDY/datapackage.json`` describing every trial's samples.csv in place (None,
    and nothing written, for a study folder that cannot be written: an archive)."""
    study_dir = Path(study_dir)
    if not os.access(study_dir, os.W_OK):
        return None
    resources = []
    for samples in sorted(study_dir.rglob(SAMPLES)):
        try:                     # the header is enough: the columns the writer wrote
            with open(samples, encoding="utf-8") as f:
                columns = next(csv.reader([f.readline()]))
        except (OSError, StopIteration, UnicodeDecodeError):
            continue
        if not columns or columns[0] != "t_s":
            continue
        rel = str(samples.relative_to(study_dir))
        resources.append(_sample_resource(rel, columns))
    path = study_dir / "datapackage.json"
    path.write_text(json.dumps(_package(study_dir.name, resources), indent=2) + "\n")
    return path
