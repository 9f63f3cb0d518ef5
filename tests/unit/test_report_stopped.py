"""The report of a campaign the operator stopped, and of a bag whose run spec gives no speed.

A stopped run is counted and labelled as ``fosusp campaign run`` counts it (completed / failed /
stopped / not run), with its status and cause rather than the "finished" its ramp to rest ended
in; ``fosusp report BAG --speed V`` reports a drive file's run recorded without a speed.
"""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest
from fosusp_bringup.campaign_report import ReportError, load_campaign_results
from fosusp_bringup.cli import main
from test_report_bag import ROAD, _bag

ROAD_SPEC = {"type": "iso8608", "class": "C", "speed": 15.0, "duration": 8.0, "seed": 4}


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def _stopped_campaign(root: Path) -> Path:
    """Run 1 of 4 completed, run 2 stopped by the operator (its bag cut short), runs 3 and 4 not run."""
    (root / "bags").mkdir(parents=True)
    _bag(root / "bags" / "passive_v15_r0", ROAD)
    _bag(root / "bags" / "passive_v15_r1", ROAD, n=3000)
    same = {"suspension": "passive", "road": "C", "speed": 15.0}
    runs = {
        "passive_v15_r0": {"status": "completed", "outcome": "finished", "cause": "none", "bag": "bags/passive_v15_r0",
                           "repetition": 0, "seed": 4, **same},
        "passive_v15_r1": {"status": "stopped", "outcome": "finished", "cause": "stop_request",
                           "reason": "stopped on request: Ctrl-C by the operator", "bag": "bags/passive_v15_r1",
                           "repetition": 1, "seed": 5, **same},
    }  # fmt: skip
    index = {"name": "c", "reference": "passive", "suspensions": {"passive": "preset:passive"}, "speeds": [15.0],
             "roads": {"C": ROAD_SPEC}, "runs": runs,
             "planned": [*runs, "passive_v15_r2", "passive_v15_r3"]}  # fmt: skip
    (root / "campaign.json").write_text(json.dumps(index))
    return root


