"""The shared-memory ledger's verdict after a shutdown: left over, shared, or gone (real /dev/shm files)."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys
import time
import uuid
from collections.abc import Iterator
from pathlib import Path

import pytest
from fosusp_bringup import shm
from fosusp_bringup.shm import ShmLedger


@pytest.fixture
def segment() -> Iterator[Path]:
    path = Path("/dev/shm") / f"fastdds_test_{uuid.uuid4().hex}"
    path.write_bytes(b"\0" * 64)
    yield path
    path.unlink(missing_ok=True)


@contextlib.contextmanager
def _another_process(cmd: list[str], *, pass_fds: tuple[int, ...] = ()) -> Iterator[None]:
    proc = subprocess.Popen(cmd, pass_fds=pass_fds)
    try:
        yield
    finally:
        proc.kill()
        proc.wait()


def _account(segment: Path) -> ShmLedger:
    ledger = ShmLedger(shm_files={str(segment)})
    ledger.account(time.time(), reclaim=True)
    return ledger


def test_a_file_nobody_uses_is_left_over_and_reclaimed(segment: Path) -> None:
    ledger = _account(segment)
    assert ledger.leftover_shm == [str(segment)] and ledger.reclaimed_shm == [str(segment)]
    assert not segment.exists()


def test_a_file_another_process_holds_is_shared_and_kept(segment: Path) -> None:
    fd = os.open(segment, os.O_RDONLY)
    try:
        with _another_process(["sleep", "30"], pass_fds=(fd,)):  # another graph's participant holds it
            ledger = _account(segment)
    finally:
        os.close(fd)
    assert ledger.shared_shm == [str(segment)] and ledger.leftover_shm == []
    assert segment.exists()


def test_a_port_file_another_graph_removes_during_the_scan_is_not_this_graphs(
    segment: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    # Port files are numbered per machine: another graph's participant may close one (Fast DDS
    # removes it) while /proc is read. Without the second look it was reported as left over.
    real = shm.held_by_others

    def scan_while_it_goes(files: set[str]) -> set[str]:
        segment.unlink(missing_ok=True)
        return real(files)

    monkeypatch.setattr(shm, "held_by_others", scan_while_it_goes)
    ledger = _account(segment)
    assert ledger.leftover_shm == [] and ledger.shared_shm == []


def test_a_port_file_another_graph_opens_after_the_scan_began_is_shared(segment: Path) -> None:
    # Under load another graph's participant can take a while between creating a port file and
    # opening it: the ledger looks again for a while, so that file is not removed under it.
    opens = f"import os, time; time.sleep(0.2); fd = os.open({str(segment)!r}, os.O_RDONLY); time.sleep(30)"
    with _another_process([sys.executable, "-c", opens]):
        ledger = _account(segment)
    assert ledger.shared_shm == [str(segment)] and ledger.leftover_shm == []
    assert segment.exists()
