"""Diagnostics through :mod:`logging`: the library logs, the command line (and its workers) shows.

Every module logs to ``logging.getLogger(__name__)``, so its records sit under the
``planner`` or ``dynamics`` logger: warnings (a fallback taken, e.g. ``solver.compile``
without a C compiler) and, when a caller asks for ``progress``, one INFO record per
step. A notebook user routes or silences them with the standard library
(``logging.getLogger("planner").setLevel(logging.ERROR)``, or
``logging.basicConfig(level=logging.INFO)`` to see progress). The CLI shows them on
stderr with :func:`to_stderr`, one line each: warnings by default, INFO with ``-v`` or a
command's ``--progress``, DEBUG with ``-vv``, errors only with ``-q``.
"""

from __future__ import annotations

import contextlib
import logging
import multiprocessing
import sys
from typing import Iterator

#: The loggers the command line shows (every record of the package is below one of them).
LOGGERS = ("planner", "dynamics")


class _Stderr(logging.Handler):
    """One line per record on the ``sys.stderr`` of the moment (a test's capture, the interrupt filter)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            stream = sys.stderr
            stream.write(self.format(record) + "\n")
            stream.flush()
        except Exception:  # noqa: BLE001 - logging's own contract: a failing handler never raises
            self.handleError(record)


class _Formatter(logging.Formatter):
    """Warnings and errors as ``trenchplan: warning: ...``; progress and debug records as they are."""

    def format(self, record: logging.LogRecord) -> str:
        text = record.getMessage()
        if record.levelno >= logging.WARNING:
            return f"trenchplan: {record.levelname.lower()}: {text}"
        return text


def _handler() -> logging.Handler:
    h = _Stderr()
    h.setFormatter(_Formatter())
    return h


@contextlib.contextmanager
def to_stderr(level: int = logging.WARNING) -> Iterator[None]:
    """Show the package's records of ``level`` and above on stderr while the block runs (the CLI's setting).

    The loggers' levels, handlers and propagation are restored afterwards, so that
    :func:`planner.cli.main` called again (tests, notebooks) does not stack handlers.
    """
    handler = _handler()
    saved = []
    for name in LOGGERS:
        logger = logging.getLogger(name)
        saved.append((logger, logger.level, logger.propagate))
        logger.addHandler(handler)
        logger.setLevel(level)
        logger.propagate = False  # the command line owns stderr: no second copy through the root logger
    try:
        yield
    finally:
        for logger, old_level, old_propagate in saved:
            logger.removeHandler(handler)
            logger.setLevel(old_level)
            logger.propagate = old_propagate


def worker_to_stderr(level: int) -> None:
    """In a worker process a batch started: show the package's records as the batch's command line does.

    Only in a child process (a local pool's or a Dask nanny's): a Dask worker thread inside the
    calling process leaves that process's logging as it is.
    """
    if multiprocessing.parent_process() is None:
        return
    handler = _handler()
    for name in LOGGERS:
        logger = logging.getLogger(name)
        logger.handlers = [h for h in logger.handlers if not isinstance(h, _Stderr)] + [handler]
        logger.setLevel(level)


def level() -> int:
    """The level the package's records are shown at now (that of the ``planner`` logger; WARNING if unset)."""
    return logging.getLogger("planner").getEffectiveLevel()


__all__ = ["LOGGERS", "to_stderr", "worker_to_stderr", "level"]
