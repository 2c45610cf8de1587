"""What binds a trial log to its sidecar, its folder and its person.

A complete (or aborted) log's sidecar records, since sidecar format 3, the SHA-256 of
``samples.csv`` with its first and last ``t_s`` (the row count is ``n_samples``), and
every log made through the life cycle records its spec's ``fingerprint``
(specs.identity.fingerprint). A reader checks:

- **samples**: the file's SHA-256 is the recorded one (a ``samples.csv`` copied from
  another trial, cut, or edited row by row fails), and its first and last times are;
- **spec**: the fingerprint recomputed from the sidecar's ``spec`` and
  ``software_version`` is the stored one (a sidecar edited to say 120 s or another sea
  fails);
- **folder and person**: the folder lies where the sidecar's ``key`` says (participant
  folder / trial folder, an earlier attempt's suffix allowed), and the recorded
  participant id is the one the key's participant folder was made from (a folder copied
  into another participant's, or a sidecar edited to another participant, fails).

These are tamper-evident checks against mistakes and tidying, not security: someone who
recomputes the checksum and the fingerprint can pass them. Logs written before a field
existed are not checked for it. Checksums are cached per process by file size and
modification time, so a study read twice hashes each file once.
"""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

from shiphandling.specs.identity import fingerprint, folder_part, safe_name

from .attempts import current_name

__all__ = ["binding_problems", "identity_problems", "file_sha256", "checksum_later",
           "wants_checksum"]

_CACHE: dict[str, tuple[int, int, str]] = {}


_BOM = b"\xef\xbb\xbf"


def file_sha256(path: Path) -> str:
    """SHA-256 (hex) of a file's text, cached by (size, mtime) within the process. A
    UTF-8 byte-order mark at its start (a spreadsheet saved it again) is not part of the
    text, as it is not for the reader."""
    st = os.stat(path)
    hit = _CACHE.get(str(path))
    if hit is not None and hit[:2] == (st.st_size, st.st_mtime_ns):
        return hit[2]
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        first = fh.read(len(_BOM))
        h.update(first if first != _BOM else b"")
        for block in iter(lambda: fh.read(1 << 20), b""):
            h.update(block)
    _CACHE[str(path)] = (st.st_size, st.st_mtime_ns, h.hexdigest())
    return h.hexdigest()


def checksum_later(path: Path):
    """Start :func:`file_sha256` of ``path`` in a thread (hashlib releases the GIL, so it
    runs beside the CSV parser on another core); returns a function that waits for the
    hex digest (or re-raises the error)."""
    import threading

    box: dict = {}

    def work():
        try:
            box["digest"] = file_sha256(path)
        except OSError as exc:
            box["error"] = exc

    thread = threading.Thread(target=work, name="samples-sha256", daemon=True)
    thread.start()

    def result() -> str:
        thread.join()
        if "error" in box:
            raise box["error"]
        return box["digest"]

    return result


def wants_checksum(meta: dict, status: str, samples: Path) -> bool:
    """Whether a read of ``samples`` checks its recorded SHA-256."""
    return (status in ("complete", "aborted") and isinstance(meta.get("samples_sha256"), str)
            and Path(samples).name == "samples.csv")


def identity_problems(folder: Path, meta: dict) -> list[str]:
    """Folder, key and participant disagreeing (module docstring), each with its fix."""
    folder = Path(folder)
    key = meta.get("key")
    if not isinstance(key, str) or key.count("/") != 1:
        return []
    part, trial = key.split("/")
    out = []
    here = f"{folder.parent.name}/{current_name(folder)}"
    if here != key:
        out.append(f"the sidecar says this is trial {key}, but it lies in "
                   f"{folder.parent.name}/{folder.name}: move it back to {key} (or delete "
                   "this copy); it is not attributed to anyone until then")
    participant = meta.get("participant")
    if isinstance(participant, str) and part not in (folder_part(participant),
                                                     safe_name(participant)):
        out.append(f"the sidecar records participant {participant!r}, but its key {key} "
                   f"was made for participant folder {part!r}: the sidecar was edited or "
                   f"swapped; restore its participant (or its trial.json) before using it")
    return out


def binding_problems(folder: Path, samples: Path, meta: dict, status: str, frame,
                     sha256_of=None) -> list[str]:
    """Every check of the module docstring for a log read from ``samples``
    (``sha256_of``: a function giving its SHA-256, from :func:`checksum_later`; computed
    here when None)."""
    out = identity_problems(folder, meta)
    recorded_fp = meta.get("fingerprint")
    if isinstance(recorded_fp, str) and isinstance(meta.get("spec"), dict):
        now = fingerprint(meta["spec"], meta.get("software_version", "unknown"))
        if now != recorded_fp:
            out.append(f"the sidecar's spec does not give its recorded fingerprint "
                       f"({recorded_fp[:12]}, recomputed {now[:12]}): the spec in trial.json "
                       "was edited after the trial; restore it or run the trial again")
    if wants_checksum(meta, status, samples):
        recorded = meta["samples_sha256"]
        found = sha256_of() if sha256_of is not None else file_sha256(samples)
        if found != recorded:
            out.append(f"samples.csv is not the file its sidecar recorded at the end of the "
                       f"trial (SHA-256 {recorded[:12]} recorded, {found[:12]} found): it was "
                       "replaced, cut or edited; restore it or run the trial again")
        elif len(frame):
            t = frame["t_s"].to_numpy()
            if (meta.get("first_t_s"), meta.get("last_t_s")) != (float(t[0]), float(t[-1])):
                out.append(f"the first and last times of samples.csv ({float(t[0])!r}, "
                           f"{float(t[-1])!r}) are not the recorded ({meta.get('first_t_s')!r}, "
                           f"{meta.get('last_t_s')!r})")
    return out
