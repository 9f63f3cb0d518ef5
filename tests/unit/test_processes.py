"""Stopping node processes: SIGINT; a slow one is waited for, a stuck one writes its stacks and is killed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

from fosusp_bringup.processes import catches, dump_stacks, main_thread_cpu, note_kill, stop
from fosusp_core.contract import STACKS_SIGNAL

# A process that SIGINT does not end. "stuck": its main thread sleeps for good, as a node's in a
# deadlocked teardown waits on a lock. "slow": its main thread works for BUSY seconds, as a
# node's teardown on a loaded machine, then it exits. With "handler" it has the stack dump
# handler bench_nodes.runtime.run_node installs.
_CHILD = textwrap.dedent(
    """
    import faulthandler, signal, sys, time
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    mode, handler, busy = sys.argv[1], sys.argv[2], float(sys.argv[3])
    if handler == "handler":
        faulthandler.register(signal.SIGUSR1, file=sys.stderr, all_threads=True)
    print("ready", flush=True)

    def stuck_in_teardown():
        while True:
            time.sleep(1.0)

    def slow_teardown():
        end = time.monotonic() + busy
        while time.monotonic() < end:
            sum(range(10_000))

    stuck_in_teardown() if mode == "stuck" else slow_teardown()
    """
)


def _start(log: Path, mode: str, handler: str = "handler", busy: float = 0.0) -> subprocess.Popen[bytes]:
    with log.open("wb") as out:
        p = subprocess.Popen(
            [sys.executable, "-c", _CHILD, mode, handler, str(busy)], stdout=out, stderr=subprocess.STDOUT
        )
    end = time.monotonic() + 30.0
    while "ready" not in log.read_text(encoding="utf-8") and time.monotonic() < end:
        time.sleep(0.02)
    return p


def test_a_process_stuck_after_sigint_writes_its_stacks_and_is_killed(tmp_path: Path) -> None:
    log = tmp_path / "circuit_model.log"
    p = _start(log, "stuck")
    assert catches(p.pid, STACKS_SIGNAL)
    seen: list[tuple[str, str, bool]] = []
    t0 = time.monotonic()
    forced = stop({"circuit_model": p}, 0.5, before_kill=lambda n, why: seen.append((n, why, p.poll() is None)))
    wall = time.monotonic() - t0
    assert forced == ["circuit_model"] and p.returncode == -signal.SIGKILL
    why = "circuit_model did not exit within 0.5 s of SIGINT, and its main thread had stopped running: killed (SIGKILL)"
    assert seen == [("circuit_model", why, True)]  # said while it still ran: what it holds can be read
    assert wall < 6.0  # the timeout, the 2 s that show it stuck, the dump: not the 20 s grace
    text = log.read_text(encoding="utf-8")
    assert "Current thread" in text and "in stuck_in_teardown" in text, text
    note_kill(log, why)
    assert log.read_text(encoding="utf-8").splitlines()[-1] == f"[launcher] {why}"


def test_a_process_whose_main_thread_still_runs_is_given_its_grace(tmp_path: Path) -> None:
    p = _start(tmp_path / "circuit_model.log", "slow", busy=3.0)
    assert stop({"circuit_model": p}, 0.5, grace=20.0) == []  # slow, not stuck: it left on its own
    assert p.returncode == 0


def test_a_process_still_running_when_the_grace_is_over_is_killed(tmp_path: Path) -> None:
    p = _start(tmp_path / "daq.log", "slow", busy=60.0)
    before = main_thread_cpu(p.pid)
    seen: list[str] = []
    assert stop({"daq": p}, 0.5, grace=2.5, before_kill=lambda n, why: seen.append(why)) == ["daq"]
    assert seen == ["daq still running 3 s after SIGINT: killed (SIGKILL)"]
    assert before is not None and p.returncode == -signal.SIGKILL


def test_a_process_without_the_handler_is_not_sent_the_stacks_signal(tmp_path: Path) -> None:
    """Still starting up (no handler yet), the signal would end it, and its exit would not say it was killed."""
    p = _start(tmp_path / "daq.log", "stuck", handler="none")
    assert not catches(p.pid, STACKS_SIGNAL)
    assert not dump_stacks(p)
    assert stop({"daq": p}, 0.3) == ["daq"]
    assert p.returncode == -signal.SIGKILL  # not -SIGUSR1


def test_processes_that_leave_on_sigint_are_not_killed(tmp_path: Path) -> None:
    log = tmp_path / "sim_rig.log"
    with log.open("wb") as out:
        p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], stdout=out, stderr=out)
    called: list[str] = []
    assert stop({"sim_rig": p}, 10.0, before_kill=lambda n, why: called.append(n)) == []
    assert p.returncode == -signal.SIGINT and called == []
    assert not dump_stacks(p)  # gone: nothing to ask
    assert not catches(os.getpid() + 10**7, STACKS_SIGNAL) and main_thread_cpu(os.getpid() + 10**7) is None
