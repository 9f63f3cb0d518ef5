"""A node process destroys its DDS participant before its interpreter exits.

What a participant leaves in /dev/shm when it is not destroyed (its segment, its port files and
their locks) stays there after the process is gone. ``run_node`` must therefore have destroyed it
by the time it returns, on a clean stop and on a refused parameter alike, instead of leaving it
to the interpreter's exit (which frees it in no defined order, or not at all).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path

import pytest
from conftest import isolated_ros_env
from fosusp_core.contract import STACKS_SIGNAL

# The node runs in this child; it prints run_node's code and the Fast DDS files it still maps.
_CHILD = textwrap.dedent(
    """
    import importlib, os, signal, sys, threading, time
    from bench_nodes.runtime import run_node

    module, cls, plan = sys.argv[1], sys.argv[2], sys.argv[3]
    node_class = getattr(importlib.import_module(module), cls)

    def send():  # plan: "DELAY:SIGNAL,..." -- each signal DELAY [s] after the one before
        for step in plan.split(","):
            delay, name = step.split(":")
            time.sleep(float(delay))
            os.kill(os.getpid(), getattr(signal, "SIG" + name))

    def mapped():
        # A segment already unlinked (a peer's, removed by its owner: "... (deleted)") leaves
        # nothing in /dev/shm; the files that would stay behind are those still there.
        with open("/proc/self/maps") as f:
            return sorted({ln.split()[5] for ln in f if "/dev/shm/fastdds" in ln and "(deleted)" not in ln})

    def factory():
        node = node_class()
        print("up", len(mapped()), flush=True)
        threading.Thread(target=send, daemon=True).start()
        return node

    rc = run_node(factory, [module, *sys.argv[4:]])
    print("returned", rc, *mapped(), flush=True)
    """
)


def _run(tmp_path: Path, module: str, cls: str, *ros_args: str, plan: str = "1.0:INT") -> list[str]:
    lines, _ = _run_logged(tmp_path, module, cls, *ros_args, plan=plan)
    return lines


def _run_logged(tmp_path: Path, module: str, cls: str, *ros_args: str, plan: str) -> tuple[list[str], str]:
    """The child's ``up`` and ``returned`` lines, and its log (stderr: what the launcher's log file gets)."""
    proc = subprocess.run(
        [sys.executable, "-c", _CHILD, module, cls, plan, *ros_args],
        env=isolated_ros_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=60,
        check=False,
    )
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith(("up", "returned"))]
    assert lines and lines[-1].startswith("returned"), proc.stdout + proc.stderr
    return lines, proc.stderr


@pytest.mark.parametrize(
    ("module", "cls"),
    [("bench_nodes.daq_node", "DaqNode"), ("bench_nodes.sim_rig_node", "SimRigNode")],
)
def test_a_stopped_node_has_destroyed_its_participant_when_run_node_returns(
    tmp_path: Path, module: str, cls: str
) -> None:
    up, returned = _run(tmp_path, module, cls)
    assert int(up.split()[1]) > 0, up  # the participant's shared memory was there while it ran
    assert returned.split() == ["returned", "0"], returned  # code 0 and nothing mapped any more


def test_a_node_refusing_a_parameter_has_destroyed_its_participant(tmp_path: Path) -> None:
    (returned,) = _run(tmp_path, "bench_nodes.actuator_node", "ActuatorNode", "--ros-args", "-p", "limits.stroke:=5.0")
    assert returned.split() == ["returned", "2"], returned


def test_a_node_asked_for_its_stacks_writes_them_to_its_log_and_runs_on(tmp_path: Path) -> None:
    """What the launcher asks of a node that did not stop, before it kills it (STACKS_SIGNAL)."""
    ask = STACKS_SIGNAL.name.removeprefix("SIG")
    (_, returned), log = _run_logged(
        tmp_path, "bench_nodes.circuit_model_node", "CircuitModelNode", plan=f"1.0:{ask},1.0:INT"
    )
    assert "Current thread" in log and "in run_node" in log and "in spin" in log, log  # where its main thread was
    assert returned.split() == ["returned", "0"], returned  # it ran on, then stopped cleanly on SIGINT
