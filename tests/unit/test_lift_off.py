"""Tyre lift-off: a dynamic tyre load above the static wheel load is flagged, with time and size."""

from __future__ import annotations

import json
import math
import subprocess
from pathlib import Path

import numpy as np
import pytest
from cli_inprocess import run_fosusp  # tests/cli_inprocess.py
from fosusp_bringup.evaluate import Bump, Scenario, evaluate, lift_off_line, result_json
from fosusp_bringup.simulate_cmd import format_table
from fosusp_core.errors import ParameterError
from fosusp_core.quarter_car import GRAVITY, fo_isd, passive_reference, preset
from fosusp_core.simulate import BUMP_LEAD_IN, bump_ptp, bump_response, lift_off

ROOT = Path(__file__).resolve().parents[2]
PAPER_BUMP = Bump(height=0.05, length=0.3, speed=10.0)
GENTLE_BUMP = Bump(height=0.01, length=0.3, speed=10.0)


def test_static_wheel_load_is_the_weight_on_the_tyre() -> None:
    car = fo_isd()
    assert car.static_wheel_load == pytest.approx((675.0 + 62.5) * 9.80665, rel=1e-12)
    assert 7200.0 < car.static_wheel_load < 7260.0
    assert GRAVITY == pytest.approx(9.80665)


def test_lift_off_of_a_hand_made_record() -> None:
    t = np.arange(6) * 0.01
    load = np.array([0.0, 500.0, 1100.0, 1300.0, 900.0, 1050.0])
    r = lift_off(t, load, 1000.0)
    assert r.lifts
    assert r.time == pytest.approx(0.02)
    assert r.exceedance == pytest.approx(300.0)
    assert r.time_off == pytest.approx(0.03)  # three samples above, 10 ms each
    stays = lift_off(t, load, 2000.0)
    assert not stays.lifts and stays.time is None and stays.time_off == 0.0
    assert stays.exceedance == pytest.approx(-700.0)


def test_only_the_unloading_side_lifts_the_tyre() -> None:
    # kt (zu - zr) < 0 presses the tyre harder onto the road: never a lift-off however large
    t = np.arange(4) * 0.01
    assert not lift_off(t, [0.0, -20_000.0, -5_000.0, 0.0], 1000.0).lifts


@pytest.mark.parametrize(
    ("t", "load", "static"),
    [([0.0, 0.1], [0.0, 1.0], 0.0), ([0.0, 0.1], [0.0, 1.0], float("nan")), ([0.0, 0.1], [0.0], 1.0),
     ([0.0, 0.1], [0.0, float("inf")], 1.0)],
)  # fmt: skip
def test_bad_records_are_refused(t: list[float], load: list[float], static: float) -> None:
    with pytest.raises(ParameterError):
        lift_off(t, load, static)


@pytest.mark.parametrize("name", ["fo_isd", "passive"])
def test_the_papers_bump_lifts_the_tyre_off(name: str) -> None:
    car = preset(name)
    b = PAPER_BUMP
    history = bump_response(car, height=b.height, length=b.length, speed=b.speed)
    r = lift_off(history.t, history.tyre_load, car.static_wheel_load)
    assert history.ptp().tyre_load > 2.5 * car.static_wheel_load  # 21.3 kN against 7.2 kN
    assert r.lifts and r.time is not None
    # on the bump itself (it lasts L / v = 30 ms from BUMP_LEAD_IN), where the wheel is thrown up
    assert BUMP_LEAD_IN < r.time < BUMP_LEAD_IN + b.length / b.speed + 0.05
    assert 500.0 < r.exceedance < 2000.0
    # the exact (FFT) response of the same bump agrees on the size
    exact = bump_response(car, height=b.height, length=b.length, speed=b.speed, method="fft")
    assert r.exceedance == pytest.approx(float(exact.tyre_load.max()) - car.static_wheel_load, rel=0.03)
    # the record bump_ptp takes its numbers from is the same
    assert bump_ptp(car, height=b.height, length=b.length, speed=b.speed) == history.ptp()


