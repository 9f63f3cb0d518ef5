"""A suspension in the wrong units is warned of by every command that runs it, and runs anyway."""

from __future__ import annotations

import doctest
from pathlib import Path

import fosusp_core.plausibility as plausibility_module
import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.fileio import load_suspension
from fosusp_core.plausibility import implausible
from fosusp_core.quarter_car import PRESETS, fo_isd

ROOT = Path(__file__).resolve().parents[2]
SHIPPED = sorted((ROOT / "config" / "suspensions").glob("*.yaml"))


def test_the_doctests() -> None:
    assert doctest.testmod(plausibility_module, optionflags=doctest.NORMALIZE_WHITESPACE).failed == 0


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
