"""`allocation solve | compare | regions`: azimuth-thruster allocation."""

from __future__ import annotations

from shiphandling.sim.dp.allocation import ALLOCATORS

from .common import _print_json, number


def _layout(args):
    import math

    from shiphandling.shipdata.dp import load_layout
    from shiphandling.sim.dp.thrusters import LayoutError

    layout = load_layout(args.layout)
    if getattr(args, "theta_max", None) is not None:
        try:
            layout = layout.with_theta_max(math.radians(args.theta_max))
        except LayoutError as exc:
            raise ValueError(f"--theta-max: {exc}") from None
    return layout


def _taus(args):
    import numpy as np

    if args.tau_file:
        import pandas as pd

        try:
            df = pd.read_csv(args.tau_file)
        except FileNotFoundError:
            raise ValueError(f"--tau-file {args.tau_file!r} does not exist") from None
        except (pd.errors.EmptyDataError, pd.errors.ParserError, UnicodeDecodeError) as exc:
            raise ValueError(f"--tau-file {args.tau_file!r} is not a CSV table ({exc})") from None
        if list(df.columns[:3]) != ["X", "Y", "N"]:
            raise ValueError(f"--tau-file needs the header X,Y,N, got {list(df.columns)}")
        if df.empty:
            raise ValueError(f"--tau-file {args.tau_file!r} has a header but no rows")
        taus = df[["X", "Y", "N"]].apply(pd.to_numeric, errors="coerce").to_numpy(float)
        if not np.isfinite(taus).all():
            row = int(np.flatnonzero(~np.isfinite(taus).all(axis=1))[0]) + 2
            raise ValueError(f"--tau-file {args.tau_file!r}: line {row}: X, Y, N must be finite "
                             "numbers")
        return taus
    if not args.tau:
        raise ValueError("give --tau X,Y,N (repeatable) or --tau-file CSV")
    out = []
    for t in args.tau:
        try:
            v = [float(x) for x in t.split(",")]
        except ValueError:
            raise ValueError(f"--tau must be X,Y,N numbers, got {t!r}") from None
        if len(v) != 3:
            raise ValueError(f"--tau must have three values X,Y,N, got {t!r}")
        out.append(v)
    return np.array(out)


def cmd_allocation_solve(args) -> int:
    from shiphandling.sim.dp.allocation import make_allocator

    layout = _layout(args)
    alloc = make_allocator(args.method, layout)
    rows = [alloc.allocate(t).to_dict() for t in _taus(args)]
    if args.json:
        _print_json(rows)
        return 0
    for r in rows:
        th = ", ".join(f"{a:.3f}@{d:.1f}deg" for a, d in zip(r["thrust"], r["angle_deg"]))
        print(f"tau {r['tau']}: {th}{'' if r['feasible'] else '  (INFEASIBLE: least violation)'}")
    return 0


def cmd_allocation_compare(args) -> int:
    from shiphandling.analysis.allocation.study import compare_allocators
    from shiphandling.shipdata.dp import load_layout

    rows = compare_allocators(load_layout(args.layout), args.slew_rate)
    if args.plot:
        from pathlib import Path

        from shiphandling.analysis.allocation.plots import plot_commands

        for r in rows:
            plot_commands(r["run"], Path(args.plot) / f"{r['method'].replace(' ', '_')}.png",
                          r["method"])
    runs = [r.pop("run") for r in rows]
    if args.json:
        _print_json(rows)
        return 0
    t = runs[0].t
    print(f"command series: {len(t)} samples over {t[-1]:.0f} s (X, N in antiphase, Y varying)")
    for r in rows:
        print(f"{r['method']:18s} J {r['J']:7.1f}  slew demand {r['max_slew_demand_degps']:6.0f} deg/s"
              f"  max |theta| {max(r['max_abs_theta_deg']):5.1f} deg  follower at "
              f"{args.slew_rate:g} deg/s: rms force error {r['follower_rms_force_error']:.3f}")
    return 0


def cmd_allocation_regions(args) -> int:
    from shiphandling.analysis.allocation.study import count_regions_by_sampling
    from shiphandling.sim.dp.allocation import ExplicitAllocator

    layout = _layout(args)
    alloc = ExplicitAllocator.build(layout)
    sampled = count_regions_by_sampling(layout, args.samples)
    if args.save:
        from shiphandling.shipdata.dp import save_regions

        save_regions(alloc, args.save)
    if args.plot:
        from shiphandling.analysis.allocation.plots import plot_regions

        plot_regions(alloc, args.plot, f"{layout.name}, theta_max {args.theta_max:g} deg")
    agree = sampled == set(alloc.active)
    d = {"theta_max_deg": args.theta_max, "regions_enumerated": alloc.n_regions,
         "regions_sampled": len(sampled), "agree": agree}
    if args.json:
        _print_json(d)
    else:
        print(f"theta_max {args.theta_max:g} deg: {alloc.n_regions} regions by enumeration, "
              f"{len(sampled)} by sampling the QP on the cube faces ({'agree' if agree else 'DISAGREE'})")
    return 0 if agree else 1


def register(sub) -> None:
    """Add this module's subcommands to the top-level parser."""
    al = sub.add_parser("allocation", help="azimuth-thruster allocation (Ioki & Kajiwara)",
                        description="Thrust allocation under azimuth-sector constraints: "
                        "conventional, online QP and the explicit piecewise-linear method.")
    alsub = al.add_subparsers(dest="allocation_command", metavar="SUBCOMMAND", required=True)
    q = alsub.add_parser("solve", help="allocate given force commands",
                         description="Allocate (X, Y, N) commands; JSON per tau: tau, thrust, "
                         "angle_deg, T_ex, feasible.")
    q.add_argument("--layout", help="layout TOML (default: the paper's Table 1)")
    q.add_argument("--theta-max", type=number(minimum=0, maximum=90, unit="deg"),
                   help="sector half-width for every thruster, deg")
    q.add_argument("--method", choices=ALLOCATORS, default="explicit")
    q.add_argument("--tau", action="append", help="X,Y,N (repeatable)")
    q.add_argument("--tau-file", help="CSV with header X,Y,N")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_solve)
    q = alsub.add_parser("compare", help="the paper's comparison (Table 2, Figs. 8-21)",
                         description="Energy J (25), slew demands and a rate-limited follower "
                         "for conventional and explicit (90 and 60 deg) allocation of a command "
                         "series like the paper's Fig. 7.")
    q.add_argument("--layout", help="layout TOML (default Table 1)")
    q.add_argument("--slew-rate", type=number(above=0, maximum=3600, unit="deg/s"), default=15.0,
                   help="follower slew rate, deg/s")
    q.add_argument("--plot", metavar="DIR", help="write thrust/angle command PNGs here")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_compare)
    q = alsub.add_parser("regions", help="regions of the explicit solution (Figs. 5-6)",
                         description="Count the explicit solution's regions two ways and plot "
                         "them on the six cube faces.")
    q.add_argument("--layout", help="layout TOML (default Table 1)")
    q.add_argument("--theta-max", type=number(minimum=0, maximum=90, unit="deg"), default=60.0,
                   help="sector half-width, deg")
    q.add_argument("--samples", type=number(int, minimum=1, maximum=1_000_000), default=2000,
                   help="QP samples per face")
    q.add_argument("--plot", metavar="FILE", help="figure of the regions (.png, .svg or .pdf)")
    q.add_argument("--save", metavar="FILE", help="store the regions and laws (.npz)")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_regions)
