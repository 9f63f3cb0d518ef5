"""Benchmark: the recorder node sustained on every /rig topic at 1 kHz, zero loss, its CPU.

A plain script (not collected by pytest)::

    .venv/bin/python tests/benchmarks/bench_recorder.py [--seconds 60] [--soak]

In a private ROS environment (loopback discovery, a random domain) it starts the real recorder
(``bench_nodes.recorder_node`` through :class:`fosusp_bringup.recording.Recorder`, beside a
graph-less :class:`~fosusp_bringup.recording.Launcher`) and a publisher process (this script,
``--role publisher``) that offers every topic the bench graph has, with the real interface
types and the bench's QoS (``bench_nodes/qos.py``):

- ``/rig/daq/samples`` (DaqSamples, one sample per message), ``/rig/actuator/command``
  (ActuatorCommand), ``/rig/circuit/state`` (CircuitState) at 1 kHz;
- ``/rig/status`` and ``/rig/actuator/status`` (RigStatus) at 10 Hz;
- ``/diagnostics`` (DiagnosticArray) at 1 Hz;

on an absolute-deadline loop (tick k at t0 + k ms; a late tick is caught up, never skipped) for
``--seconds`` (``--soak``: 600 s). The recorder records one run over it; the publisher waits for
every subscriber's acknowledgement before it reports what it published. Then the bag is read
back (``records.read_run``; /diagnostics with rosbags' AnyReader) and, per topic, the message
count must equal the published count and the sequence numbers must run 0, 1, 2, ... without a
gap (the publisher's diagnostics carry a ``seq`` value; the recorder's own diagnostics, also in
the bag, are left out). Reported: per-topic table, recorder CPU (user + system of its process
over the recording, psutil), how far behind the recorder's receive times trailed the publisher
(its queue holds 2 s), bag size, the publisher's lateness, the load average, PASS/FAIL.
``--recorder-nice 19`` starves the recorder on purpose. Exits 0 whatever the verdict (it reports,
it does not gate, like the other benchmarks); 1 only if the benchmark could not run.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[2]
FAST = ("/rig/daq/samples", "/rig/actuator/command", "/rig/circuit/state")
SLOW = ("/rig/status", "/rig/actuator/status")
DIAG = "/diagnostics"
PUBLISHER_NAME = "bench_recorder_publisher"
RUN_ID = "bench_recorder"
SOAK_S = 600.0


# ---------------------------------------------------------------------------- the publisher process
def _subscribers_matched(pubs: dict[str, Any], timeout: float = 60.0) -> bool:
    """Wait until every topic has its readers; False after ``timeout`` [s]."""
    # Readers: the recorder on every topic, and the launcher's node on the status and diagnostics.
    readers = {t: 2 if t in (*SLOW, DIAG) else 1 for t in pubs}
    end = time.monotonic() + timeout
    while any(p.get_subscription_count() < readers[t] for t, p in pubs.items()):
        if time.monotonic() > end:
            return False
        time.sleep(0.02)
    return True


def _messages(token: str) -> tuple[Any, Any, Any, Any, Any]:
    """The messages the publisher reuses: DaqSamples, ActuatorCommand, CircuitState, RigStatus, DiagnosticArray."""
    from diagnostic_msgs.msg import DiagnosticArray
    from fosusp_interfaces.msg import ActuatorCommand, CircuitState, DaqSamples, RigStatus

    daq, cmd, circ, status = DaqSamples(), ActuatorCommand(), CircuitState(), RigStatus()
    diag = DiagnosticArray()
    daq.sample_period = 1e-3
    for m in (daq, cmd, circ, status, diag):
        m.header.frame_id = token
    status.state, status.run_id = RigStatus.STATE_RUNNING, RUN_ID
    cmd.phase = ActuatorCommand.PHASE_PROFILE
    circ.mode = CircuitState.MODE_EMULATE
    return daq, cmd, circ, status, diag


def _publish_status(
    pubs: dict[str, Any], counts: dict[str, int], status: Any, seq: int, k: int, sec: int, nsec: int
) -> None:
    """The 10 Hz status of tick ``k`` on both status topics."""
    status.header.stamp.sec, status.header.stamp.nanosec = sec, nsec
    status.seq, status.bench_time, status.samples = seq, k * 1e-3, k
    for topic in SLOW:
        pubs[topic].publish(status)
        counts[topic] += 1


def _publish_diagnostics(pub: Any, diag: Any, seq: int, sec: int, nsec: int) -> None:
    """One diagnostics message carrying the publisher's ``seq``."""
    from diagnostic_msgs.msg import DiagnosticStatus, KeyValue

    st = DiagnosticStatus(name=PUBLISHER_NAME, hardware_id="bench", message="publishing")
    st.values = [KeyValue(key="seq", value=str(seq))]
    diag.header.stamp.sec, diag.header.stamp.nanosec = sec, nsec
    diag.status = [st]
    pub.publish(diag)


