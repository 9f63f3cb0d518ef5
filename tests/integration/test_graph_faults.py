"""Faults on the multi-process graph: unsafe profiles, e-stop, a killed circuit model, bad parameters.

Real node processes in an isolated ROS environment, the bench configuration as shipped
(``config/bench_sim.yaml``: lockstep, liveliness lease and circuit timeout 30 ms). The kill test
uses it as it is; the graph shared by the other tests has a long liveliness lease, because a
CI machine loaded enough to starve a live circuit model for 30 ms would make it look dead (the
kill test shows the detection; the others must not depend on the machine's load).
"""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import isolated_ros_env
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.node_logs import bring_up_folders, latest
from fosusp_bringup.session import BenchSession, RunProgress, RunRecord
from fosusp_bringup.up_cmd import stopped_lines
from fosusp_core.actuation import (
    PHASE_DONE,
    PHASE_STOPPING,
    ActuatorLimits,
    UnsafeProfileError,
    finite_differences,
    plan_run,
)
from fosusp_core.contract import CIRCUIT_STATUS_TOPIC, COMMAND_TOPIC, Refusal, RunState, StopCause

ROOT = Path(__file__).resolve().parents[2]
FS = 1000.0
ROAD = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 20.0, "seed": 5}, "band_limit": 25.0}
_LIMIT_S = 150


def _config() -> Any:
    return load_config(ROOT / "config" / "bench_sim.yaml")


def _limits(config: Any) -> ActuatorLimits:
    lim = config.node("actuator")["limits"]
    return ActuatorLimits(
        stroke=lim["stroke"], velocity=lim["velocity"], acceleration=lim["acceleration"], stop_time=lim["stop_time"]
    )


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BenchSession]:
    home = tmp_path_factory.mktemp("faults")
    session = BenchSession(_config().with_(liveliness_lease=0.5), out=home / "session", env=isolated_ros_env(home))
    session.start()
    try:
        yield session
    finally:
        forced = session.close()
        assert forced == [] and session.graph.leftover_shm == [], _shm_report(session.graph)


@pytest.fixture
def graph(bench: BenchSession) -> Graph:
    return bench.graph


def _shm_report(g: Graph) -> str:
    """What a failed shared-memory check needs: who exited how, and who had each left file mapped."""
    made = g.leftover_made
    mapped = {
        f: (sorted(n for n, files in g.shm_by_process.items() if f in files), f"made {made.get(f, 0.0):+.3f} s")
        for f in g.leftover_shm
    }
    return f"left {mapped}; exit codes {g.exit_codes()}; forced {g.forced}; killed {g.killed}"


def _assert_smooth_stop(record: RunRecord, limits: ActuatorLimits, stop_index: int) -> float:
    """The commands after ``stop_index`` come to rest within the stop time, every limit kept.

    Returns the time to rest [s].
    """
    commands = record.data.topics[COMMAND_TOPIC]  # as the run's bag recorded them
    z, phase = commands["displacement"], commands["phase"]
    np.testing.assert_array_equal(commands["seq"], np.arange(z.size))
    v, a = finite_differences(z, FS)
    assert np.max(np.abs(z)) <= limits.stroke
    assert np.max(np.abs(v)) <= limits.velocity, float(np.max(np.abs(v)))
    assert np.max(np.abs(a)) <= limits.acceleration, float(np.max(np.abs(a)))
    after = phase[stop_index:]
    assert after[-1] == PHASE_DONE
    assert set(np.unique(after[:-1])) == {PHASE_STOPPING}
    assert stop_index > 1000  # well into the run, past the ramp-in
    moving = np.flatnonzero(np.abs(np.diff(z)) > 0)
    t_rest = (moving[-1] + 1 - stop_index) / FS
    assert np.all(np.diff(z[moving[-1] + 1 :]) == 0)  # and it holds still at the end
    return float(t_rest)


# ---------------------------------------------------------------------------- pre-flight refusals
def _profile(tmp_path: Path, name: str, z: np.ndarray) -> dict[str, Any]:
    t = np.arange(z.size) / FS
    path = tmp_path / f"{name}.csv"
    np.savetxt(path, np.column_stack([t, z]), delimiter=",", header="time [s], displacement [m]")
    return {"road": {"type": "file", "path": str(path)}}


_T = np.arange(4000) / FS
UNSAFE = {
    "stroke": 0.15 * np.sin(2 * np.pi * 0.25 * _T),  # slow, but beyond the 0.1 m stroke
    "velocity": 0.05 * np.sin(2 * np.pi * 5.0 * _T),  # 1.57 m/s peak
    "acceleration": 0.003 * np.sin(2 * np.pi * 40.0 * _T),  # 190 m/s^2 peak, 0.75 m/s
}


