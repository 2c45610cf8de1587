"""`autopilot powerloss | map | oscillation | sensitivity | pid`: autopilot analysis (ch. 3-5)."""

from __future__ import annotations

import math

from shiphandling.sim.weather_adjust import WEATHER_ADJUST_KINDS

from .common import _floats, _print_json, number


def _condition(args):
    from shiphandling.analysis.autopilot.studies import AutopilotCondition
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.shipdata.ships import load_ship

    return AutopilotCondition.build(load_ship(args.ship), load_sea(args.sea), args.hull,
                                    args.schedule, args.n_omega, wind=not args.no_wind)


def cmd_autopilot_powerloss(args) -> int:
    import numpy as np

    from shiphandling.analysis.autopilot.studies import no_wind_curves, power_loss_rows

    cond = _condition(args)
    kps = _floats(args.kp, "--kp", maximum=100)
    tds = _floats(args.td, "--td", maximum=1000) if args.td else list(np.linspace(0, 80, 161))
    rows, curves = power_loss_rows(cond, kps, tds)
    if args.plot:
        from shiphandling.analysis.autopilot.plots import plot_power_loss_curves

        w = cond.weights
        plot_power_loss_curves(curves, args.plot, f"{cond.title} (l = {w.l1:g}, {w.l2:g}, "
                               f"{w.l3:g})", None if args.no_wind else no_wind_curves(cond, kps, tds))
    if args.json:
        _print_json({"ship": cond.ship.name, "sea": cond.sea.name,
                     "weights": cond.weights.__dict__, "wind": not args.no_wind, "points": rows})
        return 0
    for r in rows:
        if r["stable"]:
            pm = r["phase_margin_deg"]
            print(f"Kp {r['Kp']:5.2f} TD {r['TD_s']:6.1f} s: J {r['J_percent']:8.3f} %  "
                  f"(phase margin {pm if pm is None else round(pm, 1)} deg)")
        else:
            print(f"Kp {r['Kp']:5.2f} TD {r['TD_s']:6.1f} s: UNSTABLE (Hurwitz margin "
                  f"{r['hurwitz_margin']:.3g}; TD must exceed the boundary)")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def cmd_autopilot_map(args) -> int:
    from shiphandling.analysis.autopilot.plots import plot_power_loss_map
    from shiphandling.analysis.autopilot.studies import power_loss_map

    cond = _condition(args)
    m = power_loss_map(cond, args.kp_max, args.td_max, args.n, args.weather_adjust, args.width)
    extra = (m.line, m.line_label) if m.line is not None else None
    path = plot_power_loss_map(m.power_loss, m.margins, cond.ship, args.out, cond.title, extra)
    lo = m.minimum
    if args.json:
        _print_json({"map": str(path), "ship": cond.ship.name, "sea": cond.sea.name,
                     "minimum": lo, "kp_max": args.kp_max, "td_max_s": args.td_max, "n": args.n})
        return 0
    print(f"map: {path}; minimum J {lo['J_percent']:.3f} % at Kp {lo['Kp']:.2f}, TD "
          f"{lo['TD_s']:.1f} s (phase margin {lo['phase_margin_deg']:.1f} deg)")
    return 0


def cmd_autopilot_oscillation(args) -> int:
    import math

    from shiphandling.analysis.autopilot.studies import oscillation_rows

    if not (math.isfinite(args.width) and args.width > 0):
        raise ValueError(f"--width must be > 0 deg, got {args.width!r}")
    cond = _condition(args)
    rows = oscillation_rows(cond, args.nonlinearity, args.width, args.low_gain,
                            _floats(args.kp, "--kp", maximum=100),
                            _floats(args.td, "--td", maximum=1000))
    if args.json:
        _print_json(rows)
        return 0
    for r in rows:
        osc = (f"oscillates: X0/a {r['x0']:.2f}, omega0 {r['omega0']:.4f} rad/s"
               if r["exists"] else "no self-excited oscillation")
        print(f"{args.nonlinearity} a={args.width:g} deg Kp {r['Kp']:g} TD {r['TD']:g} s: {osc}; "
              f"J_0 {r['J_0_percent']:.3f} %, J_N {r['J_N_percent']:.3f} %, J_NL {r['J_NL_percent']:.3f} %"
              f" (linear {r['J_linear_percent']:.3f} %)")
    return 0


def cmd_autopilot_pid(args) -> int:
    from shiphandling.analysis.autopilot.pid import phase_lead

    rows = [phase_lead(k).to_dict() for k in _floats(args.kcr, "--kcr")]
    if args.json:
        _print_json(rows)
        return 0
    print("K_CR  phi_max (deg)  phi_min (deg)")
    for r in rows:
        print(f"{r['K_CR']:4g}  {r['phi_max_deg']:13.1f}  {r['phi_min_deg']:13.1f}")
    return 0


