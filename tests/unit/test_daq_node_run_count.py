"""The DAQ's status counts each run's samples: on the lab (autospecced nidaqmx) and on the simulated rig.

``/rig/daq/status`` names the run and gives the samples acquired in it, from its start (the
cDAQ numbers on from activation and samples between runs), repeated every ``status_period``
during the run and sent on its start and when its record is settled; on the lab's graph, which
has no rig status, that is the run's progress in samples (:mod:`fosusp_bringup.status_stream`).
On the simulated graph its final count is the rig's. On the lab path in-process (the actuator paced
by the fake cDAQ), the session's progress of a run rises to the planned samples on the DAQ's count.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from bench_nodes.qos import SENSOR
from fosusp_interfaces.msg import DaqSamples, RigStatus
from nidaqmx_fakes import FakeRig, installed  # tests/nidaqmx_fakes.py
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py
from test_daq_node_hardware import Probe, _daq

SUCCESS = TransitionCallbackReturn.SUCCESS
BLOCK = 50  # samples a block of the sample bench file (1 kHz)


@pytest.fixture
def rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    with installed(monkeypatch) as fake:
        yield fake


def _status(node: Any, state: int, run_id: str, samples: int = 0) -> None:
    """The run controller's status of ``run_id`` (``samples``: the commands it sent)."""
    msg = RigStatus()
    msg.state, msg.run_id, msg.samples = state, run_id, samples
    node.on_run_status(msg)


def _of(probe: Probe, run_id: str) -> list[RigStatus]:
    return [s for s in probe.daq_status if s.run_id == run_id]


