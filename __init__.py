"""shiphandling: a human-in-the-loop ship handling simulator after K. Hasegawa (1982).

The repository's top-level folders are the subpackages of this one package:
``shiphandling.sim`` (physics), ``shiphandling.shipdata`` (ship and sea data),
``shiphandling.specs`` (typed trial specs), ``shiphandling.analysis``,
``shiphandling.experiments`` (logs, trials, studies), ``shiphandling.ui`` (the pygame
station), ``shiphandling.cli`` and ``shiphandling.main`` (the command line). Installed,
only the name ``shiphandling`` is claimed in site-packages, so a researcher's own
``analysis.py`` beside a notebook does not hide the project's ``analysis``.
"""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("shiphandling")
except _metadata.PackageNotFoundError:          # run from a checkout that is not installed
    __version__ = "unknown"
