"""``fosusp identify`` on bags written offline from the bench's sampled loop (no ROS)."""

from __future__ import annotations

import json
from pathlib import Path

import fosusp_core.records as R
import pytest
from fosusp_bringup.cli import main
from fosusp_core.hil import ActuatorDynamics, SensorModel
from fosusp_core.offline_loop import sampled_loop
from fosusp_core.quarter_car import fo_isd
from fosusp_core.run_spec import run_spec_from_yaml

ROOT = Path(__file__).resolve().parents[2]
T0 = 1_780_000_000_000_000_000


def _bag(path: Path, seconds: float) -> Path:
    """An emulated FO-ISD run of the shipped identification spec, cut to ``seconds``."""
    z = run_spec_from_yaml((ROOT / "config" / "runs" / "identify_noise.yaml").read_text()).profile(1000.0).z
    n = int(seconds * 1000)
    lr = sampled_loop(
        fo_isd(),
        z[:n],
        1000.0,
        actuator=ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=1e-3),
        sensors=SensorModel(accel_noise=5e-3, laser_resolution=1e-6, load_noise=2.0, seed=1),
    )
    names = {"body_acc": "body_acc", "working_space": "working_space", "relative_velocity": "rel_velocity"}
    sig = {k: lr[v] for k, v in names.items()} | {"tyre_load": lr["tyre_load"], "actuator_disp": lr["actuator_disp"]}
    interfaces = R.load_interfaces()
    manifest = R.RunManifest(run_id=path.name, started_ns=T0, suspension={"spec": "preset:fo_isd"})
    w = R.BagWriter(path, manifest, interfaces=interfaces)
    w.write_batches(R.daq_batch(interfaces, sig, t0_ns=T0))
    w.close(ended_ns=T0 + n * 1_000_000)
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("identify_cli")
    return _bag(root / "long", 62.0), _bag(root / "short", 6.0)


def test_identify_prints_json_and_writes_the_report(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "report"
    rc = main(["identify", str(bags[0]), "--fix", "R1,R2,R3,Ca,Lb", "--json", "--report", str(report)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    values = {p["name"]: p for p in res["parameters"]}
    assert res["network_on_the_rig"] == "emulated"  # no port channel: the loop's factor is applied
    assert abs(values["k"]["value"] / 53100.0 - 1) < 0.01 and abs(values["c"]["value"] / 1000.0 - 1) < 0.02
    assert abs(values["alpha"]["value"] - 0.82) < 0.03 and values["R1"]["fixed"]
    assert err == ""  # the progress line is for a terminal only
    assert json.loads((report / "results.json").read_text())["free"] == ["k", "c", "b", "alpha", "beta"]
    assert res["undetermined"] == []
    assert (report / "bode.png").stat().st_size > 10_000


def test_the_table_names_units_and_intervals(bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["identify", str(bags[0]), "--fix", "R1,R2,R3,Ca,Lb"]) == 0
    out = capsys.readouterr().out
    assert "95 % interval" in out and "N s/m" in out and "alpha" in out and "correlations" in out


def test_parameters_the_records_cannot_determine_are_named_with_what_to_do(
    bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """The FO-ISD fitted in the integer form: ten coefficients, several with poles and zeros far
    outside 0.5-20 Hz, trade off freely; the table says which and how to hold them."""
    assert main(["identify", str(bags[0]), "--form", "integer", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    undetermined = res["undetermined"]
    assert undetermined and set(undetermined) <= set(res["free"])
    wide = {
        p["name"] for p in res["parameters"] if p["at_bound"] or (p["ci95"][1] - p["ci95"][0]) / 2 >= abs(p["value"])
    }
    assert set(undetermined) == wide - {p["name"] for p in res["parameters"] if p["fixed"]}
    assert main(["identify", str(bags[0]), "--form", "integer"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith(
        "not determined by these records (95 % interval wider than the value, or the fit ended on a bound): "
    )
    assert f"--fix {','.join(undetermined)}" in last  # nothing was held before
    assert main(["identify", str(bags[0]), "--form", "integer", "--fix", f"R1=4.7,{undetermined[0]}"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    advised = last.split("--fix ")[1].split(")")[0].split(",")
    assert {"R1=4.7", undetermined[0]} <= set(advised)  # what is held stays held, at its value


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["SHORT"], "record length"),
        (["LONG", "--model", "network"], "/rig/daq/port"),
        (["LONG", "--fix", "Rx"], "Rx"),
        (["LONG", "--form", "coefficients", "--fix", "k"], "c or one of A, B, C, D"),
        (["LONG", "--ms", "-3"], "--ms"),
        (["MISSING"], "MISSING"),
    ],
)
def test_bad_input_is_one_line_exit_2_and_nothing_written(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], args: list[str], needle: str
) -> None:
    paths = {"LONG": str(bags[0]), "SHORT": str(bags[1]), "MISSING": str(tmp_path / "MISSING")}
    report = tmp_path / "report"
    rc = main(["identify", *[paths.get(a, a) for a in args], "--report", str(report)])
    err = capsys.readouterr().err
    assert rc == 2
    assert len(err.strip().splitlines()) == 1, err
    assert needle in err
    assert not report.exists()
