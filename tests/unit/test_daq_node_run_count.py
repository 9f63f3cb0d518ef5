"""The DAQ's status counts each run's samples: on the lab (autospecced nidaqmx) and on the simulated rig.

``/rig/daq/status`` names the run and gives the samples acquired in it, from its start (the
cDAQ numbers on from activation and samples between runs), repeated every ``status_period``
during the run and sent on its start and when its record is settled; on the lab's graph, which
has no rig status, that is the run's progress in samples (:mod:`fosusp_bringup.status_stream`).
On the simulated graph its final count is the rig's.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import pytest
from bench_nodes.backends import nidaqmx_backend
from bench_nodes.qos import SENSOR
from fosusp_interfaces.msg import DaqSamples, RigStatus
from nidaqmx_fakes import FakeRig  # tests/nidaqmx_fakes.py
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py
from test_daq_node_hardware import Probe, _daq

SUCCESS = TransitionCallbackReturn.SUCCESS
BLOCK = 50  # samples a block of the sample bench file (1 kHz)


@pytest.fixture
def rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    fake = FakeRig()
    monkeypatch.setattr(nidaqmx_backend, "real_api", lambda: fake.api)
    try:
        yield fake
    finally:
        fake.free = True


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
