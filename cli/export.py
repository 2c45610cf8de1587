"""`export STUDY`: the study as tidy tables (CSV, Parquet, MATLAB) with a data dictionary."""

from __future__ import annotations

from .common import _print_json

__all__ = ["register"]


def cmd_export(args) -> int:
    from shiphandling.experiments.export import export_study

    formats = tuple(f.strip() for f in args.format.split(",") if f.strip())
    samples = tuple(s.strip() for s in args.samples.split(",") if s.strip()) if args.samples else ()
    out = args.out or f"{args.study.rstrip('/')}-export"
    r = export_study(args.study, out, formats, samples)
    if args.json:
        _print_json(r)
        return 0
    print(f"{r['trials']} trials and {r['samples']} sample logs exported to {r['out']} "
          f"({', '.join(sorted({p.rsplit('.', 1)[-1] for p in r['files']}))}); data dictionary: "
          f"{r['datapackage']}")
    return 0


def register(sub) -> None:
    e = sub.add_parser(
        "export", help="tidy tables of a study for R, MATLAB and pandas",
        description="Write the study's one-row-per-trial table (its catalogue: identity, "
        "condition, scores, loop measures, questionnaire answers; then every figure of each "
        "trial's analysis: quality flags, interval bounds, the McRuer fit with standard "
        "errors, the estimator's settings, the ship's numbers, the software and environment) "
        "as CSV and, as asked, Parquet (units in the field metadata) and MATLAB .mat (one "
        "struct `trials`, with `trials_units`); the per-sample logs of the trials named with "
        "--samples; and a Frictionless datapackage.json (name, type, unit and description of "
        "every column, every file written) into the export and into the study folder. Types "
        "are the data dictionary's: a number absent from every trial is still NaN.")
    e.add_argument("study", help="study folder (analysed, or indexed with `trials reindex`)")
    e.add_argument("--format", default="csv", help="csv, parquet, mat, comma-separated "
                   "(default csv; CSV is always written: the data package describes it)")
    e.add_argument("--samples", metavar="KEYS", help="per-sample logs to export: trial keys "
                   "(the `key` column) comma-separated, or 'all'")
    e.add_argument("--out", metavar="DIR", help="export folder (default STUDY-export)")
    e.add_argument("--json", action="store_true", help="print JSON")
    e.set_defaults(func=cmd_export)
