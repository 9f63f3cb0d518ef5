"""Node logs: one folder per bring-up, so the next bring-up does not overwrite why the last one failed.

A graph's node processes write ``<node>.log`` into a folder of their bring-up's own,
``<run_dir>/.logs/<UTC time>-<launcher pid>/`` (``20261225T061500Z-4242``; a second bring-up of
the same process within the same second adds ``-2``, ``-3``, ...). ``.logs/latest`` names the
newest: a relative symlink, or a text file holding the folder's name where the file system has
no symlinks. Making a folder prunes ``.logs`` to the newest :data:`KEEP` bring-ups; a folder
whose launcher still runs is kept (its nodes may still be writing there), and nothing in
``.logs`` that is not a bring-up's folder is touched.
"""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import time
from pathlib import Path

__all__ = ["KEEP", "LATEST", "bring_up_name", "bring_up_folders", "latest", "make_log_dir", "prune"]

KEEP = 20
"""How many bring-ups' node logs ``.logs`` keeps."""
LATEST = "latest"
"""The name in ``.logs`` that points at the newest bring-up's folder."""

_NAME = re.compile(r"^(?P<time>\d{8}T\d{6}Z)-(?P<pid>\d+)(?:-(?P<n>\d+))?$")
_BASE = re.compile(r"^\d{8}T\d{6}Z-\d+$")


def bring_up_name(when: float, pid: int) -> str:
    """The folder name of a bring-up started at ``when`` (``time.time``) [s] by process ``pid``.

    Examples
    --------
    >>> bring_up_name(0.0, 4242)
    '19700101T000000Z-4242'
    """
    return time.strftime("%Y%m%dT%H%M%SZ", time.gmtime(when)) + f"-{pid}"


def _order(path: Path) -> tuple[str, int, int]:
    m = _NAME.match(path.name)
    assert m is not None
    return m["time"], int(m["n"] or 1), int(m["pid"])


def bring_up_folders(root: Path) -> list[Path]:
    """The bring-up folders under ``root`` (a ``.logs``), oldest first (empty if there is none).

    Examples
    --------
    >>> bring_up_folders(Path("/nonexistent/.logs"))
    []
    """
    with contextlib.suppress(OSError):
        found = [p for p in root.iterdir() if _NAME.match(p.name) and p.is_dir() and not p.is_symlink()]
        return sorted(found, key=_order)
    return []


def _running(pid: int) -> bool:
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process: alive
        return True
    return True


def prune(root: Path, keep: int = KEEP) -> list[Path]:
    """Remove all but the newest ``keep`` bring-up folders under ``root``; returns those removed.

    A folder whose launcher (the pid in its name) still runs is kept. A folder that cannot be
    removed is left.
    """
    folders = bring_up_folders(root)
    removed = []
    for folder in folders[: max(0, len(folders) - keep)]:
        m = _NAME.match(folder.name)
        assert m is not None
        if _running(int(m["pid"])):
            continue
        shutil.rmtree(folder, ignore_errors=True)
        if not folder.exists():
            removed.append(folder)
    return removed


def _point_latest(root: Path, folder: Path) -> None:
    """``root/latest`` -> ``folder`` (a sibling), replaced in one step (a reader sees the old or the new)."""
    tmp = root / f".{LATEST}.{os.getpid()}"
    with contextlib.suppress(FileNotFoundError):
        tmp.unlink()
    try:
        tmp.symlink_to(folder.name, target_is_directory=True)
    except OSError:  # no symlinks here: the folder's name as text
        tmp.write_text(folder.name + "\n", encoding="utf-8")
    os.replace(tmp, root / LATEST)


def latest(root: Path) -> Path | None:
    """The newest bring-up's folder as ``root/latest`` names it (None if it names none that exists)."""
    link = root / LATEST
    try:
        name = os.readlink(link) if link.is_symlink() else link.read_text(encoding="utf-8").strip()
    except OSError:
        return None
    folder = root / name
    return folder if name and folder.is_dir() else None


def make_log_dir(root: Path, name: str, *, keep: int = KEEP) -> Path:
    """Make the log folder of a new bring-up under ``root``, point ``latest`` at it, prune the oldest.

    Parameters
    ----------
    root : Path
        The ``.logs`` folder (made if missing).
    name : str
        The folder's name, :func:`bring_up_name`; when that is taken, ``<name>-2``, ``<name>-3``, ...
    keep : int
        How many bring-up folders to keep, this one included.

    Returns
    -------
    Path
        The new, empty folder.

    Raises
    ------
    ValueError
        If ``name`` is not a :func:`bring_up_name`.
    OSError
        If the folder cannot be made.

    Examples
    --------
    >>> import tempfile
    >>> root = Path(tempfile.mkdtemp()) / ".logs"
    >>> make_log_dir(root, "20261225T061500Z-4242").name
    '20261225T061500Z-4242'
    >>> make_log_dir(root, "20261225T061500Z-4242").name
    '20261225T061500Z-4242-2'
    >>> latest(root).name
    '20261225T061500Z-4242-2'
    """
    if not _BASE.match(name):
        raise ValueError(f"bring-up folder name {name!r}: must be <YYYYmmddTHHMMSSZ>-<pid>")
    root.mkdir(parents=True, exist_ok=True)
    n = 1
    while True:
        folder = root / (name if n == 1 else f"{name}-{n}")
        try:
            folder.mkdir()
            break
        except FileExistsError:
            n += 1
    _point_latest(root, folder)
    prune(root, keep)
    return folder
