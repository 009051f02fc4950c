"""The one place trenchplan's version is written (pyproject.toml reads it; ``trenchplan --version`` prints it)."""

__version__ = "0.2.0"
