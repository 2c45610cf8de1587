"""Crash-safe trial logs: exact round trip, truncation, corruption, status."""
import json
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from shiphandling.experiments.kinds.course.session import COLUMNS, course_row
from shiphandling.experiments.trial_log import PART, SAMPLES, SIDECAR, TrialLogError, TrialLogWriter, read_trial


def write_log(folder, n=50, seed=0, close="complete"):
    rng = np.random.default_rng(seed)
    data = rng.normal(size=(n, 7)) * [1, 0.1, 0.1, 0.01, 0.3, 0.2, 0.003]
    w = TrialLogWriter(folder, {"spec": {"trial": "x", "dt": 0.05}}, columns=COLUMNS, dt=0.05).open()
    for k, row in enumerate(data):
        if k == 3:
            w.event("pause")
            w.event("resume")
        w.write_row(course_row(k * 0.05, *row[1:], device_raw=row[0]))
    if close:
        w.close(close)
    return data, w


def test_round_trip_is_exact(tmp_path):
    data, _ = write_log(tmp_path / "t")
    log = read_trial(tmp_path / "t")
    assert log.status == "complete" and not log.warnings
    f = log.frame
    assert list(f.columns) == list(COLUMNS)
    assert np.array_equal(f["heading_rad"].to_numpy(), data[:, 1])
    assert np.array_equal(f["helm_cmd_rad"].to_numpy(), data[:, 4])
    assert np.array_equal(f["disturbance_radps"].to_numpy(), data[:, 6])
    assert np.array_equal(f["device_raw"].to_numpy(), data[:, 0])
    assert f["heading_deg"].to_numpy() == pytest.approx(np.degrees(data[:, 1]), rel=1e-15)
    assert f["event"].iloc[3] == "pause|resume" and f["event"].iloc[4] == ""
    assert math.isnan(f["wall_s"].iloc[0])
    assert not (tmp_path / "t" / PART).exists()
    meta = json.loads((tmp_path / "t" / SIDECAR).read_text())
    assert meta["status"] == "complete" and meta["n_samples"] == 50
    assert [e["event"] for e in meta["events"]] == ["pause", "resume"]


def test_aborted_status_kept(tmp_path):
    write_log(tmp_path / "t", close="aborted")
    assert read_trial(tmp_path / "t").status == "aborted"


def test_truncated_last_line_is_dropped_and_reported(tmp_path):
    write_log(tmp_path / "t", n=20)
    p = tmp_path / "t" / SAMPLES
    text = p.read_text()
    p.write_text(text[: len(text) - 25])             # cut into the last row
    log = read_trial(tmp_path / "t")
    assert len(log.frame) == 19
    assert any("line 21" in w and "truncated" in w for w in log.warnings)


def test_corrupt_value_names_file_and_line(tmp_path):
    write_log(tmp_path / "t", n=20)
    p = tmp_path / "t" / SAMPLES
    lines = p.read_text().split("\n")
    fields = lines[7].split(",")
    fields[1] = "oops"
    lines[7] = ",".join(fields)
    p.write_text("\n".join(lines))
    with pytest.raises(TrialLogError, match=r"samples.csv: line 8: column 'heading_deg'"):
        read_trial(tmp_path / "t")


@pytest.mark.parametrize("column", ["device_raw", "wall_s"])
def test_a_bad_value_in_a_column_of_nans_is_named_at_its_line(tmp_path, column):
    """A virtual trial logs nan for device_raw and wall_s; a foreign value there (line
    30 of 40) was reported at line 2 as the value nan (pandas 3 keeps NaN through
    ``astype(str)``)."""
    write_log(tmp_path / "t", n=40)
    p = tmp_path / "t" / SAMPLES
    lines = p.read_text().split("\n")
    at = COLUMNS.index(column)
    for k in range(1, 41):
        fields = lines[k].split(",")
        fields[at] = "nan"
        lines[k] = ",".join(fields)
    p.write_text("\n".join(lines))
    assert len(read_trial(tmp_path / "t").frame) == 40          # nan is a value
    fields = lines[29].split(",")
    fields[at] = "n/a"
    lines[29] = ",".join(fields)
    p.write_text("\n".join(lines))
    with pytest.raises(TrialLogError, match=rf"line 30: column '{column}' has non-numeric "
                       r"value 'n/a'"):
        read_trial(tmp_path / "t")


