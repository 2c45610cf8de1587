"""`autopilot powerloss | map | oscillation | pid`: autopilot analysis (ch. 3-5)."""

from __future__ import annotations

from .common import _floats, _print_json


def _autopilot_setup(args):
    from analysis.autopilot import frequency_grid, load_weights, weights_for_ship
    from sim.disturbance import yaw_disturbance_spectrum
    from sim.presets import load_ship
    from sim.sea import load_sea

    ship, sea = load_ship(args.ship), load_sea(args.sea)
    weights = load_weights(args.hull, args.schedule) if args.hull else \
        weights_for_ship(ship, None, args.schedule)
    spectrum = yaw_disturbance_spectrum(ship, sea)
    grid = frequency_grid(spectrum, n=args.n_omega, include_wind=not args.no_wind)
    return ship, sea, weights, spectrum, grid


def cmd_autopilot_powerloss(args) -> int:
    import numpy as np

    from analysis.autopilot import frequency_grid, power_loss
    from analysis.stability import hurwitz_margin, margin_map

    ship, sea, weights, spectrum, grid = _autopilot_setup(args)
    kps = _floats(args.kp, "--kp")
    tds = _floats(args.td, "--td") if args.td else list(np.linspace(0, 80, 161))
    curves = {kp: power_loss(kp, np.asarray(tds), ship, grid, weights) for kp in kps}
    rows = []
    for kp, pl in curves.items():
        mm = margin_map(kp, np.asarray(tds), ship)
        margin = hurwitz_margin(kp, np.asarray(tds), ship)
        for i, td in enumerate(tds):
            stable = bool(pl.stable[i])
            rows.append({"Kp": kp, "TD_s": td, "stable": stable,
                         "J_percent": float(pl.J[i]) if stable else None,
                         "psi2_rad2": float(pl.psi2[i]) if stable else None,
                         "delta2_rad2": float(pl.delta2[i]) if stable else None,
                         "r2_nd": float(pl.r2[i]) if stable else None,
                         "phase_margin_deg": None if np.isnan(mm.phase_margin_deg[i]) else float(mm.phase_margin_deg[i]),
                         "crossover_rad_s": None if np.isnan(mm.crossover_rad_s[i]) else float(mm.crossover_rad_s[i]),
                         "hurwitz_margin": float(margin[i])})
    if args.plot:
        from analysis.autopilot_plots import plot_power_loss_curves

        no_wind = None
        if not args.no_wind:
            g2 = frequency_grid(spectrum, n=args.n_omega, include_wind=False)
            no_wind = {kp: power_loss(kp, np.asarray(tds), ship, g2, weights) for kp in kps}
        plot_power_loss_curves(curves, args.plot, f"{ship.name} in '{sea.name}' "
                               f"(l = {weights.l1:g}, {weights.l2:g}, {weights.l3:g})", no_wind)
    if args.json:
        _print_json({"ship": ship.name, "sea": sea.name, "weights": weights.__dict__,
                     "wind": not args.no_wind, "points": rows})
        return 0
    for r in rows:
        if r["stable"]:
            print(f"Kp {r['Kp']:5.2f} TD {r['TD_s']:6.1f} s: J {r['J_percent']:8.3f} %  "
                  f"(phase margin {r['phase_margin_deg'] if r['phase_margin_deg'] is None else round(r['phase_margin_deg'], 1)} deg)")
        else:
            print(f"Kp {r['Kp']:5.2f} TD {r['TD_s']:6.1f} s: UNSTABLE (Hurwitz margin "
                  f"{r['hurwitz_margin']:.3g}; TD must exceed the boundary)")
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def cmd_autopilot_map(args) -> int:
    import numpy as np

    from analysis.autopilot import power_loss
    from analysis.autopilot_plots import plot_power_loss_map
    from analysis.stability import margin_map

    ship, sea, weights, spectrum, grid = _autopilot_setup(args)
    Kp, TD = np.meshgrid(np.linspace(0.05, args.kp_max, args.n), np.linspace(0, args.td_max, args.n),
                         indexing="ij")
    pl = power_loss(Kp, TD, ship, grid, weights)
    mm = margin_map(Kp, TD, ship)
    i = np.unravel_index(np.argmin(pl.J), pl.J.shape)
    extra = None
    if args.weather_adjust:
        from analysis.weather_adjust import oscillation_grid, oscillation_loss

        a = np.radians(args.width)
        kind = args.weather_adjust
        if kind == "backlash":
            raise ValueError("the 1% oscillation-loss line is computed for deadband or dualgain")
        osc = oscillation_grid(kind, Kp, TD, ship, a)
        J0 = oscillation_loss(osc["x0"], osc["omega0"], osc["N0"], Kp, TD, a, ship, weights)
        # smallest TD (per Kp) above which the oscillation costs less than 1 %
        line = []
        for row in range(Kp.shape[0]):
            above = np.flatnonzero((J0[row] < 1.0) & pl.stable[row])
            line.append(TD[row, above[0]] if above.size else np.nan)
        extra = ((Kp[:, 0], np.array(line)), f"{kind} a={args.width:g} deg: oscillation loss 1 %")
    path = plot_power_loss_map(pl, mm, ship, args.out, f"{ship.name} in '{sea.name}'", extra)
    print(f"map: {path}; minimum J {pl.J[i]:.3f} % at Kp {Kp[i]:.2f}, TD {TD[i]:.1f} s "
          f"(phase margin {mm.phase_margin_deg[i]:.1f} deg)")
    return 0


