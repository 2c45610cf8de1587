"""`run`, `simulate`, `replay`, `batch`, `trials list`, `trial`: trials, logs and the station."""

from __future__ import annotations

import argparse
import sys

from .common import CheckFailed, _print_json
from .analysis_cmds import cmd_analyze


def _operator_override(args) -> dict | None:
    return None if not getattr(args, "operator", None) else {"kind": args.operator}


def _adhoc_spec(args):
    """A one-trial spec from --ship/--sea (simulate without a protocol)."""
    from experiments.trial_spec import TrialSpec
    from sim.presets import load_ship
    from sim.sea import load_sea

    if not args.ship or not args.sea:
        raise ValueError("give --protocol FILE, or both --ship NAME and --sea NAME")
    if not args.duration > 0:
        raise ValueError(f"--duration must be > 0 s, got {args.duration!r}")
    ship, sea = load_ship(args.ship), load_sea(args.sea)
    run_in = min(60.0, 0.1 * args.duration)
    return TrialSpec(study="simulate", participant=args.participant, block="simulate",
                     sequence=1, trial=f"{ship.name}-{sea.name}-seed{args.seed}", ship=ship,
                     sea=sea, duration_s=args.duration, run_in_s=run_in, seed=args.seed,
                     device="virtual", operator=_operator_override(args) or {"kind": "mcruer"})


def cmd_simulate(args) -> int:
    from dataclasses import replace

    from experiments.protocol import load_protocol
    from experiments.runner import run_trial

    if args.protocol and (args.ship or args.sea):
        raise ValueError("give either --protocol or --ship/--sea, not both")
    if args.protocol:
        specs = load_protocol(args.protocol).trials_for(args.participant)
        if args.operator:
            specs = [replace(s, operator=_operator_override(args)) for s in specs]
        if args.seed is not None:
            specs = [replace(s, seed=args.seed) for s in specs]
    else:
        args.seed = 0 if args.seed is None else args.seed
        specs = [_adhoc_spec(args)]
    results = [run_trial(s, args.out) for s in specs]
    if args.json:
        _print_json(results)
        return 0
    for s, r in zip(specs, results):
        state = "already complete, skipped" if r["skipped"] else f"{r['n_samples']} samples"
        print(f"{s.summary()}\n  -> {r['path']} ({state})")
    return 0


def _json_or_warnings(args, d: dict) -> bool:
    """Print ``d`` as JSON (returns False), or its warnings to stderr (returns True:
    the caller prints its text)."""
    if args.json:
        _print_json(d)
        return False
    for w in d.get("warnings", []):
        print(f"warning: {w}", file=sys.stderr)
    return True


def cmd_replay_dp(args) -> int:
    """``replay`` of a DP log (see experiments.dp_replay)."""
    from experiments.dp_replay import DP_REPLAY_TOLERANCE, replay_dp_trial

    if args.ship:
        raise ValueError("--ship applies to course-keeping logs; a DP log replays on its "
                         "recorded vessel (use --allocator/--sector to re-allocate)")
    res = replay_dp_trial(args.logdir, args.allocator, args.sector, out_dir=args.out)
    d = res.to_dict()
    if _json_or_warnings(args, d):
        via = "" if res.same_allocator else f" (recorded with {d['recorded_allocator']}, open loop)"
        print(f"replayed {d['n_samples']} DP samples of {d['log']} (status {d['status']}) with "
              f"allocator {d['allocator']}{via}")
        print(f"  rms position offset {d['rms_position_offset_m']:.3f} m; max |replayed - "
              f"recorded|: position {d['max_position_diff_m']:.3g} m, heading "
              f"{d['max_heading_diff_deg']:.3g} deg, azimuth {d['max_azimuth_diff_deg']:.3g} deg")
    if args.check:
        if not res.same_allocator:
            raise ValueError("--check compares with the recorded allocator; drop --allocator/--sector")
        if not res.reproduced():
            raise CheckFailed(f"replayed DP trial differs from the log (position "
                              f"{d['max_position_diff_m']:.3g} m, heading "
                              f"{d['max_heading_diff_deg']:.3g} deg, azimuth "
                              f"{d['max_azimuth_diff_deg']:.3g} deg; tolerance "
                              f"{DP_REPLAY_TOLERANCE:g})")
        if not args.json:
            print(f"check passed: positions, headings and azimuths reproduced within "
                  f"{DP_REPLAY_TOLERANCE:g}")
    return 0


