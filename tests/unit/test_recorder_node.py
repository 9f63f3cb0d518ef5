"""The recorder node's lifecycle in this process (real rclpy, an isolated domain): what configure
makes, cleanup takes away, so configuring again does not pile subscriptions up."""

from __future__ import annotations

import hashlib
from pathlib import Path

import pytest
import rclpy
from bench_nodes.polled import PolledSubscription
from bench_nodes.qos import SENSOR
from bench_nodes.recorder_node import ACTUATOR_STATUS, REQUIRED_TOPICS, RecorderNode
from fosusp_core.contract import PORT_TOPIC, Refusal
from fosusp_core.records import run_end
from fosusp_interfaces.msg import PortSamples
from fosusp_interfaces.srv import StartRun
from rclpy.lifecycle import TransitionCallbackReturn
from rclpy.signals import SignalHandlerOptions
from ros_inprocess import Ros

SUCCESS = TransitionCallbackReturn.SUCCESS


def test_cleanup_then_configure_leaves_one_of_each_subscription(
    ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    rclpy.init(args=["test"], signal_handler_options=SignalHandlerOptions.NO)
    node = RecorderNode()
    counts: list[int] = []
    try:
        for _ in range(3):
            node.trigger_configure()
            assert node.lifecycle == "inactive"
            polled = {n for n, s in node.subs.items() if isinstance(s, PolledSubscription)}
            assert set(REQUIRED_TOPICS) <= polled  # the 1 kHz data topics are polled
            assert ACTUATOR_STATUS not in polled and "/rig/status" not in polled  # status comes by callback
            # Two: the raw one that records the topic, and the typed one that reads a run's outcome.
            counts.append([s.topic_name for s in node.subscriptions].count(ACTUATOR_STATUS))
            held = list(node.subs.values())
            node.trigger_cleanup()
            gone = [s.publisher_count() == 0 and s.take() == [] for s in held if isinstance(s, PolledSubscription)]
            assert node.subs == {} and gone and all(gone)
    finally:
        node.destroy_node()
        rclpy.shutdown()
    assert counts == [2, 2, 2]


def test_a_start_subscribes_to_a_rig_topic_the_discovery_timer_has_not_found_yet(ros: Ros, tmp_path: Path) -> None:
    """/rig/daq/port exists only in built mode: the recorder finds it by discovery, not at configure."""
    ros.init(required_topics="''", discovery_period=10.0, bag_dir=str(tmp_path))
    recorder = ros.add(RecorderNode())
    assert recorder.trigger_configure() == SUCCESS and recorder.trigger_activate() == SUCCESS
    assert PORT_TOPIC not in recorder.subs  # not a topic subscribed at configure
    probe = ros.add(rclpy.create_node("port_probe"))
    probe.create_publisher(PortSamples, PORT_TOPIC, SENSOR)
    assert ros.spin_until(lambda: PORT_TOPIC in dict(recorder.get_topic_names_and_types()))
    req = StartRun.Request()
    req.run_id, req.spec_yaml = "r1", ""
    first = recorder.on_start(req, StartRun.Response())
    # Subscribed at once, so the run's first port messages are not lost to the 10 s timer.
    assert PORT_TOPIC in recorder.subs
    if not first.accepted:
        assert first.code == int(Refusal.NOT_READY) and PORT_TOPIC in first.message
        assert ros.spin_until(lambda: recorder.on_start(req, StartRun.Response()).accepted)
    assert recorder.recording is not None and PORT_TOPIC in recorder.recording.writer.topics
    recorder._close(run_end(None, reason="test over"))


def test_a_drive_file_run_is_refused_if_its_file_changed_and_else_keeps_the_file(ros: Ros, tmp_path: Path) -> None:
    from fosusp_core.records import read_run
    from fosusp_core.yaml_files import dump_yaml

    drive = tmp_path / "drive.csv"
    drive.write_text("time_s,displacement_m\n" + "".join(f"{k / 1000!r},0.0\n" for k in range(2000)))
    raw = drive.read_bytes()
    spec = f"road: {{type: file, path: {drive}, sha256: {hashlib.sha256(raw).hexdigest()}}}\n"
    ros.init(required_topics="''", bag_dir=str(tmp_path / "bags"))
    recorder = ros.add(RecorderNode())
    assert recorder.trigger_configure() == SUCCESS and recorder.trigger_activate() == SUCCESS
    req = StartRun.Request()
    req.run_id, req.spec_yaml = "r_changed", dump_yaml({"manifest": {}, "run_spec": spec})
    drive.write_bytes(raw.replace(b"time_s", b"t_s"))  # edited after the run was planned
    resp = recorder.on_start(req, StartRun.Response())
    assert not resp.accepted and resp.code == int(Refusal.BAD_SPEC), resp.message
    assert str(drive) in resp.message and "changed after the run was planned" in resp.message
    assert recorder.recording is None and not (tmp_path / "bags" / "r_changed").exists()
    drive.write_bytes(raw)
    req.run_id = "r_kept"
    assert recorder.on_start(req, StartRun.Response()).accepted
    drive.unlink()  # the bag holds the file from the start on
    recorder._close(run_end(None, reason="test over"))
    kept = read_run(tmp_path / "bags" / "r_kept").drive
    assert kept is not None and kept.name == "drive/drive.csv" and kept.data == raw