@pytest.mark.parametrize("quantity", sorted(UNSAFE))
def test_an_unsafe_profile_is_refused_before_anything_moves(graph: Graph, tmp_path: Path, quantity: str) -> None:
    spec = _profile(tmp_path, quantity, UNSAFE[quantity])
    cfg = graph.config.node("actuator")
    with pytest.raises(UnsafeProfileError) as expected:
        plan_run(UNSAFE[quantity], FS, _limits(graph.config), ramp_in=cfg["ramp_in"], ramp_out=cfg["ramp_out"])
    e = expected.value
    assert e.quantity == quantity
    assert graph.monitor is not None
    before = graph.monitor.rig_status
    result = graph.start_run(spec, run_id=f"unsafe-{quantity}")
    assert not result.accepted and result.outcome == "refused" and result.refusal == Refusal.UNSAFE_PROFILE
    assert result.message == str(e)  # the first offending time and value, as the core found them
    assert f"{quantity} " in result.message and f"t = {e.time:.4f} s" in result.message
    assert f"{e.value:+.6g}" in result.message
    held = time.monotonic() + 0.3  # a refused profile must not move the rig at any time after it
    while time.monotonic() < held:
        after = graph.monitor.rig_status
        assert after.state == RunState.ARMED and after.seq >= before.seq and after.run_id == before.run_id
        time.sleep(0.01)


def test_lockstep_takes_the_lockstep_section_and_no_priority(graph: Graph) -> None:
    # Under SCHED_FIFO a lockstep loop would take every cycle the CPUs have, the DAQ's and the
    # launcher's included: the realtime section's priorities are not applied, the lockstep
    # section's CPUs are.
    assert graph.config.scheduling("realtime").priority and not graph.paced and graph.section == "lockstep"
    assert not any(s.startswith("FIFO") for s in graph.scheduling.values()), graph.scheduling
    cpus = graph.config.scheduling("lockstep").cpus
    if {c for want in cpus.values() for c in want} <= os.sched_getaffinity(0):
        for name in graph.scheduling:
            want = cpus[name]
            assert graph.scheduling[name] == f"normal, CPUs {','.join(map(str, want))}", graph.scheduling
        assert graph.warnings == [] or all("cpu_dma_latency" in w for w in graph.warnings), graph.warnings


def test_a_bad_run_spec_is_refused_with_its_key(graph: Graph) -> None:
    result = graph.start_run({"road": {"type": "iso8608", "class": "Q", "speed": 20.0, "duration": 5.0}})
    assert not result.accepted and result.refusal == Refusal.BAD_SPEC
    assert "road class" in result.message and "'Q'" in result.message


def test_parameters_are_checked_when_set(graph: Graph) -> None:
    ((ok, why),) = graph.set_parameters("actuator", {"limits.stroke": 5.0})
    assert not ok and "limits.stroke" in why and "Max: 1.0" in why, why
    ((ok, why),) = graph.set_parameters("sim_rig", {"mode": "fast"})
    assert not ok and "'lockstep', 'realtime'" in why, why
    ((ok, why),) = graph.set_parameters("circuit_model", {"oustaloup.cells": 0})
    assert not ok, why
    ((ok, why),) = graph.set_parameters("actuator", {"watchdog_timeout": 0.6})
    assert ok, why
    ((ok, why),) = graph.set_parameters("actuator", {"watchdog_timeout": 0.5})
    assert ok, why


# ---------------------------------------------------------------------------- e-stop
def test_estop_brings_the_command_to_rest_within_half_a_second(bench: BenchSession) -> None:
    rest: list[float] = []

    def stop_at_4_s(p: RunProgress) -> None:
        if p.bench_time >= 4.0 and not rest:
            rest.append(bench.estop("test stop"))

    record = bench.run(ROAD, run_id="estop", on_progress=stop_at_4_s)
    assert rest and 0.0 < rest[0] <= 0.5, rest
    assert record.outcome == "estop" and record.failed
    assert record.reason == "e-stop: test stop" and record.cause is StopCause.ESTOP
    summary = record.summaries["actuator"]
    t_rest = _assert_smooth_stop(record, _limits(bench.graph.config), int(summary["stop_index"]))
    assert t_rest <= 0.5, t_rest
    assert t_rest <= rest[0] + 1e-9
    assert record.data.samples is not None
    assert len(record.data.samples) == summary["commands"]  # the rig played every command
    print(f"\ne-stop at sample {summary['stop_index']}: command at rest after {t_rest * 1e3:.0f} ms (bench time)")


