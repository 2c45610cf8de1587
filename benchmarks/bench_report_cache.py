"""Reports that redraw only what changed (issue 33 item 6): a study of 100 ten-minute
trials (the default protocol, 20 virtual participants) whose report was drawn before
one more trial came in. ``analyze STUDY --report DIR`` from the command line (a fresh
process: imports included) then draws that trial's page and the study page; target
<= 3 s. Baseline in the same run: the full report of the 100 trials (``--redraw``).
"""
import shutil
import tempfile
from pathlib import Path

from benchmarks.bench_analysis import cli_seconds
from shiphandling.experiments.batch import batch_specs, participant_ids, run_batch
from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, load_protocol


def main():
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        study = tmp / "study"
        run_batch(batch_specs(load_protocol(DEFAULT_PROTOCOL()), participant_ids(20)), study,
                  workers=2, progress=False)
        late = sorted(study.glob("*/*/trial.json"))[-1].parent
        shutil.move(late, tmp / "late")
        first = cli_seconds("analyze", study, "--report", tmp / "report", "--quiet")
        shutil.move(tmp / "late", late)
        runs = [cli_seconds("analyze", study, "--report", tmp / "report", "--quiet")]
        for _ in range(2):                       # the same trial, come in again
            (late / "samples.csv").touch()
            runs.append(cli_seconds("analyze", study, "--report", tmp / "report", "--quiet"))
        incremental = sorted(runs)[1]
        full = cli_seconds("analyze", study, "--report", tmp / "full", "--redraw", "--quiet")
        print(f"100 trials, 99 drawn before: first report of the 99 {first:.1f} s")
        print(f"one new trial: analyze --report {incremental:.2f} s (median of 3: "
              f"{', '.join(f'{r:.2f}' for r in runs)}; "
              f"{'meets' if incremental <= 3 else 'misses'} <= 3 s)")
        print(f"full report of the 100 (--redraw, baseline) {full:.1f} s: "
              f"{full / incremental:.1f}x the incremental")


if __name__ == "__main__":
    main()
