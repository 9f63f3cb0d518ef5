"""One bench graph per ROS domain on this machine (fosusp_bringup.ros_domain.hold_domain)."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.ros_domain import DomainInUse, hold_domain


def test_a_domain_another_process_holds_is_refused_naming_it_until_it_lets_go(tmp_path: Path) -> None:
    holder = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import sys, time; from pathlib import Path; from fosusp_bringup.ros_domain import hold_domain; "
            f"h = hold_domain(7, folder=Path({str(tmp_path)!r})); print('held', flush=True); sys.stdin.read()",
        ],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        text=True,
    )
    try:
        assert holder.stdout is not None and holder.stdout.readline().strip() == "held"
        with pytest.raises(
            DomainInUse, match=f"ROS domain 7 is in use by another bench graph \\(process {holder.pid}\\)"
        ):
            hold_domain(7, folder=tmp_path)
        assert issubclass(DomainInUse, GraphError)
        hold_domain(8, folder=tmp_path).release()  # another domain is free
    finally:
        assert holder.stdin is not None
        holder.stdin.close()
        holder.wait(timeout=10)
    deadline = time.monotonic() + 5.0
    while True:  # the process's exit lets the domain go
        try:
            hold = hold_domain(7, folder=tmp_path)
            break
        except DomainInUse:
            assert time.monotonic() < deadline
            time.sleep(0.05)
    hold.release()
    hold.release()  # a second release does nothing


def test_a_private_graph_draws_its_domain_from_the_range_the_environment_gives(
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    """A test run's parallel workers each keep the private graphs of their commands to their share."""
    from fosusp_bringup.ros_domain import DOMAINS_VARIABLE, free_domain, private_ros_env

    monkeypatch.setenv(DOMAINS_VARIABLE, "40-42")
    assert {free_domain() for _ in range(30)} <= {40, 41, 42}
    assert 40 <= int(private_ros_env()["ROS_DOMAIN_ID"]) <= 42
    assert free_domain(7, 7) == 7  # a range given wins
    monkeypatch.setenv(DOMAINS_VARIABLE, "not-a-range")
    assert 1 <= free_domain() <= 101
