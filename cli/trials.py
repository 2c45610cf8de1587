"""`run`, `simulate`, `replay`, `batch`, `trials list`, `trial`: trials, logs and the station."""

from __future__ import annotations

import sys

from shiphandling.sim.dp.allocation import ALLOCATORS
from shiphandling.specs.identity import MAX_DURATION_S, MAX_PARTICIPANTS
from shiphandling.specs.operators import SIMULATED_KINDS

from . import trials_import
from .analysis_cmds import print_analysis
from .common import CheckFailed, _print_json, number


def _operator_table(args) -> dict | None:
    return None if not getattr(args, "operator", None) else {"kind": args.operator}


def _nmea_options(p, speed_help: str | None) -> None:
    """--nmea TARGET (several), rates, reference point, and the pace of the run."""
    p.add_argument("--nmea", action="append", metavar="udp://HOST:PORT", default=[],
                   help="send NMEA 0183 to this UDP target (repeat for several; a .255 "
                   "address broadcasts; ?talkers=devices or ?HDT=HE choose the talkers "
                   "it gets, default: ones gpsd accepts); off by default")
    p.add_argument("--nmea-heading-hz", type=number(above=0, maximum=50, unit="Hz"), default=10.0,
                   help="rate of the heading sentences, simulation clock (default 10)")
    p.add_argument("--nmea-position-hz", type=number(above=0, maximum=50, unit="Hz"), default=1.0,
                   help="rate of the position sentences (default 1)")
    p.add_argument("--nmea-origin", metavar="LAT,LON", default=None,
                   help="reference point of the plan view, deg (default 34.20,132.40)")
    if speed_help:
        p.add_argument("--speed", type=number(minimum=0, maximum=1000), default=0.0,
                       help=speed_help)


def _nmea_settings(args, fallback=None):
    """NMEA settings from the command line, else ``fallback`` (a protocol's [nmea])."""
    from shiphandling.experiments.nmea import DEFAULT_ORIGIN, settings_from

    if not args.nmea:
        return fallback
    origin = DEFAULT_ORIGIN
    if args.nmea_origin:
        try:
            origin = tuple(float(v) for v in args.nmea_origin.split(","))
        except ValueError:
            origin = ()
        if len(origin) != 2:
            raise ValueError(f"--nmea-origin must be LAT,LON in degrees, got {args.nmea_origin!r}")
    return settings_from(args.nmea, args.nmea_heading_hz, args.nmea_position_hz, origin)


def _print_nmea(r: dict) -> None:
    n = r.get("nmea")
    if n:
        print(f"  NMEA to {', '.join(n['targets'])}: {n['sent']} sentences sent, {n['dropped']} "
              f"dropped (send buffer full), {n['errors']} failed")
        for target, message in n.get("failures", {}).items():
            print(f"    {target}: {message}")


def simulate_and_print(specs, out, as_json: bool, rerun_changed: bool = False,
                       wait_s: float = 0.0, nmea=None, speed: float = 0.0,
                       collect: list | None = None, group_size: int | None = None) -> int:
    """Run ``specs`` into ``out`` (experiments.batch.simulate_specs) and print a result per
    trial as it ends (or JSON at the end); exit 1 when one did not complete (another
    process was writing it). With ``collect`` the results are appended there and nothing
    is printed."""
    from shiphandling.experiments.batch import simulate_specs

    quiet = collect is not None
    shown = None if as_json or quiet else (lambda i, r: _print_result(specs[i], r))
    results = [] if collect is None else collect
    results += simulate_specs(specs, out, rerun_changed, wait_s, nmea=nmea, speed=speed,
                              group_size=group_size, on_result=shown)
    if as_json and not quiet:
        _print_json(results)
    return 1 if any(r["status"] != "complete" for r in results) else 0