def test_a_stop_request_ends_the_run_early_as_finished_with_its_cause(bench: BenchSession) -> None:
    asked: list[bool] = []

    def stop_at_1_s(p: RunProgress) -> None:
        if p.bench_time >= 1.0 and not asked:
            asked.append(bench.stop("enough"))

    record = bench.run(ROAD, run_id="stopped", on_progress=stop_at_1_s)
    assert asked == [True] and not bench.stop("again")  # no run in progress now
    assert record.outcome == "finished" and not record.failed
    assert record.cause is StopCause.STOP_REQUEST and record.reason == "stopped on request: enough"
    manifest = record.data.manifest
    assert manifest is not None and manifest.outcome == "stopped" and manifest.reason == record.reason
    assert manifest.stop_cause is StopCause.STOP_REQUEST  # the bag says why, as a code
    actuator = record.summaries["actuator"]
    assert actuator["cause"] == "stop_request" and actuator["commands"] < actuator["planned_samples"]
    _assert_smooth_stop(record, _limits(bench.graph.config), int(actuator["stop_index"]))


# ---------------------------------------------------------------------------- run after a failed run
def test_after_a_faulted_run_the_rig_shows_the_fault_and_the_next_run_starts(bench: BenchSession) -> None:
    # A campaign goes on after a failed run on the same graph: the rig keeps showing the fault
    # (its loop is still wired) and the actuator starts the next run on it. The fault is injected
    # as the circuit model would report one, on its status topic, naming the run.
    from bench_nodes.qos import STATUS
    from fosusp_interfaces.msg import RigStatus

    g = bench.graph
    assert g.monitor is not None
    short = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 4.0, "seed": 5}, "band_limit": 25.0}
    pub = g.monitor.node.create_publisher(RigStatus, CIRCUIT_STATUS_TOPIC, STATUS)
    try:
        end = time.monotonic() + 20.0
        while pub.get_subscription_count() < 2:  # the rig's and the actuator's readers, at least
            assert time.monotonic() < end, "the injected status never matched the rig and the actuator"
            time.sleep(0.02)
        injected: list[str] = []

        def fault_at_1_s(p: RunProgress) -> None:
            if p.bench_time >= 1.0 and not injected:
                msg = RigStatus()
                msg.state, msg.run_id = RunState.FAULT, p.run_id
                msg.reason, msg.cause = "injected by the test", StopCause.CIRCUIT_ERROR
                pub.publish(msg)
                injected.append(p.run_id)

        failed = bench.run(short, run_id="faulted", on_progress=fault_at_1_s)
    finally:
        g.monitor.node.destroy_publisher(pub)
    assert injected == ["faulted"]
    assert failed.outcome == "fault" and failed.cause is StopCause.CIRCUIT_ERROR, (failed.outcome, failed.reason)
    assert failed.reason.endswith("injected by the test"), failed.reason
    rig = failed.summaries["sim_rig"]
    assert rig["outcome"] == "fault" and rig["cause"] == "circuit_error"
    shown = g.monitor.rig_status
    assert shown.state == RunState.FAULT and shown.run_id == "faulted" and shown.cause == StopCause.CIRCUIT_ERROR

    # Without the fault's rig state accepted the actuator would refuse RIG_NOT_ARMED (retried, then raised).
    t0 = time.monotonic()
    after = bench.run(short, run_id="after-fault")
    assert after.outcome == "finished" and after.cause is StopCause.NONE and not after.failed
    assert after.summaries["sim_rig"]["outcome"] == "finished"
    assert len(after.data.samples) == after.summaries["actuator"]["commands"] == 4000
    print(f"\nthe run after the faulted one started and finished in {time.monotonic() - t0:.1f} s")


