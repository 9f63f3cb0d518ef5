"""Node processes: start a bench node module as a process of its own, read its log, stop it.

Every node runs as ``python -m <module> --ros-args --params-file FILE`` (there is no ``ros2
launch`` on pip), with its parameters written to a YAML params file and its output to a log
file. Each is started in its own session, so a Ctrl-C at the terminal reaches the launcher
only, which then stops the nodes in order; and each is tied to the launcher's life
(``PR_SET_PDEATHSIG``, set with the scheduling before exec: :meth:`Scheduling.setup_for
<fosusp_bringup.scheduling.Scheduling.setup_for>`). :func:`stop` ends them with SIGINT (a node
leaves through its lifecycle and ``rclpy.shutdown``, which removes its Fast DDS shared
memory) and escalates to SIGKILL only after a timeout.
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from fosusp_bringup.scheduling import Scheduling

__all__ = ["spawn", "stop", "log_tail"]

_KILL_WAIT_S = 5.0  # after SIGKILL, for the kernel to reap the process


def spawn(
    name: str,
    module: str,
    params: Mapping[str, Any],
    *,
    params_dir: Path,
    log: Path,
    env: Mapping[str, str],
    schedule: Scheduling,
    nice: int = 0,
) -> subprocess.Popen[bytes]:
    """Start bench node module ``module`` as the process of node ``name``.

    Parameters
    ----------
    name : str
        The node's name: its parameters are written for ``/<name>`` to ``<params_dir>/<name>.yaml``.
    module : str
        Python module run with ``-m`` (e.g. ``bench_nodes.circuit_model_node``).
    params : mapping
        ROS parameters (nested mappings become dotted names).
    params_dir : Path
        An existing folder for the params file (it must outlive the process's start-up).
    log : Path
        Where the process's stdout and stderr go (made or truncated).
    env : mapping
        The process's environment (its ROS domain and discovery range).
    schedule : Scheduling
        The scheduling section that applies: what it gives ``name`` is set before exec.
    nice : int
        Scheduling niceness (0 .. 19).

    Returns
    -------
    subprocess.Popen
        The started process, in a session of its own.
    """
    pfile = params_dir / f"{name}.yaml"
    doc = {f"/{name}": {"ros__parameters": dict(params)}}
    pfile.write_text(yaml.safe_dump(doc, sort_keys=True), encoding="utf-8")
    log.parent.mkdir(parents=True, exist_ok=True)
    with log.open("wb") as out:
        return subprocess.Popen(
            [sys.executable, "-m", module, "--ros-args", "--params-file", str(pfile)],
            env=dict(env),
            stdin=subprocess.DEVNULL,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,  # Ctrl-C at the terminal goes to the launcher only
            preexec_fn=schedule.setup_for(name, nice),  # noqa: PLW1509 (prctl, nice, scheduler)
        )


def stop(processes: Mapping[str, subprocess.Popen[bytes]], timeout: float = 10.0) -> list[str]:
    """Stop ``processes`` (name -> process): SIGINT to each live one, SIGKILL to those not gone by ``timeout``.

    They are all signalled first and share one deadline, so they leave in parallel.

    Returns
    -------
    list of str
        The names of the processes that had to be killed (empty after a clean stop).
    """
    forced: list[str] = []
    for popen in processes.values():
        if popen.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                popen.send_signal(signal.SIGINT)
    end = time.monotonic() + timeout
    for name, popen in processes.items():
        try:
            popen.wait(timeout=max(0.1, end - time.monotonic()))
        except subprocess.TimeoutExpired:
            forced.append(name)
            popen.kill()
            popen.wait(timeout=_KILL_WAIT_S)
    return forced


def log_tail(log: Path, lines: int = 6) -> str:
    """The last ``lines`` non-blank lines of a process's log, joined with `` | `` (empty if unreadable)."""
    try:
        text = log.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return " | ".join([ln for ln in text.strip().splitlines() if ln.strip()][-lines:])
