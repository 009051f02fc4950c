"""File input and output: bounded reads of every input file, atomic writes of every output.

Input: every file trenchplan reads (specs, sweeps, soil and wheel files, result.json,
terrain.npz, trials CSV, batch records) goes through :func:`read_input` (or
:func:`open_input`), which takes a regular file of at most the size of its kind
(:data:`INPUT_KINDS`; docs/cli.md, "Files read") and turns every other case (missing, a
folder, a FIFO, a device, a /proc file, too large, unreadable, not UTF-8) into one line of
the kind's :class:`~planner.errors.InputError`: nothing reads without end or raises OSError.

Output: write to a temporary file in the same folder, then rename.
Nothing is half-written: a reader sees the old file or the new one, never a
partial one, even if the process dies mid-write, and no temporary file is left
behind on an error or an interrupt (SIGINT / SIGTERM under
:func:`planner.interrupts.handle_interrupts`). :func:`check_output_dir` and
:func:`check_output_file` check an output place before any work is done.
"""

from __future__ import annotations

import json
import os
import stat
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, BinaryIO, Callable

from planner.errors import (BatchError, CalibrationInputError, InputError, OutputPathError, ResultFileError,
                            SoilFileError, SpecError, WheelFileError)
from planner.interrupts import deferred

KiB, MiB, GiB = 1 << 10, 1 << 20, 1 << 30


@dataclass(frozen=True)
class InputKind:
    """A kind of input file: its name in messages, its largest size [bytes] and the error it raises."""

    label: str
    limit: int
    error: type[InputError]


#: Every kind of file trenchplan reads, with the largest size it takes (docs/cli.md, "Files read").
#: The terrain's bound holds the largest a task writes: 4e6 nodes (planner.tasks.spec.MAX_SITE_NODES)
#: of float64 for z, z0 and up to 200 pass snapshots, 6.5 GB (tests/test_io.py checks it).
INPUT_KINDS: dict[str, InputKind] = {
    "spec": InputKind("spec file", 4 * MiB, SpecError),  # single-pass, task and sweep specs
    "soil": InputKind("soil file", 64 * KiB, SoilFileError),
    "wheel": InputKind("wheel file", 64 * KiB, WheelFileError),
    "result": InputKind("result file", 256 * MiB, ResultFileError),
    "terrain": InputKind("terrain file", 8 * GiB, ResultFileError),
    "trials": InputKind("trials file", 16 * MiB, CalibrationInputError),
    "record": InputKind("batch record", 1 * MiB, BatchError),
}


def _size(n: int) -> str:
    for unit, scale in (("GiB", GiB), ("MiB", MiB), ("KiB", KiB)):
        if n >= scale:
            return f"{n / scale:.3g} {unit}"
    return f"{n} bytes"


def _not_regular(mode: int) -> str:
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISFIFO(mode):
        return "a FIFO (named pipe)"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    if stat.S_ISSOCK(mode):
        return "a socket"
    return "not a regular file"


def _pseudo_devices() -> set[int]:
    """The devices of /proc and /sys: their files look regular, but have no size and may read without end."""
    out = set()
    for root in ("/proc", "/sys"):
        try:
            out.add(os.stat(root).st_dev)
        except OSError:
            pass
    return out


def open_input(path: str | os.PathLike, kind: str) -> BinaryIO:
    """``path`` opened for reading in binary, checked to be a regular file of at most its kind's size.

    Raises the kind's error (:data:`INPUT_KINDS`) with one line naming the file: no such
    file, a folder, a FIFO, a device, a /proc or /sys file, larger than the limit, or
    unreadable. A FIFO is opened without waiting for a writer, so nothing blocks here.
    """
    k = INPUT_KINDS[kind]
    name = os.fspath(path)

    def fail(reason: str) -> InputError:
        return k.error(f"{name}: {reason}")

    fd = None
    try:
        try:
            st = os.stat(path)  # before opening: a device is refused without being opened
            if stat.S_ISREG(st.st_mode):
                fd = os.open(path, os.O_RDONLY | os.O_NONBLOCK | getattr(os, "O_NOCTTY", 0))
                st = os.fstat(fd)  # what was opened (a path swapped in between is caught here)
        except (FileNotFoundError, NotADirectoryError):
            raise fail(f"no such {k.label}") from None
        except OSError as exc:
            raise fail(f"cannot read this {k.label}: {exc.strerror or exc.__class__.__name__}") from None
        except ValueError:  # a NUL byte in the name
            raise fail(f"no such {k.label}") from None
        if not stat.S_ISREG(st.st_mode):
            raise fail(f"{_not_regular(st.st_mode)}: allowed a regular file (a {k.label})")
        if st.st_dev in _pseudo_devices():
            raise fail(f"a /proc or /sys file: allowed a regular file (a {k.label})")
        if st.st_size > k.limit:
            raise fail(f"{_size(st.st_size)}: allowed a {k.label} of at most {_size(k.limit)}")
        f = os.fdopen(fd, "rb")
        fd = None
        return f
    finally:
        if fd is not None:
            os.close(fd)


def read_input(path: str | os.PathLike, kind: str) -> bytes:
    """The bytes of ``path`` (:func:`open_input`'s checks); at most the kind's limit is ever read."""
    k = INPUT_KINDS[kind]
    with open_input(path, kind) as f:
        try:
            data = f.read(k.limit + 1)  # a file that grew since its size was checked stops here
        except OSError as exc:
            raise k.error(f"{os.fspath(path)}: cannot read this {k.label}: "
                          f"{exc.strerror or exc.__class__.__name__}") from None
    if len(data) > k.limit:
        raise k.error(f"{os.fspath(path)}: more than {_size(k.limit)}: allowed a {k.label} of at most "
                      f"{_size(k.limit)}")
    return data


def read_input_text(path: str | os.PathLike, kind: str) -> str:
    """The UTF-8 text of ``path`` (:func:`read_input`); text that is not UTF-8 is one line of the kind's error."""
    data = read_input(path, kind)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        k = INPUT_KINDS[kind]
        raise k.error(f"{os.fspath(path)}: not UTF-8 text (byte {exc.start}): allowed a {k.label} "
                      f"in UTF-8") from None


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


__all__ = ["INPUT_KINDS", "InputKind", "open_input", "read_input", "read_input_text", "OutputPathError", "atomic_write", "atomic_write_text", "atomic_write_json", "atomic_savefig",
           "remove_file", "check_output_dir", "check_output_file"]
