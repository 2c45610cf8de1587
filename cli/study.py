"""`study limits`: the allowable limits by simulation (human-limited virtual helmsmen);
`study predict`: participant models carried to another ship, with their cross-validation."""

from __future__ import annotations

from .common import _floats, _print_json, number

__all__ = ["register"]

MAX_CELLS = 200_000


def _styles(text: str) -> tuple[str, ...]:
    from shiphandling.sim.human_operators import STYLES

    styles = tuple(s.strip() for s in text.split(",") if s.strip())
    bad = [s for s in styles if s not in STYLES]
    if not styles or bad:
        raise ValueError(f"--styles must be a comma-separated list from {list(STYLES)}, got {text!r}")
    return tuple(dict.fromkeys(styles))


def _positive_list(text: str, name: str) -> tuple[float, ...]:
    vals = _floats(text, name)
    if any(v <= 0 for v in vals):
        raise ValueError(f"{name} must be numbers > 0, got {text!r}")
    return tuple(sorted(set(vals)))


def _sensitivity(text: str) -> tuple[float, ...]:
    if text.strip().lower() in ("", "none"):
        return ()
    vals = _floats(text, "--sensitivity")
    if any(not 10 <= v <= 60 for v in vals):
        raise ValueError(f"--sensitivity must be lead-limit means within 10-60 deg, got {text!r}")
    return tuple(sorted(set(vals)))


def _sweep_line(sweep: list[dict], name: str, label: str) -> str:
    """One line of a claim's sensitivity sweep: its result at each value of ``name``."""
    from shiphandling.analysis.helmsman.limits_checks import SWEEP_FIGURES

    key = next((k for k in sweep[0] if k in SWEEP_FIGURES), None)
    parts = []
    for x in sweep:
        word = {True: "holds", False: "does not hold", None: "not enough data"}[x["holds"]]
        fig = x.get(key) if key else None
        extra = f" ({SWEEP_FIGURES[key].format(fig)})" if isinstance(fig, (int, float)) else ""
        parts.append(f"{x[name]:g} deg: {word}{extra}")
    return f"{label} " + "; ".join(parts)


def cmd_limits(args) -> int:
    from pathlib import Path

    from shiphandling.experiments.limits.runner import LossCriterion
    from shiphandling.experiments.limits.study import LimitsSpec, run_limits
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.shipdata.ships import load_ship

    if Path(args.out).exists() and not Path(args.out).is_dir():
        raise ValueError(f"--out {args.out} is a file; give a folder")
    seas = tuple(load_sea(s.strip()) for s in args.sea.split(",") if s.strip())
    if not seas:
        raise ValueError("--sea needs at least one sea state")
    ships = tuple(load_ship(s.strip()) for s in args.ships.split(",") if s.strip()) if args.ships else ()
    spec = LimitsSpec(seas=seas, L_over_V=_positive_list(args.L_over_V, "--L-over-V"),
                      widths_deg=_positive_list(args.widths, "--widths"), ships=ships,
                      participants=args.participants, styles=_styles(args.styles),
                      duration_s=args.duration, run_in_s=args.run_in, seed=args.seed,
                      loss=LossCriterion(args.lost_deg, args.lost_window),
                      lead_limit_mean_deg=args.lead_limit,
                      sensitivity_lead_limits_deg=_sensitivity(args.sensitivity))
    if spec.run_in_s >= spec.duration_s:
        raise ValueError(f"--run-in ({spec.run_in_s:g} s) must be shorter than --duration "
                         f"({spec.duration_s:g} s)")
    if spec.loss.window_s > spec.duration_s - spec.run_in_s:
        raise ValueError(f"--lost-window ({spec.loss.window_s:g} s) is longer than the scored part "
                         f"of a trial ({spec.duration_s - spec.run_in_s:g} s)")
    n = len(spec.ship_list()) * len(seas) * len(spec.styles) * spec.participants
    if n > MAX_CELLS:
        raise ValueError(f"{n} trials asked for; at most {MAX_CELLS} per run")
    res = run_limits(spec, args.out, workers=args.workers, scheduler=args.scheduler,
                     log_sample=args.log_sample, progress=not (args.json or args.quiet))
    from shiphandling.analysis.helmsman.limits_checks import loss_by_sea_and_style

    losses = loss_by_sea_and_style(res.ships)
    if args.json:
        from shiphandling.analysis.report.jsonsafe import json_safe

        _print_json(json_safe({"spec": spec.to_dict(), "checks": res.checks, "loss": losses,
                               "logged": res.logged, "figures": [str(p) for p in res.figures]}))
        return 0
    print(f"{len(res.trials)} virtual trials ({len(res.ships)} ship x sea x style) in {args.out}")
    for s in losses:
        half = s["required_lead_at_half_loss_deg"]
        print(f"  {s['sea']}, {s['style']}: control lost in {s['lost_fraction'] * 100:.0f} % of "
              "trials; " + (f"half lost at {half:.1f} deg of required lead (interpolated "
                            "between ships)" if half is not None else "no ship lost by half"))
    for c in res.checks:
        print(f"  [{c['verdict']}] {c['claim']} ({c['figure']})")
        if c.get("sweep"):
            print("      " + _sweep_line(c["sweep"], "lead_limit_mean_deg", "lead-limit mean"))
        if c.get("loss_criterion_sweep"):
            print("      " + _sweep_line(c["loss_criterion_sweep"], "lost_deg",
                                         "lost when the running rms exceeds"))
        if c["verdict"] == "contradicts" and c["evidence"].get("ships_under_25_deg_lost_by_half"):
            lost = c["evidence"]["ships_under_25_deg_lost_by_half"]
            print("      lost by half under 25 deg: " + ", ".join(
                f"{x['ship']} {x['required_lead_deg']:.1f} deg {x['lost_fraction'] * 100:.0f} %"
                for x in lost))
    for r in res.logged:
        print(f"  logged: {r['key']} {r['status']} ({r['path']})")
    for p in res.figures:
        print(f"figure: {p}")
    print(f"tables: {args.out}/limits_grid.csv, limits_ships.csv, limits_identified.csv, "
          "limits_checks.json")
    return 0


