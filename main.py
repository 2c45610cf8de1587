"""Ship handling simulator - command line.

Thin layer: parses arguments, calls ``experiments`` / ``analysis``, prints.
Exit codes: 0 ok, 1 a check failed, 2 bad input. User errors never print a
traceback.
"""

from __future__ import annotations

import argparse
import json
import sys

__all__ = ["main", "build_parser"]


class CheckFailed(Exception):
    """A check the user asked for failed (exit code 1)."""


def _print_json(obj) -> None:
    print(json.dumps(obj, indent=2, allow_nan=False, default=_json_default))


def _json_default(o):
    import numpy as np

    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


# --------------------------------------------------------------------- commands
def cmd_ships(args) -> int:
    from analysis.ship_response import ship_summary
    from sim.presets import all_presets, load_ship

    ships = [load_ship(s) for s in args.ship] if args.ship else all_presets()
    rows = [ship_summary(s, band=args.band) for s in ships]
    if args.json:
        _print_json(rows)
        return 0
    print(f"{'name':8s} {'K 1/s':>8s} {'T1 s':>8s} {'T2 s':>6s} {'T3 s':>6s} {'TE s':>5s}"
          f" {'L m':>6s} {'V m/s':>6s} {'2dc deg':>8s} {'theta_c deg':>11s} {'at rad/s':>8s}")
    for r in rows:
        print(f"{r['name']:8s} {r['K']:8.4f} {r['T1']:8.2f} {r['T2']:6.2f} {r['T3']:6.2f}"
              f" {r['TE']:5.2f} {r['L']:6.1f} {r['V']:6.2f} {r['loop_width_deg']:8.2f}"
              f" {r['theta_c_deg']:11.2f} {r['omega_theta_c']:8.4f}")
    print(f"theta_c: max phase of ship + steering gear over omega <= {args.band} rad/s "
          "plus 180 deg; negative = lead the helmsman must add")
    return 0


def cmd_disturbance(args) -> int:
    from analysis.disturbance_report import plot_disturbance, summarize_disturbance
    from sim.presets import load_ship
    from sim.sea import load_sea

    ship, sea = load_ship(args.ship), load_sea(args.sea)
    if not args.duration > 0:
        raise ValueError(f"--duration must be > 0 s, got {args.duration!r}")
    summary = summarize_disturbance(ship, sea, args.duration, args.dt, args.seed)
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


def cmd_replay(args) -> int:
    from experiments.replay import REPLAY_TOLERANCE_DEG, replay_trial
    from sim.presets import load_ship

    ship = load_ship(args.ship) if args.ship else None
    res = replay_trial(args.logdir, ship, out_dir=args.out)
    d = res.to_dict()
    if args.json:
        _print_json(d)
    else:
        for w in res.warnings:
            print(f"warning: {w}", file=sys.stderr)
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
    specs = batch_specs(study, participant_ids(args.participants), _operator_override(args))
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
    if args.json:
        _print_json(df[cols + ["key"]].astype(object).where(df[cols + ["key"]].notna(), None)
                    .to_dict(orient="records"))
        return 0
    if df.empty:
        print("no trials catalogued")
        return 0
    print(df[cols].to_string(index=False))
    return 0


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
            fmt = lambda v, f=".3f": "-" if v is None else format(v, f)  # noqa: E731
            print(f"{d['key']}: {d['ship']} theta_c {fmt(d['theta_c_deg'], '.1f')} deg | "
                  f"crossover {fmt(d['crossover_rad_s'])} rad/s, phase margin "
                  f"{fmt(d['phase_margin_deg'], '.1f')} deg, helmsman lead "
                  f"{fmt(d['helmsman_lead_deg'], '.1f')} deg | rms heading "
                  f"{fmt(d['rms_heading_deg'], '.2f')} deg, rudder {fmt(d['rms_rudder_deg'], '.2f')} deg"
                  f" | coherence {fmt(d['coherence_mean'], '.2f')}")
            for n in d["notes"]:
                print(f"    note: {n}")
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


def _floats(text: str, name: str):
    try:
        vals = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise ValueError(f"{name} must be comma-separated numbers, got {text!r}") from None
    if not vals or any(not (v >= 0) for v in vals):
        raise ValueError(f"{name} must be numbers >= 0, got {text!r}")
    return vals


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


def _layout(args):
    import math

    from sim.thrusters import load_layout

    layout = load_layout(args.layout)
    if getattr(args, "theta_max", None) is not None:
        if not (math.isfinite(args.theta_max) and 0 <= args.theta_max <= 90):
            raise ValueError(f"--theta-max must be in [0, 90] deg, got {args.theta_max!r}")
        layout = layout.with_theta_max(math.radians(args.theta_max))
    return layout


