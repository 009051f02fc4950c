"""trenchplan planner: specs, schedule NLPs, routes, batch solving, results, plots and the CLI.

Uses :mod:`dynamics`; :mod:`dynamics` never imports :mod:`planner`.
"""
