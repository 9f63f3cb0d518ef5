"""The bench session (fosusp_bringup.session) on the real multi-process simulated graph."""

from __future__ import annotations

import contextlib
import itertools
import logging
import re
import subprocess
import sys
import threading
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest
from fosusp_bringup.fileio import load_strut
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.graph_error import GraphError
from fosusp_bringup.node_logs import LATEST, latest
from fosusp_bringup.ros_domain import DomainInUse
from fosusp_bringup.session import (
    BenchSession,
    ReconfigureRefused,
    RunOutcome,
    RunProgress,
    RunRecord,
    RunRefused,
    SessionStatus,
)
from fosusp_core.contract import Refusal, RunState, StopCause
from fosusp_core.records import read_run, run_summaries

from tests.conftest import isolated_ros_env

_LIMIT_S = 300  # a 40-60 s lockstep run with its recorder, on a loaded machine
ROOT = Path(__file__).resolve().parents[2]
SHORT = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 2.0, "seed": 3}, "band_limit": 25.0}


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[BenchSession]:
    """One session for the checks below that leave it as they found it."""
    home = tmp_path_factory.mktemp("shared-session")
    with BenchSession(load_config(), out=home / "s", env=isolated_ros_env(home)) as session:
        yield session
    assert session.forced == [] and session.graph.leftover_shm == []


def test_the_session_example_runs_as_written(tmp_path: Path) -> None:
    doc = (ROOT / "docs" / "SESSION.md").read_text(encoding="utf-8")
    code = re.search(r"```python\n(.*?)```", doc, re.S)
    assert code is not None
    assert len(code.group(1).strip().splitlines()) <= 25
    script = tmp_path / "session_example.py"
    script.write_text(code.group(1), encoding="utf-8")
    r = subprocess.run(
        [sys.executable, str(script)],
        env=isolated_ros_env(tmp_path),
        capture_output=True,
        text=True,
        timeout=180,
        check=False,
    )
    assert r.returncode == 0, r.stderr
    lines = r.stdout.strip().splitlines()
    assert lines[0] == "class-c-20: finished, bag class-c-20"
    values = {ln.split()[0]: float(ln.split()[-2]) for ln in lines[1:]}
    assert 0.1 < values["body"] < 5.0 and 0.1 < values["working"] < 50.0 and 10.0 < values["tyre"] < 5000.0


