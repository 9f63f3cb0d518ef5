"""Node processes: start a bench node module as a process of its own, read its log, stop it.

Every node runs as ``python -m <module> --ros-args --params-file FILE`` (there is no ``ros2
launch`` on pip), with its parameters written to a YAML params file and its output to a log
file. Each is started in its own session, so a Ctrl-C at the terminal reaches the launcher
only, which then stops the nodes in order; and each is tied to the launcher's life
(``PR_SET_PDEATHSIG``, set with the scheduling before exec: :meth:`Scheduling.setup_for
<fosusp_bringup.scheduling.Scheduling.setup_for>`). :func:`stop` ends them with SIGINT (a node
leaves through its lifecycle and ``rclpy.shutdown``, which removes its Fast DDS shared
memory) and escalates to SIGKILL only after a timeout, later for a node whose main thread is
still running (slow on a loaded machine) than for one whose main thread has stopped (stuck).
Before that kill, a node that has its stack dump handler installed
(:data:`fosusp_core.contract.STACKS_SIGNAL`, :func:`bench_nodes.runtime.run_node`) is asked to
write where each of its threads is into its log, and one line saying why it was killed goes
after it (:func:`note_kill`): the log says what the node was stuck in.
"""

from __future__ import annotations

import contextlib
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import yaml
from fosusp_core.contract import STACKS_SIGNAL

from fosusp_bringup.scheduling import Scheduling

__all__ = ["GRACE_S", "STUCK_S", "spawn", "stop", "log_tail", "note_kill", "dump_stacks", "catches", "main_thread_cpu"]

_KILL_WAIT_S = 5.0  # after SIGKILL, for the kernel to reap the process
GRACE_S = 20.0
"""The most a node still leaving (its main thread running) gets past the stop's timeout [s]."""
STUCK_S = 2.0
"""A node whose main thread has not run for this long after the timeout is stuck, not slow [s]."""
_DUMP_WAIT_S = 0.5  # for a stuck node to write its threads' stacks (a C signal handler: immediate)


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


def stop(
    processes: Mapping[str, subprocess.Popen[bytes]],
    timeout: float = 10.0,
    *,
    grace: float = GRACE_S,
    before_kill: Callable[[str, str], None] | None = None,
) -> list[str]:
    """Stop ``processes`` (name -> process): SIGINT to each live one, SIGKILL to those not gone in time.

    They are all signalled first and share one deadline, ``timeout`` after SIGINT, so they leave
    in parallel. One still there then is given up to ``grace`` more while its main thread runs
    (a teardown on a loaded machine is slow, not stuck), and killed once its main thread has not
    run for :data:`STUCK_S` (a deadlock) or the grace is over.

    Parameters
    ----------
    processes : mapping
        Name -> process.
    timeout : float
        How long they have to leave after SIGINT [s].
    grace : float
        The most a process whose main thread still runs gets past ``timeout`` [s].
    before_kill : callable, optional
        Called with a process's name and why it is killed (one line) just before the kill,
        while it still runs (to note what it holds, e.g. its shared memory), after it was asked
        for its stacks (:func:`dump_stacks`).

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
    t0 = time.monotonic()
    for name, popen in processes.items():
        try:
            popen.wait(timeout=max(0.1, t0 + timeout - time.monotonic()))
        except subprocess.TimeoutExpired:
            why = _outlasted(popen, grace)
            if not why:
                continue
            forced.append(name)
            why = f"{name} {why.format(timeout=timeout, total=timeout + grace)}: killed (SIGKILL)"
            dump_stacks(popen)
            if before_kill is not None:
                before_kill(name, why)
            popen.kill()
            popen.wait(timeout=_KILL_WAIT_S)
    return forced


def main_thread_cpu(pid: int) -> int | None:
    """CPU time the main thread of process ``pid`` has used [clock ticks]; None if it cannot be read."""
    with contextlib.suppress(OSError, ValueError, IndexError):
        fields = Path(f"/proc/{pid}/task/{pid}/stat").read_text(encoding="ascii").rsplit(")", 1)[1].split()
        return int(fields[11]) + int(fields[12])  # utime, stime: stat's fields 14 and 15
    return None


_STUCK = "did not exit within {timeout:g} s of SIGINT, and its main thread had stopped running"
_SLOW = "still running {total:g} s after SIGINT"


def _outlasted(popen: subprocess.Popen[bytes], grace: float) -> str:
    """Wait up to ``grace`` [s] for ``popen`` to end while its main thread runs: "" if it ended, else why not."""
    end = time.monotonic() + grace
    last = main_thread_cpu(popen.pid)
    while last is not None and time.monotonic() < end:
        try:
            popen.wait(timeout=min(STUCK_S, max(0.0, end - time.monotonic())))
            return ""
        except subprocess.TimeoutExpired:
            now = main_thread_cpu(popen.pid)
            if now is None or now <= last:
                break
            last = now
    if popen.poll() is not None:
        return ""
    return _SLOW if time.monotonic() >= end else _STUCK


def catches(pid: int, signum: int) -> bool:
    """Process ``pid`` has a handler for signal ``signum`` (its ``SigCgt`` mask in /proc; False if unreadable)."""
    with contextlib.suppress(OSError, ValueError, StopIteration):
        status = Path(f"/proc/{pid}/status").read_text(encoding="ascii")
        mask = next(ln for ln in status.splitlines() if ln.startswith("SigCgt:")).split()[1]
        return bool(int(mask, 16) >> (signum - 1) & 1)
    return False


def dump_stacks(popen: subprocess.Popen[bytes], wait: float = _DUMP_WAIT_S) -> bool:
    """Ask a stuck node to write its threads' stacks into its log (:data:`STACKS_SIGNAL`); True if asked.

    Only a process that handles the signal is sent it (one that does not yet, still starting
    up, would be ended by it, and its exit would not say it was killed).
    """
    if popen.poll() is not None or not catches(popen.pid, STACKS_SIGNAL):
        return False
    with contextlib.suppress(ProcessLookupError):
        popen.send_signal(STACKS_SIGNAL)
        time.sleep(wait)
        return True
    return False


def note_kill(log: Path, why: str) -> str:
    """Append ``why`` (from :func:`stop`: the launcher killed the node, and why) to the node's log.

    Returns
    -------
    str
        ``why`` and where the node's log is, for the launcher's own output.

    Examples
    --------
    >>> print(note_kill(Path("/nonexistent/daq.log"), "daq still running 30 s after SIGINT").replace("; ", "\\n"))
    daq still running 30 s after SIGINT
    where its threads were is at the end of its log: /nonexistent/daq.log
    """
    with contextlib.suppress(OSError), log.open("a", encoding="utf-8") as f:
        f.write(f"[launcher] {why}\n")
    return f"{why}; where its threads were is at the end of its log: {log}"


def log_tail(log: Path, lines: int = 6) -> str:
    """The last ``lines`` non-blank lines of a process's log, joined with `` | `` (empty if unreadable)."""
    try:
        text = log.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return ""
    return " | ".join([ln for ln in text.strip().splitlines() if ln.strip()][-lines:])
