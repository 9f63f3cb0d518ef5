"""The loop floor benchmark's C loop counts misses by the graph's rule (tests/benchmarks/loop_floor.py).

The figures of a run depend on the machine, so these tests check the counting with cases whose
answer does not: a model slower than the period misses every cycle it can, and every sample of
a run is answered and timed.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))
import loop_floor


@pytest.fixture(scope="module")
def exe(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return loop_floor.build(tmp_path_factory.mktemp("loop_floor"))


def test_a_model_slower_than_the_period_misses_every_cycle_after_the_first(exe: Path) -> None:
    # Apart: on one CPU the spinning model would hold the rig back under SCHED_FIFO.
    cpus = sorted(os.sched_getaffinity(0))
    r = loop_floor.run(exe, 1.0, loop_floor.Placement("apart", cpus[0], cpus[-1], False), work=1.5e-3)
    assert r["cycles"] == 1000
    # Tick 0 waits for no answer; from tick 1 on, each answer is due 1 ms after its sample.
    assert r["late_answer"] == r["cycles"] - 1
    assert r["misses"] >= r["cycles"] - 1
    assert r["on_time_pct"] == pytest.approx(100.0 * (1 - r["misses"] / r["cycles"]))
    assert r["p50_ms"] > 1.0  # the backlog grows by 0.5 ms a cycle


def test_every_sample_of_a_run_is_answered_and_timed(exe: Path) -> None:
    r = loop_floor.run(exe, 1.0, loop_floor.Placement("sleeping", 0, 0, False))
    assert r["answered"] == r["cycles"] == 1000
    assert 0.0 < r["p50_ms"] <= r["p99_ms"] <= r["max_ms"]
    assert r["misses"] <= r["late_answer"] + r["late_publish"]
    assert r["longest_group"] <= r["misses"] and r["groups"] <= r["misses"]
    assert set(r["steal_s"]) >= {"cpu"}


def test_bad_arguments_are_refused_with_the_usage(exe: Path) -> None:
    proc = subprocess.run([str(exe), "1"], check=False, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "usage: loop_floor SECONDS RIG_CPU MODEL_CPU" in proc.stderr
    proc = subprocess.run([str(exe), "0.001", "0", "0", "0", "0", "0"], check=False, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "fewer than 2 cycles" in proc.stderr


def test_no_c_compiler_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CC", "no-such-cc")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(loop_floor.FloorUnavailable, match=r"no C compiler found \(\$CC, cc, gcc\)"):
        loop_floor.build(tmp_path)
    assert not (tmp_path / "loop_floor").exists()
