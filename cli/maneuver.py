"""`maneuver`: standard maneuvers (zig-zag, turning circle, direct and reverse spiral,
pull-out) on a ship, and the IMO table for every preset."""

from __future__ import annotations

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


def _line(result) -> str:
    s = result.summary()
    return "  ".join(f"{k} {v:.4g}" if isinstance(v, float) else f"{k} {v}"
                     for k, v in s.items())


def _print_table(rows) -> None:
    print(f"{'ship':8s} {'L/V s':>6s} {'2dc analytic':>12s} {'2dc spiral':>10s} "
          f"{'OS1 10/10':>9s} {'OS2 10/10':>9s} {'OS1 20/20':>9s} {'advance L':>9s} "
          f"{'tact. D L':>9s} {'init. L':>7s}  IMO")
    for r in rows:
        imo = {c["criterion"]: c for c in r["imo"]}

        def v(name, key="value"):
            x = imo[name][key]
            return float("nan") if x is None else x
        failed = [c["criterion"] for c in r["imo"] if c["passed"] is False]
        print(f"{r['ship']:8s} {r['L_over_V']:6.1f} {r['loop_width_analytic_deg']:12.2f} "
              f"{r['loop_width_reverse_spiral_deg']:10.2f} {v('10/10 first overshoot'):9.1f} "
              f"{v('10/10 second overshoot'):9.1f} {v('20/20 first overshoot'):9.1f} "
              f"{v('advance'):9.2f} {v('tactical diameter'):9.2f} {v('initial turning'):7.2f}  "
              + ("pass" if not failed else "fail: " + ", ".join(failed)))


def cmd_maneuver(args) -> int:
    from shiphandling.analysis.report.jsonsafe import json_safe
    from shiphandling.shipdata.ships import all_presets, load_ship

    if args.kind == "all":
        from shiphandling.analysis.maneuvering.table import maneuver_rows

        rows = maneuver_rows(all_presets() if not args.ship else [load_ship(args.ship)])
        if args.json:
            _print_json(rows)
        else:
            _print_table(rows)
        return 0
    if not args.ship:
        raise ValueError(f"maneuver {args.kind} needs --ship NAME (a preset or a ship TOML)")
    ship = load_ship(args.ship)
    result = _run(args.kind, ship, args)
    if args.json:
        _print_json(json_safe(result.summary()))
    else:
        print(_line(result))
    if args.plot:
        from shiphandling.analysis.maneuvering.figures import plot_maneuver

        print(f"plot: {plot_maneuver(result, args.plot)}")
    return 0


def register(sub) -> None:
    """Add this module's subcommand to the top-level parser."""
    m = sub.add_parser("maneuver", help="standard maneuvers and the IMO criteria",
                       description="Standard maneuvers on the trial core (ship (AII.1) and "
                       "steering gear (AII.2), calm water): zig-zag, turning circle, direct "
                       "(Dieudonne) and reverse (Bech) spiral, pull-out; `all` runs them on "
                       "every preset (or --ship) and applies the IMO criteria (MSC.137(76)).")
    m.add_argument("kind", choices=KINDS)
    m.add_argument("--ship", help="ship preset or TOML (all: every preset when omitted)")
    m.add_argument("--angle", type=number(above=0, maximum=90, unit="deg"), default=None,
                   help="rudder angle, deg (zigzag 10, turning 35, spiral range 20, pullout 20)")
    m.add_argument("--execute", type=number(above=0, maximum=90, unit="deg"), default=None,
                   help="zigzag: execute heading change, deg (default: the rudder angle)")
    m.add_argument("--step", type=number(above=0, maximum=10, unit="deg"), default=1.0,
                   help="spiral: rudder step, deg (default 1)")
    m.add_argument("--plot", metavar="FILE", help="figure of the maneuver (.png, .svg or .pdf)")
    m.add_argument("--json", action="store_true", help="print JSON")
    m.set_defaults(func=cmd_maneuver)
