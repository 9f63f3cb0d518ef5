"""``--resume`` against a campaign folder whose index is written by hand: what it keeps, when it refuses."""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

import pytest
import yaml
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.campaign_resume import ResumeError, differences, plan_resume, recorded_identity
from fosusp_core.campaign import Campaign, load_campaign

ROOT = Path(__file__).resolve().parents[2]
BENCH = ROOT / "config" / "bench_sim.yaml"


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def _strut(tmp_path: Path) -> Path:
    """The suspension file of the campaign of :func:`_files` (the passive strut's)."""
    strut = tmp_path / "strut.yaml"
    if not strut.exists():
        strut.write_text((ROOT / "config" / "suspensions" / "passive.yaml").read_text())
    return strut


def _files(tmp_path: Path, *, seed: int = 11, speeds: tuple[float, ...] = (10.0, 20.0)) -> Path:
    """A campaign of the strut of :func:`_strut` on one Class C road, as a file in ``tmp_path``."""
    _strut(tmp_path)
    spec = {
        "name": "c",
        "suspensions": {"strut": "strut.yaml"},
        "road": {"type": "iso8608", "class": "C", "duration": 5.0, "seed": seed},
        "band_limit": 15.0,
        "speeds": list(speeds),
        "bench": {"nodes": {"sim_rig": {"circuit_timeout": 2.0}}},
    }
    path = tmp_path / "c.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def _entry(road: dict[str, Any], strut: Path, *, status: str = "completed", with_spec: bool = True) -> dict[str, Any]:
    """A run's index entry as ``fosusp campaign run`` writes it (``with_spec=False``: as it did before
    it kept the run spec and the bench overrides)."""
    entry: dict[str, Any] = {
        "status": status,
        "suspension": "strut",
        "speed": road["speed"],
        "manifest": {
            "suspension": {"name": "strut", "spec": str(strut), "yaml": strut.read_text(), "sha256": _sha(strut)},
            "bench_config_sha256": _sha(BENCH),
            "speed": road["speed"],
            "road_seed": road["seed"],
            "extra": {"campaign": "c", "repetition": 0, "road": road},
        },
    }
    if with_spec:
        entry["run_spec"] = {"road": road, "band_limit": 15.0}
        entry["bench_overrides"] = {"nodes": {"sim_rig": {"circuit_timeout": 2.0}}}
    return entry


def _road(speed: float, seed: int = 11) -> dict[str, Any]:
    return {"type": "iso8608", "class": "C", "duration": 5.0, "seed": seed, "speed": speed}


def _index(**entries: dict[str, Any]) -> dict[str, Any]:
    return {"name": "c", "runs": entries}


def _plan(index: dict[str, Any], campaign: Campaign, tmp_path: Path, bench: Path = BENCH) -> Any:
    return plan_resume(
        index,
        campaign,
        bench_sha=_sha(bench),
        campaign_file=tmp_path / "c.yaml",
        bench_config=bench,
        index_path=tmp_path / "out" / "campaign.json",
    )


def test_an_unchanged_campaign_keeps_its_completed_runs_and_reruns_the_failed(tmp_path: Path) -> None:
    campaign = load_campaign(_files(tmp_path))
    strut = _strut(tmp_path)
    index = _index(strut_v10_r0=_entry(_road(10.0), strut), strut_v20_r0=_entry(_road(20.0), strut))
    index["runs"]["strut_v20_r0"]["status"] = "failed"
    plan = _plan(index, campaign, tmp_path)
    assert plan.kept == ("strut_v10_r0",)
    assert list(plan.runs) == ["strut_v10_r0", "strut_v20_r0"] and plan.not_planned == {}


def test_a_changed_seed_is_refused_with_the_runs_the_key_and_what_to_do(tmp_path: Path) -> None:
    strut = _strut(tmp_path)
    index = _index(strut_v10_r0=_entry(_road(10.0), strut), strut_v20_r0=_entry(_road(20.0), strut))
    campaign = load_campaign(_files(tmp_path, seed=12, speeds=(10.0, 20.0, 30.0)))
    with pytest.raises(ResumeError) as e:
        _plan(index, campaign, tmp_path)
    assert str(e.value) == (
        f"{tmp_path / 'out' / 'campaign.json'}: 2 completed runs (strut_v10_r0, strut_v20_r0) differ from what "
        f"{tmp_path / 'c.yaml'} plans now: road.seed 11 recorded, 12 now; run the changed campaign into another "
        f"--out, or restore {tmp_path / 'c.yaml'}"
    )


def test_a_failed_run_is_not_compared_it_is_played_again(tmp_path: Path) -> None:
    strut = _strut(tmp_path)
    index = _index(strut_v10_r0=_entry(_road(10.0), strut, status="stopped"))
    plan = _plan(index, load_campaign(_files(tmp_path, seed=12)), tmp_path)
    assert plan.kept == () and list(plan.runs) == ["strut_v10_r0"]


