"""The one registry of trial kinds: course keeping, dynamic positioning, and any kind a
module registers (see experiments.kinds.base for what a kind owns).

Everything that depends on the kind of a trial asks here: :func:`kind_of` for a spec,
:func:`kind_of_meta` for a sidecar, :func:`get` for a protocol's ``kind``.

Kinds from elsewhere register themselves when their module is imported; the modules
named in the environment variable ``SHIPHANDLING_KINDS`` (comma-separated) and those
of the ``shiphandling.trial_kinds`` entry-point group are imported here, so every
command (and every batch worker) knows them.
"""

from __future__ import annotations

from .registry import (  # noqa: F401  (the package's API)
    DEFAULT_KIND,
    CheckedTrial,
    SpecContext,
    TrialKind,
    catalogue_columns,
    catalogue_fields,
    UnknownKind,
    get,
    kind_of,
    kind_of_meta,
    kinds,
    names,
    nmea_feed,
    register,
    score_columns,
    spec_from_dict,
    spec_from_meta,
)

__all__ = ["TrialKind", "SpecContext", "CheckedTrial", "register", "catalogue_columns", "catalogue_fields", "get", "kinds", "kind_of", "kind_of_meta",
           "nmea_feed",
           "names", "spec_from_meta", "spec_from_dict", "score_columns", "DEFAULT_KIND",
           "UnknownKind"]

PLUGIN_ENV = "SHIPHANDLING_KINDS"


def _load_plugins() -> None:
    import importlib
    import os
    from importlib.metadata import entry_points

    for name in filter(None, (m.strip() for m in os.environ.get(PLUGIN_ENV, "").split(","))):
        try:
            importlib.import_module(name)
        except ImportError as exc:
            raise UnknownKind(f"{PLUGIN_ENV}: cannot import trial-kind module {name!r} "
                              f"({exc})") from None
    for ep in entry_points(group="shiphandling.trial_kinds"):
        ep.load()


from . import course as _course  # noqa: E402,F401  (built-in kinds register themselves)
from . import dp as _dp  # noqa: E402,F401

_load_plugins()
