"""Benchmark: ``fosusp report`` on the paper campaign.

Run as a plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_campaign_report.py [--campaign DIR] [--repeat 3]

Without ``--campaign`` it records ``config/campaigns/paper_bench.yaml`` (2 suspensions x (Class C
at 3 speeds, 8 s + the bump at 10 m/s, 5 s) x 2 repetitions: 16 runs) through the real simulated
graph into a temporary folder, on loopback discovery with a random ROS domain (this takes a few
minutes on 2 cores). Then it times
``fosusp report DIR --out <tmp>`` as a subprocess (what a user waits for: interpreter start,
imports, reading every bag, the figures and the files), best of ``--repeat``, and also the
in-process split: reading (``load_campaign_results``) and writing (``write_campaign_report``).

Prints the table with PASS/FAIL for the target (< 30 s for the paper campaign). Always exits 0
unless the report itself fails: this reports, it does not gate.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import isolated_ros_env  # the tests' isolation: loopback, random domain, own HOME

ROOT = Path(__file__).resolve().parents[2]
TARGET_S = 30.0


def record_paper_campaign(work: Path) -> tuple[Path, float]:
    """Record the paper campaign into ``work/paper``; return it and the wall time [s]."""
    out = work / "paper"
    cmd = [
        sys.executable,
        "-m",
        "fosusp_bringup",
        "campaign",
        "run",
        str(ROOT / "config/campaigns/paper_bench.yaml"),
        "--sim",
        "--out",
        str(out),
        "--quiet",
    ]
    t0 = time.perf_counter()
    proc = subprocess.run(
        cmd, env=isolated_ros_env(work), cwd=ROOT, capture_output=True, text=True, check=False, timeout=1800
    )
    wall = time.perf_counter() - t0
    if not (out / "campaign.json").is_file():
        sys.exit(f"bench_campaign_report: the campaign did not run: {proc.stderr.strip()[-500:]}")
    return out, wall


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--campaign", type=Path, metavar="DIR", help="an existing campaign folder (default: record one)")
    ap.add_argument("--repeat", type=int, default=3, help="timed report runs (best is kept)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="bench_report_") as tmp:
        work = Path(tmp)
        if args.campaign is not None:
            folder, rec = args.campaign, float("nan")
        else:
            folder, rec = record_paper_campaign(work)
        index = json.loads((folder / "campaign.json").read_text())
        n_runs = len(index["runs"])
        done = sum(1 for r in index["runs"].values() if r.get("status") == "completed")
        times = []
        for k in range(max(1, args.repeat)):
            out = work / f"report{k}"
            cmd = [sys.executable, "-m", "fosusp_bringup", "report", str(folder), "--out", str(out)]
            t0 = time.perf_counter()
            proc = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, check=False)
            times.append(time.perf_counter() - t0)
            if proc.returncode != 0:
                sys.exit(f"bench_campaign_report: fosusp report failed: {proc.stderr.strip()}")
        sys.path.insert(0, str(ROOT / "bringup_scripts/src"))
        from fosusp_bringup.campaign_report import load_campaign_results, write_campaign_report

        t0 = time.perf_counter()
        res = load_campaign_results(folder)
        t_read = time.perf_counter() - t0
        t0 = time.perf_counter()
        write_campaign_report(res, work / "report_inproc")
        t_write = time.perf_counter() - t0
        size = (work / "report0" / "report.html").stat().st_size
        best = min(times)
        verdict = "PASS" if best < TARGET_S else "FAIL"
        rows = [
            ("campaign", f"{index['name']} ({folder})"),
            ("runs", f"{done} completed of {n_runs}"),
            ("recording (graph)", "given" if math.isnan(rec) else f"{rec:.1f} s"),
            ("fosusp report, best", f"{best:.2f} s of {len(times)} ({', '.join(f'{t:.2f}' for t in times)})"),
            ("  in process: read bags", f"{t_read:.2f} s"),
            ("  in process: figures + files", f"{t_write:.2f} s"),
            ("report.html", f"{size / 1e6:.2f} MB"),
            ("target", f"< {TARGET_S:g} s: {verdict}"),
        ]
        w = max(len(a) for a, _ in rows)
        for a, b in rows:
            print(f"{a.ljust(w)}  {b}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
