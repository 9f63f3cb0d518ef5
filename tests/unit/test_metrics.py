"""Metrics: RMS, peak-to-peak, Welch PSD, H1 transmissibility (also over a record with holes), octave bands,
improvement tables."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.metrics import (
    ImprovementTable,
    default_nperseg,
    improvement,
    octave_band_ratio,
    peak_to_peak,
    rms,
    spectral_stretches,
    transmissibility_h1,
    welch_psd,
)
from fosusp_core.stretches import Stretches, contiguous_stretches
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy import signal

FS = 1000.0
finite = st.floats(min_value=-1e6, max_value=1e6, allow_nan=False, allow_infinity=False)
signals = arrays(np.float64, st.integers(1, 200), elements=finite)


# ---------------------------------------------------------------------------- rms, peak-to-peak
@pytest.mark.parametrize(("amplitude", "freq"), [(1.0, 5.0), (2.5, 13.0), (0.01, 1.0)])
def test_rms_of_sine(amplitude: float, freq: float) -> None:
    t = np.arange(int(10 * FS)) / FS  # whole number of periods
    x = amplitude * np.sin(2 * np.pi * freq * t + 0.3)
    assert rms(x) == pytest.approx(amplitude / math.sqrt(2), rel=1e-12)
    # Sampling can miss the crest by at most half a sample period.
    assert 2 * amplitude * math.cos(math.pi * freq / FS) <= peak_to_peak(x) <= 2 * amplitude


@settings(max_examples=60, deadline=None)
# Scale factors stay clear of underflow: (1e-200)^2 is 0 in float64 whatever rms() does.
@given(x=signals, c=st.floats(-100.0, 100.0, allow_nan=False).filter(lambda c: c == 0.0 or abs(c) > 1e-100))
def test_rms_properties(x: np.ndarray, c: float) -> None:
    r = rms(x)
    assert r >= 0.0
    assert r <= np.max(np.abs(x)) * (1 + 1e-12)
    assert rms(c * x) == pytest.approx(abs(c) * r, rel=1e-9, abs=1e-300)
    assert r**2 == pytest.approx(np.mean(x) ** 2 + np.var(x), rel=1e-9, abs=1e-6)


@settings(max_examples=60, deadline=None)
@given(x=signals, shift=finite)
def test_peak_to_peak_properties(x: np.ndarray, shift: float) -> None:
    p = peak_to_peak(x)
    assert p >= 0.0
    assert peak_to_peak(x + shift) == pytest.approx(p, rel=1e-9, abs=1e-6)
    assert peak_to_peak(-x) == pytest.approx(p)


def test_rms_rejects_bad_signals() -> None:
    with pytest.raises(ParameterError, match="0 sample"):
        rms([])
    with pytest.raises(ParameterError, match=r"x\[2\] = nan"):
        rms([1.0, 2.0, np.nan])
    with pytest.raises(ParameterError, match="1-D"):
        peak_to_peak(np.zeros((3, 3)))


# ---------------------------------------------------------------------------- Welch
def test_welch_of_white_noise_matches_its_variance() -> None:
    sigma = 0.3
    x = np.random.default_rng(1).normal(0.0, sigma, 400_000)
    f, p = welch_psd(x, FS)
    assert f[0] == 0.0
    assert f[-1] == pytest.approx(FS / 2)
    # One-sided white level 2 sigma^2 / fs, and the PSD integrates to the variance.
    assert np.mean(p[1:-1]) == pytest.approx(2 * sigma**2 / FS, rel=0.02)
    assert np.trapezoid(p, f) == pytest.approx(np.var(x), rel=0.02)


def test_welch_of_sine_puts_its_power_at_its_frequency() -> None:
    t = np.arange(200_000) / FS
    x = 0.2 * np.sin(2 * np.pi * 12.5 * t)
    f, p = welch_psd(x, FS, nperseg=4096)
    assert f[np.argmax(p)] == pytest.approx(12.5, abs=FS / 4096)
    assert np.trapezoid(p, f) == pytest.approx(0.2**2 / 2, rel=0.01)


def test_default_nperseg() -> None:
    assert default_nperseg(1_200_000, 1000.0) == 16384
    assert default_nperseg(60_000, 1000.0) == 2048
    assert default_nperseg(100, 1000.0) == 100
    assert default_nperseg(3000, 10.0) == 256  # 32 s at 10 Hz
    with pytest.raises(ParameterError, match="nperseg = 5000"):
        welch_psd(np.zeros(1000), FS, nperseg=5000)
    with pytest.raises(ParameterError, match="fs = 0"):
        welch_psd(np.zeros(1000), 0)


# ---------------------------------------------------------------------------- H1
def test_h1_of_known_filter_matches_freqz() -> None:
    rng = np.random.default_rng(3)
    x = rng.standard_normal(300_000)
    b, a = signal.butter(2, [20.0, 80.0], btype="bandpass", fs=FS)
    y = signal.lfilter(b, a, x)
    y_noisy = y + 0.05 * rng.standard_normal(x.size)  # output noise: H1 stays unbiased
    for out in (y, y_noisy):
        tr = transmissibility_h1(x, out, FS, nperseg=2048)
        _, h = signal.freqz(b, a, worN=tr.f, fs=FS)
        good = tr.coherence > 0.95
        assert np.count_nonzero(good) > 50
        err = np.abs(tr.h[good] - h[good]) / np.abs(h[good])
        assert np.max(err) < 0.03
        np.testing.assert_allclose(tr.gain[good], np.abs(h[good]), rtol=0.03)
    # Where the filter blocks, output noise dominates and coherence must say so.
    stop = (tr.f > 300.0) & (tr.f < 450.0)
    assert np.max(tr.coherence[stop]) < 0.5


def test_h1_phase_of_a_pure_delay() -> None:
    x = np.random.default_rng(4).standard_normal(200_000)
    delay = 5
    y = np.concatenate([np.zeros(delay), x[:-delay]])
    tr = transmissibility_h1(x, y, FS, nperseg=1024)
    band = (tr.f > 1.0) & (tr.f < 200.0)
    np.testing.assert_allclose(tr.phase[band], -2 * np.pi * tr.f[band] * delay / FS, atol=0.02)


def test_coherence_equals_scipy_coherence() -> None:
    rng = np.random.default_rng(5)
    x = rng.standard_normal(50_000)
    y = signal.lfilter([0.2, 0.3], [1.0, -0.5], x) + 0.3 * rng.standard_normal(x.size)
    tr = transmissibility_h1(x, y, FS, nperseg=512)
    f, c = signal.coherence(x, y, fs=FS, nperseg=512)
    np.testing.assert_allclose(tr.f, f)
    np.testing.assert_allclose(tr.coherence, c, rtol=1e-10, atol=1e-12)


def test_h1_validation() -> None:
    with pytest.raises(ParameterError, match="as many samples as x"):
        transmissibility_h1(np.zeros(100), np.zeros(99), FS)


# ---------------------------------------------------------------------------- records with holes
def _holed(n: int, seed: int, *, every: int, lengths: tuple[int, int]) -> tuple[np.ndarray, np.ndarray]:
    """The stamps of an ``n``-sample record and the indices it keeps: a hole of ``lengths`` samples
    every ``every`` samples."""
    rng = np.random.default_rng(seed)
    lost = np.concatenate([np.arange(s, s + int(rng.integers(*lengths))) for s in range(2000, n - 1000, every)])
    keep = np.setdiff1d(np.arange(n), lost)
    return np.arange(n)[keep] / FS, keep


def test_a_contiguous_record_gives_the_same_spectra_with_its_one_stretch() -> None:
    rng = np.random.default_rng(8)
    x = rng.standard_normal(30_000)
    y = signal.lfilter([0.2, 0.3], [1.0, -0.5], x) + 0.1 * rng.standard_normal(x.size)
    whole = contiguous_stretches(np.arange(x.size) / FS, FS)
    for seg in (None, 512, 30_000):
        f, p = welch_psd(x, FS, nperseg=seg)
        f1, p1 = welch_psd(x, FS, nperseg=seg, stretches=whole)
        assert np.array_equal(f, f1) and np.array_equal(p, p1)
        tr = transmissibility_h1(x, y, FS, nperseg=seg)
        tr1 = transmissibility_h1(x, y, FS, nperseg=seg, stretches=whole)
        for a, b in ((tr.f, tr1.f), (tr.h, tr1.h), (tr.coherence, tr1.coherence)):
            assert np.array_equal(a, b)


def test_welch_over_stretches_is_the_mean_of_every_segment_periodogram() -> None:
    """Weighted by their segment counts, the stretches average as the segments of one record do."""
    x = np.random.default_rng(9).standard_normal(20_000)
    s = Stretches(((0, 3000), (3100, 3700), (3700, 9000), (9500, 20_000)), 20_000, 20_000)
    f, p = welch_psd(x, FS, nperseg=1024, stretches=s)
    segments = [
        signal.spectrogram(x[a:b], FS, window="hann", nperseg=1024, noverlap=512, detrend="constant")[2]
        for a, b in s.bounds
        if b - a >= 1024  # the 600-sample stretch holds none
    ]
    np.testing.assert_allclose(p, np.concatenate(segments, axis=1).mean(axis=1), rtol=1e-12)
    assert np.array_equal(f, welch_psd(x, FS, nperseg=1024)[0])


def test_welch_of_a_record_with_holes_matches_its_known_psd_only_over_the_stretches() -> None:
    """Low-passed noise: its PSD falls by orders of magnitude above 100 Hz. Across the holes, the
    jumps put broadband power there; over the stretches, the PSD is that of the whole record."""
    n = 200_000
    t, keep = _holed(n, 7, every=6000, lengths=(3, 80))
    b, a = signal.butter(4, 20.0, fs=FS)
    x = signal.lfilter(b, a, np.random.default_rng(7).standard_normal(n))
    f, whole = welch_psd(x, FS, nperseg=4096)
    theory = 2.0 / FS * np.abs(signal.freqz(b, a, worN=f, fs=FS)[1]) ** 2  # unit white noise through the filter
    stretches = contiguous_stretches(t, FS)
    assert len(stretches.bounds) == 34 and stretches.span == n  # 33 holes
    f1, holed = welch_psd(x[keep], FS, nperseg=4096, stretches=stretches)
    _, across = welch_psd(x[keep], FS, nperseg=4096)
    assert np.array_equal(f1, f)  # the same segments: the same bins
    stop, passband = (f > 150.0) & (f < 450.0), (f > 1.0) & (f < 15.0)
    assert np.median(across[stop] / theory[stop]) > 1e3
    for p in (whole, holed):
        assert np.median(p[stop] / theory[stop]) == pytest.approx(1.0, abs=0.05)
        assert np.median(p[passband] / theory[passband]) == pytest.approx(1.0, abs=0.06)


def test_welch_of_a_sine_with_holes_leaks_nothing_over_the_stretches() -> None:
    n = 200_000
    t, keep = _holed(n, 7, every=6000, lengths=(3, 80))
    x = np.sin(2 * np.pi * 50.0 * np.arange(n) / FS + 0.3)  # 100 cycles per 2000-sample segment
    far = None
    for kw, floor in (({}, 1e-7), ({"stretches": contiguous_stretches(t, FS)}, None)):
        f, p = welch_psd(x[keep], FS, nperseg=2000, **kw)
        far = (f > 150.0) & (f < 450.0)
        assert f[np.argmax(p)] == 50.0
        if floor is not None:  # the phase jumps at the holes spread the tone over every bin
            assert np.max(p[far]) / np.max(p) > floor
        else:
            assert np.max(p[far]) / np.max(p) < 1e-20
            assert np.trapezoid(p, f) == pytest.approx(0.5, rel=1e-9)
    assert far is not None


def test_h1_of_a_known_filter_through_a_record_with_holes() -> None:
    """The samples after a hole answer inputs the record lost: across the holes the coherence
    drops where the filter blocks and H1 is off by tens of percent; over the stretches it is the
    whole record's."""
    n = 300_000
    t, keep = _holed(n, 3, every=3000, lengths=(50, 300))
    x = np.random.default_rng(3).standard_normal(n)
    b, a = signal.butter(2, [20.0, 80.0], btype="bandpass", fs=FS)
    y = signal.lfilter(b, a, x)
    stretches = contiguous_stretches(t, FS)
    across = transmissibility_h1(x[keep], y[keep], FS, nperseg=1024)
    holed = transmissibility_h1(x[keep], y[keep], FS, nperseg=1024, stretches=stretches)
    _, h = signal.freqz(b, a, worN=holed.f, fs=FS)
    stop, band = (holed.f > 250.0) & (holed.f < 450.0), (holed.f > 20.0) & (holed.f < 80.0)
    assert np.median(across.coherence[stop]) < 0.9
    assert np.max(np.abs(across.h[stop] - h[stop]) / np.abs(h[stop])) > 0.1
    assert np.min(holed.coherence[stop]) > 0.99 and np.min(holed.coherence[band]) > 0.99
    for sel in (stop, band):
        assert np.max(np.abs(holed.h[sel] - h[sel]) / np.abs(h[sel])) < 0.01


