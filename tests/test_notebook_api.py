"""Notebook-friendly analysis (issue 18 item 3): figure functions hand back a Figure
without touching the matplotlib backend, and the example notebook runs on a study."""

from __future__ import annotations

import os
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
    study = tmp_path / "study"
    proto = write_protocol(tmp_path / "p.toml", "".join(
        f'[[block.trial]]\nname = "{s}"\nship = "{s}"\nsea = "heavy"\nduration_s = 600.0\n'
        f'run_in_s = 60.0\n' for s in ("A10-4", "A10-10")))
    r = run_cli("batch", "--protocol", proto, "--participants", "1", "--out", str(study))
    assert r.returncode == 0, r.stderr
    nb = nbformat.read(ROOT / "examples" / "analysis_walkthrough.ipynb", as_version=4)
    monkeypatch.setenv("SHIPHANDLING_STUDY", str(study))
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()
    outputs = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])]
    assert not [o for o in outputs if o.get("output_type") == "error"]
    text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
    assert "python-control margin" in text
    assert any("image/png" in o.get("data", {}) for o in outputs)       # figures shown inline
    os.environ.pop("SHIPHANDLING_STUDY", None)
