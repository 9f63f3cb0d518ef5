"""A reliable stream's last messages, dropped in transport, are repaired at once, not in seconds.

A 1 kHz bench stream reaches a busy reader (the recorder) through Fast DDS's shared-memory port;
a burst that overflows it is dropped there and resent once the reader has seen a heartbeat. The
last messages of a run wait for the writer's periodic heartbeat: Fast DDS's default of 3 s let
the recorder's 0.3 s drain close a bag without them (``bench_nodes/dds_profile.py``). Here a
writer process started the way every bench node is (``use_bench_profile``) sends bursts with the
bench's sensor QoS (deep enough to keep every burst) to a reader in another process; every
message must arrive, with no pause between arrivals as long as the recorder's drain.

Measured while building it, with the bench profile replaced by an empty one: pauses of 0.64 to
0.90 s in three runs of four (the test fails); with the bench profile, 0.013 to 0.023 s.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from conftest import isolated_ros_env
from fosusp_core.contract import RECORDER_PARAMS

pytestmark = pytest.mark.solo  # wall-clock bounds: run alone (see tests/conftest.py)

DRAIN_QUIET_S = next(p.default for p in RECORDER_PARAMS if p.name == "drain_quiet")

BURSTS, BURST = 3, 5000
DEPTH = BURSTS * BURST  # the writer keeps every message: a loss here is a transport drop, always repairable

WRITER = f"""
import time, rclpy
from bench_nodes.dds_profile import use_bench_profile
from bench_nodes.qos import SENSOR
QOS = SENSOR.__class__(depth={DEPTH}, reliability=SENSOR.reliability, durability=SENSOR.durability)
use_bench_profile()
rclpy.init()
from std_msgs.msg import UInt64
node = rclpy.create_node("tail_writer")
pub = node.create_publisher(UInt64, "/rig/tail_probe", QOS)
while pub.get_subscription_count() == 0:
    rclpy.spin_once(node, timeout_sec=0.05)
time.sleep(0.5)
msg = UInt64()
for b in range({BURSTS}):
    for i in range({BURST}):
        msg.data = b * {BURST} + i
        pub.publish(msg)
    time.sleep(1.0)
# Stay until the reader has every message (a slow reader on a loaded machine takes a while); the
# pauses, not the count, tell a repair that waited for the heartbeat.
from rclpy.duration import Duration
assert pub.wait_for_all_acked(Duration(seconds=60)), "the reader did not acknowledge every message in 60 s"
"""

READER = f"""
import json, time, rclpy
from bench_nodes.qos import SENSOR
QOS = SENSOR.__class__(depth={DEPTH}, reliability=SENSOR.reliability, durability=SENSOR.durability)
rclpy.init()
from std_msgs.msg import UInt64
node = rclpy.create_node("tail_reader")
arrivals = []
node.create_subscription(UInt64, "/rig/tail_probe", lambda m: arrivals.append((time.monotonic(), m.data)), QOS)
end = time.monotonic() + 60.0
while len(arrivals) < {BURSTS * BURST} and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.01)
t = [a[0] for a in arrivals]
# Pauses inside a burst: between messages of one burst (the 1 s between bursts is not one).
pauses = [t[k + 1] - t[k] for k in range(len(t) - 1) if arrivals[k][1] // {BURST} == arrivals[k + 1][1] // {BURST}]
unique = len({{a[1] for a in arrivals}})
print(json.dumps({{"count": len(arrivals), "unique": unique, "max_pause": max(pauses, default=0.0)}}))
"""


def test_a_bursts_dropped_tail_is_resent_within_the_recorders_drain(tmp_path: Path) -> None:
    env = isolated_ros_env(tmp_path)
    reader = subprocess.Popen([sys.executable, "-c", READER], env=env, stdout=subprocess.PIPE, text=True)
    try:
        writer = subprocess.run(
            [sys.executable, "-c", WRITER], env=env, timeout=90, check=False, capture_output=True, text=True
        )
        assert writer.returncode == 0, writer.stderr
        out, _ = reader.communicate(timeout=90)
    finally:
        reader.kill()
    result = json.loads(out)
    print(f"\n{result['count']} of {BURSTS * BURST} messages; longest pause inside a burst {result['max_pause']:.3f} s")
    assert result["count"] == result["unique"] == BURSTS * BURST
    # A pause as long as the recorder's drain is a bag closed without the stream's tail.
    assert result["max_pause"] < DRAIN_QUIET_S, result
