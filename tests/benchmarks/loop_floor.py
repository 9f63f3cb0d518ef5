"""The floor under the realtime graph's cycles on time: the same 1 kHz loop in C, with nothing in it.

``loop_floor.c`` runs the bench loop's cycle between two processes: a "rig" on the
absolute-deadline loop of :class:`bench_nodes.sim_rig_node.SimRigNode` (sleep to 0.2 ms before
the tick, poll to it, publish) and a "model" that answers each sample at once, through a shared
mapping and a futex. No Python, no ROS, no DDS, no model. A cycle is on time by the graph's rule
(the previous answer in by the tick, the sample out within 0.5 ms of it), so what it misses the
graph's loop, the same design in the same placement, cannot avoid: the floor under the graph on
this machine. ``bench_graph.py`` runs it after the graph's rows, in the same invocation (not at
the same moment: the host's interference changes from minute to minute).

Usage::

    python tests/benchmarks/loop_floor.py [--seconds 60]

runs the loop in four placements (the shipped realtime one: the rig on CPU 0, the model on CPU 1,
the CPUs polling; the same two CPUs sleeping; both processes on CPU 0; both on CPU 1) and prints one row each, with the
host's steal time during the run. It compiles ``loop_floor.c`` with the machine's C compiler
(``cc``, or ``$CC``) into a temporary folder.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fosusp_bringup.host_steal import describe, steal_s, steal_since

sys.path.insert(0, str(Path(__file__).resolve().parent))
from seconds_option import parse_seconds

SOURCE = Path(__file__).with_name("loop_floor.c")
ON_TIME_TARGET = 99.9  # [%], issue 4's target for the graph


class FloorUnavailable(RuntimeError):
    """The C loop could not be built (no C compiler, or it failed) or run (its exit and message)."""


@dataclass(frozen=True)
class Placement:
    """Where the two processes run: CPUs, SCHED_FIFO priorities (0: normal), idle CPUs polling or not.

    ``poll`` holds ``/dev/cpu_dma_latency`` at 0 during the run, as the graph's ``cpu_latency: 0.0``.
    """

    name: str
    rig_cpu: int
    model_cpu: int
    poll: bool
    rig_priority: int = 50
    model_priority: int = 50


def shipped() -> Placement:
    """Where the shipped ``realtime:`` section (``config/bench_sim.yaml``) puts the rig and the circuit model."""
    from fosusp_bringup.graph_config import load_config

    rt = load_config(Path(__file__).resolve().parents[2] / "config" / "bench_sim.yaml").scheduling("realtime")
    cpus = sorted(os.sched_getaffinity(0))
    rig, model = (rt.cpus.get(n, (cpus[0],))[0] for n in ("sim_rig", "circuit_model"))
    if rig not in cpus or model not in cpus:
        # The graph leaves a node whose CPU the machine lacks unpinned; the loop needs a CPU to pin to.
        rig = model = cpus[0]
    prio = (rt.priority.get(n, 0) for n in ("sim_rig", "circuit_model"))
    return Placement("the shipped realtime placement", rig, model, rt.cpu_latency == 0.0, *prio)


def build(into: Path) -> Path:
    """Compile ``loop_floor.c`` into folder ``into``; the executable's path.

    Raises
    ------
    FloorUnavailable
        No C compiler on PATH (``$CC``, ``cc``, ``gcc``), or the compile failed (its output).
    """
    cc = next((c for c in (os.environ.get("CC"), "cc", "gcc") if c and shutil.which(c)), None)
    if cc is None:
        raise FloorUnavailable("no C compiler found ($CC, cc, gcc): the loop floor needs one to build loop_floor.c")
    exe = into / "loop_floor"
    proc = subprocess.run(
        [cc, "-O2", "-std=c11", "-Wall", "-Wextra", "-o", str(exe), str(SOURCE)],
        check=False,
        capture_output=True,
        text=True,
    )
    if proc.returncode != 0:
        raise FloorUnavailable(f"{cc} failed to build {SOURCE.name} (exit {proc.returncode}): {proc.stderr.strip()}")
    return exe


def run(exe: Path, seconds: float, placement: Placement, *, margin: float = 2e-4, work: float = 0.0) -> dict[str, Any]:
    """One run of the loop: the program's JSON figures, with ``on_time_pct``, ``poll_asked`` and ``steal_s`` added.

    ``margin`` is the rig's poll before each tick [s] (the graph's ``spin_margin``; negative:
    it wakes that long after the tick), ``work`` the model's time per answer [s].

    Raises
    ------
    FloorUnavailable
        The program failed, ran over ``seconds`` + 60 s, or printed no figures.
    """
    p = placement
    args = [str(a) for a in (seconds, p.rig_cpu, p.model_cpu, p.rig_priority, p.model_priority, int(p.poll))]
    args += [repr(margin), repr(work)]
    before = steal_s()
    try:
        proc = subprocess.run([str(exe), *args], check=False, capture_output=True, text=True, timeout=seconds + 60)
    except subprocess.TimeoutExpired as err:
        raise FloorUnavailable(f"loop_floor {' '.join(args)} ran over {seconds + 60:g} s") from err
    steal = steal_since(before)
    if proc.returncode != 0:
        raise FloorUnavailable(f"loop_floor {' '.join(args)} exited {proc.returncode}: {proc.stderr.strip()}")
    try:
        out: dict[str, Any] = json.loads(proc.stdout)
    except json.JSONDecodeError as err:
        raise FloorUnavailable(f"loop_floor {' '.join(args)} printed no figures: {proc.stdout[:200]!r}") from err
    out["poll_asked"] = placement.poll
    out["on_time_pct"] = 100.0 * (1.0 - out["misses"] / out["cycles"])
    out["steal_s"] = steal
    return out


def describe_run(r: dict[str, Any]) -> str:
    """The run in one line: on time, misses, their groups and the worst tick, latency, steal."""
    asked = (
        ("CPUs", r["rig_pinned"] and r["model_pinned"]),
        ("FIFO", r["rig_priority"] and r["model_priority"]),
        ("CPUs polling", r["polling"] or not r["poll_asked"]),
    )
    not_granted = [what for what, ok in asked if not ok]
    refused = f"; refused: {', '.join(not_granted)}" if not_granted else ""
    return (
        f"{r['on_time_pct']:.2f} % on time ({r['misses']} misses of {r['cycles']}: {r['late_answer']} answers late, "
        f"{r['late_publish']} samples out late; {r['groups']} groups, longest {r['longest_group']} cycles, worst "
        f"tick {r['worst_tick_late_ms']:.1f} ms late); round trip p50 {r['p50_ms']:.3f} ms, p99 {r['p99_ms']:.3f} ms, "
        f"max {r['max_ms']:.2f} ms; host steal {describe(r['steal_s'])}{refused}"
    )


def main(argv: list[str] | None = None) -> int:
    seconds = parse_seconds(argv, __doc__, default=60.0, most=3600.0)
    cpus = sorted(os.sched_getaffinity(0))
    a, b = cpus[0], cpus[-1]
    placements = [
        shipped(),
        Placement(f"rig CPU {a}, model CPU {b}, CPUs sleeping", a, b, False),  # FIFO 50 each, as the shipped one
        Placement(f"both on CPU {a}, CPUs polling", a, a, True),
        Placement(f"both on CPU {b}, CPUs polling", b, b, True),
    ]
    with tempfile.TemporaryDirectory(prefix="fosusp-loop-floor-") as tmp:
        try:
            exe = build(Path(tmp))
        except FloorUnavailable as err:
            print(f"loop floor: {err}", file=sys.stderr)
            return 1
        print(f"loop floor: the 1 kHz bench cycle in C, {seconds:g} s per placement, {len(cpus)} CPUs")
        for p in placements:
            try:
                r = run(exe, seconds, p)
            except FloorUnavailable as err:
                print(f"- {p.name}: not run: {err}", flush=True)
                continue
            verdict = "reaches" if r["on_time_pct"] >= ON_TIME_TARGET else "below"
            print(f"- {p.name}: {describe_run(r)} [{verdict} the graph's {ON_TIME_TARGET} % target]", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
