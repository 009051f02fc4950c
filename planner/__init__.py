"""trenchplan planner: specs, schedule NLPs, exact verification, results, plots and the CLI.

Uses :mod:`dynamics`; :mod:`dynamics` never imports :mod:`planner`.
"""

from ._version import __version__

__all__ = ["__version__"]
