"""What made a log: the software and machine environment recorded in every sidecar.

A replay is bit-exact only on the same machine with the same library versions: the
physics is deterministic, but the last bits of a float depend on the numpy/scipy
version and on the CPU kernel OpenBLAS picks (``OPENBLAS_CORETYPE``). The sidecar
therefore records, under ``environment``:

- ``python``, and the versions of numpy, scipy, pandas, pygame, control, matplotlib;
- ``platform`` (OS, release, machine), ``cpu`` (the model name);
- ``blas``: each BLAS/OpenMP library threadpoolctl finds (its API, version, CPU
  architecture and threads) and ``OPENBLAS_CORETYPE`` when set;
- ``git_commit`` and ``git_dirty`` when the code runs from a git checkout (None
  otherwise).

:func:`environment_differences` names what differs between a log's environment and
this one, so ``replay --check`` can say why a replay is within tolerance, not exact.
Logs written before sidecar format 3 carry no environment; they still read.
"""

from __future__ import annotations

import functools
import os
import platform
import subprocess
import sys
from importlib import metadata
from pathlib import Path

__all__ = ["environment", "environment_differences", "environment_of", "flat_environment",
           "LIBRARIES", "ENV_COLUMNS"]

LIBRARIES = ("numpy", "scipy", "pandas", "pygame", "control", "matplotlib")
"""The libraries whose versions a sidecar records (distribution names)."""

_CHECKOUT = Path(__file__).resolve().parents[1]


def _version(dist: str) -> str | None:
    try:
        return metadata.version(dist)
    except metadata.PackageNotFoundError:
        return None


def _cpu_model() -> str:
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                if line.lower().startswith(("model name", "hardware", "cpu model")):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


def _blas() -> list[dict]:
    """numpy's BLAS library as threadpoolctl sees it loaded: API, version, the CPU kernel
    it picked, threads. Only numpy's: which other BLAS (scipy's own) or OpenMP runtime is
    loaded depends on what the process imported before, so recording them would make two
    processes' sidecars differ for no reason. A numpy linked to a system BLAS (no
    numpy.libs) records every BLAS loaded."""
    import numpy

    try:
        from threadpoolctl import threadpool_info
    except ImportError:
        return []
    keep = ("user_api", "internal_api", "version", "architecture", "num_threads", "prefix")
    blas = [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]
    home = Path(numpy.__file__).resolve().parent           # .../site-packages/numpy
    shipped = (home, home.parent / "numpy.libs")             # where a numpy wheel keeps it

    def numpys(lib) -> bool:
        path = Path(lib.get("filepath") or "/").resolve()
        return any(path.is_relative_to(d) for d in shipped)

    own = [lib for lib in blas if numpys(lib)]
    return [{k: lib.get(k) for k in keep if k in lib} for lib in (own or blas)]


def _git(*args: str) -> str | None:
    try:
        r = subprocess.run(["git", "-C", str(_CHECKOUT), *args], capture_output=True,
                           text=True, timeout=10, stdin=subprocess.DEVNULL)
    except (OSError, subprocess.SubprocessError):
        return None
    return r.stdout if r.returncode == 0 else None


def _git_state() -> tuple[str | None, bool | None]:
    if not (_CHECKOUT / ".git").exists():
        return None, None
    head = _git("rev-parse", "HEAD")
    if head is None:
        return None, None
    status = _git("status", "--porcelain", "--untracked-files=no")
    return head.strip(), (None if status is None else bool(status.strip()))


@functools.lru_cache(maxsize=1)
def _environment() -> dict:
    commit, dirty = _git_state()
    return {
        "python": platform.python_version(),
        **{dist: _version(dist) for dist in LIBRARIES},
        "platform": f"{platform.system()} {platform.release()} {platform.machine()}",
        "cpu": _cpu_model(),
        "blas": _blas(),
        "openblas_coretype": os.environ.get("OPENBLAS_CORETYPE") or None,
        "git_commit": commit,
        "git_dirty": dirty,
        "executable": sys.executable,
    }


def environment() -> dict:
    """This process's environment as a sidecar records it (computed once per process;
    a fresh copy each call, so a caller may change it)."""
    import copy

    return copy.deepcopy(_environment())


def _blas_summary(blas, threads: bool = True) -> str:
    """One line: API, version and CPU kernel of each library (and its threads)."""
    if not blas:
        return "none found"
    return ", ".join(f"{b.get('internal_api', '?')} {b.get('version', '?')}"
                     f" ({b.get('architecture', '?')}"
                     + (f", {b.get('num_threads', '?')} threads" if threads else "") + ")"
                     for b in blas)


def environment_differences(recorded: dict | None, current: dict | None = None) -> list[str]:
    """What differs between a log's recorded environment and ``current`` (this process's
    by default), in words: ``numpy 2.3.1 -> 2.4.6``. A log without an environment gives
    one line saying so. The interpreter path and the git state are not compared (they
    do not change results; the software version is compared by the fingerprint)."""
    if not recorded:
        return ["the log records no environment (written before sidecar format 3)"]
    now = environment() if current is None else current
    out = []
    for key in ("python", *LIBRARIES, "platform", "cpu", "openblas_coretype"):
        a, b = recorded.get(key), now.get(key)
        if a != b:
            out.append(f"{key} {a if a is not None else 'unset'} -> "
                       f"{b if b is not None else 'unset'}")
    # threads are recorded but not compared: batch workers run BLAS single-threaded,
    # and the simulation's small products do not depend on them
    a, b = (_blas_summary(recorded.get("blas"), threads=False),
            _blas_summary(now.get("blas"), threads=False))
    if a != b:
        out.append(f"BLAS {a} -> {b}")
    return out


ENV_COLUMNS = ("python", *LIBRARIES, "platform", "cpu", "blas", "openblas_coretype",
               "git_commit", "git_dirty")
"""The environment fields a study table carries, as ``env_<field>`` columns."""


def flat_environment(env: dict | None) -> dict:
    """``env_<field>`` columns of one trial (None where the log records none; BLAS as one
    line of text)."""
    env = env or {}
    out = {f"env_{k}": env.get(k) for k in ENV_COLUMNS}
    out["env_blas"] = _blas_summary(env["blas"]) if env.get("blas") is not None else None
    return out


def environment_of(folder: Path) -> dict | None:
    """The environment a trial folder's sidecar records (None if none or unreadable)."""
    import json

    try:
        meta = json.loads((Path(folder) / "trial.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    env = meta.get("environment") if isinstance(meta, dict) else None
    return env if isinstance(env, dict) else None
