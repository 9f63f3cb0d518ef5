"""``fosusp identify`` on bags written offline from the bench's sampled loop (no ROS)."""

from __future__ import annotations

import json
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_bringup.cli import main
from fosusp_core.contract import PORT_TOPIC
from fosusp_core.hil import ActuatorDynamics, SensorModel
from fosusp_core.offline_loop import sampled_loop
from fosusp_core.quarter_car import fo_isd
from fosusp_core.run_spec import run_spec_from_yaml
from test_bag_cli import batch_of

ROOT = Path(__file__).resolve().parents[2]
T0 = 1_780_000_000_000_000_000


def _bag(path: Path, seconds: float, *, drop: tuple[int, ...] = (), port_drop: tuple[int, ...] | None = None) -> Path:
    """An emulated FO-ISD run of the shipped identification spec, cut to ``seconds``; the DAQ
    messages (one sample each) ``drop`` are left out. With ``port_drop`` a port record of
    10-sample blocks (zeros) is added, those blocks left out."""
    z = run_spec_from_yaml((ROOT / "config" / "runs" / "identify_noise.yaml").read_text()).profile(1000.0).z
    n = min(int(seconds * 1000), z.size)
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
    port_spec = R.TopicSpec(name=PORT_TOPIC, msgtype=R.PORT_SAMPLES, rate_hz=100.0, samples_per_message=10)
    topics = R.RIG_TOPICS if port_drop is None else (*R.RIG_TOPICS, port_spec)
    w = R.BagWriter(path, manifest, interfaces=interfaces, topics=topics)
    w.write_batches(batch_of(R.daq_batch(interfaces, sig, t0_ns=T0), np.setdiff1d(np.arange(n), drop)))
    if port_drop is not None:
        blocks = [np.zeros(10)] * (n // 10)
        fields = {"seq": np.arange(0, n, 10), "sample_period": 1e-3, "voltage": blocks, "current": blocks}
        stamps = T0 + np.arange(0, n, 10, dtype=np.int64) * 1_000_000
        port = R.fields_batch(interfaces, PORT_TOPIC, R.PORT_SAMPLES, stamp_ns=stamps, fields=fields)
        w.write_batches(batch_of(port, np.setdiff1d(np.arange(n // 10), port_drop)))
    w.close(ended_ns=T0 + n * 1_000_000)
    return path


@pytest.fixture(scope="module")
def bags(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    root = tmp_path_factory.mktemp("identify_cli")
    return _bag(root / "long", 62.0), _bag(root / "short", 6.0)


@pytest.fixture(scope="module")
def holed(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Long enough to fit, with 5 samples missing in 2 gaps."""
    return _bag(tmp_path_factory.mktemp("identify_cli_holed") / "holed", 22.0, drop=(3000, 3001, 3002, 9000, 9001))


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


def test_a_record_with_samples_missing_is_refused_and_nothing_written(
    bags: tuple[Path, Path], holed: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Fitted across its holes it would give wrong values with exit 0; with a whole record beside it too."""
    report = tmp_path / "report"
    for args in ([str(holed)], [str(bags[0]), str(holed)], [str(holed), "--model", "network"]):
        rc = main(["identify", *args, "--fix", "R1,R2,R3,Ca,Lb", "--report", str(report)])
        out, err = capsys.readouterr()
        assert rc == 2, err
        assert err == (
            f"fosusp identify: {holed}: 5 samples missing in 2 gap(s) of its record (/rig/daq/samples): "
            "a model driven by a record with holes would be wrong; record the run again\n"
        )
        assert out == "" and not report.exists()


@pytest.mark.parametrize(
    ("fix", "line"),
    [
        ("R1=-3", "--fix R1 = -3.0 is not allowed: must be > 0 ohm"),
        ("R1=0", "--fix R1 = 0.0 is not allowed: must be > 0 ohm"),
        ("R2,Ca=-0.001", "--fix Ca = -0.001 is not allowed: must be > 0 F s^(alpha-1)"),
        ("alpha=2.5", "--fix alpha = 2.5 is not allowed: must be 0.02 .. 1.98"),
        ("b=-1", "--fix b = -1.0 is not allowed: must be >= 0 kg"),
        (
            "R1,NOPE",
            "--fix = 'NOPE' is not allowed: must be one of this model's parameters "
            "(k, c, b, Ca, R3, R1, R2, Lb, alpha, beta)",
        ),
        (
            "k,c,b,R1,R2,R3,Ca,Lb,alpha,beta",
            "--fix = 'k,c,b,R1,R2,R3,Ca,Lb,alpha,beta' is not allowed: must be a set that leaves at least one of "
            "this model's parameters free (k, c, b, Ca, R3, R1, R2, Lb, alpha, beta): "
            "with every one held nothing is left to fit",
        ),
    ],
)
def test_a_held_value_outside_its_range_or_nothing_left_to_fit_is_one_line(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], fix: str, line: str
) -> None:
    """Not clipped into range (a fit of something else, exit 0), not a traceback."""
    report = tmp_path / "report"
    rc = main(["identify", str(bags[0]), "--fix", fix, "--report", str(report)])
    out, err = capsys.readouterr()
    assert (rc, out, err) == (2, "", f"fosusp identify: {line}\n")
    assert not report.exists()


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_a_held_value_that_is_not_a_finite_number_is_a_usage_error(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str], value: str
) -> None:
    """R1=nan would quietly hold R1 at its design value (what plain R1 means)."""
    report = tmp_path / "report"
    with pytest.raises(SystemExit) as info:
        main(["identify", str(bags[0]), "--fix", f"R1={value}", "--report", str(report)])
    err = capsys.readouterr().err
    assert info.value.code == 2
    want = f"fosusp identify: error: argument --fix: 'R1={value}': VALUE must be a finite number (SI units)"
    assert err.splitlines()[0] == want
    assert not report.exists()


def test_a_port_record_with_blocks_missing_is_refused_for_the_network_model(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = _bag(tmp_path / "port_holed", 6.0, port_drop=(100, 101, 102))
    report = tmp_path / "report"
    rc = main(["identify", str(bag), "--model", "network", "--report", str(report)])
    err = capsys.readouterr().err
    assert rc == 2
    assert err == (
        f"fosusp identify: {bag}: 30 samples missing in 1 gap(s) of its record ({PORT_TOPIC}): "
        "a model driven by a record with holes would be wrong; record the run again\n"
    )
    assert not report.exists()


def test_help_is_plain_text(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["identify", "--help"])
    text = capsys.readouterr().out
    assert info.value.code == 0 and "``" not in text
    for words in ("Z(jw) = F / v [N s/m]", "--fix", "Exit codes: 0 identified", "Lb [H s^(beta-1)]"):
        assert words in text, words
