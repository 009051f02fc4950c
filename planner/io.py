"""Atomic file output: write to a temporary file in the same folder, then rename.

Nothing is half-written: a reader sees the old file or the new one, never a
partial one, even if the process dies mid-write, and no temporary file is left
behind on an error or an interrupt (SIGINT / SIGTERM under
:func:`planner.interrupts.handle_interrupts`). :func:`check_output_dir` and
:func:`check_output_file` check an output place before any work is done.
"""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any, Callable

from planner.errors import OutputPathError
from planner.interrupts import deferred


def atomic_write(path: str | os.PathLike, write: Callable[[Any], None], mode: str = "w") -> Path:
    """Call ``write(fileobj)`` on a temporary file beside ``path``, then rename it onto ``path``."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = None
    try:
        with deferred():  # an interrupt cannot fall between the file's creation and ``tmp``
            fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; outputs get the usual mode
        with os.fdopen(fd, mode) as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        with deferred():  # renamed, or still there to remove below: never both gone and unrecorded
            os.replace(tmp, path)
            tmp = None
    except BaseException:
        if tmp is not None:
            with deferred():
                try:
                    os.unlink(tmp)
                except FileNotFoundError:
                    pass
        raise
    return path


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    return atomic_write(path, lambda f: f.write(text))


def atomic_write_json(path: str | os.PathLike, obj: Any) -> Path:
    return atomic_write_text(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def atomic_savefig(fig, path: str | os.PathLike, **kw) -> Path:
    """Save a matplotlib figure atomically (format from the final suffix)."""
    fmt = Path(path).suffix.lstrip(".") or "png"
    kw.setdefault("dpi", 120)
    kw.setdefault("bbox_inches", "tight")
    return atomic_write(path, lambda f: fig.savefig(f, format=fmt, **kw), mode="wb")


def remove_file(path: str | os.PathLike) -> None:
    """Remove ``path`` if it exists (e.g. a stale result.json before its folder is rewritten)."""
    with deferred():
        try:
            os.unlink(path)
        except FileNotFoundError:
            pass


def check_output_dir(path: str | os.PathLike, field: str = "--out") -> Path:
    """``path`` as an output folder: an existing writable folder, or one that can be created.

    Raises :class:`OutputPathError` (one line naming ``field``) for an empty
    name, an existing file or device, a path under a file, or a place that
    cannot be written. Creates nothing.
    """
    text = os.fspath(path)
    if not str(text).strip():
        raise OutputPathError(f"{field} = '': expected a folder name")
    p = Path(path)
    if p.exists() and not p.is_dir():
        raise OutputPathError(f"{field} = {text}: exists and is not a folder")
    _check_writable_ancestor(p, text, field)
    return p


def check_output_file(path: str | os.PathLike, field: str = "--out",
                      suffixes: tuple[str, ...] = (".png",)) -> Path:
    """``path`` as an output file with one of ``suffixes``, in a folder that can be written.

    An existing regular file is replaced (atomically); a folder, a device or a
    path under a file is refused with :class:`OutputPathError`. Creates nothing.
    """
    text = os.fspath(path)
    p = Path(path)
    if not str(text).strip() or not p.name:
        raise OutputPathError(f"{field} = '{text}': expected a file name ending in {' or '.join(suffixes)}")
    if p.suffix.lower() not in suffixes:
        raise OutputPathError(f"{field} = {text}: allowed file types {', '.join(suffixes)}")
    if p.exists() and not p.is_file():
        raise OutputPathError(f"{field} = {text}: exists and is not a regular file")
    _check_writable_ancestor(p.parent, text, field)
    return p


def _check_writable_ancestor(p: Path, text: str, field: str) -> None:
    """The nearest existing ancestor of ``p`` (or ``p``) is a folder a file can be created in."""
    anc = Path(os.path.abspath(p))
    while not anc.exists() and anc != anc.parent:
        anc = anc.parent
    if not anc.is_dir():
        raise OutputPathError(f"{field} = {text}: {anc} is not a folder")
    try:  # the real test: permissions, read-only file systems, root's privileges
        with deferred(), tempfile.TemporaryFile(dir=anc):
            pass
    except OSError:
        raise OutputPathError(f"{field} = {text}: cannot create a file in {anc}") from None


__all__ = ["OutputPathError", "atomic_write", "atomic_write_text", "atomic_write_json", "atomic_savefig",
           "remove_file", "check_output_dir", "check_output_file"]