def _taus(args):
    import numpy as np

    if args.tau_file:
        import pandas as pd

        try:
            df = pd.read_csv(args.tau_file)
        except FileNotFoundError:
            raise ValueError(f"--tau-file {args.tau_file!r} does not exist") from None
        if list(df.columns[:3]) != ["X", "Y", "N"]:
            raise ValueError(f"--tau-file needs the header X,Y,N, got {list(df.columns)}")
        return df[["X", "Y", "N"]].to_numpy(float)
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
    from sim.allocation import make_allocator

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
    import math

    from analysis.allocation_study import command_series, follow_rate_limited, run_method
    from sim.allocation import ConventionalAllocator, ExplicitAllocator
    from sim.thrusters import load_layout

    base = load_layout(args.layout)
    t, taus = command_series()
    rows = []
    for label, layout, alloc in [("conventional", base, ConventionalAllocator(base))] + [
            (f"explicit {deg:g} deg", base.with_theta_max(math.radians(deg)),
             ExplicitAllocator.build(base.with_theta_max(math.radians(deg))))
            for deg in (90.0, 60.0)]:
        run = run_method(label, alloc, t, taus)
        follow = follow_rate_limited(layout, run, args.slew_rate)
        rows.append({"method": label, "J": run.energy, "max_slew_demand_degps": run.max_slew_degps(),
                     "max_abs_theta_deg": run.max_abs_theta_deg(layout).tolist(),
                     "angle_travel_deg": run.angle_travel_deg().tolist(),
                     "follower_slew_degps": args.slew_rate,
                     "follower_rms_force_error": follow["rms_force_error"],
                     "follower_time_at_slew_limit_s": follow["time_at_slew_limit_s"]})
        if args.plot:
            from pathlib import Path

            from analysis.allocation_plots import plot_commands

            plot_commands(run, Path(args.plot) / f"{label.replace(' ', '_')}.png", label)
    if args.json:
        _print_json(rows)
        return 0
    print(f"command series: {len(t)} samples over {t[-1]:.0f} s (X, N in antiphase, Y varying)")
    for r in rows:
        print(f"{r['method']:18s} J {r['J']:7.1f}  slew demand {r['max_slew_demand_degps']:6.0f} deg/s"
              f"  max |theta| {max(r['max_abs_theta_deg']):5.1f} deg  follower at "
              f"{args.slew_rate:g} deg/s: rms force error {r['follower_rms_force_error']:.3f}")
    return 0


def cmd_allocation_regions(args) -> int:
    from analysis.allocation_study import count_regions_by_sampling
    from sim.allocation import ExplicitAllocator

    layout = _layout(args)
    alloc = ExplicitAllocator.build(layout)
    sampled = count_regions_by_sampling(layout, args.samples)
    if args.save:
        alloc.save(args.save)
    if args.plot:
        from analysis.allocation_plots import plot_regions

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


def _display_available() -> bool:
    import os

    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")) and \
        os.environ.get("SDL_VIDEODRIVER", "") not in ("dummy", "offscreen")