def test_stretches_shorter_than_a_segment_are_left_out_and_none_long_enough_is_refused() -> None:
    s = Stretches(((0, 1500), (1510, 3000), (3100, 6000)), 6000, 6000)
    seg, used = spectral_stretches(s, FS)
    assert seg == default_nperseg(6000, FS) == 2048
    assert used == Stretches(((3100, 6000),), 6000, 6000)
    short = Stretches(((0, 1500), (1510, 3000)), 3000, 6000)
    msg = r"stretches = '2 stretch\(es\), the longest of 1500 samples' is not allowed: must be at least one stretch "
    msg += r"of one Welch segment \(nperseg = 2048 samples\) or more"
    with pytest.raises(ParameterError, match=msg):
        welch_psd(np.zeros(3000), FS, stretches=short)
    with pytest.raises(ParameterError, match=msg):
        transmissibility_h1(np.zeros(3000), np.zeros(3000), FS, stretches=short)
    with pytest.raises(ParameterError, match=r"nperseg = 7000 .* 2 \.\. 6000"):
        spectral_stretches(s, FS, nperseg=7000)
    with pytest.raises(ParameterError, match=r"a 6000-sample record.* those of x \(5000 samples\)"):
        welch_psd(np.zeros(5000), FS, stretches=s)
    with pytest.raises(ParameterError, match="a span of 0 sample"):
        spectral_stretches(Stretches((), 10, 0), FS)


