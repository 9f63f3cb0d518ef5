"""``fosusp identify`` on bags written offline from the bench's sampled loop (no ROS)."""

from __future__ import annotations

import dataclasses
import json
import shutil
import zlib
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
import yaml
from fosusp_bringup.bag_suspension import car_from_manifest, suspension_record
from fosusp_bringup.cli import main
from fosusp_core.contract import PORT_TOPIC
from fosusp_core.hil import ActuatorDynamics, SensorModel
from fosusp_core.offline_loop import sampled_loop
from fosusp_core.run_spec import run_spec_from_yaml
from test_bag_cli import SUMMARY_SPEC, batch_of, summary_batch

ROOT = Path(__file__).resolve().parents[2]
_T0 = 1_780_000_000_000_000_000
# The simulated bench's sensors as config/bench_sim.yaml ships them (the port's noise included).
SENSORS = SensorModel(**yaml.safe_load((ROOT / "config" / "bench_sim.yaml").read_text())["nodes"]["sim_rig"]["sensors"])


def _bag(
    path: Path,
    seconds: float,
    *,
    drop: tuple[int, ...] = (),
    port_drop: tuple[int, ...] | None = None,
    suspension: dict[str, str] | None = None,
    t0_ns: int | None = None,
    spec_yaml: str = "",
    electrical: str = "emulated",
    recorded: str | None = "",
    port: bool | None = None,
    port_noise: bool = True,
) -> Path:
    """A FO-ISD run of the shipped identification spec on the sampled loop (the network
    ``electrical``), cut to ``seconds``; the DAQ messages (one sample each) ``drop`` are left out.
    ``port``: its port record (voltage, current) in 10-sample blocks, those of ``port_drop`` left
    out (default: with a ``port_drop``, or a built network). ``suspension`` is the manifest's entry
    (default the FO-ISD preset); the strut run is the one it names. The run starts at ``t0_ns``
    (default: a second of its own per bag name, as two runs never share a start). ``recorded``:
    what the simulated rig's run summary says of the network (default ``electrical``; ``None``:
    no summary, as in a bag recorded before they said it). A built network's port is the rig's
    terminals as sim_rig records them, with the shipped port noise (``port_noise``) or without;
    an emulated one's, the circuit model's voltage and current."""
    suspension = suspension or {"spec": "preset:fo_isd"}
    t0 = t0_ns if t0_ns is not None else _T0 + zlib.crc32(path.name.encode()) % 100_000 * 1_000_000_000
    z = run_spec_from_yaml((ROOT / "config" / "runs" / "identify_noise.yaml").read_text()).profile(1000.0).z
    n = min(int(seconds * 1000), z.size)
    lr = sampled_loop(
        car_from_manifest(suspension, where=path.name),
        z[:n],
        1000.0,
        actuator=ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=1e-3),
        sensors=SENSORS if port_noise else dataclasses.replace(SENSORS, port_voltage_noise=0.0, port_current_noise=0.0),
        electrical=electrical,  # type: ignore[arg-type]
    )
    names = {"body_acc": "body_acc", "working_space": "working_space", "relative_velocity": "rel_velocity"}
    sig = {k: lr[v] for k, v in names.items()} | {"tyre_load": lr["tyre_load"], "actuator_disp": lr["actuator_disp"]}
    interfaces = R.load_interfaces()
    manifest = R.RunManifest(run_id=path.name, started_ns=t0, suspension=suspension, spec_yaml=spec_yaml)
    port_spec = R.TopicSpec(name=PORT_TOPIC, msgtype=R.PORT_SAMPLES, rate_hz=100.0, samples_per_message=10)
    port = port if port is not None else port_drop is not None or electrical == "built"
    recorded = electrical if recorded == "" else recorded
    topics = (*R.RIG_TOPICS, SUMMARY_SPEC, *([port_spec] if port else []))
    w = R.BagWriter(path, manifest, interfaces=interfaces, topics=topics)
    w.write_batches(batch_of(R.daq_batch(interfaces, sig, t0_ns=t0), np.setdiff1d(np.arange(n), drop)))
    if port:
        m = n // 10 * 10
        measured = (lr.voltage, lr.current) if lr.port_voltage is None else (lr.port_voltage, lr.port_current)
        volts, amps = (list(x[:m].reshape(-1, 10)) for x in measured)
        fields = {"seq": np.arange(0, m, 10), "sample_period": 1e-3, "voltage": volts, "current": amps}
        stamps = t0 + np.arange(0, m, 10, dtype=np.int64) * 1_000_000
        blocks = R.fields_batch(interfaces, PORT_TOPIC, R.PORT_SAMPLES, stamp_ns=stamps, fields=fields)
        w.write_batches(batch_of(blocks, np.setdiff1d(np.arange(m // 10), port_drop or ())))
    if recorded is not None:
        doc = {"node": "sim_rig", "run_id": path.name, "electrical": recorded}
        w.write_batches(summary_batch(interfaces, path.name, doc, t0 + n * 1_000_000))
    w.close(ended_ns=t0 + n * 1_000_000)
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
    assert values["R1"]["intervals_agree"] is None and values["k"]["intervals_agree"] is True
    assert err == ""  # the progress line is for a terminal only
    assert json.loads((report / "results.json").read_text())["free"] == ["k", "c", "b", "alpha", "beta"]
    assert res["undetermined"] == []
    assert res["model_fits"] is True and res["fit_warnings"] == [] and res["intervals_disagree"] == []
    assert res["design_fits_as_well"] == []
    assert res["bootstrap_checked"] is True and res["segments"] >= 5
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
        p["name"]
        for p in res["parameters"]
        if p["at_bound"] or p["ci95"][1] - p["ci95"][0] >= abs(p["value"]) or p["intervals_agree"] is False
    }
    as_well = set(res["design_fits_as_well"])
    params = {p["name"]: p for p in res["parameters"]}
    assert all(not params[n]["ci95"][0] <= params[n]["design"] <= params[n]["ci95"][1] for n in as_well)
    assert set(undetermined) == (wide | as_well) - {p["name"] for p in res["parameters"] if p["fixed"]}
    assert main(["identify", str(bags[0]), "--form", "integer"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith(
        "not determined by these records (95 % interval wider than the value, the fit ended on a bound, "
        "the intervals disagree, or a fit at its design value fits as well): "
    )
    assert f"--fix {','.join(undetermined)}" in last  # nothing was held before
    assert main(["identify", str(bags[0]), "--form", "integer", "--fix", f"R1=4.7,{undetermined[0]}"]) == 0
    last = capsys.readouterr().out.strip().splitlines()[-1]
    advised = last.split("--fix ")[1].split(")")[0].split(",")
    assert {"R1=4.7", undetermined[0]} <= set(advised)  # what is held stays held, at its value


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["SHORT"], "record length"),  # 4 s after the ramps: 9 estimates for 10 parameters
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


def test_a_record_too_short_for_the_band_says_how_long_it_is_what_the_ramps_left_and_what_is_needed(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A 4 s record: the 2 s an estimate would see are what the default discard of 1 s each end left."""
    bump = _bag(tmp_path / "bump", 4.0)
    report = tmp_path / "report"
    for args in ([str(bump)], [str(bags[0]), str(bump)]):  # among others: the one it is, by name
        rc = main(["identify", *args, "--fix", "R1,R2,R3,Ca,Lb", "--report", str(report)])
        out, err = capsys.readouterr()
        assert (rc, out) == (2, "")
        assert err == (
            f"fosusp identify: {bump}: record 4 s, 2 s after its ramps are left out (1 s in, 1 s out): "
            "at least 3.4 s needed for 8 estimates in 0.5..20 Hz: record longer, or leave out less (--discard)\n"
        )
        assert not report.exists()
    rc = main(["identify", str(bump), "--discard", "0.2", "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    assert rc == 0, capsys.readouterr().err  # 3.6 s: enough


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


def test_a_port_fit_that_misses_noise_free_estimates_says_so_in_terms_of_the_port(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The network built from Oustaloup cells, its port recorded without noise (a simulated bench
    without port noise): the estimates are finer than ideal fractional elements can follow. The
    advice is the port's (no masses, no inertance in Y = I/V) and the table's residual is of |Y|."""
    bag = _bag(tmp_path / "built", 22.0, electrical="built", port_noise=False)
    rc = main(["identify", str(bag), "--model", "network"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    (residual,) = [line for line in out.splitlines() if line.startswith("residual ")]
    assert " % RMS of |Y|, reduced chi-square " in residual
    (line,) = [w for w in _warnings(err) if "does not describe the records" in w]
    assert "RMS of |Y|" in line and "--ms" not in line and "inertance" not in line
    assert "the port's estimates have a noise of a median " in line and "a compromise, not the network's" in line


def test_the_network_from_a_port_with_the_shipped_noise_fits_without_a_warning(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The port as the simulated bench now records it (config/bench_sim.yaml's port noise): the
    model of ideal elements describes it to its noise, R3 held (the port does not determine it
    in the band, tests/unit/test_identify_port.py)."""
    bag = _bag(tmp_path / "built_noisy", 62.0, electrical="built")
    rc = main(["identify", str(bag), "--model", "network", "--fix", "R3", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert res["model"] == "network" and res["model_fits"] is True and 0.5 < res["chi2_reduced"] < 3.0
    assert res["fit_warnings"] == [] and _warnings(err) == []
    values = {p["name"]: p for p in res["parameters"]}
    for name in ("R1", "Ca", "Lb"):
        assert abs(values[name]["value"] / values[name]["design"] - 1) < 0.01, values[name]
        lo, hi = values[name]["ci95"]
        assert lo < values[name]["value"] < hi and (hi - lo) < 0.01 * values[name]["value"]
    assert abs(values["alpha"]["value"] - 0.82) < 0.012 and abs(values["beta"]["value"] - 0.88) < 0.005


def test_help_is_plain_text(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["identify", "--help"])
    text = capsys.readouterr().out
    assert info.value.code == 0 and "``" not in text
    for words in ("Z(jw) = F / v [N s/m]", "--fix", "Exit codes: 0 identified", "Lb [H s^(beta-1)]"):
        assert words in text, words
    # A suspension YAML's network calls Lb's order b; here b is the inertance.
    flat = " ".join(text.split())
    assert "b is the inertance [kg], the orders are alpha, beta" in flat
    assert "b [kg] (the inertance: not the order a suspension YAML's network calls b" in flat


@pytest.fixture(scope="module")
def passive(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A passive strut's run (its manifest keeps the suspension file, ``inerter: null``), 22 s:
    two bootstrap segments."""
    record = suspension_record(str(ROOT / "config" / "suspensions" / "passive.yaml"))
    return _bag(tmp_path_factory.mktemp("identify_cli_passive") / "passive_1", 22.0, suspension=record)


def _warnings(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.startswith("fosusp identify: warning: ")]


def test_a_model_that_misses_the_records_is_said_in_the_text_the_json_and_the_report(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """b = 0.88 (Lb's order in the suspension YAML) held as the inertance of a 10 kg strut: the
    fit misses the records by four orders of magnitude of chi-square and still exits 0 (a result
    was produced), but says it, and says what b is."""
    report = tmp_path / "report"
    rc = main(["identify", str(bags[0]), "--fix", "b=0.88", "--json", "--report", str(report)])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert res["chi2_reduced"] > 10 and res["model_fits"] is False
    assert "model_does_not_fit" in [w["code"] for w in res["fit_warnings"]]
    assert json.loads((report / "results.json").read_text())["model_fits"] is False
    lines = _warnings(err)
    assert len(lines) == 2, err
    assert lines[0].startswith("fosusp identify: warning: --fix b=0.88 holds the inertance b at 0.88 kg (design 10 kg)")
    assert "the network's orders are alpha and beta" in lines[0]
    assert f"reduced chi-square {res['chi2_reduced']:.3g} (> 10)" in lines[1]
    for words in ("does not describe the records", "the intervals assume it does", "--ms", "--band", "--fix"):
        assert words in lines[1], words


def test_a_band_beyond_the_run_s_excitation_is_warned_of_though_chi_square_sees_nothing(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The run plays its road low-passed at 25 Hz (its spec, kept in the manifest); fitted up to
    150 Hz the estimates above are noise with honest std: chi-square near 1, the residual not."""
    spec = (ROOT / "config" / "runs" / "identify_noise.yaml").read_text(encoding="utf-8")
    spec = spec.replace("duration: 60.0", "duration: 22.0")  # the 22 s record is the whole run
    bag = _bag(tmp_path / "noise25", 22.0, spec_yaml=spec)
    rc = main(["identify", str(bag), "--band", "0.5,150", "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    codes = [w["code"] for w in res["fit_warnings"]]
    assert res["band_limit_hz"] == 25.0 and res["model_fits"] is True
    assert {"band_beyond_excitation", "residual_large"} <= set(codes), (codes, res["chi2_reduced"])
    lines = _warnings(err)
    assert any(
        w.startswith("fosusp identify: warning: --band reaches 150 Hz, above the run's band limit of 25 Hz")
        and "--band 0.5,25 " in w
        for w in lines
    ), err
    rc = main(["identify", str(bag), "--fix", "R1,R2,R3,Ca,Lb", "--json"])  # the default band: inside
    out, err = capsys.readouterr()
    assert rc == 0 and [w["code"] for w in json.loads(out)["fit_warnings"]] == ["bootstrap_thin"], err


def test_a_sprung_mass_far_from_the_suspension_s_is_warned_since_the_fit_cannot_show_it(
    bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """``--ms 1`` (kg, not t): every force 675 times too small, and k, c, b and the network with
    it; the fit is as good as with the right mass, so only the mass itself can be checked."""
    rc = main(["identify", str(bags[0]), "--ms", "1", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    k = next(p for p in res["parameters"] if p["name"] == "k")
    assert res["model_fits"] is True and abs(k["value"] * 675.0 / 53100.0 - 1) < 0.02  # scaled, not wrong-looking
    assert [w["code"] for w in res["fit_warnings"]][-1] == "ms_not_the_design"
    assert _warnings(err)[-1].startswith(
        "fosusp identify: warning: --ms 1 kg is 0.00148 x the suspension's sprung mass (675 kg): the strut force"
    )


def test_a_suspension_unlike_a_road_vehicle_is_warned_of_as_by_the_other_commands(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """k and kt in N/mm: the records fit as well as ever (k comes out 53100 N/m), only the design is off."""
    text = (ROOT / "config" / "suspensions" / "fo_isd.yaml").read_text(encoding="utf-8")
    nmm = tmp_path / "nmm.yaml"
    nmm.write_text(text.replace("53100.0", "53.1").replace("290000.0", "290.0"), encoding="utf-8")
    rc = main(["identify", str(bags[0]), "--suspension", str(nmm), "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert "body mode" in res["suspension_implausible"]
    assert any(w.startswith(f"fosusp identify: warning: {nmm}: ") and "body mode" in w for w in _warnings(err)), err
    rc = main(["identify", str(bags[0]), "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0 and json.loads(out)["suspension_implausible"] == [] and _warnings(err) == []


def test_a_parameter_whose_bootstrap_and_jacobian_intervals_disagree_is_flagged_and_undetermined(
    bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    """Everything free: R3 runs off to about 1e6 ohm (an open, where the records no longer act on
    it); its Jacobian interval looks narrow, the bootstrap does not move it (boot 0.00)."""
    assert main(["identify", str(bags[0]), "--json"]) == 0
    out, err = capsys.readouterr()
    res = json.loads(out)
    rows = {p["name"]: p for p in res["parameters"]}
    r3 = rows["R3"]
    # Determined by its interval alone: only the bootstrap says it is not.
    assert r3["bootstrap_ratio"] < 0.2 and r3["ci95"][1] - r3["ci95"][0] < r3["value"]
    assert res["intervals_disagree"] == ["R3"] and "R3" in res["undetermined"]
    assert rows["R3"]["intervals_agree"] is False and rows["k"]["intervals_agree"] is True
    assert [w["code"] for w in res["fit_warnings"]] == ["intervals_disagree"]
    (line,) = _warnings(err)
    assert line.startswith("fosusp identify: warning: intervals disagree: not trustworthy: R3 (boot 0.00)")


def test_a_passive_strut_is_fitted_without_a_network_and_refuses_one(
    passive: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["identify", str(passive), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    rows = {p["name"]: p for p in res["parameters"]}
    assert res["form"] == "passive" and res["network_on_the_rig"] == "none" and res["Ke_N_s_per_m_S"] == 0.0
    assert list(rows) == ["k", "c", "b"] and res["free"] == ["k", "c"]
    assert rows["b"]["fixed"] and rows["b"]["value"] == 0.0
    assert (rows["k"]["design"], rows["c"]["design"]) == (49000.0, 2900.0)  # the file's, nothing invented
    assert abs(rows["k"]["value"] / 49000 - 1) < 0.01 and abs(rows["c"]["value"] / 2900 - 1) < 0.01
    # 22 s: two segments; the boot column is no check, and one line says so.
    assert res["bootstrap_checked"] is False and [w["code"] for w in res["fit_warnings"]] == ["bootstrap_thin"]
    (line,) = _warnings(err)
    assert line == (
        "fosusp identify: warning: the bootstrap rests on 2 segments (fewer than 5 of 10 s): the boot column "
        "does not check the intervals; record longer (or more runs) for a check"
    )
    report = tmp_path / "report"
    for option in (["--form", "coefficients"], ["--topology", "R1:4.7"]):
        rc = main(["identify", str(passive), *option, "--report", str(report)])
        out, err = capsys.readouterr()
        assert (rc, out) == (2, ""), err
        assert err == (
            f"fosusp identify: {option[0]} {option[1]} is not allowed: suspension "
            f"{ROOT / 'config' / 'suspensions' / 'passive.yaml'} is a passive strut (no inerter), it has no "
            "network; leave it out (k and c are fitted) or give --suspension with an inerter\n"
        )
        assert not report.exists()


def test_records_of_different_struts_or_one_record_twice_are_refused(
    bags: tuple[Path, Path], passive: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    report = tmp_path / "report"
    long = bags[0]
    rc = main(["identify", str(long), str(passive), "--report", str(report)])
    out, err = capsys.readouterr()
    assert (rc, out) == (2, "") and len(err.splitlines()) == 1, err
    assert err.startswith(f"fosusp identify: {passive} is not allowed with {long}: their manifests name different")
    twice = long.parent / ".." / long.parent.name / long.name  # another spelling of the same folder
    rc = main(["identify", str(long), str(twice), "--report", str(report)])
    out, err = capsys.readouterr()
    assert (rc, out) == (2, "")
    assert err == f"fosusp identify: {twice} is not allowed: it is {long} again (each record counts once)\n"
    assert not report.exists()


def test_a_copy_of_a_record_or_another_bag_of_the_same_samples_is_the_same_record(
    bags: tuple[Path, Path], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Counted twice, one record's noise would narrow every interval by sqrt 2, of nothing new."""
    long = bags[0]
    report = tmp_path / "report"
    copy = tmp_path / "copy"
    shutil.copytree(long, copy)
    (mcap,) = long.glob("*.mcap")
    manifest = R.read_run(long).manifest
    assert manifest is not None
    t0 = manifest.started_ns
    twin = _bag(tmp_path / "twin", 12.0, t0_ns=t0)  # another run id, the same first sample
    cases = [
        (copy, f"run {long.name!r} started at {t0} ns"),
        (mcap, f"run {long.name!r} started at {t0} ns"),
        (twin, f"its first sample, seq 0 at {t0} ns"),
    ]
    for other, why in cases:
        rc = main(["identify", str(long), str(other), "--fix", "R1,R2,R3,Ca,Lb", "--report", str(report)])
        out, err = capsys.readouterr()
        assert (rc, out) == (2, "")
        again = f"it is the record of {long} again ({why}; each record counts once)"
        assert err == f"fosusp identify: {other} is not allowed: {again}\n"
        assert not report.exists()


def test_an_explicit_suspension_fits_records_of_another_with_a_warning(
    passive: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    soft = tmp_path / "passive_soft.yaml"
    soft.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text().replace("2900.0", "2000.0"))
    rc = main(["identify", str(passive), "--suspension", str(soft), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert json.loads(out)["suspension"] == str(soft)
    assert _warnings(err)[0] == (
        f"fosusp identify: warning: {passive} was recorded with suspension "
        f"{ROOT / 'config' / 'suspensions' / 'passive.yaml'}: fitted with --suspension {soft} as asked "
        "(its design values, masses and Ke)"
    )
    # The preset holds the file's values: the same strut, nothing to warn of.
    rc = main(["identify", str(passive), "--suspension", "preset:passive", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    assert not any("recorded with" in w for w in _warnings(err))


def test_records_of_one_design_named_as_a_preset_and_as_a_file_are_one_strut(
    passive: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    preset = _bag(tmp_path / "passive_preset", 22.0, suspension={"spec": "preset:passive"})
    rc = main(["identify", str(passive), str(preset), "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert res["suspension"] == str(ROOT / "config" / "suspensions" / "passive.yaml")
    assert res["bootstrap_checked"] is False and res["segments"] == 4  # both records are in the fit


@pytest.fixture(scope="module")
def built(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The network built on the motor, its port not measured (the lab's monitor mode without port channels)."""
    return _bag(tmp_path_factory.mktemp("identify_cli_built") / "built", 22.0, electrical="built", port=False)


def test_a_built_network_without_its_port_is_fitted_as_built_as_its_record_says(
    built: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """Fitted as emulated (the one-sample hold on the network's force), b and c came out 15 % and 5 % high."""
    rc = main(["identify", str(built), "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert res["network_on_the_rig"] == "built" and res["model_fits"] is True
    values = {p["name"]: p for p in res["parameters"]}
    for name in ("k", "c", "b"):
        assert abs(values[name]["value"] / values[name]["design"] - 1) < 0.02, values[name]
    assert not any("built" in w for w in _warnings(err)), err


def test_records_of_a_built_and_an_emulated_network_are_refused(
    built: Path, bags: tuple[Path, Path], capsys: pytest.CaptureFixture[str]
) -> None:
    rc = main(["identify", str(built), str(bags[0])])
    out, err = capsys.readouterr()
    assert (rc, out) == (2, "")
    assert err == (
        f"fosusp identify: {bags[0]} is not allowed with {built}: the network was emulated in {bags[0]} and built "
        f"in {built} (an emulated network's loop is not a built one's): identify each set-up on its own\n"
    )


def test_a_record_that_does_not_say_how_the_network_acted_goes_by_its_port(tmp_path: Path) -> None:
    from fosusp_bringup.identify_cmd import _built, _read

    def built_as(*bags: Path) -> tuple[bool, list[str]]:
        return _built(list(bags), [_read(bag, "strut", (0.5, 0.5), (0.5, 20.0)) for bag in bags])

    with_port = _bag(tmp_path / "old_port", 5.0, port_drop=(), recorded=None)
    without = _bag(tmp_path / "old", 5.0, recorded=None)
    said = _bag(tmp_path / "said", 5.0, port_drop=(), recorded="emulated")
    assert built_as(with_port) == (True, [str(with_port)])
    assert built_as(without) == (False, [str(without)])
    assert built_as(said) == (False, [])  # what the record says wins over the port's presence
    assert built_as(said, without) == (False, [str(without)])


def test_an_older_record_fitted_by_its_port_says_so_after_the_fit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """A refusal stays one line; a result that rests on the port's presence says so, as a fit warning."""
    old = _bag(tmp_path / "old_built", 22.0, port_drop=(), electrical="built", recorded=None)
    rc = main(["identify", str(old), "--fix", "R1,R2,R3,Ca,Lb", "--json"])
    out, err = capsys.readouterr()
    assert rc == 0, err
    res = json.loads(out)
    assert res["network_on_the_rig"] == "built" and res["network_not_recorded"] == [str(old)]
    message = (
        f"{old}: the record does not say whether the network was built on the motor or emulated (recorded before "
        f"the run summaries said so): taken as built, as it holds {PORT_TOPIC}"
    )
    assert {"code": "network_not_recorded", "message": message} in res["fit_warnings"]
    assert f"fosusp identify: warning: {message}" in _warnings(err)
    rc = main(["identify", str(old), "--fix", "R1=-3"])
    assert (rc, len(capsys.readouterr().err.splitlines())) == (2, 1)


@pytest.mark.parametrize(
    ("spec", "bench", "plays"),
    [
        ("identify_noise.yaml", "sim", True),
        ("identify_noise_lab.yaml", "lab", True),
        ("identify_noise.yaml", "lab", False),  # its stroke 0.056 m: the lab's is 0.04 m
    ],
)
def test_each_shipped_identification_spec_plays_within_its_bench_s_limits(spec: str, bench: str, plays: bool) -> None:
    from bench_nodes.backends.bench_file import load_bench
    from fosusp_core.actuation import ActuatorLimits, UnsafeProfileError, plan_run

    if bench == "lab":
        limits = load_bench(ROOT / "config" / "bench_cdaq9188.yaml").limits
    else:
        sim = yaml.safe_load((ROOT / "config" / "bench_sim.yaml").read_text(encoding="utf-8"))
        limits = ActuatorLimits(**sim["nodes"]["actuator"]["limits"])
    run = run_spec_from_yaml((ROOT / "config" / "runs" / spec).read_text(encoding="utf-8"))
    z = run.profile(1000.0).z
    if plays:
        assert len(plan_run(z, 1000.0, limits, ramp_in=run.ramp_in or 1.0, ramp_out=run.ramp_out or 1.0).z) == z.size
        assert float(np.abs(z).max()) < 0.75 * limits.stroke  # margin for the servo's overshoot
    else:
        with pytest.raises(UnsafeProfileError, match="stroke"):
            plan_run(z, 1000.0, limits, ramp_in=1.0, ramp_out=1.0)


def test_the_fix_advice_names_only_what_a_fix_would_release() -> None:
    """A passive strut holds b whatever --fix says: the advice for its c is ``--fix c``, not
    ``--fix b,c``; a --fix the run gave is replaced by the next, so it is named again."""
    from types import SimpleNamespace as NS

    from fosusp_bringup.identify_cmd import fix_advice

    def par(name: str, fixed: bool, value: float = 1.0, design: float = 1.0) -> NS:
        return NS(name=name, fixed=fixed, value=value, design=design)

    passive = NS(
        model=NS(form="passive", mechanics=True),
        parameters=[par("k", False), par("c", False), par("b", True, 0.0, 0.0)],
        undetermined=("c",),
    )
    assert fix_advice(passive) == "--fix c"
    held = NS(
        model=NS(form="integer", mechanics=True),
        parameters=[par("R1", True, 4.7, 4.69), par("R2", False), par("b", True, 10.0, 10.0)],
        undetermined=("R2",),
    )
    assert fix_advice(held) == "--fix R1=4.7,b,R2, which keeps R1, b held as now"


def test_a_value_the_fit_left_on_its_bound_of_0_is_printed_as_0() -> None:
    from types import SimpleNamespace as NS

    from fosusp_bringup.identify_cmd import _value

    assert _value(NS(at_bound=True, value=8.62542e-30)) == "0"
    assert _value(NS(at_bound=False, value=8.62542e-30)) == "8.62542e-30"
    assert _value(NS(at_bound=True, value=1e6)) == "1e+06"  # an upper bound is said as it is
