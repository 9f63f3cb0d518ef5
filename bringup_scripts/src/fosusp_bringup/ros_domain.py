"""The ROS environment of a private graph: loopback discovery and a ROS domain no one else uses.

Two graphs in one ROS domain answer each other's services, so every private graph (``fosusp
demo``, the tests, the benchmarks) draws a domain no participant on this machine uses
(:func:`free_domain`). A domain is taken when a UDP port of its RTPS block is bound
(:func:`domain_in_use`).
"""

from __future__ import annotations

import contextlib
import os
import random
import tempfile
from collections.abc import Mapping
from pathlib import Path

__all__ = ["private_ros_env", "free_domain", "domain_in_use"]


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


def free_domain(low: int = 1, high: int = 101) -> int:
    """A random ROS_DOMAIN_ID in ``low .. high`` that no participant on this machine uses.

    Two private graphs that drew the same domain would answer each other's services (seen: a
    bring-up told by another graph's rig that its configure failed). Falls back to any domain
    of the range when all are taken.
    """
    rng = random.SystemRandom()
    ports = _bound_udp_ports()
    free = [d for d in range(low, high + 1) if not domain_in_use(d, ports)]
    return rng.choice(free) if free else rng.randint(low, high)
