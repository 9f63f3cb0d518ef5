"""How long the machine holds a busy CPU back: the floor under the realtime graph's cycles on time.

A plain script (not a test), no ROS: a process pinned to each CPU spins and records every gap
between two reads of the clock longer than 2 ms (nothing in the loop blocks, so a gap is time
the CPU was taken away). It runs once with CPU 1 busy alone and once with every CPU busy. On
this virtual machine the second case shows ~7 ms gaps a few times a minute and the first none:
the host holds the virtual CPUs back when all of them run at once, as they do when the realtime
graph holds ``/dev/cpu_dma_latency`` at 0 (idle CPUs poll) and a cycle late by 7 ms is ~7
deadline misses (docs/PERFORMANCE.md, bench graph).

Usage: ``python tests/benchmarks/bench_cpu_stalls.py [--seconds 15]``.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
import time

from fosusp_bringup.host_steal import steal_s, steal_since
from seconds_option import parse_seconds

GAP_S = 0.002


def _spin(cpu: int, seconds: float, out: mp.Queue[tuple[int, list[float]]]) -> None:
    os.sched_setaffinity(0, {cpu})
    gaps: list[float] = []
    end = time.perf_counter() + seconds
    last = time.perf_counter()
    while last < end:
        now = time.perf_counter()
        if now - last > GAP_S:
            gaps.append(now - last)
        last = now
    out.put((cpu, gaps))


def _run(cpus: list[int], seconds: float) -> dict[int, list[float]]:
    ctx = mp.get_context("fork")
    out: mp.Queue[tuple[int, list[float]]] = ctx.Queue()
    procs = [ctx.Process(target=_spin, args=(c, seconds, out)) for c in cpus]
    for p in procs:
        p.start()
    got = dict(out.get(timeout=seconds + 30) for _ in procs)
    for p in procs:
        p.join()
    return got


def main(argv: list[str] | None = None) -> int:
    seconds = parse_seconds(argv, __doc__, default=15.0, most=600.0, each="case")
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        print(f"only {len(cpus)} CPU: nothing to compare", file=sys.stderr)
        return 2
    print(f"CPU stalls: {seconds:g} s per case, CPUs {cpus}, load average {os.getloadavg()[0]:.2f}")
    print(f"{'case':<22} {'CPU':>3} {'gaps > 2 ms':>11} {'gaps > 4 ms':>11} {'longest':>9} {'steal':>9}")
    for label, busy in ((f"CPU {cpus[1]} busy alone", [cpus[1]]), ("every CPU busy", cpus)):
        before = steal_s()
        found = _run(busy, seconds)
        steal = steal_since(before)
        for cpu, gaps in sorted(found.items()):
            longest = f"{1e3 * max(gaps):.1f} ms" if gaps else "-"
            stolen = f"{1e3 * steal.get(f'cpu{cpu}', 0.0):.0f} ms"
            print(f"{label:<22} {cpu:>3} {len(gaps):>11} {sum(g > 0.004 for g in gaps):>11} {longest:>9} {stolen:>9}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
