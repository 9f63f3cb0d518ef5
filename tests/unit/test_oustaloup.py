"""Integer-order approximations of s^mu: Oustaloup (any M), refined Oustaloup and Matsuda."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from fosusp_core.errors import ApproximationError
from fosusp_core.fotf import s_pow
from fosusp_core.oustaloup import (
    METHODS,
    approximate,
    approximation,
    matsuda,
    oustaloup,
    oustaloup_approximation,
    refined_oustaloup,
)
from hypothesis import given, settings
from hypothesis import strategies as st

# The paper's printed approximations (docs/PHYSICS.md §7.1).
EQ7_NUM, EQ7_DEN = [23.07, 43.00, 0.08], [1.0, 537.54, 288.37]  # 0.08 s^0.82
EQ8_NUM, EQ8_DEN = [0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023]  # 1 / (0.28 s^0.88)


def _printed(x: float) -> float:
    """The paper's number style: two decimals, or two significant digits below 0.01."""
    if abs(x) >= 0.01:
        return round(x, 2)
    return float(f"{x:.1e}")


def _sig(x: float, digits: int) -> float:
    return float(f"{x:.{digits - 1}e}")


def test_paper_eq7_and_eq8_are_two_cells_over_1e_minus3_to_1e3() -> None:
    # Eq. 7: 0.08 s^0.82 ~ (23.07 s^2 + 43.00 s + 0.08) / (s^2 + 537.54 s + 288.37)
    num, den = oustaloup(0.82, 1e-3, 1e3, 2).tf()
    np.testing.assert_allclose(0.08 * num, EQ7_NUM, rtol=2e-3)
    np.testing.assert_allclose(den, EQ7_DEN, rtol=2e-3)
    # Eq. 8: 1/(0.28 s^0.88) ~ (0.0082 s^2 + 5.43 s + 3.57) / (s^2 + 1.52 s + 0.0023)
    num, den = oustaloup(-0.88, 1e-3, 1e3, 2).tf()
    np.testing.assert_allclose(num / 0.28, EQ8_NUM, rtol=5e-3)
    np.testing.assert_allclose(den, EQ8_DEN, rtol=5e-3)


def test_eq7_digit_for_digit_from_zeros_and_poles_to_four_significant_digits() -> None:
    # Classic Oustaloup, M = 2 cells over [1e-3, 1e3] rad/s. Every printed digit of Eq. 7 follows
    # when the zeros, poles and gain are first rounded to 4 significant digits (43.0055 and
    # 537.569 of the unrounded filter print as 43.01 and 537.57, not the paper's 43.00 and 537.54).
    ap = oustaloup(0.82, 1e-3, 1e3, 2)
    zeros = [_sig(-z, 4) for z in ap.zeros]
    poles = [_sig(-p, 4) for p in ap.poles]
    gain = _sig(0.08 * ap.gain, 4)
    num = gain * np.poly([-z for z in zeros])
    den = np.poly([-p for p in poles])
    assert [_printed(c) for c in num] == EQ7_NUM
    assert [_printed(c) for c in den] == EQ7_DEN
    # Unrounded, the largest deviation is 1.3e-4 relative.
    n, d = ap.tf()
    assert max(np.max(np.abs(0.08 * n / EQ7_NUM - 1)), np.max(np.abs(d / EQ7_DEN - 1))) < 1.3e-4


def test_eq8_digit_for_digit_from_the_printed_filter_divided_by_lb() -> None:
    # Eq. 8 is the printed (rounded) filter of s^-0.88, (0.0023 s^2 + 1.52 s + 1.00) /
    # (s^2 + 1.52 s + 0.0023), divided by Lb = 0.28: 1.52 / 0.28 = 5.43, whereas the unrounded
    # 1.5151 / 0.28 = 5.411 (that one coefficient is the 0.35 % gap of the first test).
    num, den = oustaloup(-0.88, 1e-3, 1e3, 2).tf()
    printed_num = [_printed(c) for c in num]
    assert [_printed(c) for c in den] == EQ8_DEN
    assert printed_num == [0.0023, 1.52, 1.0]
    assert [_printed(c / 0.28) for c in printed_num] == EQ8_NUM
    assert _printed(num[1] / 0.28) == 5.41


