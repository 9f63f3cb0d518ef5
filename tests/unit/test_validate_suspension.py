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


def test_validate_models_the_network_as_the_bag_records_it_acted(tmp_path: Path) -> None:
    """A built network (no drive hold) modelled as emulated was off by 0.1-0.4 %, 15 times the
    model's own error; the bag's record says which, and validate models that one. A bag with
    the port but no circuit model's answers compares the indices and leaves the port out."""
    import json

    from test_identify_cli import _bag

    built = _bag(tmp_path / "built", 8.0, electrical="built", port=False)
    res = run_fosusp("validate", built, "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert (out["network_on_the_rig"], out["network_recorded"]) == ("built", True)
    errors = [abs(out[k]) for k in out if k.endswith("_rms_error_pct")]
    said_emulated = _bag(tmp_path / "said_emulated", 8.0, electrical="built", port=False, recorded="emulated")
    wrong = json.loads(run_fosusp("validate", said_emulated, "--json").stdout)
    wrong_errors = [abs(wrong[k]) for k in wrong if k.endswith("_rms_error_pct")]
    print(f"\nbuilt modelled as built: {errors}; as emulated: {wrong_errors}")
    assert len(errors) == 3 and max(errors) < 1.0 and max(wrong_errors) > 2 * max(errors)
    old = _bag(tmp_path / "old", 8.0, electrical="built", recorded=None)  # its port recorded, no summary
    out = json.loads(run_fosusp("validate", old, "--json").stdout)
    assert (out["network_on_the_rig"], out["network_recorded"]) == ("built", False)
    assert "port_samples" not in out


def test_the_report_models_the_network_as_the_bag_records_it_over_the_bench_setting(tmp_path: Path) -> None:
    from fosusp_bringup.campaign_model import _as_recorded
    from fosusp_core.model_gap import BenchLoop
    from fosusp_core.records import read_run
    from test_identify_cli import _bag

    emulated_setting = BenchLoop(electrical="emulated")
    built = read_run(_bag(tmp_path / "built", 1.0, electrical="built", port=False))
    old = read_run(_bag(tmp_path / "old", 1.0, electrical="built", port=False, recorded=None))
    assert _as_recorded(emulated_setting, built).electrical == "built"
    assert _as_recorded(emulated_setting, old) is emulated_setting  # not recorded: the bench setting's
