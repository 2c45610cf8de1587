"""Course-keeping logs from outside this simulator: another lab's station, another
simulator, a sea trial (``trials import``).

A foreign trial arrives as a CSV with one row per sample at a fixed time step and
these columns (any order; more columns are ignored):

========================  =====================================================
``t_s``                   time from the start of the trial, s, from 0, evenly spaced
``heading_deg``           the ship's heading, deg
``helm_cmd_deg``          the helmsman's command delta*, deg (+ = the sign of the
                          ship model's rudder: the Nomoto K of the ship named)
``rudder_deg``            the rudder angle delta, deg
``disturbance_degps``     the yaw-rate disturbance i(t) added at the output, deg/s
                          (Fig. 2.7): what (2.6) needs as the exogenous input
``course_deg``            optional: the ordered course, deg (default ``--course``)
``yaw_rate_degps``        optional: the indicated rate of turn r + i, deg/s (default:
                          the heading's central difference)
========================  =====================================================

The import names the ship model the loop measures use (a preset or a TOML file with
its Nomoto and gear constants), the sea, the participant and the trial, and writes the
samples as a trial log of this project through the trial life cycle (lock, sidecar,
checksum, catalogue), with the helmsman of operator kind ``external`` (``source``:
where the log came from) and the CSV's SHA-256 in the sidecar (``imported_from``).
From then on it is read, listed, analysed, exported and replayed like any other log;
``replay --check`` says that it cannot apply (the headings come from another
simulator), and nothing can run a trial with an ``external`` helmsman.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from shiphandling.shipdata.seas import load_sea
from shiphandling.shipdata.ships import load_ship
from shiphandling.sim.operator_params import ExternalParams
from shiphandling.sim.human_operators import wrap_errors
from shiphandling.sim.units import DEG
from shiphandling.specs.course import TrialSpec
from shiphandling.specs.identity import normalize_participant

from .binding import file_sha256
from .lifecycle import TrialLifecycle
from .trial_run import TrialRun

__all__ = ["ForeignLogError", "REQUIRED", "OPTIONAL", "read_foreign_csv", "import_trial",
           "MIN_SAMPLES"]

REQUIRED = ("t_s", "heading_deg", "helm_cmd_deg", "rudder_deg", "disturbance_degps")
OPTIONAL = ("course_deg", "yaw_rate_degps")
MIN_SAMPLES = 100


class ForeignLogError(ValueError):
    """A foreign CSV cannot be imported (the message names the file, column and line)."""


def read_foreign_csv(path: Path) -> dict[str, np.ndarray]:
    """The columns of :data:`REQUIRED` and those of :data:`OPTIONAL` present, as float
    arrays, checked: every value a finite number, at least MIN_SAMPLES rows, ``t_s``
    from 0 at a fixed step (relative jitter under 1e-6)."""
    import pandas as pd

    path = Path(path)
    try:
        frame = pd.read_csv(path, dtype=str, keep_default_na=False, skipinitialspace=True)
    except (OSError, UnicodeDecodeError, pd.errors.ParserError, pd.errors.EmptyDataError) as exc:
        raise ForeignLogError(f"{path}: cannot read it as a CSV file: {exc}") from None
    frame.columns = [str(c).strip().lstrip("\ufeff") for c in frame.columns]
    missing = [c for c in REQUIRED if c not in frame.columns]
    if missing:
        raise ForeignLogError(f"{path}: missing column(s) {missing}; a foreign log needs "
                              f"{list(REQUIRED)} (and may have {list(OPTIONAL)})")
    out = {}
    for name in REQUIRED + tuple(c for c in OPTIONAL if c in frame.columns):
        values = pd.to_numeric(frame[name], errors="coerce").to_numpy(float)
        bad = np.flatnonzero(~np.isfinite(values))
        if bad.size:
            k = int(bad[0])
            raise ForeignLogError(f"{path}: line {k + 2}: {name} is {frame[name].iloc[k]!r}, "
                                  "not a finite number")
        out[name] = values
    n = out["t_s"].size
    if n < MIN_SAMPLES:
        raise ForeignLogError(f"{path}: {n} samples; a trial needs at least {MIN_SAMPLES}")
    t = out["t_s"]
    dt = (t[-1] - t[0]) / (n - 1)
    if not dt > 0:
        raise ForeignLogError(f"{path}: t_s does not increase")
    if abs(t[0]) > 1e-6 * dt:
        raise ForeignLogError(f"{path}: t_s starts at {t[0]!r}; it must start at 0")
    jitter = np.abs(np.diff(t) - dt)
    if jitter.max() > 1e-6 * dt:
        k = int(np.argmax(jitter))
        raise ForeignLogError(f"{path}: line {k + 3}: t_s steps by {t[k + 1] - t[k]!r} s where "
                              f"the log's step is {dt!r} s; a log needs a fixed time step")
    return out


def foreign_spec(columns: dict, ship: str, sea: str, participant: str, trial: str,
                 study: str = "imported", run_in_s: float = 60.0, course_deg: float = 0.0,
                 source: str = "") -> TrialSpec:
    """The TrialSpec an imported log is filed under: the log's step and length, the
    ship model and sea named, the helmsman ``external``."""
    t = columns["t_s"]
    dt = float((t[-1] - t[0]) / (t.size - 1))
    rounded = round(dt, 9)
    dt = rounded if math.isclose(rounded, dt, rel_tol=1e-9) else dt
    duration = t.size * dt
    if not 0 <= run_in_s < duration:
        raise ForeignLogError(f"--run-in must be >= 0 s and shorter than the log "
                              f"({duration:g} s), got {run_in_s!r}")
    ship_p, sea_p = load_ship(ship), load_sea(sea)
    spec = TrialSpec(study=study, participant=normalize_participant(participant),
                     block="imported", sequence=1, trial=trial, ship=ship_p, sea=sea_p,
                     duration_s=duration, run_in_s=run_in_s, dt=dt, seed=0,
                     course_schedule=((0.0, course_deg * DEG),), device="external",
                     operator=ExternalParams(source))
    if spec.n_steps != t.size:
        raise ForeignLogError(f"a log of {t.size} samples at {dt!r} s does not make a whole "
                              f"number of steps ({spec.n_steps})")
    return spec


def _rows(columns: dict, spec: TrialSpec) -> list:
    """The log's columns in the order of experiments.kinds.course.session.COLUMNS: the
    file's degrees as given, the radian columns and the heading error derived."""
    n = columns["t_s"].size
    t = np.arange(n) * spec.dt
    heading = columns["heading_deg"] * DEG
    course = (columns["course_deg"] * DEG if "course_deg" in columns
              else spec.course_series(t))
    error = wrap_errors(course, heading)
    if "yaw_rate_degps" in columns:
        rate = columns["yaw_rate_degps"] * DEG
    else:
        rate = np.gradient(np.unwrap(heading), spec.dt)
    helm = columns["helm_cmd_deg"] * DEG
    dist = columns["disturbance_degps"] * DEG
    d = 180.0 / math.pi
    return [t, columns["heading_deg"], course * d, error * d, rate * d,
            columns["helm_cmd_deg"], columns["rudder_deg"], columns["disturbance_degps"],
            "nan", "nan", "", heading, helm, dist]