def cmd_trial(args) -> int:
    """The pygame helm station (or its screenshots)."""
    import os
    from pathlib import Path

    from experiments.protocol import DEFAULT_PROTOCOL, load_protocol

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
    station = Station(study, out, participant=args.participant, size=(w, h),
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
        print(f"{r['trial']}: {r['status']}, rms heading {r['rms_heading_deg']:.2f} deg, "
              f"{r['late_frames']} late frames -> {r['path']}")
    return 0


def cmd_run(args) -> int:
    """The main job: the default protocol, at the station or headless."""
    import os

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


# ----------------------------------------------------------------------- parser
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="main.py",
        description="Human-in-the-loop ship handling simulator after Hasegawa (1982): "
        "steering trials, headless replay and analysis.",
    )
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)

    s = sub.add_parser("ships", help="list ship presets with loop width and theta_c",
                       description="List ship presets (or the given ships) with their "
                       "dimensional indices, spiral loop width and phase compensation angle.")
    s.add_argument("ship", nargs="*", help="preset names or TOML files (default: all presets)")
    s.add_argument("--band", type=float, default=0.4,
                   help="upper end of the helmsman's band for theta_c, rad/s (default 0.4)")
    s.add_argument("--json", action="store_true", help="print JSON instead of a table")
    s.set_defaults(func=cmd_ships)

    d = sub.add_parser("disturbance", help="yaw-rate disturbance of a ship in a sea state",
                       description="Target yaw-rate disturbance spectrum (4.19) of a ship in a "
                       "sea state and a seeded time series from it: rms, peak frequencies and "
                       "(with --plot) a PNG of the target against the Welch estimate.")
    d.add_argument("--sea", required=True, help="sea-state name or TOML file")
    d.add_argument("--ship", required=True, help="ship preset name or TOML file")
    d.add_argument("--duration", type=float, default=1200.0, help="series length, s (default 1200)")
    d.add_argument("--dt", type=float, default=0.05, help="sample interval, s (default 0.05)")
    d.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    d.add_argument("--plot", metavar="FILE", help="write a PNG of the spectra")
    d.add_argument("--json", action="store_true", help="print JSON")
    d.set_defaults(func=cmd_disturbance)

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
                        "same helm input on another ship.")
    rp.add_argument("logdir", help="trial folder (holding trial.json and samples.csv)")
    rp.add_argument("--check", action="store_true", help="verify the recorded headings")
    rp.add_argument("--ship", help="replay on this ship instead")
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
    b.add_argument("--operator", choices=["pd", "mcruer", "autopilot"], help="virtual helmsman")
    b.add_argument("--json", action="store_true", help="print JSON")
    b.set_defaults(func=cmd_batch)

    tr = sub.add_parser("trial", help="the pygame helm station for volunteers",
                        description="Run a protocol at the helm-and-compass station: participant "
                        "id, instructions, practice, countdown, trials, rest, end. Keys: SPACE "
                        "start, P pause, ESC abort (confirm), LEFT/RIGHT helm, C centre.")
    tr.add_argument("--protocol", metavar="FILE", help="protocol TOML (default: shipped default)")
    tr.add_argument("--participant", help="participant id (default: asked on screen)")
    tr.add_argument("--fullscreen", action="store_true", help="full screen")
    tr.add_argument("--size", default="1280x800", help="window size WxH (default 1280x800)")
    tr.add_argument("--device", type=int, help="joystick index to steer with")
    tr.add_argument("--calibrate", action="store_true", help="calibrate the joystick first")
    tr.add_argument("--out", metavar="DIR", help="study folder (default runs/STUDY)")
    tr.add_argument("--screenshots", metavar="DIR",
                    help="render every screen to PNG at 1024x768 and 1920x1080 and exit")
    tr.set_defaults(func=cmd_trial)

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

    al = sub.add_parser("allocation", help="azimuth-thruster allocation (Ioki & Kajiwara)",
                        description="Thrust allocation under azimuth-sector constraints: "
                        "conventional, online QP and the explicit piecewise-linear method.")
    alsub = al.add_subparsers(dest="allocation_command", metavar="SUBCOMMAND", required=True)
    q = alsub.add_parser("solve", help="allocate given force commands",
                         description="Allocate (X, Y, N) commands; JSON per tau: tau, thrust, "
                         "angle_deg, T_ex, feasible.")
    q.add_argument("--layout", help="layout TOML (default: the paper's Table 1)")
    q.add_argument("--theta-max", type=float, help="sector half-width for every thruster, deg")
    q.add_argument("--method", choices=["conventional", "qp", "explicit"], default="explicit")
    q.add_argument("--tau", action="append", help="X,Y,N (repeatable)")
    q.add_argument("--tau-file", help="CSV with header X,Y,N")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_solve)
    q = alsub.add_parser("compare", help="the paper's comparison (Table 2, Figs. 8-21)",
                         description="Energy J (25), slew demands and a rate-limited follower "
                         "for conventional and explicit (90 and 60 deg) allocation of a command "
                         "series like the paper's Fig. 7.")
    q.add_argument("--layout", help="layout TOML (default Table 1)")
    q.add_argument("--slew-rate", type=float, default=15.0, help="follower slew rate, deg/s")
    q.add_argument("--plot", metavar="DIR", help="write thrust/angle command PNGs here")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_compare)
    q = alsub.add_parser("regions", help="regions of the explicit solution (Figs. 5-6)",
                         description="Count the explicit solution's regions two ways and plot "
                         "them on the six cube faces.")
    q.add_argument("--layout", help="layout TOML (default Table 1)")
    q.add_argument("--theta-max", type=float, default=60.0, help="sector half-width, deg")
    q.add_argument("--samples", type=int, default=2000, help="QP samples per face")
    q.add_argument("--plot", metavar="FILE", help="PNG of the regions")
    q.add_argument("--save", metavar="FILE", help="store the regions and laws (.npz)")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.set_defaults(func=cmd_allocation_regions)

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
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except CheckFailed as exc:
        print(f"check failed: {exc}", file=sys.stderr)
        return 1
    except (ValueError, OSError, KeyError) as exc:
        msg = exc.args[0] if isinstance(exc, KeyError) and exc.args else exc
        print(f"error: {msg}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