@pytest.mark.parametrize(
    ("method", "wb", "wh"),
    [("matsuda", 1e-3, 1e3), ("oustaloup", 1e-2, 1e2), ("oustaloup", 1e-4, 1e4), ("oustaloup", 1e-3, 1e2)],
)
def test_other_second_order_filters_do_not_reproduce_the_paper(method: str, wb: float, wh: float) -> None:
    # The identification is specific: another method or band at order 2 is far from Eq. 7.
    num, den = approximate(0.82, method=method, wb=wb, wh=wh, cells=2).tf()
    deviation = max(np.max(np.abs(0.08 * num / den[0] / EQ7_NUM - 1)), np.max(np.abs(den / den[0] / EQ7_DEN - 1)))
    assert deviation > 0.5
    # The refined method cannot give a second-order filter at all: its order is cells + 2.
    assert refined_oustaloup(0.82, wb, wh, 1).order == 3


@pytest.mark.parametrize("mu", [0.82, -0.88, 0.3, 1.5, -1.2])
def test_error_shrinks_as_cells_increase(mu: float) -> None:
    errors = [oustaloup(mu, 1e-3, 1e4, m).error_report((1e-1, 1e2)).max_db for m in (2, 3, 5, 8)]
    assert all(a > b for a, b in itertools.pairwise(errors)), errors
    assert errors[-1] < 0.15


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("mu", [0.82, -0.88, 0.5, 1.3])
def test_every_method_converges_with_cells(method: str, mu: float) -> None:
    errors = [approximate(mu, method=method, wb=1e-3, wh=1e3, cells=m).error_report((1e-1, 1e1)) for m in (2, 4, 8)]
    assert all(a.max_db > b.max_db for a, b in itertools.pairwise(errors)), errors
    assert errors[-1].max_db < 0.1 and errors[-1].max_deg < 0.6
    for e in errors:
        assert e.rms_db <= e.max_db and e.rms_deg <= e.max_deg


def test_records_method_band_order_and_matches_its_fotf() -> None:
    ap = oustaloup(0.5, 1e-2, 1e2, 4)
    assert (ap.method, ap.band, ap.cells, ap.order, ap.mu) == ("oustaloup", (1e-2, 1e2), 4, 4, 0.5)
    w = np.logspace(-2, 2, 30)
    np.testing.assert_allclose(ap.fotf().freqresp(w), ap.freqresp(w), rtol=1e-10)
    assert np.all(ap.zeros < 0) and np.all(ap.poles < 0)
    # In the middle of the band the approximation is close to the exact operator.
    np.testing.assert_allclose(np.abs(ap.freqresp(np.array([1.0]))), np.abs(s_pow(0.5).freqresp([1.0])), rtol=0.02)


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("cells", [2, 3, 4])
def test_even_and_odd_cell_counts_give_the_stated_order(method: str, cells: int) -> None:
    ap = approximate(0.6, method=method, wb=1e-2, wh=1e2, cells=cells)
    expected = cells + 2 if method == "refined" else cells
    assert (ap.method, ap.cells, ap.order, ap.band) == (method, cells, expected, (1e-2, 1e2))
    assert ap.describe().startswith(f"{method} approximation of s^0.6: order {expected}")


@pytest.mark.parametrize("method", METHODS)
def test_integer_part_is_split_off_and_whole_tf_includes_it(method: str) -> None:
    w = np.logspace(-1, 1, 15)
    for mu, n in ((1.4, 1), (-1.3, -1), (2.0, 2), (-0.7, 0)):
        ap = approximate(mu, method=method, wb=1e-3, wh=1e3, cells=3)
        assert ap.integer_power == n
        zeros, poles, gain = ap.zpk()
        num, den = ap.tf(whole=True)
        h = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
        np.testing.assert_allclose(h, ap.freqresp(w), rtol=1e-9)
        np.testing.assert_allclose(ap.fotf().freqresp(w), ap.freqresp(w), rtol=1e-9)
        assert zeros.size - poles.size == ap.zeros.size - ap.poles.size + n
        assert gain == ap.gain


def test_refined_gain_is_derived_not_the_printed_one() -> None:
    # s^a = wl^a K(s) C(s) with K on [wl, wu] = [d wb / b, b wh / d]: the Oustaloup filter of K
    # has gain (wu/wl)^a at infinity, so the whole gain is wu^a. In the middle of the band the
    # magnitude error averages to ~0 dB.
    mu, wb, wh, b, d = 0.82, 1e-3, 1e3, 10.0, 9.0
    ap = refined_oustaloup(mu, wb, wh, 3, b=b, d=d)
    assert dict(ap.parameters) == {"b": b, "d": d}
    w = np.logspace(-1, 1, 201)
    ratio = ap.freqresp(w) / (1j * w) ** mu
    assert abs(np.mean(20 * np.log10(np.abs(ratio)))) < 0.01
    # The gain printed in the literature, (d wh / b)^a with the cells on [wb, wh], is off by
    # (d / b)^a over the whole band: rebuild it and compare.
    cells = oustaloup(mu, wb, wh, 3)
    s = 1j * w
    corr = (d * s**2 + b * wh * s) / (d * (1 - mu) * s**2 + b * wh * s + d * mu * wb * wh)
    printed = (d * wh / b) ** mu * np.prod((s[:, None] - cells.zeros) / (s[:, None] - cells.poles), axis=1) * corr
    bias = np.mean(20 * np.log10(np.abs(printed / (1j * w) ** mu)))
    assert bias == pytest.approx(20 * mu * math.log10(d / b), abs=0.02)


