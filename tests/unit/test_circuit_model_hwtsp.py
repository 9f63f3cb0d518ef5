"""circuit_model_node with ``io: hwtsp``, in-process, on the autospecced hardware-timed single-point loop.

The node is the real one (real rclpy, real :class:`HwtspEmulation` on its own thread, real topics
in an isolated ROS domain); only nidaqmx is faked (:class:`nidaqmx_fakes.FakeHwtsp`, installed
where the loop looks for nidaqmx). What is checked: the loop's currents are the circuit model's
for the velocities the device read (the same numbers as :func:`fosusp_core.hil.circuit_step`
offline), every answer is published as CircuitState in emulate mode with the observer's energy,
deactivate writes 0 A, ``late_limit`` late samples fault the node with one line, a velocity
history that makes the emulated port deliver energy trips the guard (0 A from then on, FAULT on
the circuit status), a new run restarts the network and the observer, a current beyond the
loop's limit is clamped and counted in the run summary, and the configure refusals.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest
import rclpy
import yaml
from bench_examples import EMULATION, shipped  # tests/bench_examples.py
from bench_nodes.backends import nidaqmx_emulation
from bench_nodes.qos import STATUS, circuit_state_qos
from bench_nodes.runtime import CIRCUIT_STATUS_TOPIC
from fosusp_core.quarter_car import preset
from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS
from fosusp_interfaces.msg import CircuitState, RigStatus
from lifecycle_msgs.msg import State
from nidaqmx_fakes import BENCH, FakeHwtsp, bench_devices  # tests/nidaqmx_fakes.py
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py
from test_daq_node_hardware import _error_lines, _state

from fosusp_core import hil
from fosusp_core import passivity_observer as po

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
FS = 1000.0
AMPS_PER_VOLT = 2.0  # the shipped emulation section's drive scale (offset 0 V)
AI, AO = "fosusp_emulation_ai", "fosusp_emulation_ao"


@pytest.fixture
def device(monkeypatch: pytest.MonkeyPatch) -> FakeHwtsp:
    """The autospecced X Series board where the loop imports the real nidaqmx (about 1 kHz)."""
    fake = FakeHwtsp(period=1e-3)
    monkeypatch.setattr(nidaqmx_emulation, "real_emulation_api", lambda: fake.api)
    return fake


@pytest.fixture
def bench(tmp_path: Path) -> Path:
    """The shipped bench file with its ``emulation:`` example switched on."""
    path = tmp_path / "bench_emulation.yaml"
    path.write_text(yaml.safe_dump(shipped(*EMULATION)), encoding="utf-8")
    return path


class Probe:
    """Collects the circuit model's answers and statuses; publishes the actuator's run status."""

    def __init__(self, ros: Ros) -> None:
        self.node = ros.add(rclpy.create_node("probe"))
        self.states: list[CircuitState] = []
        self.status: list[RigStatus] = []
        self.node.create_subscription(CircuitState, "/rig/circuit/state", self.states.append, circuit_state_qos())
        self.node.create_subscription(RigStatus, CIRCUIT_STATUS_TOPIC, self.status.append, STATUS)
        self.run_status = self.node.create_publisher(RigStatus, "/rig/actuator/status", STATUS)

    def running(self, run_id: str) -> None:
        msg = RigStatus()
        msg.state, msg.run_id = RigStatus.STATE_RUNNING, run_id
        self.run_status.publish(msg)


def _node(ros: Ros, bench: Path | str, **params: Any) -> Any:
    """The node with ``io: hwtsp`` and ``bench`` (``""``: left at its default, no bench file)."""
    from bench_nodes.circuit_model_node import CircuitModelNode

    ros.init(io="hwtsp", **({"bench": str(bench)} if str(bench) else {}), **params)
    return ros.add(CircuitModelNode())


def _armed(ros: Ros, node: Any, probe: Probe, run_id: str = "") -> None:
    """Configure, wait until the probe reads the answers, start run ``run_id`` if given, activate.

    No answer is lost to discovery, and the run's RUNNING status is in before the loop starts.
    """
    assert node.trigger_configure() == SUCCESS
    assert ros.spin_until(lambda: node.pub.get_subscription_count() == 1)
    assert ros.spin_until(lambda: probe.run_status.get_subscription_count() == 1)
    if run_id:
        probe.running(run_id)
        assert ros.spin_until(lambda: node._run_id == run_id)
    assert node.trigger_activate() == SUCCESS


def _offline(velocity: np.ndarray, delay: float, energy_limit: float = 1.0) -> tuple[np.ndarray, po.ObserverTrace]:
    """The circuit model's currents for ``velocity`` (the node's defaults) and the observer on its forces."""
    model = hil.circuit_model(preset("fo_isd"), FS, cells=DEFAULT_CELLS, band=DEFAULT_BAND)
    state = hil.circuit_start(model)
    currents, forces = [], []
    for v in velocity:
        out, state = hil.circuit_step(model, state, float(v))
        currents.append(out.current)
        forces.append(out.force)
    trace = po.observe(po.ObserverConfig(fs=FS, energy_limit=energy_limit, window=1.0, delay=delay), forces, velocity)
    return np.array(currents), trace


# ---------------------------------------------------------------------------- the loop answers
def test_the_loop_writes_the_circuit_models_current_and_publishes_every_answer(
    ros: Ros, device: FakeHwtsp, bench: Path
) -> None:
    device.velocity = lambda k: 0.02 * np.sin(2 * np.pi * 5.0 * k / FS) + 0.005 * np.sin(2 * np.pi * 60.0 * k / FS)
    node = _node(ros, bench, **{"guard.loop_delay": 0.001})
    probe = Probe(ros)
    _armed(ros, node, probe)
    assert "/rig/daq/samples" not in {s.topic_name for s in node.subscriptions}  # the device's velocity steps it
    assert node.io.name == "hwtsp" and node.io.loop.running
    assert device.events[:3] == [f"start {AO}", "write 0", f"start {AI}"]  # no HWTSP write before start
    assert ros.spin_until(lambda: len(probe.states) >= 300)
    assert node.trigger_deactivate() == SUCCESS
    # 0 A goes out on one more clock before both tasks stop.
    assert device.events[-4:] == ["write 0", "wait", f"stop {AI}", f"stop {AO}"] and device.writes[-1] == 0.0
    n = int(node.io.loop.stats()["samples"])
    assert ros.spin_until(lambda: len(probe.states) == n)  # every answer the loop gave is published

    v = np.array([device.velocity(k) for k in range(n)])
    current, trace = _offline(v, 0.001)
    got = probe.states
    assert [m.seq for m in got] == list(range(n))
    assert all(m.mode == CircuitState.MODE_EMULATE and not m.guard_tripped for m in got)
    np.testing.assert_array_equal([m.velocity for m in got], v)
    np.testing.assert_allclose([m.current for m in got], current, rtol=1e-12, atol=1e-15)
    # The current of clock k leaves the AO at clock k + 1: the writes after the first 0 A.
    np.testing.assert_allclose(np.array(device.writes[1 : n + 1]) * AMPS_PER_VOLT, current, rtol=1e-12, atol=1e-15)
    # Each answer carries the observer up to the sample before it (as on the topic path).
    before = np.concatenate([[0.0], trace.delivered_run[:-1]])
    np.testing.assert_allclose([m.delivered_energy for m in got], before, rtol=1e-9, atol=1e-15)
    assert before[-1] < 0.0  # a passive network on a slow velocity absorbs energy
    assert float(np.max(np.abs(current))) > 0.05  # the velocities really drove the network
    values = node.diagnostic_values()
    assert values["io"] == "hwtsp" and values["io.late_samples"] == "0" and values["guard"] == "ok"

    assert node.trigger_cleanup() == SUCCESS
    device.tasks[AI].close.assert_called_once_with()
    device.tasks[AO].close.assert_called_once_with()
    assert node.io is None and not probe.status  # nothing went wrong: no FAULT


def test_late_samples_fault_the_node_with_one_line(
    ros: Ros, device: FakeHwtsp, bench: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    device.late = [False] * 50 + [True] * 3  # late_limit 3 in the shipped section
    node = _node(ros, bench)
    probe = Probe(ros)
    _armed(ros, node, probe, "r1")
    capfd.readouterr()
    # The loop writes 0 A and stops; the executor hands its error to the fault path; error
    # processing releases the device and leaves the node unconfigured.
    assert ros.spin_until(lambda: _state(node) == State.PRIMARY_STATE_UNCONFIGURED)
    assert ros.spin_until(lambda: any(s.state == RigStatus.STATE_FAULT for s in probe.status))
    for _ in range(20):
        ros.executor.spin_once(timeout_sec=0.01)  # type: ignore[union-attr]
    lines = _error_lines(capfd.readouterr().err)
    assert len(lines) == 1 and "[late-samples] 3 late samples in a row at 1000 Hz" in lines[0], lines
    fault = [s for s in probe.status if s.state == RigStatus.STATE_FAULT]
    assert len(fault) == 1 and fault[0].reason == node.fault_line and fault[0].run_id == "r1"
    assert device.writes[-1] == 0.0 and f"stop {AO}" in device.events
    device.tasks[AI].close.assert_called_once_with()
    device.tasks[AO].close.assert_called_once_with()
    assert node.io is None and node.diag.message == node.fault_line
    assert len(probe.states) == 53  # every answer up to the fault was published


def test_a_port_that_delivers_energy_trips_the_guard_to_zero_amps_and_a_new_run_restarts_it(
    ros: Ros, device: FakeHwtsp, bench: Path
) -> None:
    # A velocity at the Nyquist rate, one sample of loop delay: the force of each sample acts on
    # a velocity of the other sign, and the port delivers energy (3.7 J/s at 0.05 m/s).
    device.velocity = lambda k: 0.05 * (-1.0) ** k
    limit = 0.1
    node = _node(ros, bench, **{"guard.loop_delay": 0.001, "guard.energy_limit": limit})
    probe = Probe(ros)
    _armed(ros, node, probe, "r1")
    assert ros.spin_until(lambda: any(s.state == RigStatus.STATE_FAULT for s in probe.status))
    assert ros.spin_until(lambda: len(probe.states) >= 200)

    v = np.array([device.velocity(k) for k in range(200)])
    current, trace = _offline(v, 0.001, limit)
    trip = trace.tripped_at
    assert 10 < trip < 150, trip
    got = probe.states[:200]
    assert [m.seq for m in got] == list(range(200))
    # The sample the observer trips at still commands the model's current; from the next one,
    # tripped and 0 A, on the topic and on the AO.
    assert [m.guard_tripped for m in got] == [k > trip for k in range(200)]
    np.testing.assert_allclose([m.current for m in got[: trip + 1]], current[: trip + 1], rtol=1e-12)
    assert all(m.current == 0.0 and m.force == 0.0 for m in got[trip + 1 :])
    assert all(w == 0.0 for w in device.writes[trip + 2 : 201]) and device.writes[trip + 1] != 0.0
    assert got[trip].delivered_window <= limit < got[trip + 1].delivered_window
    (fault,) = [s for s in probe.status if s.state == RigStatus.STATE_FAULT]
    assert fault.run_id == "r1" and fault.reason.startswith("passivity guard: the emulated port delivered")
    assert f"by sample {trip} " in fault.reason
    assert node.lifecycle == "active" and node.io.loop.running  # the loop goes on, at 0 A
    assert node.diagnostic_values()["guard"] == "tripped"

    # The next run starts the network and the observer at rest: numbered from 0, driving again.
    before = len(probe.states)
    probe.running("r2")
    assert ros.spin_until(lambda: any(m.seq == 0 for m in probe.states[before:]))
    first = next(m for m in probe.states[before:] if m.seq == 0)
    at_rest, _ = _offline(np.array([first.velocity]), 0.001, limit)  # the network's first answer, from rest
    assert not first.guard_tripped and first.current == pytest.approx(at_rest[0], rel=1e-12) and first.current != 0.0
    assert node.trigger_deactivate() == SUCCESS and device.writes[-1] == 0.0


def test_a_current_beyond_the_loops_limit_is_clamped_and_the_run_summary_counts_it(
    ros: Ros, device: FakeHwtsp, tmp_path: Path
) -> None:
    import json

    from fosusp_core.contract import DRIVE_LIMIT_KEY

    doc = shipped(*EMULATION)
    doc["emulation"]["current"]["limit"] = 0.02  # [A]: the network's currents here reach about 0.05 A
    path = tmp_path / "bench_low_limit.yaml"
    path.write_text(yaml.safe_dump(doc), encoding="utf-8")
    device.velocity = lambda k: 0.02 * np.sin(2 * np.pi * 5.0 * k / FS) + 0.005 * np.sin(2 * np.pi * 60.0 * k / FS)
    node = _node(ros, path, **{"guard.loop_delay": 0.001})
    probe = Probe(ros)
    summaries: list[Any] = []
    node.publish_summary = lambda run_id, summary: summaries.append(json.loads(json.dumps(summary)))
    _armed(ros, node, probe, "r1")
    assert ros.spin_until(lambda: len(probe.states) >= 300)
    assert node.trigger_deactivate() == SUCCESS
    n = int(node.io.loop.stats()["samples"])
    assert ros.spin_until(lambda: len(probe.states) == n)
    current, _ = _offline(np.array([device.velocity(k) for k in range(n)]), 0.001)
    assert np.all(np.abs(np.array(device.writes[1 : n + 1]) * AMPS_PER_VOLT) <= 0.02 + 1e-15)  # the AO's
    end = RigStatus()
    end.state, end.run_id, end.samples = RigStatus.STATE_FINISHED, "r1", n
    probe.run_status.publish(end)
    assert ros.spin_until(lambda: bool(summaries))
    limit = summaries[0][DRIVE_LIMIT_KEY]
    clamped = int(np.count_nonzero(np.abs(current) > 0.02))  # the model's currents: the clamp feeds nothing back
    assert limit["limit_A"] == 0.02 and limit["samples"] == n and limit["clamps"] == clamped > 0
    assert limit["peak_A"] == pytest.approx(np.abs(current).max(), rel=1e-12)
    assert node.trigger_cleanup() == SUCCESS


# ---------------------------------------------------------------------------- refusals at configure
@pytest.mark.parametrize(
    ("change", "text"),
    [
        ("no emulation", "[bench-file] io = hwtsp needs an emulation: section in the bench file"),
        ("no bench", "[bench-file] io = hwtsp needs a bench file: give circuit_model's bench parameter"),
        ("monitor", "[BadParameter] io = hwtsp closes the drive's loop: it needs mode = emulate"),
        ("rate", "[bench-file] rate_hz = 1000 Hz of the circuit model is not the emulation loop's rate_hz = 2000 Hz"),
        ("device", "[device-not-found] emulation device Dev1 (PCIe-6343) not found"),
    ],
)
def test_a_configure_refusal_is_one_line_and_reserves_nothing(
    ros: Ros, device: FakeHwtsp, bench: Path, capfd: pytest.CaptureFixture[str], change: str, text: str
) -> None:
    source: Path | str = BENCH if change == "no emulation" else "" if change == "no bench" else bench
    params: dict[str, Any] = {"mode": "monitor"} if change == "monitor" else {}
    if change == "device":
        devices = bench_devices()  # the cDAQ only: no X Series board
        device.system.devices.__iter__.side_effect = lambda: iter(devices)
    if change == "rate":  # the loop at 2 kHz, the model (and the cDAQ) at 1 kHz
        data = shipped(*EMULATION)
        data["emulation"]["rate_hz"] = 2000.0
        bench.write_text(yaml.safe_dump(data), encoding="utf-8")
    node = _node(ros, source, **params)
    capfd.readouterr()
    assert node.trigger_configure() == FAILURE
    lines = _error_lines(capfd.readouterr().err)
    assert len(lines) == 1 and text in lines[0], lines
    assert _state(node) == State.PRIMARY_STATE_UNCONFIGURED and node.io is None
    assert device.task_cls.call_count == 0  # no task was made


def test_the_default_io_steps_on_the_daq_samples(ros: Ros) -> None:
    from bench_nodes.circuit_model_node import CircuitModelNode

    ros.init()
    node = ros.add(CircuitModelNode())
    assert node.get_parameter("io").value == "topic" and node.get_parameter("bench").value == ""
    refused = node.set_parameters([rclpy.parameter.Parameter("io", value="udp")])[0]
    assert not refused.successful and "must be one of 'topic', 'hwtsp'" in refused.reason
    assert node.trigger_configure() == SUCCESS
    assert "/rig/daq/samples" in {s.topic_name for s in node.subscriptions} and node.io.name == "topic"
    assert node.trigger_cleanup() == SUCCESS
    assert "/rig/daq/samples" not in {s.topic_name for s in node.subscriptions}
