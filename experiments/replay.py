"""Headless replay of a recorded trial of any kind: the kind feeds the log's recorded
inputs back through its session (experiments.kinds.*.replay), optionally with
kind-specific changes (``ship`` for course keeping; ``allocator``/``sector`` for DP) and optionally written as a new trial into a study folder."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from . import kinds
from .provenance import environment_differences
from .trial_log import read_trial

__all__ = ["replay_log", "Replayed"]


@dataclass(frozen=True)
class Replayed:
    """A kind's replay result (its attributes pass through), the log's integrity
    problems (rows that contradict the sidecar), which fail ``--check`` too, and the
    environment the log recorded (experiments.provenance), which says why a replay is
    within tolerance rather than bit-exact."""

    result: object
    problems: tuple[str, ...] = ()
    recorded_environment: dict | None = None

    def __getattr__(self, name):
        return getattr(self.result, name)

    def exactness(self) -> dict:
        """How the replay agrees with the log: ``exact`` (bit for bit),
        ``within_tolerance`` (differs, but by no more than the kind's tolerance) or
        ``differs``; with the largest difference, the tolerance and the environment
        differences between the log's writer and this process. Bit-exactness holds on the
        same machine and library versions; across them the kind's tolerance applies."""
        diff = float(self.result.max_difference)
        tol = float(self.result.tolerance)
        verdict = ("exact" if diff == 0.0 else "within_tolerance" if diff <= tol
                   else "differs")
        return {"verdict": verdict, "max_difference": diff, "tolerance": tol,
                "unit": self.result.tolerance_unit,
                "environment_differences": environment_differences(self.recorded_environment)}

    def exactness_line(self) -> str:
        """One line for ``--check``: exact, or within the tolerance and why."""
        e = self.exactness()
        if e["verdict"] == "exact":
            return "replay exact: bit for bit"
        why = e["environment_differences"]
        reason = ("the log was written in another environment: " + "; ".join(why) if why
                  else "the log records this same environment, so the difference is "
                       "unexplained (report it)")
        within = "within" if e["verdict"] == "within_tolerance" else "beyond"
        return (f"replay {within} tolerance: max difference {e['max_difference']:.3g} "
                f"{e['unit']} (tolerance {e['tolerance']:g}); {reason}")

    def to_dict(self) -> dict:
        return {**self.result.to_dict(), "problems": list(self.problems),
                "exactness": self.exactness()}

    def lines(self) -> list[str]:
        return list(self.result.lines()) + [f"  integrity: {p}" for p in self.problems]


def replay_log(log_dir: Path, out_dir: Path | None = None, **options):
    """Replay the trial in ``log_dir``; ``options`` left None are not applied. Raises
    ValueError when the log's kind takes none of the options given."""
    log = read_trial(log_dir)
    try:
        spec = kinds.spec_from_meta(log.meta)
    except (ValueError, KeyError, TypeError) as exc:
        raise ValueError(f"{Path(log_dir) / 'trial.json'}: the spec cannot be read ({exc})") from None
    kind = kinds.kind_of(spec)
    given = {k: v for k, v in options.items() if v is not None}
    wrong = sorted(set(given) - kind.replay_options)
    if wrong:
        takes = ", ".join(f"--{o}" for o in sorted(kind.replay_options)) or "none"
        where = [k.label for k in kinds.kinds() if set(wrong) & k.replay_options]
        applies = f" applies to {' and '.join(where)} logs" if where else " is not a replay option"
        raise ValueError(f"--{'/--'.join(wrong)}{applies}, not to this {kind.label} log "
                         f"(its options: {takes})")
    return Replayed(kind.replay(log, spec, out_dir, **given), tuple(log.problems),
                    log.meta.get("environment"))
