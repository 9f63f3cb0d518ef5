"""``fosusp validate`` on offline records of the bench's sampled loop (no graph): the segment of the
spectral comparison is chosen from the run length, and a run too short for it says so."""

from __future__ import annotations

import json
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
import yaml
from fosusp_bringup.cli import main
from fosusp_bringup.validate_cmd import MIN_BINS, MIN_SEGMENTS, spectral_segment, verdict
from fosusp_core.actuation import cosine_window
from fosusp_core.metrics import transmissibility_h1
from fosusp_core.quarter_car import integer_isd
from test_bag_cli import SUMMARY_SPEC, batch_of, summary_batch

from fosusp_core import hil, offline_loop, run_spec

ROOT = Path(__file__).resolve().parents[2]
FS = 1000.0
T0 = 1_790_000_000_000_000_000
SERVO = hil.ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=0.001)  # config/bench_sim.yaml
SENSORS = hil.SensorModel(accel_noise=5e-3, laser_resolution=1e-6, load_noise=2.0, seed=1)


def record(
    path: Path,
    duration: float,
    road_class: str = "C",
    *,
    drop: tuple[int, ...] = (),
    repeat: tuple[int, ...] = (),
    numbers_per_run: bool | None = None,
    first_sample: int | None = None,
    summaries: tuple[dict[str, object], ...] = (),
) -> Path:
    """Class C at 15 m/s (15 Hz band limit, 1 s ramps), integer-order ISD, as the simulated rig records it;
    the DAQ messages (one sample each) ``drop`` are left out, ``repeat`` written twice; with
    ``numbers_per_run``, the DAQ's run summary is in the bag and says how its samples are numbered
    (and with ``first_sample``, the number of the run's first sample); ``summaries``: other nodes'
    run summaries in the bag."""
    spec = {
        "road": {"type": "iso8608", "class": road_class, "speed": 15.0, "duration": duration, "seed": 5},
        "band_limit": 15.0,
    }
    z = run_spec.run_spec_from_dict(spec).profile(FS).z
    commands = z * cosine_window(z.size, 1000, 1000)
    loop = offline_loop.sampled_loop(integer_isd(), commands, FS, actuator=SERVO, sensors=SENSORS)
    channels = {name: loop.readings[:, i] for i, name in enumerate(hil.RIG_OUTPUTS)}
    channels["relative_velocity"] = channels.pop("rel_velocity")
    interfaces = R.load_interfaces(ROOT / "ros_ws" / "src" / "fosusp_interfaces" / "msg")
    manifest = R.RunManifest(
        run_id=path.name,
        started_ns=T0,
        speed=15.0,
        road_seed=5,
        suspension={"name": "integer_isd", "spec": "preset:integer_isd"},
        spec_yaml=yaml.safe_dump(spec),
    )
    with_summaries = numbers_per_run is not None or bool(summaries)
    topics = (*R.RIG_TOPICS[:2], SUMMARY_SPEC) if with_summaries else R.RIG_TOPICS[:2]
    w = R.BagWriter(path, manifest, topics=topics, interfaces=interfaces)
    stamps = T0 + np.arange(z.size, dtype=np.int64) * 1_000_000
    cmd = R.fields_batch(
        interfaces,
        R.COMMAND_TOPIC,
        R.ACTUATOR_COMMAND,
        stamp_ns=stamps,
        fields={"seq": np.arange(z.size), "displacement": commands, "velocity": 0.0, "phase": 2},
    )
    daq = R.daq_batch(interfaces, channels, t0_ns=T0)
    keep = np.sort(np.concatenate([np.setdiff1d(np.arange(z.size), drop), np.asarray(repeat, dtype=int)]))
    w.write_batches(batch_of(daq, keep), cmd)
    if numbers_per_run is not None:
        doc: dict[str, object] = {"node": "daq", "run_id": path.name, "numbers_per_run": numbers_per_run}
        if first_sample is not None:
            doc["first_sample"] = first_sample
        w.write_batches(summary_batch(interfaces, path.name, doc, int(stamps[-1])))
    for other in summaries:
        w.write_batches(summary_batch(interfaces, path.name, {"run_id": path.name, **other}, int(stamps[-1])))
    w.close(ended_ns=int(stamps[-1]))
    return path