def test_a_byte_order_mark_is_not_part_of_the_header(tmp_path):
    """A log saved again by a spreadsheet starts with a UTF-8 byte-order mark; it was
    refused as a header that does not match the sidecar."""
    write_log(tmp_path / "t", n=20)
    before = read_trial(tmp_path / "t").frame
    p = tmp_path / "t" / SAMPLES
    p.write_bytes(b"\xef\xbb\xbf" + p.read_bytes())
    after = read_trial(tmp_path / "t")
    assert after.frame.equals(before) and not after.problems


def test_missing_field_in_middle_row(tmp_path):
    write_log(tmp_path / "t", n=20)
    p = tmp_path / "t" / SAMPLES
    lines = p.read_text().split("\n")
    lines[5] = lines[5].rsplit(",", 2)[0]
    p.write_text("\n".join(lines))
    with pytest.raises(TrialLogError, match="line 6: expected 14 fields"):
        read_trial(tmp_path / "t")


def test_dead_writer_is_incomplete(tmp_path):
    _, w = write_log(tmp_path / "t", close=None)
    w._sync()
    meta = json.loads((tmp_path / "t" / SIDECAR).read_text())
    meta["pid"] = 2**22 + 12345                   # no such process
    (tmp_path / "t" / SIDECAR).write_text(json.dumps(meta))
    log = read_trial(tmp_path / "t")
    assert log.status == "incomplete" and len(log.frame) == 50


