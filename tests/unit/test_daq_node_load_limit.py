"""The lab's load limit: daq_node on autospecced nidaqmx watches every tyre load sample of a run.

The bench file's ``limits.load`` is checked with the simulated rig's own function
(:func:`fosusp_core.rig_control.load_limit_reason`) on every acquired sample, the static wheel
load from the strut's quarter car. A run whose load crosses it faults with ``LOAD_LIMIT``: the
DAQ's status (the lab's rig status) turns FAULT naming the run, the current output goes to 0 A,
the acquisition goes on (the actuator ramps to rest through the AO), and the next run's start
brings ARMED back. The actuator, pointed at the DAQ's status as the lab's bring-up points it,
stops the run as a rig's load limit fault.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import pytest
import yaml
from bench_nodes.backends.bench_file import BenchFileError, load_bench
from bench_nodes.backends.protocol import DAQ_STATUS_TOPIC
from fosusp_core.contract import StopCause
from fosusp_core.quarter_car import preset
from fosusp_core.rig_control import load_limit_reason
from fosusp_interfaces.msg import RigStatus
from nidaqmx_fakes import BENCH, PATIENT, SIGNALS, FakeRig, installed  # tests/nidaqmx_fakes.py
from rclpy.lifecycle import TransitionCallbackReturn
from ros_inprocess import Ros  # tests/ros_inprocess.py
from test_daq_node_hardware import Probe, _actuator, _daq, _error_lines, _start

from fosusp_core import interlock

SUCCESS, FAILURE = TransitionCallbackReturn.SUCCESS, TransitionCallbackReturn.FAILURE
LIMIT_N = 5000.0
STATIC_N = preset("fo_isd").static_wheel_load  # 7232 N, the daq node's default strut


@pytest.fixture
def rig(monkeypatch: pytest.MonkeyPatch) -> Iterator[FakeRig]:
    """The sample cDAQ; its load channel reads a dynamic tyre load falling at 2 kN/s from 3 kN."""
    monkeypatch.setitem(SIGNALS, "tyre_load", lambda t: 3000.0 - 2000.0 * t)
    with installed(monkeypatch) as fake:
        yield fake


def _bench(folder: Path, **limits: Any) -> str:
    """The sample bench file, patient, with ``limits`` changed (``load=None`` drops the load limit)."""
    data = {**yaml.safe_load(BENCH.read_text(encoding="utf-8")), **PATIENT}
    for key, value in limits.items():
        if value is None:
            data["limits"].pop(key)
        else:
            data["limits"][key] = value
    path = folder / "bench_load.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False), encoding="utf-8")
    return str(path)


def _running(node: Any, run_id: str) -> None:
    msg = RigStatus()
    msg.state, msg.run_id = RigStatus.STATE_RUNNING, run_id
    node.on_run_status(msg)


def test_the_shipped_bench_file_sets_a_load_limit_and_it_is_optional() -> None:
    assert load_bench(BENCH).load_limit == 15000.0
    data = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    del data["limits"]["load"]
    assert load_bench(data).load_limit is None


def test_a_run_whose_load_crosses_the_limit_faults_with_load_limit_and_the_drive_goes_off(
    ros: Ros, rig: FakeRig, tmp_path: Path
) -> None:
    node = _daq(ros, backend="nidaqmx", bench=_bench(tmp_path, load=LIMIT_N))
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    values = node.diagnostic_values()
    assert values["load_limit_n"] == "5000" and values["load_limit.static_load_n"] == f"{STATIC_N:.0f}"
    assert ros.spin_until(lambda: probe.circuit.get_subscription_count() >= 1)
    probe.current(2.0)  # the circuit model emulates: the drive follows it until the trip
    assert ros.spin_until(lambda: node._current == 2.0)
    _running(node, "r1")
    # force = 7232 N - (3000 - 2000 t) N crosses 5000 N at t = 0.384 s: in block 7 (samples 350..399),
    # give or take the resampler's 10-sample delay.
    rig.step(6)
    assert ros.spin_until(lambda: len(probe.samples) >= 6)
    assert probe.daq_status[-1].state == RigStatus.STATE_ARMED and node._current == 2.0
    rig.step(3)
    assert ros.spin_until(lambda: probe.daq_status[-1].state == RigStatus.STATE_FAULT and len(probe.samples) >= 9)
    fault = probe.daq_status[-1]
    assert (fault.cause, fault.run_id) == (StopCause.LOAD_LIMIT, "r1")
    loads = [x for m in probe.samples for x in m.tyre_load]
    first = next(k for k, x in enumerate(loads) if load_limit_reason(x, STATIC_N, LIMIT_N) is not None)
    assert 350 <= first < 420 and fault.reason == load_limit_reason(loads[first], STATIC_N, LIMIT_N)
    assert fault.reason.endswith("beyond its limit of 5000 N")
    # The drive is off, whatever the circuit model says; the acquisition (and the AO) go on.
    probe.current(3.0)
    assert not ros.spin_until(lambda: node._current != 0.0, timeout=0.3)
    seen = len(probe.samples)
    rig.step(2)
    assert ros.spin_until(lambda: len(probe.samples) >= seen + 2)
    assert node.diagnostic_values()["load_limit.tripped"] == "yes"
    # Tripped once; during the run the status repeats as it stands (with the run's samples).
    states = [s.state for s in probe.daq_status]
    assert sum(b == RigStatus.STATE_FAULT != a for a, b in itertools.pairwise(states)) == 1
    faults = [(s.cause, s.run_id, s.reason) for s in probe.daq_status if s.state == RigStatus.STATE_FAULT]
    assert set(faults) == {(fault.cause, fault.run_id, fault.reason)}
    # The run controller stops the run on it, as a rig's load limit fault (the lab reads the rig on the
    # DAQ's status), and may start the next run: the DAQ still acquires.
    for source in ("rig", "daq"):
        order = interlock.status_stop(
            source, state=fault.state, reason=fault.reason, cause=fault.cause, run_id="r1", current_run="r1"
        )
        assert order is not None and (order.cause, order.outcome) == (StopCause.LOAD_LIMIT, RigStatus.STATE_FAULT)
    assert interlock.daq_acquiring(fault.state, fault.cause)
    # The next run starts: ARMED again, the drive follows the circuit model again.
    _running(node, "r2")
    assert ros.spin_until(lambda: probe.daq_status[-1].state == RigStatus.STATE_ARMED)
    probe.current(1.5)
    assert ros.spin_until(lambda: node._current == 1.5)
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_without_a_load_limit_nothing_watches_the_load(ros: Ros, rig: FakeRig, tmp_path: Path) -> None:
    node = _daq(ros, backend="nidaqmx", bench=_bench(tmp_path, load=None))
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS
    rig.plan(node.backend)
    assert node.trigger_activate() == SUCCESS
    _running(node, "r1")
    for n in (6, 12):  # beyond the 5 kN of the other test, not watched (in steps the 8-block queue holds)
        rig.step(6)
        assert ros.spin_until(lambda n=n: len(probe.samples) >= n)
    assert all(s.state != RigStatus.STATE_FAULT for s in probe.daq_status)
    assert "load_limit_n" not in node.diagnostic_values()
    rig.free = True
    assert node.trigger_deactivate() == SUCCESS


def test_a_limit_the_load_channel_cannot_show_fails_the_configure_with_one_line(
    ros: Ros, rig: FakeRig, tmp_path: Path, capfd: pytest.CaptureFixture[str]
) -> None:
    """tyre_load reads -10..10 kN: with 7232 N static the force it shows stays within -2768..17232 N."""
    bench = _bench(tmp_path, load=25000.0)
    node = _daq(ros, backend="nidaqmx", bench=bench)
    capfd.readouterr()
    assert node.trigger_configure() == FAILURE
    (line,) = _error_lines(capfd.readouterr().err)
    assert f"[bench-file] {bench}: limits.load = 25000.0 is not allowed: must be < 17232 N" in line, line
    assert "stays within -2768 .. 17232 N and this limit would never trip" in line and "(strut FO-ISD)" in line
    rig.tasks["fosusp_ai"].close.assert_called_once_with()  # the device is released
    assert node.backend is None


def test_the_actuator_on_the_lab_stops_the_run_on_the_daqs_load_limit_fault(ros: Ros) -> None:
    node = _actuator(ros, bench=str(BENCH), rig_status_topic=DAQ_STATUS_TOPIC, watchdog_timeout=2.0)
    probe = Probe(ros)
    assert node.trigger_configure() == SUCCESS and node.trigger_activate() == SUCCESS
    Probe.status(probe.daq, RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.daq_state == node.rig_state == RigStatus.STATE_ARMED)
    assert ros.spin_until(lambda: node.cmd_pub.get_subscription_count() == 1)
    spec = "road: {type: bump, height: 0.02, length: 0.6, speed: 1.0, duration: 2.0}\nramp_in: 0.2\nramp_out: 0.2\n"
    assert _start(node, spec).accepted
    msg = RigStatus()
    msg.state, msg.cause, msg.run_id = RigStatus.STATE_FAULT, StopCause.LOAD_LIMIT, "r1"
    msg.reason = load_limit_reason(-9000.0, STATIC_N, 15000.0)
    probe.daq.publish(msg)
    assert ros.spin_until(lambda: node.stream is None or node.stream.stop_reason != "")
    assert node.stream is not None and node.stream.outcome == RigStatus.STATE_FAULT
    assert node.stream.pacer.cause == StopCause.LOAD_LIMIT
    assert node.stream.stop_reason == f"rig fault: {msg.reason}"
    assert node.diagnostic_values()["interlock"] == "daq acquiring"


@pytest.mark.parametrize(
    ("value", "allowed"),
    [
        ("-15000.0", "limits.load = -15000.0 is not allowed: must be > 0 N"),
        ("0.0", "limits.load = 0.0 is not allowed: must be > 0 N"),
        ("15 kN", "limits.load = '15 kN' is not allowed: must be a finite number N"),
        ("true", "limits.load = true is not allowed: must be a finite number N"),
        ("2.0e6", "limits.load = 2000000.0 is not allowed: must be <= 1e+06 N"),
    ],
)
def test_a_bad_load_limit_is_refused_at_its_line_with_what_is_allowed(tmp_path: Path, value: str, allowed: str) -> None:
    text = BENCH.read_text(encoding="utf-8")
    line = "  load: 15000.0 "
    assert text.count(line) == 1
    bench = tmp_path / "bench.yaml"
    bench.write_text(text.replace(line, f"  load: {value} ", 1), encoding="utf-8")
    at = 1 + text[: text.index(line)].count("\n")
    with pytest.raises(BenchFileError) as err:
        load_bench(bench)
    assert str(err.value).startswith(f"{bench}:{at}: {allowed}"), err.value
