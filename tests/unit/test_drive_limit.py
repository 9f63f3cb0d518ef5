"""The drive's current limit: the element, and the simulated drive that steps it (fosusp_core.hil)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fosusp_core.actuation import ActuatorLimits, plan_run
from fosusp_core.current_forecast import clamped_share, forecast_clamps
from fosusp_core.drive_limit import (
    CurrentLimit,
    LimitState,
    limit_block,
    limit_since,
    limit_start,
    limit_step,
    limit_summary,
)
from fosusp_core.errors import ParameterError
from fosusp_core.model_gap import BenchLoop
from fosusp_core.quarter_car import fo_isd, passive_reference
from fosusp_core.road import band_limited, iso_road

from fosusp_core import hil, offline_loop

FS = 1000.0
LIMIT = CurrentLimit(limit=10.0)


def test_a_current_beyond_the_limit_is_clamped_to_it_with_its_sign_and_counted() -> None:
    state = limit_start()
    out = []
    for i in (12.5, -30.0, 10.0, -10.0, 3.0):
        v, state = limit_step(LIMIT, state, i)
        out.append(v)
    assert out == [10.0, -10.0, 10.0, -10.0, 3.0]
    assert (state.samples, state.clamps, state.peak) == (5, 2, 30.0)  # at the limit is not beyond it


def test_below_the_limit_nothing_changes_and_nothing_is_counted() -> None:
    i = np.linspace(-9.99, 9.99, 201)
    out, state = limit_block(LIMIT, limit_start(), i)
    np.testing.assert_array_equal(out, i)
    assert state.clamps == 0 and state.samples == 201 and state.peak == pytest.approx(9.99)


def test_a_block_counts_as_its_samples_one_by_one_and_carries_the_state_on() -> None:
    rng = np.random.default_rng(3)
    i = 12.0 * rng.standard_normal(500)
    one, s1 = [], LimitState(samples=7, clamps=2, peak=11.0)
    for v in i:
        w, s1 = limit_step(LIMIT, s1, float(v))
        one.append(w)
    block, s2 = limit_block(LIMIT, LimitState(samples=7, clamps=2, peak=11.0), i)
    np.testing.assert_array_equal(block, one)
    assert s1 == s2 and s2.clamps == 2 + int(np.count_nonzero(np.abs(i) > 10.0)) and s2.clamps > 2


def test_a_non_finite_current_is_passed_on_and_not_counted_and_no_limit_never_clamps() -> None:
    v, s = limit_step(LIMIT, limit_start(), math.nan)
    assert math.isnan(v) and (s.samples, s.clamps, s.peak) == (1, 0, 0.0)
    out, s = limit_block(CurrentLimit(limit=math.inf), limit_start(), [1e6, -1e9])
    assert out.tolist() == [1e6, -1e9] and s.clamps == 0
    assert limit_summary(CurrentLimit(limit=math.inf), s)["limit_A"] is None  # JSON has no inf


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, True])
def test_a_limit_that_is_no_positive_number_is_refused(bad: float) -> None:
    with pytest.raises(ParameterError, match="current limit"):
        CurrentLimit(limit=bad)


# ---------------------------------------------------------------------------- the simulated drive
def _road(duration: float = 4.0) -> np.ndarray:
    road = band_limited(iso_road("C", 20.0, duration, fs=FS, seed=2), 25.0)
    limits = ActuatorLimits(stroke=0.1, velocity=1.2, acceleration=150.0, stop_time=0.5)
    return plan_run(road.z, FS, limits, ramp_in=0.5, ramp_out=0.5).z


def _stepped(rig: hil.RigModel, car: object, z: np.ndarray) -> tuple[np.ndarray, np.ndarray, hil.RigState]:
    """Step the rig and the circuit model as the graph does; the currents asked and the forces applied."""
    circ = hil.circuit_model(car, FS)  # type: ignore[arg-type]
    state, xn = hil.rig_start(rig, float(z[0])), hil.circuit_start(circ)
    asked, force = [], []
    for k in range(z.size):
        y, state = hil.rig_output(rig, state, float(z[k]))
        out, xn = hil.circuit_step(circ, xn, float(y[3]))
        state = hil.rig_advance(rig, state, out.current)
        asked.append(out.current)
        force.append(state.force)
    return np.array(asked), np.array(force), state


def test_the_simulated_drive_clamps_at_its_limit_and_counts_every_clamp() -> None:
    car, z = fo_isd(), _road()
    peak = float(np.abs(offline_loop.sampled_loop(car, z, FS).current).max())
    rig = hil.rig_model(car, FS, current_limit=0.5 * peak, drive=hil.DriveDynamics(delay=0.002))
    asked, force, state = _stepped(rig, car, z)
    assert state.drive_limit.clamps == int(np.count_nonzero(np.abs(asked) > 0.5 * peak)) > 0
    assert state.drive_limit.samples == z.size and state.drive_limit.peak == pytest.approx(np.abs(asked).max())
    assert np.abs(force).max() == pytest.approx(rig.Kf * 0.5 * peak, rel=1e-12)  # the drive never exceeds it


def test_below_its_limit_the_simulated_drive_is_the_sampled_loop_exactly() -> None:
    car, z = fo_isd(), _road()
    loop = offline_loop.sampled_loop(car, z, FS)
    peak = float(np.abs(loop.current).max())
    asked, _, state = _stepped(hil.rig_model(car, FS, current_limit=1.01 * peak), car, z)
    np.testing.assert_allclose(asked, loop.current, rtol=0, atol=1e-9 * peak)
    assert state.drive_limit.clamps == 0 and state.drive_limit.peak == pytest.approx(peak, rel=1e-9)


SERVO = hil.ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=0.001)
"""The simulated rig's servo (config/bench_sim.yaml)."""


