"""The passivity guard on the real multi-process graph (lockstep): a late emulated drive is stopped.

An emulated FO-ISD network behind a 150 ms loop delay (the cDAQ's buffered AO) pumps energy
into the strut; the circuit model's passivity observer trips, the actuator ramps to rest, the
drive is switched off, and the reason and the energy trace are in the run's bag. The same run
with a 1 ms delay completes a 60 s Class C road at 20 m/s without a trip.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from fosusp_bringup.graph import RunResult
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.session import BenchSession
from fosusp_core.contract import COMMAND_TOPIC
from fosusp_core.records import read_run

from tests.conftest import isolated_ros_env

_LIMIT_S = 300  # a 40-60 s lockstep run with its recorder, on a loaded machine
ROOT = Path(__file__).resolve().parents[2]


def _spec(duration: float) -> dict[str, Any]:
    return {
        "road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": duration, "seed": 2},
        "band_limit": 25.0,
    }


def _record(tmp: Path, delay: float, duration: float, run_id: str) -> tuple[RunResult, Path]:
    config = load_config(ROOT / "config" / "bench_sim.yaml").with_(
        nodes={"sim_rig": {"drive": {"delay": delay}, "circuit_timeout": 2.0}, "actuator": {"watchdog_timeout": 3.0}}
    )
    home = tmp / run_id
    with BenchSession(config, out=home, env=isolated_ros_env(home)) as bench:
        manifest = {"speed": 20.0, "road_seed": 2, "suspension": {"name": "fo_isd"}}
        record = bench.run(_spec(duration), run_id=run_id, manifest=manifest, timeout=240.0)
    return record.result, record.bag


@pytest.fixture(scope="module")
def safe_run(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[RunResult, Path]]:
    yield _record(tmp_path_factory.mktemp("guard"), 0.001, 60.0, "delay1ms")


def test_with_a_1_ms_delay_a_60_s_run_completes_and_the_guard_never_trips(safe_run: tuple[RunResult, Path]) -> None:
    result, bag = safe_run
    assert result.outcome == "finished", result.reason
    assert result.summaries["circuit_model"]["guard"]["tripped"] is False
    state = read_run(bag).topics["/rig/circuit/state"]
    assert state.count == 60_000  # 60 s (the ramps are inside the run), every answer recorded
    assert not state["guard_tripped"].any()
    # The port absorbed energy (a passive network): what it delivered over the run is negative.
    assert state["delivered_energy"][-1] < -1.0
    assert state["delivered_window"].max() < result.summaries["circuit_model"]["guard"]["energy_limit_J"]


def test_with_150_ms_the_guard_stops_the_run_before_the_ride_grows(
    safe_run: tuple[RunResult, Path], tmp_path: Path
) -> None:
    result, bag = _record(tmp_path, 0.150, 20.0, "delay150ms")
    assert result.outcome == "fault"
    assert "passivity guard" in result.reason, result.reason
    guard = result.summaries["circuit_model"]["guard"]
    assert guard["tripped"] and guard["loop_delay_s"] == pytest.approx(0.150)
    # The actuator ramped to rest within its limits and the run ended there.
    run = read_run(bag)
    commands = run.topics[COMMAND_TOPIC]
    z, v = commands["displacement"], commands["velocity"]
    assert abs(v[-1]) < 1e-9 and abs(z[-1] - z[-2]) < 1e-9
    actuator = result.summaries["actuator"]
    assert actuator["outcome"] == "fault" and "passivity guard" in actuator["reason"]
    # Before any working-space sample exceeded twice the 1 ms run's peak.
    safe_peak = float(np.abs(read_run(safe_run[1]).samples["working_space"]).max())
    ws = run.samples["working_space"]
    assert float(np.abs(ws).max()) < 2 * safe_peak, (float(np.abs(ws).max()), safe_peak)
    # The drive current went to zero once the guard tripped, and the bag holds the reason and the trace.
    state = run.topics["/rig/circuit/state"]
    tripped = np.flatnonzero(state["guard_tripped"])
    assert tripped.size and np.all(state["current"][tripped] == 0.0)
    assert state["delivered_energy"][tripped[0]] > guard["energy_limit_J"] or (
        state["delivered_window"][tripped[0]] > guard["energy_limit_J"]
    )
    status = run.topics["/rig/circuit/status"]
    assert status.count >= 1
    assert run.manifest is not None and run.manifest.outcome != "completed"
    print(
        f"\nguard tripped at sample {int(state['seq'][tripped[0]])}; ws peak {np.abs(ws).max() * 1e3:.1f} mm "
        f"against {safe_peak * 1e3:.1f} mm with 1 ms"
    )