def publisher(seconds: float, token: str) -> int:
    """Publish every /rig topic for ``seconds``; print "ready", wait for "go", then a JSON report.

    Every message's header frame id is ``token``, so the read-back can tell this publisher's
    messages from those of another graph that happens to share the random ROS domain.
    """
    import numpy as np
    import rclpy
    from bench_nodes.qos import COMMAND, DIAGNOSTICS, SENSOR, STATUS, circuit_state_qos
    from diagnostic_msgs.msg import DiagnosticArray
    from fosusp_interfaces.msg import ActuatorCommand, CircuitState, DaqSamples, RigStatus
    from rclpy.duration import Duration
    from rclpy.signals import SignalHandlerOptions

    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node(PUBLISHER_NAME)
    pubs = {
        FAST[0]: node.create_publisher(DaqSamples, FAST[0], SENSOR),
        FAST[1]: node.create_publisher(ActuatorCommand, FAST[1], COMMAND),
        FAST[2]: node.create_publisher(CircuitState, FAST[2], circuit_state_qos()),
        SLOW[0]: node.create_publisher(RigStatus, SLOW[0], STATUS),
        SLOW[1]: node.create_publisher(RigStatus, SLOW[1], STATUS),
        DIAG: node.create_publisher(DiagnosticArray, DIAG, DIAGNOSTICS),
    }
    if not _subscribers_matched(pubs):
        print(json.dumps({"error": "subscribers did not match within 60 s"}), flush=True)
        return 1
    print("ready", flush=True)
    if sys.stdin.readline().strip() != "go":
        return 1

    n = int(round(seconds * 1000))
    daq, cmd, circ, status, diag = _messages(token)
    counts = dict.fromkeys(pubs, 0)
    late = np.zeros(n)
    t = np.arange(n) * 1e-3
    # Bench-like signals (zstd sees what it would see on the bench, not constant bytes).
    z = 0.01 * np.sin(2 * np.pi * 1.3 * t) + 0.002 * np.sin(2 * np.pi * 11.0 * t)
    v = np.gradient(z, 1e-3)
    slow_seq = diag_seq = 0
    t0 = time.monotonic_ns()
    for k in range(n):
        due = t0 + k * 1_000_000
        now = time.monotonic_ns()
        if due > now:
            time.sleep((due - now) / 1e9)
            now = time.monotonic_ns()
        late[k] = (now - due) / 1e9
        sec, nsec = divmod(time.time_ns(), 1_000_000_000)
        zk, vk = float(z[k]), float(v[k])
        for m in (daq, cmd, circ):
            m.header.stamp.sec, m.header.stamp.nanosec = sec, nsec
        daq.seq = cmd.seq = circ.seq = k
        daq.body_acc, daq.working_space, daq.relative_velocity = [-3.0 * zk], [0.3 * zk], [0.3 * vk]
        daq.tyre_load, daq.actuator_disp = [2.9e5 * zk], [zk]
        cmd.displacement, cmd.velocity, cmd.acceleration = zk, vk, 0.0
        circ.velocity, circ.voltage, circ.current, circ.force = vk, 80.0 * vk, 0.8 * vk, -1500.0 * vk
        pubs[FAST[0]].publish(daq)
        pubs[FAST[1]].publish(cmd)
        pubs[FAST[2]].publish(circ)
        counts[FAST[0]] += 1
        counts[FAST[1]] += 1
        counts[FAST[2]] += 1
        if k % 100 == 0:
            _publish_status(pubs, counts, status, slow_seq, k, sec, nsec)
            slow_seq += 1
        if k % 1000 == 0:
            _publish_diagnostics(pubs[DIAG], diag, diag_seq, sec, nsec)
            counts[DIAG] += 1
            diag_seq += 1
    wall = (time.monotonic_ns() - t0) / 1e9
    # The run's end on the actuator's status: the recorder closes the bag as "completed".
    status.seq, status.state, status.reason, status.samples = slow_seq, RigStatus.STATE_FINISHED, "", n
    pubs[SLOW[1]].publish(status)
    counts[SLOW[1]] += 1
    acked = {t: bool(p.wait_for_all_acked(Duration(seconds=30.0))) for t, p in pubs.items()}
    report = {
        "published": counts,
        "acked": acked,
        "wall_s": wall,
        "late_p50_ms": float(np.percentile(late, 50) * 1e3),
        "late_p99_ms": float(np.percentile(late, 99) * 1e3),
        "late_max_ms": float(late.max() * 1e3),
        "cpu_s": sum(os.times()[:2]),
    }
    print(json.dumps(report), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


# ---------------------------------------------------------------------------- the benchmark
def _cpu_s(pid: int) -> float:
    import psutil

    t = psutil.Process(pid).cpu_times()
    return float(t.user + t.system)


def _ours(payloads: Any, token: str) -> Any:
    """Mask of the messages whose header frame id is ``token`` (CDR: length at byte 12, text at 16)."""
    import numpy as np

    want = np.frombuffer((len(token) + 1).to_bytes(4, "little") + token.encode(), dtype=np.uint8)
    mask = payloads.lengths >= 12 + want.size
    idx = np.flatnonzero(mask)
    mask[idx] = np.all(payloads.rows(idx, want.size, at=12) == want, axis=1)
    return mask


def _read_back(bag: Path, token: str) -> dict[str, dict[str, Any]]:
    """Per topic: this publisher's messages in the bag (count, seq, receive lag) and foreign ones."""
    import numpy as np
    from fosusp_core.records import read_raw, read_run
    from rosbags.highlevel import AnyReader

    data = read_run(bag, topics=[*FAST, *SLOW])
    raw = read_raw(bag, topics=[*FAST, *SLOW])
    out: dict[str, dict[str, Any]] = {}
    for topic in (*FAST, *SLOW):
        ta = data.topics[topic]
        ours = _ours(raw[topic].payloads, token)  # same log-time order as read_run's columns
        assert ta.stamp_ns is not None and ours.size == ta.count
        seq = ta["seq"].astype(np.int64)[ours]
        lag = ((ta.log_time_ns - ta.stamp_ns) / 1e6)[ours]
        out[topic] = {"count": int(ours.sum()), "seq": seq, "lag_ms": lag, "foreign": int((~ours).sum())}
    with AnyReader([bag]) as reader:
        conns = [c for c in reader.connections if c.topic == DIAG]
        seqs, foreign = [], 0
        for conn, _, payload in reader.messages(connections=conns):
            msg = reader.deserialize(payload, conn.msgtype)
            mine = [st for st in msg.status if st.name == PUBLISHER_NAME and msg.header.frame_id == token]
            seqs += [int(next(kv.value for kv in st.values if kv.key == "seq")) for st in mine]
            # The recorder's own diagnostics are expected; anything else came from another graph.
            foreign += not mine and not any(st.name.lstrip("/") == "recorder" for st in msg.status)
    out[DIAG] = {"count": len(seqs), "seq": np.array(seqs, dtype=np.int64), "foreign": foreign}
    return out


def _continuity(seq: Any) -> tuple[int, int]:
    """(gaps, out-of-order steps) of a sequence that should be 0, 1, 2, ..."""
    import numpy as np

    if not seq.size:
        return 0, 0
    d = np.diff(seq)
    return int((d > 1).sum()) + int(seq[0] != 0), int((d < 1).sum())


def _print_topics(report: dict[str, Any], got: dict[str, dict[str, Any]]) -> bool:
    """Print the per-topic table (published, recorded, lost, gaps, reordered); True if every topic passed."""
    published = report["published"]
    rows = [["topic", "type", "rate [Hz]", "published", "recorded", "lost", "seq gaps", "reordered", "result"]]
    types = {FAST[0]: "DaqSamples", FAST[1]: "ActuatorCommand", FAST[2]: "CircuitState", DIAG: "DiagnosticArray"}
    rates = {**dict.fromkeys(FAST, 1000), **dict.fromkeys(SLOW, 10), DIAG: 1}
    ok_all = True
    for topic in (*FAST, *SLOW, DIAG):
        n_pub, n_rec = int(published[topic]), int(got[topic]["count"])
        gaps, back = _continuity(got[topic]["seq"])
        ok = n_pub == n_rec and gaps == 0 and back == 0 and report["acked"][topic]
        ok_all &= ok
        row = [topic, types.get(topic, "RigStatus"), str(rates[topic]), str(n_pub), str(n_rec)]
        rows.append([*row, str(n_pub - n_rec), str(gaps), str(back), "PASS" if ok else "FAIL"])
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    print()
    for i, r in enumerate(rows):
        print("  ".join(c.ljust(w) if j < 2 else c.rjust(w) for j, (c, w) in enumerate(zip(r, widths))))
        if i == 0:
            print("  ".join("-" * w for w in widths))
    return ok_all


def bench(seconds: float, nice: int = 0) -> int:
    from fosusp_bringup.recording import Launcher, Recorder
    from fosusp_bringup.ros_domain import private_ros_env

    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as tmp:
        work = Path(tmp)
        env = private_ros_env(log_dir=work / "ros_log")
        token = f"bench_recorder_{os.getpid()}"
        domain = env["ROS_DOMAIN_ID"]
        with Launcher(env=env, run_dir=work / "runs") as la, Recorder(la, bag_dir=work / "bags", nice=nice) as rec:
            pub = subprocess.Popen(
                [sys.executable, __file__, "--role", "publisher", "--seconds", repr(seconds), "--token", token],
                env=env,
                cwd=ROOT,
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                text=True,
            )
            try:
                assert pub.stdin is not None and pub.stdout is not None
                line = pub.stdout.readline().strip()
                if line != "ready":
                    print(f"FAIL: the publisher did not come up: {line or pub.wait()}")
                    return 1
                rec.start(RUN_ID, {"extra": {"benchmark": "bench_recorder", "seconds": seconds}}, "bench: recorder\n")
                cpu0, t0 = _cpu_s(rec.pid), time.perf_counter()
                pub.stdin.write("go\n")
                pub.stdin.flush()
                line = pub.stdout.readline()
                cpu_pub, wall_pub = _cpu_s(rec.pid) - cpu0, time.perf_counter() - t0
                pub.wait(timeout=60)
                if not line.startswith("{") or "error" in json.loads(line):
                    print(f"the publisher failed (exit {pub.returncode}): {line.strip()}")
                    return 1
                report = json.loads(line)
                bag = rec.stop(timeout=60.0)
                cpu, wall = _cpu_s(rec.pid) - cpu0, time.perf_counter() - t0
            finally:
                if pub.poll() is None:
                    pub.kill()
                    pub.wait()
        load = os.getloadavg()
        got = _read_back(bag, token)
        size = sum(f.stat().st_size for f in bag.iterdir() if f.is_file())
        mcap = (bag / f"{bag.name}.mcap").stat().st_size

    import numpy as np
    from bench_nodes.qos import STALL_BUDGET_S as QUEUE_S

    published = report["published"]
    ok_all = _print_topics(report, got)
    total = sum(int(v) for v in published.values())
    lag = got[FAST[0]]["lag_ms"]
    print()
    print(f"recording:  {seconds:g} s asked, publisher loop {report['wall_s']:.2f} s, start to closed bag {wall:.2f} s")
    print(
        f"recorder:   CPU {cpu_pub:.2f} s (user + system) while publishing = {100 * cpu_pub / wall_pub:.1f} % of "
        f"one core, {1e6 * cpu_pub / total:.1f} us per message ({total} messages); {cpu:.2f} s to the closed bag"
    )
    print(
        f"            receive lag of {FAST[0]} (recorder log time - publisher stamp): p50 {np.percentile(lag, 50):.2f}"
        f" ms, p99 {np.percentile(lag, 99):.1f} ms, max {lag.max():.1f} ms (its queue holds {QUEUE_S:g} s)"
    )
    print(f"bag:        {size / 1e6:.2f} MB ({mcap / 1e6:.2f} MB MCAP, zstd), {size / 1e6 / seconds * 60:.2f} MB/min")
    print(
        f"publisher:  tick lateness p50 {report['late_p50_ms']:.3f} ms, p99 {report['late_p99_ms']:.3f} ms, "
        f"max {report['late_max_ms']:.1f} ms; CPU {report['cpu_s']:.1f} s"
    )
    foreign = {t: got[t]["foreign"] for t in got if got[t]["foreign"]}
    if foreign:
        print(
            f"foreign:    messages of another graph in ROS domain {domain} were recorded too (not counted above): "
            + ", ".join(f"{t} {n}" for t, n in foreign.items())
        )
    print(f"machine:    load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1, 5, 15 min; 2 cores)")
    verdict = "PASS" if ok_all else "FAIL"
    print(f"{verdict}: every topic recorded {'with zero loss' if ok_all else 'NOT without loss'} over {seconds:g} s")
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    p.add_argument("--seconds", type=float, default=60.0, help="recording length [s] (default 60)")
    p.add_argument("--soak", action="store_true", help=f"the soak variant: {SOAK_S:g} s")
    p.add_argument(
        "--recorder-nice",
        type=int,
        default=0,
        choices=range(20),
        metavar="N",
        help="run the recorder at niceness N (0..19): starved by whatever else runs (default 0)",
    )
    p.add_argument("--role", choices=("bench", "publisher"), default="bench", help=argparse.SUPPRESS)
    p.add_argument("--token", default="bench_recorder", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    seconds = SOAK_S if args.soak else args.seconds
    if not (0 < seconds <= 24 * 3600):
        p.error(f"--seconds {seconds:g} is not allowed: must be > 0 and <= 86400")
    if args.role == "publisher":
        return publisher(seconds, args.token)
    return bench(seconds, args.recorder_nice)


if __name__ == "__main__":
    sys.exit(main())
