"""`analyze` and `chart limits`: the helmsman analysis and the difficulty chart."""

from __future__ import annotations

import re
import sys

from .common import _print_json, number


def _note_key(note: str) -> str:
    """Notes that differ only in their numbers are the same note (condensed output)."""
    return re.sub(r"[-+]?\d+(?:\.\d+)?", "#", note)


def _print_condensed(analyses, describe) -> None:
    """A line per trial (a practice trial's says it is not analysed for the loop), then
    each distinct note once, with the number of trials it was raised on."""
    seen: dict[str, list] = {}
    for a in analyses:
        d = a.to_dict(arrays=False)
        if getattr(a.spec, "practice", False):
            print(f"{d['key']}: practice trial, not analysed for the loop (--verbose shows "
                  "its analysis)")
            continue
        print(describe(a.kind, d))
        for n in d["notes"]:
            seen.setdefault(_note_key(n), [n, []])[1].append(d["key"])
        for n in d.get("experimenter_notes", []):
            print(f"    experimenter note at {n['t_s']:.1f} s: {n['text']}")
    if seen:
        print("notes (each once; --verbose prints every trial's):")
    for first, keys in seen.values():
        where = keys[0] if len(keys) == 1 else f"{len(keys)} trials, e.g. {keys[0]}"
        print(f"    [{where}] {first}")


def analyze_and_print(paths, report: str | None, as_json: bool, options=None,
                      quiet: bool = False, verbose: bool = True, redraw: bool = False) -> int:
    """Analyse trial or study folders, print a line per trial (or JSON) and each kind's
    study summary; not ``verbose``: practice trials in one line and each distinct note
    once with a count. Exit 1 when a trial was skipped or its rows contradict its
    sidecar, 2 when the catalogue could not be written."""
    from shiphandling.analysis.helmsman.trial import AnalysisOptions
    from shiphandling.experiments.analyze import analyze_paths

    res = analyze_paths(paths, report_dir=report, options=options or AnalysisOptions(),
                        quiet=quiet or as_json, redraw=redraw)
    return print_analysis(res, as_json, verbose)


def print_analysis(res, as_json: bool, verbose: bool = True) -> int:
    """Print an experiments.analyze result as analyze_and_print does; its exit code."""
    from shiphandling.experiments import kinds

    for f in res.failures:
        print(f"skipped: {f}", file=sys.stderr)
    for f in res.flagged:
        print(f"integrity: {f}", file=sys.stderr)
    for f in res.catalogue_errors:
        print(f"error: {f}", file=sys.stderr)
    if as_json:
        _print_json([a.to_dict() for a in res.analyses])
    elif not verbose:
        _print_condensed(res.analyses, lambda kind, d: kinds.get(kind).describe(d))
    else:
        for a in res.analyses:
            d = a.to_dict(arrays=False)
            print(kinds.get(a.kind).describe(d))
            for n in d["notes"]:
                print(f"    note: {n}")
            for n in d.get("experimenter_notes", []):
                print(f"    experimenter note at {n['t_s']:.1f} s: {n['text']}")
    if not as_json:
        for kind in kinds.kinds():
            summary = kind.study_summary([a for a in res.analyses if a.kind == kind.name])
            if summary:
                print(summary)
        if res.report:
            kept = (f" ({res.reused} trial pages unchanged, {len(res.trial_reports) - res.reused}"
                    " drawn)" if res.reused else "")
            print(f"report: {res.report}{kept}")
    if res.catalogue_errors:
        return 2
    return 1 if res.failures or res.flagged else 0


def cmd_analyze(args) -> int:
    from shiphandling.analysis.helmsman.trial import AnalysisOptions
    from shiphandling.analysis.report.plotting import set_figure_output

    set_figure_output(args.figure_format, args.dpi)
    options = AnalysisOptions(method=args.method, segment_s=args.segment_s,
                              loop_estimator=args.loop_estimator, overlap=args.overlap, prewhiten=args.prewhiten,
                              include_flagged=tuple(args.include_flagged))
    return analyze_and_print(args.logdir, args.report, args.json, options, args.quiet,
                             redraw=args.redraw)


