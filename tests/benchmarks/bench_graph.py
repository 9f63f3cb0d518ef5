"""Benchmark of the bench graph: realtime latency and deadlines, executors compared, lockstep speed.

A plain script (not a test): it starts the simulated graph through the launcher's Python API
(:class:`fosusp_bringup.graph.Graph`) in a private ROS environment (loopback discovery, random
domain) and prints one table with PASS/FAIL per target:

- realtime mode, 1 kHz for ``--seconds`` (default 60) of wall time, once with every node on the
  SingleThreadedExecutor and once on the EventsExecutor, both scheduled by the configuration's
  ``realtime:`` section (SCHED_FIFO, CPUs, CPU idle latency: :mod:`fosusp_bringup.scheduling`),
  and once more on the EventsExecutor without it (``unscheduled``): the closed-loop latency from the rig
  publishing a sample to the rig receiving the circuit model's answer (p50, p99, max; targets
  0.3 ms, 1 ms), the share of cycles on time (both loop inputs there at the tick and the sample
  out within 0.5 ms of it; target >= 99.9 %) and lost samples (sequence gaps seen by any node;
  target 0);
- lockstep mode for ``--seconds`` of bench time, placed by the configuration's ``lockstep:``
  section (the rig and the circuit model on one CPU, the off-loop readers on the other, the CPU
  idle latency held) and once more without it (``unplaced``): speed against real time (target
  >= 2x);
- the peer: a bare rclpy round trip with the same messages and QoS (``rclpy_echo.py``: two
  processes, no model, no other node) on each executor with the rig's and the circuit model's
  scheduling, and unscheduled: the floor rclpy + Fast DDS put under any Python closed loop here;
- the machine's floor: the same 1 kHz cycle in C between two processes with the shipped placement
  (``loop_floor.py``: no Python, no ROS, nothing in the loop), whose misses the graph's loop, the
  same design in the same placement, cannot avoid on this machine.

Each realtime and peer row also gives the host's steal time during the run
(:mod:`fosusp_bringup.host_steal`): on a virtual machine, the time its CPUs were held back, each millisecond of
it about one cycle that could not be on time.

Usage: ``python tests/benchmarks/bench_graph.py [--seconds 60]`` (also run by ``fosusp bench``).
"""

from __future__ import annotations

import os
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from fosusp_bringup.graph import Graph, RunResult
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.ros_domain import private_ros_env

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fosusp_bringup.host_steal import describe, steal_s, steal_since
from loop_floor import FloorUnavailable, build, describe_run, shipped
from loop_floor import run as run_floor
from rclpy_echo import round_trip
from seconds_option import parse_seconds

ROOT = Path(__file__).resolve().parents[2]
TARGETS = {"p50_ms": 0.3, "p99_ms": 1.0, "on_time_pct": 99.9, "lost": 0, "lockstep_x": 2.0}


def _run(
    mode: str, executor: str, seconds: float, work: Path, *, scheduled: bool = True
) -> tuple[RunResult, float, dict[str, float]]:
    """One run of the graph: its result, the bring-up time [s], and the host's steal during the run [s]."""
    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(
        mode=mode,
        executor=executor,
        # Measure misses rather than stop on them, and do not take a starved model for a dead one.
        liveliness_lease=1.0,
        nodes={"sim_rig": {"missing_limit": 10**5}},
    )
    if not scheduled:
        config = config.with_(realtime={}, lockstep={})
    spec = {
        "road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": seconds, "seed": 1},
        "band_limit": 25.0,
    }
    home = work / f"{mode}-{executor}-{scheduled}"
    home.mkdir(parents=True, exist_ok=True)
    graph = Graph(config, env=private_ros_env(log_dir=home / "ros_log"), run_dir=home / "runs")
    t0 = time.perf_counter()
    try:
        graph.start()
        up = time.perf_counter() - t0
        if graph.scheduling:
            sched = ", ".join(f"{n} {v}" for n, v in graph.scheduling.items())
            print(f"{mode}/{executor}: scheduling {sched}", file=sys.stderr)
        for line in graph.warnings:
            print(f"{mode}/{executor}: warning: {line}", file=sys.stderr)
        before = steal_s()
        result = graph.run(spec, run_id=f"{mode}-{executor}", timeout=60.0 + 20.0 * seconds)
        steal = steal_since(before)
    finally:
        forced = graph.shutdown()
    if forced or graph.leftover_shm:
        print(f"warning: {mode}/{executor}: killed {forced}, shared memory left {graph.leftover_shm}", file=sys.stderr)
    return result, up, steal


def _lost(result: RunResult) -> int:
    missed = sum(int(v) for s in result.summaries.values() for v in s.get("missed_samples", {}).values())
    daq = result.summaries.get("daq", {})
    return missed + max(0, int(daq.get("expected_samples", 0)) - int(daq.get("samples", 0)))


def _verdict(ok: bool) -> str:
    return "PASS" if ok else "FAIL"