def _validate(capsys: pytest.CaptureFixture[str], *args: str) -> tuple[int, str, str]:
    rc = main(["validate", *args])
    out = capsys.readouterr()
    return rc, out.out, out.err


def test_segment_from_the_run_length_gives_20_coherent_bins(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = record(tmp_path / "c6", 6.0)  # the 6 s Class C run: a 4 s window
    rc, out, err = _validate(capsys, str(bag), "--json")
    assert rc == 0, err
    j = json.loads(out)
    n = j["samples"]
    assert n == 4000
    assert j["h1_segment_samples"] == 2 * n // (MIN_SEGMENTS + 1) and j["h1_segments"] >= MIN_SEGMENTS
    assert j["h1_bins_compared"] >= MIN_BINS and j["spectral_note"] == "", j
    assert j["h1_gain_error_median_db"] < 0.1, j
    for k in ("body_acc", "working_space", "tyre_load"):
        assert abs(j[f"{k}_rms_error_pct"]) < 0.5, j
    # What the default segment (256 samples, 3.9 Hz) made of the same run: a handful of bins.
    data = R.read_run(bag)
    mask = data.window(discard_start=1.0, discard_end=1.0)
    h = transmissibility_h1(data.samples["actuator_disp"][mask], data.samples["body_acc"][mask], FS)
    in_band = (h.f >= 0.5) & (h.f <= 30.0)
    assert int(np.count_nonzero(in_band & (h.coherence >= 0.9))) < 5
    rc, text, _ = _validate(capsys, str(bag))
    assert rc == 0 and f"{j['h1_bins_compared']} bins with coherence >= 0.9" in text
    # The table's columns are right-aligned under its header: every line as long as the header.
    table = [line for line in text.splitlines() if line.startswith(("index", "RMS "))]
    assert len(table) == 4 and {len(line) for line in table} == {len(table[0])}, table


def test_run_too_short_for_a_spectral_comparison_says_so(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    bag = record(tmp_path / "c3", 3.0)  # a 1 s window
    rc, out, err = _validate(capsys, str(bag), "--json")
    assert rc == 0, err
    j = json.loads(out)
    assert j["h1_bins_compared"] == 0 and j["h1_gain_error_median_db"] is None
    assert j["spectral_note"].startswith("too short for a spectral comparison: a 1000-sample window"), j
    assert "a window of at least 2.4 s" in j["spectral_note"]
    assert abs(j["body_acc_rms_error_pct"]) < 0.5  # the RMS comparison still holds
    rc, text, _ = _validate(capsys, str(bag))
    lines = [line for line in text.splitlines() if "spectral" in line]
    assert rc == 0 and len(lines) == 1 and lines[0].startswith("H1 body acc/actuator disp: too short"), text


def test_spectral_segment_needs_20_bins_and_6_segments() -> None:
    seg, bins, note = spectral_segment(2380, FS)  # the shortest window the note asks for
    assert (seg, note) == (680, "") and bins >= MIN_BINS
    seg, bins, note = spectral_segment(2300, FS)
    assert bins < MIN_BINS and note.startswith("too short")
    seg, _, note = spectral_segment(600_000, FS)  # 10 min: capped at 32 s segments, more averages
    assert seg == 32_000 and note == ""


def test_a_tyre_load_above_the_static_wheel_load_is_flagged(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    static = integer_isd().static_wheel_load
    rough = record(tmp_path / "f6", 6.0, road_class="F")  # 64x the PSD of class C: 8x its tyre load RMS
    rc, out, err = _validate(capsys, str(rough), "--json")
    assert rc == 0, err
    j = json.loads(out)
    assert j["static_wheel_load_N"] == pytest.approx(static)
    for which in ("measured", "predicted"):
        assert j[f"tyre_lift_off_{which}"] is True, j
        assert 1.0 <= j[f"tyre_lift_off_{which}_first_time_s"] <= 5.0  # inside the evaluated window
        assert j[f"tyre_lift_off_{which}_max_exceedance_N"] > 0
    rc, text, _ = _validate(capsys, str(rough))
    warnings = [line for line in text.splitlines() if line.startswith("warning: ")]
    assert rc == 0 and len(warnings) == 2 and all("static wheel load" in w for w in warnings)
    calm = record(tmp_path / "c6", 6.0)
    rc, out, _ = _validate(capsys, str(calm), "--json")
    j = json.loads(out)
    assert j["tyre_lift_off_measured"] is False and j["tyre_lift_off_predicted_first_time_s"] is None
    assert j["tyre_lift_off_measured_max_exceedance_N"] < 0


def test_plot_writes_into_the_folder_it_is_given(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from fosusp_bringup.validate_cmd import PLOT_FILES

    bag = record(tmp_path / "c3", 3.0)
    plots = tmp_path / "plots"
    rc, _, err = _validate(capsys, str(bag), "--plot", str(plots))
    assert rc == 0, err
    assert sorted(p.name for p in plots.iterdir()) == sorted(PLOT_FILES)
    assert all((plots / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" for n in PLOT_FILES)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c3", "plots"]  # nothing beside the folder
    rc, _, err = _validate(capsys, str(bag), "--plot", str(tmp_path / "overlay.png"))
    assert rc == 2 and "--plot takes a folder" in err and not (tmp_path / "overlay.png").exists()


def test_help_is_plain_text_and_whole(capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as info:
        main(["validate", "--help"])
    text = capsys.readouterr().out
    assert info.value.code == 0
    assert ":func:" not in text and "``" not in text
    for words in (
        "actuator displacement",
        "H1 transmissibility",
        "--suspension",
        "Exit codes: 0 the model agrees",
        "1 validation failed",
        "DIR",
    ):
        assert words in text, words


def test_a_record_with_samples_missing_is_refused_and_nothing_written(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The loop driven across the holes would be compared with exit 0 and a wrong error."""
    bag = record(tmp_path / "holed", 6.0, drop=(2500, 2501, 2502, 4000))
    plots = tmp_path / "plots"
    for extra in ([], ["--json"], ["--suspension", "preset:integer_isd"]):
        rc, out, err = _validate(capsys, str(bag), "--plot", str(plots), *extra)
        assert rc == 2
        assert err == (
            f"fosusp validate: {bag}: 4 samples missing in 2 gap(s) of its record (/rig/daq/samples): "
            "a model driven by a record with holes would be wrong; record the run again\n"
        )
        assert out == "" and not plots.exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["holed"]
    twice = record(tmp_path / "twice", 6.0, repeat=(3000,))
    rc, out, err = _validate(capsys, str(twice), "--json")
    assert (rc, out) == (2, "")
    assert err == (
        f"fosusp validate: {twice}: its record repeats or goes back in 1 place(s) (/rig/daq/samples): "
        "a model driven by a record with repeated or reordered samples would be wrong; record the run again\n"
    )
    # A later first sample (a hardware acquisition numbers on) is no hole.
    late = record(tmp_path / "late", 6.0, drop=(0, 1))
    rc, _, err = _validate(capsys, str(late), "--json")
    assert rc == 0, err
    assert _validate(capsys, str(record(tmp_path / "on", 6.0, drop=(0, 1), numbers_per_run=False)))[0] == 0
    # Where the DAQ numbers each run from 0 (the simulated rig), the two before the first are missing.
    head = record(tmp_path / "head", 6.0, drop=(0, 1), numbers_per_run=True)
    rc, out, err = _validate(capsys, str(head), "--json")
    assert (rc, out) == (2, "")
    assert err.startswith(f"fosusp validate: {head}: 2 samples missing in 1 gap(s) of its record (/rig/daq/samples)")
    # A record that ends before its run did (a recovered bag) is compared on what it holds, and says so.
    cut = record(tmp_path / "cut", 6.0, drop=tuple(range(4000, 6000)))
    rc, out, err = _validate(capsys, str(cut), "--json")
    assert rc == 0 and out, err
    assert err == (
        f"fosusp validate: warning: {cut}: its record ends at 4.00 s of the planned 6 s: its end is not the run's\n"
    )
    # Numbered on (the cDAQ), the summary says which sample the run started at: one recorded
    # from it is whole, one that starts later lost its head.
    whole = record(tmp_path / "cdaq", 6.0, drop=(0, 1), numbers_per_run=False, first_sample=2)
    assert _validate(capsys, str(whole))[0] == 0
    lost = record(tmp_path / "cdaq_head", 6.0, drop=(0, 1, 2), numbers_per_run=False, first_sample=1)
    rc, out, err = _validate(capsys, str(lost), "--json")
    assert (rc, out) == (2, "")
    assert err.startswith(f"fosusp validate: {lost}: 2 samples missing in 1 gap(s) of its record (/rig/daq/samples)")


def test_a_model_that_disagrees_with_the_bench_fails_the_validation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    """The integer-order ISD's run held against the FO-ISD model: its working space comes out 14 %
    off. That is a failed validation (exit 1), said with what to suspect; the strut recorded passes."""
    bag = record(tmp_path / "c6", 6.0)
    rc, out, err = _validate(capsys, str(bag), "--json")
    doc = json.loads(out)
    assert (rc, doc["validation"], doc["disagreements"]) == (0, "passed", []), err
    rc, out, err = _validate(capsys, str(bag), "--suspension", "preset:fo_isd", "--json")
    doc = json.loads(out)
    assert (rc, doc["validation"]) == (1, "failed"), err
    assert doc["disagreements"] == [
        f"RMS suspension working space {abs(doc['working_space_rms_error_pct']):.1f} % off (> 5 %)"
    ]
    line = err.strip().splitlines()[-1]
    assert line.startswith(
        f"fosusp validate: warning: {bag}: validation failed: the bench and the model disagree: RMS "
    )
    assert "the suspension in the bag is not the strut on the rig" in line and "sensor's scale" in line, line
    rc, out, _ = _validate(capsys, str(bag), "--suspension", "preset:fo_isd")
    assert rc == 1 and "verdict    validation failed: RMS suspension working space" in out, out
    assert verdict({"tyre_load_rms_error_pct": 4.9, "h1_gain_error_median_db": 1.01}) == [
        "H1 median gain error 1.01 dB (> 1 dB)"
    ]


def test_the_h1_frequency_axis_is_log_from_the_lowest_bin_or_linear_from_0() -> None:
    """validate's h1.png: a log axis gives the 1-2 Hz body mode room; the report keeps 0..50 Hz linear."""
    from fosusp_bringup.campaign_plots import frequency_axis
    from matplotlib.figure import Figure

    f = np.arange(0.0, 100.0, 0.0603)
    log_ax, lin_ax, empty_ax = Figure().subplots(3, 1)
    frequency_axis(log_ax, [f], 50.0, log=True)
    assert log_ax.get_xscale() == "log" and log_ax.get_xlim() == pytest.approx((0.0603, 50.0))
    frequency_axis(lin_ax, [f], 50.0, log=False)
    assert lin_ax.get_xscale() == "linear" and lin_ax.get_xlim() == (0.0, 50.0)
    frequency_axis(empty_ax, [np.zeros(1)], 50.0, log=True)  # nothing above 0 Hz to start a log axis at
    assert empty_ax.get_xscale() == "linear"


@pytest.mark.parametrize("clamps", [0, 12])
def test_a_run_whose_drive_current_was_clamped_is_compared_after_a_warning_naming_the_count_and_limit(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], clamps: int
) -> None:
    from fosusp_core.contract import DRIVE_LIMIT_KEY

    limit = {"limit_A": 10.0, "clamps": clamps, "samples": 6000, "peak_A": 13.2 if clamps else 4.1}
    bag = record(tmp_path / "c6", 6.0, summaries=({"node": "sim_rig", DRIVE_LIMIT_KEY: limit},))
    rc, out, err = _validate(capsys, str(bag), "--json")
    assert rc == 0 and json.loads(out)["current_clamps"] == clamps  # a warning, not a failed validation
    warned = [ln for ln in err.splitlines() if "clamped" in ln]
    if not clamps:
        assert not warned
        return
    assert warned == [
        f"fosusp validate: warning: {bag}: the drive current was clamped at its limit on 12 of 6000 samples "
        "(sim_rig; limit ±10 A, the largest asked 13.2 A): over those samples the emulated strut is not the "
        "designed one"
    ]
