"""Road inputs: ISO 8608 generators against their target PSD, bump, sweep, profile checks."""

from __future__ import annotations

import dataclasses
import itertools
import math
import re

import fosusp_core.road as road_module
import numpy as np
import pytest
from fosusp_core.errors import ParameterError, SampleError
from fosusp_core.metrics import octave_band_ratio, welch_psd
from fosusp_core.road import (
    ISO_METHODS,
    N0,
    N00,
    RoadProfile,
    bump,
    from_samples,
    iso_level,
    iso_road,
    road_psd,
    sine_sweep,
)
from scipy import signal

FS = 1000.0
SPEED = 20.0


def stationary_variance(road_class: str, speed: float, n00: float = N00) -> float:
    """beta^2 / (2 alpha) of the OU road, alpha = 2 pi n00 v, beta = 2 pi n0 sqrt(Gd v / 2)."""
    alpha = 2 * math.pi * n00 * speed
    beta = 2 * math.pi * N0 * math.sqrt(iso_level(road_class) * speed / 2)
    return beta**2 / (2 * alpha)


# ---------------------------------------------------------------------------- PSD acceptance
@pytest.mark.parametrize("method", ISO_METHODS)
def test_psd_matches_target_per_octave_band(method: str) -> None:
    """Acceptance: Welch PSD within 10 % of road_psd per octave band over 0.5..15 Hz at 20 m/s."""
    p = iso_road("C", SPEED, 1200.0, fs=FS, seed=7, method=method)
    f, pxx = welch_psd(p.z, p.fs, nperseg=2**14)
    centres, ratios = octave_band_ratio(f, pxx, lambda g: road_psd(g, "C", SPEED), 0.5, 15.0)
    assert centres.size == 5
    np.testing.assert_array_less(np.abs(ratios - 1.0), 0.10, err_msg=f"{method}: band ratios {ratios}")


def test_doubled_level_fails_the_acceptance_check() -> None:
    # The check must be able to fail: the two-sided white-noise reading of the paper's formula
    # doubles the PSD, and that has to be caught.
    p = iso_road("C", SPEED, 600.0, seed=3)
    f, pxx = welch_psd(np.sqrt(2.0) * p.z, FS, nperseg=2**14)
    _, ratios = octave_band_ratio(f, pxx, lambda g: road_psd(g, "C", SPEED), 0.5, 15.0)
    assert np.all(np.abs(ratios - 2.0) < 0.2)


def test_psd_at_other_speed_and_class() -> None:
    p = iso_road("E", 10.0, 1200.0, seed=11)
    f, pxx = welch_psd(p.z, FS, nperseg=2**14)
    _, ratios = octave_band_ratio(f, pxx, lambda g: road_psd(g, "E", 10.0), 0.5, 15.0)
    np.testing.assert_array_less(np.abs(ratios - 1.0), 0.10)


# ---------------------------------------------------------------------------- filtered white noise
def test_filtered_white_noise_variance_is_stationary_value() -> None:
    p = iso_road("C", SPEED, 3600.0, seed=5)
    expected = stationary_variance("C", SPEED)
    assert np.var(p.z) == pytest.approx(expected, rel=0.05)
    # Stationary from the first sample: the first and second halves agree as well.
    half = p.z.size // 2
    assert np.var(p.z[:half]) == pytest.approx(expected, rel=0.08)


def test_filtered_white_noise_variance_over_many_seeds() -> None:
    expected = stationary_variance("B", 30.0)
    first = np.array([iso_road("B", 30.0, 0.002, seed=s).z[0] for s in range(4000)])
    # The very first sample is drawn from the stationary law, not from zero.
    assert np.var(first) == pytest.approx(expected, rel=0.08)