def test_one_record_per_run_refusals_by_code_and_a_status_stream(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    from fosusp_bringup import session

    seen: list[SessionStatus] = []
    drive = tmp_path / "drive.csv"
    drive.write_text("".join(f"{k / 1000:.3f},0.0\n" for k in range(3000)))
    pin = session._pinned

    def edited_once_pinned(spec: object) -> object:
        """The drive edited between the session's pin and the recorder's read of it."""
        out = pin(spec)  # type: ignore[arg-type]
        drive.write_text(drive.read_text().replace("0.0\n", "0.001\n", 1))
        return out

    spec = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": 3.0, "seed": 2}, "band_limit": 25.0}
    with BenchSession(load_config(), out=tmp_path / "s", env=isolated_ros_env(tmp_path)) as bench:
        unsubscribe = bench.subscribe(seen.append)
        progress: list[float] = []
        record = bench.run(
            spec, run_id="ok", manifest={"speed": 20.0}, on_progress=lambda p: progress.append(p.bench_time)
        )
        unsubscribe()
        with pytest.raises(RunRefused) as refused:
            bench.run({"road": {"type": "iso8608", "class": "Q", "speed": 20.0, "duration": 3.0}}, run_id="bad")
        monkeypatch.setattr(session, "_pinned", edited_once_pinned)
        with pytest.raises(RunRefused) as raced:  # the recorder's refusal is the run's, not a session error
            bench.run({"road": {"type": "file", "path": str(drive)}}, run_id="raced")
        monkeypatch.undo()

        def broken_client(p: RunProgress) -> None:
            if p.bench_time >= 1.0:
                raise RuntimeError("client bug")

        # A client whose callback raises: the run is stopped smoothly, its bag closed, and the
        # session is free for the next run.
        with pytest.raises(RuntimeError, match="client bug"):
            bench.run(spec, run_id="broken", on_progress=broken_client)
        after = bench.run(spec, run_id="after")
        # A drive in memory, as a drive iteration plays it: a file the session names, kept in the bag.
        z = 0.004 * np.sin(2 * np.pi * 2.0 * np.arange(2500) / 1000.0)
        drive = bench.drive_spec(z, speed=20.0, ramp_in=0.25, ramp_out=0.25)
        played = bench.run(drive, run_id="drive", manifest={"speed": 20.0})
        _misuse_then_close_during_a_run(bench, spec, tmp_path)
    assert after.outcome == "finished" and after.cause is StopCause.NONE
    broken = read_run(tmp_path / "s" / "bags" / "broken")
    assert broken.manifest is not None and broken.manifest.outcome == "stopped"
    assert broken.manifest.cause == "stop_request" and "RuntimeError: client bug" in broken.manifest.reason
    assert broken.samples is not None and 1000 <= len(broken.samples) < 3000  # ended early, after 1 s
    assert bench.forced == [] and bench.graph.leftover_shm == []
    assert refused.value.code == Refusal.BAD_SPEC and refused.value.bag is not None
    assert raced.value.code == Refusal.BAD_SPEC and "changed after the run was planned" in str(raced.value)
    assert not (tmp_path / "s" / "bags" / "raced").exists()
    assert record.outcome == "finished" and record.bag == tmp_path / "s" / "bags" / "ok"
    assert record.cause is StopCause.NONE
    # The bag is the record: samples, commands and every node's summary are in it.
    assert len(record.data.samples) == 3000
    assert set(record.summaries) == {"sim_rig", "daq", "circuit_model", "actuator"}
    assert record.summaries["actuator"]["commands"] == 3000
    assert record.summaries["sim_rig"]["samples"] == 3000
    assert record.commands == record.samples == record.planned == 3000  # the counts, without the summaries' keys
    assert played.outcome == "finished" and played.commands == played.samples == played.planned == 2500
    assert played.data.drive is not None and played.data.drive.data == Path(drive["road"]["path"]).read_bytes()
    # Nothing beside the bags but the node logs and the drive given in memory: the bag is the one
    # record of a run.
    assert sorted(p.name for p in (tmp_path / "s").iterdir()) == [".logs", "bags", "drives"]
    logs = bench.graph.log_dir  # this bring-up's folder, the newest
    assert logs.parent == tmp_path / "s" / ".logs" and latest(logs.parent) == logs
    assert sorted(p.name for p in logs.parent.iterdir()) == sorted([logs.name, LATEST])
    assert sorted(p.name for p in logs.iterdir()) == sorted(
        f"{n}.log" for n in ("sim_rig", "daq", "circuit_model", "actuator", "recorder")
    )
    # The status stream saw the run start and end; the progress reached the planned duration.
    assert any(s.source == "run" and s.state == RunState.RUNNING and s.run_id == "ok" for s in seen)
    assert any(s.source == "run" and s.state == RunState.FINISHED and s.run_id == "ok" for s in seen)
    assert progress and progress[-1] == pytest.approx(3.0, abs=0.2)


def _misuse_then_close_during_a_run(bench: BenchSession, spec: dict, tmp_path: Path) -> None:
    """A bag's run id again, a second session in the domain, then close() while a run plays."""
    with pytest.raises(RunRefused) as again:  # the bag exists and is never overwritten: the code says so
        bench.run(spec, run_id="after")
    assert again.value.code == Refusal.BAD_RUN_ID and "exists already" in str(again.value)
    # A second session in this domain is refused before any node of it starts; this one goes on.
    t0 = time.monotonic()
    with pytest.raises(DomainInUse, match=f"ROS domain {bench.graph.domain_id} is in use"):
        BenchSession(load_config(), out=tmp_path / "s2", env=bench.graph.env).start()
    assert time.monotonic() - t0 < 5.0 and not (tmp_path / "s2" / "bags").exists()
    ran: list[object] = []
    player = threading.Thread(target=lambda: ran.append(bench.run(spec, run_id="closed")))
    player.start()
    while bench.graph.monitor is not None and not _bench_time_past(bench, "closed", 1.0):
        time.sleep(0.02)
    bench.close()  # during the run: it is stopped first, and its bag closed whole
    player.join(timeout=30.0)
    assert len(ran) == 1 and isinstance(ran[0], RunRecord) and ran[0].cause is StopCause.STOP_REQUEST
    closed = read_run(tmp_path / "s" / "bags" / "closed")
    assert closed.manifest is not None and closed.manifest.outcome == "stopped"
    # The commands ramped the actuator to rest, and the bag holds the samples of the ramp.
    commands = closed.topics["/rig/actuator/command"]
    assert float(commands["velocity"][-1]) == 0.0 and float(commands["acceleration"][-1]) == 0.0
    assert closed.samples is not None and len(closed.samples) >= len(commands["seq"]) - 2
    assert abs(float(closed.samples["actuator_disp"][-1]) - float(commands["displacement"][-1])) < 1e-3
    assert "actuator" in run_summaries(closed, "closed")  # the run's end came before the shutdown


def _bench_time_past(bench: BenchSession, run_id: str, t: float) -> bool:
    st = bench.graph.monitor.run_status if bench.graph.monitor is not None else None
    return st is not None and st.run_id == run_id and float(st.bench_time) > t


def test_a_listener_that_raises_or_estops_leaves_the_session_working(
    bench: BenchSession, caplog: pytest.LogCaptureFixture
) -> None:
    rest: list[float] = []
    changes: list[SessionStatus] = []
    every: list[SessionStatus] = []
    ticks: list[RunProgress] = []
    progress: list[RunProgress] = []

    def broken(s: SessionStatus) -> None:
        if s.source == "run" and s.state == RunState.RUNNING:
            raise ValueError("live view bug")

    def estop_at_start(s: SessionStatus) -> None:
        if s.source == "run" and s.state == RunState.RUNNING and s.run_id == "estop-from-listener" and not rest:
            rest.append(bench.estop("from a listener"))

    def slow(s: SessionStatus) -> None:  # a live view busy drawing: it holds up no one else
        if s.source == "run" and s.state == RunState.RUNNING:
            time.sleep(3.0)

    bench.subscribe(broken)
    bench.subscribe(slow)
    unsubscribe = [
        bench.subscribe(estop_at_start),
        bench.subscribe(changes.append),
        bench.subscribe(every.append, changes_only=False),
        bench.subscribe_progress(ticks.append, period=0.3),
    ]
    with caplog.at_level(logging.ERROR, logger="fosusp_bringup.session"):
        stopped = bench.run(SHORT, run_id="estop-from-listener", timeout=60.0)
    unsubscribe[0]()
    after = bench.run(SHORT, run_id="after-listeners", timeout=60.0, on_progress=progress.append)
    time.sleep(0.5)  # the listener thread's last calls
    end = time.monotonic() + 10.0  # and the DAQ's final count, once the run's record is settled
    while time.monotonic() < end and not any(
        s.source == "daq" and s.run_id == "after-listeners" and s.samples == 2000 for s in every
    ):
        time.sleep(0.05)
    for u in unsubscribe[1:]:
        u()
    assert stopped.outcome is RunOutcome.ESTOP and stopped.cause is StopCause.ESTOP
    assert len(rest) == 1 and rest[0] >= 0.0
    assert "live view bug" in caplog.text and "unsubscribed" in caplog.text
    assert after.outcome is RunOutcome.FINISHED and len(after.data.samples) == 2000

    def told(source: str, run_id: str, of: list[SessionStatus] = changes) -> list[SessionStatus]:
        return [s for s in of if s.source == source and s.run_id == run_id]

    # Changes only, in order: the run's states once each, not its twice-a-second repeats nor the rig's 10 Hz.
    assert [s.state for s in told("run", "after-listeners")] == [RunState.RUNNING, RunState.FINISHED]
    assert [s.state for s in told("run", "estop-from-listener")] == [
        RunState.RUNNING,
        RunState.RAMPING_DOWN,
        RunState.ESTOP,
    ]
    for source in ("rig", "daq", "run"):
        mine = [(s.state, s.cause, s.run_id) for s in changes if s.source == source]
        assert all(a != b for a, b in itertools.pairwise(mine)), source
    assert len(told("rig", "after-listeners", every)) >= 5 > len(told("rig", "after-listeners"))
    # One cause: the e-stop is the rig's cause too, its state FINISHED as it reports it. A rig
    # status that came before the run controller's ESTOP (the topics are not ordered against
    # each other) carries the rig's own; none after it does.
    rig = [s for s in told("rig", "estop-from-listener") if s.state in {RunState.RAMPING_DOWN, RunState.FINISHED}]
    assert rig and rig[-1].state is RunState.FINISHED and rig[-1].cause is StopCause.ESTOP
    causes = [s.cause for s in rig]
    assert causes[causes.index(StopCause.ESTOP) :] == [StopCause.ESTOP] * (len(causes) - causes.index(StopCause.ESTOP))
    assert told("run", "estop-from-listener")[-1].cause is StopCause.ESTOP
    assert all(s.cause is StopCause.NONE for s in told("rig", "after-listeners") + told("run", "after-listeners"))
    # The progress: sample counts that rise to the planned ones, the e-stop's cause at its end.
    assert progress[-1].state is RunState.FINISHED and progress[-1].cause is StopCause.NONE
    assert progress[-1].commands == progress[-1].samples == progress[-1].planned == 2000
    for counts in ([p.commands for p in progress], [p.samples or 0 for p in progress]):
        assert counts == sorted(counts) and counts[0] < 1000
    estopped = [p for p in ticks if p.run_id == "estop-from-listener"]
    assert estopped[-1].state is RunState.ESTOP and estopped[-1].cause is StopCause.ESTOP
    assert estopped[-1].commands == stopped.summaries["actuator"]["commands"] < 2000
    assert estopped[-1].samples == stopped.summaries["sim_rig"]["samples"]
    # The DAQ counts each run's samples too (the lab's progress); its final count is the rig's.
    for rid, record in (("estop-from-listener", stopped), ("after-listeners", after)):
        daq = [s.samples for s in told("daq", rid, every)]
        assert daq == sorted(daq) and daq[-1] == record.summaries["daq"]["samples"], (rid, daq)
        assert daq[-1] == record.summaries["sim_rig"]["samples"], (rid, daq)
    assert len(told("daq", "after-listeners", every)) >= 5  # repeated during the 2 s run
    full = [p for p in ticks if p.run_id == "after-listeners"]
    assert full[-1].samples == full[-1].planned == 2000 and full[-1].state is RunState.FINISHED
    assert 2 <= len(full) <= after.wall_time / 0.3 + 4  # one a period, each state and the last besides


def test_a_new_listener_is_told_the_bench_as_it_is_and_may_not_play_a_run(bench: BenchSession) -> None:
    """The DAQ reports on changes only, its ARMED during the bring-up: a listener still learns
    it. A run from a listener would hold every listener for the run: refused BUSY."""
    first: list[SessionStatus] = []
    refused: list[RunRefused] = []
    called = threading.Event()

    def runs_from_a_listener(_s: SessionStatus) -> None:
        if not called.is_set():
            with contextlib.suppress(RunRefused):
                try:
                    bench.run(SHORT, run_id="from-listener")
                except RunRefused as err:
                    refused.append(err)
                    raise
            called.set()

    unsubscribe = [bench.subscribe(first.append), bench.subscribe(runs_from_a_listener)]
    assert called.wait(10.0)
    end = time.monotonic() + 10.0  # each listener has a thread of its own: the first may come later
    while len({s.source for s in first}) < 3 and time.monotonic() < end:
        time.sleep(0.02)
    for u in unsubscribe:
        u()
    told = {s.source: s.state for s in first}
    assert told.get("daq") is RunState.ARMED and {"rig", "run"} <= set(told)
    assert len(refused) == 1 and refused[0].code is Refusal.BUSY and "listener's thread" in str(refused[0])
    assert not (bench.bags / "from-listener").exists()


def test_a_drive_is_planned_as_the_actuator_would_and_what_it_breaks_is_in_fields(
    bench: BenchSession, tmp_path: Path
) -> None:
    """A drive iteration checks its corrected drive before it plays it: the same verdict as the
    run's, with the quantity, value and limit as fields (a loop scales its drive by them)."""
    import numpy as np
    from fosusp_core.actuation import UnsafeProfileError

    t = np.arange(3000) / 1000.0
    drive = tmp_path / "drive.csv"
    drive.write_text("".join(f"{x:.4f},{0.004 * np.sin(2 * np.pi * 1.5 * x):.6f}\n" for x in t))
    profile, plan = bench.plan({"road": {"type": "file", "path": str(drive)}})
    assert len(plan) == profile.z.size == 3000 and plan.duration == pytest.approx(3.0)
    assert plan.z[0] == plan.z[-1] == 0.0 and float(np.abs(plan.z).max()) <= 0.004  # the ramps applied
    big = tmp_path / "big.csv"
    big.write_text("".join(f"{x:.4f},{0.3 * np.sin(2 * np.pi * 0.5 * x):.6f}\n" for x in t))
    with pytest.raises(UnsafeProfileError) as unsafe:
        bench.plan({"road": {"type": "file", "path": str(big)}})
    e = unsafe.value
    assert e.quantity == "stroke" and e.unit == "m" and abs(e.value) > e.limit == plan.limits.stroke
    assert abs(e.peak) >= abs(e.value) and 0.0 < e.time <= e.peak_time < 3.0
    with pytest.raises(RunRefused) as refused:
        bench.run({"road": {"type": "file", "path": str(big)}}, run_id="big-drive")
    assert refused.value.code is Refusal.UNSAFE_PROFILE and f"{e.value:+.6g} m" in str(refused.value)


def test_reconfigure_refuses_before_any_node_changes_and_set_suspension_changes_every_strut(
    bench: BenchSession,
) -> None:
    refused: dict[str, ReconfigureRefused] = {}
    for label, values in {
        "name": {"actuator": {"nosuch": 1}},
        "value": {"actuator": {"limits": {"velocity": -2.0}}},
        "node": {"nosuch": {"suspension": "preset:passive"}},
        "file": {n: {"suspension": "/no/such/strut.yaml"} for n in ("sim_rig", "circuit_model")},
        "one strut": {"circuit_model": {"suspension": "preset:passive"}},
        "two struts": {"sim_rig": {"suspension": "preset:passive"}, "circuit_model": {"suspension": "preset:fo_isd"}},
    }.items():
        t0 = time.monotonic()
        with pytest.raises(ReconfigureRefused) as err:
            bench.reconfigure(values)
        assert time.monotonic() - t0 < 2.0, label  # no node was asked
        refused[label] = err.value
    assert all(e.code is Refusal.BAD_SPEC and "\n" not in str(e) for e in refused.values())
    assert "nosuch" in str(refused["name"]) and "limits.velocity = -2.0" in str(refused["value"])
    assert "set_suspension" in str(refused["one strut"]) and "set_suspension" in str(refused["two struts"])
    with pytest.raises(RunRefused) as bad_id:
        bench.run(SHORT, run_id="../x")
    assert bad_id.value.code is Refusal.BAD_RUN_ID and bad_id.value.bag is None
    assert bench.estop("nothing to stop") == 0.0

    # Taken by every check, refused by the circuit model at configure: the nodes get their
    # earlier values back, and the runs below show the graph works.
    with pytest.raises(GraphError) as midway:
        bench.reconfigure({"circuit_model": {"io": "hwtsp"}})
    assert not isinstance(midway.value, ReconfigureRefused) and "\n" not in str(midway.value)
    assert "needs a bench file" in str(midway.value) and "back on their earlier values" in str(midway.value)

    busy: list[Refusal] = []

    def reconfigure_meanwhile(p: RunProgress) -> None:
        if p.bench_time >= 0.5 and not busy:
            try:
                bench.set_suspension("preset:passive")
            except ReconfigureRefused as e:
                busy.append(e.code)

    before = bench.run(SHORT, run_id="strut-before", on_progress=reconfigure_meanwhile)
    assert busy == [Refusal.BUSY] and before.outcome is RunOutcome.FINISHED and before.cause is StopCause.NONE
    bench.set_suspension("preset:passive")
    try:
        after = bench.run(SHORT, run_id="strut-after")
    finally:
        bench.set_suspension(str(before.data.manifest.suspension["spec"]))  # as the other checks found it
    # The manifest names the strut the rig played, before and after the change.
    for record in (before, after):
        manifest = record.data.manifest
        assert manifest is not None and record.outcome is RunOutcome.FINISHED
        assert load_strut(manifest.suspension["spec"], base=ROOT).name == record.summaries["sim_rig"]["suspension"]
    assert after.data.manifest.suspension["spec"] == "preset:passive"
    assert before.summaries["sim_rig"]["suspension"] != after.summaries["sim_rig"]["suspension"]
