"""``export``: a study as tidy tables for R, MATLAB and pandas, with its data dictionary.

- ``trials.csv`` (always), ``trials.parquet`` and ``trials.mat`` (as asked): one row per
  trial attempt. The study catalogue's columns (identity, condition, status, scores, loop
  measures, questionnaire answers), then every figure the trial's analysis adds, flattened
  from its ``scores_json`` (flags as a list and one boolean each, interval bounds,
  resolution, the McRuer fit with standard errors, the scores, the estimator's settings),
  the ship's numbers, the software and its environment (experiments.export_fields,
  experiments.provenance).
- Each column's type is the data dictionary's (experiments.data_dictionary.study_type),
  never inferred from the values: numbers are float (NaN when absent) in every format,
  booleans nullable, times UTC timestamps. Parquet carries each field's unit and
  description in its field metadata; the .mat file holds one struct ``trials`` (a field
  per column: ``struct2table(trials)`` in MATLAB; booleans as 1/0/NaN, text and times as
  cell arrays of char) and the structs ``trials_units`` and ``trials_descriptions``.
- ``participant_models.csv`` (and the other formats) when ``study predict`` stored the
  participants' operator models beside the study (docs/prediction.md).
- ``samples/<participant>__<trial folder>.csv`` (and ``.parquet`` / ``.mat``) for the trials
  asked for with ``samples``: their per-sample logs as recorded.
- ``datapackage.json``: a Frictionless Data package describing every file written (the
  CSVs as tabular resources with their Table Schemas; Parquet and .mat as resources of
  their formats), with the software version and environment. The study folder gets one
  too, describing every trial's ``samples.csv`` where it lies.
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
from .data_dictionary import (MODELS_FILE, declared_unit, describe, model_schema, sample_types,
                              study_schema, study_type, table_schema)
from .export_fields import export_columns, flat_fields
from .provenance import ENV_COLUMNS, environment, flat_environment
from .trial_log import SAMPLES, TrialLogError, read_sidecar, read_trial, software_version

__all__ = ["FORMATS", "study_table", "export_study", "study_datapackage", "typed"]

FORMATS = ("csv", "parquet", "mat")
_DROP = ("scores_json",)
_PANDAS_TYPES = {"number": "float64", "integer": "Int64", "boolean": "boolean",
                 "string": "string"}


def _sidecar(folder: Path) -> dict:
    """The trial's sidecar, {} when it cannot be read (its row says so: problems)."""
    try:
        return read_sidecar(folder)
    except TrialLogError:
        return {}


def _missing(v) -> bool:
    return v is None or v is pd.NA or (isinstance(v, float) and math.isnan(v))


def _scores(text) -> dict | None:
    if not isinstance(text, str) or not text:
        return None
    try:
        d = json.loads(text)
    except ValueError:
        return None
    return d if isinstance(d, dict) else None


def typed(frame: pd.DataFrame) -> pd.DataFrame:
    """``frame`` with every column cast to its data-dictionary type: numbers float64
    (NaN when absent), integers Int64, booleans and text nullable, times UTC datetimes."""
    out = {}
    for c in frame.columns:
        t, s = study_type(c), frame[c]
        if t == "datetime":
            out[c] = pd.to_datetime(s, utc=True, errors="coerce", format="ISO8601")
        elif t == "boolean":
            out[c] = s.map(lambda v: pd.NA if _missing(v) else bool(v)).astype("boolean")
        elif t in ("number", "integer"):
            out[c] = pd.to_numeric(s, errors="coerce").astype(_PANDAS_TYPES[t])
        else:
            out[c] = s.map(lambda v: pd.NA if _missing(v) else str(v)).astype("string")
    return pd.DataFrame(out, index=frame.index)