def cmd_autopilot_oscillation(args) -> int:
    import math

    from analysis.autopilot import frequency_grid, mean_squares
    from analysis.weather_adjust import kochenburger, oscillation_loss, reduced_loss

    ship, sea, weights, spectrum, grid = _autopilot_setup(args)
    if not (math.isfinite(args.width) and args.width > 0):
        raise ValueError(f"--width must be > 0 deg, got {args.width!r}")
    a = math.radians(args.width)
    rows = []
    waves = frequency_grid(spectrum, n=args.n_omega, include_wind=False)
    w_wave = float((waves.omega * waves.total).sum() / max(waves.total.sum(), 1e-300))
    for kp in _floats(args.kp, "--kp"):
        for td in _floats(args.td, "--td"):
            osc = kochenburger(args.nonlinearity, kp, td, ship, a, args.low_gain)
            J0 = float(oscillation_loss(osc.x0, osc.omega0, osc.N0, kp, td, a, ship, weights)) \
                if osc.exists else 0.0
            psi2, d2, r2 = (float(v) for v in mean_squares(kp, td, ship, grid))
            d2w = float(mean_squares(kp, td, ship, waves)[1])
            JL = weights.l1 * psi2 + weights.l2 * d2 + weights.l3 * r2
            JN = float(reduced_loss(args.nonlinearity, a, psi2, d2, r2, d2w, w_wave, ship,
                                    weights, args.low_gain))
            rows.append({**osc.to_dict(), "J_linear_percent": JL, "J_0_percent": J0,
                         "J_N_percent": JN, "J_NL_percent": J0 + JN})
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
    from analysis.pid import phase_lead

    rows = [phase_lead(k).to_dict() for k in _floats(args.kcr, "--kcr")]
    if args.json:
        _print_json(rows)
        return 0
    print("K_CR  phi_max (deg)  phi_min (deg)")
    for r in rows:
        print(f"{r['K_CR']:4g}  {r['phi_max_deg']:13.1f}  {r['phi_min_deg']:13.1f}")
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
        q.add_argument("--n-omega", type=int, default=2000, help="frequency bins (default 2000)")
        if name == "powerloss":
            q.add_argument("--kp", default="0.5,1,2,3", help="Kp values, comma-separated")
            q.add_argument("--td", help="TD values (s), comma-separated (default 0-80 s)")
            q.add_argument("--plot", metavar="FILE", help="write a PNG")
            q.add_argument("--json", action="store_true", help="print JSON")
            q.set_defaults(func=cmd_autopilot_powerloss)
        else:
            q.add_argument("--kp-max", type=float, default=4.0, help="largest Kp (default 4)")
            q.add_argument("--td-max", type=float, default=80.0, help="largest TD, s (default 80)")
            q.add_argument("--n", type=int, default=100, help="grid points per axis (default 100)")
            q.add_argument("--out", default="autopilot_map.png", help="PNG path")
            q.add_argument("--weather-adjust", choices=["deadband", "dualgain"],
                           help="also draw its 1%% oscillation-loss line (Fig. 5.32)")
            q.add_argument("--width", type=float, default=1.0, help="weather-adjust width, deg")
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
    q.add_argument("--n-omega", type=int, default=2000, help="frequency bins")
    q.add_argument("--nonlinearity", choices=["deadband", "backlash", "dualgain"], required=True)
    q.add_argument("--width", type=float, default=1.0, help="width a (half-width), deg")
    q.add_argument("--low-gain", type=float, default=0.1, help="dual-gain low gain n")
    q.add_argument("--kp", default="1", help="Kp values, comma-separated")
    q.add_argument("--td", default="10,20,50", help="TD values (s), comma-separated")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_autopilot_oscillation)
    q = apsub.add_parser("pid", help="phase lead of the Bech PID (Table 4.3)",
                         description="Maximum and minimum phase lead of the Bech PID's derivative "
                         "part over K_CR, (4.22)-(4.24), Table 4.3.")
    q.add_argument("--kcr", default="1,2,3,4,5,6,7,8", help="K_CR values, comma-separated")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_autopilot_pid)