# ---------------------------------------------------------------------------- a killed circuit model
@pytest.mark.solo
def test_a_killed_circuit_model_faults_the_run_and_the_actuator_ramps_to_rest(tmp_path: Path) -> None:
    # A process SIGKILLed while it held its shared-memory port's lock holds every write to it
    # for Fast DDS's interprocess lock timeout (1 s) on each try, until the port is dropped: the
    # rig's samples (which the circuit model reads too) can stop for seconds (seen: 2.3 s), and
    # the actuator's watchdog then stops the run before the rig's fault reaches it. The watchdog
    # is the killed-rig test's subject; here it waits longer than any such pause.
    config = _config().with_(nodes={"actuator": {"watchdog_timeout": 12.0}})
    session = BenchSession(config, out=tmp_path / "session", env=isolated_ros_env(tmp_path))
    g = session.graph
    killed: list[float] = []

    def kill_at_2_s(p: RunProgress) -> None:
        if p.bench_time >= 2.0 and not killed:
            killed.append(g.kill("circuit_model", signal.SIGKILL))

    try:
        session.start()
        record = session.run(ROAD, run_id="kill", on_progress=kill_at_2_s, timeout=60.0)
        result = record.result
        t_kill = killed[0]
    finally:
        forced = session.close()
    assert forced == []
    assert g.exit_codes()["circuit_model"] == -signal.SIGKILL
    assert {n: c for n, c in g.exit_codes().items() if n != "circuit_model"} == {"sim_rig": 0, "daq": 0, "actuator": 0}
    # The killed process left its shared memory; only its, and the shutdown removed it.
    killed = g.shm_by_process["circuit_model"]
    assert g.leftover_shm and set(g.leftover_shm) <= killed, (g.leftover_shm, sorted(killed))
    assert g.reclaimed_shm == g.leftover_shm
    assert not any(Path(f).exists() for f in g.leftover_shm)

    assert result.outcome == "fault" and result.failed
    assert "circuit model input missing" in result.reason and "not alive" in result.reason, result.reason
    assert result.cause is StopCause.CIRCUIT_NOT_ALIVE  # the rig's cause, carried by the actuator's stop
    rig = result.summaries["sim_rig"]
    assert rig["cause"] == result.summaries["actuator"]["cause"] == "circuit_not_alive"
    fault = rig["fault"]
    after_due = fault["detection_latency_s"]
    after_kill = fault["detected_wall_time"] - t_kill
    held = float(rig["max_write_s"])
    print(
        f"\nfault detected {after_due * 1e3:.1f} ms after the input was due, {after_kill * 1e3:.1f} ms after the kill"
        f" (the rig's longest write took {held * 1e3:.2f} ms)"
    )
    # Within 50 ms of the input's due time, plus only the time a write to the dead process (above)
    # held the rig's loop, measured around the writes themselves.
    assert 0.0 < after_due < 0.05 + held, (after_due, held)
    assert 0.0 < after_kill < 0.05 + held, (after_kill, held)
    # The actuator ramped to rest on the rig's fault, keeping every limit, and the rig kept
    # stepping (drive off) until the actuator's stream ended.
    actuator = result.summaries["actuator"]
    assert actuator["outcome"] == "fault" and actuator["reason"].startswith("rig fault: circuit model input missing")
    t_rest = _assert_smooth_stop(record, _limits(config), int(actuator["stop_index"]))
    assert t_rest <= 0.5
    assert record.data.samples is not None
    assert rig["samples"] == actuator["commands"] == len(record.data.samples)
    assert result.summaries["daq"]["complete"]
    assert "circuit_model" not in result.summaries  # it was killed before it could write


# ---------------------------------------------------------------------------- bring-up errors
def test_a_bad_parameter_value_stops_the_bring_up_with_its_name_and_range(tmp_path: Path) -> None:
    config = _config().with_(nodes={"actuator": {"limits": {"stroke": 5.0}}})
    g = Graph(config, env=isolated_ros_env(tmp_path), run_dir=tmp_path / "runs")
    with pytest.raises(GraphError) as err:
        g.start()
    message = str(err.value)
    assert "actuator" in message and "limits.stroke" in message and "5.0" in message, message
    assert "0.0001 .. 1 m" in message, message
    assert g.exit_codes()["actuator"] == 2
    assert all(code is not None for code in g.exit_codes().values())  # every process is gone
    if not g.forced:
        assert g.leftover_shm == [], _shm_report(g)
    else:  # a loaded host: a node still starting up missed its stop in 10 s and was killed
        # What it left (and what its peers could not remove while it held it) is reclaimed.
        assert g.reclaimed_shm == g.leftover_shm, _shm_report(g)
        assert not any(Path(f).exists() for f in g.leftover_shm), _shm_report(g)


