"""The ROS environment of a private graph: loopback discovery and a ROS domain no one else uses.

Two graphs in one ROS domain answer each other's services, so every private graph (``fosusp
demo``, the tests, the benchmarks) draws a domain no participant on this machine uses
(:func:`free_domain`). A domain is taken when a UDP port of its RTPS block is bound
(:func:`domain_in_use`).

A graph holds its domain on this machine while it runs (:func:`hold_domain`, an advisory lock
file per domain): a second graph in the same domain, in this process or another, is refused
before any of its nodes starts, instead of answering the first one's services and breaking it.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import random
import tempfile
from collections.abc import Mapping
from pathlib import Path
from typing import IO

from fosusp_bringup.graph_error import GraphError, GraphFailure

__all__ = [
    "private_ros_env",
    "free_domain",
    "domain_in_use",
    "hold_domain",
    "DomainHold",
    "DomainInUse",
    "DOMAINS_VARIABLE",
]


class DomainInUse(GraphError):
    """Another bench graph on this machine runs in the ROS domain asked for (:func:`hold_domain`)."""

    failure = GraphFailure.DOMAIN_IN_USE


class DomainHold:
    """A bench graph's hold on its ROS domain on this machine; :meth:`release` lets it go."""

    def __init__(self, domain_id: int, file: IO[str]) -> None:
        self.domain_id = domain_id
        self._file: IO[str] | None = file

    def release(self) -> None:
        """Let the domain go (the process's exit does too); a second call does nothing."""
        if self._file is not None:
            with contextlib.suppress(OSError):
                fcntl.flock(self._file, fcntl.LOCK_UN)
            self._file.close()
            self._file = None


def hold_domain(domain_id: int, *, folder: Path | None = None) -> DomainHold:
    """Hold ``domain_id`` for one bench graph on this machine.

    Parameters
    ----------
    domain_id : int
        The graph's ROS_DOMAIN_ID.
    folder : Path, optional
        Where the lock files are (default: the system's temporary folder).

    Returns
    -------
    DomainHold
        The hold, until :meth:`DomainHold.release` or the process's exit.

    Raises
    ------
    DomainInUse
        Another graph holds the domain: in this process or another one (its PID is named).

    Examples
    --------
    >>> import tempfile
    >>> folder = Path(tempfile.mkdtemp())
    >>> hold = hold_domain(42, folder=folder)
    >>> try:
    ...     hold_domain(42, folder=folder)
    ... except DomainInUse as err:
    ...     print(str(err)[:52])
    ROS domain 42 is in use by another bench graph (proc
    >>> hold.release()
    >>> hold_domain(42, folder=folder).release()
    """
    path = (folder or Path(tempfile.gettempdir())) / f"fosusp-ros-domain-{domain_id}.lock"
    try:
        file = path.open("a+")
    except OSError as e:
        raise GraphError(f"cannot open the domain lock {path}: {e.strerror or e}", failure=GraphFailure.FOLDER) from e
    try:
        fcntl.flock(file, fcntl.LOCK_EX | fcntl.LOCK_NB)
    except OSError as e:
        file.seek(0)
        holder = file.read().strip() or "unknown"
        file.close()
        raise DomainInUse(
            f"ROS domain {domain_id} is in use by another bench graph (process {holder}): two graphs in one "
            "domain answer each other's services; close that one, or bring this one up in another domain "
            "(ROS_DOMAIN_ID, or fosusp_bringup.ros_domain.private_ros_env())"
        ) from e
    file.seek(0)
    file.truncate()
    file.write(str(os.getpid()))
    file.flush()
    return DomainHold(domain_id, file)


def private_ros_env(base: Mapping[str, str] | None = None, *, log_dir: Path | None = None) -> dict[str, str]:
    """An environment for a private graph: loopback discovery only and a random domain.

    Used by ``fosusp demo`` (a demo has no business on the lab network); ``fosusp up`` keeps
    the caller's ROS_DOMAIN_ID and discovery range when they are set.
    """
    env = dict(os.environ if base is None else base)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = str(free_domain())
    if log_dir is not None:
        env["ROS_LOG_DIR"] = str(log_dir)
    env.setdefault("HOME", str(log_dir or tempfile.gettempdir()))
    return env


def _bound_udp_ports() -> set[int]:
    ports: set[int] = set()
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        with contextlib.suppress(OSError):
            for line in Path(table).read_text().splitlines()[1:]:
                local = line.split()[1]
                ports.add(int(local.rsplit(":", 1)[1], 16))
    return ports


def domain_in_use(domain_id: int, ports: set[int] | None = None) -> bool:
    """Whether a DDS participant of ``domain_id`` runs on this machine.

    Every participant binds unicast ports in its domain's block (RTPS port mapping:
    ``7400 + 250 * domain`` .. ``+ 249``), so a bound UDP port there means the domain is taken.
    """
    base = 7400 + 250 * domain_id
    bound = _bound_udp_ports() if ports is None else ports
    return any(base <= p < base + 250 for p in bound)


DOMAINS_VARIABLE = "FOSUSP_ROS_DOMAINS"
"""``LOW-HIGH``: the range :func:`free_domain` draws from when given none (default 1-101). A
test run gives each of its parallel workers a share of its own, for the private graphs its
commands start too (``fosusp demo``), which would otherwise draw from the whole range."""


def free_domain(low: int | None = None, high: int | None = None) -> int:
    """A random ROS_DOMAIN_ID in ``low .. high`` that no participant on this machine uses.

    Two private graphs that drew the same domain would answer each other's services (seen: a
    bring-up told by another graph's rig that its configure failed). Falls back to any domain
    of the range when all are taken. Without a range, :data:`DOMAINS_VARIABLE`'s, else 1-101.
    """
    if low is None or high is None:
        low, high = _domains_from_environment()
    rng = random.SystemRandom()
    ports = _bound_udp_ports()
    free = [d for d in range(low, high + 1) if not domain_in_use(d, ports)]
    return rng.choice(free) if free else rng.randint(low, high)


def _domains_from_environment() -> tuple[int, int]:
    text = os.environ.get(DOMAINS_VARIABLE, "")
    with contextlib.suppress(ValueError):
        low, high = (int(x) for x in text.split("-"))
        if 0 <= low <= high <= 232:
            return low, high
    return 1, 101
