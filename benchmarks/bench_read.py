"""Reading a 2-hour course-keeping log (144,000 rows at 20 Hz, about 33 MB of CSV):
``read_trial`` against ``pandas.read_csv`` of the same samples file, in time (medians
of 5 after a first read) and in peak memory (the first read's rise of the peak resident
set over the resident set just before it, each reader in a fresh interpreter that has
imported both).
Target (issue 21): read_trial <= 1.5x pandas.read_csv in both, with the samples'
checksum (issue 31) computed on every timed read, as a fresh process computes it.
"""
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from benchmarks.common import ONE_TRIAL_PROTOCOL as PROTOCOL

REPEAT = 5

_PROBE = r"""
import gc, json, os, resource, sys, time
import pandas as pd
from shiphandling.experiments.trial_log import read_trial
which, folder = sys.argv[1], sys.argv[2]

from shiphandling.experiments import binding

def read():
    if which == "pandas":
        return pd.read_csv(folder + "/samples.csv")
    if which == "read_trial":             # what a fresh process pays: the checksum too
        binding._CACHE.clear()
    return read_trial(folder).frame

gc.collect()
page = os.sysconf("SC_PAGE_SIZE")
with open("/proc/self/statm") as fh:
    before = int(fh.read().split()[1]) * page / 1024          # resident now, KiB
frame = read()                                               # the first read: memory
rise = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
del frame
times = []
for _ in range({repeat}):
    t0 = time.perf_counter()
    frame = read()
    times.append(time.perf_counter() - t0)
    del frame
print(json.dumps({{"times": times, "rise_kib": rise}}))
"""


def probe(which: str, folder: Path) -> dict:
    out = subprocess.run([sys.executable, "-c", _PROBE.format(repeat=REPEAT), which,
                          str(folder)], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


def main():
    from shiphandling.experiments.batch import batch_specs
    from shiphandling.experiments.trial_run import run_trial
    from shiphandling.experiments.protocol import load_protocol

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "p.toml").write_text(PROTOCOL.format(duration=7200.0))
        spec = batch_specs(load_protocol(tmp / "p.toml"), ["P001"])[0]
        folder = Path(run_trial(spec, tmp / "s")["path"])
        size = (folder / "samples.csv").stat().st_size
        print(f"2-hour log: {spec.n_steps:,} rows, {size / 2**20:.1f} MiB")
        base, ours = probe("pandas", folder), probe("read_trial", folder)
        cached = probe("read_trial_cached", folder)
        tb, to = statistics.median(base["times"]), statistics.median(ours["times"])
        tc = statistics.median(cached["times"])
        mb, mo = base["rise_kib"] / 1024, ours["rise_kib"] / 1024
        print(f"baseline pandas.read_csv: {tb:.3f} s, peak memory +{mb:.0f} MiB")
        print(f"read_trial:               {to:.3f} s ({to / tb:.2f}x; "
              f"{'meets' if to <= 1.5 * tb else 'misses'} <= 1.5x), peak memory +{mo:.0f} MiB "
              f"({mo / mb:.2f}x; {'meets' if mo <= 1.5 * mb else 'misses'} <= 1.5x); "
              f"with its samples' SHA-256 checked (experiments.binding)")
        print(f"read_trial, checksum cached (same size and mtime, as when a study is read "
              f"again in one process): {tc:.3f} s ({tc / tb:.2f}x); the checksum costs "
              f"{to - tc:.3f} s")


if __name__ == "__main__":
    main()
