"""The recorder node records a real graph run: every message, readable by rosbags and mcap.

One simulated graph (four node processes, lockstep) plus the recorder process, in an isolated
ROS domain. Run 1 (20 s of bench time) is recorded and closed: the bag must be a rosbag2
version 9 bag that rosbags' AnyReader and the mcap library both read, whose 1 kHz topics hold
exactly as many messages as the nodes published (the run's record: samples, commands, circuit
states), with the interfaces' RIHS01 type hashes and the manifest. On a graph on the wall clock
(mode realtime) a run is recorded and the recorder SIGKILLed mid-run: ``fosusp bag recover``
must rebuild a bag AnyReader opens that misses at most 1 s of what was published before the kill.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest
import yaml
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.recording import Recorder
from fosusp_core.records import RIG_TOPICS, load_interfaces, read_run
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from conftest import isolated_ros_env

ROOT = Path(__file__).resolve().parents[2]
SPEC = {
    "road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 10.0, "seed": 3},
    "band_limit": 20.0,
}
DATA = ("/rig/daq/samples", "/rig/actuator/command", "/rig/circuit/state")


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Graph, Recorder, dict[str, str]]]:
    home = tmp_path_factory.mktemp("recorder")
    env = isolated_ros_env(home)
    # Two shared cores: give the lockstep loop slack so load does not fault the run.
    cfg = load_config().with_(nodes={"sim_rig": {"circuit_timeout": 5.0}, "actuator": {"watchdog_timeout": 5.0}})
    g = Graph(cfg, env=env, run_dir=home / "runs")
    g.start()
    rec = Recorder(g, bag_dir=home / "bags")
    try:
        rec.start_process()
        yield g, rec, env
    finally:
        rec.shutdown()
        g.shutdown()


def _run(g: Graph, spec: dict[str, object], run_id: str) -> object:
    return g.run(spec, run_id=run_id)  # a transient refusal (the rig not yet seen ARMED) is retried by code


def test_recorded_run_has_every_message(bench: tuple[Graph, Recorder, dict[str, str]]) -> None:
    g, rec, _ = bench
    want = g.config.scheduling("lockstep").cpus["recorder"]
    if set(want) <= os.sched_getaffinity(0):  # placed off the loop's CPU by the graph's lockstep section
        assert os.sched_getaffinity(rec.pid) == set(want)
    manifest = {"speed": 20.0, "road_seed": 3, "suspension": {"name": "fo_isd"}, "extra": {"road_class": "C"}}
    rec.start("r10", manifest, SPEC)
    result = _run(g, SPEC, "r10")
    t_stop = time.monotonic()
    bag = rec.stop()
    # Closed once the data topics went quiet (drain_quiet 0.3 s), not at drain_timeout (5 s): the
    # status topics and /diagnostics go on after a run and must not hold the bag open.
    assert time.monotonic() - t_stop < 4.0
    assert result.outcome == "finished", result.reason
    assert result.duration == pytest.approx(10.0)

    published = {
        "/rig/daq/samples": int(result.summaries["sim_rig"]["samples"]),
        "/rig/actuator/command": int(result.summaries["actuator"]["commands"]) + 1,  # and the DONE command
        "/rig/circuit/state": int(result.summaries["circuit_model"]["samples"]),
    }
    assert published["/rig/daq/samples"] == 10_000

    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["version"] == 9
    assert meta["storage_identifier"] == "mcap"
    assert (bag / "r10.mcap").is_file()
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    for topic, n in published.items():
        assert counts[topic] == n, (topic, counts[topic], n)
    assert counts["/diagnostics"] > 0
    assert counts["/rig/status"] > 0
    assert counts["/rig/actuator/status"] > 0

    iface = load_interfaces()
    hashes = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type_description_hash"]
        for t in meta["topics_with_message_count"]
    }
    types = {t["topic_metadata"]["name"]: t["topic_metadata"]["type"] for t in meta["topics_with_message_count"]}
    for topic, h in hashes.items():
        assert h == iface.type_hash(types[topic])
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in meta["topics_with_message_count"]
    }
    assert qos["/rig/status"][0]["durability"] in (1, "transient_local")

    with AnyReader([bag]) as reader:
        n_any = {c.topic: 0 for c in reader.connections}
        last_seq = -1
        for conn, _, raw in reader.messages():
            n_any[conn.topic] += 1
            if conn.topic == "/rig/daq/samples":
                msg = reader.deserialize(raw, conn.msgtype)
                assert msg.seq == last_seq + 1
                last_seq = int(msg.seq)
    for topic, n in published.items():
        assert n_any[topic] == n

    n_mcap: dict[str, int] = {}
    with (bag / "r10.mcap").open("rb") as f:
        reader = make_reader(f)
        schemas = {s.name for s in reader.get_summary().schemas.values()}
        for _, channel, _ in reader.iter_messages():
            n_mcap[channel.topic] = n_mcap.get(channel.topic, 0) + 1
    assert {t.msgtype for t in RIG_TOPICS} <= schemas
    for topic, n in published.items():
        assert n_mcap[topic] == n

    run = read_run(bag)
    assert run.manifest is not None
    m = run.manifest
    assert (m.run_id, m.outcome, m.speed, m.road_seed) == ("r10", "completed", 20.0, 3)
    assert m.ended_ns is not None and m.ended_ns > m.started_ns
    assert yaml.safe_load(m.spec_yaml) == SPEC
    assert json.loads((bag / "recorder.json").read_text())["counts"]["/rig/daq/samples"] == 10_000


@pytest.fixture
def realtime_bench(tmp_path: Path) -> Iterator[tuple[Graph, Recorder, dict[str, str]]]:
    """A graph on the wall clock (mode realtime), as on the lab's bench, with its recorder.

    The recorder's bound is in the data's time: in lockstep the loop runs faster than the wall
    clock, and a recorder trailing it by a few hundred milliseconds of CPU (two shared cores)
    trails it by a multiple of that in samples. On the wall clock one second is 1000 samples.
    """
    env = isolated_ros_env(tmp_path / "home")
    cfg = load_config().with_(
        mode="realtime",
        liveliness_lease=0.5,
        # A reader SIGKILLed while it held its shared-memory port's lock holds each write to it
        # for Fast DDS's interprocess lock timeout (1 s) per try, until the port is dropped: that
        # once stopped a run by the actuator's 0.5 s watchdog ("no feedback ... for 1.010 s"),
        # once by the rig's 2 s command timeout ("no actuator command 7238 within 2 s"), once by
        # the rig's 5000-cycle limit on missing circuit state ("samples 6850..11849") and once by a
        # 10 s watchdog ("no feedback on /rig/daq/samples for 10.003 s"). The recorder's loss is
        # what is tested here, so the loop waits out any such pause.
        nodes={
            "sim_rig": {"missing_limit": 60000, "command_timeout": 60.0},
            "actuator": {"watchdog_timeout": 60.0},
        },
    )
    g = Graph(cfg, env=env, run_dir=tmp_path / "runs")
    rec = Recorder(g, bag_dir=tmp_path / "bags")
    try:
        g.start()
        rec.start_process()
        yield g, rec, env
    finally:
        rec.shutdown()
        g.shutdown()


@pytest.mark.solo
def test_sigkill_then_recover_loses_at_most_one_second(
    realtime_bench: tuple[Graph, Recorder, dict[str, str]], tmp_path: Path
) -> None:
    g, rec, env = realtime_bench
    spec = {**SPEC, "road": {**SPEC["road"], "duration": 8.0, "seed": 4}}  # type: ignore[dict-item]
    bag = rec.start("crash", {"speed": 20.0, "road_seed": 4}, spec)
    started = g.start_run(spec, run_id="crash")
    assert started.accepted, started.message
    deadline = time.monotonic() + 60.0
    while g.monitor is not None and time.monotonic() < deadline:
        status = g.monitor.run_status
        if status is not None and status.run_id == "crash" and status.bench_time > 4.0:
            break
        time.sleep(0.02)
    rec.kill()
    killed_at = time.time()  # after the process ended: what the rig had published by then, at most
    result = g.wait_run(started, timeout=150.0)
    assert result.outcome == "finished", result.reason
    print(f"\nthe rig's longest write of a sample took {result.summaries['sim_rig']['max_write_s']:.3f} s")
    assert not (bag / "metadata.yaml").exists()

    out = tmp_path / "recovered"
    cmd = [sys.executable, "-m", "fosusp_bringup", "bag", "recover", str(bag), "--out", str(out)]
    proc = subprocess.run(cmd, check=False, env=env, capture_output=True, text=True, timeout=120, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    seqs, stamps = [], []
    with AnyReader([out]) as reader:
        for conn, _, raw in reader.messages():
            if conn.topic == "/rig/daq/samples":
                msg = reader.deserialize(raw, conn.msgtype)
                seqs.append(int(msg.seq))
                stamps.append(msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9)
    assert seqs == list(range(len(seqs)))  # an unbroken prefix
    # Sample k is stamped wall0 + k ms and published no sooner: by the kill at most this many.
    published_at_kill = int((killed_at - stamps[0]) * 1000.0) + 1
    total = int(result.summaries["sim_rig"]["samples"])
    assert 4000 <= published_at_kill <= total
    assert len(seqs) >= published_at_kill - 1000, (len(seqs), published_at_kill)


def test_no_run_is_recorded_before_the_loop_topics_are_matched(tmp_path: Path) -> None:
    """A recorder alone on its domain has nothing to match: a start is refused, naming what is missing.

    On a loaded machine one node's participant can be discovered seconds after another's; a start
    accepted then would lose the first messages of the late topic (seen: 2,366 circuit states).
    """
    from fosusp_bringup.recording import Launcher, RecordingError

    env = isolated_ros_env(tmp_path)
    with Launcher(env=env, run_dir=tmp_path / "runs") as la, Recorder(la, bag_dir=tmp_path / "bags") as rec:
        t0 = time.monotonic()
        with pytest.raises(RecordingError) as e:
            rec.start("early", {}, "road: {}\n", timeout=1.0)
        assert time.monotonic() - t0 < 10.0
    text = str(e.value)
    assert text.startswith("recorder: not ready: publishers of ")
    for topic in ("/rig/daq/samples", "/rig/actuator/command", "/rig/circuit/state"):
        assert topic in text
    assert not (tmp_path / "bags" / "early").exists()


def test_a_launcher_whose_beside_process_fails_shuts_down_and_frees_its_domain(tmp_path: Path) -> None:
    """As a graph's start: a process started beside the launcher that does not come up stops the
    launcher too (its node gone, its domain free for the next one), and the error is its own."""
    from fosusp_bringup.graph_error import GraphFailure
    from fosusp_bringup.recording import Launcher, RecordingError

    class Failing:
        name = "failing"
        shut = False

        def spawn(self) -> None:
            pass

        def bring_up(self, timeout: float = 60.0) -> None:
            raise RecordingError("failing: did not configure", failure=GraphFailure.NOT_UP)

        def shutdown(self, timeout: float = 10.0) -> bool:
            self.shut = True
            return False

    env = isolated_ros_env(tmp_path)
    la, beside = Launcher(env=env, run_dir=tmp_path / "runs"), Failing()
    with pytest.raises(RecordingError, match="failing: did not configure"):
        la.start(along=(beside,))
    assert beside.shut and la.monitor is None
    again = Launcher(env=env, run_dir=tmp_path / "runs2")  # the same domain: held no more
    again.start()
    assert again.monitor is not None
    again.shutdown()
