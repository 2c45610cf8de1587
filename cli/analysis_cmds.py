"""`analyze` and `chart limits`: the helmsman analysis and the difficulty chart."""

from __future__ import annotations

import sys

from .common import _print_json


def fmt(v, f=".3f") -> str:
    return "-" if v is None else format(v, f)


def _print_dp_line(d: dict) -> None:
    print(f"{d['key']}: DP {d['vessel']}, {d['allocator']}, weather {d['weather']} | rms position "
          f"{fmt(d['rms_position_m'], '.2f')} m, heading {fmt(d['rms_heading_deg'], '.2f')} deg | "
          f"J {fmt(d['energy_J'], '.1f')}, slew limit {fmt(d['slew_limit_s'], '.1f')} s, "
          f"{d['azimuth_reversals']} azimuth reversals, rms force error "
          f"{fmt(d['rms_force_error_N'], '.0f')} N")
    for n in d["notes"]:
        print(f"    note: {n}")


def _print_allocator_table(dp_analyses) -> None:
    from analysis.dp_analysis import allocator_table

    table = allocator_table(dp_analyses)
    if table.empty:
        return
    cols = {"allocator": "allocator", "weather": "weather", "trials": "trials",
            "rms_position_m_mean": "pos m", "rms_heading_deg_mean": "hdg deg",
            "energy_J_mean": "J", "slew_limit_s_mean": "slew s",
            "azimuth_reversals_mean": "reversals", "rms_force_error_N_mean": "force err N"}
    shown = table[list(cols)].rename(columns=cols)
    shown["force err N"] = shown["force err N"].round(0)      # N: sub-newton is numerical noise
    print("allocators compared (main trials, means):")
    print(shown.to_string(index=False, float_format="%.3g"))


def cmd_analyze(args) -> int:
    from experiments.analyze import analyze_paths

    res = analyze_paths(args.logdir, report_dir=args.report)
    for f in res.failures:
        print(f"error: {f}", file=sys.stderr)
    if args.json:
        _print_json([a.to_dict() for a in res.analyses])
    else:
        for a in res.analyses:
            d = a.to_dict(arrays=False)
            if a.kind == "dp":
                _print_dp_line(d)
                continue
            print(f"{d['key']}: {d['ship']} theta_c {fmt(d['theta_c_deg'], '.1f')} deg | "
                  f"crossover {fmt(d['crossover_rad_s'])} rad/s, phase margin "
                  f"{fmt(d['phase_margin_deg'], '.1f')} deg, helmsman lead "
                  f"{fmt(d['helmsman_lead_deg'], '.1f')} deg | rms heading "
                  f"{fmt(d['rms_heading_deg'], '.2f')} deg, rudder {fmt(d['rms_rudder_deg'], '.2f')} deg"
                  f" | coherence {fmt(d['coherence_mean'], '.2f')}")
            for n in d["notes"]:
                print(f"    note: {n}")
        _print_allocator_table([a for a in res.analyses if a.kind == "dp"])
        if res.report:
            print(f"report: {res.report}")
    if res.failures and not res.analyses:
        return 2
    return 0


def cmd_chart(args) -> int:
    from analysis.chart import difficulty_grid, plot_chart
    from sim.presets import all_presets, load_ship

    grid = difficulty_grid(args.T2, args.T3, args.TE)
    ships = [s for s in all_presets() if s.name[0] in "AD"]
    extra = [load_ship(s) for s in args.ship]
    path = plot_chart(grid, args.out, ships + extra, highlight={s.name for s in extra})
    print(f"chart: {path}")
    return 0


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    a = sub.add_parser("analyze", help="describing function, loop measures, scores, reports",
                       description="Analyse trial logs (trial folders, or study folders holding "
                       "them): the helmsman's describing function (2.6), crossover, phase "
                       "margin, helmsman lead, theta_c and course-keeping scores. Scores go "
                       "into the study catalogue; --report writes HTML pages with figures.")
    a.add_argument("logdir", nargs="+", help="trial or study folders")
    a.add_argument("--report", metavar="DIR", help="write HTML reports here")
    a.add_argument("--json", action="store_true", help="print JSON (one object per trial)")
    a.set_defaults(func=cmd_analyze)

    c = sub.add_parser("chart", help="the difficulty chart of Fig. 2.19",
                       description="Contours of the required phase lead -theta_c = 20, 30, 40 "
                       "deg over L/V and loop width (Fig. 2.19), with the A- and D-series ships.")
    csub = c.add_subparsers(dest="chart_command", metavar="SUBCOMMAND", required=True)
    cl = csub.add_parser("limits", help="write the chart PNG",
                         description="Write the difficulty chart (Fig. 2.19) as a PNG.")
    cl.add_argument("--out", default="limits.png", help="PNG path (default limits.png)")
    cl.add_argument("--T2", type=float, default=0.35, help="T2' (default 0.35)")
    cl.add_argument("--T3", type=float, default=0.60, help="T3' (default 0.60)")
    cl.add_argument("--TE", type=float, default=2.5, help="steering-gear TE, s (default 2.5)")
    cl.add_argument("--ship", action="append", default=[], help="also mark this ship (repeatable)")
    cl.set_defaults(func=cmd_chart)