def main(argv: list[str] | None = None) -> int:
    seconds = parse_seconds(argv, __doc__, default=60.0, most=3600.0)
    rows: list[tuple[str, str, str, str]] = []
    lines: list[str] = []
    with tempfile.TemporaryDirectory(prefix="fosusp-bench-graph-") as tmp:
        work = Path(tmp)
        for executor, scheduled in (("single_threaded", True), ("events", True), ("events", False)):
            result, up, steal = _run("realtime", executor, seconds, work, scheduled=scheduled)
            label = executor if scheduled else f"{executor}, unscheduled"
            rig: dict[str, Any] = result.summaries.get("sim_rig", {})
            if result.outcome != "finished" or not rig:
                rows.append((f"realtime {label}", "run", result.outcome, f"FAIL ({result.reason})"))
                continue
            lat = rig["latency_s"]
            n = int(rig["samples"])
            on_time = 100.0 * (1.0 - rig["deadline_misses"] / n)
            lost = _lost(result)
            p50, p99, mx = (1e3 * lat[k] for k in ("p50", "p99", "max"))
            name = f"realtime 1 kHz, {label}"
            rows += [
                (name, "latency p50 (sample->circuit->rig)", f"{p50:.3f} ms", _verdict(p50 < TARGETS["p50_ms"])),
                (name, "latency p99", f"{p99:.3f} ms", _verdict(p99 < TARGETS["p99_ms"])),
                (name, "latency max", f"{mx:.3f} ms", "-"),
                (
                    name,
                    "cycles on time",
                    f"{on_time:.2f} % ({rig['deadline_misses']} misses of {n})",
                    _verdict(on_time >= TARGETS["on_time_pct"]),
                ),
                (name, "lost samples", str(lost), _verdict(lost == TARGETS["lost"])),
                (name, "host steal during the run", describe(steal), "-"),
            ]
            lines.append(
                f"{name}: {n} cycles in {rig['wall_time_s']:.2f} s wall (bring-up {up:.1f} s); circuit states "
                f"missing at the tick {rig['missing_circuit']} (late {rig['late_circuit']}), commands missing "
                f"{rig['missing_command']} (late {rig['late_command']}), samples out late {rig['late_publish']}"
            )
        for scheduled in (True, False):
            result, up, _ = _run("lockstep", "events", seconds, work, scheduled=scheduled)
            rig = result.summaries.get("sim_rig", {})
            name = "lockstep, events" + ("" if scheduled else ", unplaced")
            if result.outcome == "finished" and rig:
                x = float(rig["realtime_factor"])
                rows.append((name, "speed vs real time", f"{x:.2f}x", _verdict(x >= TARGETS["lockstep_x"])))
                rows.append((name, "lost samples", str(_lost(result)), _verdict(_lost(result) == 0)))
                lines.append(f"{name}: {rig['samples']} steps in {rig['wall_time_s']:.2f} s wall (bring-up {up:.1f} s)")
            else:
                rows.append((name, "run", result.outcome, f"FAIL ({result.reason})"))
        for executor, scheduled in (("single_threaded", True), ("events", True), ("events", False)):
            env = private_ros_env(log_dir=work / f"echo-{executor}-{scheduled}")
            before = steal_s()
            echo = round_trip(executor, seconds, env, scheduled=scheduled)
            steal = steal_since(before)
            name = f"peer: bare rclpy echo, {executor}" + ("" if scheduled else ", unscheduled")
            rows += [
                (name, "round trip p50", f"{echo['p50_ms']:.3f} ms", _verdict(echo["p50_ms"] < TARGETS["p50_ms"])),
                (name, "round trip p99", f"{echo['p99_ms']:.3f} ms", _verdict(echo["p99_ms"] < TARGETS["p99_ms"])),
                (name, "round trip max", f"{echo['max_ms']:.3f} ms", "-"),
                (name, "answers in by the tick", f"{echo['on_time_pct']:.2f} %", "-"),
                (name, "lost", str(echo["lost"]), _verdict(echo["lost"] == 0)),
                (name, "host steal during the run", describe(steal), "-"),
            ]
        name = "floor: the same loop in C, no ROS"
        try:
            floor = run_floor(build(work), seconds, shipped())
        except FloorUnavailable as err:
            rows.append((name, "run", "not run", str(err)))
        else:
            rows += [
                (name, "round trip p50", f"{floor['p50_ms']:.3f} ms", "-"),
                (name, "cycles on time", f"{floor['on_time_pct']:.2f} % ({floor['misses']} misses)", "-"),
                (name, "host steal during the run", describe(floor["steal_s"]), "-"),
            ]
            lines.append(f"{name} (loop_floor.py, the shipped placement): {describe_run(floor)}")
    load = os.getloadavg()
    print(f"\nbench graph: {seconds:g} s per run, {os.cpu_count()} CPUs, load average {load[0]:.2f}")
    widths = [max(len(r[i]) for r in [("mode", "measure", "value", "target"), *rows]) for i in range(4)]
    header = ("mode", "measure", "value", "result")
    for row in (header, tuple("-" * w for w in widths), *rows):
        print("  ".join(cell.ljust(w) for cell, w in zip(row, widths)))
    for ln in lines:
        print(ln)
    print("targets: p50 < 0.3 ms, p99 < 1 ms, >= 99.9 % of cycles on time, 0 lost samples, lockstep >= 2x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
