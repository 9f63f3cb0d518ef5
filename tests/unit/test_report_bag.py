"""``fosusp report BAG``: one run's bag, named as the README names it (a path relative to the cwd).

A bag is read as a campaign of one whose folder is the bag itself; its run's entry must not be
joined onto that folder a second time, and the run must count as planned (not "1 not run").
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_bringup.campaign_report import load_campaign_results
from fosusp_bringup.cli import main
from fosusp_core.contract import StopCause
from test_bag_cli import SUMMARY_SPEC, batch_of, summary_batch

T0 = 1_780_000_000_000_000_000
N = 8000  # 8 s at 1 kHz
CHANNELS = ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp")
ROAD = "road: {type: iso8608, class: C, speed: 15.0, duration: 8.0, seed: 4}\n"


def _bag(
    path: Path,
    spec_yaml: str,
    *,
    drop: tuple[int, ...] = (),
    repeat: tuple[int, ...] = (),
    per_run: bool = False,
    n: int = N,
    summaries: tuple[dict[str, object], ...] = (),
    speed: float | None = 15.0,
    end: tuple[str, StopCause] = ("completed", StopCause.NONE),
) -> None:
    """An 8 s (``n`` samples) record of the DAQ samples; the messages ``drop`` are left out, ``repeat``
    written twice; ``per_run``: the DAQ's summary in the bag says it numbers each run from 0;
    ``summaries``: other nodes' run summaries in the bag; ``speed``: the manifest's road speed;
    ``end``: the manifest's outcome and cause."""
    interfaces = R.load_interfaces()
    rng = np.random.default_rng(1)
    sig = {k: rng.normal(scale=0.01, size=n) for k in CHANNELS}
    manifest = R.RunManifest(
        run_id=path.name,
        started_ns=T0,
        speed=speed,
        road_seed=4,
        suspension={"name": "passive", "spec": "preset:passive"},
        spec_yaml=spec_yaml,
    )
    topics = (*R.RIG_TOPICS, SUMMARY_SPEC) if per_run or summaries else R.RIG_TOPICS
    w = R.BagWriter(path, manifest, topics=topics, interfaces=interfaces)
    keep = np.sort(np.concatenate([np.setdiff1d(np.arange(n), drop), np.asarray(repeat, dtype=int)]))
    w.write_batches(batch_of(R.daq_batch(interfaces, sig, t0_ns=T0), keep))
    docs = [*summaries, *([{"node": "daq", "run_id": path.name, "numbers_per_run": True}] if per_run else [])]
    for doc in docs:
        w.write_batches(summary_batch(interfaces, path.name, doc, T0 + (n - 1) * 1_000_000))
    w.close(end[0], ended_ns=T0 + (n - 1) * 1_000_000, cause=end[1])


