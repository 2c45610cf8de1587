"""Notebook-friendly analysis (issue 18 item 3): figure functions hand back a Figure
without touching the matplotlib backend, and the example notebook runs on a study."""

from __future__ import annotations

import re
import subprocess
import sys

import nbformat
import pytest
from helpers import ROOT, run_cli, write_protocol
from nbclient import NotebookClient


def test_figures_come_back_as_figures_and_leave_the_backend_alone():
    code = ("import matplotlib\nmatplotlib.use('svg')\n"
            "from shiphandling.analysis.helmsman.chart import difficulty_grid, plot_chart\n"
            "import shiphandling.analysis.helmsman.figures, shiphandling.analysis.dp.figures, "
            "shiphandling.analysis.autopilot.plots\n"
            "fig = plot_chart(difficulty_grid(L_over_V=[5, 10, 20], widths=[5, 10, 20]))\n"
            "print(type(fig).__module__, type(fig).__name__, matplotlib.get_backend())\n")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.split() == ["matplotlib.figure", "Figure", "svg"]


@pytest.mark.slow
def test_the_example_notebook_runs_on_a_study(tmp_path, monkeypatch):
    """As a user runs it: `make run` wrote runs/default in the checkout and Jupyter starts
    the kernel in examples/ ("runs/default: not a trial or study folder" before). Here a
    checkout-like folder: its runs/default, the notebook run from its examples/ with no
    SHIPHANDLING_STUDY. python-control's margin on the band-limited loop is printed
    beside the project's and agrees with it."""
    checkout = tmp_path / "checkout"
    study = checkout / "runs" / "default"
    (checkout / "examples").mkdir(parents=True)
    proto = write_protocol(tmp_path / "p.toml", "".join(
        f'[[block.trial]]\nname = "{s}"\nship = "{s}"\nsea = "heavy"\nduration_s = 600.0\n'
        f'run_in_s = 60.0\n' for s in ("A10-4", "A10-10")))
    r = run_cli("batch", "--protocol", proto, "--participants", "1", "--out", str(study))
    assert r.returncode == 0, r.stderr
    monkeypatch.delenv("SHIPHANDLING_STUDY", raising=False)
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    nb = _run_notebook(checkout / "examples")
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    found = re.search(r"python-control margin (-?[\d.]+) deg at ([\d.]+) rad/s; the project's "
                      r"(-?[\d.]+) deg \(interval (-?[\d.]+) to (-?[\d.]+)\) at ([\d.]+)", text)
    assert found, text
    pm, wc, ours, lo, hi, our_wc = map(float, found.groups())
    assert lo - 0.05 <= pm <= hi + 0.05 and abs(pm - ours) < 1.5
    assert wc == pytest.approx(our_wc, rel=0.05)
    assert any("image/png" in o.get("data", {}) for o in outputs)       # figures shown inline


def _run_notebook(cwd):
    nb = nbformat.read(ROOT / "examples" / "analysis_walkthrough.ipynb", as_version=4)
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(cwd)}}).execute()
    return nb


def test_the_notebook_says_what_to_give_when_there_is_no_study(tmp_path, monkeypatch):
    from nbclient.exceptions import CellExecutionError

    monkeypatch.setenv("SHIPHANDLING_STUDY", "no/such/study")
    with pytest.raises(CellExecutionError, match="set SHIPHANDLING_STUDY to a study folder"):
        _run_notebook(tmp_path)
