"""fosusp_core.atomic_files: the one writer of output files and folders.

Temporary file in the same folder, fsync, rename, the umask's mode; on any error the target is
as it was and nothing is left behind; a reader never sees a half-written file.
"""

from __future__ import annotations

import os
import stat
import threading
from collections.abc import Iterator
from pathlib import Path

import pytest
from fosusp_core.atomic_files import (
    AtomicFolder,
    atomic_open,
    atomic_write_bytes,
    atomic_write_text,
    atomic_write_with,
    current_umask,
    file_mode,
    folder_mode,
)


@pytest.fixture(params=[0o022, 0o002, 0o077])
def umask(request: pytest.FixtureRequest) -> Iterator[int]:
    old = os.umask(request.param)
    try:
        yield int(request.param)
    finally:
        os.umask(old)


def _mode(p: Path) -> int:
    return stat.S_IMODE(p.stat().st_mode)


def test_the_umask_is_read_without_changing_it(umask: int) -> None:
    assert current_umask() == umask
    assert current_umask() == umask  # still the same: reading it did not reset it
    assert file_mode() == 0o666 & ~umask and folder_mode() == 0o777 & ~umask


def test_text_bytes_and_path_writers_give_the_umask_mode(tmp_path: Path, umask: int) -> None:
    want = 0o666 & ~umask
    text = atomic_write_text(tmp_path / "a.json", '{"a": 1}\n')
    data = atomic_write_bytes(tmp_path / "b.png", b"\x89PNG\r\n")
    via = atomic_write_with(tmp_path / "c.parquet", lambda tmp: tmp.write_bytes(b"PAR1"))
    with atomic_open(tmp_path / "d.txt", "w") as f:
        f.write("d\n")
    assert text.read_text() == '{"a": 1}\n' and data.read_bytes() == b"\x89PNG\r\n" and via.read_bytes() == b"PAR1"
    assert (tmp_path / "d.txt").read_text() == "d\n"
    assert {p.name: _mode(p) for p in tmp_path.iterdir()} == dict.fromkeys(
        ["a.json", "b.png", "c.parquet", "d.txt"], want
    )


def test_an_existing_file_is_replaced_whole_and_gets_the_umask_mode(tmp_path: Path, umask: int) -> None:
    target = tmp_path / "summary.json"
    target.write_text("old\n")
    target.chmod(0o600)
    atomic_write_text(target, "new\n")
    assert target.read_text() == "new\n" and _mode(target) == 0o666 & ~umask


def test_an_error_in_the_block_leaves_the_old_file_and_no_temporary_file(tmp_path: Path) -> None:
    target = tmp_path / "out.txt"
    atomic_write_text(target, "first\n")
    with pytest.raises(RuntimeError, match="disk full"), atomic_open(target, "w") as f:
        f.write("half of the new")
        raise RuntimeError("disk full")

    def half_a_table(tmp: Path) -> None:
        tmp.write_text("partial")
        raise RuntimeError("writer failed")

    with pytest.raises(RuntimeError, match="writer failed"):
        atomic_write_with(target, half_a_table)
    with pytest.raises(TypeError, match="text must be a str, not int"):
        atomic_write_text(target, 42)  # type: ignore[arg-type]
    with pytest.raises(TypeError, match="data must be bytes, not str"):
        atomic_write_bytes(target, "text")  # type: ignore[arg-type]
    assert target.read_text() == "first\n"
    assert [p.name for p in tmp_path.iterdir()] == ["out.txt"]


def test_a_failing_rename_or_missing_folder_leaves_nothing(tmp_path: Path) -> None:
    (tmp_path / "taken").mkdir()
    with pytest.raises(IsADirectoryError):
        atomic_write_text(tmp_path / "taken", "x")  # os.replace cannot put a file over a folder
    assert [p.name for p in tmp_path.iterdir()] == ["taken"] and list((tmp_path / "taken").iterdir()) == []
    with pytest.raises(FileNotFoundError):
        atomic_write_text(tmp_path / "no" / "such" / "folder.txt", "x")
    atomic_write_text(tmp_path / "made" / "here.txt", "x", parents=True)
    assert (tmp_path / "made" / "here.txt").read_text() == "x"


