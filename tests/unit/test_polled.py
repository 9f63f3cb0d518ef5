"""PolledSubscription: messages of another process wait in the reader until taken, never delivered.

Real rclpy on both sides: the publisher is a separate process in the test's isolated ROS
environment; the subscriber's owner node is spun by an executor the whole time, which must
never deliver a polled message (its callback would raise).
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import textwrap
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import rclpy
from bench_nodes.polled import PolledSubscription, owner_name
from bench_nodes.qos import SENSOR
from fosusp_interfaces.msg import DaqSamples
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

_PUBLISHER = textwrap.dedent(
    """
    import sys, time
    import rclpy
    from bench_nodes.qos import SENSOR
    from fosusp_interfaces.msg import DaqSamples
    rclpy.init()
    node = rclpy.create_node("rig_stand_in")
    pub = node.create_publisher(DaqSamples, "/rig/daq/samples", SENSOR)
    end = time.monotonic() + 20
    while pub.get_subscription_count() == 0 and time.monotonic() < end:
        time.sleep(0.01)
    for k in range(int(sys.argv[1])):
        msg = DaqSamples()
        msg.seq, msg.sample_period, msg.relative_velocity = k, 1e-3, [0.001 * k]
        pub.publish(msg)
    print("sent", flush=True)
    sys.stdin.readline()  # stay until the test has taken them (a reliable writer keeps them for late acks)
    node.destroy_node()
    rclpy.shutdown()
    """
)


Owner = tuple[Node, SingleThreadedExecutor]


@pytest.fixture
def owner(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Iterator[Owner]:
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    rclpy.init(args=["test"], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("daq")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown(timeout_sec=1.0)
        node.destroy_node()
        rclpy.shutdown()


@contextlib.contextmanager
def _publishing(ros_env: dict[str, str], n: int) -> Iterator[subprocess.Popen[str]]:
    """A publisher process that has sent ``n`` samples; it stays until the block ends."""
    proc = subprocess.Popen(
        [sys.executable, "-c", _PUBLISHER, str(n)],
        env={**os.environ, **ros_env},
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdin is not None and proc.stdout is not None
    try:
        assert proc.stdout.readline().strip() == "sent"
        yield proc
    finally:
        proc.stdin.write("\n")
        proc.stdin.close()
        proc.wait(timeout=20)


def test_messages_wait_until_taken_in_order_and_an_executor_never_delivers_them(
    owner: Owner, ros_env: dict[str, str]
) -> None:
    node, executor = owner
    sub = PolledSubscription(node, DaqSamples, "/rig/daq/samples", SENSOR)
    with _publishing(ros_env, 50):
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.01)  # delivering one would raise in the executor
        first = sub.take(20)
        rest = sub.take()
        assert [int(m.seq) for m in first] == list(range(20))
        assert [int(m.seq) for m in rest] == list(range(20, 50))
        assert list(rest[-1].relative_velocity) == [pytest.approx(0.049)]
        assert sub.take() == [] and sub.publisher_count() == 1
    sub.destroy()
    sub.destroy()  # idempotent
    assert sub.take() == [] and sub.publisher_count() == 0


def test_the_helper_node_is_hidden_and_named_after_its_owner(
    owner: Owner,
) -> None:
    node, _ = owner
    sub = PolledSubscription(node, DaqSamples, "/rig/daq/samples", SENSOR)
    end = time.monotonic() + 5.0
    readers: list[str] = []
    while time.monotonic() < end and not readers:
        readers = [i.node_name for i in node.get_subscriptions_info_by_topic("/rig/daq/samples")]
        time.sleep(0.01)
    assert len(readers) == 1 and readers[0].startswith("_daq_polled_")  # "_": hidden from ros2 node list
    assert owner_name(readers[0]) == "daq"
    assert owner_name("circuit_model") == "circuit_model" and owner_name("_hidden") == "_hidden"
    sub.destroy()


def test_raw_messages_come_as_their_cdr_bytes_with_the_time_they_arrived(owner: Owner, ros_env: dict[str, str]) -> None:
    from rclpy.serialization import deserialize_message

    node, _ = owner
    sub = PolledSubscription(node, DaqSamples, "/rig/daq/samples", SENSOR, raw=True)
    t0 = time.time_ns()
    with _publishing(ros_env, 10):
        got: list[tuple[bytes, int]] = []
        end = time.monotonic() + 5.0
        while len(got) < 10 and time.monotonic() < end:
            got += sub.take_received()
            time.sleep(0.01)
        taken = time.time_ns()
    sub.destroy()
    assert all(isinstance(data, bytes) for data, _ in got)
    assert [int(deserialize_message(data, DaqSamples).seq) for data, _ in got] == list(range(10))
    # When each arrived (a reliable repair can arrive after later messages: not sorted by seq).
    assert all(t0 <= t <= taken for _, t in got)


def _own_domain_ports(domain: int) -> list[int]:
    """UDP ports of this process in ``domain``'s RTPS block: its DDS participant is alive while any is bound."""
    inodes = set()
    for fd in Path("/proc/self/fd").iterdir():
        with contextlib.suppress(OSError):
            link = os.readlink(fd)
            if link.startswith("socket:["):
                inodes.add(link[8:-1])
    base = 7400 + 250 * domain
    ports = []
    for table in ("/proc/net/udp", "/proc/net/udp6"):
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            port = int(fields[1].rsplit(":", 1)[1], 16)
            if fields[9] in inodes and base <= port < base + 250:
                ports.append(port)
    return ports


def test_destroying_a_bench_node_ends_its_helpers_and_its_participant(
    ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch
) -> None:
    """Destroyed while active (no deactivate, no cleanup), a bench node still takes its polled
    subscriptions' helper nodes and its lifecycle state machine with it: the process's DDS
    participant is gone at once, not at the context's shutdown or the interpreter's exit."""
    from bench_nodes.circuit_model_node import CircuitModelNode

    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    domain = int(ros_env["ROS_DOMAIN_ID"])
    rclpy.init(args=["test"], signal_handler_options=SignalHandlerOptions.NO)
    try:
        node = CircuitModelNode()
        sub = PolledSubscription(node, DaqSamples, "/rig/daq/samples", SENSOR)
        assert _own_domain_ports(domain), "the participant binds its ports while the node is up"
        node.destroy_node()
        assert sub.take() == [] and sub.publisher_count() == 0  # the helper went with its owner
        assert _own_domain_ports(domain) == []
    finally:
        rclpy.shutdown()
