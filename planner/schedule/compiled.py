"""casadi.Functions compiled to C shared libraries, cached on disk (opt-in: ``solver.compile``).

:func:`compiled` generates the C source of a Function (``casadi.CodeGenerator``),
compiles it with the system C compiler (:data:`FLAGS`) into a shared library and loads
it back with ``casadi.external``: the same expression graph evaluated as straight-line
C instead of by the SX virtual machine (the 55 k-instruction station Hessian of the
schedule NLP, mapped over 100 stations: ~10x faster for ~4 s of compiling once;
docs/solver.md, "The iterations of a ramp").

The library is cached under :func:`cache_dir` as ``<sha256>.so``, the digest over the
generated source, the compiler command and flags and the casadi version, so a
changed expression, compiler or casadi never loads a stale library. It is written to
a temporary file in the cache directory and renamed into place, so processes
compiling the same Function at once (batch workers) never load a half-written one.

Without a C compiler, or if compiling or loading fails, :func:`compiled` returns the
Function itself (the SX virtual machine: same numbers, slower) after one logged
warning per process and reason -- never a traceback, never a different result.
"""

from __future__ import annotations

import hashlib
import logging
import os
import shutil
import subprocess
import tempfile
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import casadi as ca

#: Compiler flags. -Og: the generated Functions are long straight-line code on which -O1's passes cost
#: far more than they gain (55 k-instruction station Hessian, 100 calls: -O0 1.7 s to compile, 4.4 ms;
#: -Og 4 s, 2.0 ms; -O1 28-40 s, 2.1 ms; the SX virtual machine 21 ms). -ffp-contract=off: no fused
#: multiply-adds where the target has them, so the C does the SX graph's operations, rounded alike.
FLAGS = ("-Og", "-ffp-contract=off", "-fPIC", "-shared")
#: The environment variable that names the cache directory (default ~/.cache/trenchplan).
CACHE_ENV = "TRENCHPLAN_CACHE"

_warned: set[str] = set()
_log = logging.getLogger(__name__)


def cache_dir() -> Path:
    """Where compiled libraries are kept: $TRENCHPLAN_CACHE, else $XDG_CACHE_HOME/trenchplan or ~/.cache/trenchplan."""
    env = os.environ.get(CACHE_ENV)
    if env:
        return Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "trenchplan"


def compiler() -> str | None:
    """The C compiler's path: $CC if set, else the first of cc, gcc, clang on PATH (None if none)."""
    for name in ([os.environ["CC"]] if os.environ.get("CC") else []) + ["cc", "gcc", "clang"]:
        path = shutil.which(name)
        if path:
            return path
    return None


def _warn(reason: str) -> None:
    """One warning per reason and process: compiled Functions fall back to the SX virtual machine."""
    if reason not in _warned:
        _warned.add(reason)
        _log.warning("solver.compile: %s; using the uncompiled functions (same results, slower)", reason)


def _source(f: ca.Function, reverse: bool = False) -> str:
    """The C source of ``f`` (entry points named as ``f``), generated in a temporary directory.

    ``reverse``: with its first-order reverse derivative ``adj1_<name>``; casadi.external finds it by
    that name, so the loaded Function can be differentiated once in reverse mode.
    """
    with tempfile.TemporaryDirectory() as tmp:
        cg = ca.CodeGenerator(f"{f.name()}.c", {"with_header": False})
        cg.add(f)
        if reverse:
            cg.add(f.reverse(1))
        cg.generate(tmp + os.sep)
        return (Path(tmp) / f"{f.name()}.c").read_text()


def library_path(f: ca.Function, cc: str, directory: Path | None = None, reverse: bool = False) -> tuple[Path, str]:
    """(cache path of ``f``'s library, its C source): the file name is the sha256 of source, compiler, flags, casadi."""
    src = _source(f, reverse)
    digest = hashlib.sha256("\0".join([src, cc, *FLAGS, ca.__version__]).encode()).hexdigest()
    return (directory or cache_dir()) / f"{digest}.so", src


def _build(path: Path, src: str, cc: str) -> None:
    """Compile ``src`` into ``path`` via temporary files in the same directory and an atomic rename."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, c_file = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".c")
    so_file = c_file[:-2] + ".so"
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(src)
        proc = subprocess.run([cc, *FLAGS, c_file, "-o", so_file, "-lm"], capture_output=True, text=True)
        if proc.returncode != 0:
            first = (proc.stderr.strip().splitlines() or [f"exit code {proc.returncode}"])[0]
            raise RuntimeError(f"{Path(cc).name} failed: {first}")
        os.replace(so_file, path)
    finally:
        for tmp in (c_file, so_file):
            try:
                os.unlink(tmp)
            except FileNotFoundError:
                pass


def compiled(f: ca.Function, directory: Path | None = None, reverse: bool = False) -> ca.Function:
    """``f`` as a compiled C library loaded with ``casadi.external`` (built once, then cached), else ``f``.

    ``directory``: the cache directory (default :func:`cache_dir`). ``reverse``: the library also
    holds ``f``'s first-order reverse derivative (else the loaded Function has no derivatives).
    The returned Function has ``f``'s name, inputs and outputs and gives the same values (the
    same operations in the same order, in C doubles).
    """
    return compile_all({f.name(): f}, directory, reverse=(f.name(),) if reverse else ())[f.name()]


def compile_all(fns: dict[str, ca.Function], directory: Path | None = None,
                reverse: tuple[str, ...] = ()) -> dict[str, ca.Function]:
    """:func:`compiled` of each Function (``reverse``: the keys compiled with their reverse derivative),
    the missing libraries compiled in parallel (one compiler process per Function)."""
    cc = compiler()
    if cc is None:
        _warn("no C compiler found (set CC or install cc/gcc/clang)")
        return dict(fns)
    try:
        paths = {k: library_path(f, cc, directory, k in reverse) for k, f in fns.items()}
    except (OSError, RuntimeError) as exc:  # code generation itself: should not fail, but never a traceback
        _warn(f"code generation failed ({exc})")
        return dict(fns)
    todo = {k: v for k, v in paths.items() if not v[0].exists()}

    def build(item):
        k, (path, src) = item
        try:
            _build(path, src, cc)
            return k, None
        except (OSError, RuntimeError, subprocess.SubprocessError) as exc:
            return k, str(exc).splitlines()[0] if str(exc) else type(exc).__name__

    with ThreadPoolExecutor(max_workers=max(len(todo), 1)) as pool:
        failed = {k: msg for k, msg in pool.map(build, todo.items()) if msg is not None}
    out = {}
    for k, f in fns.items():
        if k in failed:
            _warn(f"compiling {f.name()} failed ({failed[k]})")
            out[k] = f
            continue
        try:
            out[k] = ca.external(f.name(), str(paths[k][0]))
        except RuntimeError as exc:
            _warn(f"loading {paths[k][0]} failed ({str(exc).strip().splitlines()[-1] if str(exc).strip() else exc})")
            out[k] = f
    return out


__all__ = ["FLAGS", "CACHE_ENV", "cache_dir", "compiler", "library_path", "compiled", "compile_all"]