def test_the_file_is_synced_before_it_is_renamed_and_the_folder_after(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    events: list[str] = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd: int) -> None:
        events.append("fsync-folder" if stat.S_ISDIR(os.fstat(fd).st_mode) else "fsync-file")
        real_fsync(fd)

    def replace(src: str | os.PathLike[str], dst: str | os.PathLike[str]) -> None:
        events.append("replace")
        real_replace(src, dst)

    monkeypatch.setattr(os, "fsync", fsync)
    monkeypatch.setattr(os, "replace", replace)
    atomic_write_text(tmp_path / "a.txt", "a")
    assert events == ["fsync-file", "replace", "fsync-folder"]


def test_a_reader_sees_the_old_file_or_the_whole_new_one(tmp_path: Path) -> None:
    target = tmp_path / "table.csv"
    bodies = [f"{i}\n" * 20_000 for i in range(1, 4)]  # 40 kB each, written in many chunks
    atomic_write_text(target, bodies[0])
    seen: set[str] = set()
    stop = threading.Event()

    def read() -> None:
        while not stop.is_set():
            seen.add(target.read_text())

    reader = threading.Thread(target=read)
    reader.start()
    try:
        for _ in range(30):
            for body in bodies:
                with atomic_open(target, "w") as f:
                    for line in body.splitlines(keepends=True)[::1000]:
                        f.write(line * 1000)
    finally:
        stop.set()
        reader.join()
    assert seen and seen <= set(bodies), {len(s) for s in seen - set(bodies)}


# ---------------------------------------------------------------------------- folders
def test_a_folder_is_built_aside_synced_and_renamed_with_the_umask_mode(tmp_path: Path, umask: int) -> None:
    target = tmp_path / "export"
    folder = AtomicFolder(target)
    with folder as tmp:
        assert tmp.parent == tmp_path and tmp.name.startswith(".export.") and not target.exists()
        (tmp / "a.csv").write_text("1\n")
        (tmp / "sub").mkdir()
        (tmp / "sub" / "b.csv").write_text("2\n")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["export"]
    assert (target / "sub" / "b.csv").read_text() == "2\n"
    assert _mode(target) == 0o777 & ~umask and _mode(target / "a.csv") == 0o666 & ~umask


def test_a_failing_folder_leaves_the_old_one_and_nothing_else(tmp_path: Path) -> None:
    target = tmp_path / "report"
    with AtomicFolder(target) as tmp:
        (tmp / "results.json").write_text("{}")
    with pytest.raises(RuntimeError, match="half way"), AtomicFolder(target, replace=True) as tmp:
        (tmp / "results.json").write_text('{"partial": true}')
        raise RuntimeError("half way")
    assert [p.name for p in tmp_path.iterdir()] == ["report"]
    assert (target / "results.json").read_text() == "{}"
    with AtomicFolder(target, replace=True) as tmp:
        (tmp / "results.json").write_text('{"run": 2}')
    assert [p.name for p in tmp_path.iterdir()] == ["report"] and [p.name for p in target.iterdir()] == ["results.json"]
    assert (target / "results.json").read_text() == '{"run": 2}'


def test_a_folder_does_not_replace_a_non_empty_one_unless_asked(tmp_path: Path) -> None:
    target = tmp_path / "out"
    target.mkdir()
    (target / "keep.txt").write_text("mine")
    with pytest.raises(FileExistsError, match="exists and is not an empty folder"), AtomicFolder(target) as tmp:
        (tmp / "new.txt").write_text("new")
    assert [p.name for p in tmp_path.iterdir()] == ["out"] and [p.name for p in target.iterdir()] == ["keep.txt"]
    (target / "keep.txt").unlink()
    with AtomicFolder(target) as tmp:  # an empty folder is taken
        (tmp / "new.txt").write_text("new")
    assert [p.name for p in target.iterdir()] == ["new.txt"]
