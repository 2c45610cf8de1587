"""`maneuver`: standard maneuvers (zig-zag, turning circle, direct and reverse spiral,
pull-out) on a ship with their IMO verdict, and the IMO table for every preset."""

from __future__ import annotations

import re
from pathlib import Path

from .common import _print_json, number

KINDS = ("zigzag", "turning", "spiral", "reverse-spiral", "pullout", "all")
_DEFAULT_ANGLE = {"zigzag": 10.0, "turning": 35.0, "spiral": 20.0, "pullout": 20.0}


def _run(kind: str, ship, args):
    from shiphandling.sim import maneuvers

    angle = args.angle if args.angle is not None else _DEFAULT_ANGLE.get(kind)
    if kind == "zigzag":
        return maneuvers.zigzag([ship], angle, args.execute)[0]
    if kind == "turning":
        return maneuvers.turning_circle([ship], angle)[0]
    if kind == "spiral":
        return maneuvers.direct_spiral([ship], angle, args.step)[0]
    if kind == "reverse-spiral":
        return maneuvers.reverse_spiral(ship)
    return maneuvers.pull_out([ship], angle)[0]


def _imo_rows(ship, result) -> list[dict]:
    from shiphandling.analysis.maneuvering import imo
    from shiphandling.sim.maneuvers import TurningCircle, ZigZag

    if isinstance(result, ZigZag):
        return imo.zigzag_criteria(ship, result)
    if isinstance(result, TurningCircle):
        return imo.turning_criteria(ship, result)
    return []


def _value(k: str, v) -> str:
    if v is None:
        timed = "overshoot" in k or k.endswith("_time_s") or k.startswith("time_")
        return f"{k} {'not reached' if timed else 'not read'}"
    return f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"


def _line(result) -> str:
    s = result.summary()
    notes = [s.pop(k) for k in ("unchecked", "note") if k in s]
    return "  ".join(_value(k, v) for k, v in s.items()) + "".join(
        f"\n  note: {n}" for n in notes)


def _imo_lines(ship, rows) -> list[str]:
    from shiphandling.analysis.maneuvering.imo import scope_note, verdict

    if not rows:
        return []
    lines = [f"IMO MSC.137(76): {verdict(ship, rows)}"]
    for r in rows:
        shown = "not reached" if r["value"] is None else f"{r['value']:.3g} {r['unit']}"
        mark = {True: "pass", False: "fail", None: "not judged"}[r["passed"]]
        lines.append(f"  {r['criterion']}: {shown} (limit {r['limit']:g} {r['unit']}): {mark}")
    note = scope_note(ship)
    return lines + ([f"  note: {note}"] if note else [])


def _fmt(x, width: int, digits: int) -> str:
    return f"{'n.r.':>{width}s}" if x is None or x != x else f"{x:{width}.{digits}f}"


def _print_table(rows) -> None:
    print(f"{'ship':8s} {'L m':>5s} {'L/V s':>6s} {'2dc analytic':>12s} {'2dc spiral':>10s} "
          f"{'OS1 10/10':>9s} {'OS2 10/10':>9s} {'OS1 20/20':>9s} {'advance L':>9s} "
          f"{'tact. D L':>9s} {'init. L':>7s}  IMO")
    for r in rows:
        imo = {c["criterion"]: c["value"] for c in r["imo"]}
        print(f"{r['ship']:8s} {r['L_m']:5.0f} {r['L_over_V']:6.1f} "
              f"{r['loop_width_analytic_deg']:12.2f} "
              f"{_fmt(r['loop_width_reverse_spiral_deg'], 10, 2)} "
              f"{_fmt(imo.get('10/10 first overshoot'), 9, 1)} "
              f"{_fmt(imo.get('10/10 second overshoot'), 9, 1)} "
              f"{_fmt(imo.get('20/20 first overshoot'), 9, 1)} "
              f"{_fmt(imo.get('advance'), 9, 2)} {_fmt(imo.get('tactical diameter'), 9, 2)} "
              f"{_fmt(imo.get('initial turning'), 7, 2)}  {r['imo_verdict']}")
    print("n.r.: not reached (the rudder never checked the swing). MSC.137(76) applies to "
          "ships of 100 m and over; shorter ships are measured but not judged.")