# ---------------------------------------------------------------------------- octave bands
def test_octave_band_ratio_bands_and_values() -> None:
    f = np.linspace(0.0, 50.0, 5001)
    target = 1.0 / (0.1 + f**2)
    measured = target.copy()
    measured[(f >= 2.0) & (f < 4.0)] *= 1.5
    centres, ratios = octave_band_ratio(f, measured, lambda g: 1.0 / (0.1 + g**2), 0.5, 15.0)
    np.testing.assert_allclose(centres, np.sqrt([0.5 * 1, 1 * 2, 2 * 4, 4 * 8, 8 * 15]))
    np.testing.assert_allclose(ratios, [1.0, 1.0, 1.5, 1.0, 1.0], rtol=1e-3)


def test_octave_band_ratio_exact_octaves_and_errors() -> None:
    f = np.linspace(0.0, 20.0, 201)
    centres, ratios = octave_band_ratio(f, np.full(f.size, 3.0), np.ones_like, 1.0, 16.0)
    assert centres.size == 4
    np.testing.assert_allclose(ratios, 3.0)
    with pytest.raises(ParameterError, match="no frequency in"):
        octave_band_ratio(np.array([0.0, 5.0, 10.0]), np.ones(3), np.ones_like, 0.5, 4.0)
    with pytest.raises(ParameterError, match="0 < f_lo < f_hi"):
        octave_band_ratio(f, np.ones(f.size), np.ones_like, 4.0, 2.0)
    with pytest.raises(ParameterError, match="as many values as f"):
        octave_band_ratio(f, np.ones(5), np.ones_like, 1.0, 2.0)