def study_table(study_dir: Path) -> pd.DataFrame:
    """The tidy one-row-per-trial table of a study: its catalogue's columns, the fields
    each trial's analysis adds (experiments.export_fields), and the environment each
    trial's sidecar records as ``env_*`` columns, typed by the data dictionary."""
    study_dir = Path(study_dir)
    with Catalogue(study_dir) as cat:
        frame = cat.frame()
    scores = [_scores(v) for v in frame.get("scores_json", [None] * len(frame))]
    frame = frame.drop(columns=[c for c in _DROP if c in frame]).reset_index(drop=True)
    metas = [_sidecar(study_dir / p) for p in frame["path"]]
    added = pd.DataFrame([flat_fields(sc, m.get("spec") if isinstance(m.get("spec"), dict)
                                      else None, m) for sc, m in zip(scores, metas)],
                         index=frame.index, columns=[f.name for f in export_columns()])
    env = pd.DataFrame([flat_environment(m.get("environment") if isinstance(
        m.get("environment"), dict) else None) for m in metas], index=frame.index,
        columns=[f"env_{c}" for c in ENV_COLUMNS])
    return typed(pd.concat([frame, added, env], axis=1))


def _csv_ready(frame: pd.DataFrame) -> pd.DataFrame:
    """Times as ISO 8601 text with a Z (what a Table Schema datetime reads)."""
    out = frame.copy()
    for c in out.columns:
        if isinstance(out[c].dtype, pd.DatetimeTZDtype):
            out[c] = out[c].dt.strftime("%Y-%m-%dT%H:%M:%S.%fZ").astype("string")
    return out


def _parquet(frame: pd.DataFrame, path: Path, described: bool) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.Table.from_pandas(frame, preserve_index=False)
    if described:
        fields = []
        for f in table.schema:
            meta = {"description": describe(f.name)}
            if declared_unit(f.name):
                meta["unit"] = declared_unit(f.name)
            fields.append(f.with_metadata(meta))
        table = table.cast(pa.schema(fields, metadata=table.schema.metadata))
    pq.write_table(table, path)


def _mat_column(s: pd.Series):
    if isinstance(s.dtype, pd.DatetimeTZDtype):
        s = s.dt.strftime("%Y-%m-%dT%H:%M:%S.%fZ")
    if pd.api.types.is_bool_dtype(s) or pd.api.types.is_numeric_dtype(s):
        return s.astype("Float64").to_numpy(dtype=float, na_value=np.nan)
    values = np.empty(len(s), dtype=object)
    values[:] = ["" if _missing(v) else str(v) for v in s]
    return values


def _mat(frame: pd.DataFrame, path: Path, name: str | None) -> None:
    from scipy.io import savemat

    columns = {c: _mat_column(frame[c]) for c in frame.columns}
    if name is None:                     # a sample log: one variable per column, as before
        savemat(path, columns, oned_as="column")
        return
    savemat(path, {name: columns,
                   f"{name}_units": {c: declared_unit(c) for c in frame.columns},
                   f"{name}_descriptions": {c: describe(c) for c in frame.columns}},
            oned_as="column")


def _write(frame: pd.DataFrame, stem: Path, formats, study: bool) -> list[Path]:
    """``frame`` as ``stem``.csv/.parquet/.mat; ``study`` marks the study table (typed,
    described: units in Parquet's field metadata, the .mat as one struct)."""
    out = []
    for fmt in formats:
        path = stem.with_suffix(f".{fmt}")
        if fmt == "csv":
            _csv_ready(frame).to_csv(path, index=False, na_rep="")
        elif fmt == "parquet":
            _parquet(frame, path, study)
        elif fmt == "mat":
            _mat(frame, path, "trials" if study else None)
        out.append(path)
    return out


_MEDIA = {"csv": "text/csv", "parquet": "application/vnd.apache.parquet",
          "mat": "application/x-matlab-data"}


def _slug(text: str) -> str:
    words = "".join(ch if ch.isalnum() else " " for ch in text.lower()).split()
    return "-".join(words)


def _resource(name: str, path: str, schema: dict, description: str) -> dict:
    return {"name": name, "path": path, "profile": "tabular-data-resource", "format": "csv",
            "mediatype": "text/csv", "encoding": "utf-8", "description": description,
            "schema": schema}


def _file_resource(name: str, path: str, fmt: str, description: str) -> dict:
    """A Parquet or .mat file: described (name, format, media type, what it holds), its
    columns those of the CSV resource it repeats."""
    return {"name": f"{name}-{fmt}", "path": path, "type": "file", "format": fmt,
            "mediatype": _MEDIA[fmt], "description": description}