def test_the_lab_daqs_status_counts_each_runs_own_samples_from_its_start(
    ros: Ros, rig: FakeRig, patient_bench_file: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    from bench_nodes import daq_node

    monkeypatch.setattr(daq_node, "FLUSH_WAIT_S", 0.5)  # how long the record waits is not what is tested
    node = _daq(ros, backend="nidaqmx", bench=patient_bench_file, status_period=0.1)
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    rig.step(4)  # sampled before any run: not a run's
    assert ros.spin_until(lambda: node.samples.count == 4 * BLOCK)
    assert ros.spin_until(lambda: bool(probe.daq_status) and probe.daq_status[-1].state == RigStatus.STATE_ARMED)
    seen = len(probe.daq_status)
    assert not ros.spin_until(lambda: len(probe.daq_status) > seen, timeout=0.3)  # no run, no repeats
    assert probe.daq_status[-1].samples == 0 and probe.daq_status[-1].run_id == ""

    _status(node, RigStatus.STATE_RUNNING, "r1")
    assert ros.spin_until(lambda: bool(_of(probe, "r1")))
    assert _of(probe, "r1")[0].samples == 0  # the run's start: its count starts at 0
    rig.step(3)
    assert ros.spin_until(lambda: _of(probe, "r1")[-1].samples == 3 * BLOCK)  # repeated during the run
    assert ros.spin_until(lambda: len(_of(probe, "r1")) >= 4)  # ... every status_period, unchanged or not
    r1 = _of(probe, "r1")
    assert all(s.state == RigStatus.STATE_ARMED for s in r1)
    assert [s.samples for s in r1] == sorted(s.samples for s in r1)
    assert r1[-1].bench_time == pytest.approx(0.15)  # the samples' time at 1 kHz [s]

    # The end: 120 commands sent; the cDAQ samples on, the run's count stops at them.
    _status(node, RigStatus.STATE_FINISHED, "r1", samples=120)
    rig.step(2)
    assert ros.spin_until(lambda: node.samples.count == 9 * BLOCK)
    assert ros.spin_until(lambda: node._run_id == "")  # the record settled
    assert ros.spin_until(
        lambda: bool(probe.daq_status) and probe.daq_status[-1].seq == node._status_seq
    )  # its status is in
    final = _of(probe, "r1")[-1]
    assert final.samples == 120 and max(s.samples for s in _of(probe, "r1")) == 150
    assert _of(probe, "r1")[-2].samples == 120  # the count capped as soon as the end was seen
    # Between runs the status keeps the last run's count and is not repeated.
    seen = len(probe.daq_status)
    rig.step(1)
    assert not ros.spin_until(lambda: len(probe.daq_status) > seen, timeout=0.4)

    _status(node, RigStatus.STATE_RUNNING, "r2")
    rig.step(2)
    assert ros.spin_until(lambda: bool(_of(probe, "r2")) and _of(probe, "r2")[-1].samples == 2 * BLOCK)
    assert _of(probe, "r2")[0].samples == 0 and probe.daq_status[-1].run_id == "r2"
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_the_simulated_daqs_final_count_of_a_run_is_the_rigs(ros: Ros) -> None:
    node = _daq(ros, backend="sim", status_period=0.1)
    probe = Probe(ros)
    rig_samples = probe.node.create_publisher(DaqSamples, "/rig/daq/samples", SENSOR)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    assert ros.spin_until(lambda: rig_samples.get_subscription_count() == 2)  # the probe's and the DAQ's
    _status(node, RigStatus.STATE_RUNNING, "r1")
    for k in range(20):  # the rig's 200 samples, numbered from 0 in the run, 10 a message
        msg = DaqSamples()
        msg.seq, msg.sample_period = 10 * k, 1e-3
        for ch in ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp"):
            setattr(msg, ch, [0.0] * 10)
        rig_samples.publish(msg)
    assert ros.spin_until(lambda: node.samples.count == 200)
    rig_end = RigStatus()
    rig_end.state, rig_end.run_id, rig_end.samples = RigStatus.STATE_FINISHED, "r1", 200
    node.on_rig_status(rig_end)
    _status(node, RigStatus.STATE_FINISHED, "r1", samples=200)
    assert ros.spin_until(lambda: node._run_id == "")  # every sample the rig made is in: settled
    assert ros.spin_until(
        lambda: bool(probe.daq_status) and probe.daq_status[-1].seq == node._status_seq
    )  # its final status is in
    assert _of(probe, "r1")[-1].samples == rig_end.samples
    assert all(s.samples <= 200 for s in _of(probe, "r1"))
    assert node.trigger_deactivate() == SUCCESS


def test_on_the_lab_path_a_runs_progress_counts_the_daqs_samples_up_to_the_planned(
    ros: Ros, rig: FakeRig, patient_bench_file: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The lab's graph in-process: the actuator paced by the cDAQ's samples and pointed at the DAQ's
    status as its rig status, as the lab's bring-up points it. The session's progress of the run,
    folded from the statuses as the session folds them, has the DAQ's count, rising to the plan."""
    from bench_nodes.actuator_node import ActuatorNode
    from bench_nodes.daq_node import DaqNode
    from bench_nodes.qos import STATUS
    from fosusp_bringup.status_stream import PlannedRun, SessionStatus, stream_planned, stream_start, stream_step
    from fosusp_core.contract import DAQ_STATUS_TOPIC, RUN_STATUS_TOPIC, RunState, StopCause
    from fosusp_interfaces.srv import StartRun

    from bench_nodes import daq_node

    monkeypatch.setattr(daq_node, "FLUSH_WAIT_S", 0.5)
    ros.init(
        backend="nidaqmx", bench=patient_bench_file, rig_status_topic=DAQ_STATUS_TOPIC, status_period=0.1,
        watchdog_timeout=2.0,
    )  # fmt: skip
    daq, actuator = ros.add(DaqNode()), ros.add(ActuatorNode())
    probe = Probe(ros)
    stream = {"state": stream_start()}
    told: list[Any] = []
    running_at: list[float] = []  # when the run controller's RUNNING statuses of r1 came [s]

    def fold(source: str, msg: RigStatus) -> None:
        status = SessionStatus(
            source, RunState(int(msg.state)), str(msg.run_id), str(msg.reason), float(msg.bench_time),
            int(msg.samples), StopCause.received(int(msg.cause), StopCause.NONE),
        )  # fmt: skip
        event, stream["state"] = stream_step(stream["state"], status, now=time.monotonic())
        told.append(event)
        if source == "run" and status.run_id == "r1" and status.state is RunState.RUNNING:
            running_at.append(time.monotonic())

    probe.node.create_subscription(RigStatus, RUN_STATUS_TOPIC, lambda m: fold("run", m), STATUS)
    probe.node.create_subscription(RigStatus, DAQ_STATUS_TOPIC, lambda m: fold("daq", m), STATUS)
    assert daq.trigger_configure() == SUCCESS
    rig.plan(daq.backend)
    assert daq.trigger_activate() == SUCCESS
    assert actuator.trigger_configure() == SUCCESS and actuator.trigger_activate() == SUCCESS
    assert ros.spin_until(lambda: actuator.daq_state == actuator.rig_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: actuator.cmd_pub.get_subscription_count() >= 2)  # the DAQ's AO and the probe
    req = StartRun.Request()
    req.run_id = "r1"
    req.spec_yaml = "road: {type: bump, height: 0.02, length: 0.6, speed: 1.0, duration: 1.6}\nramp_in: 0.2\n"
    resp = actuator.on_start_run(req, StartRun.Response())
    assert resp.accepted, resp.message
    planned = round(resp.duration * 1000)
    stream["state"] = stream_planned(stream["state"], PlannedRun(run_id="r1", duration=resp.duration, samples=planned))

    def answered(blocks: int) -> bool:
        """The DAQ published the blocks stepped, the actuator took them and the DAQ holds its answer.

        Stepping on only then keeps the AO's lead what the bench gives it, however slow the
        executor is on a loaded machine: a fixed wait let the AO run short (a command underrun).
        """
        if daq.samples.count < base + blocks * BLOCK:
            return False
        s = actuator.stream
        return s is None or (
            actuator.feedback.last_seq == daq.samples.last_seq and daq.commands.count >= s.pacer.state.index
        )

    base, blocks = daq.samples.count, 0
    deadline = time.monotonic() + 60.0
    while not stream["state"].ended and time.monotonic() < deadline:
        stepped = time.monotonic()
        rig.step(1)
        blocks += 1
        assert ros.spin_until(functools.partial(answered, blocks), timeout=10.0), (
            blocks, daq.samples.count, actuator.feedback.last_seq, daq.samples.last_seq, daq.commands.count
        )  # fmt: skip
        # No faster than the cDAQ's clock (a block of 50 samples at 1 kHz): the statuses of the
        # run go out on the wall clock, as on the bench.
        ros.spin_until(lambda: False, timeout=max(0.005, stepped + BLOCK / 1000.0 - time.monotonic()))
    progress = [e.progress for e in told if e.progress is not None]
    assert stream["state"].ended and progress[-1].state is RunState.FINISHED, progress[-1:]
    assert progress[-1].commands == progress[-1].samples == progress[-1].planned == planned
    samples = [p.samples or 0 for p in progress]
    assert samples == sorted(samples) and len(set(samples)) >= 5 and samples[0] < planned // 2
    # The run controller repeats its status every status_period (0.1 s here) during the run, so
    # the progress's commands keep up too: the median gap is the period, not the 0.5 s between runs.
    gaps = np.diff(running_at)
    assert len(gaps) >= 8 and float(np.median(gaps)) < 0.3, gaps
    rig.free = True
    assert actuator.trigger_deactivate() == SUCCESS and daq.trigger_deactivate() == SUCCESS
