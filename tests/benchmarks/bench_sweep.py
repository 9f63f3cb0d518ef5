"""Benchmark: the 50 x 50 k x c study (2,500 points, three exact RMS indices) on every executor.

Run as a plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_sweep.py [--repeat N]

Side by side, best of N wall times of ``run_study`` on ``config/studies/k_c_grid.yaml`` without
a cache (every point computed each time):

- in-process (one core, the baseline of the speed-ups);
- the process pool with 1 and 2 workers, warm (pool started once) and cold (pool start
  included, what one ``fosusp sweep`` pays);
- Dask distributed on a LocalCluster (TCP on 127.0.0.1) with 1 and 2 single-threaded worker
  processes, warm; the cluster start is printed separately;
- the whole command, ``python -m fosusp_bringup sweep k_c_grid.yaml`` (interpreter start,
  imports, pool start, the run, the Parquet file), for the record.

Every executor's table is checked to equal the in-process one bit for bit. The target of
issue 7 is < 5 s for the study on the process pool of this 2-core machine, cold; the script
prints PASS or FAIL against it and, like the other benchmarks, always exits 0: it reports, it
does not gate.
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from fosusp_core.executors import DaskExecutor, InProcessExecutor, ProcessPool, cpu_count
from fosusp_core.result_stores import MemoryStore
from fosusp_core.study_parse import load_study
from fosusp_core.sweep import SweepResult, run_study

ROOT = Path(__file__).resolve().parents[2]
STUDY = ROOT / "config" / "studies" / "k_c_grid.yaml"
TARGET_S = 5.0


def best(fn: Callable[[], SweepResult], repeat: int) -> tuple[float, SweepResult]:
    """Best wall time [s] of ``repeat`` calls, and the last result."""
    out, res = math.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = fn()
        out = min(out, time.perf_counter() - t0)
    assert res is not None
    return out, res


def same(a: SweepResult, b: SweepResult) -> bool:
    return list(a.table.columns) == list(b.table.columns) and all(
        np.array_equal(np.asarray(a.column(n)), np.asarray(b.column(n))) for n in a.table.columns
    )


def _load() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "n/a"


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3, help="best of N (default 3)")
    args = ap.parse_args()
    study = load_study(STUDY)
    n = math.prod(study.grid_shape())
    print(f"study {STUDY.relative_to(ROOT)}: {n} points, objectives {[o.name for o in study.objectives]}")
    print(f"machine: {cpu_count()} usable cores, load average {_load()}, repeat {args.repeat} (best of)")

    rows: list[tuple[str, int, float | None, float, bool]] = []
    t_in, ref = best(lambda: run_study(study, executor=InProcessExecutor(), store=MemoryStore()), args.repeat)
    rows.append(("in-process", 1, None, t_in, True))

    cold: dict[int, float] = {}
    for w in (1, 2):
        with ProcessPool(w) as pool:
            t, res = best(lambda pool=pool: run_study(study, executor=pool, store=MemoryStore()), args.repeat)
            rows.append(("process pool, warm", w, None, t, same(res, ref)))

        def cold_run(w: int = w) -> SweepResult:
            with ProcessPool(w) as p:
                return run_study(study, executor=p, store=MemoryStore())

        t, res = best(cold_run, args.repeat)
        cold[w] = t
        rows.append(("process pool, cold (start included)", w, None, t, same(res, ref)))

    for w in (1, 2):
        t0 = time.perf_counter()
        with DaskExecutor(local_workers=w) as ex:
            start = time.perf_counter() - t0
            t, res = best(lambda ex=ex: run_study(study, executor=ex, store=MemoryStore()), args.repeat)
        rows.append(("dask LocalCluster (tcp 127.0.0.1), warm", w, start, t, same(res, ref)))

    cli = math.inf
    env = {**os.environ, "FOSUSP_ROOT": str(ROOT)}
    for _ in range(args.repeat):
        with tempfile.TemporaryDirectory() as out:
            cmd = [sys.executable, "-m", "fosusp_bringup", "sweep", str(STUDY), "--out", out, "--no-progress"]
            t0 = time.perf_counter()
            rc = subprocess.call(cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL)
            if rc == 0:
                cli = min(cli, time.perf_counter() - t0)

    print()
    head = f"{'executor':<44}{'workers':>8}{'start [s]':>11}{'run [s]':>10}{'points/s':>11}{'speed-up':>10}  same"
    print(head)
    print("-" * len(head))
    for name, w, start, t, ok in rows:
        s = f"{start:11.2f}" if start is not None else f"{'':>11}"
        print(f"{name:<44}{w:>8}{s}{t:10.3f}{n / t:11.0f}{t_in / t:10.2f}  {'yes' if ok else 'NO'}")
    if math.isfinite(cli):
        print(f"{'fosusp sweep (whole command, process pool)':<44}{cpu_count():>8}{'':>11}{cli:10.3f}{n / cli:11.0f}")
    print()
    t2 = cold[2] if cpu_count() >= 2 else cold[1]
    verdict = "PASS" if t2 < TARGET_S else "FAIL"
    print(
        f"{verdict}: 2,500-point k x c study on the process pool, start included: {t2:.2f} s (target < {TARGET_S:g} s)"
    )
    if not all(ok for *_, ok in rows):
        print("FAIL: an executor's table differs from the in-process one")
    return 0


if __name__ == "__main__":
    sys.exit(main())