def test_refined_has_the_correction_zero_at_the_origin_and_inverts_for_integrators() -> None:
    up = refined_oustaloup(0.5, 1e-2, 1e2, 2)
    assert np.any(up.zeros == 0.0) and np.all(up.poles < 0)
    down = refined_oustaloup(-0.5, 1e-2, 1e2, 2)
    np.testing.assert_allclose(np.sort(down.zeros), np.sort(up.poles))
    np.testing.assert_allclose(np.sort(down.poles), np.sort(up.zeros))
    assert down.gain == pytest.approx(1 / up.gain)
    with pytest.raises(ApproximationError, match="weight b"):
        refined_oustaloup(0.5, b=0.0)
    with pytest.raises(ApproximationError, match="too narrow"):
        refined_oustaloup(0.5, 1.0, 10.0, 1, b=1.0, d=9.0)


@pytest.mark.parametrize("mu", [0.82, -0.88, 0.25])
@pytest.mark.parametrize("cells", [1, 2, 4])
def test_matsuda_interpolates_w_to_the_mu_at_its_points(mu: float, cells: int) -> None:
    wb, wh = 1e-2, 1e2
    ap = matsuda(mu, wb, wh, cells)
    x = np.logspace(-2, 2, 2 * cells + 1)
    num, den = ap.tf()
    np.testing.assert_allclose(np.polyval(num, x) / np.polyval(den, x), x**mu, rtol=1e-9)
    # Real, negative and interlaced, like an RC/RL immittance.
    crit = sorted([(abs(z), "z") for z in ap.zeros] + [(abs(p), "p") for p in ap.poles])
    assert np.all(ap.zeros < 0) and np.all(ap.poles < 0)
    assert all(a[1] != b[1] for a, b in itertools.pairwise(crit))


@given(
    mu=st.floats(min_value=-1.9, max_value=1.9).filter(lambda m: abs(m - round(m)) > 1e-3),
    cells=st.integers(min_value=1, max_value=6),
    method=st.sampled_from(METHODS),
)
@settings(max_examples=60)
def test_every_approximation_is_stable_and_consistent(mu: float, cells: int, method: str) -> None:
    ap = approximate(mu, method=method, wb=1e-3, wh=1e3, cells=cells)
    zeros, poles, _ = ap.zpk()
    assert np.all(np.real(poles) <= 0) and np.all(np.real(zeros) <= 0)
    w = np.logspace(-3, 3, 25)
    num, den = ap.tf(whole=True)
    np.testing.assert_allclose(np.polyval(num, 1j * w) / np.polyval(den, 1j * w), ap.freqresp(w), rtol=1e-8)
    rep = ap.error_report((1e-1, 1e1))
    assert rep.band == (1e-1, 1e1) and 0 <= rep.rms_db <= rep.max_db and 0 <= rep.rms_deg <= rep.max_deg


def test_approximation_factory_and_bad_settings() -> None:
    approx = oustaloup_approximation(1e-3, 1e3, 3)
    assert approx(0.82).is_rational
    with pytest.raises(ApproximationError, match="band"):
        oustaloup(0.5, 10.0, 1.0, 3)
    with pytest.raises(ApproximationError, match="cells = 0"):
        oustaloup_approximation(1e-3, 1e3, 0)
    for method in METHODS:
        w = np.logspace(-1, 1, 7)
        got = approximation(method, cells=3)(0.82).freqresp(w)
        np.testing.assert_allclose(got, approximate(0.82, method=method, cells=3).freqresp(w), rtol=1e-9)
    with pytest.raises(ApproximationError, match="method = 'cfe'"):
        approximation("cfe")
    with pytest.raises(ApproximationError, match="order mu"):
        matsuda(math.nan)
    with pytest.raises(ApproximationError, match="cells = True"):
        approximate(0.5, cells=True)