def test_a_failed_bring_up_keeps_its_node_logs_through_the_next_and_its_error_names_the_log(tmp_path: Path) -> None:
    runs = tmp_path / "runs"
    first = Graph(
        _config().with_(nodes={"actuator": {"limits": {"stroke": 5.0}}}), env=isolated_ros_env(tmp_path), run_dir=runs
    )
    with pytest.raises(GraphError) as err:
        first.start()
    log = first.log_dir / "actuator.log"
    assert first.log_dir.parent == runs / ".logs"
    assert str(err.value).endswith(f" (log: {log})"), err.value
    second = Graph(
        _config().with_(nodes={"sim_rig": {"sensors": {"acel_noise": 0.1}}}),
        env=isolated_ros_env(tmp_path),
        run_dir=runs,
    )
    with pytest.raises(GraphError, match="acel_noise"):
        second.start()
    # Both bring-ups' logs are there: the first one's cause was not overwritten by the second.
    assert second.log_dir != first.log_dir and bring_up_folders(runs / ".logs") == [first.log_dir, second.log_dir]
    assert latest(runs / ".logs") == second.log_dir
    assert "limits.stroke" in log.read_text(encoding="utf-8")
    assert "acel_noise" in (second.log_dir / "sim_rig.log").read_text(encoding="utf-8")


def test_a_node_that_does_not_stop_is_killed_said_in_its_log_and_its_shared_memory_removed(tmp_path: Path) -> None:
    g = Graph(_config().with_(liveliness_lease=0.5), env=isolated_ros_env(tmp_path), run_dir=tmp_path / "runs")
    g.start()
    try:
        os.kill(g.pids["circuit_model"], signal.SIGSTOP)  # as stuck as it gets: only SIGKILL ends it
    finally:
        forced = g.shutdown()
    log = g.procs["circuit_model"].log
    why = "circuit_model did not exit within 10 s of SIGINT, and its main thread had stopped running: killed (SIGKILL)"
    assert forced == g.forced == ["circuit_model"], _shm_report(g)
    assert g.exit_codes() == {"sim_rig": 0, "daq": 0, "circuit_model": -signal.SIGKILL, "actuator": 0}
    assert log.read_text(encoding="utf-8").splitlines()[-1] == f"[launcher] {why}"
    assert g.kill_reasons == {"circuit_model": f"{why}; where its threads were is at the end of its log: {log}"}
    # What it left (its segment, its locks, its share of the port files) is removed, nothing else.
    assert g.leftover_shm and g.reclaimed_shm == g.leftover_shm, _shm_report(g)
    assert set(g.leftover_shm) <= g.shm_by_process["circuit_model"], _shm_report(g)
    assert not any(Path(f).exists() for f in g.leftover_shm)
    lines = stopped_lines(g)
    assert lines[0] == g.kill_reasons["circuit_model"] and len(lines) == 2
    assert (
        lines[1]
        == f"all nodes stopped, {len(g.leftover_shm)} shared-memory files left behind, removed: {g.leftover_shm}"
    )


def test_an_unknown_parameter_is_not_silently_ignored(tmp_path: Path) -> None:
    config = _config().with_(nodes={"sim_rig": {"sensors": {"acel_noise": 0.1}}})
    g = Graph(config, env=isolated_ros_env(tmp_path), run_dir=tmp_path / "runs")
    with pytest.raises(GraphError, match=r"unknown parameter 'sensors\.acel_noise'"):
        g.start()
    assert g.exit_codes()["sim_rig"] == 2


@pytest.mark.solo
def test_a_killed_rig_trips_the_actuator_watchdog_which_stops_on_its_own_clock(tmp_path: Path) -> None:
    config = _config().with_(liveliness_lease=0.5)
    session = BenchSession(config, out=tmp_path / "session", env=isolated_ros_env(tmp_path))
    g = session.graph

    def kill_at_2_s(p: RunProgress) -> None:
        if p.bench_time >= 2.0 and "sim_rig" not in g.killed:
            g.kill("sim_rig", signal.SIGKILL)

    try:
        session.start()
        record = session.run(ROAD, run_id="no-rig", on_progress=kill_at_2_s, timeout=60.0)
        result = record.result
    finally:
        forced = session.close()
    assert forced == [] and g.exit_codes()["actuator"] == 0
    assert result.outcome == "fault"
    assert result.reason.startswith("no feedback on /rig/daq/samples for ") and "watchdog 0.5 s" in result.reason
    assert result.cause is StopCause.FEEDBACK_LOST
    actuator = result.summaries["actuator"]
    # Nothing paced the stream any more, yet the stop was played to the end, smoothly.
    assert _assert_smooth_stop(record, _limits(config), int(actuator["stop_index"])) <= 0.5
    assert set(g.leftover_shm) <= g.shm_by_process["sim_rig"]
