"""``fosusp validate --suspension``: a strut other than the one the bag was recorded with is
compared as asked, after a warning, as ``fosusp identify`` says it (same design, not same name)."""

from __future__ import annotations

from pathlib import Path

from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.bag_suspension import recorded_as
from fosusp_core.quarter_car import fo_isd, integer_isd
from test_validate_cli import record

ROOT = Path(__file__).resolve().parents[2]
WARNING = "was recorded with suspension preset:integer_isd: compared with the model of --suspension"


def test_validate_warns_when_the_suspension_is_not_the_recorded_one(tmp_path: Path) -> None:
    bag = record(tmp_path / "integer", 3.0)  # recorded with preset:integer_isd
    other = run_fosusp("validate", bag, "--suspension", "preset:fo_isd", "--json")
    assert other.returncode == 0, other.stderr
    (line,) = [ln for ln in other.stderr.splitlines() if WARNING in ln]
    assert line == f"fosusp validate: warning: {bag} {WARNING} preset:fo_isd as asked"
    same = run_fosusp("validate", bag, "--suspension", "preset:integer_isd", "--json")
    assert same.returncode == 0 and "was recorded with" not in same.stderr, same.stderr


def test_recorded_as_compares_designs_and_an_entry_naming_none_is_no_design() -> None:
    assert recorded_as(integer_isd(), {"spec": "preset:integer_isd"}, where="bag")
    # The same design, however it is named, is the recorded strut.
    assert recorded_as(integer_isd(), {"spec": str(ROOT / "config" / "suspensions" / "integer_isd.yaml")}, where="bag")
    assert not recorded_as(fo_isd(), {"spec": "preset:integer_isd"}, where="bag")
    assert not recorded_as(fo_isd(), {}, where="bag")
    assert not recorded_as(fo_isd(), {"spec": "preset:nope"}, where="bag")  # builds nothing