@pytest.mark.parametrize(("share", "more"), [(0.5, 0.15), (0.8, 0.10)])
def test_the_forecast_counts_the_clamps_of_the_stepped_rig_from_below(share: float, more: float) -> None:
    """The forecast (the unclamped loop) against the stepped, clamped rig on one run: the clamped
    strut moves more and asks more, so the rig counts at least the forecast's clamps, and not
    much more (the module notes of fosusp_core.current_forecast)."""
    car, z = fo_isd(), _road()
    drive = hil.DriveDynamics(delay=0.002)
    loop = BenchLoop(drive=drive)
    peak = forecast_clamps(car, z, FS, CurrentLimit(limit=math.inf), loop=loop, actuator=SERVO).peak
    limit = CurrentLimit(limit=share * peak)
    forecast = forecast_clamps(car, z, FS, limit, loop=loop, actuator=SERVO)
    rig = hil.rig_model(car, FS, actuator=SERVO, current_limit=limit.limit, drive=drive)
    _, _, state = _stepped(rig, car, z)
    counted = state.drive_limit.clamps
    assert forecast.samples == state.drive_limit.samples == z.size
    assert 0 < forecast.clamps <= counted <= (1 + more) * forecast.clamps, (forecast.clamps, counted)
    assert clamped_share(forecast) == forecast.clamps / z.size


def test_below_its_limit_the_forecast_is_the_stepped_rig() -> None:
    car, z = fo_isd(), _road()
    loop = BenchLoop(drive=hil.DriveDynamics(delay=0.002))
    forecast = forecast_clamps(car, z, FS, CurrentLimit(limit=math.inf), loop=loop, actuator=SERVO)
    rig = hil.rig_model(car, FS, actuator=SERVO, current_limit=1.01 * forecast.peak, drive=loop.drive)
    _, _, state = _stepped(rig, car, z)
    assert state.drive_limit.clamps == 0
    assert forecast.peak == pytest.approx(state.drive_limit.peak, rel=1e-9)


def test_a_built_network_and_a_passive_strut_are_forecast_to_ask_no_current() -> None:
    z = _road(2.0)
    tiny = CurrentLimit(limit=1e-9)
    built = forecast_clamps(fo_isd(), z, FS, tiny, loop=BenchLoop(electrical="built"))
    passive = forecast_clamps(passive_reference(), z, FS, tiny)
    assert built == passive == LimitState(samples=z.size, clamps=0, peak=0.0)
    assert forecast_clamps(fo_isd(), z, FS, tiny).clamps > 0  # the same road, emulated: it would


def test_a_built_network_commands_no_drive_so_it_takes_no_limit() -> None:
    with pytest.raises(ParameterError, match="current limit"):
        hil.rig_model(fo_isd(), FS, electrical="built", current_limit=10.0)
    rig = hil.rig_model(fo_isd(), FS, electrical="built")
    state = hil.rig_advance(rig, hil.rig_start(rig), 1e6)
    assert state.drive_limit == LimitState() and state.force == 0.0


def test_a_runs_share_of_a_limit_that_runs_on_is_what_it_added() -> None:
    start = LimitState(samples=100, clamps=3, peak=14.0)
    share = limit_since(start, LimitState(samples=160, clamps=8, peak=14.0))
    assert (share.samples, share.clamps) == (60, 5) and math.isnan(share.peak)  # its own largest is not known
    assert limit_summary(LIMIT, share) == {"limit_A": 10.0, "clamps": 5, "samples": 60, "peak_A": None}
    assert limit_since(start, LimitState(samples=160, clamps=8, peak=15.0)).peak == 15.0  # it grew: this run's
    assert limit_since(LimitState(), LimitState(samples=5, clamps=1, peak=11.0)).peak == 11.0  # the first run's
    again = LimitState(samples=20, clamps=1, peak=11.0)  # the output was started again since
    assert limit_since(start, again) == again