def test_a_stopped_run_is_counted_and_labelled_as_the_campaign_counts_it(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    root = _stopped_campaign(tmp_path / "camp")
    res = load_campaign_results(root)
    assert res.tally() == "1 completed run(s), 0 failed, 1 stopped, 2 not run"
    assert main(["report", str(root), "--out", str(tmp_path / "rep")]) == 0
    assert (
        capsys.readouterr().out.splitlines()[0]
        == "fosusp report: c: 1 completed run(s), 0 failed, 1 stopped, 2 not run"
    )
    (row,) = _rows(tmp_path / "rep" / "tables" / "failed.csv")
    assert (row["run_id"], row["status"], row["outcome"], row["cause"]) == (
        "passive_v15_r1",
        "stopped",
        "stopped",
        "stop_request",
    )
    assert row["speed_m_s"] == "15.0" and row["seed"] == "5"
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "1 completed run(s), 0 failed, 1 stopped, 2 not run." in md
    assert "Runs not completed" in md and "| stopped | stopped | stop_request |" in md
    assert "finished" not in md


def test_a_failed_run_stays_failed_beside_a_stopped_one(tmp_path: Path) -> None:
    root = _stopped_campaign(tmp_path / "camp")
    index = json.loads((root / "campaign.json").read_text())
    fault = {"status": "failed", "outcome": "fault", "cause": "guard_trip", "reason": "guard", "repetition": 2}
    index["runs"]["passive_v15_r2"] = {**fault, "suspension": "passive", "road": "C", "speed": 15.0}
    (root / "campaign.json").write_text(json.dumps(index))
    res = load_campaign_results(root)
    assert res.tally() == "1 completed run(s), 1 failed, 1 stopped, 1 not run"
    fault = next(f for f in res.failed if f["run_id"] == "passive_v15_r2")
    assert (fault["status"], fault["outcome"], fault["cause"]) == ("failed", "fault", "guard_trip")


def test_a_campaign_with_only_a_stopped_run_says_so(tmp_path: Path) -> None:
    root = _stopped_campaign(tmp_path / "camp")
    index = json.loads((root / "campaign.json").read_text())
    del index["runs"]["passive_v15_r0"]
    (root / "campaign.json").write_text(json.dumps(index))
    with pytest.raises(ReportError, match=r"no completed run to report \(0 failed, 1 stopped\)"):
        load_campaign_results(root)


def test_the_runs_table_gives_each_run_its_seed_and_times_to_the_microsecond(tmp_path: Path) -> None:
    root = _stopped_campaign(tmp_path / "camp")
    assert main(["report", str(root), "--out", str(tmp_path / "rep")]) == 0
    (run,) = _rows(tmp_path / "rep" / "tables" / "runs.csv")
    assert run["seed"] == "4"
    for key in ("window_start_s", "window_end_s"):
        assert float(run[key]) == round(float(run[key]), 6) and len(run[key].split(".")[1]) <= 6, run[key]
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "seed 4 + repetition" in md and "seed 4)" not in md
    assert "| rep. | seed |" in md


def test_a_single_bag_names_its_seed_as_played(tmp_path: Path) -> None:
    _bag(tmp_path / "one", ROAD)
    assert main(["report", str(tmp_path / "one")]) == 0
    md = (tmp_path / "one-report" / "report.md").read_text()
    assert "seed 4)" in md and "+ repetition" not in md


DRIVE_NO_SPEED = "road: {type: file, path: drive.csv}\n"


def test_a_bag_without_a_speed_points_to_report_speed(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _bag(tmp_path / "ns1", DRIVE_NO_SPEED, speed=None)
    assert main(["report", str(tmp_path / "ns1")]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    assert f"fosusp report {tmp_path / 'ns1'} --speed V [m/s]" in err and "road.speed" in err


def test_report_speed_gives_the_speed_a_bag_lacks(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    _bag(tmp_path / "ns1", DRIVE_NO_SPEED, speed=None)
    assert main(["report", str(tmp_path / "ns1"), "--speed", "20"]) == 0, capsys.readouterr().err
    (run,) = _rows(tmp_path / "ns1-report" / "tables" / "runs.csv")
    assert float(run["speed_m_s"]) == 20.0


@pytest.mark.parametrize(
    ("speed", "needle"),
    [("20", "--speed 20 m/s differs from the 15 m/s its run spec gives"), ("0", "must be a finite speed > 0")],
)
def test_report_speed_is_refused_where_it_does_not_apply(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], speed: str, needle: str
) -> None:
    _bag(tmp_path / "b", ROAD if speed == "20" else DRIVE_NO_SPEED, speed=15.0 if speed == "20" else None)
    assert main(["report", str(tmp_path / "b"), "--speed", speed]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    assert needle in err


def test_report_speed_is_refused_for_a_campaign_folder(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    root = _stopped_campaign(tmp_path / "camp")
    assert main(["report", str(root), "--speed", "15"]) == 2
    (err,) = capsys.readouterr().err.strip().splitlines()
    assert "--speed is for a single bag" in err


def test_report_speed_on_a_missing_folder_says_it_is_missing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert main(["report", str(tmp_path / "nope"), "--speed", "15"]) == 2
    assert "no such campaign folder" in capsys.readouterr().err


def test_runs_csv_has_the_clamps_forecast_before_the_run_beside_those_counted(tmp_path: Path) -> None:
    """campaign.json's ``predicted_drive_current`` (the campaign check's forecast) in ``predicted_current_clamps``."""
    root = _stopped_campaign(tmp_path / "camp")
    index = json.loads((root / "campaign.json").read_text())
    index["predicted_drive_current"] = {
        "passive_v15_r0": {"limit_A": 10.0, "clamps": 42, "samples": 8000, "peak_A": 12.0}
    }
    (root / "campaign.json").write_text(json.dumps(index))
    assert main(["report", str(root), "--out", str(tmp_path / "rep")]) == 0
    (row,) = _rows(tmp_path / "rep" / "tables" / "runs.csv")
    assert (row["run_id"], row["current_clamps"], row["predicted_current_clamps"]) == ("passive_v15_r0", "0", "42")
    del index["predicted_drive_current"]  # an index from before the forecast: nothing said
    (root / "campaign.json").write_text(json.dumps(index))
    assert main(["report", str(root), "--out", str(tmp_path / "rep2")]) == 0
    (row,) = _rows(tmp_path / "rep2" / "tables" / "runs.csv")
    assert row["predicted_current_clamps"] == ""
