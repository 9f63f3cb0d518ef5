"""Campaign specs: the matrix, and one clear line for each kind of bad spec."""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_core.campaign import CampaignError, campaign_from_dict, load_campaign

ROOT = Path(__file__).resolve().parents[2]
GOOD = {
    "name": "c",
    "reference": "passive",
    "suspensions": {"passive": "preset:passive", "isd": "config/suspensions/integer_isd.yaml"},
    "road": {"type": "iso8608", "class": "C", "duration": 5.0, "seed": 7},
    "speeds": [10.0, 20.0],
    "repetitions": 2,
    "band_limit": 15.0,
}


def test_matrix_order_ids_and_seeds() -> None:
    c = campaign_from_dict(GOOD, base=ROOT)
    assert [r.run_id for r in c.runs] == [
        "passive_v10_r0", "passive_v10_r1", "passive_v20_r0", "passive_v20_r1",
        "isd_v10_r0", "isd_v10_r1", "isd_v20_r0", "isd_v20_r1",
    ]  # fmt: skip
    assert [r.seed for r in c.runs[:2]] == [7, 8]
    assert c.runs[2].spec == {
        "road": {"type": "iso8608", "class": "C", "duration": 5.0, "seed": 7, "speed": 20.0},
        "band_limit": 15.0,
    }
    assert c.runs[4].suspension_spec == str(ROOT / "config/suspensions/integer_isd.yaml")
    assert c.on_failure == "continue" and not c.has_bump


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"colour": "red"}, "unknown key 'colour'"),
        ({"speeds": [10.0, 0.0]}, "speeds[1] = 0 is not allowed: must be > 0 m/s"),
        ({"speeds": [-3]}, "speeds[0] = -3 is not allowed: must be > 0 m/s"),
        ({"suspensions": {"passive": "preset:nope"}}, "unknown suspension 'preset:nope'"),
        ({"suspensions": {"passive": "missing.yaml"}}, "unknown suspension passive: no file"),
        ({"reference": "fo"}, "unknown suspension 'fo' as reference"),
        ({"speeds": [10.0, 10]}, "duplicate run id 'passive_v10_r0'"),
        ({"on_failure": "retry"}, "on_failure = 'retry' is not allowed"),
        ({"road": {"type": "iso8608", "class": "C", "duration": 5.0, "speed": 3}}, "unknown key road.'speed'"),
        ({"repetitions": 0}, "repetitions = 0 is not allowed"),
    ],
)
def test_bad_spec_is_one_clear_line(change: dict[str, object], message: str) -> None:
    with pytest.raises(CampaignError) as e:
        campaign_from_dict({**GOOD, **change}, source="c.yaml", base=ROOT)
    text = str(e.value)
    assert text.startswith("c.yaml: ")
    assert message in text
    assert "\n" not in text


def test_shipped_paper_campaign() -> None:
    c = load_campaign(ROOT / "config/campaigns/paper_bench.yaml")  # its suspensions: from its own folder
    assert set(c.suspensions) == {"passive", "integer_isd"}
    assert c.reference == "passive"
    assert c.speeds == (10.0, 20.0, 30.0)
    assert c.road["class"] == "C"
    assert c.has_bump and c.roads["bump"]["height"] == 0.05
    # Class C at three speeds, the bump at 10 m/s only.
    assert len(c.runs) == 2 * (3 + 1) * c.repetitions
    assert {r.speed for r in c.runs if r.road == "bump"} == {10.0}


def test_roads_are_a_dimension_with_their_own_speeds() -> None:
    spec = {k: v for k, v in GOOD.items() if k != "road"}
    spec["roads"] = {
        "c": {"type": "iso8608", "class": "C", "duration": 5.0, "seed": 3},
        "hump": {"type": "bump", "height": 0.05, "length": 0.3, "duration": 4.0, "speeds": [10.0, 5.0]},
    }
    c = campaign_from_dict(spec, base=ROOT)
    ids = [r.run_id for r in c.runs if r.suspension == "passive"]
    assert ids == [
        "passive_c_v10_r0", "passive_c_v10_r1", "passive_c_v20_r0", "passive_c_v20_r1",
        "passive_hump_v10_r0", "passive_hump_v10_r1", "passive_hump_v5_r0", "passive_hump_v5_r1",
    ]  # fmt: skip
    assert c.speeds == (10.0, 20.0, 5.0)
    hump = next(r for r in c.runs if r.road == "hump")
    assert hump.seed is None and hump.spec["road"] == {
        "type": "bump", "height": 0.05, "length": 0.3, "duration": 4.0, "speed": 10.0
    }  # fmt: skip
    assert [r.seed for r in c.runs if r.road == "c"][:2] == [3, 4]
    assert "speeds" not in c.roads["hump"]


