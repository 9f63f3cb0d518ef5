"""Output files and folders written atomically, with the user's usual permissions.

Every file fosusp writes goes through :func:`atomic_open` (or :func:`atomic_write_text`,
:func:`atomic_write_bytes`, :func:`atomic_write_with` for writers that want a path):

1. the content goes to a temporary file in the target's folder (``.NAME.<random>.tmp``, so the
   rename below stays within one file system);
2. the file is flushed and ``fsync``-ed, so its bytes are on the disk before its name is;
3. it gets the mode a plain ``open()`` would give it, ``0o666`` less the umask (``mkstemp``
   creates ``0o600``, which would leave reports unreadable to the rest of the lab);
4. ``os.replace`` puts it in place (atomic: a reader sees the old file or the whole new one);
5. the folder is ``fsync``-ed, so the new name survives a power cut.

On any error before step 4 the temporary file is removed and the target is left as it was:
nothing half-written, nothing left behind. :class:`AtomicFolder` does the same for a folder
of files (reports, exports): built under a temporary name, every file ``fsync``-ed, mode
``0o777`` less the umask, renamed into place.

Examples
--------
>>> import tempfile, pathlib
>>> folder = pathlib.Path(tempfile.mkdtemp())
>>> atomic_write_text(folder / "summary.json", '{"ok": true}\\n').read_text()
'{"ok": true}\\n'
>>> sorted(p.name for p in folder.iterdir())
['summary.json']
>>> import shutil; shutil.rmtree(folder)
"""

from __future__ import annotations

import contextlib
import errno
import os
import shutil
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from types import TracebackType
from typing import IO, Any, Literal

__all__ = [
    "current_umask",
    "file_mode",
    "folder_mode",
    "fsync_folder",
    "fsync_tree",
    "atomic_open",
    "atomic_write_text",
    "atomic_write_bytes",
    "atomic_write_with",
    "AtomicFolder",
]


def current_umask() -> int:
    """The process's umask, read without changing it (Linux ``/proc/self/status``).

    Elsewhere it is read by setting and restoring it, which is not safe while other threads
    create files.
    """
    with contextlib.suppress(OSError, ValueError):
        for line in Path("/proc/self/status").read_text(encoding="ascii").splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


def file_mode() -> int:
    """Mode of a new file: ``0o666`` less the umask (``0o644`` under umask ``022``)."""
    return 0o666 & ~current_umask()


def folder_mode() -> int:
    """Mode of a new folder: ``0o777`` less the umask (``0o755`` under umask ``022``)."""
    return 0o777 & ~current_umask()


def fsync_folder(path: str | os.PathLike[str]) -> None:
    """``fsync`` a folder, so the names created or renamed in it are on the disk.

    File systems that cannot sync a folder (``EINVAL``, ``ENOTSUP``) are let be.
    """
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    try:
        os.fsync(fd)
    except OSError as err:
        if err.errno not in (errno.EINVAL, errno.ENOTSUP):
            raise
    finally:
        os.close(fd)


def fsync_tree(path: str | os.PathLike[str]) -> None:
    """``fsync`` every file and folder under ``path`` (and ``path`` itself), deepest first."""
    root = Path(path)
    for folder, _dirs, files in os.walk(root, topdown=False):
        for name in files:
            fd = os.open(Path(folder) / name, os.O_RDONLY)
            try:
                os.fsync(fd)
            finally:
                os.close(fd)
        fsync_folder(folder)


def _temporary(target: Path, *, parents: bool) -> tuple[int, Path]:
    if parents:
        target.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=target.parent, prefix=f".{target.name}.", suffix=".tmp")
    return fd, Path(tmp)


def _commit(tmp: Path, target: Path) -> None:
    os.chmod(tmp, file_mode())  # by name: a writer given the path may have made a new file
    os.replace(tmp, target)
    fsync_folder(target.parent)