def cmd_chart(args) -> int:
    from shiphandling.analysis.helmsman.chart import difficulty_grid, plot_chart
    from shiphandling.shipdata.ships import all_presets, load_ship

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
    a.add_argument("--report", metavar="DIR", help="write HTML reports here (a trial page "
                   "drawn before from the same files, options and code is kept, not drawn "
                   "again; the study page is always drawn)")
    a.add_argument("--redraw", action="store_true",
                   help="with --report: draw every trial page anew")
    a.add_argument("--json", action="store_true", help="print JSON (one object per trial)")
    a.add_argument("--figure-format", choices=("png", "svg", "pdf"), default=None,
                   help="report figures as PNG (default), SVG or PDF")
    a.add_argument("--dpi", type=number(minimum=50, maximum=1200), default=None,
                   help="resolution of the report figures (default: each figure's, 100-110)")
    a.add_argument("--quiet", action="store_true",
                   help="no progress bars (they are drawn only on a terminal anyway)")
    from shiphandling.analysis.helmsman.inclusion import INCLUDABLE_FLAGS

    a.add_argument("--include-flagged", action="append", default=[], metavar="FLAG",
                   choices=INCLUDABLE_FLAGS,
                   help="let trials with this flag into the study's crossover, margin and "
                   "lead statistics (repeat for several; default: flagged trials are left "
                   f"out of them): {', '.join(INCLUDABLE_FLAGS)}")
    est = a.add_argument_group("estimator of the describing function (course keeping)")
    est.add_argument("--method", choices=("auto", "welch", "multitaper", "fc"), default="auto",
                     help="auto (default): fc on a multisine trial, else welch; welch: "
                     "Welch cross-spectra; multitaper: DPSS tapers over the whole record; fc: "
                     "Fourier coefficients at a multisine's lines")
    est.add_argument("--segment-s", type=number(above=0, maximum=1e6, unit="s"), default=None,
                     metavar="S", help="Welch segment length, s (default: chosen from the "
                     "trial length and the ship; see docs/analysis.md)")
    est.add_argument("--overlap", type=number(minimum=0, maximum=0.95), default=0.75,
                     help="Welch segment overlap, 0-0.95 (default 0.75)")
    est.add_argument("--loop-estimator", choices=("local", "band"), default="local",
                     help="where crossover, margin and lead come from: local (default), a "
                     "local polynomial model of G_H at the crossover over the whole record, "
                     "with delta-method intervals; band: the describing function's bins and "
                     "their confidence band (the estimate before 2026-12; biased low by the "
                     "Welch window). Not used by fc")
    est.add_argument("--prewhiten", action="store_true",
                     help="flatten the disturbance spectrum first (a narrow sea peak)")
    a.set_defaults(func=cmd_analyze)

    c = sub.add_parser("chart", help="the difficulty chart of Fig. 2.19",
                       description="Contours of the required phase lead -theta_c = 20, 30, 40 "
                       "deg over L/V and loop width (Fig. 2.19), with the A- and D-series ships.")
    csub = c.add_subparsers(dest="chart_command", metavar="SUBCOMMAND", required=True)
    cl = csub.add_parser("limits", help="write the chart PNG",
                         description="Write the difficulty chart (Fig. 2.19) as a PNG.")
    cl.add_argument("--out", default="limits.png", help="PNG path (default limits.png)")
    cl.add_argument("--T2", type=number(above=0, maximum=100), default=0.35, help="T2' (default 0.35)")
    cl.add_argument("--T3", type=number(minimum=0, maximum=100), default=0.60, help="T3' (default 0.60)")
    cl.add_argument("--TE", type=number(minimum=0, maximum=100, unit="s"), default=2.5,
                    help="steering-gear TE, s (default 2.5)")
    cl.add_argument("--ship", action="append", default=[], help="also mark this ship (repeatable)")
    cl.set_defaults(func=cmd_chart)
