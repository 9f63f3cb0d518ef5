"""The time-domain passivity observer (fosusp_core.passivity_observer): energy counting, delay, trips."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.actuation import ActuatorLimits, plan_run
from fosusp_core.errors import ParameterError
from fosusp_core.passivity_observer import ObserverConfig, observe, observer_start, observer_step
from fosusp_core.quarter_car import fo_isd
from fosusp_core.road import band_limited, iso_road

from fosusp_core import hil, offline_loop

FS = 1000.0


def _stream(cfg: ObserverConfig, f: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, list[bool]]:
    state = observer_start(cfg)
    run, win, trips = [], [], []
    for fk, vk in zip(f, v):
        out, state = observer_step(cfg, state, force=float(fk), velocity=float(vk))
        run.append(out.delivered_run)
        win.append(out.delivered_window)
        trips.append(out.tripped)
    return np.array(run), np.array(win), trips


def test_streaming_and_whole_record_give_the_same_energies() -> None:
    rng = np.random.default_rng(4)
    f, v = rng.standard_normal(3000) * 50.0, rng.standard_normal(3000) * 0.1
    cfg = ObserverConfig(fs=FS, energy_limit=0.05, window=0.25, delay=0.007)
    run, win, trips = _stream(cfg, f, v)
    trace = observe(cfg, f, v)
    np.testing.assert_allclose(run, trace.delivered_run, atol=1e-12)
    np.testing.assert_allclose(win, trace.delivered_window, atol=1e-12)
    first = trips.index(True) if True in trips else -1
    assert first == trace.tripped_at


def test_a_damper_only_absorbs_and_never_trips() -> None:
    t = np.arange(20000) / FS
    v = 0.2 * np.sin(2 * np.pi * 1.5 * t)
    cfg = ObserverConfig(fs=FS, energy_limit=1e-6)
    trace = observe(cfg, 1000.0 * v, v)
    assert trace.tripped_at == -1
    # 1000 N s/m at 0.2 m/s amplitude: c v0^2 / 2 = 20 W on average.
    assert trace.delivered_run[-1] == pytest.approx(-20.0 * t[-1], rel=1e-3)


def test_a_negative_damper_trips_once_it_has_delivered_the_limit() -> None:
    v = np.full(5000, 0.1)
    cfg = ObserverConfig(fs=FS, energy_limit=0.4995, window=10.0)
    # -100 N s/m at 0.1 m/s delivers 1 mJ a sample: 0.5 J once sample 499 is in.
    trace = observe(cfg, -100.0 * v, v)
    assert trace.tripped_at == 499
    _, _, trips = _stream(cfg, -100.0 * v[:600], v[:600])
    assert trips.index(True) == 499 and all(trips[499:])  # it stays tripped


def test_the_window_sees_a_burst_that_the_run_total_hides() -> None:
    v = np.full(6000, 0.1)
    f = np.where(np.arange(6000) < 5000, 100.0 * v, -300.0 * v)  # 5 s absorbing 1 W, then delivering 3 W
    cfg = ObserverConfig(fs=FS, energy_limit=1.0, window=0.5)
    trace = observe(cfg, f, v)
    assert trace.delivered_run[5500] < 0  # the run as a whole has still absorbed
    assert 5000 < trace.tripped_at < 5500  # but 1 J went out within half a second


def test_the_delay_pairs_each_force_with_the_velocity_it_acts_on() -> None:
    t = np.arange(4000) / FS
    v = np.sin(2 * np.pi * 2.5 * t)  # period 400 samples
    f = np.roll(v, -200)  # f[k] = v[k + 200] = -v[k]: delivering if paired at once, absorbing 200 samples later
    f[-200:] = 0.0
    late = observe(ObserverConfig(fs=FS, energy_limit=1e9, delay=0.2), f, v)
    prompt = observe(ObserverConfig(fs=FS, energy_limit=1e9, delay=0.0), f, v)
    assert late.delivered_run[-1] < -1.0 < 1.0 < prompt.delivered_run[-1]


def test_the_emulated_fo_isd_with_150_ms_trips_before_the_ride_grows() -> None:
    car = fo_isd()
    limits = ActuatorLimits(stroke=0.1, velocity=1.2, acceleration=150.0, stop_time=0.5)
    road = band_limited(iso_road("C", 20.0, 6.0, fs=FS, seed=1), 25.0)
    z = plan_run(road.z, FS, limits, ramp_in=1.0, ramp_out=1.0).z
    servo = hil.ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=0.001)
    fine = offline_loop.sampled_loop(car, z, FS, actuator=servo, drive=hil.DriveDynamics(delay=0.001))
    late = offline_loop.sampled_loop(car, z, FS, actuator=servo, drive=hil.DriveDynamics(delay=0.15))
    ok = observe(ObserverConfig(fs=FS, energy_limit=1.0, delay=0.001), fine.force, fine.true[:, 3])
    bad = observe(ObserverConfig(fs=FS, energy_limit=1.0, delay=0.15), late.force, late.true[:, 3])
    assert ok.tripped_at == -1
    assert bad.tripped_at > 0
    peak = np.abs(fine.true[:, 1]).max()
    grown = np.flatnonzero(np.abs(late.true[:, 1]) > 2 * peak)
    assert grown.size and bad.tripped_at < grown[0]


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"fs": 0.0, "energy_limit": 1.0}, "observer fs"),
        ({"fs": FS, "energy_limit": 0.0}, "energy_limit"),
        ({"fs": FS, "energy_limit": float("nan")}, "energy_limit"),
        ({"fs": FS, "energy_limit": 1.0, "window": -1.0}, "observer window"),
        ({"fs": FS, "energy_limit": 1.0, "delay": 0.0015}, "whole number of sample periods"),
    ],
)
def test_bad_settings_are_refused_with_the_value(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        ObserverConfig(**kwargs)


def test_records_of_different_lengths_are_refused() -> None:
    with pytest.raises(ParameterError, match="equal length"):
        observe(ObserverConfig(fs=FS, energy_limit=1.0), np.zeros(3), np.zeros(4))


def test_the_settings_are_given_by_name() -> None:
    with pytest.raises(TypeError):
        ObserverConfig(FS, 1.0)  # type: ignore[misc]