def test_unwritable_path_fails_fast(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    with pytest.raises(TrialLogError, match="cannot write"):
        TrialLogWriter(blocker / "trial", {}).open()


def test_existing_log_is_not_overwritten(tmp_path):
    write_log(tmp_path / "t")
    before = (tmp_path / "t" / SAMPLES).read_bytes()
    with pytest.raises(TrialLogError, match="already"):
        TrialLogWriter(tmp_path / "t", {}).open()
    assert (tmp_path / "t" / SAMPLES).read_bytes() == before


WRITER = r"""
import sys, time
from shiphandling.experiments.kinds.course.session import COLUMNS, course_row
from shiphandling.experiments.trial_log import TrialLogWriter
folder, start_file = sys.argv[1], sys.argv[2]
w = TrialLogWriter(folder, {"spec": {"dt": 0.05}}, columns=COLUMNS, dt=0.05).open()
t0 = time.monotonic()
open(start_file, "w").write("started")
k = 0
while True:                                  # 20 samples per second of wall time, t_s = elapsed
    t = time.monotonic() - t0
    w.write_row(course_row(t, 0.1, 0.0, 0.0, 0.01, 0.0, 0.0))
    k += 1
    time.sleep(max(0.0, t0 + k * 0.05 - time.monotonic()))
"""


def test_kill_9_keeps_every_sample_older_than_one_second(tmp_path):
    folder, start = tmp_path / "t", tmp_path / "started"
    proc = subprocess.Popen([sys.executable, "-c", WRITER, str(folder), str(start)],
                            cwd=os.getcwd())
    try:
        deadline = time.monotonic() + 30
        while not start.exists() and time.monotonic() < deadline:
            time.sleep(0.01)
        t_start = time.monotonic()
        time.sleep(3.3)
        elapsed = time.monotonic() - t_start
        proc.send_signal(signal.SIGKILL)
        proc.wait(10)
    finally:
        if proc.poll() is None:
            proc.kill()
    log = read_trial(folder)
    assert log.status == "incomplete"
    t = log.frame["t_s"].to_numpy()
    must_have = elapsed - 1.0
    assert t.max() >= must_have - 0.05, (t.max(), elapsed)
    assert np.all(np.diff(t) > 0) and t[0] < 0.1     # nothing missing in between


def test_the_samples_file_exists_before_the_sidecar(tmp_path, monkeypatch):
    """A writer killed at any point of open() never leaves a sidecar without its samples
    file: the header is on disk when the sidecar is written."""
    import shiphandling.experiments.trial_log as tl

    seen = []
    real = tl.write_json_atomic

    def spy(path, data):
        part = path.parent / PART
        seen.append(part.exists() and part.read_text().startswith(",".join(COLUMNS)))
        return real(path, data)
    monkeypatch.setattr(tl, "write_json_atomic", spy)
    TrialLogWriter(tmp_path / "t", {"spec": {"trial": "x", "dt": 0.05}}, columns=COLUMNS,
                   dt=0.05).open()
    assert seen and seen[0] is True


def test_a_writer_killed_before_its_first_row_reads_as_an_empty_unfinished_log(tmp_path):
    """Sidecar (running, dead writer) and no samples - as a kill between the two files
    left it before the header came first - or an empty samples file: no rows, status
    incomplete, a warning; never an error. A complete log without samples is damage."""
    from shiphandling.experiments.trial_log import write_json_atomic

    meta = {"spec": {"trial": "x", "dt": 0.05}, "status": "running", "pid": 2**22 + 12345,
            "host": os.uname().nodename, "columns": list(COLUMNS), "format_version": 2}
    for name, samples in (("none", None), ("empty", "")):
        folder = tmp_path / name
        folder.mkdir()
        write_json_atomic(folder / SIDECAR, meta)
        if samples is not None:
            (folder / PART).write_text(samples)
        log = read_trial(folder)
        assert log.status == "incomplete" and len(log.frame) == 0
        assert list(log.frame.columns) == list(COLUMNS) and log.warnings
    write_json_atomic(tmp_path / "none" / SIDECAR, dict(meta, status="complete"))
    with pytest.raises(TrialLogError, match="no samples.csv"):
        read_trial(tmp_path / "none")


def _reference_read(folder, status_complete: bool):
    """The reader as it was before it let pandas parse the file (split the text into
    lines, check every line's comma count in Python): (row count, warnings' line
    numbers) or the line an error names."""
    import io

    import pandas as pd

    text = (folder / SAMPLES).read_text(errors="replace")
    lines = text.split("\n")
    marks = []
    if lines and lines[-1] == "":
        lines.pop()
    elif lines:
        marks.append(("truncated", len(lines)))
        lines.pop()
    if not lines:
        return ("empty",)
    for n, line in enumerate(lines[1:], start=2):
        if line.count(",") != len(COLUMNS) - 1:
            if n == len(lines) and not status_complete:
                marks.append(("incomplete", n))
                lines = lines[:-1]
                break
            return ("error", n)
    frame = pd.read_csv(io.StringIO("\n".join(lines) + "\n"), dtype={"event": str},
                        keep_default_na=False, na_values=["nan", "NaN"])
    for c in COLUMNS:
        if c != "event" and frame[c].dtype.kind != "f":
            bad = pd.to_numeric(frame[c], errors="coerce").isna() & ~frame[c].isin(["nan", "NaN"])
            if bad.any():
                return ("error", int(np.flatnonzero(bad.to_numpy())[0]) + 2)
    return ("rows", len(frame), marks)


def _damage(lines: list[str], how: str) -> str:
    """A samples file's text damaged one way (lines without their newlines)."""
    L = list(lines)
    if how == "blank line":
        L.insert(9, "")
    elif how == "short then long":             # the comma counts cancel
        L[4] = L[4].rsplit(",", 1)[0]
        L[12] = L[12] + ",1.0"
    elif how == "long row":
        L[7] = L[7] + ",2.0"
    elif how == "short last row":
        L[-1] = L[-1].rsplit(",", 3)[0]
    elif how == "garbage cut":
        return "\n".join(L) + "\n" + L[-1][:17] + "e"
    elif how == "cut in a number":
        return "\n".join(L)[:-6]
    elif how == "crlf":
        return "\r\n".join(L) + "\r\n"
    elif how == "header only, cut":
        return L[0][:20]
    elif how == "header only":
        return L[0] + "\n"
    return "\n".join(L) + "\n"


@pytest.mark.parametrize("status", ["complete", None])
@pytest.mark.parametrize("how", ["none", "blank line", "short then long", "long row",
                                 "short last row", "garbage cut", "cut in a number", "crlf",
                                 "header only, cut", "header only"])
def test_damaged_files_read_as_the_line_by_line_reader_read_them(tmp_path, how, status):
    """The fast reader (pandas parses; lines are counted only when something is off)
    keeps the old reader's verdicts: the same rows, the same warnings, the same line in
    an error."""
    folder = tmp_path / "t"
    data, w = write_log(folder, n=30, close=status)
    path = folder / (SAMPLES if status else PART)
    if status is None:
        w._sync()
    lines = path.read_text().split("\n")[:-1]
    path.write_text(_damage(lines, how))
    if status is None and not (folder / SAMPLES).exists():
        (folder / SAMPLES).write_bytes(path.read_bytes())    # read it under its final name
        path.unlink()
    ref = _reference_read(folder, status == "complete")
    if ref[0] == "empty":
        if status == "complete":
            with pytest.raises(TrialLogError, match="empty file"):
                read_trial(folder)
        else:
            log = read_trial(folder)
            assert len(log.frame) == 0 and "before its header" in log.warnings[0]
        return
    if ref[0] == "error":
        with pytest.raises(TrialLogError, match=f"line {ref[1]}:"):
            read_trial(folder)
        return
    log = read_trial(folder)
    assert len(log.frame) == ref[1]
    for what, line in ref[2]:
        assert any(f"line {line} " in x and what in x for x in log.warnings), (log.warnings, ref)
    assert len(log.warnings) == len(ref[2])


_AWKWARD = [0.0, -0.0, 1.0, -3, 7, True, np.float32(0.1), np.int64(-5), 1e-4, 9.99e-5, 1e9,
            1e9 - 0.5, 123456789.125, 5e-324, 1.7976931348623157e308, math.nan, math.inf,
            -math.inf, 0.1 + 0.2, math.pi * 1e-7, -2.5e15]


def test_rows_formatted_in_bulk_are_the_bytes_row_by_row_repr_writes():
    """format_rows (what a sync writes for queued rows) against the definition of the
    format, ``",".join(repr(float(v)))`` per row: awkward numbers (integral values,
    the edges of the band Arrow formats, subnormals, NaN, infinities, numpy scalars),
    event strings, formatted in bulk (Arrow) and row by row."""
    from shiphandling.experiments.trial_log import format_rows

    rng = np.random.default_rng(3)
    for n, bulk in ((1, True), (7, True), (8, False), (500, True), (500, False), (300, None)):
        rows = []
        for k in range(n):
            vals = [_AWKWARD[(k * 5 + j) % len(_AWKWARD)] for j in range(5)]
            rows.append((k * 0.05, *vals, float(rng.standard_normal() * 10.0 ** rng.integers(-9, 12)),
                         "pause|resume" if k % 3 == 0 else ""))
        want = "".join(",".join(v if isinstance(v, str) else repr(float(v)) for v in r) + "\n"
                       for r in rows)
        assert format_rows(rows, bulk) == want, (n, bulk)
    for bulk in (True, False):
        with pytest.raises(TypeError):
            format_rows([(0.0, None, "")] * 20, bulk)


def test_a_log_written_row_by_row_reads_back_every_awkward_value_exactly(tmp_path):
    rows = [[k * 0.05] + [_AWKWARD[(k + j) % len(_AWKWARD)] for j in range(9)] + ["", 0.0, 1.0, 2.0]
            for k in range(300)]
    w = TrialLogWriter(tmp_path / "t", {"spec": {"trial": "x", "dt": 0.05}}, columns=COLUMNS,
                       dt=0.05).open()
    for k, r in enumerate(rows):
        w.write_row(r)
        if k % 97 == 0:
            w._sync()            # small batches and big ones in one file
    w.close()
    f = read_trial(tmp_path / "t").frame
    want = np.array([[float(v) for v in r[1:10]] for r in rows])
    got = f[list(COLUMNS[1:10])].to_numpy()
    assert np.array_equal(got, want, equal_nan=True)


def test_a_value_that_is_not_a_number_is_refused_by_write_row_itself(tmp_path):
    """Rows are formatted at the next sync, but a bad value is still refused where it is
    written (in the station, the sync runs on the writer's thread)."""
    w = TrialLogWriter(tmp_path / "t", {"spec": {"trial": "x", "dt": 0.05}}, columns=COLUMNS,
                       dt=0.05).open()
    w.write_row(course_row(0.0, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0))
    bad = list(course_row(0.05, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0))
    bad[1] = None
    with pytest.raises(TypeError):
        w.write_row(bad)
    w.close()
    assert read_trial(tmp_path / "t").meta["n_samples"] == 1