def _print_run_tally(specs, results: list[dict], out) -> None:
    """One line for the trials ``run`` simulated (``--verbose``: a line per trial), then
    what did not run and the warnings."""
    skipped = sum(bool(r.get("skipped")) and r["status"] == "complete" for r in results)
    people = len({s.participant for s in specs})
    print(f"{len(results)} trials ({people} participants) in {out}: "
          f"{len(results) - skipped} simulated, {skipped} already complete")
    for spec, r in zip(specs, results):
        if r["status"] != "complete":
            _print_result(spec, r)
        else:
            _warn(r.get("warnings", []))


def _print_result(spec, r: dict) -> None:
    if r["status"] == "busy":
        print(f"{spec.summary()}\n  -> {r['path']} (skipped: {r['error']})")
    else:
        state = "already complete, skipped" if r["skipped"] else f"{r['n_samples']} samples"
        print(f"{spec.summary()}\n  -> {r['path']} ({state})")
        _print_nmea(r)
    _warn(r.get("warnings", []))


def _warn(lines) -> None:
    for w in lines:
        print(f"warning: {w}", file=sys.stderr)


def cmd_simulate(args) -> int:
    from shiphandling.experiments.batch import batch_specs
    from shiphandling.experiments.protocol import load_protocol

    if args.protocol and (args.ship or args.sea):
        raise ValueError("give either --protocol or --ship/--sea, not both")
    if args.protocol:
        specs = batch_specs(load_protocol(args.protocol), [args.participant],
                            _operator_table(args), seed=args.seed)
    else:
        from shiphandling.experiments.adhoc import single_trial_spec

        if not args.ship or not args.sea:
            raise ValueError("give --protocol FILE, or both --ship NAME and --sea NAME")
        specs = [single_trial_spec(args.ship, args.sea, args.duration,
                                   0 if args.seed is None else args.seed, args.participant,
                                   args.operator)]
    if args.scores_only:
        if args.nmea or args.speed:
            raise ValueError("--scores-only runs without logs: it takes no --nmea or --speed")
        return scores_and_print(specs, args)
    return simulate_and_print(specs, args.out, args.json, args.rerun_changed, args.wait,
                              nmea=_nmea_settings(args), speed=args.speed,
                              group_size=args.group_size)


def scores_and_print(specs, args) -> int:
    """``--scores-only``: the trials' scores without logs, into OUT/scores.csv."""
    from shiphandling.experiments.batch import run_scores
    from shiphandling.experiments.grouped import SCORE_GROUP_SIZE

    rows, path, previous = run_scores(
        specs, args.out, workers=getattr(args, "workers", 1), scheduler=getattr(args, "scheduler", None),
        progress=not (args.json or getattr(args, "quiet", False)),
        group_size=args.group_size or SCORE_GROUP_SIZE)
    if args.json:
        _print_json(rows)
        return 0
    for r in rows[:20]:
        print(score_line(r))
    if len(rows) > 20:
        print(f"... and {len(rows) - 20} more")
    print(f"{len(rows)} trials scored without per-sample logs -> {path}"
          + (f" (the earlier table is now {previous.name})" if previous else ""))
    return 0


def score_line(row: dict) -> str:
    """``KEY: <the kind's first two scores>`` (its monitor_summary: for course keeping
    "rms heading error 1.234 deg, rms rudder 2.345 deg")."""
    from shiphandling.experiments import kinds

    shown = [f"{label} {row[key]:.3f} {unit}".rstrip()
             for label, key, unit in kinds.get(row["kind"]).monitor_summary[:2] if key in row]
    return f"{row['key']}: {', '.join(shown)}"