@pytest.mark.parametrize(
    ("roads", "message"),
    [
        ({"c d": {"class": "C", "duration": 5.0}}, "road name 'c d' is not allowed"),
        ({"c": {"class": "C", "duration": 5.0, "height": 1}}, "unknown key roads.c.'height'"),
        ({"c": {"class": "C", "duration": -1.0}}, "roads.c.duration = -1.0 is not allowed"),
        ({"c": {"class": "C", "duration": 5.0, "speeds": [0.0]}}, "roads.c.speeds[0] = 0 is not allowed"),
        (
            {"b": {"type": "bump", "height": 30, "duration": 5.0}},
            "roads.b.height = 30 is not allowed: must be a number in 0.0001 .. 0.5 m",
        ),
        (
            {"b": {"type": "bump", "length": 0.001, "duration": 5.0}},
            "roads.b.length = 0.001 is not allowed: must be a number in 0.01 .. 100 m",
        ),
        ({}, "roads must map road names to roads"),
    ],
)
def test_bad_roads_are_one_clear_line(roads: dict[str, object], message: str) -> None:
    spec = {k: v for k, v in GOOD.items() if k != "road"}
    with pytest.raises(CampaignError, match=re.escape(message)):
        campaign_from_dict({**spec, "roads": roads}, source="c.yaml", base=ROOT)
    with pytest.raises(CampaignError, match=r"either road .* or roads"):
        campaign_from_dict({**GOOD, "roads": {"c": {"class": "C", "duration": 5.0}}}, source="c.yaml", base=ROOT)