def test_a_changed_suspension_file_is_refused_naming_the_file(tmp_path: Path) -> None:
    campaign = load_campaign(_files(tmp_path))
    strut = _strut(tmp_path)
    index = _index(strut_v10_r0=_entry(_road(10.0), strut))
    was = _sha(strut)
    strut.write_text(strut.read_text().replace("k: 49000.0", "k: 52000.0"))
    with pytest.raises(ResumeError) as e:
        _plan(index, campaign, tmp_path)
    message = str(e.value)
    assert f"suspension strut sha256:{was[:12]} recorded, sha256:{_sha(strut)[:12]} now" in message
    assert message.endswith(f"or restore {strut}") and "1 completed run (strut_v10_r0) differs" in message
    # The same text again (a file moved or rewritten unchanged) is the same strut.
    strut.write_text(strut.read_text().replace("k: 52000.0", "k: 49000.0"))
    assert _plan(index, campaign, tmp_path).kept == ("strut_v10_r0",)


def test_a_preset_for_a_file_and_a_changed_bench_are_refused(tmp_path: Path) -> None:
    campaign = load_campaign(_files(tmp_path))
    strut = _strut(tmp_path)
    entry = _entry(_road(10.0), strut)
    entry["manifest"]["suspension"] = {"name": "strut", "spec": "preset:passive"}
    with pytest.raises(ResumeError, match=r"suspension strut 'preset:passive' recorded, sha256:\w{12} now"):
        _plan(_index(strut_v10_r0=entry), campaign, tmp_path)
    other = tmp_path / "bench.yaml"
    other.write_text(BENCH.read_text() + "\n# another bench\n")
    index = _index(strut_v10_r0=_entry(_road(10.0), strut))
    with pytest.raises(ResumeError) as e:
        _plan(index, campaign, tmp_path, bench=other)
    assert f"bench config sha256:{_sha(BENCH)[:12]} recorded, sha256:{_sha(other)[:12]} now" in str(e.value)
    assert str(e.value).endswith(f"or restore {other}")


def test_changed_bench_overrides_and_band_limit_are_refused(tmp_path: Path) -> None:
    strut = _strut(tmp_path)
    campaign = load_campaign(_files(tmp_path))
    entry = _entry(_road(10.0), strut)
    entry["bench_overrides"] = {"nodes": {"sim_rig": {"circuit_timeout": 3.0}}}
    entry["run_spec"]["band_limit"] = 20.0
    diffs = differences(recorded_identity(entry), recorded_identity(_entry(_road(10.0), strut)))
    assert diffs == [("band_limit", 20.0, 15.0), ("bench.nodes.sim_rig.circuit_timeout", 3.0, 2.0)]
    with pytest.raises(
        ResumeError, match=r"band_limit 20.0 recorded, 15.0 now; bench\.nodes\.sim_rig\.circuit_timeout"
    ):
        _plan(_index(strut_v10_r0=entry), campaign, tmp_path)


def test_an_index_without_run_specs_is_compared_on_its_manifests_road(tmp_path: Path) -> None:
    strut = _strut(tmp_path)
    old = _entry(_road(10.0), strut, with_spec=False)
    assert set(recorded_identity(old)) == {"run_spec", "suspension", "bench_config_sha256"}
    plan = _plan(_index(strut_v10_r0=old), load_campaign(_files(tmp_path)), tmp_path)
    assert plan.kept == ("strut_v10_r0",)
    with pytest.raises(ResumeError, match=r"road\.seed 11 recorded, 12 now"):
        _plan(_index(strut_v10_r0=old), load_campaign(_files(tmp_path, seed=12)), tmp_path)


def test_runs_no_longer_planned_are_set_aside_and_come_back_when_planned_again(tmp_path: Path) -> None:
    strut = _strut(tmp_path)
    index = _index(strut_v10_r0=_entry(_road(10.0), strut), strut_v20_r0=_entry(_road(20.0), strut))
    plan = _plan(index, load_campaign(_files(tmp_path, speeds=(10.0,))), tmp_path)
    assert list(plan.runs) == ["strut_v10_r0"] and list(plan.not_planned) == ["strut_v20_r0"]
    back = _plan(
        {"name": "c", "runs": plan.runs, "not_planned": plan.not_planned}, load_campaign(_files(tmp_path)), tmp_path
    )
    assert back.kept == ("strut_v10_r0", "strut_v20_r0") and back.not_planned == {}
    # Set aside, it is still what it was: planned again otherwise, it is refused like any other.
    with pytest.raises(ResumeError, match=r"\(strut_v20_r0\) differs"):
        _plan(
            {"name": "c", "runs": {}, "not_planned": plan.not_planned},
            load_campaign(_files(tmp_path, seed=12)),
            tmp_path,
        )


