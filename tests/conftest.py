"""Shared test configuration: hypothesis profiles sized for a 2-core CI machine."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from types import FrameType
from typing import TYPE_CHECKING

import pytest
from fosusp_bringup.ros_domain import DOMAINS_VARIABLE, free_domain
from hypothesis import HealthCheck, settings

if TYPE_CHECKING:
    from ros_inprocess import Ros

# CI and the default run are derandomised: the same examples every run, so a green main stays
# green. HYPOTHESIS_PROFILE=explore searches afresh (and finds new cases) when developing.
settings.register_profile("ci", deadline=None, derandomize=True, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("explore", deadline=None, suppress_health_check=[HealthCheck.too_slow])
settings.register_profile("dev", deadline=None, max_examples=50)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


def fifo_allowed() -> bool:
    """Whether this machine lets a process take SCHED_FIFO (root, CAP_SYS_NICE or an rtprio limit)."""
    probe = [sys.executable, "-c", "import os; os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(1))"]
    return subprocess.run(probe, capture_output=True, check=False).returncode == 0


def pytest_configure(config: pytest.Config) -> None:
    # The private graphs the tests' commands start (fosusp demo) draw from this worker's share too.
    low, high = worker_domains()
    os.environ[DOMAINS_VARIABLE] = f"{low}-{high}"
    config.addinivalue_line(
        "markers",
        "solo: holds a wall-clock bound (a deadline, a lease, a pause); `fosusp test` runs these "
        "after the parallel phase, one at a time, with nothing else on the machine",
    )


def worker_domains() -> tuple[int, int]:
    """The ROS domains this pytest-xdist worker draws from: a share of 1..101 of its own.

    Two workers drawing from one range could both take a domain in the instant before either
    has bound its ports; disjoint shares make that impossible.
    """
    worker = os.environ.get("PYTEST_XDIST_WORKER", "")
    count = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
    if not worker.startswith("gw") or count < 2:
        return 1, 101
    span = 101 // count
    index = int(worker[2:])
    return 1 + index * span, (index + 1) * span


WIDE_WATCHDOGS = {"sim_rig": {"circuit_timeout": 2.0}, "actuator": {"watchdog_timeout": 5.0}}
"""A test campaign's ``bench.nodes``: on a loaded 2-core machine a lockstep sample can take longer
than the rig's and the actuator's wall-clock watchdogs allow (seen: 0.95 s without feedback on a
run, against the 0.5 s default); what those watchdogs guard is tested on its own."""


def isolated_ros_env(home: Path) -> dict[str, str]:
    """Environment for a ROS 2 process under test: loopback discovery only, a random domain.

    Every test that starts rclpy processes uses this (brief rule 7): discovery stays on
    localhost, each test gets its own ROS_DOMAIN_ID (1..101, Fast DDS's safe range on one
    host; one no participant on the machine uses, :func:`fosusp_bringup.ros_domain.free_domain`),
    and logs go below ``home``.
    """
    env = {k: v for k, v in os.environ.items() if k not in {"_ROS_WHEELS_BOOTSTRAP_COMPLETE", "ROS_LOCALHOST_ONLY"}}
    env.update(
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
        ROS_DOMAIN_ID=str(free_domain(*worker_domains())),
        HOME=str(home),
        ROS_LOG_DIR=str(home / "ros_log"),
        PYTHONUNBUFFERED="1",
    )
    return env


@pytest.fixture
def ros_env(tmp_path: Path) -> dict[str, str]:
    """An isolated ROS 2 environment (see :func:`isolated_ros_env`)."""
    return isolated_ros_env(tmp_path)


@pytest.fixture
def ros(ros_env: dict[str, str], monkeypatch: pytest.MonkeyPatch) -> Iterator[Ros]:
    """rclpy in this process, in the isolated environment of ``ros_env`` (``tests/ros_inprocess.py``)."""
    from ros_inprocess import Ros

    for key in ("ROS_LOCALHOST_ONLY", "_ROS_WHEELS_BOOTSTRAP_COMPLETE"):
        monkeypatch.delenv(key, raising=False)
    for key, value in ros_env.items():
        monkeypatch.setenv(key, value)
    r = Ros()
    try:
        yield r
    finally:
        r.close()


_DEFAULT_LIMIT_S = 120


@pytest.fixture
def patient_bench_file(tmp_path: Path) -> str:
    """The sample cDAQ bench file with a long read timeout, for tests that step the fake clock."""
    from nidaqmx_fakes import patient_bench

    return str(patient_bench(tmp_path))


@pytest.fixture(autouse=True)
def _time_limit(request: pytest.FixtureRequest) -> Iterator[None]:
    """Integration tests start whole process graphs: each gets a hard wall-time limit.

    A module sets ``_LIMIT_S`` [s] to change the default; the alarm turns a hung graph into a
    failing test instead of a stalled CI run. Unit tests run without one.
    """
    if "integration" not in request.node.path.parts:
        yield
        return
    limit = int(getattr(request.module, "_LIMIT_S", _DEFAULT_LIMIT_S))

    def expire(signum: int, frame: FrameType | None) -> None:
        raise TimeoutError(f"test exceeded {limit} s")

    old = signal.signal(signal.SIGALRM, expire)
    signal.alarm(limit)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


_EXIT_STATUS: list[int] = []


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    _EXIT_STATUS.append(int(exitstatus))


def pytest_unconfigure(config: pytest.Config) -> None:
    """End the session with os._exit when a launcher participant's teardown hung.

    Its threads are deadlocked (fosusp_bringup.launcher_node.teardown_hung) and the interpreter's exit
    would hang destroying it again, leaving CI stalled after the summary.
    """
    from fosusp_bringup import launcher_node

    if launcher_node.teardown_hung():
        print("conftest: a launcher DDS participant hung at teardown; ending the session with os._exit", flush=True)
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(_EXIT_STATUS[-1] if _EXIT_STATUS else 1)