def _sample_resource(key: str, rel: str, columns) -> dict:
    return _resource(f"samples-{_slug(key)}"[:120], rel,
                     table_schema(columns, sample_types(columns)),
                     f"per-sample log of trial {key} (columns: experiments/data_dictionary.py)")


def _resources(name: str, stem: str, formats, schema: dict, description: str) -> list[dict]:
    """The CSV resource and one file resource per other format written."""
    out = [_resource(name, f"{stem}.csv", schema, description)]
    for fmt in formats:
        if fmt != "csv":
            out.append(_file_resource(name, f"{stem}.{fmt}", fmt,
                                      f"{description}, as {fmt} (the columns of {stem}.csv)"))
    return out


def _models_table(study_dir: Path) -> pd.DataFrame | None:
    """The participant models ``study predict`` stored beside the study, typed by the
    data dictionary (None when there are none)."""
    path = study_dir / MODELS_FILE
    if not path.exists():
        return None
    frame = pd.read_csv(path, dtype=str, keep_default_na=False)
    types = {f["name"]: f["type"] for f in model_schema(list(frame.columns))["fields"]}
    out = pd.DataFrame(index=frame.index)
    for c in frame.columns:
        v = frame[c].replace("", None)
        if types[c] == "number":
            out[c] = pd.to_numeric(v, errors="coerce").astype("float64")
        elif types[c] == "integer":
            out[c] = pd.to_numeric(v, errors="coerce").astype("Int64")
        elif types[c] == "boolean":
            out[c] = v.map({"True": True, "False": False}).astype("boolean")
        else:
            out[c] = v.astype("string")
    return out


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
    written = _write(table, out_dir / "trials", formats, study=True)
    keys = list(table["key"]) if list(samples) == ["all"] else list(samples)
    unknown = [k for k in keys if k not in set(table["key"])]
    if unknown:
        raise ValueError(f"no trial {unknown[0]!r} in {study_dir}; keys are the `key` column of "
                         "trials.csv (e.g. virtual-1/02-main-A10-10)")
    resources = _resources("trials", "trials", formats, study_schema(list(table.columns)),
                           "one row per trial attempt")
    models = _models_table(study_dir)
    if models is not None:
        written += _write(models, out_dir / "participant_models", formats, study=False)
        resources += _resources("participant-models", "participant_models", formats,
                                model_schema(list(models.columns)),
                                "one row per participant: the operator model `study predict` "
                                "fitted (docs/prediction.md)")
    for key in keys:
        log = read_trial(study_dir / key)
        stem = out_dir / "samples" / key.replace("/", "__")
        stem.parent.mkdir(parents=True, exist_ok=True)
        written += _write(log.frame, stem, formats, study=False)
        columns = list(log.frame.columns)
        resources += _resources(f"samples-{_slug(key)}"[:120], f"samples/{stem.name}", formats,
                                table_schema(columns, sample_types(columns)),
                                f"per-sample log of trial {key}")
    package = _package(study_dir.name, resources)
    package["environment"] = environment()
    package["software_version"] = software_version()
    (out_dir / "datapackage.json").write_text(json.dumps(package, indent=2) + "\n")
    study_datapackage(study_dir)
    return {"out": str(out_dir), "trials": len(table), "samples": len(keys),
            "files": [str(p) for p in written], "datapackage": str(out_dir / "datapackage.json")}


def _package(name: str, resources: list[dict]) -> dict:
    clean = "".join(ch if ch.isalnum() or ch in "-_." else "-" for ch in name.lower()) or "study"
    tabular = all(r.get("profile") == "tabular-data-resource" for r in resources)
    return {"name": clean, "profile": "tabular-data-package" if tabular else "data-package",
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
        rel = samples.relative_to(study_dir)
        resources.append(_sample_resource(str(rel.parent), str(rel), columns))
    path = study_dir / "datapackage.json"
    path.write_text(json.dumps(_package(study_dir.name, resources), indent=2) + "\n")
    return path
