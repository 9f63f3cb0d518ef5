"""Realtime mode: the rig's absolute-deadline loop at 1 kHz on the wall clock, closed through DDS.

The latency and deadline targets are the benchmark's (tests/benchmarks/bench_graph.py): a test
cannot hold a shared CI machine to them. What must hold anywhere: the run keeps the wall clock,
every sample reaches every node (no sequence gap, no lost sample), every circuit state's
latency is measured, and the graph shuts down clean.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest
from conftest import fifo_allowed, isolated_ros_env
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession, RunProgress

pytestmark = pytest.mark.solo  # wall-clock bounds: run alone (see tests/conftest.py)

ROOT = Path(__file__).resolve().parents[2]
_LIMIT_S = 90


def test_realtime_keeps_the_wall_clock_and_loses_no_sample(tmp_path: Path) -> None:
    # Late circuit states are deadline misses here, counted, not faults (missing_limit high).
    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(
        mode="realtime", liveliness_lease=0.5, nodes={"sim_rig": {"missing_limit": 5000}}
    )
    spec = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 4.0, "seed": 2}, "band_limit": 25.0}
    session = BenchSession(config, out=tmp_path / "session", env=isolated_ros_env(tmp_path))
    g = session.graph
    rates: list[str] = []

    def rate_at_2_5_s(p: RunProgress) -> None:
        if p.bench_time >= 2.5 and not rates:
            rates.append(g.status_line())

    try:
        session.start()
        scheduling, warnings, held = dict(g.scheduling), list(g.warnings), g.cpu_latency_held
        record = session.run(spec, run_id="rt", on_progress=rate_at_2_5_s, timeout=60.0)
        result = record.result
    finally:
        forced = session.close()
    assert forced == [] and g.leftover_shm == []
    assert result.outcome == "finished", result.reason
    assert held == os.access("/dev/cpu_dma_latency", os.W_OK) and not g.cpu_latency_held  # released at shutdown
    # The loop runs with the shipped realtime: section, or the launcher says what it could not do.
    if fifo_allowed():
        assert scheduling["sim_rig"].startswith("FIFO 50") and scheduling["circuit_model"].startswith("FIFO 50")
        assert scheduling["actuator"] == "FIFO 40" and scheduling["daq"].startswith("normal")
        if (os.cpu_count() or 1) >= 2:
            assert scheduling["sim_rig"].endswith("CPUs 0") and scheduling["circuit_model"].endswith("CPUs 1")
            assert scheduling["daq"] == "normal"
        assert not [w for w in warnings if "SCHED_FIFO" in w], warnings
        assert not [w for w in warnings if "CPUs" in w] or (os.cpu_count() or 1) < 2, warnings
    else:
        assert all(v.startswith("normal") for v in scheduling.values()), scheduling
        assert sum("SCHED_FIFO priority" in w for w in warnings) == 3, warnings
    rig = result.summaries["sim_rig"]
    assert rig["mode"] == "realtime"
    n = 4000
    # The rig keeps the clock until the actuator's end of stream arrives: a late one adds held
    # samples (counted as late commands), it never drops any.
    assert result.summaries["actuator"]["commands"] == n
    samples = rig["samples"]
    recorded = record.data.samples
    assert recorded is not None
    assert samples >= n and len(recorded) == samples
    np.testing.assert_array_equal(recorded.seq, np.arange(samples))
    # The wall clock: one sample per millisecond.
    assert 0.97 < rig["realtime_factor"] < 1.01, rig["realtime_factor"]
    gaps = result.sequence_gaps()
    assert sum(gaps.values()) == 0, gaps
    assert sum(rig["missed_samples"].values()) == 0
    lat = rig["latency_s"]
    # Every answer that came back before the end was timed (on a loaded machine the circuit
    # model's last answers may trail the end of the run: late, but never out of sequence).
    assert 0.5 * samples <= lat["count"] <= samples
    assert 0.0 < lat["p50"] <= lat["p99"] <= lat["max"] < 1.0
    assert 0 <= rig["deadline_misses"] <= samples
    per_s = rig["deadline_misses_per_s"]  # when they came, one count per second of bench time
    assert len(per_s) == int(np.ceil(samples / 1000)) and sum(per_s) == rig["deadline_misses"], per_s
    # The status line gives the host's steal (a virtual machine's) only when there is any.
    assert all(re.fullmatch(r"host steal \d+ ms", part) for part in rates[0].split(" | ") if "steal" in part)
    assert "realtime | sim_rig " in rates[0]
    rig_rate = float(rates[0].split("sim_rig ")[1].split(" Hz")[0])
    assert 900.0 < rig_rate < 1100.0, rates[0]
    print(
        f"\nrealtime: latency p50 {lat['p50'] * 1e3:.3f} ms, p99 {lat['p99'] * 1e3:.3f} ms, "
        f"max {lat['max'] * 1e3:.3f} ms, deadline misses {rig['deadline_misses']} of {samples}"
    )