class _NotSteered:
    """The helm of an imported trial's session: it is never stepped (the samples come
    from the file)."""

    kind = "external"

    def command(self, obs):
        raise RuntimeError("an imported trial is not simulated")


def import_trial(csv: Path, study_dir: Path, ship: str, sea: str, participant: str,
                 trial: str, run_in_s: float = 60.0, course_deg: float = 0.0,
                 source: str = "") -> dict:
    """Import one foreign CSV as a trial of ``study_dir`` (module docstring); returns a
    summary: key, path, status (``complete``, or ``busy`` when another process holds
    the trial), n_samples, dt_s."""
    csv = Path(csv)
    columns = read_foreign_csv(csv)
    spec = foreign_spec(columns, ship, sea, participant, trial, run_in_s=run_in_s,
                        course_deg=course_deg, source=source or f"imported from {csv.name}")
    run = TrialRun(TrialLifecycle(study_dir), spec)
    early = run.claim()
    if early is not None and early.status == "busy":
        return {"key": spec.key, "path": early.path, "status": "busy", "error": early.error}
    if early is not None:
        return {"key": spec.key, "path": str(run.folder), "status": "complete",
                "skipped": True, "n_samples": spec.n_steps, "dt_s": spec.dt}
    imported = {"file": str(csv.resolve()), "sha256": file_sha256(csv)}
    with run:
        session = run.open(_NotSteered(), {"kind": "external", "source": source},
                           {"imported_from": imported}, inputs=columns["disturbance_degps"] * DEG)
        session.writer.write_block(_rows(columns, spec))
        session.k = spec.n_steps
        outcome = run.finish("complete")
    return {"key": spec.key, "path": str(run.folder), "status": "complete", "skipped": False,
            "n_samples": outcome.n_samples, "dt_s": spec.dt}