def cmd_predict(args) -> int:
    from pathlib import Path

    from shiphandling.analysis.helmsman.prediction_report import write_prediction_page
    from shiphandling.experiments.participant_study import predict_study
    from shiphandling.shipdata.seas import load_sea
    from shiphandling.shipdata.ships import load_ship

    from shiphandling.experiments.catalogue import CATALOGUE_FILE

    study = Path(args.study)
    if not study.is_dir():
        raise ValueError(f"{study}: not a study folder")
    inside = next((p for p in study.resolve().parents if (p / CATALOGUE_FILE).exists()), None)
    if inside is not None and not (study / CATALOGUE_FILE).exists():
        raise ValueError(f"{study} is a folder inside the study {inside}; give the study folder "
                         "(--participant picks one participant)")
    ship = load_ship(args.ship)
    sea = load_sea(args.sea) if args.sea else None
    sp = predict_study(study, ship, sea, draws=args.draws, seed=args.seed,
                       participant=args.participant, workers=args.workers,
                       scheduler=args.scheduler)
    out = Path(args.out) if args.out else study / "report" / "prediction" / f"{ship.name}-{sp.condition.sea.name}"
    index = write_prediction_page(sp, out)
    from shiphandling.experiments.participant_study import store_models

    models_file = store_models(study, sp.models)
    if args.json:
        from shiphandling.analysis.report.jsonsafe import json_safe

        _print_json(json_safe({**sp.to_dict(), "page": str(index),
                               "models_file": str(models_file)}))
        return 0
    _print_prediction(sp)
    print(f"page: {index}")
    print(f"participant models: {models_file}")
    return 0


def _print_prediction(sp) -> None:
    from shiphandling.analysis.report.rounding import interval_text

    c = sp.condition
    print(f"prediction on {c.ship.name} in {c.sea.name} ({c.duration_s:g}-s trials, {sp.draws} "
          "draws per participant; median [95 % interval]):")
    cols = (("crossover_rad_s", "crossover rad/s", 2), ("phase_margin_deg", "margin deg", 2),
            ("helmsman_lead_deg", "lead deg", 2), ("rms_heading_deg", "rms heading deg", 2))

    def cell(v, digits):
        return interval_text(v[0], v[1], v[2], digits)

    rows = [["participant", *(c[1] for c in cols), "P(lost)", "flags"]]
    for p in sp.predictions:
        rows.append([p.participant, *(cell(p.values[k], d) for k, _, d in cols),
                     cell(p.p_lost, 2), ",".join(p.flags) or "-"])
    pc = sp.per_condition
    rows.append(["mean", *(cell(pc[k], d) for k, _, d in cols), cell(pc["p_lost"], 2), ""])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    for r in rows:
        print("  " + "  ".join(x.ljust(w) for x, w in zip(r, widths)).rstrip())
    for who, m in sp.models.items():
        if not m.predictable:
            print(f"  {who}: not predictable: {m.reason}")
    print("leave-one-ship-out cross-validation (prediction - measurement):")
    for s in sp.cv_summary:
        if s["measure"] == "lost_control":
            print(f"  lost control: {s['n']} trials, Brier score {s['rms_error'] ** 2:.3f}")
        elif s["n"]:
            cov = "-" if s["coverage"] is None else f"{100 * s['coverage']:.0f} %"
            print(f"  {s['measure']}: {s['n']} trials, mean {s['bias']:+.1f} {s['unit']}, rms "
                  f"{s['rms_error']:.1f} {s['unit']}, {s['within_target']} within "
                  f"{s['target']:g} {s['unit']}, coverage {cov}")
        else:
            print(f"  {s['measure']}: no trial to compare")
    for p in sp.problems:
        print(f"  not analysed: {p}")


