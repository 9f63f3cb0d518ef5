"""Steal time: CPU time the hypervisor gave to someone else while this machine's CPUs wanted it.

On a virtual machine the kernel counts, per CPU, the time its virtual CPU was runnable but not
running (the ``steal`` column of ``/proc/stat``). During a realtime run every such stretch is a
stretch in which a loop on that CPU could not run, so ``fosusp up`` shows it in its status line
in realtime mode and the benchmarks print it beside the cycles they missed. On a bench PC
without a hypervisor it stays 0.
"""

from __future__ import annotations

import os
from pathlib import Path

_TICK_S = 1.0 / os.sysconf("SC_CLK_TCK")


def steal_s(stat: str | Path = "/proc/stat") -> dict[str, float]:
    """Steal time since boot [s], per CPU (``cpu0``, ``cpu1``, ...) and in all (``cpu``).

    Empty when ``stat`` cannot be read (not Linux) or has no steal column (an old kernel).
    """
    out: dict[str, float] = {}
    try:
        lines = Path(stat).read_text().splitlines()
    except OSError:
        return out
    for line in lines:
        fields = line.split()
        if fields and fields[0].startswith("cpu") and len(fields) > 8:
            out[fields[0]] = int(fields[8]) * _TICK_S
    return out


def steal_since(before: dict[str, float]) -> dict[str, float]:
    """Steal time [s] per CPU since ``before`` (an earlier :func:`steal_s`)."""
    now = steal_s()
    return {cpu: now[cpu] - before.get(cpu, 0.0) for cpu in now}


def describe(steal: dict[str, float]) -> str:
    """``130 ms (cpu0 80, cpu1 50)``: the total and each CPU's share, in milliseconds."""
    if not steal:
        return "not reported by this kernel"
    parts = ", ".join(f"{cpu} {1e3 * s:.0f}" for cpu, s in sorted(steal.items()) if cpu != "cpu")
    return f"{1e3 * steal.get('cpu', 0.0):.0f} ms ({parts})"
