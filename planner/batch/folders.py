"""What a run does to the folders of its problems: set an earlier answer aside, attempts and staging, the lock.

A problem solved again starts from a folder holding none of an earlier attempt's files
(:func:`set_aside`). A Dask attempt commits through a token file (:func:`take`, :func:`commit`):
of its worker and the client exactly one writes the outcome. One run at a time holds
``DIR/.batch.lock`` (:func:`run_lock`). The protocol: docs/batch.md, "Folders".
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import socket
from pathlib import Path

from planner.errors import BatchError
from planner.interrupts import deferred
from planner.io import remove_file
from planner.batch.records import RECORD, Job, write_record


#: A Dask attempt: its token file in DIR/<name>/ (``.attempt-<run id>``), and the suffix of the
#: staging folder DIR/.<name>.<run id>.XXXX.part/ its worker writes into.
ATTEMPT_PREFIX = ".attempt-"

STAGE_SUFFIX = ".part"

#: A run's id (in its tokens' and staging folders' names): 8 hex digits.
RUN_ID = re.compile(r"[0-9a-f]{8}")

#: Where an earlier answer of a problem solved again goes: DIR/<name>/previous/ (:func:`set_aside`).
PREVIOUS = "previous"

#: Held in DIR by the run using it (:func:`run_lock`): host and pid.
LOCK_FILE = ".batch.lock"



def clear_stale_attempts(jobs: list[Job]) -> None:
    """Withdraw and remove what earlier runs' attempts left for ``jobs``; call before this run makes any.

    A run whose client was killed leaves its tokens (``DIR/<name>/.attempt-<run id>``),
    and a worker killed by SIGKILL (or a machine that went down) its staging folder
    ``DIR/.<name>.<run id>.XXXX.part/``. Called at the start of a run, every token
    and staging folder of these problems is an earlier run's (this run makes its
    own only when it sends a problem), so none is a live attempt of this run: the
    tokens are removed first (a worker of that run still solving then discards its
    files instead of committing them), then the staging folders. A late finisher
    of an earlier run may still be writing into its folder (its token is gone): it
    discards its files all the same, and its own clean-up removes what it writes
    after. Other problems' tokens and staging folders in ``DIR`` are left alone.
    """
    folders = {Path(job.out) for job in jobs}
    for out in folders:
        for token in out.glob(f"{ATTEMPT_PREFIX}*"):
            take_token(token)
    for parent in {out.parent for out in folders}:
        try:
            entries = [p for p in parent.iterdir() if p.name.startswith(".") and p.name.endswith(STAGE_SUFFIX)]
        except (FileNotFoundError, NotADirectoryError):
            continue
        for stage in entries:
            parts = stage.name[1:-len(STAGE_SUFFIX)].rsplit(".", 2)  # <name>, <run id>, XXXX
            if len(parts) == 3 and RUN_ID.fullmatch(parts[1]) and parent / parts[0] in folders and stage.is_dir():
                shutil.rmtree(stage, ignore_errors=True)



def take_token(token: Path) -> bool:
    """Remove an attempt's token: True for the one caller that removed it (worker or client), False for the other.

    The unlink is atomic on a POSIX file system (and on NFS): of a worker
    committing its files and the client recording a timeout, exactly one goes ahead.
    """
    try:
        os.unlink(token)
    except FileNotFoundError:
        return False
    return True



def commit_stage(rec: dict, job: Job, stage: Path) -> dict:
    """Move a staged problem's files into ``job.out`` (result.json last of them), then write its record."""
    out = Path(job.out)
    remove_file(out / RECORD)  # the old record and answer go first: the folder reads "not done" until the end
    remove_file(out / "result.json")
    for f in sorted(stage.iterdir(), key=lambda f: f.name == "result.json"):
        os.replace(f, out / f.name)
    return write_record(rec, job)



def set_aside(job: Job) -> None:
    """Before ``job`` is solved again: an earlier attempt's files leave ``DIR/<name>/`` (the client does it).

    Whatever the new attempt ends in, the folder then shows only its own files
    (an ``error`` / ``timeout`` record never sits beside the result of an
    earlier spec or run). An earlier answer (a ``result.json`` and everything
    beside it, its ``batch.json`` too) is moved into ``DIR/<name>/previous/``,
    replacing the one an earlier set-aside put there; the files of an attempt
    that gave no answer (an ``error`` / ``timeout`` record, a ``schedule.csv``
    written before a failure) are removed, so they never displace an answer
    from previous/. Kept in place: the job's own spec file (a sweep point's
    spec.yaml), previous/ and hidden entries (attempt tokens, temporary files).
    """
    out, entries = Path(job.out), attempt_files(job)
    if not entries:
        return
    with deferred():  # moved or removed as a whole: an interrupt does not split an answer
        if (out / "result.json").is_file():
            prev = out / PREVIOUS
            shutil.rmtree(prev, ignore_errors=True)
            prev.mkdir()
            for p in sorted(entries, key=lambda p: p.name != "result.json"):  # the folder stops claiming it first
                os.replace(p, prev / p.name)
        else:
            remove_entries(entries)



def attempt_files(job: Job) -> list[Path]:
    """The attempt's files in ``DIR/<name>/``: all but the job's own spec file, previous/ and hidden entries."""
    out, spec = Path(job.out), Path(job.spec).absolute()
    try:
        return [p for p in out.iterdir() if not p.name.startswith(".") and p.name != PREVIOUS and p.absolute() != spec]
    except (FileNotFoundError, NotADirectoryError):
        return []



def remove_entries(entries: list[Path]) -> None:
    with deferred():
        for p in entries:
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p, ignore_errors=True)
            else:
                remove_file(p)



@contextlib.contextmanager
def run_lock(out: Path):
    """Hold ``DIR/.batch.lock`` (host and pid of this run) while the run uses ``DIR``.

    Two runs over one ``DIR`` would withdraw each other's attempts
    (:func:`clear_stale_attempts`) and write the same records, so a second run is
    refused with one line naming the holder. A lock left by a run of this host
    that is no longer alive is taken over; one from another host (a shared file
    system) is not judged: the line says to remove it if that run is gone.
    """
    out.mkdir(parents=True, exist_ok=True)
    path = out / LOCK_FILE
    me = f"{socket.gethostname()} {os.getpid()}"
    for _ in range(3):
        try:
            fd = os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            try:
                holder = path.read_text().strip()
            except FileNotFoundError:
                continue  # released meanwhile
            host, _, pid = holder.partition(" ")
            if host == socket.gethostname() and pid.isdigit() and not _alive(int(pid)):
                path.unlink(missing_ok=True)  # its run is gone
                continue
            raise BatchError(f"trenchplan batch: --out {out}: another batch run (host {host}, pid {pid}) is "
                             f"using it; wait for it to end, or remove {path} if that run is gone") from None
        with os.fdopen(fd, "w") as f:
            f.write(me + "\n")
        break
    else:
        raise BatchError(f"trenchplan batch: --out {out}: could not take {path}")
    try:
        yield
    finally:
        with contextlib.suppress(OSError):
            if path.read_text().strip() == me:
                path.unlink()



def _alive(pid: int) -> bool:
    """True if a process ``pid`` exists on this host (signal 0)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # it exists, owned by someone else
    return True


__all__ = ["ATTEMPT_PREFIX", "STAGE_SUFFIX", "RUN_ID", "PREVIOUS", "LOCK_FILE", "clear_stale_attempts",
           "set_aside", "run_lock", "take_token", "commit_stage", "attempt_files", "remove_entries"]
