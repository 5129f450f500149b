"""Atomic output files: every file the toolkit writes appears complete or not at all.

A file is written to a temporary name in its own directory and then renamed over the target
(:func:`os.replace`, atomic on POSIX and Windows within one file system). A crash, a
``kill -9`` or a second process writing the same path therefore never leaves a truncated or
interleaved file: a reader sees the old file or a whole new one.

    with atomic_path("out/fig.png") as tmp:   # any writer that takes a path
        fig.savefig(tmp)
    atomic_write_text("out/table.md", text)
    atomic_write_bytes("out/x.bin", data)

:func:`check_writable` tests an output directory before a long computation starts, so a run
does not lose its results to a ``PermissionError`` at the end.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from crane_env.errors import ConfigError


def temp_path(path: str | Path) -> Path:
    """A fresh temporary name beside ``path`` with the same suffix (so that writers that pick
    a format or append an extension from the suffix, such as ``savefig``, ``np.savez`` or
    SB3's ``save``, keep the name as given)."""
    path = Path(path)
    return path.with_name(f".{path.stem}.{secrets.token_hex(4)}.tmp{path.suffix}")


@contextlib.contextmanager
def atomic_path(path: str | Path, *, mkdir: bool = True) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on a clean exit, rename it over ``path``.

    On an exception the temporary file is removed and ``path`` is left as it was. ``mkdir``:
    create the parent directories first.
    """
    path = Path(path)
    if mkdir:
        path.parent.mkdir(parents=True, exist_ok=True)
    tmp = temp_path(path)
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"the writer did not create {tmp} (for {path})")
        _fsync(tmp)
        os.replace(tmp, path)
    finally:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()


@contextlib.contextmanager
def atomic_dir(directory: str | Path) -> Iterator[Path]:
    """Yield a temporary directory inside ``directory``; on a clean exit, move every file
    written there to the same name in ``directory`` (each with :func:`os.replace`). For writers
    that produce several files from one call and take a directory or a stem."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".tmp-", dir=directory))
    try:
        yield tmp
        for f in sorted(tmp.rglob("*")):
            if f.is_file():
                dest = directory / f.relative_to(tmp)
                dest.parent.mkdir(parents=True, exist_ok=True)
                os.replace(f, dest)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def _fsync(path: Path) -> None:
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_bytes(data)
    return path


def atomic_write_text(path: str | Path, text: str, encoding: str = "utf-8") -> Path:
    """Write ``text`` to ``path`` atomically; returns the path."""
    return atomic_write_bytes(path, text.encode(encoding))


def file_sha256(path: str | Path) -> str:
    """The SHA-256 digest of the file at ``path`` (hex): what a run records of a file it
    depends on, to refuse another one later."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def check_writable(directory: str | Path, what: str = "--out") -> Path:
    """Create ``directory`` if needed and check that a file can be created in it; raise
    :class:`~crane_env.ConfigError` naming ``what`` and the reason otherwise."""
    directory = Path(directory)
    if directory.exists() and not directory.is_dir():
        raise ConfigError(what, f"{directory} exists and is not a directory")
    try:
        directory.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-test-", dir=directory)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise ConfigError(what, f"cannot write to {directory}: "
                                f"{exc.strerror or exc}") from None
    return directory


def numbered_dir(base: str | Path) -> Path:
    """``base`` if it does not exist yet, else the first free ``base_2``, ``base_3``... (the
    directory is created, so two runs started at once never share one)."""
    base = Path(base)
    base.parent.mkdir(parents=True, exist_ok=True)
    k = 1
    while True:
        cand = base if k == 1 else base.with_name(f"{base.name}_{k}")
        try:
            cand.mkdir()
            return cand
        except FileExistsError:
            k += 1


__all__ = ["atomic_dir", "atomic_path", "atomic_write_bytes", "atomic_write_text", "file_sha256",
           "check_writable", "numbered_dir", "temp_path"]
