"""Clean interrupts: SIGINT and SIGTERM stop the program promptly, with one line and exit 130 / 143.

Two things stand in the way of Python's default behaviour (a KeyboardInterrupt
traceback for SIGINT, instant death for SIGTERM):

* IPOPT runs inside CasADi's C++ code. CasADi polls Python's signal state
  between iterations, turns a pending KeyboardInterrupt into the warning
  ``KeyboardInterruptException`` and returns ``NonIpopt_Exception_Thrown``, and
  the caller (the multi-start) then carries on with its next start.
* SIGTERM kills the process between a temporary file's creation and its
  rename, leaving ``.NAME.XXXX.tmp`` files behind.

:func:`handle_interrupts` installs one handler for both signals that records
the signal and raises :class:`Interrupted` (a BaseException, so no
``except Exception`` swallows it; :func:`planner.io.atomic_write` removes its
temporary file on the way out). Code that calls into native solvers calls
:func:`check` after each call, which raises :class:`Interrupted` again if the
signal was swallowed there (or wraps the call in :func:`native_call`). Outside :func:`handle_interrupts` (a notebook, a
batch worker thread) nothing is installed and :func:`check` does nothing.
"""

from __future__ import annotations

import contextlib
import signal
import sys
import threading
from typing import Iterator

#: The signals handled, and the exit status of each (128 + signal number, as a shell reports it).
SIGNALS = (signal.SIGINT, signal.SIGTERM)

_pending: int | None = None
_installed = False
_depth = 0  # nesting of deferred() sections
_held = False  # a signal arrived inside a deferred() section and is still to be raised


class Interrupted(BaseException):
    """The program was asked to stop by SIGINT or SIGTERM (``signum``)."""

    def __init__(self, signum: int):
        self.signum = int(signum)
        super().__init__(f"interrupted by {signal.Signals(self.signum).name}")

    @property
    def exit_status(self) -> int:
        """128 + the signal number: 130 for SIGINT, 143 for SIGTERM."""
        return 128 + self.signum


def _handler(signum, frame) -> None:
    global _pending, _held
    _pending = signum
    if _depth:
        _held = True
        return
    raise Interrupted(signum)


@contextlib.contextmanager
def handle_interrupts(signals: tuple[int, ...] = SIGNALS) -> Iterator[None]:
    """Within the block, ``signals`` (SIGINT and SIGTERM) raise :class:`Interrupted` (main thread only).

    A batch's pool worker handles SIGTERM alone (how the pool ends it, on a
    timeout or an interrupt): it leaves SIGINT to the batch's own process.
    """
    global _pending, _held, _installed
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {s: signal.signal(s, _handler) for s in signals}
    _pending, _held, _installed = None, False, True
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _pending, _held, _installed = None, False, False


class _QuietAfterInterrupt:
    """sys.stderr that drops what is written once a signal is pending (CasADi's swallowed-interrupt warning)."""

    def __init__(self, stream):
        self._stream = stream

    def write(self, text: str) -> int:
        return len(text) if _pending is not None else self._stream.write(text)

    def __getattr__(self, name):
        return getattr(self._stream, name)


@contextlib.contextmanager
def native_call() -> Iterator[None]:
    """Around a call into CasADi / IPOPT: stop after it if a signal arrived during it, without CasADi's warning.

    CasADi polls Python's signals during IPOPT's iterations, and on our
    :class:`Interrupted` ends the run and prints ``WARNING("KeyboardInterruptException")``
    on ``sys.stderr``: under :func:`handle_interrupts` that line is dropped and
    :class:`Interrupted` raised again when the call returns.
    """
    if not _installed or threading.current_thread() is not threading.main_thread():
        yield  # the handlers run in the main thread only; other threads leave sys.stderr alone
        return
    real = sys.stderr
    sys.stderr = _QuietAfterInterrupt(real)
    try:
        yield
    finally:
        sys.stderr = real
    check()


def pending() -> int | None:
    """The signal number that arrived under :func:`handle_interrupts` and is not yet handled, else None."""
    return _pending


def check() -> None:
    """Raise :class:`Interrupted` if a signal arrived (and native code swallowed it) since the handlers went in."""
    if _pending is not None:
        raise Interrupted(_pending)


@contextlib.contextmanager
def deferred() -> Iterator[None]:
    """Hold :class:`Interrupted` back for a short critical section; raised when the section ends.

    Used around a temporary file's creation and removal, so that a signal can
    never leave one behind unrecorded.
    """
    global _depth, _held
    if threading.current_thread() is not threading.main_thread():
        yield  # the handler runs in the main thread: only its sections need holding back
        return
    _depth += 1
    try:
        yield
    finally:
        _depth -= 1
        if _depth == 0 and _held:
            _held = False
            raise Interrupted(_pending)


__all__ = ["SIGNALS", "Interrupted", "handle_interrupts", "native_call", "check", "deferred"]