def cmd_replay(args) -> int:
    from experiments.replay import REPLAY_TOLERANCE_DEG, replay_trial
    from experiments.trial_log import read_sidecar
    from sim.presets import load_ship

    if read_sidecar(args.logdir).get("spec", {}).get("kind") == "dp":
        return cmd_replay_dp(args)
    if args.allocator or args.sector is not None:
        raise ValueError("--allocator/--sector apply to DP logs; this is a course-keeping log")
    ship = load_ship(args.ship) if args.ship else None
    res = replay_trial(args.logdir, ship, out_dir=args.out)
    d = res.to_dict()
    if _json_or_warnings(args, d):
        print(f"replayed {d['n_samples']} samples of {d['log']} (status {d['status']}) on "
              f"{d['ship']}" + ("" if d["ship"] == d["recorded_ship"]
                               else f" (recorded on {d['recorded_ship']})"))
        print(f"  rms heading {d['rms_heading_deg']:.4f} deg; max |replayed - recorded heading| "
              f"= {d['max_abs_diff_deg']:.3g} deg")
    if args.check:
        if args.ship and res.ship != res.recorded_ship:
            raise ValueError("--check compares with the recorded ship; drop --ship")
        if not d["max_abs_diff_deg"] <= REPLAY_TOLERANCE_DEG:
            raise CheckFailed(f"replayed headings differ by {d['max_abs_diff_deg']:.3g} deg "
                              f"(> {REPLAY_TOLERANCE_DEG:g} deg)")
        if not args.json:
            print(f"check passed: headings reproduced within {REPLAY_TOLERANCE_DEG:g} deg")
    return 0


def cmd_batch(args) -> int:
    from experiments.batch import batch_specs, participant_ids, run_batch
    from experiments.protocol import load_protocol

    study = load_protocol(args.protocol)
    specs = batch_specs(study, participant_ids(args.participants), _operator_override(args),
                        vary_seed=args.vary_seed)
    results = run_batch(specs, args.out, workers=args.workers, scheduler=args.scheduler,
                        progress=not args.json)
    failed = [r for r in results if r["status"] != "complete"]
    skipped = sum(1 for r in results if r.get("skipped"))
    if args.json:
        _print_json(results)
    else:
        print(f"{len(results)} trials in {args.out}: {len(results) - len(failed) - skipped} run, "
              f"{skipped} already complete, {len(failed)} failed")
        for r in failed:
            print(f"  failed {r['key']}: {r['error']}", file=sys.stderr)
    return 1 if failed else 0


def cmd_trials_list(args) -> int:
    from pathlib import Path

    from experiments.catalogue import CATALOGUE_FILE, Catalogue

    study = Path(args.study)
    if not (study / CATALOGUE_FILE).exists() and not any(study.rglob("trial.json")):
        raise ValueError(f"{study} is not a study folder (no {CATALOGUE_FILE}, no trials)")
    with Catalogue(study) as cat:
        problems = cat.reconcile() if args.reconcile else []
        df = cat.frame()
    for p in problems:
        print(f"warning: {p}", file=sys.stderr)
    cols = ["participant", "sequence", "block", "trial", "ship", "sea", "status", "n_samples",
            "rms_heading_deg", "path"]
    if "kind" in df and (df["kind"] == "dp").any():   # DP trials: vessel, weather, allocator
        cols[6:6] = ["allocator"]
        cols[-1:-1] = ["rms_position_m", "energy_J"]
    if args.json:
        _print_json(df[cols + ["key"]].astype(object).where(df[cols + ["key"]].notna(), None)
                    .to_dict(orient="records"))
        return 0
    if df.empty:
        print("no trials catalogued")
        return 0
    print(df[cols].to_string(index=False))
    return 0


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


