"""Steal time read from /proc/stat: the figure fosusp up and the benchmarks put beside missed cycles."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
from fosusp_bringup.host_steal import describe, steal_s, steal_since

TICK = os.sysconf("SC_CLK_TCK")
# user nice system idle iowait irq softirq steal guest guest_nice
_STAT = """cpu  100 0 50 9000 3 0 2 {total} 0 0
cpu0 50 0 25 4500 1 0 1 {cpu0} 0 0
cpu1 50 0 25 4500 2 0 1 {cpu1} 0 0
intr 12345 0 0
ctxt 999
"""


def _stat(tmp_path: Path, cpu0: int, cpu1: int) -> Path:
    path = tmp_path / "stat"
    path.write_text(_STAT.format(total=cpu0 + cpu1, cpu0=cpu0, cpu1=cpu1))
    return path


def test_the_steal_column_is_read_per_cpu_in_seconds(tmp_path: Path) -> None:
    got = steal_s(_stat(tmp_path, 3 * TICK, TICK))
    assert got == {"cpu": pytest.approx(4.0), "cpu0": pytest.approx(3.0), "cpu1": pytest.approx(1.0)}
    assert describe(got) == "4000 ms (cpu0 3000, cpu1 1000)"


def test_steal_since_an_earlier_reading_is_the_difference(tmp_path: Path) -> None:
    before = steal_s(_stat(tmp_path, TICK, 0))
    after = steal_s(_stat(tmp_path, TICK + TICK // 2, TICK // 4))
    delta = {cpu: after[cpu] - before[cpu] for cpu in after}
    assert delta["cpu0"] == pytest.approx((TICK // 2) / TICK) and delta["cpu1"] == pytest.approx((TICK // 4) / TICK)
    real = steal_since(steal_s())  # this machine: never negative, and every CPU it has
    assert all(v >= 0 for v in real.values()) and (not real or "cpu" in real)


def test_no_stat_or_no_steal_column_reads_as_nothing(tmp_path: Path) -> None:
    assert steal_s(tmp_path / "missing") == {}
    old = tmp_path / "old"
    old.write_text("cpu  100 0 50 9000\ncpu0 100 0 50 9000\n")  # a kernel before the steal column
    assert steal_s(old) == {}
    assert describe({}) == "not reported by this kernel"
