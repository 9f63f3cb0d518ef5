"""daq_node on the lab path, in-process on autospecced nidaqmx: the measured port and ``drive_current``.

With the bench file's port inputs (the shipped example switched on), every acquired block also
goes out as a PortSamples on ``/rig/daq/port`` with the block's sequence number, stamp and
sample period; without them nothing is published there. With ``drive_current: false`` the
cDAQ's current output stays at 0 A whatever the circuit model commands in emulate mode (the
hardware-timed single-point device drives the drive), while the displacement goes out as usual;
with it true a current beyond the bench file's limit is clamped, and the run summary counts it.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
import yaml
from bench_examples import PORTS, shipped  # tests/bench_examples.py
from bench_nodes.qos import SENSOR
from bench_nodes.runtime import PORT_TOPIC
from fosusp_interfaces.msg import CircuitState, DaqSamples, PortSamples
from nidaqmx_fakes import (  # tests/nidaqmx_fakes.py
    PATIENT,
    SIGNALS,
    FakeRig,
    autospec_device,
    bench_devices,
    installed,
)
from rcl_interfaces.msg import ParameterType
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py
from test_daq_node_hardware import Probe, _daq

SUCCESS = TransitionCallbackReturn.SUCCESS


@pytest.fixture
def rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    """The sample bench's cDAQ (no port module)."""
    with installed(monkeypatch) as fake:
        yield fake


@pytest.fixture
def port_rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    """The cDAQ with the second NI 9215 in slot 4, its inputs reading a port voltage and current."""
    monkeypatch.setitem(SIGNALS, "port_voltage", lambda t: 12.0 + np.sin(2 * np.pi * 4.0 * t))
    monkeypatch.setitem(SIGNALS, "port_current", lambda t: 0.5 * np.cos(2 * np.pi * 4.0 * t))
    with installed(monkeypatch, [*bench_devices(), autospec_device("cDAQ1Mod4", "NI 9215", 4, ai=4)]) as fake:
        yield fake


def _acquiring(ros: Ros, node: Any, rig: FakeRig, probe: Probe) -> list[CircuitState]:
    """Configure and activate ``node``, play 3 samples, and wait until the probe's circuit states
    and commands are matched; the circuit states the node handles are appended to the list."""
    handled: list[CircuitState] = []
    on_circuit = node.on_circuit
    node.on_circuit = lambda msg: (on_circuit(msg), handled.append(msg))  # subscribed at configure
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    rig.plan(node.backend)
    rig.step(3)
    assert ros.spin_until(lambda: len(probe.samples) >= 3)
    # Matched, not only seen in the graph: a message sent before its reader matched is lost.
    assert ros.spin_until(lambda: probe.circuit.get_subscription_count() >= 1)
    assert ros.spin_until(lambda: probe.commands.get_subscription_count() >= 2)  # the node's and the probe's own
    return handled


def test_blocks_with_the_port_inputs_are_published_on_the_port_topic(
    ros: Ros, port_rig: FakeRig, tmp_path: Path
) -> None:
    bench = tmp_path / "bench_ports.yaml"
    # PATIENT: the fake clock ticks only when the test steps it; a paused test must not time out the read.
    bench.write_text(yaml.safe_dump({**shipped(*PORTS), **PATIENT}), encoding="utf-8")
    node = _daq(ros, backend="nidaqmx", bench=str(bench))
    probe = Probe(ros)
    port: list[PortSamples] = []
    probe.node.create_subscription(PortSamples, PORT_TOPIC, port.append, SENSOR)
    assert node.trigger_configure() == SUCCESS
    port_rig.plan(node.backend)
    assert ros.spin_until(lambda: node.port_pub.get_subscription_count() == 1)
    assert ros.spin_until(lambda: node.pub.get_subscription_count() == 1)
    assert node.trigger_activate() == SUCCESS
    port_rig.step(12)  # the resampling task: 160 samples at 3200 Hz a block
    assert ros.spin_until(lambda: len(port) >= 3 and len(probe.samples) >= 3)
    samples = {m.seq: m for m in probe.samples}
    assert [m.seq for m in port[:3]] == [0, 50, 100]
    for k, msg in enumerate(port[:3]):
        daq: DaqSamples = samples[msg.seq]
        assert (msg.header.stamp.sec, msg.header.stamp.nanosec) == (daq.header.stamp.sec, daq.header.stamp.nanosec)
        assert msg.sample_period == daq.sample_period == pytest.approx(1e-3)
        assert len(msg.voltage) == len(msg.current) == len(daq.relative_velocity) == 50
        np.testing.assert_array_equal(msg.voltage, node._blocks[k].data["port_voltage"])
        np.testing.assert_array_equal(msg.current, node._blocks[k].data["port_current"])
    assert 10.5 < float(np.mean(port[2].voltage)) < 13.5  # 12 V +- 1 V through the resampler
    port_rig.free = True
    assert node.trigger_deactivate() == SUCCESS and node.trigger_cleanup() == SUCCESS
    assert node.port_pub is None and node.count_publishers(PORT_TOPIC) == 0