def cmd_model_check(args) -> int:
    """``replay TRIAL --model``: the fitted operator steers the trial closed loop."""
    from pathlib import Path

    from shiphandling.analysis.helmsman.trial import AnalysisOptions, TrialAnalysis
    from shiphandling.experiments.analyze import analyze_folder
    from shiphandling.experiments.kinds.course.model_check import check_fitted_model

    other = [o for o, v in (("--check", args.check), ("--ship", args.ship), ("--out", args.out),
                            ("--allocator", args.allocator), ("--nmea", args.nmea)) if v]
    if other:
        raise ValueError(f"--model checks the fitted operator on the recorded trial; it does "
                         f"not combine with {', '.join(other)}")
    a, log, _ = analyze_folder(Path(args.logdir), AnalysisOptions())
    if not isinstance(a, TrialAnalysis):        # the course-keeping analysis
        raise ValueError(f"--model applies to course-keeping logs, not to this {a.kind} log")
    res = check_fitted_model(a, log, seeds=args.model_seeds)
    if args.json:
        _print_json(res.to_dict())
    else:
        print("\n".join(res.lines()))
    return 0


def cmd_replay(args) -> int:
    from shiphandling.experiments.replay import replay_log

    if args.model:
        return cmd_model_check(args)
    nmea = _nmea_settings(args)
    if nmea is not None:
        from shiphandling.experiments import kinds
        from shiphandling.experiments.nmea import stream_log
        from shiphandling.experiments.trial_log import read_trial

        log = read_trial(args.logdir)
        spec = kinds.spec_from_meta(log.meta)
        feed = kinds.nmea_feed(spec, log.frame.columns, nmea)
        if feed is None:
            raise ValueError(f"trials of kind {spec.kind!r} send no NMEA")
        report = stream_log(log.frame, feed, args.speed)
        _print_nmea({"nmea": report})
        if not (args.check or args.out or args.ship or args.allocator):
            return 0

    res = replay_log(args.logdir, out_dir=args.out, ship=_ship(args.ship),
                     allocator=args.allocator, sector=args.sector)
    d = res.to_dict()
    if args.json:
        _print_json(d)
    else:
        for w in d.get("warnings", []):
            print(f"warning: {w}", file=sys.stderr)
        print("\n".join(res.lines()))
    if args.check:
        if res.checkable:
            raise ValueError(res.checkable)
        if res.problems:
            raise CheckFailed("the log contradicts its sidecar: " + "; ".join(res.problems))
        if not res.reproduced():
            raise CheckFailed(res.mismatch() + "\n" + res.exactness_line())
        if not args.json:
            print(res.check_passed())
            print(res.exactness_line())
    return 0


def _ship(ref):
    if ref is None:
        return None
    from shiphandling.shipdata.ships import load_ship

    return load_ship(ref)


def cmd_batch(args) -> int:
    from shiphandling.experiments.batch import batch_specs, participant_ids, run_batch
    from shiphandling.experiments.grouped import GROUP_SIZE
    from shiphandling.experiments.protocol import load_protocol

    study = load_protocol(args.protocol)
    specs = batch_specs(study, participant_ids(args.participants), _operator_table(args),
                        vary_seed=args.vary_seed)
    if args.scores_only:
        return scores_and_print(specs, args)
    results = run_batch(specs, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=not (args.json or args.quiet), rerun_changed=args.rerun_changed,
                        wait_s=args.wait, group_size=args.group_size or GROUP_SIZE)
    failed = [r for r in results if r["status"] == "failed"]
    busy = [r for r in results if r["status"] == "busy"]
    skipped = sum(1 for r in results if r.get("skipped") and r["status"] == "complete")
    if args.json:
        _print_json(results)
    else:
        run = len(results) - len(failed) - len(busy) - skipped
        print(f"{len(results)} trials in {args.out}: {run} run, {skipped} already complete, "
              f"{len(busy)} being written by another process, {len(failed)} failed")
        for r in failed + busy:
            print(f"  {r['status']} {r['key']}: {r['error']}", file=sys.stderr)
        _warn(sorted({w for r in results for w in r.get("warnings", [])}))
    return 1 if failed or busy else 0


