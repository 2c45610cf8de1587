"""`trials import CSV`: a course-keeping log from outside this simulator, filed as a trial
of a study (experiments.foreign)."""

from __future__ import annotations

from .common import _print_json, number

__all__ = ["register"]


def cmd_trials_import(args) -> int:
    from shiphandling.experiments.foreign import import_trial

    r = import_trial(args.csv, args.out, args.ship, args.sea, args.participant, args.trial,
                     run_in_s=args.run_in, course_deg=args.course, source=args.source or "")
    if args.json:
        _print_json(r)
    elif r["status"] == "busy":
        print(f"{r['key']}: busy: {r['error']}")
    else:
        done = "already imported" if r.get("skipped") else "imported"
        print(f"{r['key']}: {done}, {r['n_samples']} samples every {r['dt_s']:g} s -> "
              f"{r['path']}")
    return 1 if r["status"] == "busy" else 0


def register(tsub) -> None:
    """The ``import`` subcommand of ``trials``."""
    ti = tsub.add_parser(
        "import", help="file a log from another simulator or lab as a trial",
        description="Import a course-keeping CSV from outside this simulator (columns t_s, "
        "heading_deg, helm_cmd_deg, rudder_deg, disturbance_degps; optional course_deg, "
        "yaw_rate_degps; a fixed time step from t_s = 0) as a trial of a study, with the "
        "helmsman of operator kind 'external'. It is then listed, analysed, exported and "
        "replayed like any trial; see docs/foreign-logs.md.")
    ti.add_argument("csv", help="the foreign CSV file")
    ti.add_argument("--out", required=True, metavar="DIR", help="study folder")
    ti.add_argument("--ship", required=True,
                    help="ship model the loop measures use: preset or TOML (Nomoto, gear)")
    ti.add_argument("--sea", default="calm", help="sea-state name or TOML (recorded only)")
    ti.add_argument("--participant", required=True, help="participant id")
    ti.add_argument("--trial", required=True, help="trial name")
    ti.add_argument("--run-in", type=number(float, minimum=0.0), default=60.0,
                    help="s at the start left out of the analysis (default 60)")
    ti.add_argument("--course", type=number(float, minimum=-360.0, maximum=360.0), default=0.0,
                    help="ordered course, deg, where the CSV has no course_deg (default 0)")
    ti.add_argument("--source", help="where the log comes from (text kept in the sidecar)")
    ti.add_argument("--json", action="store_true", help="print JSON")
    ti.set_defaults(func=cmd_trials_import)
