"""Node logs, one folder per bring-up: kept across bring-ups, ``latest`` the newest, pruned to the newest N."""

from __future__ import annotations

import calendar
import os
import time
from pathlib import Path

import pytest
from fosusp_bringup.graph import Graph
from fosusp_bringup.graph_config import load_config
from fosusp_bringup.node_logs import KEEP, LATEST, bring_up_folders, bring_up_name, latest, make_log_dir, prune

ROOT = Path(__file__).resolve().parents[2]
DEAD = 2**31 - 1
"""A pid no process has (above any kernel's pid_max): a launcher that has exited."""


def _old(root: Path, count: int, *, pid: int = DEAD, start: float = 1.0e9) -> list[Path]:
    """``count`` bring-up folders of past launchers, a minute apart, each with a node log."""
    out = []
    for k in range(count):
        folder = root / bring_up_name(start + 60.0 * k, pid)
        folder.mkdir(parents=True)
        (folder / "sim_rig.log").write_text(f"bring-up {k}\n", encoding="utf-8")
        out.append(folder)
    return out


def test_two_bring_ups_keep_both_sets_of_logs_and_latest_names_the_second(tmp_path: Path) -> None:
    root = tmp_path / ".logs"
    name = bring_up_name(time.time(), os.getpid())
    first = make_log_dir(root, name)
    (first / "circuit_model.log").write_text("why the first one failed\n", encoding="utf-8")
    second = make_log_dir(root, name)  # the same process, the same second: a folder of its own
    (second / "circuit_model.log").write_text("the second\n", encoding="utf-8")
    assert first.name == name and second.name == f"{name}-2"
    assert (first / "circuit_model.log").read_text(encoding="utf-8") == "why the first one failed\n"
    assert bring_up_folders(root) == [first, second]
    assert latest(root) == second
    assert (root / LATEST).is_symlink() and os.readlink(root / LATEST) == second.name  # relative: the folder may move
    assert sorted(p.name for p in root.iterdir()) == sorted([first.name, second.name, LATEST])


def test_the_folders_are_kept_to_the_newest_n_including_the_new_one(tmp_path: Path) -> None:
    root = tmp_path / ".logs"
    old = _old(root, KEEP + 5)
    (root / "sim_rig.log").write_text("a log of the flat layout\n", encoding="utf-8")  # not a bring-up's: kept
    new = make_log_dir(root, bring_up_name(time.time(), os.getpid()))
    assert bring_up_folders(root) == [*old[6:], new]
    assert len(bring_up_folders(root)) == KEEP
    assert not any(f.exists() for f in old[:6])
    assert (root / "sim_rig.log").exists() and latest(root) == new


def test_a_folder_whose_launcher_still_runs_is_not_pruned(tmp_path: Path) -> None:
    root = tmp_path / ".logs"
    running = _old(root, 1, pid=os.getpid(), start=1.0e9 - 3600.0)[0]  # the oldest, but its launcher is alive
    old = _old(root, 4)
    assert prune(root, keep=2) == old[:2]
    assert bring_up_folders(root) == [running, *old[2:]]


def test_latest_is_a_text_file_where_there_are_no_symlinks(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def refused(self: Path, target: object, target_is_directory: bool = False) -> None:
        raise OSError(1, "Operation not permitted")

    root = tmp_path / ".logs"
    first = make_log_dir(root, bring_up_name(1.0e9, os.getpid()))
    monkeypatch.setattr(Path, "symlink_to", refused)  # the file system's refusal, not our code
    second = make_log_dir(root, bring_up_name(1.0e9 + 1.0, os.getpid()))
    assert not (root / LATEST).is_symlink()
    assert (root / LATEST).read_text(encoding="utf-8") == f"{second.name}\n"
    assert latest(root) == second and first.is_dir()


def test_a_name_that_is_not_a_bring_ups_is_refused(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match="must be <YYYYmmddTHHMMSSZ>-<pid>"):
        make_log_dir(tmp_path, "../elsewhere")
    assert list(tmp_path.iterdir()) == []


def test_a_graph_names_its_log_folder_under_the_run_folder_and_makes_nothing_before_it_starts(tmp_path: Path) -> None:
    g = Graph(load_config(ROOT / "config" / "bench_sim.yaml"), run_dir=tmp_path / "runs")
    assert g.log_root == tmp_path / "runs" / ".logs"
    assert g.log_dir.parent == g.log_root
    stamp, pid = g.log_dir.name.rsplit("-", 1)
    assert int(pid) == os.getpid()
    assert abs(calendar.timegm(time.strptime(stamp, "%Y%m%dT%H%M%SZ")) - time.time()) < 60.0  # UTC
    assert not (tmp_path / "runs").exists()
    given = Graph(load_config(ROOT / "config" / "bench_sim.yaml"), run_dir=tmp_path / "runs", log_dir=tmp_path / "mine")
    assert given.log_dir == tmp_path / "mine" and given.log_root is None
