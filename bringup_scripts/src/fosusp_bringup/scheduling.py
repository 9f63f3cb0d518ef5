"""How the processes of the bench loop are scheduled: SCHED_FIFO priorities, CPUs, CPU idle latency.

A bench configuration (``config/bench_sim.yaml``) has one section per way the loop is paced, and
the graph applies the one of its mode (:func:`parse_scheduling`):

``realtime:`` applies when the loop runs on a wall clock (``mode: realtime``, or the lab's
graph). Measured on the 2-core CI machine in one benchmark run (docs/PERFORMANCE.md), the
realtime loop went from p50 0.77 ms, p99 6.9 ms and 72.9 % of cycles on time unscheduled to
0.36 ms, 0.59 ms and 99.15 % with the shipped section:

- ``priority``: SCHED_FIFO priority per node (1 .. :data:`MAX_PRIORITY`). Set before exec, so
  every thread of the node has it, Fast DDS's receive threads included (they are what a sample
  wakes). The loop no longer queues for a core behind the off-loop readers.
- ``cpus``: CPU affinity per node. The rig and the circuit model on CPUs of their own, so that
  neither's wake-up waits for the other to be switched out.
- On the lab's graph the DAQ takes the simulated rig's place (:meth:`Scheduling.for_hardware`).
- ``cpu_latency``: while the graph is up, ``/dev/cpu_dma_latency`` is held at this value [s]
  (0: the CPUs poll instead of sleeping; a sleeping virtual CPU takes tens of microseconds to
  wake). It is the knob ``cyclictest`` and tuned's latency-performance profile turn; it ends
  when the launcher closes it or exits.

``lockstep:`` applies in lockstep mode, which runs as fast as the graph allows: ``cpus`` and
``cpu_latency`` only. A ``priority`` there is refused: the lockstep loop uses all the CPU it is
given, and under SCHED_FIFO it would starve the DAQ's record and the launcher itself. Its steps
are a strict hand-over (the rig's sample to the circuit model, the answer back), so the shipped
section puts the rig and the circuit model on one CPU, where a hand-over is a context switch
instead of a wake-up sent to the other CPU (an inter-processor interrupt, which a virtual machine
pays for with an exit to the hypervisor), and the off-loop readers (the DAQ, the actuator) on
the other. Measured in interleaved 20 s runs on the 2-core CI machine: 1.15-1.35x real time
unplaced, 1.6-2.3x with the CPUs, 2.0-2.6x with the CPUs and ``cpu_latency`` 0.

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
    "SECTIONS",
    "Scheduling",
    "parse_scheduling",
    "child_setup",
    "scheduling_of",
    "refused",
    "CpuLatency",
]

MAX_PRIORITY = 98
"""Highest SCHED_FIFO priority a node may take (99 is left to the kernel's own threads)."""
CPU_LATENCY_DEVICE = "/dev/cpu_dma_latency"
SECTIONS = {"realtime": ("priority", "cpus", "cpu_latency"), "lockstep": ("cpus", "cpu_latency")}
"""The scheduling section of each mode, and the keys it may have."""


@dataclass(frozen=True)
class Scheduling:
    """A scheduling section (``realtime:`` or ``lockstep:``), checked (see the module notes).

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

    def for_hardware(self) -> Scheduling:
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
        return Scheduling(priority, cpus, self.cpu_latency)

    def setup_for(self, name: str, nice: int = 0) -> Callable[[], None]:
        """The ``preexec_fn`` of process ``name``: :func:`child_setup` with this section's priority and CPUs."""
        return child_setup(nice, self.priority.get(name, 0), self.cpus.get(name, ()))


def parse_scheduling(data: Any, source: str, known: list[str], *, section: str = "realtime") -> Scheduling:
    """Check the scheduling section named ``section`` (a key of :data:`SECTIONS`); ``known`` are the node names.

    Raises
    ------
    ConfigError
        One line naming the file, the key, the value and what is allowed.
    """
    keys = SECTIONS[section]
    if data is None:
        return Scheduling()
    if not isinstance(data, Mapping):
        raise ConfigError(f"{source}: {section} must be a mapping with {', '.join(keys)}")
    for key in data:
        if key == "priority" and section == "lockstep":
            raise ConfigError(
                f"{source}: lockstep.priority is not allowed: a lockstep loop takes all the CPU it is given, and "
                "under SCHED_FIFO it would starve the DAQ's record and the launcher; use the top-level nice, or "
                "lockstep.cpus and lockstep.cpu_latency"
            )
        if key not in keys:
            raise ConfigError(f"{source}: unknown key {key!r} under {section}; allowed: {', '.join(keys)}")

    def per_node(key: str) -> Mapping[str, Any]:
        values = data.get(key) or {}
        if not isinstance(values, Mapping):
            raise ConfigError(f"{source}: {section}.{key} must map node names ({', '.join(known)}) to values")
        for name in values:
            if name not in known:
                raise ConfigError(f"{source}: unknown node {name!r} under {section}.{key}; known: {', '.join(known)}")
        return values

    priority: dict[str, int] = {}
    for name, value in per_node("priority").items():
        if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= MAX_PRIORITY:
            raise ConfigError(
                f"{source}: {section}.priority.{name} = {value!r} is not allowed: "
                f"must be an integer 1 .. {MAX_PRIORITY}"
            )
        priority[name] = value
    cpus: dict[str, tuple[int, ...]] = {}
    for name, value in per_node("cpus").items():
        ok = isinstance(value, list) and value and all(isinstance(c, int) and not isinstance(c, bool) for c in value)
        if not ok or min(value) < 0:
            raise ConfigError(
                f"{source}: {section}.cpus.{name} = {value!r} is not allowed: must be a list of CPU numbers (0, 1, ...)"
            )
        cpus[name] = tuple(value)
    latency = data.get("cpu_latency")
    if latency is not None and (
        isinstance(latency, bool) or not isinstance(latency, (int, float)) or not 0.0 <= latency <= 0.01
    ):
        raise ConfigError(
            f"{source}: {section}.cpu_latency = {latency!r} is not allowed: must be 0 .. 0.01 s, or null to leave it"
        )
    return Scheduling(priority, cpus, None if latency is None else float(latency))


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


def refused(name: str, rt: Scheduling, got: str) -> list[str]:
    """What of ``rt`` node ``name``'s process did not get, one line each (``got``: :func:`scheduling_of`)."""
    lines = []
    want = rt.priority.get(name, 0)
    if want and not got.startswith("FIFO"):
        lines.append(
            f"{name}: SCHED_FIFO priority {want} refused (needs root, CAP_SYS_NICE or an rtprio limit in "
            "/etc/security/limits.conf); it runs at normal priority and will miss more deadlines"
        )
    cpus = rt.cpus.get(name, ())
    # scheduling_of names no CPUs when a process may run on all of them (one CPU: pinned to it)
    everywhere = set(cpus) == set(range(os.cpu_count() or 1))
    if cpus and not everywhere and f"CPUs {','.join(str(c) for c in sorted(set(cpus)))}" not in got:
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
