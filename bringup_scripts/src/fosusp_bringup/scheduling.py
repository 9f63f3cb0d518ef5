"""How the processes of a wall-clock loop are scheduled: SCHED_FIFO priorities, CPUs, CPU idle latency.

The ``realtime:`` section of a bench configuration (``config/bench_sim.yaml``) applies when the
loop runs on a wall clock (``mode: realtime``, or the lab's graph); lockstep ignores it, since
it uses all the CPU it is given and under SCHED_FIFO it would starve the DAQ's record and the
launcher itself. Measured on the 2-core CI machine in one benchmark run (docs/PERFORMANCE.md),
the realtime loop went from p50 0.77 ms, p99 6.9 ms and 72.9 % of cycles on time unscheduled to
0.36 ms, 0.59 ms and 99.15 % with the shipped section:

- ``priority``: SCHED_FIFO priority per node (1 .. :data:`MAX_PRIORITY`). Set before exec, so
  every thread of the node has it, Fast DDS's receive threads included (they are what a sample
  wakes). The loop no longer queues for a core behind the off-loop readers.
- ``cpus``: CPU affinity per node. The rig and the circuit model on CPUs of their own, so that
  neither's wake-up waits for the other to be switched out.
- On the lab's graph the DAQ takes the simulated rig's place (:meth:`Realtime.for_hardware`).
- ``cpu_latency``: while the graph is up, ``/dev/cpu_dma_latency`` is held at this value [s]
  (0: the CPUs poll instead of sleeping; a sleeping virtual CPU takes tens of microseconds to
  wake). It is the knob ``cyclictest`` and tuned's latency-performance profile turn; it ends
  when the launcher closes it or exits.

Each needs a privilege (root, CAP_SYS_NICE or an ``rtprio`` limit in
``/etc/security/limits.conf``; write access to ``/dev/cpu_dma_latency``). What is refused is
not fatal: the node runs as it would have, and the launcher says so in one line each
(:attr:`fosusp_bringup.graph.Graph.warnings`). SCHED_FIFO is bounded by the kernel's RT
throttling (``/proc/sys/kernel/sched_rt_runtime_us``, 95 % of each CPU by default), so even a
node stuck in a loop leaves the machine usable.
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import signal
import struct
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from fosusp_bringup.fileio import ConfigError

__all__ = [
    "MAX_PRIORITY",
    "CPU_LATENCY_DEVICE",
    "Realtime",
    "parse_realtime",
    "child_setup",
    "scheduling_of",
    "refused",
    "CpuLatency",
]

MAX_PRIORITY = 98
"""Highest SCHED_FIFO priority a node may take (99 is left to the kernel's own threads)."""
CPU_LATENCY_DEVICE = "/dev/cpu_dma_latency"
_KEYS = ("priority", "cpus", "cpu_latency")


@dataclass(frozen=True)
class Realtime:
    """The ``realtime:`` section, checked (see the module notes).

    Attributes
    ----------
    priority : dict
        Node name -> SCHED_FIFO priority (1 .. 98).
    cpus : dict
        Node name -> the CPUs it may run on.
    cpu_latency : float or None
        CPU idle latency to hold while the graph is up [s]; None leaves it alone.
    """

    priority: dict[str, int] = field(default_factory=dict)
    cpus: dict[str, tuple[int, ...]] = field(default_factory=dict)
    cpu_latency: float | None = None

    def for_hardware(self) -> Realtime:
        """The section as the lab's graph applies it: the DAQ in the simulated rig's place.

        The lab's graph has no simulated rig; its daq_node publishes the samples the loop waits
        for, so it takes the rig's priority and CPUs unless it has its own.
        """
        priority, cpus = dict(self.priority), dict(self.cpus)
        if "sim_rig" in priority:
            priority.setdefault("daq", priority["sim_rig"])
        if "sim_rig" in cpus:
            cpus.setdefault("daq", cpus["sim_rig"])
        priority.pop("sim_rig", None)
        cpus.pop("sim_rig", None)
        return Realtime(priority, cpus, self.cpu_latency)


def parse_realtime(data: Any, source: str, known: list[str]) -> Realtime:
    """Check a ``realtime:`` section; ``known`` are the node names.

    Raises
    ------
    ConfigError
        One line naming the file, the key, the value and what is allowed.
    """
    if data is None:
        return Realtime()
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: realtime must be a mapping with {', '.join(_KEYS)}")
    for key in data:
        if key not in _KEYS:
            raise ConfigError(f"{source}: unknown key {key!r} under realtime; allowed: {', '.join(_KEYS)}")

    def per_node(key: str) -> Mapping[str, Any]:
        section = data.get(key) or {}
        if not isinstance(section, Mapping):
            raise ConfigError(f"{source}: realtime.{key} must map node names ({', '.join(known)}) to values")
        for name in section:
            if name not in known:
                raise ConfigError(f"{source}: unknown node {name!r} under realtime.{key}; known: {', '.join(known)}")
        return section

    priority: dict[str, int] = {}
    for name, value in per_node("priority").items():
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_PRIORITY:
            raise ConfigError(
                f"{source}: realtime.priority.{name} = {value!r} is not allowed: must be an integer 1 .. {MAX_PRIORITY}"
            )
        priority[name] = value
    cpus: dict[str, tuple[int, ...]] = {}
    for name, value in per_node("cpus").items():
        ok = isinstance(value, list) and value and all(isinstance(c, int) and not isinstance(c, bool) for c in value)
        if not ok or min(value) < 0:
            raise ConfigError(
                f"{source}: realtime.cpus.{name} = {value!r} is not allowed: must be a list of CPU numbers (0, 1, ...)"
            )
        cpus[name] = tuple(value)
    latency = data.get("cpu_latency")
    if latency is not None and (
        isinstance(latency, bool) or not isinstance(latency, (int, float)) or not 0.0 <= latency <= 0.01
    ):
        raise ConfigError(
            f"{source}: realtime.cpu_latency = {latency!r} is not allowed: must be 0 .. 0.01 s, or null to leave it"
        )
    return Realtime(priority, cpus, None if latency is None else float(latency))


def child_setup(nice: int, priority: int = 0, cpus: tuple[int, ...] = ()) -> Callable[[], None]:
    """The ``preexec_fn`` of a node process: tie it to the launcher, then nice, CPUs and priority.

    Runs in the child between fork and exec, where nothing can be reported: a refused setting
    is left as it was, and the parent reads back what the process got (:func:`scheduling_of`).
    """

    def setup() -> None:
        libc = ctypes.CDLL("libc.so.6", use_errno=True)
        libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG: SIGTERM when the launcher thread dies
        if nice:
            os.nice(nice)
        if cpus:
            with contextlib.suppress(OSError):
                os.sched_setaffinity(0, cpus)
        if priority:
            with contextlib.suppress(OSError):
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))

    return setup