def test_filtered_white_noise_autocorrelation_is_exponential() -> None:
    p = iso_road("C", SPEED, 3600.0, seed=9)
    alpha = 2 * math.pi * N00 * SPEED
    z = p.z - p.z.mean()
    var = np.mean(z * z)
    for lag_s in (0.001, 0.25, 0.5):
        k = round(lag_s * FS)
        rho = np.mean(z[:-k] * z[k:]) / var
        assert rho == pytest.approx(math.exp(-alpha * lag_s), abs=0.03)


@pytest.mark.parametrize(("method", "duration", "rel"), [("ifft", 600.0, 0.02), ("harmonic", 3600.0, 0.04)])
def test_spectral_methods_have_target_variance(method: str, duration: float, rel: float) -> None:
    # ifft: the record is exactly one period, so its variance is the sum of the bin powers.
    # harmonic: cosines slower than the record add less than their share, hence the long record.
    p = iso_road("C", SPEED, duration, seed=2, method=method)
    assert np.var(p.z) == pytest.approx(stationary_variance("C", SPEED), rel=rel)


def test_n00_sets_the_low_frequency_plateau() -> None:
    p = iso_road("C", SPEED, 1200.0, seed=4, n00=0.05)
    f, pxx = welch_psd(p.z, FS, nperseg=2**15)
    _, ratios = octave_band_ratio(f, pxx, lambda g: road_psd(g, "C", SPEED, n00=0.05), 0.25, 4.0)
    np.testing.assert_array_less(np.abs(ratios - 1.0), 0.10)
    assert np.var(p.z) == pytest.approx(stationary_variance("C", SPEED, 0.05), rel=0.06)


def test_cosine_sum_matches_direct_evaluation_across_blocks_and_chunks() -> None:
    rng = np.random.default_rng(0)
    m = 40
    freq = rng.uniform(0.01, 400.0, m)
    amp = rng.uniform(0.0, 1.0, m)
    phase = rng.uniform(0.0, 2 * np.pi, m)
    n = road_module._HARMONIC_BLOCK * road_module._HARMONIC_CHUNK + 3 * road_module._HARMONIC_BLOCK + 17  # ragged ends
    t = np.arange(n) / FS
    direct = np.zeros(n)
    for fi, ai, pi in zip(freq, amp, phase):
        direct += ai * np.cos(2 * np.pi * fi * t + pi)
    np.testing.assert_allclose(road_module._cosine_sum(n, FS, freq, amp, phase), direct, rtol=0, atol=1e-9)


# ---------------------------------------------------------------------------- seeds, classes
@pytest.mark.parametrize("method", ISO_METHODS)
def test_seeded_reproducibility(method: str) -> None:
    a = iso_road("C", SPEED, 20.0, seed=42, method=method)
    b = iso_road("C", SPEED, 20.0, seed=42, method=method)
    c = iso_road("C", SPEED, 20.0, seed=43, method=method)
    np.testing.assert_array_equal(a.z, b.z)
    assert not np.allclose(a.z, c.z)
    assert a.seed == 42
    assert a.method == method


@pytest.mark.parametrize("method", ISO_METHODS)
def test_class_d_has_four_times_the_psd_of_class_c(method: str) -> None:
    c = iso_road("C", SPEED, 100.0, seed=1, method=method)
    d = iso_road("D", SPEED, 100.0, seed=1, method=method)
    # Same seed, same random draws: the class only scales the amplitude by sqrt(4).
    np.testing.assert_allclose(d.z, 2.0 * c.z, rtol=1e-12, atol=1e-15)
    f, pc = welch_psd(c.z, FS)
    _, pd = welch_psd(d.z, FS)
    band = (f > 0.5) & (f < 15.0)
    np.testing.assert_allclose(pd[band] / pc[band], 4.0, rtol=1e-9)


def test_classes_are_ordered() -> None:
    f = np.array([1.0, 5.0])
    levels = [road_psd(f, c, SPEED) for c in "ABCDEFGH"]
    for lo, hi in itertools.pairwise(levels):
        np.testing.assert_allclose(hi / lo, 4.0)
    assert iso_level("c") == pytest.approx(256e-6)


