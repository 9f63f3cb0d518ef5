"""daq_node and actuator_node on the lab path, in-process, against autospecced nidaqmx.

The nodes are the real ones (real rclpy, real backend, real topics in an isolated ROS domain);
only the nidaqmx classes are ``create_autospec`` fakes (``tests/nidaqmx_fakes.py``), installed
where the backend looks for nidaqmx (``real_api``). What is checked: the ``nidaqmx`` backend is
picked by the ``backend`` parameter; configure builds the bench file's tasks; the blocks the
producer thread acquires are published on ``/rig/daq/samples`` from the node's executor; the
actuator's commands and the circuit model's current go out through the AO; a driver, device or
bench-file error fails the transition with one ``[kind] message`` line; a fault while acquiring
(a buffer overrun) ends the activation through error processing and releases the device; the
hardware diagnostics; the actuator's limits from the bench file and its DAQ interlock.
"""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
import yaml
from bench_nodes.backends.protocol import DAQ_STATUS_TOPIC, OutputBackend
from bench_nodes.diagnostics import backend_values, watchdog_state
from bench_nodes.qos import COMMAND, SENSOR, STATUS, circuit_state_qos
from diagnostic_msgs.msg import DiagnosticStatus
from fosusp_core.actuation import ActuatorLimits
from fosusp_interfaces.msg import ActuatorCommand, CircuitState, DaqSamples, RigStatus
from fosusp_interfaces.srv import StartRun
from lifecycle_msgs.msg import State
from nidaqmx.errors import DaqError, DaqNotFoundError, DaqReadError
from nidaqmx_fakes import BENCH, FakeRig, bench_devices, installed
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE


# ---------------------------------------------------------------------------- harness


@pytest.fixture
def rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    """Autospecced nidaqmx where the backend imports the real one."""
    with installed(monkeypatch) as fake:
        yield fake


class Probe:
    """A plain node that talks to the one under test: collects samples and statuses, publishes commands."""

    def __init__(self, ros: Ros) -> None:
        self.node = ros.add(rclpy.create_node("probe"))
        self.samples: list[DaqSamples] = []
        self.daq_status: list[RigStatus] = []
        self.sent: list[ActuatorCommand] = []  # what an actuator under test sent
        self.node.create_subscription(ActuatorCommand, "/rig/actuator/command", self.sent.append, COMMAND)
        self.node.create_subscription(DaqSamples, "/rig/daq/samples", self.samples.append, SENSOR)
        self.node.create_subscription(RigStatus, DAQ_STATUS_TOPIC, self.daq_status.append, STATUS)
        self.commands = self.node.create_publisher(ActuatorCommand, "/rig/actuator/command", COMMAND)
        self.circuit = self.node.create_publisher(CircuitState, "/rig/circuit/state", circuit_state_qos())
        self.rig_status = self.node.create_publisher(RigStatus, "/rig/status", STATUS)
        self.daq = self.node.create_publisher(RigStatus, DAQ_STATUS_TOPIC, STATUS)

    def command(self, seq: int, z: float) -> None:
        msg = ActuatorCommand()
        msg.seq, msg.displacement = seq, z
        self.commands.publish(msg)

    def current(self, amps: float, mode: int = CircuitState.MODE_EMULATE) -> None:
        msg = CircuitState()
        msg.current, msg.mode = amps, mode
        self.circuit.publish(msg)

    @staticmethod
    def status(pub: Any, state: int, reason: str = "") -> None:
        msg = RigStatus()
        msg.state, msg.reason = state, reason
        pub.publish(msg)


def _duplicated_stroke() -> str:
    """The shipped bench file with a second ``stroke:`` under ``limits:`` (taken silently before)."""
    text = BENCH.read_text(encoding="utf-8")
    first = next(ln for ln in text.splitlines() if ln.startswith("  stroke: "))
    return text.replace(first, first + "\n  stroke: 0.09", 1)


def _error_lines(text: str) -> list[str]:
    return [ln for ln in text.splitlines() if "[ERROR]" in ln]


def _daq(ros: Ros, **params: Any) -> Any:
    from bench_nodes.daq_node import DaqNode

    ros.init(**params)
    return ros.add(DaqNode())