# ---------------------------------------------------------------------------- improvement
positive = st.floats(min_value=1e-6, max_value=1e6, allow_nan=False)


@settings(max_examples=80, deadline=None)
@given(ref=positive, x=positive, scale=st.floats(1e-3, 1e3))
def test_improvement_sign_and_scale_invariance(ref: float, x: float, scale: float) -> None:
    pct = improvement({"passive": {"a": ref}, "isd": {"a": x}}, "passive")["isd"]["a"]
    assert pct == pytest.approx((x - ref) / ref * 100.0)
    if x < ref:
        assert pct < 0
    elif x > ref:
        assert pct > 0
    else:
        assert pct == 0
    assert pct >= -100.0
    scaled = improvement({"passive": {"a": ref * scale}, "isd": {"a": x * scale}}, "passive")["isd"]["a"]
    assert scaled == pytest.approx(pct, rel=1e-9, abs=1e-9)


def test_improvement_table() -> None:
    values = {
        "passive": {"body_acc": 1.6, "working_space": 0.010, "tyre_load": 800.0},
        "ISD": {"body_acc": 1.2, "working_space": 0.011, "tyre_load": 800.0},
        "FO-ISD": {"body_acc": 1.0, "working_space": 0.009, "tyre_load": 720.0},
    }
    pct = improvement(values, "passive")
    assert set(pct) == {"ISD", "FO-ISD"}
    assert pct["ISD"]["body_acc"] == pytest.approx(-25.0)
    assert pct["ISD"]["working_space"] == pytest.approx(10.0)
    assert pct["ISD"]["tyre_load"] == 0.0
    assert pct["FO-ISD"]["tyre_load"] == pytest.approx(-10.0)
    table = ImprovementTable.from_values(values, "passive")
    rows = table.rows()
    assert rows[0].split() == ["suspension", "body_acc", "working_space", "tyre_load"]
    assert rows[1].startswith("passive") and rows[1].count("(ref)") == 3
    assert "(-25.0 %)" in rows[2] and "(+10.0 %)" in rows[2] and "(+0.0 %)" in rows[2]
    assert rows[3].startswith("FO-ISD") and "(-37.5 %)" in rows[3]
    assert str(table) == "\n".join(rows)
    # Columns line up: the working_space column starts at the same offset in every row.
    col = rows[0].index("working_space")
    assert all(r[col - 2 : col] == "  " for r in rows)


def test_improvement_validation() -> None:
    with pytest.raises(ParameterError, match=r"reference = 'nope'.*'a', 'b'"):
        improvement({"a": {"x": 1.0}, "b": {"x": 2.0}}, "nope")
    with pytest.raises(ParameterError, match=r"values\['a'\]\['x'\] = 0.0"):
        improvement({"a": {"x": 0.0}, "b": {"x": 2.0}}, "a")
    with pytest.raises(ParameterError, match="indices of the reference"):
        improvement({"a": {"x": 1.0, "y": 1.0}, "b": {"x": 2.0}}, "a")
    with pytest.raises(ParameterError, match="finite"):
        improvement({"a": {"x": 1.0}, "b": {"x": float("nan")}}, "a")
