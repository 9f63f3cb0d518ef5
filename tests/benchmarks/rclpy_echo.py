"""The peer of the bench graph's realtime benchmark: a bare rclpy round trip, nothing else.

Two processes on loopback, the same messages and QoS as the bench loop: ``ping`` publishes a
``DaqSamples`` (N = 1) on an absolute-deadline 1 kHz loop (sleep in ``spin_once`` to just before
the tick, then poll to it, as :class:`bench_nodes.sim_rig_node.SimRigNode` does), ``pong``
answers each with a ``CircuitState`` of the same sequence number, and ``ping`` times the round
trip. No model, no plant, no other node: it is the floor rclpy + Fast DDS put under any Python
closed loop on this machine, so the graph's figures can be read against it.

Usage (run by ``bench_graph.py``; also by hand)::

    python tests/benchmarks/rclpy_echo.py --seconds 60 [--executor events|single_threaded]

prints one JSON line: ``{"p50_ms": .., "p99_ms": .., "max_ms": .., "on_time_pct": .., "lost": ..}``
where a cycle is on time when the answer to the previous sample is in by the tick.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def _executor(kind: str) -> object:
    from bench_nodes.runtime import make_executor

    return make_executor(kind)


def pong(executor_kind: str) -> int:
    import rclpy
    from bench_nodes.qos import SENSOR, circuit_state_qos
    from fosusp_interfaces.msg import CircuitState, DaqSamples
    from rclpy.executors import ExternalShutdownException

    rclpy.init()
    node = rclpy.create_node("echo_pong")
    pub = node.create_publisher(CircuitState, "/echo/state", circuit_state_qos(1.0))
    out = CircuitState()

    def on_sample(msg: DaqSamples) -> None:
        out.header.stamp = msg.header.stamp
        out.seq = msg.seq
        out.velocity = float(msg.relative_velocity[0])
        pub.publish(out)

    node.create_subscription(DaqSamples, "/echo/samples", on_sample, SENSOR)
    ex = _executor(executor_kind)
    ex.add_node(node)  # type: ignore[attr-defined]
    print("ready", flush=True)
    try:
        while rclpy.ok():
            ex.spin_once(timeout_sec=0.1)  # type: ignore[attr-defined]
    except (KeyboardInterrupt, ExternalShutdownException):
        pass  # terminated by the benchmark: the normal end
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def ping(executor_kind: str, seconds: float) -> dict[str, float]:
    import rclpy
    from bench_nodes.qos import SENSOR, circuit_state_qos
    from fosusp_interfaces.msg import CircuitState, DaqSamples

    rclpy.init()
    node = rclpy.create_node("echo_ping")
    pub = node.create_publisher(DaqSamples, "/echo/samples", SENSOR)
    n = int(seconds * 1000)
    sent = np.zeros(n)
    got = np.full(n, np.nan)

    def on_state(msg: CircuitState) -> None:
        k = int(msg.seq)
        if 0 <= k < n:
            got[k] = time.perf_counter()

    node.create_subscription(CircuitState, "/echo/state", on_state, circuit_state_qos(1.0))
    ex = _executor(executor_kind)
    ex.add_node(node)  # type: ignore[attr-defined]
    deadline = time.monotonic() + 10.0
    while pub.get_subscription_count() == 0 or node.count_publishers("/echo/state") == 0:
        ex.spin_once(timeout_sec=0.05)  # type: ignore[attr-defined]
        if time.monotonic() > deadline:
            raise RuntimeError("echo: pong did not match within 10 s")
    time.sleep(0.5)  # let the reliable readers settle
    msg = DaqSamples()
    msg.sample_period = 1e-3
    for name in ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp"):
        setattr(msg, name, [0.0])
    margin, dt = 2e-4, 1e-3
    late = 0
    t0 = time.perf_counter() + 0.01
    for k in range(n):
        tick = t0 + k * dt
        while (remaining := tick - time.perf_counter()) > margin:
            ex.spin_once(timeout_sec=remaining - margin)  # type: ignore[attr-defined]
        while time.perf_counter() < tick:
            ex.spin_once(timeout_sec=0.0)  # type: ignore[attr-defined]
        if k > 0 and not got[k - 1] > 0:
            late += 1
        msg.seq = k
        msg.relative_velocity[0] = float(k)
        sent[k] = time.perf_counter()
        pub.publish(msg)
    end = time.perf_counter() + 1.0
    while time.perf_counter() < end and np.isnan(got[-1]):
        ex.spin_once(timeout_sec=0.01)  # type: ignore[attr-defined]
    node.destroy_node()
    rclpy.try_shutdown()
    ok = ~np.isnan(got)
    lat = (got[ok] - sent[ok]) * 1e3
    return {
        "p50_ms": float(np.percentile(lat, 50)),
        "p99_ms": float(np.percentile(lat, 99)),
        "max_ms": float(lat.max()),
        "on_time_pct": 100.0 * (1.0 - late / max(1, n - 1)),
        "lost": int(n - ok.sum()),
    }


def round_trip(executor_kind: str, seconds: float, env: dict[str, str], *, scheduled: bool = False) -> dict[str, float]:
    """Run pong in its own process and ping in another; the ping figures.

    With ``scheduled``, both get what the shipped ``realtime:`` section gives the rig (ping) and
    the circuit model (pong): their SCHED_FIFO priority and CPUs, and the CPU idle latency.
    """
    from fosusp_bringup.graph_config import load_config
    from fosusp_bringup.scheduling import CpuLatency, child_setup

    here = str(Path(__file__).resolve())
    rt = load_config(ROOT / "config" / "bench_sim.yaml").scheduling("realtime")
    many = (os.cpu_count() or 1) > 1

    def setup(node: str) -> object:
        return child_setup(0, rt.priority.get(node, 0), rt.cpus.get(node, ()) if many else ())

    setup_ping = setup("sim_rig") if scheduled else None
    setup_pong = setup("circuit_model") if scheduled else None
    hold = CpuLatency(rt.cpu_latency) if scheduled and rt.cpu_latency is not None else None
    try:
        with subprocess.Popen(
            [sys.executable, here, "--role", "pong", "--executor", executor_kind],
            env=env,
            stdout=subprocess.PIPE,
            text=True,
            preexec_fn=setup_pong,  # noqa: PLW1509 (scheduler calls only)
        ) as peer:
            try:
                assert peer.stdout is not None
                peer.stdout.readline()  # "ready"
                proc = subprocess.run(
                    [sys.executable, here, "--role", "ping", "--executor", executor_kind, "--seconds", str(seconds)],
                    env=env,
                    capture_output=True,
                    text=True,
                    timeout=60 + 2 * seconds,
                    check=False,
                    preexec_fn=setup_ping,
                )
            finally:
                peer.terminate()
                peer.wait(timeout=10)
    finally:
        if hold is not None:
            hold.close()
    if proc.returncode != 0:
        raise RuntimeError(f"echo ping failed: {proc.stderr.strip()[-500:]}")
    result: dict[str, float] = json.loads(proc.stdout.strip().splitlines()[-1])
    return result


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--role", choices=("ping", "pong", "both"), default="both")
    ap.add_argument("--executor", choices=("events", "single_threaded"), default="events")
    ap.add_argument("--seconds", type=float, default=60.0, help="length of the run [s]")
    args = ap.parse_args(argv)
    if args.role == "pong":
        return pong(args.executor)
    if args.role == "ping":
        print(json.dumps(ping(args.executor, args.seconds)))
        return 0
    sys.path.insert(0, str(ROOT / "bringup_scripts" / "src"))
    from fosusp_bringup.ros_domain import private_ros_env

    env = private_ros_env(log_dir=Path(os.environ.get("TMPDIR", "/tmp")))
    print(json.dumps(round_trip(args.executor, args.seconds, env)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
