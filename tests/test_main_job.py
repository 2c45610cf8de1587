"""The main job's orchestration lives in experiments (issue 30 item 5): run_main_job
simulates the default study and analyses it only when every trial completed; the
command only prints. Scores print with the trial's kind's own columns."""
import ast

from helpers import ROOT

from shiphandling.experiments.main_job import MainJob, default_people, run_main_job

SEQUENCING = {"shiphandling.experiments.trial_run", "shiphandling.experiments.grouped",
              "shiphandling.experiments.lifecycle", "shiphandling.experiments.kinds.course.batch_run"}


def test_the_cli_runs_no_trial_itself():
    """cmd_run simulated, gathered and analysed itself, and the simulate command chose
    between grouped and one-by-one runs; the cli imports no runner or life cycle now
    (a group-size constant is all it reads)."""
    found = {}
    for f in sorted((ROOT / "cli").glob("*.py")):
        for node in ast.walk(ast.parse(f.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module in SEQUENCING:
                names = {a.name for a in node.names} - {"GROUP_SIZE", "SCORE_GROUP_SIZE"}
                if names:
                    found.setdefault(f.name, []).append(f"{node.module}: {sorted(names)}")
    assert not found, found


def test_the_main_job_analyses_only_a_complete_study(tmp_path):
    calls = []
    job = run_main_job(tmp_path / "s", default_people(None, 1),
                       on_result=lambda spec, r: calls.append((spec.key, r["status"])),
                       after_simulation=lambda j: calls.append(("simulated", j.complete)),
                       quiet=True)
    assert [c[0] for c in calls[:-1]] == [s.key for s in job.specs]
    assert calls[-1] == ("simulated", True) and job.complete
    assert len(job.analysis.analyses) == len(job.specs) == 5
    assert job.exit_code == (1 if job.analysis.failures or job.analysis.flagged else 0)
    broken = MainJob(["p"], job.specs[:1], [{"status": "busy"}])
    assert not broken.complete and broken.exit_code == 1 and broken.analysis is None


def test_a_score_line_uses_the_trial_s_kind():
    """scores_and_print printed rms_heading_deg and rms_rudder_deg for every row (a KeyError
    for a DP row); the line now comes from the row's kind."""
    from shiphandling.cli.trials import score_line

    course = {"key": "P1/01-main-a", "kind": "course", "rms_heading_deg": 1.2345,
              "rms_rudder_deg": 2.5}
    dp = {"key": "P1/01-main-b", "kind": "dp", "rms_position_m": 0.75, "thrust_cost": 3.0}
    assert score_line(course) == "P1/01-main-a: rms heading error 1.234 deg, rms rudder 2.500 deg"
    assert score_line(dp) == "P1/01-main-b: rms position 0.750 m, thrust cost 3.000"