def _f_values(text: str):
    out = []
    for v in (t.strip() for t in text.split(",") if t.strip()):
        if v == "table":
            out.append(None)
            continue
        try:
            f = float(v)
        except ValueError:
            raise ValueError(f"--f must be 'table' or numbers (deg), got {v!r}") from None
        if not (math.isfinite(f) and f >= 0):
            raise ValueError(f"--f values must be finite and >= 0 deg, got {v!r}")
        out.append(f)
    if not out:
        raise ValueError("--f needs at least one value")
    return out


def cmd_autopilot_sensitivity(args) -> int:
    from pathlib import Path

    from shiphandling.analysis.autopilot.sensitivity import (
        SEED_J_PERCENT,
        SEED_MARGIN_DEG,
        calibration_table,
        sensitivity_rows,
    )
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.shipdata.ships import load_ship

    ships = [load_ship(s.strip()) for s in args.ships.split(",") if s.strip()]
    seas = [load_sea(s.strip()) for s in args.sea.split(",") if s.strip()]
    C = _floats(args.C_psi, "--C-psi", maximum=10)
    f = _f_values(args.f)
    if len(ships) * len(seas) * len(C) * len(f) > 2000:
        raise ValueError("at most 2000 ship x sea x C_psi x f combinations per run")
    rows = sensitivity_rows(ships, seas, C, f, args.kp_max, args.td_max, args.n)
    table = calibration_table(rows)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    rows.to_csv(out / "sensitivity_rows.csv", index=False)
    table.to_csv(out / "sensitivity_table.csv", index=False)
    if args.json:
        _print_json({"rows": rows.to_dict("records"), "table": table.to_dict("records")})
        return 0
    print(f"seed's finding: optimum phase margin {SEED_MARGIN_DEG[0]:g}-{SEED_MARGIN_DEG[1]:g} deg "
          f"and minimum J {SEED_J_PERCENT[0]:g}-{SEED_J_PERCENT[1]:g} % (about 1 %)")
    print(f"{'sea':14s} {'C_psi':>5s} {'f (deg)':>9s}  margin ok  J ok  both   "
          f"margin at min (deg)  min J (%)")
    for r in table.itertuples():
        f_txt = r.f_deg if isinstance(r.f_deg, str) else f"{r.f_deg:g}"
        print(f"{r.sea:14s} {r.C_psi:5.2f} {f_txt:>9s}  {r.margin_holds:3d}/{r.ships:<3d}    "
              f"{r.J_holds:2d}/{r.ships:<2d} {r.holds:2d}/{r.ships:<2d}  "
              f"{r.phase_margin_min_deg:6.1f} - {r.phase_margin_max_deg:5.1f}      "
              f"{r.J_min_lo_percent:.3f} - {r.J_min_hi_percent:.3f}")
    print(f"tables: {out / 'sensitivity_rows.csv'}, {out / 'sensitivity_table.csv'}")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    ap = sub.add_parser("autopilot", help="autopilot power loss, stability maps, Bech PID",
                        description="Linear autopilot analysis (ch. 3-4): the evaluation "
                        "function J (3.57) by the frequency-response method, Hurwitz stability, "
                        "phase-margin maps, and the Bech PID's phase lead.")
    apsub = ap.add_subparsers(dest="autopilot_command", metavar="SUBCOMMAND", required=True)
    for name, helptext in (("powerloss", "J against TD for several Kp (Figs. 4.23-4.33)"),
                           ("map", "contour map of J over (Kp, TD) (Figs. 4.39, 4.43-4.53)")):
        q = apsub.add_parser(name, help=helptext, description=helptext)
        q.add_argument("--ship", default="E10-10", help="ship (default E10-10)")
        q.add_argument("--sea", default="standard", help="sea state (default standard)")
        q.add_argument("--hull", help="evaluation weights: A, B, C, E5, E10, E25, E50 "
                       "(default: the E-series hull of the ship)")
        q.add_argument("--schedule", action="store_true", help="l1 = 150 (on schedule) instead of 50")
        q.add_argument("--no-wind", action="store_true", help="switch the wind part off (Fig. 4.26)")
        q.add_argument("--n-omega", type=number(int, minimum=10, maximum=100_000), default=2000,
                       help="frequency bins (default 2000)")
        if name == "powerloss":
            q.add_argument("--kp", default="0.5,1,2,3", help="Kp values, comma-separated")
            q.add_argument("--td", help="TD values (s), comma-separated (default 0-80 s)")
            q.add_argument("--plot", metavar="FILE", help="write the figure (.png, .svg or .pdf)")
            q.add_argument("--json", action="store_true", help="print JSON")
            q.set_defaults(func=cmd_autopilot_powerloss)
        else:
            q.add_argument("--kp-max", type=number(above=0.05, maximum=100), default=4.0,
                           help="largest Kp (default 4)")
            q.add_argument("--td-max", type=number(above=0, maximum=1000, unit="s"), default=80.0,
                           help="largest TD, s (default 80)")
            q.add_argument("--n", type=number(int, minimum=2, maximum=1000), default=100,
                           help="grid points per axis (default 100)")
            q.add_argument("--out", default="autopilot_map.png",
                           help="figure path (.png, .svg or .pdf)")
            q.add_argument("--weather-adjust", choices=["deadband", "dualgain"],
                           help="also draw its 1%% oscillation-loss line (Fig. 5.32)")
            q.add_argument("--width", type=number(above=0, maximum=45, unit="deg"), default=1.0,
                           help="weather-adjust width, deg")
            q.add_argument("--json", action="store_true", help="print JSON")
            q.set_defaults(func=cmd_autopilot_map)
    q = apsub.add_parser("oscillation", help="self-excited oscillation and nonlinear power loss",
                         description="Kochenburger's self-excited oscillation (5.1)-(5.2) of a PD "
                         "autopilot with a weather adjust, its power loss J_0 (5.24), the "
                         "reduced steering J_N (5.26) and J_NL = J_0 + J_N (5.27).")
    q.add_argument("--ship", default="E10-10", help="ship (default E10-10)")
    q.add_argument("--sea", default="standard", help="sea state (default standard)")
    q.add_argument("--hull", help="evaluation weights (default: E-series hull of the ship)")
    q.add_argument("--schedule", action="store_true", help="l1 = 150")
    q.add_argument("--no-wind", action="store_true", help="switch the wind part off")
    q.add_argument("--n-omega", type=number(int, minimum=10, maximum=100_000), default=2000,
                   help="frequency bins")
    q.add_argument("--nonlinearity", choices=WEATHER_ADJUST_KINDS, required=True)
    q.add_argument("--width", type=number(above=0, maximum=45, unit="deg"), default=1.0,
                   help="width a (half-width), deg")
    q.add_argument("--low-gain", type=number(minimum=0, maximum=0.999), default=0.1,
                   help="dual-gain low gain n, 0 <= n < 1")
    q.add_argument("--kp", default="1", help="Kp values, comma-separated")
    q.add_argument("--td", default="10,20,50", help="TD values (s), comma-separated")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_autopilot_oscillation)
    q = apsub.add_parser(
        "sensitivity", help="where the optimum phase margin and minimum J hold (stand-ins)",
        description="The (Kp, TD) map minimum of each ship in each sea for every value of the "
        "stand-ins: the wave yaw RAO gain C_psi and the equivalent-rudder coefficient f "
        "('table' = Table 4.2 / the ship's own). Reports where the seed's 'minimum J at a "
        "phase margin of 10-30 deg, about 1 %' holds.")
    q.add_argument("--ships", default="E5-10,E10-10,E25-10,E50-10", help="ships (E-series)")
    q.add_argument("--sea", default="standard,standard-120", help="sea states")
    q.add_argument("--C-psi", dest="C_psi", default="0,0.05,0.1,0.2,0.3",
                   help="wave yaw RAO gains (default 0,0.05,0.1,0.2,0.3; 0.3 is the default)")
    q.add_argument("--f", default="table,0.5,1,2",
                   help="equivalent-rudder coefficients, deg, or 'table' (default table,0.5,1,2)")
    q.add_argument("--kp-max", type=number(above=0.05, maximum=100), default=4.0)
    q.add_argument("--td-max", type=number(above=0, maximum=1000, unit="s"), default=80.0)
    q.add_argument("--n", type=number(int, minimum=5, maximum=400), default=50,
                   help="map grid points per axis (default 50)")
    q.add_argument("--out", default="runs/sensitivity", metavar="DIR",
                   help="folder for the CSVs (default runs/sensitivity)")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_autopilot_sensitivity)
    q = apsub.add_parser("pid", help="phase lead of the Bech PID (Table 4.3)",
                         description="Maximum and minimum phase lead of the Bech PID's derivative "
                         "part over K_CR, (4.22)-(4.24), Table 4.3.")
    q.add_argument("--kcr", default="1,2,3,4,5,6,7,8", help="K_CR values, comma-separated")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_autopilot_pid)