@contextlib.contextmanager
def atomic_open(
    path: str | os.PathLike[str],
    mode: Literal["w", "wb"] = "w",
    *,
    encoding: str = "utf-8",
    newline: str | None = None,
    parents: bool = False,
) -> Iterator[IO[Any]]:
    """Open a temporary file that replaces ``path`` when the ``with`` block ends without error.

    Parameters
    ----------
    path : path-like
        The file to write.
    mode : {"w", "wb"}
        Text or bytes.
    encoding, newline : str or None
        For text mode, as :func:`open` takes them.
    parents : bool
        Create the missing parent folders first.

    Yields
    ------
    file object
        Write into it; do not close it.

    Raises
    ------
    OSError
        If the folder cannot take the file; an error in the block propagates. Either way the
        temporary file is gone and ``path`` is as it was.
    """
    target = Path(path)
    fd, tmp = _temporary(target, parents=parents)
    try:
        if mode == "wb":
            f: IO[Any] = os.fdopen(fd, "wb")
        else:
            f = os.fdopen(fd, "w", encoding=encoding, newline=newline)
    except BaseException:
        os.close(fd)
        tmp.unlink(missing_ok=True)
        raise
    try:
        with f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        _commit(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def atomic_write_text(
    path: str | os.PathLike[str], text: str, *, encoding: str = "utf-8", parents: bool = False
) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_open`); returns the path.

    Raises
    ------
    TypeError
        If ``text`` is not a ``str`` (nothing is written).
    OSError
        If the file cannot be written; ``path`` is left as it was.
    """
    if not isinstance(text, str):
        raise TypeError(f"text must be a str, not {type(text).__name__}")
    with atomic_open(path, "w", encoding=encoding, parents=parents) as f:
        f.write(text)
    return Path(path)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *, parents: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_open`); returns the path.

    Raises
    ------
    TypeError
        If ``data`` is not bytes-like (nothing is written).
    OSError
        If the file cannot be written; ``path`` is left as it was.
    """
    if not isinstance(data, (bytes, bytearray, memoryview)):
        raise TypeError(f"data must be bytes, not {type(data).__name__}")
    with atomic_open(path, "wb", parents=parents) as f:
        f.write(data)
    return Path(path)


def atomic_write_with(path: str | os.PathLike[str], write: Callable[[Path], object], *, parents: bool = False) -> Path:
    """Let ``write(tmp)`` write a temporary file by name, then put it in place as ``path``.

    For writers that take a file name (``pyarrow.parquet.write_table``); the temporary file
    ends in ``.tmp``, so pass the format explicitly to writers that guess it from the suffix.

    Raises
    ------
    OSError
        If the file cannot be written; whatever ``write`` raises propagates. The temporary file
        is gone and ``path`` is as it was.
    """
    target = Path(path)
    fd, tmp = _temporary(target, parents=parents)
    os.close(fd)
    try:
        write(tmp)
        fd = os.open(tmp, os.O_RDONLY)
        try:
            os.fsync(fd)
        finally:
            os.close(fd)
        _commit(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return target


class AtomicFolder:
    """A folder built under a temporary name next to ``target`` and renamed into place.

    Creating it makes the temporary folder (``.NAME.<random>.tmp``); ``with folder as tmp:``
    yields it to write into. A block that ends without error commits: every file is
    ``fsync``-ed, the folder gets :func:`folder_mode` and is renamed to ``target``; one that
    raises deletes it, and ``target`` is left as it was.

    Parameters
    ----------
    target : path-like
        The folder to create.
    replace : bool
        ``False``: ``target`` must not exist or be an empty folder. ``True``: an existing
        ``target`` folder is replaced (moved aside, the new one renamed in, the old one deleted:
        the window without either is one rename long). The caller decides what may be replaced.

    Raises
    ------
    OSError
        If the temporary folder cannot be created (the parent must exist).
    """

    def __init__(self, target: str | os.PathLike[str], *, replace: bool = False) -> None:
        self.target = Path(target)
        self.replace = replace
        self.path = Path(tempfile.mkdtemp(dir=self.target.parent, prefix=f".{self.target.name}.", suffix=".tmp"))

    def __enter__(self) -> Path:
        return self.path

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, tb: TracebackType | None) -> None:
        if kind is not None:
            self.discard()
            return
        try:
            self.commit()
        except BaseException:
            self.discard()
            raise

    def discard(self) -> None:
        """Delete the temporary folder and everything in it."""
        shutil.rmtree(self.path, ignore_errors=True)

    def commit(self) -> Path:
        """Put the folder in place as ``target``; returns ``target``.

        Raises
        ------
        FileExistsError
            If ``target`` exists and may not be replaced (not ``replace``, and not an empty folder).
        OSError
            If a file cannot be synced or a rename fails; ``target`` is then as it was.
        """
        fsync_tree(self.path)
        os.chmod(self.path, folder_mode())
        dest = self.target
        if dest.exists() and not self.replace:
            if not dest.is_dir() or any(dest.iterdir()):
                raise FileExistsError(errno.EEXIST, "exists and is not an empty folder", str(dest))
            dest.rmdir()
        if dest.exists():
            old = Path(tempfile.mkdtemp(dir=dest.parent, prefix=f".{dest.name}.", suffix=".old"))
            try:
                os.replace(dest, old / dest.name)
                try:
                    os.replace(self.path, dest)
                except BaseException:
                    os.replace(old / dest.name, dest)
                    raise
            finally:
                shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(self.path, dest)
        fsync_folder(dest.parent)
        return dest