def cmd_trials_list(args) -> int:
    from shiphandling.experiments.catalogue import listing

    problems, df, cols = listing(args.study, reconcile=args.reconcile)
    for p in problems:
        print(f"skipped: {p}", file=sys.stderr)
    if args.json:
        from pathlib import Path

        from shiphandling.experiments.provenance import environment_of

        shown = df[cols + ["key"]]
        rows = shown.astype(object).where(shown.notna(), None).to_dict(orient="records")
        for row, rel in zip(rows, df["path"]):
            row["environment"] = environment_of(Path(args.study) / rel)
        _print_json(rows)
        return 1 if problems else 0
    if df.empty:
        print("no trials catalogued")
        return 1 if problems else 0
    print(df[cols].fillna("").to_string(index=False))
    return 1 if problems else 0


def cmd_trials_reindex(args) -> int:
    """Rebuild a study's catalogue from its logs (moving a damaged file aside)."""
    from shiphandling.experiments.catalogue import rebuild

    r = rebuild(args.study)
    if args.json:
        _print_json(r)
    else:
        if r["moved"]:
            print(f"the catalogue was damaged ({r['reason']}); moved it to {r['moved']}")
        print(f"indexed {r['indexed']} trial folders of {args.study} from their logs"
              + (f"; {len(r['problems'])} could not be read" if r["problems"] else ""))
        if r["moved"]:
            print("scores are not in the new catalogue until `analyze` runs again")
        for p in r["problems"]:
            print(f"skipped: {p}", file=sys.stderr)
    return 1 if r["problems"] else 0


def _grouping_options(p) -> None:
    from shiphandling.experiments.group_size import GROUP_SIZE, MAX_GROUP_SIZE, SCORE_GROUP_SIZE

    p.add_argument("--group-size", type=number(int, minimum=1, maximum=MAX_GROUP_SIZE),
                   default=None, metavar="N",
                   help=f"virtual trials stepped together on the batched core (default "
                   f"{GROUP_SIZE}, {SCORE_GROUP_SIZE} with --scores-only; 1: one by one)")
    p.add_argument("--scores-only", action="store_true",
                   help="no per-sample logs: run the trials on the batched core and write "
                   "their scores to OUT/scores.csv (for sweeps)")


def _resume_options(p) -> None:
    p.add_argument("--rerun-changed", action="store_true",
                   help="a complete trial recorded from another spec (edited protocol, other "
                   "options, other software version) is moved aside as NAME.superseded-N and "
                   "run again (default: refuse)")
    p.add_argument("--wait", type=number(minimum=0, maximum=86400, unit="s"), default=0.0,
                   metavar="S", help="wait up to S seconds for a trial another process is "
                   "writing (default: report it busy and go on)")


def _display_available() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and \
        os.environ.get("SDL_VIDEODRIVER", "") not in ("dummy", "offscreen")


def _axes(text: str) -> tuple[int, int, int]:
    """``--dp-axes 1,0,2`` -> (1, 0, 2): three distinct joystick axis indices >= 0."""
    try:
        axes = tuple(int(v) for v in text.split(","))
    except ValueError:
        axes = ()
    if len(axes) != 3 or len(set(axes)) != 3 or min(axes) < 0:
        raise ValueError(f"--dp-axes must be three distinct axis numbers X,Y,N (e.g. 1,0,2), "
                         f"got {text!r}")
    return axes


def _size(text: str) -> tuple[int, int]:
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise ValueError(f"--size must be WIDTHxHEIGHT in pixels (e.g. 1280x800), got {text!r}") from None
    if w < 320 or h < 240:
        raise ValueError(f"--size must be at least 320x240, got {text!r}")
    return w, h