def _state(node: Any) -> int:
    return int(node._state_machine.current_state[0])


# ---------------------------------------------------------------------------- daq_node on nidaqmx
def test_daq_node_runs_the_bench_file_publishes_blocks_and_writes_the_commands(
    ros: Ros, rig: FakeRig, patient_bench_file: str
) -> None:
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS
    assert node.backend.name == "nidaqmx" and isinstance(node.backend, OutputBackend)
    rig.plan(node.backend)
    assert [c.args for c in rig.task_cls.call_args_list] == [("fosusp_ai_probe",), ("fosusp_ai",), ("fosusp_ao",)]
    rig.tasks["fosusp_ai"].ai_channels.add_ai_accel_chan.assert_called_once()
    assert rig.tasks["fosusp_ao"].ao_channels.add_ao_voltage_chan.call_count == 2
    topics = {s.topic_name for s in node.subscriptions}
    assert {"/rig/actuator/command", "/rig/circuit/state"} <= topics  # the AO lives in daq_node
    assert node.trigger_activate() == SUCCESS
    assert rig.order == ["read actuator position", "write 150", "start fosusp_ao", "start fosusp_ai"]  # AO first
    assert ros.spin_until(lambda: any(s.state == RigStatus.STATE_ARMED for s in probe.daq_status))

    # Blocks acquired by the producer thread are published from the executor, in order.
    rig.step(3)
    assert ros.spin_until(lambda: len(probe.samples) >= 3)
    assert [m.seq for m in probe.samples[:3]] == [0, 50, 100] and len(probe.samples[0].body_acc) == 50
    np.testing.assert_allclose(probe.samples[1].tyre_load, node._blocks[1].data["tyre_load"])

    # The actuator's commands and the model's current (emulate mode) leave through the AO.
    # Matched, not only seen in the graph: a message sent before its reader matched is lost.
    assert ros.spin_until(lambda: probe.circuit.get_subscription_count() >= 1)
    assert ros.spin_until(lambda: probe.commands.get_subscription_count() >= 2)  # the node's and the probe's own
    probe.current(2.0)
    assert ros.spin_until(lambda: node._current == 2.0)
    for k in range(50):
        probe.command(k, 2e-5)  # a step from rest within the limits (20 m/s^2)
    assert ros.spin_until(lambda: node.backend.counters.commands == 50)
    rig.step()
    assert ros.spin_until(lambda: len(probe.samples) >= 4)
    ao = rig.ao()
    # prefill (150) and the three blocks held at rest before the commands came (3 x 50): at 300
    np.testing.assert_allclose(ao[:, 299:301], [[0.0, 0.004], [0.0, 1.0]])  # 2e-5 m * 200 V/m; 2 A / (2 A/V)
    values = node.diagnostic_values()
    assert values["acquisition"] == "acquiring" and values["backend.commands"] == "50"
    assert values["overruns"] == "0" and values["backend.blocks"] == "4" and values["drive_current_a"] == "2"
    probe.current(5.0, CircuitState.MODE_MONITOR)
    assert ros.spin_until(lambda: node._current == 0.0)  # monitor mode drives nothing

    rig.free = True
    assert node.trigger_deactivate() == SUCCESS
    rig.tasks["fosusp_ao"].stop.assert_called_once_with()
    assert ros.spin_until(lambda: probe.daq_status[-1].state == RigStatus.STATE_IDLE)
    probe.command(50, 1e-4)
    assert ros.spin_until(lambda: node._discarded == 1)  # inactive: nothing reaches the AO
    assert node.trigger_cleanup() == SUCCESS
    rig.tasks["fosusp_ai"].close.assert_called_once_with()
    rig.tasks["fosusp_ao"].close.assert_called_once_with()
    assert not {"/rig/actuator/command", "/rig/circuit/state"} & {s.topic_name for s in node.subscriptions}