def test_samples_and_time_axis() -> None:
    p = iso_road("A", 5.0, 2.5, fs=200.0)
    assert len(p) == 500
    np.testing.assert_allclose(p.t, np.arange(500) / 200.0)
    assert p.duration == pytest.approx(2.5)
    assert p.speed == 5.0
    assert "class A" in p.description


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "name", "value"),
    [
        ({"speed": 0.0}, "speed", "0.0"),
        ({"speed": -3.0}, "speed", "-3.0"),
        ({"speed": float("nan")}, "speed", "nan"),
        ({"duration": 0.0}, "duration", "0.0"),
        ({"duration": 0.0001}, "duration", "0.0001"),
        ({"fs": -1.0}, "fs", "-1.0"),
        ({"fs": float("inf")}, "fs", "inf"),
        ({"n00": 0.0}, "n00", "0.0"),
        ({"seed": -1}, "seed", "-1"),
        ({"seed": 1.5}, "seed", "1.5"),
        ({"road_class": "Z"}, "road class", "'Z'"),
        ({"harmonics_per_decade": 0, "method": "harmonic"}, "harmonics_per_decade", "0"),
    ],
)
def test_bad_inputs_raise_parameter_error_with_value(kwargs: dict[str, object], name: str, value: str) -> None:
    args: dict[str, object] = {"road_class": "C", "speed": SPEED, "duration": 10.0}
    args.update(kwargs)
    with pytest.raises(ParameterError, match=re.escape(f"{name} = {value}")) as info:
        iso_road(**args)  # type: ignore[arg-type]
    assert info.value.name == name
    assert isinstance(info.value, ValueError)


def test_unknown_method_lists_allowed_methods() -> None:
    with pytest.raises(ParameterError) as info:
        iso_road("C", SPEED, 10.0, method="pink")
    msg = str(info.value)
    assert "'pink'" in msg
    for m in ISO_METHODS:
        assert repr(m) in msg