def run_station(protocol, participant, out, size="1280x800", fullscreen=False, device=None,
                calibrate=False, dp_axes=None, display=0, nmea=None) -> int:
    """Open the pygame station on a protocol (the `trial` command and `run` with a display)."""
    from pathlib import Path

    from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, load_protocol

    axes = _axes(dp_axes) if dp_axes else None
    study = load_protocol(protocol or DEFAULT_PROTOCOL())
    if not _display_available():
        raise ValueError("no display: the helm station needs a screen (use `main.py run "
                         "--headless` or `simulate` for virtual trials)")
    from shiphandling.ui.station import run_session

    results = run_session(study, Path(out or f"runs/{study.name}"), participant=participant,
                          size=_size(size), fullscreen=fullscreen, device=device,
                          calibrate=calibrate, dp_axes=axes, display=display, nmea=nmea)
    for r in results:
        print(f"{r['trial']}: {r['status']}, {r['score_label']}, {r['late_frames']} late frames "
              f"-> {r['path']}")
        _print_nmea(r)
    return 0


def cmd_trial(args) -> int:
    """The pygame helm station (or its screenshots)."""
    if args.screenshots:
        import os

        from shiphandling.experiments.protocol import DEFAULT_PROTOCOL, load_protocol

        study = load_protocol(args.protocol or DEFAULT_PROTOCOL())
        if not _display_available():
            os.environ["SDL_VIDEODRIVER"] = "dummy"
        from shiphandling.ui.screenshots import render_screens

        paths = render_screens(study, args.screenshots)
        print(f"{len(paths)} screenshots in {args.screenshots}")
        return 0
    return run_station(args.protocol, args.participant, args.out, args.size, args.fullscreen,
                       args.device, args.calibrate, getattr(args, "dp_axes", None),
                       display=args.display, nmea=_nmea_settings(args))