@pytest.mark.parametrize(
    ("mode", "electrical"), [(CircuitState.MODE_MONITOR, "built"), (CircuitState.MODE_EMULATE, "emulated")]
)
def test_the_run_record_keeps_the_hardware_coupling_and_delays_and_how_the_network_acted(
    ros: Ros, rig: FakeRig, patient_bench_file: str, tmp_path: Path, mode: int, electrical: str
) -> None:
    """The lab has no simulated rig: the DAQ, whose output drives the motor drive, says whether the
    circuit model's current drove it (emulated) or it only monitored the network on the motor (built)."""
    import json

    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file, run_dir=str(tmp_path))
    probe = Probe(ros)
    handled: list[CircuitState] = []
    on_circuit = node.on_circuit
    node.on_circuit = lambda msg: (on_circuit(msg), handled.append(msg))  # subscribed at configure
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    assert ros.spin_until(lambda: probe.circuit.get_subscription_count() >= 1)
    probe.current(1.0, mode)
    assert ros.spin_until(lambda: len(handled) == 1)
    run = RigStatus()
    run.state, run.run_id = RigStatus.STATE_RUNNING, "r1"
    node.on_run_status(run)
    rig.step(2)
    assert ros.spin_until(lambda: node._have == 100)
    end = RigStatus()
    end.state, end.run_id, end.samples = RigStatus.STATE_FINISHED, "r1", 100
    node.on_rig_status(end)
    summaries: list[Any] = []
    node.publish_summary = lambda run_id, summary: summaries.append((run_id, json.loads(json.dumps(summary))))
    node.on_run_status(end)  # the actuator's end of the run: the summary goes out (into the run's bag)
    assert ros.spin_until(lambda: bool(summaries))
    run_id, record = summaries[0]
    assert run_id == "r1"
    assert record["samples"] == 100 and record["hardware"]["backend"] == "nidaqmx"
    acc = record["hardware"]["channels"]["body_acc"]
    assert (acc["coupling"], acc["highpass_hz"], acc["excitation_a"]) == ("AC", 0.5, 0.002)
    assert acc["delay_s"] == pytest.approx(node.backend.channel_delays["body_acc"])
    assert record["hardware"]["channels"]["tyre_load"]["coupling"] == "DC"
    assert record["hardware"]["reservation"] == "reserved for this host"
    assert record["electrical"] == electrical
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_each_run_of_a_continuous_acquisition_is_counted_from_its_own_start(
    ros: Ros, rig: FakeRig, patient_bench_file: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The cDAQ numbers its samples on from activation and samples between runs. A second run's
    record starts thousands of samples in: its summary counts its own samples, no lost head, and
    says which sample it started at (a reader of the bag checks its record holds that one)."""
    import json

    from bench_nodes import daq_node

    monkeypatch.setattr(daq_node, "FLUSH_WAIT_S", 0.5)  # how long it waits is not what is tested
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    summaries: list[Any] = []
    node.publish_summary = lambda run_id, summary: summaries.append(json.loads(json.dumps(summary)))
    seen = 0
    starts = []
    for run_id, idle in (("r1", 0), ("r2", 7)):
        rig.step(idle)  # blocks of 50 between runs
        seen += 50 * idle
        assert ros.spin_until(lambda seen=seen: node.samples.count == seen)
        if run_id == "r2":  # a gap the acquisition had before this run is not this run's
            node.samples.gaps, node.samples.missed_samples = node.samples.gaps + 1, node.samples.missed_samples + 5
        status = RigStatus()
        status.state, status.run_id = RigStatus.STATE_RUNNING, run_id
        node.on_run_status(status)
        starts.append(seen)  # numbered from the acquisition's start: the next block's first sample
        rig.step(3)
        seen += 150
        assert ros.spin_until(lambda seen=seen: node.samples.count == seen)
        assert node._have == 150  # the run's blocks only, not the idle ones kept before it
        status.state, status.samples = RigStatus.STATE_FINISHED, 120  # the run's commands
        node.on_run_status(status)
        # No rig reports a count on the lab bench: the record is written FLUSH_WAIT_S after the
        # end, while the clock runs on.
        before = len(summaries)
        deadline = time.monotonic() + 10.0
        while len(summaries) == before and time.monotonic() < deadline:
            rig.step(1)
            seen += 50
            assert ros.spin_until(lambda seen=seen: node.samples.count == seen)
        assert len(summaries) == before + 1
    first, second = summaries
    for record in (first, second):
        assert record["samples"] == record["expected_samples"] == 120
        assert record["sequence_gaps"] == {"samples": 0} and record["missed_samples"] == {"samples": 0}
        assert record["complete"] is True and record["numbers_per_run"] is False
    assert [first["first_sample"], second["first_sample"]] == starts and starts[1] > 150
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_the_sim_backend_has_no_ao_path_and_takes_the_rig_samples_on_the_pump_timer(ros: Ros) -> None:
    node = _daq(ros, backend="sim")
    probe = Probe(ros)
    rig_samples = probe.node.create_publisher(DaqSamples, "/rig/daq/samples", SENSOR)

    def readers() -> list[str]:
        return sorted(i.node_name for i in node.get_subscriptions_info_by_topic("/rig/daq/samples"))

    # The reader comes at activation (after every node of the graph configured: the circuit
    # model's reader, made at its configure, is then matched first and served first).
    assert node.trigger_configure() == SUCCESS
    assert ros.spin_until(lambda: readers() == ["probe"]) and not ros.spin_until(lambda: len(readers()) > 1, 0.3)
    assert node.trigger_activate() == SUCCESS
    assert ros.spin_until(lambda: len(readers()) == 2) and readers()[0].startswith("_daq_polled_")
    assert not isinstance(node.backend, OutputBackend) and node._pump_timer is not None
    # The samples wait on a helper node that no executor serves; the DAQ node itself has no reader.
    assert not {"/rig/actuator/command", "/rig/daq/samples"} & {s.topic_name for s in node.subscriptions}
    assert ros.spin_until(lambda: rig_samples.get_subscription_count() == 2)  # the probe's and the DAQ's
    for k in range(5):
        msg = DaqSamples()
        msg.seq, msg.sample_period = k, 1e-3
        for ch in ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp"):
            setattr(msg, ch, [0.1 * k])
        rig_samples.publish(msg)
    assert ros.spin_until(lambda: node.samples.count == 5)
    assert node.samples.gaps == 0 and node.backend.stats() == {"blocks": 5}
    values = node.diagnostic_values()
    assert node.diag.hardware_id == "sim" and values["backend.blocks"] == "5" and values["overruns"] == "0"
    assert node.trigger_deactivate() == SUCCESS
    assert ros.spin_until(lambda: readers() == ["probe"])


@pytest.mark.parametrize(
    ("breaks", "kind", "text"),
    [
        ("driver", "driver-missing", "Could not find an installation of NI-DAQmx"),
        ("device", "device-not-found", "slot 3: module cDAQ1Mod3 (NI 9263) not found"),
        ("channel", "device-not-found", "(NI-DAQmx error -200170)"),
        ("no bench", "bench-file", "no bench file: give daq_node's bench parameter"),
        ("bad bench", "bench-file", "limits.stroke"),
        ("duplicate key", "bench-file", "duplicate key 'stroke' (first on line"),
    ],
)
def test_a_configure_error_fails_the_transition_with_one_line(
    ros: Ros, rig: FakeRig, tmp_path: Path, capfd: pytest.CaptureFixture[str], breaks: str, kind: str, text: str
) -> None:
    bench: str = str(BENCH)
    if breaks == "driver":
        rig.system_cls.local.side_effect = DaqNotFoundError("Could not find an installation of NI-DAQmx.")
    elif breaks == "device":
        devices = [d for d in bench_devices() if d.name != "cDAQ1Mod3"]
        rig.system.devices.__iter__.side_effect = lambda: iter(devices)
    elif breaks == "channel":
        task = rig._new_task("fosusp_ai")
        task.ai_channels.add_ai_voltage_chan.side_effect = DaqError(
            "Physical channel specified does not exist on this device.\nPhysical Channel Name: ai2", -200170
        )
        rig.use_task("fosusp_ai", task)
    elif breaks == "no bench":
        bench = ""
    elif breaks == "duplicate key":
        path = tmp_path / "bench.yaml"
        path.write_text(_duplicated_stroke(), encoding="utf-8")
        bench = str(path)
    else:
        data = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
        data["limits"]["stroke"] = -0.04
        path = tmp_path / "bench.yaml"
        path.write_text(yaml.safe_dump(data), encoding="utf-8")
        bench = str(path)
    node = _daq(ros, backend="nidaqmx", **({"bench": bench} if bench else {}))  # no bench: the default ""
    capfd.readouterr()
    assert node.trigger_configure() == FAILURE
    assert _state(node) == State.PRIMARY_STATE_UNCONFIGURED and node.backend is None
    err = capfd.readouterr().err
    lines = _error_lines(err)
    assert len(lines) == 1 and f"[{kind}] " in lines[0] and text in lines[0], err
    assert "Traceback" not in err
    assert node.diag.level == DiagnosticStatus.ERROR and node.diag.message.startswith(f"[{kind}] ")
    if breaks == "channel":
        rig.tasks["fosusp_ai"].close.assert_called_once_with()  # what was created is released
    # Nothing was armed: the node accepts no command, and a second attempt fails the same way.
    assert node.trigger_activate() != SUCCESS
    assert node.trigger_configure() == FAILURE


def test_an_overrun_while_acquiring_ends_in_error_processing_once(
    ros: Ros, rig: FakeRig, patient_bench_file: str, capfd: pytest.CaptureFixture[str]
) -> None:
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    rig.step(2)
    assert ros.spin_until(lambda: len(probe.samples) >= 2)
    capfd.readouterr()
    rig.fail_read = DaqReadError("The application is not able to keep up with the hardware acquisition.", -200279, 0)
    rig.step()
    # The latched error reaches the executor, the node deactivates and error processing releases it.
    assert ros.spin_until(lambda: _state(node) == State.PRIMARY_STATE_UNCONFIGURED)
    assert ros.spin_until(lambda: probe.daq_status[-1].state == RigStatus.STATE_FAULT)
    for _ in range(20):  # the timer keeps running: no second report
        ros.executor.spin_once(timeout_sec=0.01)  # type: ignore[union-attr]
    err = capfd.readouterr().err
    lines = _error_lines(err)
    assert len(lines) == 1 and "[buffer-overrun] input buffer overrun while acquiring" in lines[0], err
    assert "-200279" in lines[0] and "Traceback" not in err
    assert probe.daq_status[-1].reason == node.fault_line and node.lifecycle == "unconfigured"
    assert node.backend is None and node.diag.message == node.fault_line
    rig.tasks["fosusp_ai"].close.assert_called_once_with()
    rig.tasks["fosusp_ao"].close.assert_called_once_with()
    assert node.diagnostic_values()["acquisition"] == "fault"
    # Configuring again is the way back.
    rig.fail_read = None
    assert node.trigger_configure() == SUCCESS and node.fault_line == ""


def test_an_ao_underflow_is_a_fault_and_no_later_command_reaches_the_ao(
    ros: Ros, rig: FakeRig, patient_bench_file: str, capfd: pytest.CaptureFixture[str]
) -> None:
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    rig.plan(node.backend)
    assert ros.spin_until(lambda: probe.commands.get_subscription_count() >= 2)  # matched: the node's and the probe's
    probe.command(0, 1e-4)
    assert ros.spin_until(lambda: node.backend.counters.commands == 1)
    rig.fail_write_after = len(rig.writes)  # the prefill went out; the next write underflows
    rig.step()
    assert ros.spin_until(lambda: _state(node) == State.PRIMARY_STATE_UNCONFIGURED)
    writes = len(rig.writes)
    probe.command(1, 2e-4)
    assert not ros.spin_until(lambda: len(rig.writes) > writes, timeout=0.3)
    lines = _error_lines(capfd.readouterr().err)
    assert len(lines) == 1 and "[ao-underflow] AO underflow while acquiring" in lines[0]
    assert probe.daq_status[-1].state == RigStatus.STATE_FAULT or ros.spin_until(
        lambda: probe.daq_status[-1].state == RigStatus.STATE_FAULT
    )


# ---------------------------------------------------------------------------- the actuator
BUMP = "road: {type: bump, height: 0.05, length: 0.6, speed: 1.0, duration: 2.0}\nramp_in: 0.2\nramp_out: 0.2\n"


def _actuator(ros: Ros, **params: Any) -> Any:
    from bench_nodes.actuator_node import ActuatorNode

    ros.init(**params)
    return ros.add(ActuatorNode())


def _start(node: Any, spec: str = BUMP, run_id: str = "r1") -> Any:
    req = StartRun.Request()
    req.run_id, req.spec_yaml = run_id, spec
    return node.on_start_run(req, StartRun.Response())


def test_the_actuator_takes_its_limits_from_the_bench_file(ros: Ros) -> None:
    node = _actuator(ros, bench=str(BENCH))
    assert node.trigger_configure() == SUCCESS
    assert node.limits == ActuatorLimits(stroke=0.04, velocity=0.5, acceleration=50.0, stop_time=0.5)
    assert node.diagnostic_values()["limits.source"] == f"bench {BENCH}"
    probe = Probe(ros)
    assert node.trigger_activate() == SUCCESS
    Probe.status(probe.daq, RigStatus.STATE_ARMED)
    Probe.status(probe.rig_status, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.daq_state == RigStatus.STATE_ARMED and node.rig_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.cmd_pub.get_subscription_count() == 1)
    resp = _start(node)  # a 50 mm bump: within the simulated 0.1 m, beyond the bench's 0.04 m
    assert not resp.accepted and "stroke" in resp.message, resp.message


def test_the_actuator_refuses_limits_given_twice_and_a_rate_unlike_the_bench(
    ros: Ros, capfd: pytest.CaptureFixture[str]
) -> None:
    node = _actuator(ros, bench=str(BENCH), **{"limits.stroke": 0.05})
    capfd.readouterr()
    assert node.trigger_configure() == FAILURE
    (line,) = _error_lines(capfd.readouterr().err)
    assert "[bench-file] limits.stroke is given and so is bench" in line
    node.set_parameters([rclpy.parameter.Parameter("rate_hz", value=500.0)])
    node._parameter_overrides.pop("limits.stroke")
    assert node.trigger_configure() == FAILURE
    (line,) = _error_lines(capfd.readouterr().err)
    assert "rate_hz = 500 Hz of the actuator is not the bench file's rate_hz = 1000 Hz" in line


def test_the_actuator_is_never_armed_before_the_daq_is_acquiring(ros: Ros) -> None:
    node = _actuator(ros, watchdog_timeout=2.0)  # the DAQ's fault, not the watchdog, must stop the run
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    assert node.limits_source == "parameters"
    Probe.status(probe.rig_status, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.rig_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.cmd_pub.get_subscription_count() == 1)
    resp = _start(node)
    assert not resp.accepted and resp.message.startswith("refused: the DAQ is not acquiring"), resp.message
    assert node.diagnostic_values()["interlock"].startswith("daq not acquiring")
    Probe.status(probe.daq, RigStatus.STATE_IDLE, "deactivated")
    assert ros.spin_until(lambda: node.daq_reason == "deactivated")
    assert "deactivated" in _start(node).message and node.stream is None
    assert not ros.spin_until(lambda: bool(probe.sent), timeout=0.3)  # nothing moved

    Probe.status(probe.daq, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.daq_state == RigStatus.STATE_ARMED)
    resp = _start(node)
    assert resp.accepted, resp.message
    assert node.diagnostic_values()["watchdog"] in ("ok", "late")
    # The DAQ faults mid-run: the run stops, smoothly, as a fault.
    Probe.status(probe.daq, RigStatus.STATE_FAULT, "[buffer-overrun] input buffer overrun")
    assert ros.spin_until(lambda: node.stream is None or node.stream.stop_reason != "")
    assert node.stream is not None and node.stream.outcome == RigStatus.STATE_FAULT
    assert node.stream.stop_reason == "the DAQ stopped acquiring: [buffer-overrun] input buffer overrun"
    # No feedback either: the watchdog trips and plays the stop on the node's own clock.
    assert ros.spin_until(lambda: node.stream is None, timeout=20.0)
    values = node.diagnostic_values()
    assert values["watchdog"] == "idle" and "limit_margin.stroke" not in values


def test_the_actuator_reports_its_limit_margins_during_a_run(ros: Ros) -> None:
    node = _actuator(ros, **{"limits.stroke": 0.1})
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    Probe.status(probe.rig_status, RigStatus.STATE_ARMED)
    Probe.status(probe.daq, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.rig_state == node.daq_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.cmd_pub.get_subscription_count() == 1)
    assert _start(node).accepted
    lead = node.params.i("lead") + 1  # the commands sent before any feedback: command 0 and the lead
    assert ros.spin_until(lambda: len(probe.sent) >= lead)
    values = node.diagnostic_values()
    z = np.array([m.displacement for m in probe.sent])  # as the rig receives them
    assert float(values["limit_margin.stroke"]) == pytest.approx(1 - np.max(np.abs(z)) / 0.1, abs=1e-4)
    assert 0.0 < float(values["limit_margin.velocity"]) <= 1.0
    assert values["watchdog"] == "ok" and float(values["watchdog.quiet_s"]) < 0.25


# ---------------------------------------------------------------------------- diagnostics helpers
def test_overruns_count_dropped_blocks_and_a_buffer_overrun() -> None:
    assert backend_values({}) == {}
    v = backend_values({"blocks": 40, "dropped_blocks": 3, "error": "", "ao_lead_samples": 150})
    assert v["overruns"] == "3" and v["backend.blocks"] == "40" and v["backend.error"] == ""
    assert backend_values({"dropped_blocks": 0, "error": "buffer-overrun"})["overruns"] == "1"
    assert backend_values({"dropped_blocks": 2, "error": "ao-underflow"})["overruns"] == "2"
    assert backend_values({"dropped_blocks": 0, "error": "intermediate-overrun"})["overruns"] == "1"


def test_the_watchdog_state_words() -> None:
    assert watchdog_state(False, 9.0, 0.5, False) == "idle"
    assert watchdog_state(True, 0.1, 0.5, False) == "ok"
    assert watchdog_state(True, 0.3, 0.5, False) == "late"
    assert watchdog_state(True, 0.0, 0.5, True) == "tripped"


def test_a_continuous_acquisition_paces_the_run_from_its_first_sample(ros: Ros) -> None:
    """The cDAQ's sample numbers run on from activation: the run must not be sent all at once."""
    node = _actuator(ros, bench=str(BENCH), lead=10)
    probe = Probe(ros)
    samples = probe.node.create_publisher(DaqSamples, "/rig/daq/samples", SENSOR)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    Probe.status(probe.daq, RigStatus.STATE_ARMED)
    Probe.status(probe.rig_status, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.rig_state == node.daq_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.cmd_pub.get_subscription_count() == 1)
    assert ros.spin_until(lambda: samples.get_subscription_count() >= 2)  # matched (the node and the probe): else lost
    spec = "road: {type: bump, height: 0.02, length: 0.6, speed: 1.0, duration: 2.0}\nramp_in: 0.2\nramp_out: 0.2\n"
    assert _start(node, spec).accepted
    assert node.stream.state.index == 11  # command 0 and the lead

    def block(seq: int) -> None:
        msg = DaqSamples()
        msg.seq, msg.sample_period = seq, 1e-3
        msg.actuator_disp = [0.0] * 50
        samples.publish(msg)

    block(123450)
    assert ros.spin_until(lambda: node.stream.state.index == 61)  # samples 0..49 of the run: up to 49 + 1 + 10
    block(123500)
    assert ros.spin_until(lambda: node.stream.state.index == 111)
    assert not ros.spin_until(lambda: node.stream.state.index > 111, timeout=0.2)
    assert len(node.stream.plan) == 2000 and node.stream.seq0 == 123450  # the rest waits for the hardware


def test_outside_a_run_a_continuous_acquisition_keeps_a_bounded_record(ros: Ros) -> None:
    from bench_nodes.backends.protocol import CHANNELS, SampleBlock
    from bench_nodes.daq_node import IDLE_KEEP_S

    node = _daq(ros, backend="sim")

    def block(seq: int) -> SampleBlock:
        return SampleBlock(seq, 0, 1e-3, {ch: np.zeros(1000) for ch in CHANNELS})

    for k in range(100):  # 100 s at 1 kHz, no run
        node.on_block(block(1000 * k))
    assert node._have == sum(len(b) for b in node._blocks) <= IDLE_KEEP_S * 1000 + 1000
    assert node._blocks[-1].seq == 99_000 and node._blocks[0].seq == 99_000 - 1000 * int(IDLE_KEEP_S) + 1000
    node._run_id = "r"  # during a run nothing is dropped
    for k in range(100, 200):
        node.on_block(block(1000 * k))
    assert node._have == (int(IDLE_KEEP_S) + 100) * 1000
