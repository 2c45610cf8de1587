"""The contract of a trial kind, checked (issue 30 item 4): :func:`check_kind` runs a
kind's ``example_trial`` through every step a trial of it goes through and names each
part of the contract (experiments.kinds.base.TrialKind) that does not hold. A new kind's
tests call it; the built-in kinds and the tests' toy kind pass it
(tests/test_trial_kinds.py).

The steps: the protocol builds a spec from the example (the kind's keys and defaults);
the spec survives its sidecar (``to_dict`` -> ``spec_from_dict``); a headless run through
experiments.trial_run writes a complete log with the kind's columns; ``replay``
reproduces it; ``analyze`` gives a result with the kind and key and a ``to_dict`` whose
scores fill the kind's catalogue columns; ``describe``, ``report_page``,
``report_section``, ``study_summary`` and ``catalogue_fields`` give what their callers
read; a kind with a batch key steps two trials together as it runs them alone.
"""

from __future__ import annotations

import math
from pathlib import Path

from .base import TrialKind

__all__ = ["check_kind"]


def _protocol(kind: TrialKind, folder: Path, trials: int = 1) -> Path:
    """A protocol of ``trials`` copies of the kind's example trial (each its own name)."""
    import json

    lines = ['[study]\nname = "conformance"\norder_seed = 1\n', '[[block]]\nname = "main"\n']
    for i in range(trials):
        table = dict(kind.example_trial, name=f"{kind.example_trial['name']}-{i + 1}")
        lines.append("[[block.trial]]\n" + f'kind = "{kind.name}"\n' + "".join(
            f"{k} = {json.dumps(v)}\n" for k, v in table.items()))
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{kind.name}-protocol.toml"
    path.write_text("\n".join(lines))
    return path


def check_kind(kind: TrialKind, folder: Path) -> list[str]:
    """What of the kind contract ``kind`` breaks, running its example trial in
    ``folder`` (empty when it conforms); the kind must be registered."""
    from shiphandling.analysis.helmsman.trial import AnalysisOptions

    from .. import kinds
    from ..protocol import load_protocol
    from ..trial_log import read_trial
    from ..trial_run import run_trial

    problems: list[str] = []
    if not isinstance(kind, TrialKind):
        return [f"{kind!r} is not a TrialKind"]
    if not kind.name or kinds.get(kind.name) is not kind:
        return [f"kind {kind.name!r} is not the one registered under its name"]
    if not isinstance(kind.example_trial, dict) or "name" not in kind.example_trial:
        return [f"kind {kind.name!r} has no example_trial (a protocol trial table with a name)"]
    unknown = set(kind.example_trial) - set(kind.protocol_keys) - {"name", "kind"}
    if unknown:
        problems.append(f"example_trial has keys outside protocol_keys: {sorted(unknown)}")
    if set(kind.protocol_defaults) - set(kind.protocol_keys):
        problems.append("protocol_defaults has keys outside protocol_keys: "
                        f"{sorted(set(kind.protocol_defaults) - set(kind.protocol_keys))}")
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    try:
        spec = load_protocol(_protocol(kind, folder)).trials_for("P001")[0]
    except ValueError as exc:                      # ProtocolError: the kind's own check
        return problems + [f"the protocol refuses the example trial: {exc}"]
    if kinds.kind_of(spec) is not kind:
        problems.append(f"the protocol built a spec of kind {spec.kind!r}")
    if kinds.spec_from_dict(spec.to_dict()) != spec:
        problems.append("the spec does not survive to_dict -> spec_from_dict (its sidecar)")
    fields = kind.catalogue_fields(spec)
    if not isinstance(fields, dict) or set(fields) != {"ship", "sea", *kind.catalogue_columns}:
        problems.append("catalogue_fields must give exactly ship, sea and the kind's "
                        f"catalogue_columns {sorted(kind.catalogue_columns)}")
    study = folder / "study"
    done = run_trial(spec, study)
    log = read_trial(Path(done["path"]))
    if done["status"] != "complete" or log.status != "complete":
        return problems + [f"the example trial did not complete: {done}"]
    if tuple(log.frame.columns) != tuple(kind.columns(spec)):
        problems.append("the log's columns are not kind.columns(spec)")
    replayed = kind.replay(log, spec)
    for attr in ("to_dict", "lines", "reproduced", "mismatch", "check_passed"):
        if not callable(getattr(replayed, attr, None)):
            problems.append(f"replay's result has no {attr}()")
    if callable(getattr(replayed, "reproduced", None)) and not replayed.reproduced():
        problems.append(f"replay does not reproduce its own log "
                        f"(max difference {getattr(replayed, 'max_difference', '?')})")
    a = kind.analyze(log, spec, spec.key, AnalysisOptions())
    if getattr(a, "kind", None) != kind.name or getattr(a, "key", None) != spec.key:
        problems.append("the analysis does not carry the kind's name and the trial's key")
    d = a.to_dict(arrays=False)
    missing = [c for c in kind.score_columns if c not in d]
    if missing:
        problems.append(f"the analysis's to_dict lacks the score columns {missing}")
    if not isinstance(kind.describe(d), str) or not kind.describe(d):
        problems.append("describe() gives no line")
    if not isinstance(kind.study_summary([a]), str):
        problems.append("study_summary() gives no text")
    page = kind.report_page(a, folder / "report" / "trial")
    if not Path(page).is_file():
        problems.append("report_page() wrote no page")
    elif not isinstance(kind.report_section([a], [Path(page)], folder / "report"), str):
        problems.append("report_section() gives no HTML")
    if kind.screen is not None and not isinstance(kind.screen, str):
        problems.append("screen must be a 'module:Class' string (ui imports it)")
    if kind.batch_key(spec) is not None:
        problems += _check_together(kind, folder, run_trial, read_trial)
    bad = [c for c in kind.score_columns if isinstance(d.get(c), float) and math.isinf(d[c])]
    if bad:
        problems.append(f"score columns are infinite: {bad}")
    return problems


def _check_together(kind, folder: Path, run_trial, read_trial) -> list[str]:
    """Two example trials stepped together (experiments.grouped) write the logs they
    write alone."""
    from ..grouped import run_group
    from ..protocol import load_protocol

    specs = load_protocol(_protocol(kind, folder / "two", trials=2)).trials_for("P001")
    if len({kind.batch_key(s) for s in specs}) != 1:
        return []                                  # they do not share a key: nothing to check
    together = run_group(specs, folder / "together")
    alone = [run_trial(s, folder / "alone") for s in specs]
    for t, a in zip(together, alone):
        if read_trial(Path(t["path"])).frame.to_csv() != read_trial(Path(a["path"])).frame.to_csv():
            return [f"stepped together, {t['key']} differs from the trial run alone"]
    return []
