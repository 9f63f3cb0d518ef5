"""Delay margins of an emulated network (fosusp_core.passivity), checked independently."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.inerter import MechatronicInerter, ke_from_motor
from fosusp_core.networks import admittance_at, paper_network
from fosusp_core.quarter_car import fo_isd, integer_isd, passive_reference
from fosusp_core.road import bump

from fosusp_core import hil, offline_loop, passivity

FS = 1000.0


def _onset_by_hand(tau: float) -> float:
    """First frequency [Hz] where c + Re{Ke Y e^(-jw tau)} < 0, Y straight from the element tree."""
    ke = ke_from_motor(0.010, 0.133041347, 0.133041347)  # 6988 N s/m per S, the paper's motor (docs/PHYSICS.md §2)
    f = np.arange(0.05, 50.0, 1e-4)
    w = 2 * np.pi * f
    damping = 1000.0 + np.real(ke * admittance_at(paper_network(), 1j * w) * np.exp(-1j * w * tau))
    return float(f[np.argmax(damping < 0)])


@pytest.mark.parametrize(("tau", "issue_hz"), [(0.150, 1.9), (0.050, 5.5)])
def test_the_non_passive_band_starts_where_an_independent_evaluation_says(tau: float, issue_hz: float) -> None:
    by_hand = _onset_by_hand(tau)
    assert by_hand == pytest.approx(issue_hz, rel=0.05)  # the issue's numbers
    bands = passivity.passivity_bands(fo_isd(), delay=tau, fs=FS)
    assert bands.nonpassive_from_hz is not None
    assert bands.nonpassive_from_hz == pytest.approx(by_hand, rel=0.10)
    # The module's damping really is negative just above the onset and not just below.
    f0 = bands.nonpassive_from_hz
    below, above = passivity.strut_damping(fo_isd(), [0.99 * f0, 1.01 * f0], delay=tau, fs=FS)
    assert below > 0 > above


def test_without_delay_the_strut_is_passive_and_only_the_hold_near_nyquist_is_not() -> None:
    bands = passivity.passivity_bands(fo_isd(), delay=0.0, fs=FS)
    assert bands.strut_bands == ()
    assert bands.nonpassive_from_hz is None
    # The zero-order hold's phase lag makes the network alone non-passive only close to fs/2.
    assert bands.network_nonpassive_from_hz is not None and bands.network_nonpassive_from_hz > 0.9 * FS / 2


def test_the_loop_factor_is_the_hold_the_delay_and_the_drive_lag() -> None:
    f = np.array([0.0, 100.0, FS / 2])
    lf = passivity.loop_factor(f, delay=0.0, fs=FS, drive_bandwidth=100.0)
    assert lf[0] == pytest.approx(1.0)
    assert abs(lf[1]) == pytest.approx(abs(np.sinc(100.0 / FS)) / math.sqrt(2), rel=1e-12)
    assert abs(passivity.loop_factor([FS / 2], fs=FS)[0]) == pytest.approx(2 / np.pi, rel=1e-12)
    delayed = passivity.loop_factor([10.0], delay=0.01, fs=FS)[0] / passivity.loop_factor([10.0], fs=FS)[0]
    assert np.angle(delayed) == pytest.approx(-2 * np.pi * 10.0 * 0.01)


@pytest.mark.parametrize("make_car", [fo_isd, integer_isd])
def test_the_largest_passive_delay_is_where_a_band_first_enters(make_car) -> None:  # type: ignore[no-untyped-def]
    car = make_car()
    margin = passivity.max_passive_delay(car, band=(0.5, 20.0), fs=FS)
    assert 0.005 < margin.delay < 0.05
    assert margin.at_hz is not None and 0.5 <= margin.at_hz <= 20.0
    f = np.linspace(0.5, 20.0, 20001)

    def worst(tau: float) -> float:
        return float(np.min(passivity.strut_damping(car, f, delay=tau, fs=FS)))

    # Independent bisection on tau over the band.
    lo, hi = 0.0, 0.2
    assert worst(lo) > 0 > worst(hi)
    for _ in range(40):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if worst(mid) >= 0 else (lo, mid)
    assert margin.delay == pytest.approx(lo, rel=1e-3)
    assert worst(0.995 * margin.delay) > 0 > worst(1.005 * margin.delay)


def _decays(car, delay_samples: int) -> tuple[float, float, float]:  # type: ignore[no-untyped-def]
    """Working-space RMS over the first and last 2 s of 20 s after a bump, and the peak [m]."""
    prof = bump(0.02, 0.3, 10.0, fs=FS, lead_in=0.5, duration=20.0)
    run = offline_loop.sampled_loop(car, prof.z, FS, drive=hil.DriveDynamics(delay=delay_samples / FS))
    ws = run.true[:, hil.RIG_OUTPUTS.index("working_space")]
    n = int(2 * FS)
    return float(np.sqrt(np.mean(ws[:n] ** 2))), float(np.sqrt(np.mean(ws[-n:] ** 2))), float(np.max(np.abs(ws)))


@pytest.mark.parametrize("make_car", [fo_isd, integer_isd])
def test_the_largest_stable_delay_is_confirmed_by_the_sampled_loop(make_car) -> None:  # type: ignore[no-untyped-def]
    car = make_car()
    s = passivity.max_stable_delay(car, fs=FS)
    assert not s.small_gain and not s.limited and s.unstable_from == s.samples + 1
    assert 0.010 < s.delay < 0.060
    assert passivity.emulated_loop(car, s.samples, FS).pole_radius() < 1.0
    assert passivity.emulated_loop(car, s.samples + 1, FS).pole_radius() >= 1.0
    early, late, peak = _decays(car, round(0.9 * s.samples))
    assert late < 1e-6 * early  # decaying
    assert peak < 0.05  # bounded: the bump is 20 mm
    early, late, grown = _decays(car, round(1.1 * s.samples))
    assert late > 1e3 * early  # growing
    assert grown > 20 * peak  # and far beyond the stable run's working space


def test_the_closed_loop_matrix_agrees_with_the_sampled_loop() -> None:
    car = fo_isd()
    cmd = np.cumsum(np.random.default_rng(3).standard_normal(3000)) * 1e-4
    for d, fc in ((0, 0.0), (9, 80.0)):
        ref = offline_loop.sampled_loop(car, cmd, FS, drive=hil.DriveDynamics(delay=d / FS, bandwidth=fc))
        loop = passivity.emulated_loop(car, d, FS, drive_bandwidth=fc)
        y, _ = loop.model.simulate(cmd, loop.start(float(cmd[0])))
        scale = np.max(np.abs(ref.true), axis=0)
        assert np.max(np.abs(y[:, : len(hil.RIG_OUTPUTS)] - ref.true) / scale) < 1e-8
        assert np.max(np.abs(y[:, -1] - ref.current)) < 1e-8 * np.max(np.abs(ref.current))


def test_above_the_dense_scan_the_coarse_steps_are_refined_to_the_sample() -> None:
    fs = 5000.0  # about 120 samples: beyond DENSE_SCAN, so the coarse steps and the bisection run
    car = integer_isd()
    s = passivity.max_stable_delay(car, fs=fs)
    assert s.samples > passivity.DENSE_SCAN
    assert passivity.emulated_loop(car, s.samples, fs).pole_radius() < 1.0
    assert passivity.emulated_loop(car, s.samples + 1, fs).pole_radius() >= 1.0
    assert s.delay == pytest.approx(passivity.max_stable_delay(car, fs=FS).delay, rel=0.1)


def test_a_drive_lag_costs_delay_margin() -> None:
    car = fo_isd()
    ideal = passivity.max_stable_delay(car, fs=FS)
    lagged = passivity.max_stable_delay(car, fs=FS, drive_bandwidth=50.0)
    assert lagged.delay < ideal.delay
    assert passivity.max_passive_delay(car, drive_bandwidth=50.0).delay < passivity.max_passive_delay(car).delay


def test_a_weak_network_is_stable_and_passive_at_any_delay() -> None:
    weak = fo_isd().with_(inerter=MechatronicInerter(b=10.0, network=paper_network(), Ke=50.0), name="weak")
    s = passivity.max_stable_delay(weak, fs=FS)
    assert s.small_gain and math.isinf(s.delay)
    m = passivity.emulation_margin(weak, delay=0.150, fs=FS)
    assert m.safe and m.nonpassive_from_hz is None and math.isinf(m.max_passive_delay) and m.pole_radius < 1
    assert "unlimited" in m.describe()
    data = m.as_dict()
    assert data["max_stable_delay_s"] is None and data["stable_at_any_delay"] is True


def test_the_summary_of_the_lab_delay_is_a_refusal_line_with_units() -> None:
    m = passivity.emulation_margin(fo_isd(), delay=0.150, fs=FS)
    assert not m.safe and m.pole_radius > 1.0
    assert m.delay_samples == 150 and m.stable_delay_ratio < 1
    line = m.describe()
    assert "\n" not in line
    assert line.startswith("loop delay 150.0 ms at 1000 Hz: strut not passive from 1.91 Hz;")
    assert f"largest stable delay {m.max_stable_delay * 1e3:.1f} ms" in line and line.endswith("not safe")
    data = json.loads(json.dumps(m.as_dict(), allow_nan=False))
    assert data["delay_s"] == 0.150 and data["safe"] is False
    assert data["nonpassive_from_hz"] == pytest.approx(m.nonpassive_from_hz)
    short = passivity.emulation_margin(fo_isd(), delay=0.005, fs=FS)
    assert short.safe and short.pole_radius < 1.0


@pytest.mark.parametrize(
    ("call", "name"),
    [
        (lambda: passivity.emulation_margin(fo_isd(), delay=-0.01), "delay"),
        (lambda: passivity.emulation_margin(fo_isd(), delay=5.0), "delay"),
        (lambda: passivity.emulation_margin(fo_isd(), delay=0.01, band=(20.0, 1.0)), "band"),
        (lambda: passivity.max_passive_delay(fo_isd(), band=(1.0, 600.0)), "band"),
        (lambda: passivity.passivity_bands(passive_reference(), delay=0.01), "suspension"),
        (lambda: passivity.emulated_loop(fo_isd(), -1), "delay_samples"),
        (lambda: passivity.loop_factor([1.0], fs=0.0), "fs (sample rate)"),
    ],
)
def test_bad_parameters_are_refused_by_name(call, name: str) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(ParameterError) as err:
        call()
    assert err.value.name == name