def test_a_gentle_bump_is_not_flagged() -> None:
    res = evaluate(fo_isd(), Scenario(speeds=(20.0,), bump=GENTLE_BUMP))
    assert res.lift_off is not None and not res.lift_off.lifts
    assert lift_off_line(res.lift_off) == ""
    assert "lift-off" not in format_table(Scenario(speeds=(20.0,), bump=GENTLE_BUMP), [res])
    j = result_json(res)["bump_lift_off"]
    assert j["lifts"] is False and j["first_time_s"] is None and j["max_exceedance_N"] < 0


def test_evaluate_table_and_json_carry_the_papers_lift_off() -> None:
    study = Scenario(speeds=(20.0,), bump=PAPER_BUMP)
    res = evaluate(passive_reference(), study)
    lift = res.lift_off
    assert lift is not None and lift.lifts and lift.time is not None
    j = result_json(res)["bump_lift_off"]
    assert j["lifts"] is True
    assert j["static_wheel_load_N"] == pytest.approx(passive_reference().static_wheel_load)
    assert j["first_time_s"] == pytest.approx(lift.time)
    assert j["first_time_after_start_s"] == pytest.approx(lift.time - BUMP_LEAD_IN)
    assert j["max_exceedance_N"] == pytest.approx(lift.exceedance)
    warnings = [line for line in format_table(study, [res]).splitlines() if line.startswith("warning:")]
    assert len(warnings) == 1
    assert f"{lift.time - BUMP_LEAD_IN:.3f} s" in warnings[0]
    assert f"by up to {lift.exceedance:.0f} N" in warnings[0]


def test_fosusp_simulate_warns_and_its_json_says_when_and_how_much() -> None:
    def run(*args: str) -> subprocess.CompletedProcess[str]:
        return run_fosusp("simulate", "--preset", "fo_isd", "--speeds", "20", *args)

    table = run()
    assert table.returncode == 0, table.stderr
    lines = [line for line in table.stdout.splitlines() if "lift-off" in line]
    assert len(lines) == 1 and lines[0].startswith("warning: FO-ISD: tyre lift-off 0.0")
    js = run("--json")
    assert js.returncode == 0, js.stderr
    lift = json.loads(js.stdout)["suspensions"][0]["bump_lift_off"]
    assert lift["lifts"] is True and 0.0 < lift["first_time_after_start_s"] < 0.08
    assert lift["max_exceedance_N"] > 500.0
    assert "lift-off" in js.stderr  # a JSON reader on a terminal still sees the warning
    gentle = run("--bump-height", "0.01")
    assert gentle.returncode == 0 and "lift-off" not in gentle.stdout + gentle.stderr


def test_a_random_road_that_lifts_the_tyre_is_warned_per_speed() -> None:
    """Class H at 30 m/s: an RMS tyre load of 6.5 x the static load is no result of the linear model."""
    rough = run_fosusp("simulate", "--preset", "passive", "--road-class", "H", "--speeds", "30", "--json")
    assert rough.returncode == 0, rough.stderr
    res = json.loads(rough.stdout)["suspensions"][0]
    sigma, static = res["rms"][0]["tyre_load_rms_N"], res["bump_lift_off"]["static_wheel_load_N"]
    assert sigma > 6 * static
    (road,) = res["road_lift_off"]
    # P(F > static) for a zero-mean Gaussian F of RMS sigma
    share = 0.5 * math.erfc(static / (sigma * math.sqrt(2.0)))
    assert road["speed_m_s"] == 30.0 and road["time_share"] == pytest.approx(share) and 0.4 < share < 0.5
    lines = [ln for ln in rough.stderr.splitlines() if "Class H at 30 m/s" in ln]
    assert len(lines) == 1 and "would leave the road 44 % of the time" in lines[0]
    smooth = run_fosusp("simulate", "--preset", "passive", "--road-class", "C", "--speeds", "30", "--json")
    assert json.loads(smooth.stdout)["suspensions"][0]["road_lift_off"] == []
    assert "of the time" not in smooth.stderr
