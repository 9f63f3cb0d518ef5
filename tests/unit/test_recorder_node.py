"""The recorder node's lifecycle in this process (real rclpy, an isolated domain): what configure
makes, cleanup takes away, so configuring again does not pile subscriptions up."""

from __future__ import annotations

import pytest
import rclpy
from bench_nodes.polled import PolledSubscription
from bench_nodes.recorder_node import ACTUATOR_STATUS, REQUIRED_TOPICS, RecorderNode
from rclpy.signals import SignalHandlerOptions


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