def cmd_trial(args) -> int:
    """The pygame helm station (or its screenshots)."""
    import os
    from pathlib import Path

    from experiments.protocol import DEFAULT_PROTOCOL, load_protocol

    dp_axes = _axes(args.dp_axes) if getattr(args, "dp_axes", None) else None
    study = load_protocol(args.protocol or DEFAULT_PROTOCOL())
    if args.screenshots:
        if not _display_available():
            os.environ["SDL_VIDEODRIVER"] = "dummy"
        from ui.screenshots import render_screens

        paths = render_screens(study, args.screenshots)
        print(f"{len(paths)} screenshots in {args.screenshots}")
        return 0
    if not _display_available():
        raise ValueError("no display: the helm station needs a screen (use `main.py run "
                         "--headless` or `simulate` for virtual trials)")
    w, h = (int(v) for v in args.size.lower().split("x"))
    from ui.station import Station

    out = Path(args.out or f"runs/{study.name}")
    station = Station(study, out, participant=args.participant, size=(w, h), dp_axes=dp_axes,
                      fullscreen=args.fullscreen, device=args.device)
    if args.calibrate:
        import pygame

        from ui.station import calibrate

        if pygame.joystick.get_count() == 0:
            raise ValueError("--calibrate: no joystick connected")
        calibrate(pygame.joystick.Joystick(args.device or 0))
    results = station.run()
    import pygame

    pygame.quit()
    for r in results:
        score = (f"rms position offset {r['rms_position_m']:.2f} m" if r["kind"] == "dp"
                 else f"rms heading {r['rms_heading_deg']:.2f} deg")
        print(f"{r['trial']}: {r['status']}, {score}, {r['late_frames']} late frames -> {r['path']}")
    return 0