def register(sub) -> None:
    st = sub.add_parser("study", help="simulated studies: the allowable limits",
                        description="Studies run by virtual participants on the batched core.")
    ssub = st.add_subparsers(dest="study_command", metavar="STUDY", required=True)
    q = ssub.add_parser(
        "limits", help="a human-limited population steers a grid of ships",
        description="A population of human-limited virtual helmsmen (sim.population) steers "
        "every ship of an (L/V, loop width) grid at the chart's T2' = 0.35, T3' = 0.60, "
        "TE = 2.5 s (or --ships) in each sea state, on the batched core without per-sample "
        "logs. Writes the simulated difficulty chart beside Fig. 2.19, the scores against "
        "theta_c, the CSVs and the checks of the seed's claims.")
    q.add_argument("--out", required=True, metavar="DIR", help="output folder")
    q.add_argument("--L-over-V", dest="L_over_V", default="5,10,20,40", metavar="LIST",
                   help="L/V values (s) of the grid (default 5,10,20,40)")
    q.add_argument("--widths", default="2,6,10,15,20,25", metavar="LIST",
                   help="loop widths (deg) of the grid (default 2,6,10,15,20,25)")
    q.add_argument("--ships", metavar="LIST", help="ship presets instead of the grid (A10-4,...)")
    q.add_argument("--sea", default="standard", metavar="LIST",
                   help="sea states (default standard)")
    q.add_argument("--participants", type=number(int, minimum=1, maximum=1000), default=8,
                   help="virtual participants per ship (default 8)")
    q.add_argument("--styles", default="linear,bangbang", metavar="LIST",
                   help="steering styles: linear, bangbang, bangbang_deadzone (default "
                   "linear,bangbang)")
    q.add_argument("--duration", type=number(above=0, maximum=7200, unit="s"), default=600.0,
                   help="trial length (s, default 600)")
    q.add_argument("--run-in", type=number(minimum=0, unit="s"), default=30.0,
                   help="unscored start of each trial (s, default 30)")
    q.add_argument("--seed", type=number(int, minimum=0), default=1, help="population seed")
    q.add_argument("--lost-deg", type=number(above=0, maximum=180, unit="deg"), default=15.0,
                   help="control lost when the running rms heading error exceeds this (default 15)")
    q.add_argument("--lost-window", type=number(above=0, unit="s"), default=60.0,
                   help="window of that running rms (s, default 60)")
    q.add_argument("--lead-limit", type=number(minimum=10, maximum=60, unit="deg"), default=30.0,
                   help="mean of the population's largest lead (deg, default 30: ch. 2.3.2)")
    q.add_argument("--sensitivity", default="20,45", metavar="LIST",
                   help="other lead-limit means the linear population is also run with, to "
                   "judge the claims resting on it ('none' for none; default 20,45): a claim "
                   "that holds at every one is reported 'by construction'")
    q.add_argument("--workers", type=number(int, minimum=1, maximum=256), default=1,
                   help="local worker processes (default 1)")
    q.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://...)")
    q.add_argument("--log-sample", type=number(int, minimum=0, maximum=1000), default=0,
                   help="also run this many trials through the trial life cycle with full "
                   "logs into DIR/trials (default 0)")
    q.add_argument("--json", action="store_true", help="print JSON")
    q.add_argument("--quiet", action="store_true",
                   help="no progress bar (it is drawn only on a terminal anyway)")
    q.set_defaults(func=cmd_limits)

    pr = ssub.add_parser(
        "predict", help="participant models predicted on another ship, cross-validated",
        description="Fit each participant's operator model to their main trials of STUDY "
        "(crossover placement, margin aimed at, largest lead, own lag, remnant; ch. 2.3.2), "
        "predict them on --ship (and --sea) on the batched core, and cross-validate by "
        "leaving each ship out. Writes a page with the prediction, the cross-validation "
        "table and figure, and the models (STUDY/report/prediction/SHIP-SEA/ or --out).")
    pr.add_argument("study", metavar="STUDY", help="study folder")
    pr.add_argument("--ship", required=True, help="ship to predict (a preset or a TOML file)")
    pr.add_argument("--sea", help="sea state (default: the study's most common)")
    pr.add_argument("--participant", help="only this participant")
    pr.add_argument("--draws", type=number(int, minimum=2, maximum=2000), default=40,
                    help="virtual trials per participant and condition (default 40)")
    pr.add_argument("--seed", type=number(int, minimum=0), default=1, help="prediction seed")
    pr.add_argument("--out", metavar="DIR", help="page folder (default under STUDY/report)")
    pr.add_argument("--workers", type=number(int, minimum=1, maximum=256), default=1,
                    help="local worker processes for the predicted trials (default 1)")
    pr.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (tcp://...)")
    pr.add_argument("--json", action="store_true", help="print JSON")
    pr.set_defaults(func=cmd_predict)
