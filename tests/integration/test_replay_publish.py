"""``fosusp replay --publish`` re-runs a real circuit model on recorded samples and gets the same answers.

1. A real graph run (four node processes, lockstep, 4 s of bench time) is recorded by the real
   recorder: the bag holds the DAQ samples and the circuit model's answers to them.
2. In a new ROS domain a circuit model process runs on its own (same parameters as in the graph,
   lifecycle driven through its services by a graph-less launcher), and the test subscribes to
   its ``/rig/circuit/state``.
3. ``fosusp replay BAG --publish --rate 2 --topics /rig/daq/samples`` feeds it the recorded
   samples. The model is deterministic (a fixed discrete state space, restarted at rest by
   sample 0), so it must answer exactly the recorded sequence numbers with the recorded values:
   the same code on the same input bits gives the same bits (measured: identical); the 1e-12
   margin only allows a BLAS that sums the state product in another order. The replay follows
   bench time (the samples' seq x sample_period, not the lockstep graph's faster log times): at
   rate 2 it takes half the samples' bench span.
"""

from __future__ import annotations

import json
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.recording import Launcher, NodeProcess, Recorder
from fosusp_core.records import CIRCUIT_STATE, CIRCUIT_TOPIC, DAQ_TOPIC, load_interfaces, read_run

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import isolated_ros_env

ROOT = Path(__file__).resolve().parents[2]
_LIMIT_S = 120
SPEC = {
    "road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 4.0, "seed": 5},
    "band_limit": 20.0,
}
FIELDS = ("velocity", "voltage", "current", "force", "mode")


def _record(tmp: Path) -> Path:
    env = isolated_ros_env(tmp / "record")
    # Two shared cores: give the lockstep loop slack so load does not fault the run.
    cfg = load_config().with_(nodes={"sim_rig": {"circuit_timeout": 2.0}})
    with Graph(cfg, env=env, run_dir=tmp / "runs") as g, Recorder(g, bag_dir=tmp / "bags") as rec:
        rec.start("orig", {"speed": 20.0, "road_seed": 5}, SPEC)
        result = g.run(SPEC, run_id="orig")
        bag = rec.stop()
    assert result.outcome == "finished", result.reason
    return bag


@pytest.mark.solo  # played at twice bench rate on the wall clock: a loaded machine lets the model fall behind
def test_replayed_samples_give_the_recorded_circuit_states(tmp_path: Path) -> None:
    bag = _record(tmp_path)
    recorded = read_run(bag, topics=[DAQ_TOPIC, CIRCUIT_TOPIC])
    assert recorded.samples is not None
    n = len(recorded.samples)
    assert n == 4000 and recorded.samples.gaps.gaps == 0
    want = recorded.topics[CIRCUIT_TOPIC]
    np.testing.assert_array_equal(want["seq"], np.arange(n))  # the original run answered every sample
    block_seq = recorded.topics[DAQ_TOPIC]["seq"].astype(np.int64)
    span = float(block_seq[-1] - block_seq[0]) * recorded.samples.sample_period  # bench time of the blocks
    blocks = block_seq.size

    from bench_nodes.qos import SENSOR

    env = isolated_ros_env(tmp_path / "replay")
    cfg = load_config()
    got: list[bytes] = []
    all_in = threading.Event()

    def on_state(data: bytes) -> None:
        got.append(data)
        if len(got) >= n:
            all_in.set()

    with Launcher(cfg, env=env, run_dir=tmp_path / "replay_runs") as la:
        params = cfg.node_parameters("circuit_model", la.run_dir)
        with NodeProcess(la, "circuit_model", "bench_nodes.circuit_model_node", params) as model:
            assert la.monitor is not None
            from fosusp_interfaces.msg import CircuitState

            # A reader requesting an infinite liveliness lease matches the model's 30 ms one.
            sub = la.monitor.node.create_subscription(CircuitState, CIRCUIT_TOPIC, on_state, SENSOR, raw=True)
            end = time.monotonic() + 20.0
            while sub.get_publisher_count() < 1:  # discovery of the model's publisher
                assert time.monotonic() < end, "the test's subscription never matched the circuit model"
                time.sleep(0.02)
            cmd = [sys.executable, "-m", "fosusp_bringup", "replay", str(bag), "--publish"]
            cmd += ["--rate", "2", "--topics", DAQ_TOPIC, "--json", "--quiet"]
            proc = subprocess.run(cmd, env=env, cwd=ROOT, capture_output=True, text=True, timeout=90, check=False)
            assert proc.returncode == 0, proc.stderr
            assert all_in.wait(30.0), f"{len(got)} of {n} circuit states came back"
            assert model.popen is not None and model.popen.poll() is None

    report = json.loads(proc.stdout)
    assert report["topics"][DAQ_TOPIC]["published"] == n == blocks and list(report["topics"]) == [DAQ_TOPIC]
    assert report["no_subscribers"] == [] and report["unacknowledged"] == []
    # Twice the recorded bench timing: half the samples' span, to within the wake-up and publish jitter.
    assert report["timing"] == "bench" and report["recorded_span_s"] == pytest.approx(span)
    assert report["topics"][DAQ_TOPIC]["recorded_rate_hz"] == pytest.approx((blocks - 1) / span)
    assert report["topics"][DAQ_TOPIC]["rate_hz"] == pytest.approx(2 * (blocks - 1) / span, rel=0.05)
    assert report["wall_s"] == pytest.approx(span / 2, rel=0.05, abs=0.05), report
    assert report["speed"] == pytest.approx(2.0, rel=0.05)

    ts = load_interfaces().typestore
    states = [ts.deserialize_cdr(b, CIRCUIT_STATE) for b in got]
    assert len(states) == n
    np.testing.assert_array_equal([int(s.seq) for s in states], want["seq"])
    for f in FIELDS:
        values = np.array([getattr(s, f) for s in states], dtype=np.float64)
        ref = want[f].astype(np.float64)
        scale = float(np.max(np.abs(ref))) or 1.0
        np.testing.assert_allclose(values, ref, rtol=1e-12, atol=1e-12 * scale, err_msg=f)
    # The inputs came through unchanged too: the velocity each state answers is the recorded one.
    np.testing.assert_array_equal([s.velocity for s in states], recorded.samples["relative_velocity"])