def test_the_command_refuses_before_writing_anything(tmp_path: Path) -> None:
    """Through ``fosusp campaign run --resume``: exit 2, one line, the index and the folder as they were."""
    path = _files(tmp_path)
    strut = _strut(tmp_path)
    out = tmp_path / "out"
    (out / "bags" / "strut_v10_r0").mkdir(parents=True)
    index = {"name": "c", "runs": {"strut_v10_r0": _entry(_road(10.0), strut)}}
    (out / "campaign.json").write_text(json.dumps(index, indent=1))
    before = (out / "campaign.json").read_bytes()
    strut.write_text(strut.read_text().replace("c: 2900.0", "c: 3100.0"))
    r = run_fosusp("campaign", "run", path, "--resume", "--out", out, "--quiet", "--no-report")
    assert r.returncode == 2, r.stderr
    assert r.stdout == "" and len(r.stderr.splitlines()) == 1, r.stderr
    assert r.stderr.startswith(f"fosusp campaign: {out / 'campaign.json'}: 1 completed run (strut_v10_r0) differs")
    assert (out / "campaign.json").read_bytes() == before
    assert sorted(p.name for p in out.rglob("*")) == ["bags", "campaign.json", "strut_v10_r0"]


def test_the_command_sets_aside_runs_it_no_longer_plans(tmp_path: Path) -> None:
    """Every planned run completed, one recorded run not planned now: nothing to play (no graph),
    the run moved to not_planned with a warning, exit 0."""
    path = _files(tmp_path, speeds=(10.0,))
    strut = _strut(tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    runs = {"strut_v10_r0": _entry(_road(10.0), strut), "strut_v20_r0": _entry(_road(20.0), strut)}
    (out / "campaign.json").write_text(json.dumps({"name": "c", "runs": runs}))
    r = run_fosusp("campaign", "run", path, "--resume", "--out", out, "--quiet", "--no-report")
    assert r.returncode == 0, r.stderr
    assert "fosusp campaign: resuming c: 1 of 1 runs completed, 0 to run" in r.stdout.splitlines()
    assert "c: 1/1 runs completed, 0 failed, 0 stopped;" in r.stdout
    assert r.stderr.splitlines() == [
        f"fosusp campaign: warning: 1 recorded run (strut_v20_r0) is not in {path} now: kept under not_planned "
        f"in {out / 'campaign.json'}, with its bag, and left out of the report"
    ]
    index = json.loads((out / "campaign.json").read_text())
    assert list(index["runs"]) == ["strut_v10_r0"] and list(index["not_planned"]) == ["strut_v20_r0"]
    assert index["planned"] == ["strut_v10_r0"]


def test_a_drive_file_edited_since_its_runs_is_refused(tmp_path: Path) -> None:
    """The campaign pins its drive by SHA-256 when it is loaded, so the runs of the old drive are
    not pooled with those of the new one."""
    drive = tmp_path / "pg.csv"
    drive.write_text("0.000,0.0\n0.001,0.001\n0.002,0.0\n")
    spec = yaml.safe_load(_files(tmp_path).read_text())
    del spec["road"], spec["speeds"]
    spec["roads"] = {"pg": {"type": "file", "path": "pg.csv", "speed": 20.0}}
    (tmp_path / "c.yaml").write_text(yaml.safe_dump(spec))
    (run,) = load_campaign(tmp_path / "c.yaml").runs
    was = _sha(drive)
    assert run.spec["road"] == {"type": "file", "path": str(drive), "speed": 20.0, "sha256": was}
    entry = _entry({**run.spec["road"], "seed": None}, _strut(tmp_path))
    entry["run_spec"] = run.spec
    index = _index(**{run.run_id: entry})
    assert _plan(index, load_campaign(tmp_path / "c.yaml"), tmp_path).kept == (run.run_id,)
    drive.write_text("0.000,0.0\n0.001,0.002\n0.002,0.0\n")
    with pytest.raises(ResumeError) as e:
        _plan(index, load_campaign(tmp_path / "c.yaml"), tmp_path)
    assert f"drive file {drive} sha256:{was[:12]} recorded, sha256:{_sha(drive)[:12]} now" in str(e.value)
    assert str(e.value).endswith(f"run the changed campaign into another --out, or restore {drive}"), str(e.value)


def test_a_drive_that_is_not_the_sha256_the_campaign_names_is_refused_at_its_line(tmp_path: Path) -> None:
    from fosusp_core.campaign import CampaignError

    (tmp_path / "pg.csv").write_text("0.000,0.0\n0.001,0.001\n")
    (tmp_path / "c.yaml").write_text(
        f"name: c\nsuspensions: {{a: preset:passive}}\nroads:\n  pg:\n    type: file\n    path: pg.csv\n"
        f"    speed: 20.0\n    sha256: {'ab' * 32}\n"
    )
    with pytest.raises(CampaignError) as e:
        load_campaign(tmp_path / "c.yaml")
    assert str(e.value).startswith(f"{tmp_path / 'c.yaml'}:8: roads.pg.sha256: "), str(e.value)
    assert _sha(tmp_path / "pg.csv") in str(e.value) and "ab" * 32 in str(e.value)
