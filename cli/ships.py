"""`ships` and `disturbance`: ship presets and the yaw-rate disturbance."""

from __future__ import annotations

from shiphandling.specs.identity import MAX_DT, MAX_DURATION_S, MAX_STEPS, MIN_DT

from .common import _print_json, number


def cmd_ships(args) -> int:
    from shiphandling.analysis.ship_response import ship_summary
    from shiphandling.shipdata.ships import all_presets, load_ship

    ships = [load_ship(s) for s in args.ship] if args.ship else all_presets()
    rows = [ship_summary(s, band=args.band) for s in ships]
    if args.json:
        _print_json(rows)
        return 0
    print(f"{'name':8s} {'K 1/s':>8s} {'T1 s':>8s} {'T2 s':>6s} {'T3 s':>6s} {'TE s':>5s}"
          f" {'rate d/s':>8s} {'L m':>6s} {'V m/s':>6s} {'L/V s':>6s} {'2dc deg':>8s}"
          f" {'theta_c deg':>11s} {'at rad/s':>8s}")
    for r in rows:
        print(f"{r['name']:8s} {r['K']:8.4f} {r['T1']:8.2f} {r['T2']:6.2f} {r['T3']:6.2f}"
              f" {r['TE']:5.2f} {r['rate_max_degps']:8.2f} {r['L']:6.1f} {r['V']:6.2f}"
              f" {r['L_over_V']:6.1f} {r['loop_width_deg']:8.2f}"
              f" {r['theta_c_deg']:11.2f} {r['omega_theta_c']:8.4f}")
    print(f"theta_c: max phase of ship + steering gear over omega <= {args.band} rad/s "
          "plus 180 deg; negative = lead the helmsman must add. TE and rate: with the "
          "ship's running pump units; V: L / (L/V), the speed of the dynamics and "
          "maneuvers (--json adds V_disturbance, the rudder limit and the pump count)")
    return 0


def cmd_disturbance(args) -> int:
    from shiphandling.analysis.disturbance_summary import plot_disturbance, summarize_disturbance
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.shipdata.ships import load_ship

    ship, sea = load_ship(args.ship), load_sea(args.sea)
    if not args.duration > 0:
        raise ValueError(f"--duration must be > 0 s, got {args.duration!r}")
    from shiphandling.sim.core import DEFAULT_DT

    dt = DEFAULT_DT if args.dt is None else args.dt
    if args.duration / dt > MAX_STEPS:
        raise ValueError(f"--duration / --dt = {args.duration / dt:.0f} samples; at most "
                         f"{MAX_STEPS} are allowed")
    summary = summarize_disturbance(ship, sea, args.duration, dt, args.seed)
    d = summary.to_dict()
    if args.plot:
        d["plot"] = str(plot_disturbance(summary, args.plot))
    if args.json:
        _print_json(d)
        return 0
    print(f"{ship.name} in sea state '{sea.name}' ({sea.description})")
    print(f"  yaw-rate disturbance rms  {d['rms_degps']:.4f} deg/s over {args.duration:g} s "
          f"(target {d['target_rms_degps']:.4f}: wind {d['target_rms_wind_degps']:.4f}, "
          f"waves {d['target_rms_wave_degps']:.4f})")
    fmt = lambda v: "-" if v is None else f"{v:.3f}"  # noqa: E731
    print(f"  spectrum peaks            wind {fmt(d['peak_wind_radps'])} rad/s, "
          f"waves {fmt(d['peak_wave_radps'])} rad/s")
    lo, hi = d["band95_radps"]
    print(f"  95% of power              {fmt(lo)} - {fmt(hi)} rad/s")
    print(f"  apparent wind             {d['apparent_wind_mps']:.2f} m/s from "
          f"{d['apparent_wind_dir_deg']:.1f} deg; f(gamma_A) {d['equivalent_rudder_f_deg']:.3f} deg")
    if args.plot:
        print(f"  plot                      {d['plot']}")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    s = sub.add_parser("ships", help="list ship presets with loop width and theta_c",
                       description="List ship presets (or the given ships) with their "
                       "dimensional indices, spiral loop width and phase compensation angle.")
    s.add_argument("ship", nargs="*", help="preset names or TOML files (default: all presets)")
    s.add_argument("--band", type=number(above=0, maximum=10, unit="rad/s"), default=0.4,
                   help="upper end of the helmsman's band for theta_c, rad/s (default 0.4)")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.set_defaults(func=cmd_ships)

    d = sub.add_parser("disturbance", help="yaw-rate disturbance of a ship in a sea state",
                       description="Target yaw-rate disturbance spectrum (4.19) of a ship in a "
                       "sea state and a seeded time series from it: rms, peak frequencies and "
                       "(with --plot) a PNG of the target against the Welch estimate.")
    d.add_argument("--sea", required=True, help="sea-state name or TOML file")
    d.add_argument("--ship", required=True, help="ship preset name or TOML file")
    d.add_argument("--duration", type=number(above=0, maximum=MAX_DURATION_S, unit="s"),
                   default=1200.0, help="series length, s (default 1200)")
    d.add_argument("--dt", type=number(minimum=MIN_DT, maximum=MAX_DT, unit="s"), default=None,
                   help="sample interval, s (default: the core's time step, 0.05)")
    d.add_argument("--seed", type=number(int, minimum=0), default=0, help="random seed (default 0)")
    d.add_argument("--plot", metavar="FILE", help="figure of the spectra (.png, .svg or .pdf)")
    d.add_argument("--json", action="store_true", help="print JSON")
    d.set_defaults(func=cmd_disturbance)
