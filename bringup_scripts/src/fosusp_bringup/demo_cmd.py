"""``fosusp demo``: FO-ISD vs passive on the paper's road and bump, through the bench graph, as a report.

The roads are played on the simulated bench graph (``fosusp up --sim`` in lockstep: rig, DAQ,
circuit model and actuator as separate ROS 2 processes, the circuit model emulating the FO
network); the model's own numbers (exact RMS, gain peaks, bump) are reported next to them. The
offline-only path is ``fosusp simulate``.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime as dt
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

from fosusp_core.quarter_car import INDICES, LABELS
from tqdm import tqdm

from fosusp_bringup import project_root
from fosusp_bringup.demo import DemoResults, compute_demo, demo_steps
from fosusp_bringup.demo_bench import BENCH_DURATION_S, BUMP_BAND_LIMIT_HZ, bench_steps, compute_bench
from fosusp_bringup.evaluate import Scenario
from fosusp_bringup.fileio import OutputError, atomic_directory
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.report import REPORT_STEPS, write_report

__all__ = ["register", "run", "default_out"]

EXIT_BAD_INPUT = 2
EXIT_FAILED = 1
DEMO_STUDY = Scenario()  # Class C at 10/20/30 m/s, bump 0.05 m x 0.3 m at 10 m/s: the paper's tests


def default_out(now: dt.datetime | None = None) -> Path:
    """``out/demo-YYYYmmdd-HHMMSS`` under the repository root (local time)."""
    stamp = (now or dt.datetime.now()).strftime("%Y%m%d-%H%M%S")
    return project_root() / "out" / f"demo-{stamp}"


def register(sub: Any) -> None:
    s, b = DEMO_STUDY, DEMO_STUDY.bump
    p = sub.add_parser(
        "demo",
        help="run FO-ISD vs passive through the simulated bench graph (Class C road, bump) and write a report",
        formatter_class=argparse.RawDescriptionHelpFormatter,
        description=textwrap.fill(
            "Run the paper's FO-ISD suspension and the passive reference strut through the simulated "
            "bench graph (lockstep, four ROS 2 processes, the circuit model emulating the FO network) on "
            f"an ISO 8608 Class {s.road_class} road at {', '.join(f'{v:g}' for v in s.speeds)} m/s, compare "
            "each bench RMS with the offline model of the same road, play the bump on the bench low-passed at "
            f"{BUMP_BAND_LIMIT_HZ:g} Hz (as it is, it is beyond the actuator's default limits), add the model's "
            f"exact RMS, gain peaks and the 1 - cos bump {b.height:g} m high, {b.length:g} m long at {b.speed:g} m/s "
            "as it is, then write "
            "report.md, a self-contained report.html, results.json (keys with units) and PNG plots: "
            "gains of each index over 0.1..15 Hz, RMS per speed, bump time histories and the Bode plot "
            "of the FO network's admittance. Progress goes to stderr; the last line printed is "
            "'report: <path>'. Needs no hardware; the graph runs on loopback in a private ROS domain.",
            width=96,
        ),
    )
    p.add_argument(
        "--out",
        type=Path,
        metavar="DIR",
        help="report folder, created atomically; an existing previous report there is replaced "
        "(default: out/demo-<YYYYmmdd-HHMMSS> in the repository)",
    )
    p.add_argument(
        "--duration",
        type=float,
        default=BENCH_DURATION_S,
        metavar="S",
        help=f"bench time of each road run [s], ramps included (default {BENCH_DURATION_S:g}, 4 .. 600)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    out: Path = args.out if args.out is not None else default_out()
    duration = float(getattr(args, "duration", BENCH_DURATION_S))
    if not 4.0 <= duration <= 600.0:
        print(f"fosusp demo: --duration {duration:g} is not allowed: must be 4 .. 600 s", file=sys.stderr)
        return EXIT_BAD_INPUT
    t0 = time.perf_counter()
    try:
        # The report's folder is made first (under a temporary name): a folder where nothing can
        # be made is found before the bench runs, not after them; on any error it is removed.
        with atomic_directory(out) as tmp:
            demo, files = _compute_and_write(tmp, duration, t0)
    except GraphError as e:
        print(f"fosusp demo: the bench graph failed: {e}", file=sys.stderr)
        return EXIT_FAILED
    except OutputError as e:
        print(f"fosusp demo: {e}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as e:  # disk full or permissions while writing: the partial folder is gone
        print(f"fosusp demo: cannot write {out}: {e.strerror or e}", file=sys.stderr)
        return EXIT_FAILED
    _summary(demo, out, sorted(files), time.perf_counter() - t0)
    return 0


def _compute_and_write(folder: Path, duration: float, t0: float) -> tuple[DemoResults, list[str]]:
    """The bench runs, the offline numbers and the report in ``folder``, with a progress bar."""
    total = bench_steps(DEMO_STUDY) + demo_steps(DEMO_STUDY) + REPORT_STEPS
    with tqdm(total=total, desc="fosusp demo", unit="step", file=sys.stderr, leave=False) as bar:

        def step(what: str) -> None:
            bar.set_postfix_str(what, refresh=False)
            bar.update()

        bench = compute_bench(DEMO_STUDY, duration=duration, progress=step)
        demo = dataclasses.replace(compute_demo(DEMO_STUDY, progress=step), bench=bench)
        extra = {
            "created": dt.datetime.now().astimezone().isoformat(timespec="seconds"),
            "compute_time_s": round(time.perf_counter() - t0, 3),
        }
        files = write_report(demo, folder, extra=extra, progress=step)
    return demo, list(files)


def _summary(demo: DemoResults, out: Path, files: list[str], wall: float) -> None:
    s, b = demo.study, demo.study.bump
    names = [r.name for r in demo.results]
    bench = demo.bench
    if bench is not None:
        print(
            f"ran {' and '.join(names)} through the bench graph ({bench.mode}, 4 processes): "
            f"{len(bench.runs)} roads of {bench.duration:g} s in {bench.total_wall_s:.1f} s "
            f"({bench.realtime_factor:.2f}x real time, graph up in {bench.bringup_s:.1f} s)"
        )
        for r in bench.runs:
            dev = ", ".join(f"{i} {d:+.2f} %" for i, d in r.deviation_pct().items())
            print(f"  {r.name} at {r.speed:g} m/s: bench vs offline RMS {dev}; sequence gaps {r.sequence_gaps}")
        for name, per in bench.change_pct.items():
            for v in s.speeds:
                changes = ", ".join(f"{LABELS[i]} {per[f'rms@{v:g}'][i]:+.1f} %" for i in INDICES)
                print(f"  {name} vs {demo.reference}, bench RMS at {v:g} m/s: {changes}")
        for v, spread in bench.window_spread_pct.items():
            each = ", ".join(f"{LABELS[i]} ±{spread[i]:.1f} %" for i in INDICES)
            print(
                f"  one {bench.duration:g} s road's RMS at {v:g} m/s spreads about the exact (1 sigma): {each}; "
                "bench changes within that are the road's, not the struts'"
            )
        print(f"  bump: {bench.bump_answer}")
    print(
        f"simulated {' and '.join(names)}: ISO 8608 Class {s.road_class} road at "
        f"{', '.join(f'{v:g}' for v in s.speeds)} m/s (exact PSD RMS), LF/HF gain peaks, "
        f"bump {b.height:g} m x {b.length:g} m at {b.speed:g} m/s"
    )
    for name, per in demo.change_pct.items():
        for v in s.speeds:
            changes = ", ".join(f"{LABELS[i]} {per[f'rms@{v:g}'][i]:+.1f} %" for i in INDICES)
            print(f"  {name} vs {demo.reference}, RMS at {v:g} m/s: {changes}")
    print(f"wrote {len(files)} files to {out} in {wall:.1f} s: {', '.join(files)}")
    print(f"report: {out / 'report.html'}")
