"""Parameter studies: study files, points, hashing, caching, executors and the paper's findings.

The last part runs the shipped studies of config/studies (paper Section 3) and checks the
qualitative findings listed in docs/PHYSICS.md §8 against our model. Findings are derived, not tuned;
of the ones listed, these hold with our model and are tested:

- lower k and c lower the body acceleration and raise the working space (everywhere on the grid);
- the tyre load is lowest inside k 15,000-55,000 N/m, c 1,500-2,500 N s/m;
- the body acceleration is lowest near b = 20 kg and lower than without inertance up to 45 kg;
  the tyre load rises linearly with b;
- R1 is the most sensitive resistor, with a sharp deterioration in 1-10 ohm;
- R3 is the least sensitive resistor around its Table 1 value.

What does not hold, reported rather than tested: the body acceleration is lower than at b = 0
only up to 46 kg, not the whole 0-50 kg (at 50 kg it is 0.9 % higher); over the full 0.01-1000
ohm range R3 changes the body acceleration (30 %) and tyre load (14 %) more than R2 does (4 %,
9 %), because a small R3 shorts the fractional capacitor, so "R3 least sensitive" holds near
its Table 1 value, not over the whole range; and over that full range R2 moves the working
space slightly more (34 %) than R1 (31 %).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import pytest
from fosusp_core.errors import ParameterError, UnknownKeyError, YamlError
from fosusp_core.executors import InProcessExecutor, ProcessPool
from fosusp_core.parameter_paths import apply_parameters, known_parameters, parameter_value
from fosusp_core.quarter_car import INDICES, fo_isd, peak_gains
from fosusp_core.result_stores import CsvStore, MemoryStore, ParquetStore, store_for
from fosusp_core.simulate import rms_exact
from fosusp_core.study import Grid, Random, Study, study_hash
from fosusp_core.study_parse import load_study, study_from_dict
from fosusp_core.sweep import evaluate_point, run_study

ROOT = Path(__file__).resolve().parents[2]
STUDIES = ROOT / "config" / "studies"
T = TypeVar("T")
R = TypeVar("R")


def _study(**over: Any) -> Study:
    d: dict[str, Any] = {
        "name": "t",
        "base": "fo_isd",
        "road": {"class": "C", "speed": 20.0},
        "parameters": {"k": {"lo": 30000.0, "hi": 60000.0, "num": 4}, "c": {"lo": 500.0, "hi": 2000.0, "num": 3}},
    }
    d.update(over)
    return study_from_dict(d)


# ---------------------------------------------------------------------------- parameters
def test_known_parameters_are_dotted_paths_into_the_suspension() -> None:
    names = known_parameters(fo_isd())
    for n in ("k", "c", "ms", "inerter.b", "network.R1", "network.R2", "network.R3", "network.Ca", "network.a"):
        assert n in names
    assert {"network.Lb", "network.b", "network.Ca.order", "road.speed"} <= set(names)


def test_apply_parameters_sets_the_named_element_and_nothing_else() -> None:
    car = fo_isd()
    new = apply_parameters(car, {"network.a": 0.5, "network.b": 0.7, "network.R1": 10.0, "inerter.b": 30.0, "k": 4e4})
    assert parameter_value(new, "network.Ca.order") == 0.5
    assert parameter_value(new, "network.Lb.order") == 0.7
    assert parameter_value(new, "network.R1") == 10.0
    assert new.inerter is not None and new.inerter.b == 30.0 and new.k == 4e4
    for n in ("network.R2", "network.R3", "network.Ca", "network.Lb", "c", "ms"):
        assert parameter_value(new, n) == parameter_value(car, n)
    assert car.k == 53_100.0  # the base is untouched


def test_grids_lists_and_product_order() -> None:
    s = study_from_dict(
        {
            "base": "fo_isd",
            "parameters": {
                "network.R1": {"lo": 0.01, "hi": 1000.0, "num": 6, "scale": "log"},
                "inerter.b": {"values": [0.0, 20.0]},
            },
        }
    )
    pts = s.points()
    assert pts.shape == (6, 2) and len(pts) == 12
    r1 = pts.values[:, 0]
    assert r1[0] == 0.01 and r1[-1] == 1000.0  # ends exact despite logspace rounding
    np.testing.assert_allclose(np.unique(r1), np.logspace(-2, 3, 6), rtol=1e-12)
    assert pts.values[:4, 1].tolist() == [0.0, 20.0, 0.0, 20.0]  # the first parameter is outermost


def test_random_draws_are_seeded_and_tolerances_relative_to_nominal() -> None:
    d = {
        "base": "fo_isd",
        "samples": 500,
        "seed": 3,
        "parameters": {
            "network.R1": {"random": "uniform", "tol": 0.01},
            "network.Ca": {"random": "normal", "tol": 0.05},
        },
    }
    a, b = study_from_dict(d).points(), study_from_dict(d).points()
    assert np.array_equal(a.values, b.values) and a.keys == b.keys
    c = study_from_dict({**d, "seed": 4}).points()
    assert not np.array_equal(a.values, c.values)
    r1, ca = a.values[:, 0], a.values[:, 1]
    assert 4.69 * 0.99 <= r1.min() and r1.max() <= 4.69 * 1.01
    assert abs(ca.mean() - 0.08) < 0.0005 and ca.std() == pytest.approx(0.08 * 0.05 / 3, rel=0.1)
    spec = study_from_dict(d).parameters[0]
    assert isinstance(spec, Random) and spec.describe() == "uniform +-1 %"


def test_more_samples_or_another_parameter_keep_the_earlier_draws() -> None:
    d: dict[str, Any] = {
        "base": "fo_isd",
        "samples": 50,
        "seed": 9,
        "parameters": {"network.R1": {"random": "uniform", "tol": 0.05}},
    }
    few = study_from_dict(d).points().values[:, 0]
    more = study_from_dict({**d, "samples": 80}).points().values[:, 0]
    assert np.array_equal(more[:50], few)
    d2 = {**d, "parameters": {"network.R2": {"random": "normal", "tol": 0.05}, **d["parameters"]}}
    pts = study_from_dict(d2).points()
    assert np.array_equal(pts.values[:, 1], few)


def test_importing_the_study_modules_pulls_in_no_optional_dependency() -> None:
    import subprocess
    import sys

    code = (
        "import sys, fosusp_core.sweep, fosusp_core.study, fosusp_core.study_parse, fosusp_core.result_stores\n"
        "import fosusp_core.parameter_paths, fosusp_core.design, fosusp_core.executors\n"
        "print(sorted(m for m in ('dask', 'distributed', 'pyarrow', 'yaml', 'matplotlib', 'tqdm') if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_random_with_a_grid_uses_common_draws() -> None:
    s = study_from_dict(
        {
            "base": "fo_isd",
            "samples": 5,
            "parameters": {"k": {"values": [4e4, 5e4]}, "network.R1": {"random": "uniform", "lo": 1.0, "hi": 9.0}},
        }
    )
    pts = s.points()
    assert pts.shape == (2, 5)
    assert np.array_equal(pts.values[:5, 1], pts.values[5:, 1])


# ---------------------------------------------------------------------------- bad study files
@pytest.mark.parametrize(
    ("change", "kind", "words"),
    [
        (
            {"parameters": {"network.R4": {"lo": 1.0, "hi": 2.0, "num": 3}}},
            UnknownKeyError,
            ["network.R4", "network.R1"],
        ),
        ({"parameters": {"k": {"lo": 5e4, "hi": 5e4, "num": 3}}}, ParameterError, ["parameters.k", "empty"]),
        ({"parameters": {"k": {"lo": 6e4, "hi": 5e4, "num": 3}}}, ParameterError, ["parameters.k", "empty"]),
        (
            {"parameters": {"network.R1": {"lo": 0.0, "hi": 10.0, "num": 3, "scale": "log"}}},
            ParameterError,
            ["parameters.network.R1.lo", "> 0", "log"],
        ),
        (
            {"parameters": {"network.R1": {"lo": -1.0, "hi": 10.0, "num": 3, "scale": "log"}}},
            ParameterError,
            ["> 0"],
        ),
        ({"objectives": ["rms_fast"]}, UnknownKeyError, ["rms_fast", "rms_exact", "peaks"]),
        ({"parameters": {"k": {"lo": 1e4, "hi": 5e4, "num": 1}}}, ParameterError, ["num", ">= 2"]),
        ({"parameters": {"k": {"lo": 1e4, "hi": 5e4}}}, ParameterError, ["num", "optimize"]),
        ({"parameters": {"k": {"values": []}}}, ParameterError, ["values"]),
        (
            {"parameters": {"k": {"random": "uniform"}}, "samples": 4},
            ParameterError,
            ["parameters.k.tol = null", "a relative tolerance", "or lo and hi"],
        ),
        ({"road": {"class": "D"}, "parameters": {"k": {"lo": 1e4, "num": 3}}}, ParameterError, ["k.hi", "with lo"]),
        ({"parameters": {"network.a": {"lo": 0.5, "hi": 2.5, "num": 3}}}, ParameterError, ["network.a", "(0, 2)"]),
        ({"parameters": {"k": {"random": "uniform", "lo": 1e4, "hi": 5e4}}}, ParameterError, ["samples"]),
        ({"road": {"class": "Z"}}, ParameterError, ["road class"]),
        ({"colour": "red"}, UnknownKeyError, ["colour"]),
        ({"parameters": {"k": {"values": [1e4, 1e4]}}}, ParameterError, ["distinct"]),
        (
            {"parameters": {"network.a": {"values": [0.5]}, "network.Ca.order": {"values": [0.6]}}},
            ParameterError,
            ["network.Ca.order", "network.a", "same element"],
        ),
    ],
)
def test_bad_studies_get_one_clear_line(change: dict[str, Any], kind: type, words: list[str]) -> None:
    with pytest.raises(kind) as info:
        _study(**change)
    msg = str(info.value)
    assert "\n" not in msg
    for w in words:
        assert w in msg, msg


def test_every_shipped_study_file_loads() -> None:
    files = sorted(STUDIES.glob("*.yaml"))
    assert len(files) >= 9
    for f in files:
        purpose = (
            "optimize" if f.stem.startswith("pareto") else "tolerance" if f.stem.startswith("tolerance") else "sweep"
        )
        s = load_study(f, purpose=purpose)  # type: ignore[arg-type]
        assert s.name == f.stem and s.parameters


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("base: fo_isd\nparameters: {k: [\n", [":3: invalid YAML: expected the node content"]),
        ("base: fo_isd\nseed: 1\nseed: 2\n", [":3: duplicate key 'seed' (first on line 2)"]),
        ("base: fo_isd\nseed: 017\n", [":2: seed = 017 is 15 in YAML 1.1 but 17 in YAML 1.2"]),
        ("", [": empty file, expected a mapping of study settings"]),
        ("- base\n", [":1: expected a mapping of study settings (base, road, parameters, objectives), got a list"]),
    ],
    ids=["syntax", "duplicate-key", "octal", "empty", "list"],
)
def test_load_study_reports_yaml_errors_in_one_line(tmp_path: Path, text: str, words: list[str]) -> None:
    p = tmp_path / "bad.yaml"
    p.write_text(text)
    with pytest.raises(YamlError) as info:
        load_study(p)
    assert "\n" not in str(info.value) and str(info.value).startswith(str(p))
    for w in words:
        assert w in str(info.value), str(info.value)


def test_a_base_suspension_file_is_read_by_the_same_loader(tmp_path: Path) -> None:
    (tmp_path / "car.yaml").write_text("preset: fo_isd\nk: 30000.0\nc: 1e3\n")
    s = load_study_text(tmp_path, "base: car.yaml\nparameters: {}\n")
    assert s.base_car().k == 30000.0 and s.base_car().c == 1000.0  # 1e3 is a number
    (tmp_path / "car.yaml").write_text("preset: fo_isd\nk: 30000.0\nk: 1.0\n")
    with pytest.raises(YamlError, match=r"car.yaml:3: duplicate key 'k' \(first on line 2\)"):
        load_study_text(tmp_path, "base: car.yaml\nparameters: {}\n")


def test_a_number_in_quotes_is_text_not_a_number(tmp_path: Path) -> None:
    with pytest.raises(ParameterError, match="a number"):
        load_study_text(tmp_path, "base: fo_isd\nparameters:\n  k: {lo: '1e4', hi: 5e4, num: 3}\n")
    s = load_study_text(tmp_path, "base: fo_isd\nparameters:\n  k: {lo: 1e4, hi: 5E4, num: 3}\n")
    assert s.points().values[:, 0].tolist() == [10000.0, 30000.0, 50000.0]


def load_study_text(folder: Path, text: str) -> Study:
    p = folder / "study.yaml"
    p.write_text(text)
    return load_study(p)


# ---------------------------------------------------------------------------- evaluation, hashing
def test_point_results_equal_the_core_functions() -> None:
    s = _study(objectives=["rms_exact", {"name": "peaks", "indices": ["body_acc"]}])
    res = run_study(s, executor=InProcessExecutor())
    i = 5
    k, c = float(res.column("k")[i]), float(res.column("c")[i])
    car = fo_isd().with_(k=k, c=c)
    r = rms_exact(car, "C", 20.0)
    for idx in INDICES:
        assert res.column(f"{idx}_rms")[i] == r[idx]
    pk = peak_gains(car)["body_acc"]
    assert res.column("body_acc_lf_gain")[i] == pk.lf_gain and res.column("body_acc_hf_hz")[i] == pk.hf_hz
    assert "working_space_lf_gain" not in res.table.columns


def test_road_speed_can_be_a_parameter() -> None:
    s = study_from_dict({"base": "passive", "parameters": {"road.speed": {"values": [10.0, 30.0]}}})
    res = run_study(s, executor=InProcessExecutor())
    assert res.column("body_acc_rms")[1] == rms_exact(s.base_car(), "C", 30.0).body_acc


def test_study_hash_covers_physics_not_ranges() -> None:
    h = study_hash(_study())
    assert h == study_hash(_study(parameters={"k": {"lo": 1e4, "hi": 2e4, "num": 9}}))
    assert h != study_hash(_study(road={"class": "C", "speed": 30.0}))
    assert h != study_hash(_study(objectives=["peaks"]))
    assert h != study_hash(_study(base={"preset": "fo_isd", "ms": 700.0}))
    assert h == study_hash(_study(base={"preset": "fo_isd", "name": "renamed"}))


# ---------------------------------------------------------------------------- caching, resuming
def test_a_finer_grid_reuses_the_points_it_shares(tmp_path: Path) -> None:
    store = ParquetStore(tmp_path / "r.parquet")
    coarse = _study(parameters={"k": {"lo": 30000.0, "hi": 60000.0, "num": 4}})
    fine = _study(parameters={"k": {"lo": 30000.0, "hi": 60000.0, "num": 7}})
    assert run_study(coarse, executor=InProcessExecutor(), store=store).n_computed == 4
    again = run_study(fine, executor=InProcessExecutor(), store=store)
    assert (again.n_cached, again.n_computed) == (4, 3)
    assert run_study(fine, executor=InProcessExecutor(), store=store).n_computed == 0


@pytest.mark.parametrize("suffix", [".parquet", ".csv"])
def test_stores_round_trip_bit_for_bit(tmp_path: Path, suffix: str) -> None:
    s = _study()
    mem = run_study(s, executor=InProcessExecutor())
    store = store_for(tmp_path / f"r{suffix}")
    assert isinstance(store, ParquetStore if suffix == ".parquet" else CsvStore)
    run_study(s, executor=InProcessExecutor(), store=store)
    back = run_study(s, executor=InProcessExecutor(), store=store)
    assert back.n_computed == 0
    for name, col in mem.table.columns.items():
        assert np.array_equal(np.asarray(back.column(name)), np.asarray(col)), name


class _Interrupting:
    """Runs chunks in-process and raises KeyboardInterrupt after ``after`` of them (a Ctrl-C)."""

    def __init__(self, after: int) -> None:
        self.after = after

    @property
    def name(self) -> str:
        return "interrupting"

    @property
    def workers(self) -> int:
        return 1

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        for i, item in enumerate(items):
            if i == self.after:
                raise KeyboardInterrupt
            yield i, fn(item)

    def close(self) -> None:
        return None


def test_an_interrupted_study_keeps_finished_chunks_and_resumes(tmp_path: Path) -> None:
    s = _study(parameters={"k": {"lo": 20000.0, "hi": 70000.0, "num": 10}, "c": {"lo": 500.0, "hi": 2500.0, "num": 5}})
    store = ParquetStore(tmp_path / "r.parquet")
    with pytest.raises(KeyboardInterrupt):
        run_study(s, executor=_Interrupting(after=3), store=store, chunk_size=7, flush_seconds=1e9)
    saved = store.load()
    assert saved is not None and len(saved) == 21  # three chunks of 7, saved on the way out
    rest = run_study(s, executor=InProcessExecutor(), store=store, chunk_size=7)
    assert (rest.n_cached, rest.n_computed) == (21, 29)
    full = run_study(s, executor=InProcessExecutor())
    assert np.array_equal(rest.column("body_acc_rms"), full.column("body_acc_rms"))
    assert len(set(rest.column("point_key"))) == 50


class _Duplicating(InProcessExecutor):
    """Reports every chunk twice, as a resubmitted task might."""

    def map_unordered(self, fn: Callable[[T], R], items: Sequence[T]) -> Iterator[tuple[int, R]]:
        for i, item in enumerate(items):
            out = fn(item)
            yield i, out
            yield i, out


def test_a_chunk_reported_twice_is_kept_once() -> None:
    s = _study()
    store = MemoryStore()
    res = run_study(s, executor=_Duplicating(), store=store, chunk_size=5)
    assert len(res.table) == 12 and sorted(res.column("point").tolist()) == list(range(12))


def test_process_pool_gives_identical_results() -> None:
    s = _study(parameters={"k": {"lo": 20000.0, "hi": 70000.0, "num": 12}, "c": {"lo": 500.0, "hi": 2500.0, "num": 10}})
    ref = run_study(s, executor=InProcessExecutor(), chunk_size=120)
    with ProcessPool(2) as pool:
        got = run_study(s, executor=pool, chunk_size=9)
    for name, col in ref.table.columns.items():
        assert np.array_equal(np.asarray(got.column(name)), np.asarray(col)), name


def test_time_domain_objectives_when_the_simulator_has_them() -> None:
    from fosusp_core import simulate

    s = study_from_dict(
        {
            "base": "fo_isd",
            "objectives": [{"name": "bump_ptp", "indices": ["body_acc"]}, {"name": "rms_time", "duration": 20.0}],
        }
    )
    got = evaluate_point(s)
    assert got["body_acc_ptp"] == simulate.bump_ptp(fo_isd()).body_acc
    assert got["body_acc_rms_time"] > 0 and set(got) == {"body_acc_ptp"} | {f"{i}_rms_time" for i in INDICES}


# ---------------------------------------------------------------------------- the paper's findings
@pytest.fixture(scope="module")
def paper() -> dict[str, Any]:
    out: dict[str, Any] = {}
    with ProcessPool(2) as pool:
        for stem in ("k_c_grid", "inertance_b", "resistor_R1", "resistor_R2", "resistor_R3"):
            s = load_study(STUDIES / f"{stem}.yaml")
            out[stem] = (s, run_study(s, executor=pool))
    return out


def test_lower_k_and_c_lower_body_acceleration_but_raise_working_space(paper: dict[str, Any]) -> None:
    _, res = paper["k_c_grid"]
    acc, ws = res.grid("body_acc_rms"), res.grid("working_space_rms")  # axis 0: k, axis 1: c
    assert np.all(np.diff(acc, axis=0) > 0) and np.all(np.diff(acc, axis=1) > 0)
    assert np.all(np.diff(ws, axis=0) < 0) and np.all(np.diff(ws, axis=1) < 0)


def test_tyre_load_lowest_for_k_15000_55000_and_c_1500_2500(paper: dict[str, Any]) -> None:
    _, res = paper["k_c_grid"]
    tyre = res.grid("tyre_load_rms")
    i, j = np.unravel_index(int(np.argmin(tyre)), tyre.shape)
    k, c = res.grid("k")[i, j], res.grid("c")[i, j]
    assert 15_000 <= k <= 55_000 and 1_500 <= c <= 2_500
    # An interior minimum, not the edge of a grid that happens to end inside the box.
    assert 0 < i < tyre.shape[0] - 1 and 0 < j < tyre.shape[1] - 1


def test_inertance_helps_body_acceleration_and_tyre_load_rises_linearly(paper: dict[str, Any]) -> None:
    _, res = paper["inertance_b"]
    b, acc, tyre = res.column("inerter.b"), res.column("body_acc_rms"), res.column("tyre_load_rms")
    assert 15.0 <= b[int(np.argmin(acc))] <= 25.0  # minimum near 20 kg
    helps = (b > 0) & (b <= 45.0)
    assert np.all(acc[helps] < acc[0])
    assert np.all(np.diff(tyre) > 0)
    fit = np.polyval(np.polyfit(b, tyre, 1), b)
    r2 = 1 - np.sum((tyre - fit) ** 2) / np.sum((tyre - tyre.mean()) ** 2)
    assert r2 > 0.999


def _relative_range(study: Study, res: Any, col: str, lo: float = 0.0, hi: float = math.inf) -> float:
    """(max - min) / baseline of one index over the swept resistor values in [lo, hi] ohm."""
    r = np.asarray(res.column(study.names()[0]))
    y = np.asarray(res.column(col))[(r >= lo) & (r <= hi)]
    return float((y.max() - y.min()) / evaluate_point(study)[col])


def _elasticity(name: str, col: str) -> float:
    """d ln(index) / d ln(R) at Table 1, by central differences (+-0.1 %)."""
    s = load_study(STUDIES / "inertance_b.yaml")
    base = parameter_value(s.base_car(), name)
    up = evaluate_point(s, {name: base * 1.001})[col]
    down = evaluate_point(s, {name: base * 0.999})[col]
    return (math.log(up) - math.log(down)) / (math.log(1.001) - math.log(0.999))


def test_r1_is_the_most_sensitive_resistor_with_a_sharp_deterioration_in_1_10_ohm(paper: dict[str, Any]) -> None:
    res = {r: paper[f"resistor_{r}"] for r in ("R1", "R2", "R3")}
    rng = {r: {c: _relative_range(*res[r], c) for c in ("body_acc_rms", "tyre_load_rms")} for r in res}
    for col in ("body_acc_rms", "tyre_load_rms"):
        assert rng["R1"][col] > 2 * max(rng["R2"][col], rng["R3"][col]), (col, rng)
    for col in (f"{i}_rms" for i in INDICES):
        e = {r: abs(_elasticity(f"network.{r}", col)) for r in ("R1", "R2", "R3")}
        assert e["R1"] > max(e["R2"], e["R3"]), (col, e)
    band = {r: _relative_range(*res[r], "body_acc_rms", 1.0, 10.0) for r in res}
    assert band["R1"] > 0.15 and band["R1"] > max(band["R2"], band["R3"]), band


def test_r3_is_the_least_sensitive_resistor_around_table_1() -> None:
    for col in (f"{i}_rms" for i in INDICES):
        e = {r: abs(_elasticity(f"network.{r}", col)) for r in ("R1", "R2", "R3")}
        assert e["R3"] < min(e["R1"], e["R2"]), (col, e)


def test_grid_helper_matches_grid_values() -> None:
    s = load_study(STUDIES / "ca_order.yaml")
    p = s.parameters[0]
    assert isinstance(p, Grid) and p.values()[0] == 0.04 and p.values()[-1] == 0.12


def test_a_study_says_which_road_it_runs_on_and_which_of_it_is_the_default() -> None:
    grid = {"k": {"lo": 4e4, "hi": 6e4, "num": 3}}
    given = study_from_dict({"base": "fo_isd", "road": {"class": "B", "speed": 15.0}, "parameters": grid})
    assert given.road_text() == "ISO 8608 Class B road at 15 m/s" and given.road_meta()["defaults"] == []
    none = study_from_dict({"base": "fo_isd", "parameters": grid})
    assert none.road_text() == "ISO 8608 Class C road at 20 m/s (the default class and speed: the study gives no road:)"
    speed = study_from_dict({"base": "fo_isd", "road": {"class": "D"}, "parameters": grid})
    assert speed.road_text().endswith("(the default speed: the study gives no road.speed)")
    assert speed.road_meta() == {"class": "D", "speed_m_s": 20.0, "defaults": ["speed"]}
    varied = study_from_dict({"base": "fo_isd", "parameters": {"road.speed": {"values": [10.0, 30.0]}}})
    assert varied.road_text().startswith("ISO 8608 Class C road at the points' road.speed (the default class")


def test_a_tolerance_study_parameter_that_is_not_a_draw_is_named_as_given_with_the_forms_allowed() -> None:
    from fosusp_core.errors import ParameterError
    from fosusp_core.study import TOLERANCE_DRAW
    from fosusp_core.study_parse import study_from_dict

    for given, said in (({"lo": 1e4, "hi": 8e4, "num": 3, "scale": "log"}, "grid 10000..80000, 3 points (log)"),):
        with pytest.raises(ParameterError) as err:
            study_from_dict({"base": "fo_isd", "samples": 16, "parameters": {"k": given}}, purpose="tolerance")
        assert str(err.value) == f"parameters.k = {said!r} is not allowed: must be {TOLERANCE_DRAW}"
    assert "{random: uniform, tol: 0.01} for +-1 %" in TOLERANCE_DRAW and "fosusp sweep" in TOLERANCE_DRAW