def test_unreadable_and_not_yaml(tmp_path: Path) -> None:
    with pytest.raises(CampaignError, match="cannot read"):
        load_campaign(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("name: [unclosed\n")
    with pytest.raises(CampaignError, match=r"bad.yaml:2: invalid YAML: .*flow sequence that starts on line 1"):
        load_campaign(bad)


def test_campaign_run_refuses_a_duplicate_key_before_anything_starts(tmp_path: Path) -> None:
    """``fosusp campaign run`` on a file with ``name:`` twice: exit 2, one line with FILE:LINE, nothing run."""

    text = (ROOT / "config/campaigns/paper_bench.yaml").read_text(encoding="utf-8")
    first = text.splitlines().index("name: paper_bench") + 1
    bad = tmp_path / "twice.yaml"
    bad.write_text(text + "name: other_bench\n", encoding="utf-8")
    out = tmp_path / "out"
    r = run_fosusp("campaign", "run", bad, "--out", out, "--quiet")
    assert r.returncode == 2, r.stderr
    second = len(text.splitlines()) + 1
    assert r.stderr.splitlines() == [
        f"fosusp campaign: {bad}:{second}: duplicate key 'name' (first on line {first}); a mapping takes each key once"
    ]
    assert r.stdout == "" and not out.exists()


def test_campaign_run_refuses_a_duplicated_limit_in_its_bench_overrides(tmp_path: Path) -> None:
    """A second ``velocity:`` under the campaign's ``bench: ... limits:`` is refused with its line."""

    text = (ROOT / "config/campaigns/paper_bench.yaml").read_text(encoding="utf-8")
    lines = text.splitlines()
    k = next(i for i, ln in enumerate(lines) if ln.strip().startswith("velocity: 2.0"))
    bad = tmp_path / "twice.yaml"
    bad.write_text("\n".join([*lines[: k + 1], lines[k].replace("2.0", "9.0"), *lines[k + 1 :]]) + "\n")
    out = tmp_path / "out"
    r = run_fosusp("campaign", "run", bad, "--out", out, "--quiet")
    assert r.returncode == 2, r.stderr
    where = f"{bad}:{k + 2}: duplicate key 'velocity' (first on line {k + 1})"
    assert r.stderr.splitlines() == [f"fosusp campaign: {where}; a mapping takes each key once"]
    assert not out.exists()


def test_the_campaign_bar_ends_exactly_at_its_total_and_never_goes_past_it() -> None:
    """Road seconds summed as floating-point deltas over a campaign ended a few ulp past the
    total: tqdm warned "clamping frac to range [0, 1]" and showed a negative time left."""
    import io
    import warnings
    from unittest.mock import create_autospec

    from fosusp_bringup import campaign_cmd
    from fosusp_bringup.operator_stop import OperatorStop
    from fosusp_bringup.session import BenchSession, RunProgress, RunRecord
    from fosusp_core.campaign import CampaignRun
    from fosusp_core.contract import RunState
    from tqdm import tqdm

    roads = [5.0, 9.0, 0.1, 2.3, 7.7, 0.3, 3.3, 1.1] * 2  # durations whose sums do not round evenly

    def session(duration: float) -> BenchSession:
        bench = create_autospec(BenchSession, instance=True)

        def run(spec: object, *, run_id: str, manifest: object, on_progress: object) -> RunRecord:
            for k in range(8):  # the progress a run reports, ending at its planned duration
                t = duration * k / 7
                on_progress(RunProgress(run_id, RunState.FINISHED if k == 7 else RunState.RUNNING, t, duration))
            record = create_autospec(RunRecord, instance=True)
            record.outcome, record.reason, record.bag, record.wall_time = "finished", "", Path("bag"), 0.1
            return record

        bench.run.side_effect = run
        return bench

    bar = tqdm(total=sum(roads), file=io.StringIO(), mininterval=0)
    seen: list[float] = []
    done = 0.0
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # tqdm's clamping warning fails the test
        for road in roads:
            spec = {"road": {"duration": road}}
            run = CampaignRun("r", "fo_isd", "preset:fo_isd", "class_c", 20.0, 0, None, spec, duration=road)
            bench = session(road)
            operator = OperatorStop(announce=print)  # no Ctrl-C: it never stops a run
            progress = campaign_cmd._Progress(bar=bar, bars=False, of=len(roads))
            outcome = campaign_cmd._one_run(bench, run, {}, progress, operator=operator, base=done)
            assert outcome[0] == "finished" and bench.run.call_count == 1
            done += road
            seen.append(bar.n)
            assert bar.n <= bar.total
        bar.close()
    assert bar.n == bar.total  # exactly
    assert seen == sorted(seen) and seen[0] == pytest.approx(roads[0])


def test_a_run_the_operator_stopped_moves_the_campaign_bar_by_what_it_played() -> None:
    """Ctrl-C at 3 s of an 8 s road: the bar stays at the 3 s played (and the ramp to rest), not 8."""
    import io
    from unittest.mock import create_autospec

    from fosusp_bringup import campaign_cmd
    from fosusp_bringup.operator_stop import OperatorStop
    from fosusp_bringup.session import BenchSession, RunProgress, RunRecord
    from fosusp_core.campaign import CampaignRun
    from fosusp_core.contract import RunState
    from tqdm import tqdm

    bench = create_autospec(BenchSession, instance=True)

    def run(spec: object, *, run_id: str, manifest: object, on_progress: object) -> RunRecord:
        for t in (0.0, 1.0, 2.0, 3.0):  # stopped at 3 s: it ramps to rest there and ends
            on_progress(RunProgress(run_id, RunState.RUNNING, t, 8.0))
        record = create_autospec(RunRecord, instance=True)
        record.outcome, record.reason, record.bag, record.wall_time = "finished", "stopped", Path("bag"), 0.1
        return record

    bench.run.side_effect = run
    bar = tqdm(total=12.0, file=io.StringIO(), mininterval=0)
    operator = OperatorStop(announce=print)
    operator.requested = True  # the operator's Ctrl-C came during the run
    spec = {"road": {"duration": 8.0}}
    road = CampaignRun("r", "fo_isd", "preset:fo_isd", "class_c", 20.0, 0, None, spec, duration=8.0)
    progress = campaign_cmd._Progress(bar=bar, bars=False, of=2)
    campaign_cmd._one_run(bench, road, {}, progress, operator=operator, base=4.0)
    assert bar.n == pytest.approx(7.0)  # 4 s before it and its 3 s, not its whole 8 s
    bar.close()


def test_the_runs_bar_shows_its_samples_beside_its_bench_time(capsys: pytest.CaptureFixture[str]) -> None:
    import io
    import time
    from unittest.mock import create_autospec

    from fosusp_bringup import campaign_cmd
    from fosusp_bringup.operator_stop import OperatorStop
    from fosusp_bringup.session import BenchSession, RunProgress, RunRecord
    from fosusp_core.campaign import CampaignRun
    from fosusp_core.contract import RunState
    from tqdm import tqdm

    bench = create_autospec(BenchSession, instance=True)

    def run(spec: object, *, run_id: str, manifest: object, on_progress: object) -> RunRecord:
        for t, samples in ((0.5, None), (1.0, None), (1.5, 1450), (1.9, 1900)):
            time.sleep(0.15)  # past tqdm's refresh interval (the first restarts the bar; tqdm may skip one)
            on_progress(RunProgress(run_id, RunState.RUNNING, t, 2.0, samples=samples, planned=2000))
        record = create_autospec(RunRecord, instance=True)
        record.outcome, record.reason, record.bag, record.wall_time = "finished", "", Path("bag"), 0.5
        return record

    bench.run.side_effect = run
    bar = tqdm(total=2.0, file=io.StringIO(), mininterval=0)
    spec = {"road": {"duration": 2.0}}
    road = CampaignRun("r", "fo_isd", "preset:fo_isd", "class_c", 20.0, 0, None, spec, duration=2.0)
    progress = campaign_cmd._Progress(bar=bar, bars=True, of=1)
    campaign_cmd._one_run(bench, road, {}, progress, operator=OperatorStop(announce=print))
    bar.close()
    err = capsys.readouterr().err
    assert "1.0/2.0 s bench time, samples not reported yet [" in err
    assert "1.9/2.0 s bench time, 1900/2000 samples [" in err


def test_a_bad_value_is_named_by_its_file_and_line(tmp_path: Path) -> None:
    p = tmp_path / "c.yaml"
    p.write_text(
        "name: c\nsuspensions: {a: preset:passive}\nroad: {class: C, duration: 4.0}\nspeeds:\n  - 10.0\n  - 0.0\n"
    )
    with pytest.raises(CampaignError) as e:
        load_campaign(p)
    assert str(e.value) == f"{p}:6: speeds[1] = 0 is not allowed: must be > 0 m/s"
    p.write_text("name: c\nsuspensions:\n  a: preset:passive\nroad: {class: Z, duration: 4.0}\nspeeds: [10.0]\n")
    with pytest.raises(CampaignError) as e:  # the actuator's own check of the run spec
        load_campaign(p)
    assert str(e.value).startswith(f"{p}:4: road.class = 'Z' is not allowed: must be one of A, B")


def test_relative_paths_are_read_from_the_campaign_files_folder(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    (tmp_path / "sus").mkdir()
    (tmp_path / "camps").mkdir()
    (tmp_path / "sus" / "p.yaml").write_text((ROOT / "config/suspensions/passive.yaml").read_text())
    p = tmp_path / "camps" / "c.yaml"
    bench = "bench: {nodes: {actuator: {bench: lab.yaml}}}\n"
    p.write_text(
        f"name: c\nsuspensions: {{a: ../sus/p.yaml}}\nroad: {{class: C, duration: 4.0}}\nspeeds: [10.0]\n{bench}"
    )
    monkeypatch.chdir(tmp_path / "sus")
    c = load_campaign(Path("..") / "camps" / "c.yaml")
    assert c.suspensions == {"a": str(tmp_path / "sus" / "p.yaml")}
    assert c.bench == {"nodes": {"actuator": {"bench": str(tmp_path / "camps" / "lab.yaml")}}}
    p.write_text(p.read_text().replace("../sus/p.yaml", "p.yaml"))
    with pytest.raises(CampaignError, match=r"c.yaml:2: unknown suspension a: no file .*camps/p.yaml \(relative paths"):
        load_campaign(p)


def test_a_campaign_file_given_through_a_parent_folder_names_its_folder_without_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    """``fosusp campaign run ../camps/c.yaml``: where relative paths are read from is said as the folder."""
    (tmp_path / "camps").mkdir()
    (tmp_path / "repo").mkdir()
    path = tmp_path / "camps" / "c.yaml"
    path.write_text("name: c\nsuspensions: {a: missing.yaml}\nroad: {class: C, duration: 4.0}\nspeeds: [20.0]\n")
    monkeypatch.chdir(tmp_path / "repo")
    with pytest.raises(CampaignError) as err:
        load_campaign("../camps/c.yaml")
    where = tmp_path / "camps"
    assert f"no file {where / 'missing.yaml'} (relative paths are read from {where})" in str(err.value)
    assert "/../" not in str(err.value)