def test_drive_current_false_holds_the_current_output_at_zero_amps(
    ros: Ros, rig: FakeRig, patient_bench_file: str
) -> None:
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file, drive_current=False)
    node.params.check_unknown()  # declared through the node's declarer: a given value is a known name
    probe = Probe(ros)
    port: list[PortSamples] = []
    probe.node.create_subscription(PortSamples, PORT_TOPIC, port.append, SENSOR)
    handled = _acquiring(ros, node, rig, probe)
    probe.current(2.0)  # the circuit model emulates and commands 2 A
    assert ros.spin_until(lambda: len(handled) == 1)
    assert handled[0].mode == CircuitState.MODE_EMULATE and node._current == 0.0
    for k in range(50):
        probe.command(k, 2e-5)  # a step from rest within the limits (20 m/s^2)
    assert ros.spin_until(lambda: node.backend.counters.commands == 50)
    rig.step()
    assert ros.spin_until(lambda: len(probe.samples) >= 4)
    ao = rig.ao()
    # The displacement goes out as with drive_current true (test_daq_node_hardware), the current not.
    np.testing.assert_allclose(ao[:, 299:301], [[0.0, 0.004], [0.0, 0.0]])  # 2e-5 m * 200 V/m; no current
    assert not np.any(ao[1])
    values = node.diagnostic_values()
    assert values["drive_current"] == "held at 0 A" and values["drive_current_a"] == "0"
    assert not port  # the sample bench has no port inputs: nothing on the port topic
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_drive_current_is_a_bool_parameter_true_by_default(ros: Ros, rig: FakeRig, patient_bench_file: str) -> None:
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    assert node.get_parameter("drive_current").value is True
    descriptor = node.describe_parameter("drive_current")
    assert descriptor.type == ParameterType.PARAMETER_BOOL and "0 A" in descriptor.description
    refused = node.set_parameters([rclpy.parameter.Parameter("drive_current", value="no")])[0]
    assert not refused.successful
    assert node.trigger_configure() == SUCCESS and node._drive_current is True
    assert node.diagnostic_values()["drive_current"] == "circuit model"
    assert node.trigger_cleanup() == SUCCESS


def test_a_current_beyond_the_bench_files_limit_is_clamped_and_the_run_summary_counts_it(
    ros: Ros, rig: FakeRig, patient_bench_file: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The lab's outputs clamp at ``outputs.current.limit`` (10 A, 2 A/V: 5 V) and the DAQ's run
    summary carries the run's clamps, for ``fosusp validate`` and the campaign report to warn of."""
    import json

    from fosusp_core.contract import DRIVE_LIMIT_KEY
    from fosusp_interfaces.msg import RigStatus

    from bench_nodes import daq_node

    monkeypatch.setattr(daq_node, "FLUSH_WAIT_S", 0.2)  # how long it waits is not what is tested
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file)
    probe = Probe(ros)
    handled = _acquiring(ros, node, rig, probe)
    status = RigStatus()
    status.state, status.run_id = RigStatus.STATE_RUNNING, "r1"
    node.on_run_status(status)
    probe.current(12.0)  # the circuit model emulates and asks for 12 A, beyond the drive's 10 A
    assert ros.spin_until(lambda: len(handled) == 1)
    for k in range(50):
        probe.command(k, 0.0)
    assert ros.spin_until(lambda: node.backend.counters.commands == 50)
    rig.step()
    assert ros.spin_until(lambda: len(probe.samples) >= 4)
    ao = rig.ao()
    assert np.max(ao[1]) == pytest.approx(5.0)  # 10 A at 2 A/V, not the 6 V of 12 A
    clamped = int(np.count_nonzero(np.isclose(ao[1], 5.0)))
    summaries: list[Any] = []
    node.publish_summary = lambda run_id, summary: summaries.append(json.loads(json.dumps(summary)))
    end = RigStatus()
    end.state, end.run_id, end.samples = RigStatus.STATE_FINISHED, "r1", node._have
    node.on_rig_status(end)
    node.on_run_status(end)
    assert ros.spin_until(lambda: bool(summaries), timeout=5.0)
    limit = summaries[0][DRIVE_LIMIT_KEY]
    assert limit["limit_A"] == 10.0 and limit["clamps"] == clamped >= 50 and limit["peak_A"] == 12.0
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS
