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
