"""trenchplan planner: specs, schedule NLPs, exact verification, results, plots and the CLI.

Uses :mod:`dynamics`; :mod:`dynamics` never imports :mod:`planner`.
"""
