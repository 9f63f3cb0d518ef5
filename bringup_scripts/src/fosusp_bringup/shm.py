"""Fast DDS shared memory: which files a graph's processes use, and which are left after it.

Every DDS participant maps files under ``/dev/shm`` (its data segment, port files shared by
the participants of a domain, lock files and semaphores); Fast DDS removes a participant's
own when the participant is destroyed. :class:`ShmLedger` notes the files the graph's
processes have mapped or open while they run, and after the shutdown sorts them: gone, still
used by another process on the machine, or left over (a SIGKILLed node's), then removed.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

__all__ = ["fastdds_segments", "shared_memory_of", "held_by_others", "ShmLedger"]

_FASTDDS = ("fastdds_", "sem.fastdds_")
_RECHECK_S = 0.05
_RECHECK_LOOKS = 10  # 0.5 s in all, only when a file looks left over


def fastdds_segments() -> set[str]:
    """Names of the Fast DDS shared-memory files under /dev/shm (to check none are left behind)."""
    shm = Path("/dev/shm")
    if not shm.is_dir():
        return set()
    return {p.name for pattern in ("fastdds_*", "sem.fastdds_*") for p in shm.glob(pattern)}


def shared_memory_of(pid: int) -> set[str]:
    """The /dev/shm files process ``pid`` has mapped or open (its Fast DDS segments, locks, semaphores)."""
    found: set[str] = set()
    with contextlib.suppress(OSError):
        for line in Path(f"/proc/{pid}/maps").read_text().splitlines():
            path = line.split(maxsplit=5)[-1] if line.count(" ") >= 5 else ""
            if path.startswith("/dev/shm/"):
                found.add(path.removesuffix(" (deleted)"))
    with contextlib.suppress(OSError):
        for fd in Path(f"/proc/{pid}/fd").iterdir():
            with contextlib.suppress(OSError):
                target = os.readlink(fd)
                if target.startswith("/dev/shm/"):
                    found.add(target.removesuffix(" (deleted)"))
    return found


def _unheld(files: set[str]) -> tuple[set[str], set[str]]:
    """``(held, left)``: those of ``files`` another process uses, and those that exist and nobody uses."""
    held = held_by_others(files) if files else set()
    return held, {f for f in files - held if Path(f).exists()}


def held_by_others(files: set[str]) -> set[str]:
    """Those of ``files`` some process on the machine other than this one has mapped or open."""
    held: set[str] = set()
    me = os.getpid()
    for proc in Path("/proc").iterdir():
        if proc.name.isdigit() and int(proc.name) != me:
            held |= shared_memory_of(int(proc.name)) & files
    return held


@dataclass
class ShmLedger:
    """The Fast DDS shared-memory files of one graph: noted while it runs, sorted after it.

    Attributes
    ----------
    before : set of str
        Names of the Fast DDS files under /dev/shm before the graph's launcher node came up:
        someone else's, never counted as the graph's.
    launcher : set of str
        The files the launcher's own node mapped or opened (this process).
    shm_files : set of str
        Files seen in use by the graph's processes and the launcher's own node.
    shm_by_process : dict
        The same, per node name (and ``launcher``): the files each process had mapped or open.
    leftover_shm : list of str
        Those of :attr:`shm_files` left after the shutdown that nobody uses: empty after a clean
        shutdown; a SIGKILLed node's files otherwise (then removed: :attr:`reclaimed_shm`).
    reclaimed_shm : list of str
        Those of :attr:`leftover_shm` that were removed.
    leftover_made : dict
        Per left file, when it was last made or resized, after the shutdown began [s]
        (negative: before).
    shared_shm : list of str
        Those of :attr:`shm_files` another process on the machine still uses after the shutdown.
    """

    before: set[str] = field(default_factory=set)
    launcher: set[str] = field(default_factory=set)
    shm_files: set[str] = field(default_factory=set)
    shm_by_process: dict[str, set[str]] = field(default_factory=dict)
    leftover_shm: list[str] = field(default_factory=list)
    reclaimed_shm: list[str] = field(default_factory=list)
    leftover_made: dict[str, float] = field(default_factory=dict)
    shared_shm: list[str] = field(default_factory=list)

    def note(self, pids: Mapping[str, int], *, launcher: bool = True) -> None:
        """Note the files the processes ``pids`` (name -> pid) have mapped or open now.

        With ``launcher``, the launcher's own files are noted too. Only Fast DDS files the
        graph created count: a domain's port files may be shared with other participants on
        the machine, and files that were there before belong to someone else.
        """
        before = {f"/dev/shm/{n}" for n in self.before}

        def ours(found: set[str]) -> set[str]:
            return {f for f in found if Path(f).name.startswith(_FASTDDS)} - before

        seen = {"launcher": ours(set(self.launcher))} if launcher else {}
        for name, pid in pids.items():
            seen[name] = ours(shared_memory_of(pid))
        for name, files in seen.items():
            self.shm_by_process.setdefault(name, set()).update(files)
            self.shm_files |= files

    def account(self, since: float, *, reclaim: bool) -> None:
        """Sort the noted files after the shutdown that began at ``since`` (``time.time``) [s].

        Fast DDS removes a participant's segments when it is destroyed, so a node that exits
        cleanly leaves none. A SIGKILLed one leaves its data segment, lock files and its share of
        the domain's port files. Every noted file that no other process uses is listed in
        :attr:`leftover_shm` and, with ``reclaim``, removed (:attr:`reclaimed_shm`). A file
        another process still uses (a port file shared with another graph on the machine) is not
        this graph's to remove, and is listed in :attr:`shared_shm`. (This process may still map
        a dead writer's segment it read from; unlinking the name leaves that valid.)
        """
        existing = {f for f in self.shm_files if Path(f).exists()}
        held, left = _unheld(existing)
        # Port files (fastdds_port7000, 7001, ...) are numbered per machine, not per domain:
        # another graph's participant may have closed one (and removed it) or be opening it (not
        # yet open or mapped) while /proc was read. On a loaded machine that opening can take
        # longer than one look: look again for a while before calling a file this graph's.
        looks = 0
        while left and looks < _RECHECK_LOOKS:
            time.sleep(_RECHECK_S)
            again, left = _unheld(left)
            held |= again
            looks += 1
        self.shared_shm = sorted(held)
        self.leftover_shm = sorted(left)
        self.leftover_made = {}
        for f in self.leftover_shm:
            with contextlib.suppress(OSError):
                self.leftover_made[f] = os.stat(f).st_ctime - since
        if reclaim:
            for f in self.leftover_shm:
                with contextlib.suppress(OSError):
                    os.unlink(f)
        self.reclaimed_shm = sorted(f for f in self.leftover_shm if not Path(f).exists())