def scheduling_of(pid: int) -> str:
    """Process ``pid``'s scheduling as text: ``FIFO 50, CPUs 0`` or ``normal`` (``gone`` if it has exited)."""
    try:
        policy = os.sched_getscheduler(pid)
        text = f"FIFO {os.sched_getparam(pid).sched_priority}" if policy == os.SCHED_FIFO else "normal"
        mine = os.sched_getaffinity(pid)
        if mine != set(range(os.cpu_count() or 1)):
            text += f", CPUs {','.join(str(c) for c in sorted(mine))}"
        return text
    except OSError:
        return "gone"


def refused(name: str, rt: Realtime, got: str) -> list[str]:
    """What of ``rt`` node ``name``'s process did not get, one line each (``got``: :func:`scheduling_of`)."""
    lines = []
    want = rt.priority.get(name, 0)
    if want and not got.startswith("FIFO"):
        lines.append(
            f"{name}: SCHED_FIFO priority {want} refused (needs root, CAP_SYS_NICE or an rtprio limit in "
            "/etc/security/limits.conf); it runs at normal priority and will miss more deadlines"
        )
    cpus = rt.cpus.get(name, ())
    if cpus and f"CPUs {','.join(str(c) for c in sorted(set(cpus)))}" not in got:
        lines.append(f"{name}: CPUs {list(cpus)} not taken (this machine has CPUs 0 .. {(os.cpu_count() or 1) - 1})")
    return lines


class CpuLatency:
    """Hold the CPU idle latency at ``seconds`` through :data:`CPU_LATENCY_DEVICE` until :meth:`close`.

    ``error`` is "" when it is held, else why not (one line).
    """

    def __init__(self, seconds: float, device: str = CPU_LATENCY_DEVICE) -> None:
        self._fd: int | None = None
        self.error = ""
        fd = -1
        try:
            fd = os.open(device, os.O_WRONLY)
            os.write(fd, struct.pack("i", round(seconds * 1e6)))  # the kernel takes microseconds
        except OSError as e:
            if fd >= 0:
                os.close(fd)
            self.error = f"CPU idle latency {seconds * 1e6:g} us not set: {device}: {e.strerror or e}"
            return
        self._fd = fd

    @property
    def held(self) -> bool:
        return self._fd is not None

    def close(self) -> None:
        """Let the CPUs sleep again (the request lasts while the file is open)."""
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