def cmd_run(args) -> int:
    """The main job: the default protocol, at the station or headless."""
    from shiphandling.experiments.main_job import default_people, run_main_job

    if _display_available() and not args.headless:
        print("display found: opening the helm station with the default protocol "
              "(use --headless for a virtual helmsman)")
        return run_station(None, None, args.out)
    people = default_people(args.participant, args.participants)
    job_args = (args.out, people, _operator_table(args), args.rerun_changed, args.wait)
    if args.json:
        job = run_main_job(*job_args)
        res = job.analysis
        _print_json({"trials": job.trials,
                     "report": str(res.report) if res and res.report else None,
                     "analyses": [a.to_dict(arrays=False) for a in res.analyses] if res else []})
        return job.exit_code

    def simulated(job):
        if not args.verbose:
            _print_run_tally(job.specs, job.trials, args.out)
        if job.complete:
            print(f"analysing {args.out} ...")

    print(f"no display (or --headless): running the default study with {len(people)} virtual "
          f"helmsm{'e' if len(people) > 1 else 'a'}n")
    job = run_main_job(*job_args, on_result=_print_result if args.verbose else None,
                       after_simulation=simulated)
    return print_analysis(job.analysis, as_json=False, verbose=args.verbose) if job.complete \
        else job.exit_code


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    r = sub.add_parser("run", help="the main job: the default protocol (headless without display)",
                       description="Run the shipped default protocol: at the pygame station "
                       "when a display exists, otherwise headless with a virtual helmsman.")
    r.add_argument("--headless", action="store_true", help="never open a window")
    r.add_argument("--participant", default=None,
                   help="headless: run this one participant id only")
    r.add_argument("--participants", type=number(int, minimum=1, maximum=MAX_PARTICIPANTS), default=4,
                   help="headless: virtual participants virtual-1..N (default 4, a full Latin "
                   "square of the default study)")
    r.add_argument("--out", default="runs/default", help="study folder (default runs/default)")
    _resume_options(r)
    r.add_argument("--json", action="store_true",
                   help="headless: print the trials and their analyses as one JSON document")
    r.add_argument("--verbose", action="store_true",
                   help="headless: every trial's notes (default: each distinct note once)")
    r.add_argument("--operator", choices=SIMULATED_KINDS,
                   help="headless: this virtual helmsman instead of the protocol's "
                   "human-limited participants (e.g. mcruer, the ideal operator)")
    r.set_defaults(func=cmd_run, runs_trials=True)

    m = sub.add_parser("simulate", help="run trials headless with a virtual helmsman",
                       description="Run a protocol's trials (or one --ship/--sea trial) with a "
                       "virtual helmsman and write the same logs as a human trial. Trials "
                       "already complete in --out are skipped (resume).")
    m.add_argument("--protocol", metavar="FILE", help="protocol TOML")
    m.add_argument("--ship", help="ship preset or TOML (without --protocol)")
    m.add_argument("--sea", help="sea-state name or TOML (without --protocol)")
    m.add_argument("--operator", choices=SIMULATED_KINDS,
                   help="virtual helmsman (default: the protocol's, else mcruer)")
    m.add_argument("--duration", type=number(above=0, maximum=MAX_DURATION_S, unit="s"),
                   default=600.0, help="trial length, s (default 600)")
    m.add_argument("--seed", type=number(int, minimum=0), default=None, help="disturbance seed")
    m.add_argument("--participant", default="virtual-1", help="participant id")
    m.add_argument("--out", required=True, metavar="DIR", help="study folder for the logs")
    _nmea_options(m, "run at this many times real time (default 0: as fast as possible)")
    _resume_options(m)
    _grouping_options(m)
    m.add_argument("--json", action="store_true", help="print JSON")
    m.set_defaults(func=cmd_simulate, runs_trials=True)

    rp = sub.add_parser("replay", help="re-run a recorded log through the model",
                        description="Feed a trial log's recorded helm commands and disturbance "
                        "back through the simulation core. --check verifies the recorded "
                        "headings are reproduced (exit 1 beyond 1e-9 deg); --ship replays the "
                        "same helm input on another ship. DP logs: the recorded force commands "
                        "and gust go back through the DP plant; --check verifies positions, "
                        "headings and azimuths; --allocator/--sector re-allocate them. --model "
                        "lets the operator fitted to the trial steer its own ship and "
                        "disturbance closed loop and compares it with the record (VAF, "
                        "scores; docs/prediction.md).")
    rp.add_argument("logdir", help="trial folder (holding trial.json and samples.csv)")
    rp.add_argument("--check", action="store_true", help="verify the recorded headings")
    rp.add_argument("--ship", help="replay the recorded helm on this ship instead (course "
                    "keeping; open loop: the helm does not react to the new headings)")
    rp.add_argument("--model", action="store_true",
                    help="course keeping: the fitted operator (McRuer fit and remnant) steers "
                    "the trial's own disturbance closed loop; prints VAF and predicted "
                    "against recorded scores")
    rp.add_argument("--model-seeds", type=number(int, minimum=1, maximum=100),
                    default=5, metavar="N", help="remnant seeds of --model (default 5)")
    rp.add_argument("--allocator", choices=ALLOCATORS,
                    help="DP logs: re-allocate the recorded tau with this allocator (open loop)")
    rp.add_argument("--sector", type=number(minimum=0, maximum=90, unit="deg"), metavar="DEG",
                    help="DP logs: sector half-width for --allocator (0..90 deg)")
    rp.add_argument("--out", metavar="DIR", help="also write the replayed trial into this study folder")
    _nmea_options(rp, "with --nmea: send the recorded rows at this many times real time "
                  "(default 0: as fast as possible; 1 = as recorded)")
    rp.add_argument("--json", action="store_true", help="print JSON")
    rp.set_defaults(func=cmd_replay, runs_trials=True)

    b = sub.add_parser("batch", help="many virtual trials in parallel",
                       description="Run a protocol for N virtual participants (P001...) in "
                       "parallel, locally with K processes or on a Dask cluster, into one study "
                       "folder and catalogue. Complete trials are skipped (resume).")
    b.add_argument("--protocol", required=True, metavar="FILE", help="protocol TOML")
    b.add_argument("--participants", type=number(int, minimum=1, maximum=MAX_PARTICIPANTS),
                   required=True, help="number of participants")
    b.add_argument("--out", required=True, metavar="DIR", help="study folder")
    b.add_argument("--workers", type=number(int, minimum=1, maximum=256), default=1,
                   help="local worker processes (default 1)")
    b.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://...)")
    b.add_argument("--operator", choices=SIMULATED_KINDS,
                   help="virtual helmsman (course-keeping trials)")
    b.add_argument("--vary-seed", action="store_true",
                   help="give every participant its own disturbance/gust seed per trial")
    _resume_options(b)
    _grouping_options(b)
    b.add_argument("--json", action="store_true", help="print JSON")
    b.add_argument("--quiet", action="store_true",
                   help="no progress bar (it is drawn only on a terminal anyway)")
    b.set_defaults(func=cmd_batch, runs_trials=True)

    tr = sub.add_parser("trial", help="the pygame helm station for volunteers",
                        description="Run a protocol at the station: participant id, instructions, "
                        "practice, countdown, trials, rest, end. Course keeping: the "
                        "helm-and-compass screen (LEFT/RIGHT helm, C centre). DP trials: the "
                        "plan-view DP screen (joystick X/Y/twist, or W/S A/D Q/E, X zeroes). "
                        "SPACE start, P pause, ESC abort (confirm).")
    tr.add_argument("--protocol", metavar="FILE", help="protocol TOML (default: shipped default)")
    tr.add_argument("--participant", help="participant id (default: asked on screen)")
    tr.add_argument("--fullscreen", action="store_true", help="full screen")
    tr.add_argument("--size", default="1280x800", help="window size WxH (default 1280x800)")
    tr.add_argument("--device", type=number(int, minimum=0, maximum=63),
                    help="joystick index to steer with")
    tr.add_argument("--calibrate", action="store_true", help="calibrate the joystick first")
    tr.add_argument("--dp-axes", metavar="X,Y,N",
                    help="DP trials: joystick axes for surge, sway, yaw (default 1,0,2: a "
                    "flight stick's twist; a gamepad's right stick is often 3)")
    tr.add_argument("--out", metavar="DIR", help="study folder (default runs/STUDY)")
    tr.add_argument("--screenshots", metavar="DIR",
                    help="render every screen to PNG at 1024x768 and 1920x1080 and exit")
    tr.add_argument("--display", type=number(int, minimum=0, maximum=15), default=0,
                    help="put the station on this monitor (SDL display index, default 0), "
                    "windowed or with --fullscreen")
    _nmea_options(tr, None)
    tr.set_defaults(func=cmd_trial, runs_trials=True)
    t = sub.add_parser("trials", help="the trial catalogue of a study folder",
                       description="Query a study folder's trial catalogue.")
    tsub = t.add_subparsers(dest="trials_command", metavar="SUBCOMMAND", required=True)
    tl = tsub.add_parser("list", help="list the catalogued trials",
                         description="List every trial of a study folder with its status.")
    tl.add_argument("study", help="study folder")
    tl.add_argument("--reconcile", action="store_true",
                    help="rebuild the catalogue from the trial folders first (trials reindex)")
    tl.add_argument("--json", action="store_true", help="print JSON")
    tl.set_defaults(func=cmd_trials_list)
    ti = tsub.add_parser("reindex", help="rebuild the catalogue from the trial logs",
                         description="Index every trial folder (current trials and earlier "
                         "attempts) of a study from its log, drop rows of folders that are "
                         "gone; a damaged catalogue file is moved aside first. Scores come "
                         "back with `analyze`.")
    ti.add_argument("study", help="study folder")
    ti.add_argument("--json", action="store_true", help="print JSON")
    ti.set_defaults(func=cmd_trials_reindex)
    trials_import.register(tsub)
