"""What a kind of trial is: one object that owns everything kind-specific, from its
protocol keys to its report section, so nothing else in the project compares kind
names (experiments.kinds registers them; :func:`experiments.kinds.kind_of` finds one).

To add a kind, subclass :class:`TrialKind` (an abstract base class: Python refuses an
instance that lacks one of its abstract methods) in one module, fill in the attributes
and methods below, and call :func:`experiments.kinds.register` on an instance; give it a
station screen (``screen = "shiphandling.ui.screens.mine:MyScreen"``) if people are to run
it. :func:`experiments.kinds.conformance.check_kind` runs its ``example_trial`` through
every step and names what does not hold; a new kind's tests call it.

The hooks, grouped: the protocol (``check_trial``, ``build_spec``, ``spec_from_dict``,
``with_operator``, ``parse_virtual``); running (``columns``, ``virtual_operator``,
``session``; ``batch_key``, ``run_together``, ``score_together`` for kinds stepped
together; ``error_sample`` for kinds with a station screen); the log's afterlife
(``replay``, ``analyze``, ``describe``, ``study_summary``, ``report_page``,
``report_section``, ``catalogue_fields``, ``nmea_feed``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from pathlib import Path
from typing import Any

__all__ = ["TrialKind", "SpecContext", "fmt_optional"]


def fmt_optional(v, f: str = ".3f") -> str:
    """A number for a text line, ``-`` where there is none."""
    return "-" if v is None else format(v, f)


@dataclass(frozen=True)
class CheckedTrial:
    """A protocol trial checked by its kind: the table (defaults filled in) and what it
    names, resolved into typed objects (a course trial's ship and sea, a DP trial's
    vessel, layout and weather), handed to :meth:`TrialKind.build_spec` as
    ``ctx.table`` and ``ctx.resolved``."""

    table: dict
    resolved: Any = None


class SpecContext:
    """Where a protocol trial sits, handed to :meth:`TrialKind.build_spec`: the study
    name, participant, block (name, practice, rest), the 1-based sequence, the trial's
    checked table, its seed, the study's dt, this kind's parsed virtual operator and what
    :meth:`TrialKind.check_trial` resolved (CheckedTrial.resolved)."""

    def __init__(self, study: str, participant: str, block: str, practice: bool,
                 rest_s: float, sequence: int, table: dict, seed: int, dt: float, virtual,
                 resolved=None):
        self.study, self.participant, self.block = study, participant, block
        self.practice, self.rest_s, self.sequence = practice, rest_s, sequence
        self.table, self.seed, self.dt, self.virtual = table, seed, dt, virtual
        self.resolved = resolved

    def common(self) -> dict:
        """The spec fields every kind has, from this context."""
        t = self.table
        return dict(study=self.study, participant=self.participant, block=self.block,
                    sequence=self.sequence, trial=t["name"], duration_s=float(t["duration_s"]),
                    run_in_s=float(t["run_in_s"]), dt=self.dt, seed=int(self.seed),
                    device=t["device"], practice=self.practice, feedback=t["feedback"],
                    rest_s=self.rest_s)


class TrialKind(ABC):
    """One kind of trial. Subclasses set the attributes and implement the abstract
    methods; the others have defaults a kind may keep."""

    name: str = ""
    """The ``kind`` of a protocol trial and of a sidecar's spec."""
    label: str = ""
    """What people call it in messages ("course-keeping", "DP")."""
    spec_type: type = object
    protocol_keys: frozenset[str] = frozenset()
    """Keys a ``[[block.trial]]`` of this kind may have (with name, kind)."""
    protocol_defaults: dict = {}
    """Defaults of those keys, under ``[defaults]`` and the study's."""
    devices: tuple[str, ...] = ("keyboard",)
    """What a protocol may ask a person to steer with."""
    virtual_section: str | None = None
    """The protocol table of the headless operator (``virtual``), if any."""
    screen: str | None = None
    """``module:Class`` of the station screen (imported by ui only)."""
    score_columns: tuple[str, ...] = ()
    """Catalogue columns this kind's analysis fills (REAL)."""
    catalogue_columns: dict[str, str] = {}
    """The kind's own catalogue columns (name -> SQL type), filled by
    :meth:`catalogue_fields` (DP: its ``allocator``)."""
    list_columns: tuple[str, ...] = ()
    """Extra catalogue columns ``trials list`` shows for this kind."""
    replay_options: frozenset[str] = frozenset()
    """Keyword options :meth:`replay` accepts besides ``out_dir``."""
    score_name: str = "score"
    """The station's per-trial feedback score (a key of its results)."""
    monitor_channels: tuple = ()
    """The live monitor's traces: ((title, (column, ...)), ...)."""
    monitor_score: tuple = ()
    """(label, column): the monitor's running rms after the run-in."""
    monitor_summary: tuple = ()
    """((label, analysis field, unit), ...): what the monitor shows of a complete trial."""
    subject: str = "ship"
    """What the station's questionnaires call the craft ("ship", "vessel")."""
    example_trial: dict | None = None
    """A small ``[[block.trial]]`` table of this kind (without ``kind``) that
    experiments.kinds.conformance.check_kind runs through every step."""

    # ------------------------------------------------------------- protocol
    def parse_virtual(self, table: dict | None, where: str):
        """The kind's headless operator from its protocol table (None if absent)."""
        return None

    def check_trial(self, where: str, table: dict, base: Path) -> CheckedTrial | dict:
        """Validate a trial table (defaults filled in) and resolve what it names: a
        CheckedTrial (the table and the typed objects it names), or the table alone when
        it names nothing to load; handed to :meth:`build_spec` as ``ctx.table`` and
        ``ctx.resolved``."""
        return CheckedTrial(table)

    @abstractmethod
    def build_spec(self, ctx: SpecContext):
        raise NotImplementedError

    def spec_from_dict(self, d: dict, format_version: int):
        """The typed spec from a sidecar's ``spec`` (sidecar format ``format_version``)."""
        return self.spec_type.from_dict(d)

    def with_operator(self, spec, table: dict):
        """``spec`` with its virtual operator replaced by a protocol table's (kinds
        without a choice of operator return it unchanged)."""
        return spec

    # -------------------------------------------------------------- running
    @abstractmethod
    def columns(self, spec) -> tuple[str, ...]:
        raise NotImplementedError

    @abstractmethod
    def virtual_operator(self, spec):
        """The headless operator of ``spec``, reset with its own seeded generator."""
        raise NotImplementedError

    @abstractmethod
    def session(self, spec, folder: Path | None, helm, helm_info: dict | None = None,
                extra_meta: dict | None = None, inputs=None):
        """A session (experiments.session.LoggedSession) of ``spec``; ``inputs`` replaces
        the spec's own disturbance series (replay feeds the recorded ones)."""
        raise NotImplementedError

    def batch_key(self, spec):
        """A key shared by the trials this kind can step together with ``spec``
        (experiments.grouped), or None: ``spec`` runs alone."""
        return None

    def run_together(self, sessions: list) -> list:
        """Step opened sessions of one batch key together; each session's log columns
        (experiments.trial_log.TrialLogWriter.write_block), in order."""
        raise NotImplementedError

    def score_together(self, specs: list, tolerance_deg: float) -> list[dict]:
        """Run specs of one batch key together without logs; each one's scores."""
        raise NotImplementedError

    def error_sample(self, observation) -> float:
        """The feedback score's sample at one step (its rms is the score)."""
        raise NotImplementedError

    # ------------------------------------------------------ replay, analysis
    @abstractmethod
    def replay(self, log, spec, out_dir: Path | None = None, **options):
        """Re-run a log's recorded inputs; a result with ``to_dict()``, ``lines()``,
        ``checkable``, ``reproduced()``, ``mismatch()``, ``check_passed()``, and
        ``max_difference`` with the ``tolerance`` (and its ``tolerance_unit``) that
        ``reproduced()`` applies to it."""
        raise NotImplementedError

    @abstractmethod
    def analyze(self, log, spec, key: str, options):
        """An analysis result with ``kind``, ``key``, ``notes``, ``to_dict(arrays)``."""
        raise NotImplementedError

    def describe(self, d: dict) -> str:
        """One line of ``analyze`` output from the analysis's ``to_dict(arrays=False)``."""
        return f"{d.get('key')}: {self.name} trial"

    def study_summary(self, analyses: list) -> str:
        """Text ``analyze`` prints after the trial lines (e.g. a comparison table)."""
        return ""

    @abstractmethod
    def report_page(self, analysis, folder: Path) -> Path:
        raise NotImplementedError

    def report_section(self, analyses: list, pages: list[Path], folder: Path) -> str:
        """This kind's HTML section of the study page."""
        return ""

    def nmea_feed(self, spec, columns: tuple[str, ...], settings):
        """The experiments.nmea feed that turns this kind's log rows into NMEA
        sentences, or None when the kind sends none."""
        return None

    def catalogue_fields(self, spec) -> dict:
        """``ship``, ``sea`` and the kind's :attr:`catalogue_columns` of the catalogue row
        (None where there is none)."""
        return {"ship": None, "sea": None}
