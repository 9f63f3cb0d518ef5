"""The loop floor benchmark's C loop counts misses by the graph's rule (tests/benchmarks/loop_floor.py).

The figures of a run depend on the machine, so these tests check the counting with cases whose
answer does not: a model slower than the period misses every cycle it can, a rig that wakes
after its ticks publishes every sample late, and a model that keeps up is in by most ticks.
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


def _apart() -> loop_floor.Placement:
    # On two CPUs: on one, a spinning model would hold the rig back under SCHED_FIFO.
    cpus = sorted(os.sched_getaffinity(0))
    return loop_floor.Placement("apart", cpus[0], cpus[-1], False)


def test_a_model_slower_than_the_period_misses_every_cycle_after_the_first(exe: Path) -> None:
    r = loop_floor.run(exe, 1.0, _apart(), work=1.5e-3)
    assert r["cycles"] == 1000
    # Tick 0 waits for no answer; from tick 1 on, each answer is due 1 ms after its sample.
    assert r["late_answer"] == r["cycles"] - 1
    assert r["p50_ms"] > 1.0  # the backlog grows by 0.5 ms a cycle


def test_a_model_that_keeps_up_is_in_by_the_tick(exe: Path) -> None:
    r = loop_floor.run(exe, 1.0, _apart())
    # Answering takes microseconds: even a busy machine lets most of 1000 answers in on time.
    assert r["late_answer"] < r["cycles"] // 2
    assert r["answered"] == r["cycles"] == 1000  # the last answers are waited for, however late
    assert 0.0 < r["p50_ms"] <= r["p99_ms"] <= r["max_ms"]


def test_a_rig_that_wakes_after_its_tick_publishes_every_sample_late(exe: Path) -> None:
    # margin < 0: the rig sleeps 0.6 ms past each tick, beyond the 0.5 ms tolerance.
    r = loop_floor.run(exe, 0.5, _apart(), margin=-6e-4)
    assert r["late_publish"] == r["cycles"] == 500
    assert r["misses"] == r["cycles"] and r["on_time_pct"] == 0.0
    assert r["groups"] == 1 and r["longest_group"] == r["cycles"]


def test_bad_arguments_are_refused_with_the_usage(exe: Path) -> None:
    proc = subprocess.run([str(exe), "1"], check=False, capture_output=True, text=True)
    assert proc.returncode == 2
    assert "usage: loop_floor SECONDS RIG_CPU MODEL_CPU RIG_PRIO MODEL_PRIO" in proc.stderr
    for bad in (["0.001", "0", "0", "0", "0", "0", "0", "0"], ["1", "0", "0", "99", "0", "0", "0", "0"]):
        proc = subprocess.run([str(exe), *bad], check=False, capture_output=True, text=True)
        assert proc.returncode == 2, bad
        assert "SECONDS must be 0.002 .. 3600 and the priorities 0 .. 98" in proc.stderr


def test_a_failed_run_is_reported_with_its_arguments_and_message(exe: Path) -> None:
    bad = loop_floor.Placement("bad priority", 0, 0, False, rig_priority=99)
    expected = r"loop_floor 1.0 0 0 99 50 0 .* exited 2: loop_floor: SECONDS"
    with pytest.raises(loop_floor.FloorUnavailable, match=expected):
        loop_floor.run(exe, 1.0, bad)


def test_no_c_compiler_is_a_clear_error(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("CC", "no-such-cc")
    monkeypatch.setenv("PATH", str(tmp_path))
    with pytest.raises(loop_floor.FloorUnavailable, match=r"no C compiler found \(\$CC, cc, gcc\)"):
        loop_floor.build(tmp_path)


def test_a_failed_compile_gives_the_compiler_output(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    broken = tmp_path / "broken.c"
    broken.write_text("int main(void) { return undeclared; }\n")
    monkeypatch.setattr(loop_floor, "SOURCE", broken)
    with pytest.raises(loop_floor.FloorUnavailable, match=r"(?s)failed to build broken\.c \(exit 1\): .*undeclared"):
        loop_floor.build(tmp_path)
    assert not (tmp_path / "loop_floor").exists()