def test_a_bag_named_by_a_relative_path_is_its_one_run(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    _bag(tmp_path / "runs" / "ident", ROAD)
    monkeypatch.chdir(tmp_path)
    res = load_campaign_results(Path("runs/ident"))
    assert [r.run_id for r in res.runs] == ["ident"]
    assert res.failed == [] and res.missing == []
    (run,) = res.runs
    assert run.bag == tmp_path / "runs" / "ident"
    assert run.samples == N - 2000  # the default 1 s ramps left out at both ends


def test_a_bag_that_cannot_be_reported_says_why_not_a_missing_campaign_json(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _bag(tmp_path / "short", ROAD + "ramp_in: 4.5\nramp_out: 4.5\n")  # 9 s of ramps on an 8 s record
    monkeypatch.chdir(tmp_path)
    assert main(["report", "short"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "campaign.json" not in err
    assert err == (
        f"fosusp report: {tmp_path / 'short'}: run short: its 7.999 s of samples lie within the ramps it was played "
        "with (4.5 s in, 4.5 s out): no sample is left to evaluate"
    ), err  # its own ramps: no option to blame (report has no --discard)
    assert not (tmp_path / "short-report").exists()


def test_a_run_whose_record_lost_samples_says_how_many_and_gets_no_model(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Its indices are over the samples held; a model driven by a drive with holes would be wrong."""
    _bag(tmp_path / "whole", ROAD)
    # A later first sample is not a loss (a hardware acquisition numbers on); 3 in the middle are.
    _bag(tmp_path / "holed", ROAD, drop=(0, 1, 4000, 4001, 4002))
    monkeypatch.chdir(tmp_path)
    (whole,) = load_campaign_results(Path("whole")).runs
    (holed,) = load_campaign_results(Path("holed")).runs
    assert (whole.samples_missing, holed.samples_missing) == (0, 3)
    assert whole.model is not None and holed.model is None
    assert holed.model_note == "3 samples missing in 1 gap(s) of its record"
    assert main(["report", "holed"]) == 0
    out = capsys.readouterr().out
    results = json.loads(next((tmp_path / "holed-report").rglob("results.json")).read_text())
    assert [r["samples_missing"] for r in results["runs"]] == [3], results["runs"]
    md = next((tmp_path / "holed-report").rglob("report.md")).read_text()
    assert "3 samples missing in 1 gap(s)" in out + md
    # Its spectra are over the two stretches each side of the hole, said under both spectral figures.
    figures = [ln for ln in md.splitlines() if ln.startswith("![")]
    said = [ln for ln in figures if "holed lost 3 samples: its spectra use the 2 stretches between the holes, " in ln]
    assert [ln.split("](")[1] for ln in said] == ["figures/psd_v15.png)", "figures/transmissibility_v15.png)"]
    assert "between the holes, 6.0 s of 6.0 s." in said[0]  # 5.997 s of the 1 .. 7 s window


@pytest.mark.parametrize(
    ("drop", "said"),
    [
        (  # 1 .. 1.5 s and 5 .. 7 s are shorter than a 2048-sample segment
            (*range(1500, 1503), *range(5000, 5003)),
            "holed lost 6 samples: its spectra use 1 of the 3 stretches between the holes (the others are "
            "shorter than a 2.05 s segment), 3.5 s of 6.0 s.",
        ),
        (  # the ramps' holes: the evaluated window is whole
            (*range(500, 510), *range(7500, 7510)),
            "holed lost 20 samples, none in its evaluated window.",
        ),
    ],
)
def test_a_run_with_holes_says_what_its_spectra_use(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, drop: tuple[int, ...], said: str
) -> None:
    _bag(tmp_path / "holed", ROAD, drop=drop)
    monkeypatch.chdir(tmp_path)
    assert main(["report", "holed"]) == 0
    md = next((tmp_path / "holed-report").rglob("report.md")).read_text()
    figures = [ln for ln in md.splitlines() if ln.startswith("![")]
    assert [ln.split("](")[1] for ln in figures if said in ln] == [
        "figures/psd_v15.png)",
        "figures/transmissibility_v15.png)",
    ], figures


def test_a_run_whose_holes_leave_no_stretch_of_a_segment_gets_no_spectra_and_says_why(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    _bag(tmp_path / "holed", ROAD, drop=(2000, 4000, 6000))  # 1, 2, 2 and 1 s between them and the ramps
    monkeypatch.chdir(tmp_path)
    assert main(["report", "holed"]) == 0
    folder = next((tmp_path / "holed-report").rglob("report.md")).parent
    figures = [ln for ln in (folder / "report.md").read_text().splitlines() if ln.startswith("![")]
    assert len(figures) == 1 and figures[0].endswith("(figures/time_v15.png)"), figures
    assert (
        "holed lost 3 samples: no stretch between the holes holds a 2.05 s segment; its spectra are left out."
        in (figures[0])
    )
    assert sorted(p.name for p in (folder / "figures").iterdir()) == ["time_v15.png"]


def test_a_run_numbered_from_0_whose_record_starts_later_lost_its_head(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The simulated rig numbers each run from 0 (its DAQ summary says so): a record that starts at
    sample 2 lost two, where a hardware record's later first number is none lost."""
    _bag(tmp_path / "head", ROAD, drop=(0, 1), per_run=True)
    monkeypatch.chdir(tmp_path)
    (run,) = load_campaign_results(Path("head")).runs
    assert run.samples_missing == 2 and run.model is None
    assert run.model_note == "2 samples missing in 1 gap(s) of its record"


def test_a_run_whose_record_repeats_samples_gets_no_model_and_says_why(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A block published twice drives the model through the same stretch of road twice."""
    _bag(tmp_path / "twice", ROAD, repeat=(3000, 5000))
    monkeypatch.chdir(tmp_path)
    (run,) = load_campaign_results(Path("twice")).runs
    assert run.samples_missing == 0 and run.model is None
    assert run.model_note == "its record repeats or goes back in 2 place(s)"
    assert main(["report", "twice"]) == 0
    out = capsys.readouterr().out
    md = next((tmp_path / "twice-report").rglob("report.md")).read_text()
    assert "repeats or goes back in 2 place(s)" in out + md
    # A repeat is a jump as a hole is: no spectrum across it, and 2 s between them is under a segment.
    assert "twice: no stretch between the places its record repeats or goes back holds a 2.05 s segment" in md


def test_a_record_that_ends_before_its_run_did_gets_no_model_and_says_where_it_ends(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """A bag recovered after its writer died keeps what was written: whole, but its last second is
    not the ramp-out and the road it holds is not the one its spec asked for (8 s)."""
    _bag(tmp_path / "cut", ROAD, drop=tuple(range(3650, N)))
    monkeypatch.chdir(tmp_path)
    (run,) = load_campaign_results(Path("cut")).runs
    assert run.samples_missing == 0 and run.model is None
    assert run.model_note.startswith("its record ends at 3.65 s of the planned 8 s: ")
    _bag(tmp_path / "whole", ROAD)  # the same record whole: the model is beside it
    (whole,) = load_campaign_results(Path("whole")).runs
    assert whole.model is not None and whole.model_note == ""


def test_a_model_that_lifts_the_tyre_off_the_road_is_named_in_a_warning(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """The paper's bump as it is lifts the passive strut's tyre off the road in the exact model:
    its peak-to-peak tyre load (about 3x the static wheel load) does not hold, and the report
    says so, as simulate and the demo do."""
    bump = "road: {type: bump, height: 0.05, length: 0.3, speed: 10.0, lead_in: 2.0, duration: 8.0}\n"
    _bag(tmp_path / "bump", bump)
    monkeypatch.chdir(tmp_path)
    (run,) = load_campaign_results(Path("bump")).runs
    assert run.model is not None and run.model.lift_off["exact"].lifts
    assert main(["report", "bump"]) == 0
    capsys.readouterr()
    folder = next(tmp_path.glob("bump-report*"))
    md = next(folder.rglob("report.md")).read_text(encoding="utf-8")
    assert "Warning: passive, " in md and "the model on the requested road (bump): tyre lift-off 2.0" in md
    # One bag is one run: its report says so, gives the road's settings with units, no spread of one run.
    assert md.startswith("# Run report: ") and "height 0.05 m, length 0.3 m, speed 10 m/s" in md
    rows = [ln for ln in md.split("## Run manifests")[0].splitlines() if ln.startswith("| bump |")]
    assert rows and not any(" ± " in ln for ln in rows)
    results = json.loads(next(folder.rglob("results.json")).read_text(encoding="utf-8"))
    (row,) = results["runs"]
    assert row["model"]["lift_off"]["exact"]["lifts"] is True
    assert row["model"]["lift_off"]["exact"]["static_wheel_load_N"] == pytest.approx(7232.4, abs=0.1)


def test_a_run_whose_drive_current_was_clamped_is_reported_with_a_warning_naming_the_count_and_limit(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """Not a fault (the lab's drive clamps as its last line of defence, counted), but the models
    do not hold over the clamped samples: the report says so, and runs.csv has the count."""
    from fosusp_core.contract import DRIVE_LIMIT_KEY

    limit = {"limit_A": 10.0, "clamps": 7, "samples": N, "peak_A": 11.5}
    _bag(tmp_path / "hard", ROAD, summaries=({"node": "sim_rig", "run_id": "hard", DRIVE_LIMIT_KEY: limit},))
    _bag(tmp_path / "soft", ROAD)  # no summary says anything of the drive: nothing to warn of
    monkeypatch.chdir(tmp_path)
    (run,) = load_campaign_results(Path("hard")).runs
    assert run.current_clamps == 7 and run.model is not None  # reported as it was, models and all
    (plain,) = load_campaign_results(Path("soft")).runs
    assert plain.current_clamps == 0 and plain.clamp_note == ""
    assert main(["report", "hard"]) == 0
    capsys.readouterr()
    folder = next(tmp_path.glob("hard-report*"))
    md = next(folder.rglob("report.md")).read_text(encoding="utf-8")
    assert (
        "Warning: hard: the drive current was clamped at its limit on 7 of 8000 samples (sim_rig; limit ±10 A, "
        "the largest asked 11.5 A): over those samples the emulated strut is not the designed one." in md
    )
    csv = next(folder.rglob("runs.csv")).read_text(encoding="utf-8").splitlines()
    header, row = csv[0].split(","), csv[1].split(",")
    assert row[header.index("current_clamps")] == "7"


def test_the_bag_of_a_refused_run_is_reported_with_why_it_holds_no_samples(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    """A refused run moved nothing and sampled nothing: its bag says why, and so does the report."""
    manifest = R.RunManifest(run_id="refused", started_ns=T0, speed=15.0, spec_yaml=ROAD)
    w = R.BagWriter(tmp_path / "refused", manifest, topics=R.RIG_TOPICS, interfaces=R.load_interfaces())
    w.close("aborted", ended_ns=T0, reason="unsafe actuator profile refused: velocity +1.3 m/s exceeds ±1.2 m/s")
    monkeypatch.chdir(tmp_path)
    assert main(["report", "refused"]) == 2
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [
        f"fosusp report: {tmp_path / 'refused'}: run refused was aborted: unsafe actuator profile refused: "
        "velocity +1.3 m/s exceeds ±1.2 m/s; its bag holds no DAQ samples"
    ]


def test_a_change_against_the_reference_compares_the_road_seeds_both_ran() -> None:
    """The integer ISD's seed-2 run failed: its seed-1 run is held against the passive strut's
    seed-1 run, not against the passive mean of seeds 1 and 2 (another road)."""
    from types import SimpleNamespace

    from fosusp_bringup.campaign_tables import _paired_change

    def run(seed: int, body: float) -> SimpleNamespace:
        return SimpleNamespace(rms={"body_acc": body, "working_space": 0.01, "tyre_load": 800.0},
                               manifest={"road_seed": seed})  # fmt: skip

    here = {"passive": [run(1, 1.0), run(2, 2.0)], "integer_isd": [run(1, 0.9)]}
    change = _paired_change(here, "passive", "rms")
    pct, se = change["integer_isd"]["body_acc"]
    assert pct == pytest.approx(-10.0) and math.isnan(se)  # not (0.9 - 1.5) / 1.5 = -40 %; one seed: no error
    both = {"passive": [run(1, 1.0), run(2, 2.0)], "integer_isd": [run(1, 0.9), run(2, 1.8)]}
    assert _paired_change(both, "passive", "rms")["integer_isd"]["body_acc"] == pytest.approx((-10.0, 0.0))
    # Seeds whose own changes are -10 % and -20 %: standard error std / sqrt(2) = 5 %.
    spread = {"passive": [run(1, 1.0), run(2, 2.0)], "integer_isd": [run(1, 0.9), run(2, 1.6)]}
    pct, se = _paired_change(spread, "passive", "rms")["integer_isd"]["body_acc"]
    assert pct == pytest.approx(100.0 * (2.5 / 3.0 - 1.0)) and se == pytest.approx(5.0)
    assert _paired_change({"integer_isd": [run(3, 0.9)], "passive": [run(1, 1.0)]}, "passive", "rms") == {}


def test_a_change_on_a_random_road_gets_the_spread_its_window_gives_it() -> None:
    """The change's ± is the model's (docs/PHYSICS.md (26)) over the seeds both ran, not the
    seeds' standard error: two seeds can agree closely by chance."""
    from types import SimpleNamespace

    from fosusp_bringup.campaign_tables import _change_cell, _change_spread
    from fosusp_core.model_gap import road_change_cov
    from fosusp_core.quarter_car import integer_isd, passive_reference
    from fosusp_core.simulate import Indices

    cars = {"passive": passive_reference(), "integer_isd": integer_isd()}

    def run(s: str, seed: int, *, car: bool = True) -> SimpleNamespace:
        exact = Indices(1.0, 0.01, 800.0) if s == "passive" else Indices(0.9, 0.0095, 820.0)
        model = SimpleNamespace(rms={"exact": exact})
        return SimpleNamespace(manifest={"road_seed": seed}, car=cars[s] if car else None, model=model,
                               samples=6000, fs=1000.0)  # fmt: skip

    here = {s: [run(s, 1), run(s, 2)] for s in cars}
    road = {"type": "iso8608", "class": "C"}
    spread = _change_spread(here, "passive", road, 20.0, random_road=True)
    cov = road_change_cov(integer_isd(), passive_reference(), "C", 20.0, 6000, 1000.0)
    assert set(spread) == {"integer_isd"}
    assert spread["integer_isd"]["working_space"] == pytest.approx(100.0 * 0.95 * cov.working_space / math.sqrt(2))
    assert spread["integer_isd"]["working_space"] > 5.0  # 6 s windows: far more than two seeds may say
    one_seed = {"passive": here["passive"], "integer_isd": [run("integer_isd", 2)]}
    assert _change_spread(one_seed, "passive", road, 20.0, random_road=True)["integer_isd"]["body_acc"] == (
        pytest.approx(100.0 * 0.9 * cov.body_acc)
    )
    assert _change_spread(here, "passive", road, 20.0, random_road=False)["integer_isd"]["body_acc"] == 0.0
    no_car = {"passive": here["passive"], "integer_isd": [run("integer_isd", 1, car=False)]}
    assert math.isnan(_change_spread(no_car, "passive", road, 20.0, random_road=True)["integer_isd"]["tyre_load"])
    row = {"body_acc_change_pct": -16.04, "body_acc_change_window_expected_pct": 7.03,
           "body_acc_change_model_exact_pct": -4.64, "body_acc_change_se_pct": 0.12}  # fmt: skip
    assert _change_cell(row, "body_acc") == "-16.0 ± 7.0 % (model -4.6 %; seeds ± 0.1)"
    bump = {**row, "body_acc_change_window_expected_pct": 0.0, "body_acc_change_se_pct": math.nan}
    assert _change_cell(bump, "body_acc") == "-16.0 % (model -4.6 %)"


def test_one_bag_is_its_own_reference_and_its_one_run_has_no_spread(tmp_path: Path) -> None:
    """The summary row of a single run: change 0 against itself (not nan), std nan (not 0, which
    would read as an exact value)."""
    from fosusp_bringup.campaign_tables import summary_rows

    _bag(tmp_path / "one", ROAD)
    (row,) = summary_rows(load_campaign_results(tmp_path / "one"))
    assert row["n"] == 1 and row["suspension"] == "passive"
    for k, u in (("body_acc", "m_s2"), ("working_space", "m"), ("tyre_load", "N")):
        assert row[f"{k}_change_pct"] == 0.0, k
        assert math.isnan(row[f"{k}_rms_std_{u}"]) and row[f"{k}_rms_mean_{u}"] > 0, k


def test_bag_info_gives_no_rate_for_a_topic_whose_messages_came_at_once(tmp_path: Path) -> None:
    """The run summaries come at the run's end: a rate of that burst would mean nothing."""
    from cli_inprocess import run_fosusp

    _bag(tmp_path / "r", ROAD, per_run=True)
    res = run_fosusp("bag", "info", tmp_path / "r")
    assert res.returncode == 0, res.stderr
    rows = {ln.split()[0]: ln.split() for ln in res.stdout.splitlines() if ln.startswith("/rig/")}
    assert rows["/rig/run/summary"][2:4] == ["1", "-"]
    assert rows["/rig/daq/samples"][3] == "1000.0"


def test_the_figures_show_a_whole_repetition_before_one_with_holes(tmp_path: Path) -> None:
    root = tmp_path / "camp"
    (root / "bags").mkdir(parents=True)
    road = {"type": "iso8608", "class": "C", "speed": 15.0, "duration": 8.0, "seed": 4}
    runs = {}
    for r, drop in ((0, (4000, 4001)), (1, ())):
        rid = f"passive_v15_r{r}"
        _bag(root / "bags" / rid, ROAD, drop=drop)
        runs[rid] = {"status": "completed", "bag": f"bags/{rid}", "suspension": "passive", "road": "C",
                     "speed": 15.0, "repetition": r}  # fmt: skip
    index = {"name": "c", "reference": "passive", "suspensions": {"passive": "preset:passive"}, "speeds": [15.0],
             "roads": {"C": road}, "runs": runs, "planned": list(runs)}  # fmt: skip
    (root / "campaign.json").write_text(json.dumps(index))
    res = load_campaign_results(root)
    assert res.traces[("C", "passive", 15.0)]["run_id"] == "passive_v15_r1"
    assert main(["report", str(root), "--out", str(tmp_path / "rep")]) == 0
    md = (tmp_path / "rep" / "report.md").read_text()
    assert "Time histories at 15 m/s (passive_v15_r1)" in md and "lost" not in md