def cmd_run(args) -> int:
    """The main job: the default protocol, at the station or headless."""
    from experiments.protocol import DEFAULT_PROTOCOL

    if _display_available() and not args.headless:
        print("display found: opening the helm station with the default protocol "
              "(use --headless for a virtual helmsman)")
        return cmd_trial(argparse.Namespace(protocol=None, participant=None, screenshots=None,
                                            size="1280x800", out=args.out, fullscreen=False,
                                            device=None, calibrate=False))
    print("no display (or --headless): running the default trial with a virtual helmsman")
    ns = argparse.Namespace(protocol=str(DEFAULT_PROTOCOL()), participant=args.participant,
                            ship=None, sea=None,
                            operator=None, seed=None, out=args.out, json=False)
    rc = cmd_simulate(ns)
    if rc:
        return rc
    from pathlib import Path

    report = Path(args.out) / "report"
    print(f"analysing {args.out} ...")
    return cmd_analyze(argparse.Namespace(logdir=[args.out], report=str(report), json=False))


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    r = sub.add_parser("run", help="the main job: the default protocol (headless without display)",
                       description="Run the shipped default protocol: at the pygame station "
                       "when a display exists, otherwise headless with a virtual helmsman.")
    r.add_argument("--headless", action="store_true", help="never open a window")
    r.add_argument("--participant", default="virtual-1", help="participant id (default virtual-1)")
    r.add_argument("--out", default="runs/default", help="study folder (default runs/default)")
    r.set_defaults(func=cmd_run)

    m = sub.add_parser("simulate", help="run trials headless with a virtual helmsman",
                       description="Run a protocol's trials (or one --ship/--sea trial) with a "
                       "virtual helmsman and write the same logs as a human trial. Trials "
                       "already complete in --out are skipped (resume).")
    m.add_argument("--protocol", metavar="FILE", help="protocol TOML")
    m.add_argument("--ship", help="ship preset or TOML (without --protocol)")
    m.add_argument("--sea", help="sea-state name or TOML (without --protocol)")
    m.add_argument("--operator", choices=["pd", "mcruer", "autopilot"],
                   help="virtual helmsman (default: the protocol's, else mcruer)")
    m.add_argument("--duration", type=float, default=600.0, help="trial length, s (default 600)")
    m.add_argument("--seed", type=int, default=None, help="disturbance seed")
    m.add_argument("--participant", default="virtual-1", help="participant id")
    m.add_argument("--out", required=True, metavar="DIR", help="study folder for the logs")
    m.add_argument("--json", action="store_true", help="print JSON")
    m.set_defaults(func=cmd_simulate)

    rp = sub.add_parser("replay", help="re-run a recorded log through the model",
                        description="Feed a trial log's recorded helm commands and disturbance "
                        "back through the simulation core. --check verifies the recorded "
                        "headings are reproduced (exit 1 beyond 1e-9 deg); --ship replays the "
                        "same helm input on another ship. DP logs: the recorded force commands "
                        "and gust go back through the DP plant; --check verifies positions, "
                        "headings and azimuths; --allocator/--sector re-allocate them.")
    rp.add_argument("logdir", help="trial folder (holding trial.json and samples.csv)")
    rp.add_argument("--check", action="store_true", help="verify the recorded headings")
    rp.add_argument("--ship", help="replay on this ship instead (course keeping)")
    rp.add_argument("--allocator", choices=["conventional", "qp", "explicit"],
                    help="DP logs: re-allocate the recorded tau with this allocator (open loop)")
    rp.add_argument("--sector", type=float, metavar="DEG",
                    help="DP logs: sector half-width for --allocator (0..90 deg)")
    rp.add_argument("--out", metavar="DIR", help="also write the replayed trial into this study folder")
    rp.add_argument("--json", action="store_true", help="print JSON")
    rp.set_defaults(func=cmd_replay)

    b = sub.add_parser("batch", help="many virtual trials in parallel",
                       description="Run a protocol for N virtual participants (P001...) in "
                       "parallel, locally with K processes or on a Dask cluster, into one study "
                       "folder and catalogue. Complete trials are skipped (resume).")
    b.add_argument("--protocol", required=True, metavar="FILE", help="protocol TOML")
    b.add_argument("--participants", type=int, required=True, help="number of participants")
    b.add_argument("--out", required=True, metavar="DIR", help="study folder")
    b.add_argument("--workers", type=int, default=1, help="local worker processes (default 1)")
    b.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://...)")
    b.add_argument("--operator", choices=["pd", "mcruer", "autopilot"],
                   help="virtual helmsman (course-keeping trials)")
    b.add_argument("--vary-seed", action="store_true",
                   help="give every participant its own disturbance/gust seed per trial")
    b.add_argument("--json", action="store_true", help="print JSON")
    b.set_defaults(func=cmd_batch)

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
    tr.add_argument("--device", type=int, help="joystick index to steer with")
    tr.add_argument("--calibrate", action="store_true", help="calibrate the joystick first")
    tr.add_argument("--dp-axes", metavar="X,Y,N",
                    help="DP trials: joystick axes for surge, sway, yaw (default 1,0,2: a "
                    "flight stick's twist; a gamepad's right stick is often 3)")
    tr.add_argument("--out", metavar="DIR", help="study folder (default runs/STUDY)")
    tr.add_argument("--screenshots", metavar="DIR",
                    help="render every screen to PNG at 1024x768 and 1920x1080 and exit")
    tr.set_defaults(func=cmd_trial)
    t = sub.add_parser("trials", help="the trial catalogue of a study folder",
                       description="Query a study folder's trial catalogue.")
    tsub = t.add_subparsers(dest="trials_command", metavar="SUBCOMMAND", required=True)
    tl = tsub.add_parser("list", help="list the catalogued trials",
                         description="List every trial of a study folder with its status.")
    tl.add_argument("study", help="study folder")
    tl.add_argument("--reconcile", action="store_true",
                    help="re-read every trial folder into the catalogue first")
    tl.add_argument("--json", action="store_true", help="print JSON")
    tl.set_defaults(func=cmd_trials_list)
