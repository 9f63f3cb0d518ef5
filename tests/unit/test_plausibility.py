"""A suspension in the wrong units is warned of by every command that runs it, and runs anyway;
so is a study whose points are."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.car_check import warn_study_implausible
from fosusp_bringup.fileio import load_suspension
from fosusp_bringup.network_check import study_rows
from fosusp_core.plausibility import implausible, implausible_points
from fosusp_core.quarter_car import PRESETS, fo_isd
from fosusp_core.study_parse import study_from_dict

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "config" / "suspensions").glob("*.yaml"))


@pytest.mark.parametrize("path", SHIPPED, ids=[p.stem for p in SHIPPED])
def test_the_shipped_suspensions_and_presets_are_road_vehicles(path: Path) -> None:
    assert implausible(load_suspension(path)) == ()
    assert all(implausible(make()) == () for make in PRESETS.values())


@pytest.mark.parametrize(
    ("changes", "found"),
    [
        ({"ms": 0.675}, ["masses", "body mode"]),  # t typed as kg
        ({"k": 53.1, "kt": 290.0, "c": 1.0}, ["body mode", "wheel hop"]),  # N/mm typed as N/m
        ({"mu": 675.0}, ["masses", "wheel hop"]),  # the masses swapped
        ({"kt": 2.9e7}, ["wheel hop"]),
    ],
)
def test_unit_mistakes_are_found_by_the_mode_they_move(changes: dict[str, float], found: list[str]) -> None:
    assert [i.what for i in implausible(fo_isd().with_(**changes))] == found


def test_simulate_warns_of_a_file_in_tonnes_and_still_computes(tmp_path: Path) -> None:
    text = (ROOT / "config" / "suspensions" / "fo_isd.yaml").read_text(encoding="utf-8")
    tonnes = tmp_path / "tonnes.yaml"
    tonnes.write_text(text.replace("ms: 675.0", "ms: 0.675"), encoding="utf-8")
    assert "ms: 0.675" in tonnes.read_text(encoding="utf-8")
    res = run_fosusp("simulate", str(tonnes), "--json")
    assert res.returncode == 0, res.stderr
    lines = [line for line in res.stderr.splitlines() if "warning" in line]
    assert lines[0].startswith(f"fosusp simulate: warning: {tonnes}: sprung mass ms = 0.675 kg is 0.0108 x")
    assert "body mode 41 Hz" in lines[1] and "check the units" in lines[1]
    assert res.stdout.startswith("{")  # the results, all the same
    shipped = run_fosusp("simulate", str(ROOT / "config" / "suspensions" / "fo_isd.yaml"), "--json")
    assert shipped.returncode == 0 and "check the units" not in shipped.stderr


# ---------------------------------------------------------------------------- a study's points
def test_points_are_checked_at_once_and_the_first_bad_one_is_the_example() -> None:
    car = fo_isd()
    k = np.array([[53.1], [5.31e4], [60.0]])  # N/mm typed as N/m, and a car
    r = implausible_points(car, ["k"], k)
    assert (r.points, r.implausible, dict(r.example)) == (3, 2, {"k": 53.1})
    assert [i.what for i in r.found] == [i.what for i in implausible(car.with_(k=53.1))] == ["body mode"]
    assert r.describe().startswith("2 of 3 points are unlike a road vehicle, e.g. at k = 53.1: body mode 0.045 Hz")
    # What the check does not depend on leaves the points as the base is.
    assert implausible_points(car, ["c", "network.R1"], np.array([[1.0, 2.0], [1e6, 1e6]])).implausible == 0
    masses = implausible_points(car, ["ms", "mu"], np.array([[675.0, 62.5], [62.5, 675.0]]))
    assert masses.implausible == 1 and dict(masses.example) == {"ms": 62.5, "mu": 675.0}


SWEEP = "name: s\nbase: fo_isd\nparameters:\n  {p}\nobjectives: [rms_exact]\n"


@pytest.mark.parametrize(
    ("param", "words"),
    [
        ("ms: {lo: 0.5, hi: 0.8, num: 3}", ["3 of 3 points are unlike a road vehicle, e.g. at ms = 0.5:", "kg, not t"]),
        ("k: {values: [40, 60, 53100]}", ["2 of 3 points", "e.g. at k = 40: body mode 0.039 Hz"]),
    ],
    ids=["tonnes", "kN/m"],
)
def test_a_sweep_in_the_wrong_units_is_warned_of_once_and_computed(
    tmp_path: Path, param: str, words: list[str]
) -> None:
    study = tmp_path / "s.yaml"
    study.write_text(SWEEP.format(p=param))
    res = run_fosusp("sweep", study, "--executor", "inprocess", "--format", "csv", "--no-progress")
    assert res.returncode == 0, res.stderr
    (line,) = res.stderr.splitlines()
    assert line.startswith("fosusp sweep: warning: study s (base FO-ISD): ")
    assert all(w in line for w in words), line
    assert len((tmp_path / "s.results.csv").read_text().splitlines()) == 1 + 3
    study.write_text(SWEEP.format(p="k: {lo: 40000, hi: 60000, num: 3}"))
    ok = run_fosusp("sweep", study, "--executor", "inprocess", "--format", "csv", "--no-progress")
    assert ok.returncode == 0 and ok.stderr == ""


def test_an_optimisers_box_is_checked_at_its_ends(capsys: pytest.CaptureFixture[str]) -> None:
    study = study_from_dict({"base": "fo_isd", "parameters": {"k": {"lo": 30.0, "hi": 80.0}}}, purpose="optimize")
    r = warn_study_implausible("optimize", study, study_rows(study, points=False), "parameter-range ends")
    assert (r.points, r.implausible) == (2, 2)
    assert "2 of 2 parameter-range ends are unlike a road vehicle, e.g. at k = 30" in capsys.readouterr().err