def _file_part(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", text).strip("_") or "ship"


def _write_histories(out_dir: Path, ship_name: str, name: str, result) -> Path:
    import pandas as pd

    out_dir.mkdir(parents=True, exist_ok=True)
    path = out_dir / f"{_file_part(ship_name)}-{name}.csv"
    pd.DataFrame(result.histories()).to_csv(path, index=False, float_format="%.10g")
    return path


def _with_histories(summary: dict, result) -> dict:
    return {**summary, "histories": {k: v.tolist() for k, v in result.histories().items()}}


def _plot_path(base: Path, name: str) -> Path:
    return base.with_name(f"{base.stem}-{name}{base.suffix or '.png'}")


def _cmd_all(args) -> int:
    from shiphandling.analysis.maneuvering.table import MANEUVERS, maneuver_rows, run_all
    from shiphandling.experiments.progress import Progress
    from shiphandling.shipdata.ships import all_presets, load_ship

    if args.plot and not args.ship:
        raise ValueError("maneuver all --plot draws one figure per maneuver of one ship: "
                         "give --ship NAME (or draw a single maneuver with maneuver KIND)")
    ships = all_presets() if not args.ship else [load_ship(args.ship)]
    bar = Progress(len(ships) * len(MANEUVERS), "ship-maneuvers", quiet=args.quiet)
    try:
        results = run_all(ships, bar.advance)
    finally:
        bar.close()
    rows = maneuver_rows(ships, results)
    if args.histories:
        from shiphandling.analysis.report.jsonsafe import json_safe

        for row, res in zip(rows, results):
            for name in MANEUVERS:
                row[name] = json_safe(_with_histories(row.get(name, res[name].summary()),
                                                      res[name]))
    if args.json:
        _print_json(rows)
    else:
        _print_table(rows)
    if args.csv:
        paths = [_write_histories(Path(args.csv), s.name, name, res[name])
                 for s, res in zip(ships, results) for name in MANEUVERS]
        print(f"histories: {len(paths)} CSV files in {args.csv}")
    if args.plot:
        from shiphandling.analysis.maneuvering.figures import plot_maneuver

        for name in MANEUVERS:
            path = _plot_path(Path(args.plot), name)
            print(f"plot: {plot_maneuver(results[0][name], path, ships[0])}")
    return 0


def cmd_maneuver(args) -> int:
    from shiphandling.analysis.report.jsonsafe import json_safe
    from shiphandling.shipdata.ships import load_ship

    if args.kind == "all":
        return _cmd_all(args)
    if not args.ship:
        raise ValueError(f"maneuver {args.kind} needs --ship NAME (a preset or a ship TOML)")
    ship = load_ship(args.ship)
    result = _run(args.kind, ship, args)
    rows = _imo_rows(ship, result)
    if args.json:
        from shiphandling.analysis.maneuvering.imo import verdict

        out = result.summary()
        if rows:
            out.update(imo=rows, imo_verdict=verdict(ship, rows))
        _print_json(json_safe(_with_histories(out, result) if args.histories else out))
    else:
        print(_line(result))
        for line in _imo_lines(ship, rows):
            print(line)
    if args.csv:
        print(f"histories: {_write_histories(Path(args.csv), ship.name, args.kind, result)}")
    if args.plot:
        from shiphandling.analysis.maneuvering.figures import plot_maneuver

        print(f"plot: {plot_maneuver(result, args.plot, ship)}")
    return 0


def register(sub) -> None:
    """Add this module's subcommand to the top-level parser."""
    m = sub.add_parser("maneuver", help="standard maneuvers and the IMO criteria",
                       description="Standard maneuvers on the trial core (ship (AII.1) and "
                       "steering gear (AII.2), calm water): zig-zag, turning circle, direct "
                       "(Dieudonne) and reverse (Bech) spiral, pull-out, each with its IMO "
                       "verdict (MSC.137(76), ships of 100 m and over); `all` runs them on "
                       "every preset (or --ship) and tabulates the criteria.")
    m.add_argument("kind", choices=KINDS)
    m.add_argument("--ship", help="ship preset or TOML (all: every preset when omitted)")
    m.add_argument("--angle", type=number(above=0, maximum=90, unit="deg"), default=None,
                   help="rudder angle, deg (zigzag 10, turning 35, spiral range 20, pullout 20)")
    m.add_argument("--execute", type=number(above=0, maximum=90, unit="deg"), default=None,
                   help="zigzag: execute heading change, deg (default: the rudder angle)")
    m.add_argument("--step", type=number(above=0, maximum=10, unit="deg"), default=1.0,
                   help="spiral: rudder step, deg (default 1)")
    m.add_argument("--plot", metavar="FILE", help="figure of the maneuver (.png, .svg or .pdf); "
                   "with all and --ship, one figure per maneuver (FILE-zigzag_10.png, ...)")
    m.add_argument("--csv", metavar="DIR", help="write the time histories (heading, rudder, "
                   "yaw rate, track; spiral points) as CSV files in DIR")
    m.add_argument("--histories", action="store_true",
                   help="with --json: include the time histories")
    m.add_argument("--json", action="store_true", help="print JSON")
    m.add_argument("--quiet", action="store_true", help="all: no progress bar")
    m.set_defaults(func=cmd_maneuver)
