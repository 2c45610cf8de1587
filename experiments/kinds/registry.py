"""The registry of trial kinds itself (register, look up, and what depends on it); the
package ``experiments.kinds`` re-exports it and registers the built-in kinds, which import
``register`` from here (not from the package, so that no import goes in a circle)."""

from __future__ import annotations

from .base import CheckedTrial, SpecContext, TrialKind

__all__ = ["TrialKind", "SpecContext", "CheckedTrial", "register", "catalogue_columns", "catalogue_fields", "get", "kinds", "kind_of", "kind_of_meta",
           "nmea_feed",
           "names", "spec_from_meta", "spec_from_dict", "score_columns", "DEFAULT_KIND",
           "UnknownKind"]

DEFAULT_KIND = "course"
"""The kind of a protocol trial without ``kind``, and of sidecars that predate kinds."""

_REGISTRY: dict[str, TrialKind] = {}


class UnknownKind(ValueError):
    """A protocol or sidecar names a kind nobody registered."""


def register(kind: TrialKind) -> TrialKind:
    """Add ``kind`` (replacing one of the same name); returns it."""
    if not kind.name:
        raise ValueError("a trial kind needs a name")
    _REGISTRY[kind.name] = kind
    return kind


def get(name: str) -> TrialKind:
    if name not in _REGISTRY:
        raise UnknownKind(f"unknown trial kind {name!r}; known: {', '.join(_REGISTRY)}")
    return _REGISTRY[name]


def kinds() -> list[TrialKind]:
    return list(_REGISTRY.values())


def names() -> list[str]:
    return list(_REGISTRY)


def kind_of(spec) -> TrialKind:
    """The kind of a typed spec."""
    return get(spec.kind)


def kind_of_meta(meta: dict) -> TrialKind:
    """The kind of a sidecar (older sidecars without one are course keeping)."""
    spec = meta.get("spec")
    kind = spec.get("kind", DEFAULT_KIND) if isinstance(spec, dict) else DEFAULT_KIND
    return get(kind)


def spec_from_dict(d: dict, format_version: int | None = None):
    """The typed spec of a ``spec`` dict (``to_dict()`` output, or a sidecar's of format
    ``format_version``; None: this version's)."""
    from ..trial_log import FORMAT_VERSION

    kind = get(d.get("kind", DEFAULT_KIND))
    return kind.spec_from_dict(d, FORMAT_VERSION if format_version is None else format_version)


def spec_from_meta(meta: dict):
    """The typed spec of a sidecar (the kind it names; its format version)."""
    if not isinstance(meta.get("spec"), dict):
        raise ValueError("the sidecar has no 'spec' object")
    return spec_from_dict(meta["spec"], int(meta.get("format_version", 1)))


def nmea_feed(spec, columns, settings):
    """The NMEA feed of ``spec``'s kind for rows of ``columns`` (None without settings,
    or when the kind sends no NMEA)."""
    if settings is None:
        return None
    return kind_of(spec).nmea_feed(spec, tuple(columns), settings)


def catalogue_columns() -> dict[str, str]:
    """Every registered kind's own catalogue columns (name -> SQL type), in registration
    order."""
    out: dict[str, str] = {}
    for k in _REGISTRY.values():
        out.update({c: t for c, t in k.catalogue_columns.items() if c not in out})
    return out


def catalogue_fields(spec) -> dict:
    """A spec's catalogue fields: ``ship``, ``sea`` and every kind's own column (None
    where the spec's kind has none), filled by its kind (TrialKind.catalogue_fields)."""
    return {"ship": None, "sea": None, **dict.fromkeys(catalogue_columns()),
            **kind_of(spec).catalogue_fields(spec)}


def score_columns() -> list[str]:
    """Every registered kind's catalogue score columns, in registration order."""
    out: list[str] = []
    for k in _REGISTRY.values():
        out += [c for c in k.score_columns if c not in out]
    return out