# ---------------------------------------------------------------------------- RoadProfile
def test_profile_is_frozen_and_read_only() -> None:
    p = iso_road("C", SPEED, 1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.fs = 10.0  # type: ignore[misc]
    with pytest.raises(ValueError, match="read-only"):
        p.z[0] = 1.0


def test_profile_copies_its_input() -> None:
    z = np.zeros(10)
    p = RoadProfile(np.arange(10) / FS, z, FS, 1.0, "test", None, "samples")
    z[0] = 5.0
    assert p.z[0] == 0.0


@pytest.mark.parametrize(
    ("t", "z", "pattern"),
    [
        (np.arange(5.0), np.zeros(4), "as many samples as t"),
        (np.array([0.0]), np.zeros(1), "at least 2 samples"),
        (np.array([0.0, 1.0, 1.0]), np.zeros(3), r"t\[2\] = 1.0"),
        (np.zeros((2, 2)), np.zeros((2, 2)), "1-D"),
        (np.arange(3.0), np.array([0.0, np.nan, 0.0]), r"z\[1\] = nan"),
    ],
)
def test_profile_validation(t: np.ndarray, z: np.ndarray, pattern: str) -> None:
    with pytest.raises(ParameterError, match=pattern):
        RoadProfile(t, z, FS, 1.0, "x", None, "samples")


def test_from_samples_infers_rate_and_checks_time() -> None:
    t = np.arange(2000) / 500.0
    p = from_samples(t, np.sin(t), speed=12.0, description="file")
    assert p.fs == pytest.approx(500.0)
    assert p.method == "samples"
    assert p.seed is None
    assert p.duration == pytest.approx(4.0)
    with pytest.raises(ParameterError, match=r"t\[3\] = 0.001"):
        from_samples([0.0, 0.001, 0.002, 0.001], [0.0] * 4)
    gap = np.concatenate([t[:100], t[101:]])
    with pytest.raises(ParameterError, match="uniform sampling"):
        from_samples(gap, np.zeros(gap.size))
    # A gap is held to the period of the other steps (not the mean, which the gap moves) and named.
    long_gap = np.concatenate([t[:1000], t[1050:]])
    with pytest.raises(SampleError) as e:
        from_samples(long_gap, np.zeros(long_gap.size))
    assert str(e.value) == (
        "t[1000] - t[999] = 0.102 is not allowed: must be 1 / fs = 0.002 s within 0.01 of a period "
        "(uniform sampling; about 50 samples missing after t = 1.998 s)"
    )
    assert (e.value.sample, e.value.quantity) == (1000, "time step [s]")  # a file's reader names the line
    with pytest.raises(ParameterError, match=r"about 1 sample missing after t = 0.198 s\)$"):
        from_samples(gap, np.zeros(gap.size))
    with pytest.raises(ParameterError, match="speed"):
        from_samples(t, np.zeros(t.size), speed=-1.0)
    # Rounded time stamps (1 us) are still uniform within the default jitter.
    p2 = from_samples(np.round(np.arange(1000) / 3000.0, 6), np.zeros(1000))
    assert p2.fs == pytest.approx(3000.0, rel=1e-3)


# ---------------------------------------------------------------------------- bump
def test_bump_shape() -> None:
    h, length, v = 0.05, 0.3, 10.0
    p = bump(h, length, v, fs=FS, lead_in=1.0)
    assert p.method == "bump"
    assert p.speed == v
    assert p.z.max() == pytest.approx(h, rel=1e-6)
    assert p.t[np.argmax(p.z)] == pytest.approx(1.0 + length / (2 * v), abs=1 / FS)
    nonzero = p.t[p.z > 0]
    assert nonzero[0] >= 1.0
    assert nonzero[-1] <= 1.0 + length / v
    assert nonzero[-1] - nonzero[0] == pytest.approx(length / v, abs=2 / FS)
    assert np.all(p.z[p.t < 1.0] == 0.0)
    assert np.all(p.z[p.t > 1.0 + length / v] == 0.0)
    assert np.all(p.z >= 0.0)
    assert p.duration == pytest.approx(1.0 + length / v + 4.0, abs=1 / FS)
    x = v * (p.t - 1.0)
    on = (x >= 0) & (x <= length)
    np.testing.assert_allclose(p.z[on], h / 2 * (1 - np.cos(2 * np.pi * x[on] / length)), atol=1e-15)


def test_bump_options_and_validation() -> None:
    p = bump(-0.02, 0.5, 5.0, lead_in=0.0, duration=2.0)
    assert p.z.min() == pytest.approx(-0.02, rel=1e-4)
    assert p.duration == pytest.approx(2.0)
    with pytest.raises(ParameterError, match=r"duration = 1.0 .*lead_in \+ L / v = 1.1"):
        bump(0.05, 0.5, 5.0, lead_in=1.0, duration=1.0)
    with pytest.raises(ParameterError, match="length = 0"):
        bump(length=0)
    with pytest.raises(ParameterError, match="speed = -1"):
        bump(speed=-1)
    with pytest.raises(ParameterError, match=r"lead_in = -0\.5"):
        bump(lead_in=-0.5)
    with pytest.raises(ParameterError, match="height = inf"):
        bump(height=float("inf"))


def test_a_bump_shorter_than_ten_samples_is_refused_not_lost_between_them() -> None:
    """At 300 m/s the paper's 0.3 m bump lasts 1 ms: one sample, or none, would catch it."""
    with pytest.raises(ParameterError, match=r"bump length / speed \[s\] = 0\.001 .*>= 10 samples at 1000 Hz"):
        bump(0.05, 0.3, 300.0)
    with pytest.raises(ParameterError, match=r"= 0\.0004 .*at 20000 Hz \(0\.5 ms"):
        bump(0.05, 0.008, 20.0, fs=20000.0)
    p = bump(0.05, 0.3, 30.0)  # 10 ms: exactly ten samples keep the crest
    assert p.z.max() >= 0.975 * 0.05
    assert bump(0.05, 0.3, 300.0, fs=10000.0).z.max() >= 0.975 * 0.05


# ---------------------------------------------------------------------------- sweep
def _zero_crossing_frequency(p: RoadProfile) -> tuple[np.ndarray, np.ndarray]:
    """Local frequency from successive zero crossings (half periods), at their midpoints."""
    s = np.signbit(p.z)
    k = np.flatnonzero(s[1:] != s[:-1])
    # Linear interpolation of the crossing instant between the two samples around it.
    tc = p.t[k] + p.z[k] / (p.z[k] - p.z[k + 1]) / p.fs
    return 0.5 * (tc[1:] + tc[:-1]), 0.5 / np.diff(tc)


@pytest.mark.parametrize("method", ["logarithmic", "linear"])
def test_sweep_instantaneous_frequency(method: str) -> None:
    f0, f1, dur = 0.5, 20.0, 60.0
    p = sine_sweep(f0, f1, dur, 0.005, method=method)
    assert p.method == "sine_sweep"
    assert p.speed == 0.0
    tm, fm = _zero_crossing_frequency(p)
    law = f0 * (f1 / f0) ** (tm / dur) if method == "logarithmic" else f0 + (f1 - f0) * tm / dur
    np.testing.assert_allclose(fm, law, rtol=0.01)
    # Endpoints: fit the measured law (straight in log f or in f) and evaluate it at 0 and T.
    y = np.log(fm) if method == "logarithmic" else fm
    c1, c0 = np.polyfit(tm, y, 1)
    ends = np.array([c0, c0 + c1 * dur])
    np.testing.assert_allclose(np.exp(ends) if method == "logarithmic" else ends, [f0, f1], rtol=0.01)
    assert np.abs(p.z).max() == pytest.approx(0.005, rel=1e-3)
    assert p.z[0] == pytest.approx(0.0, abs=1e-15)


def test_sweep_spends_equal_time_per_octave() -> None:
    p = sine_sweep(1.0, 16.0, 40.0, 0.001)
    tm, fm = _zero_crossing_frequency(p)
    t_at = [np.interp(f, fm, tm) for f in (2.0, 4.0, 8.0)]
    np.testing.assert_allclose(np.diff(t_at), 10.0, rtol=0.02)


def test_sweep_taper() -> None:
    p = sine_sweep(1.0, 10.0, 20.0, 0.01, taper=2.0)
    assert abs(p.z[0]) < 1e-12
    assert abs(p.z[-1]) < 1e-6
    assert np.abs(p.z[p.t < 0.2]).max() < 0.01 * 0.1
    assert np.abs(p.z[(p.t > 2.0) & (p.t < 18.0)]).max() == pytest.approx(0.01, rel=1e-3)
    env = np.abs(signal.hilbert(p.z))
    assert env[round(1.0 * FS)] == pytest.approx(0.005, rel=0.05)  # half way up the raised cosine


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"f_stop": 600.0}, r"f_stop = 600.0 .*fs / 2 = 500"),
        ({"f_start": 0.0}, "f_start = 0.0"),
        ({"amplitude": -1.0}, "amplitude = -1.0"),
        ({"method": "quadratic"}, "'quadratic'.*'logarithmic', 'linear'"),
        ({"taper": 6.0}, r"taper = 6.0 .*duration / 2 = 5"),
    ],
)
def test_sweep_validation(kwargs: dict[str, object], pattern: str) -> None:
    args: dict[str, object] = {"f_start": 1.0, "f_stop": 10.0, "duration": 10.0, "amplitude": 0.01}
    args.update(kwargs)
    with pytest.raises(ParameterError, match=pattern):
        sine_sweep(**args)  # type: ignore[arg-type]
