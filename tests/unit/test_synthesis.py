"""Positive-real tests, Jiang & Smith quantities, network synthesis, E-series rounding, the FO chain."""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest
from fosusp_core.errors import NotPositiveRealError, ParameterError
from fosusp_core.integer_order import approximate_element, integer_order_network
from fosusp_core.jiang_smith import jiang_smith
from fosusp_core.networks import (
    Capacitor,
    FracCapacitor,
    Inductor,
    Network,
    Parallel,
    Resistor,
    Series,
    admittance_at,
    dual,
    element_value,
    frequency_inverse,
    impedance_at,
    paper_network,
    renumbered,
    replace_elements,
)
from fosusp_core.oustaloup import approximation, oustaloup, oustaloup_approximation
from fosusp_core.positive_real import positive_real
from fosusp_core.preferred_values import E_SERIES, nearest_preferred
from fosusp_core.rounded_networks import round_to_series
from fosusp_core.synthesis import VERIFY_RTOL, bott_duffin, synthesize, verify
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy import signal

EQ7 = ([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])  # 0.08 s^0.82 (admittance)
EQ8 = ([0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023])  # 1/(0.28 s^0.88) (admittance)
W = np.logspace(-3, 3, 121) * (1 + 1e-4 * math.pi)  # off the round resonances of synthesised LC parts

coef = st.floats(min_value=1e-2, max_value=1e2)


def z_of(net: Network, s: np.ndarray) -> np.ndarray:
    """Impedance from the tree, written here independently of the library's evaluator."""
    if isinstance(net, Resistor):
        return np.full(s.shape, net.R, dtype=complex)
    if isinstance(net, Capacitor):
        return 1 / (net.C * s)
    if isinstance(net, Inductor):
        return net.L * s
    if isinstance(net, Series):
        return sum((z_of(p, s) for p in net.parts), np.zeros(s.shape, complex))
    if isinstance(net, Parallel):
        return 1 / sum((1 / z_of(p, s) for p in net.parts), np.zeros(s.shape, complex))
    raise AssertionError(net)


def rel_err(net: Network, num: list[float] | np.ndarray, den: list[float] | np.ndarray, kind: str) -> float:
    s = 1j * W
    want = np.polyval(num, s) / np.polyval(den, s)
    z = z_of(net, s)
    got = 1 / z if kind == "admittance" else z
    return float(np.max(np.abs(got - want) / np.abs(want)))


def pr_biquadratic_closed_form(a: np.ndarray, b: np.ndarray) -> bool:
    """The classical test for positive coefficients: (sqrt(a0 b2) - sqrt(a2 b0))^2 <= a1 b1."""
    return (math.sqrt(a[2] * b[0]) - math.sqrt(a[0] * b[2])) ** 2 <= a[1] * b[1]


def brute_min_at_ends(num: np.ndarray, den: np.ndarray) -> bool:
    w = np.logspace(-7, 7, 40001)
    f = np.polyval(num, 1j * w) / np.polyval(den, 1j * w)
    ends = min(num[-1] / den[-1], num[0] / den[0])
    return bool(f.real.min() >= ends * (1 - 1e-9))


# ---------------------------------------------------------------------------- positive realness
@pytest.mark.parametrize(
    ("num", "den", "reason"),
    [
        ([1.0], [1.0, -1.0], "pole in the right half-plane at s = 1"),
        ([1.0, -2.0], [1.0, 3.0], "zero in the right half-plane at s = 2"),
        (
            [1.0, 4.0, 6.0, 4.0, 1.0],
            [1.0, 0.0, 2.0, 0.0, 1.0],
            "non-simple pole (multiplicity 2) on the jω axis at s = ±1j",
        ),
        ([1.0, 2.0, 1.0], [1.0, 0.0, 0.0], "non-simple pole (multiplicity 2) on the jω axis at s = 0"),
        ([-1.0, -1.0, -1.0], [1.0, 1.0], "pole at infinity with negative residue -1"),
        ([1.0, 0.1, 4.0], [1.0, 0.1, 1.0], "negative real part Re Y(jw) = "),
        ([1.0], [1.0, 1.0, 1.0], "numerator degree 0 and denominator degree 2 differ by more than 1"),
        ([0.0, 0.0], [1.0, 1.0], "Y(s) is identically zero"),
        ([1.0, 1.0], [1.0, 0.0, 1.0], "pole on the jω axis at s = ±1j has residue 0.5 - 0.5j in Y"),
    ],
)
def test_not_positive_real_with_the_reason(num: list[float], den: list[float], reason: str) -> None:
    report = positive_real(num, den)
    assert not report and reason in report.reason, report.reason
    with pytest.raises(NotPositiveRealError, match="is not positive real") as info:
        synthesize(num, den)
    assert reason in str(info.value)


@pytest.mark.parametrize(
    ("num", "den"),
    [EQ7, EQ8, ([1.0, 0.0, 1.0], [1.0, 0.0]), ([1.0, 0.0], [1.0, 0.0, 4.0]), ([2.0], [1.0]), ([1.0, 2.0], [1.0, 1.0])],
)
def test_positive_real_functions_pass(num: list[float], den: list[float]) -> None:
    assert positive_real(num, den, kind="impedance")
    assert positive_real(num, den, kind="admittance").reason == ""


def test_common_factors_cancel_before_the_test() -> None:
    # (s - 1)(s + 2) / ((s - 1)(s + 3)) is the PR function (s + 2)/(s + 3).
    num, den = np.poly([1.0, -2.0]), np.poly([1.0, -3.0])
    assert positive_real(num, den)
    r = synthesize(num, den)[0]
    assert r.element_count == 3 and rel_err(r.network, [1.0, 2.0], [1.0, 3.0], "admittance") < 1e-9


def test_malformed_coefficients_are_parameter_errors() -> None:
    with pytest.raises(ParameterError, match="denominator coefficients"):
        positive_real([1.0], [0.0, 0.0])
    with pytest.raises(ParameterError, match="finite"):
        synthesize([1.0, math.nan], [1.0, 1.0])
    with pytest.raises(ParameterError, match="kind"):
        positive_real([1.0], [1.0], kind="transfer")


@given(a=st.tuples(coef, coef, coef), b=st.tuples(coef, coef, coef))
@settings(max_examples=300)
def test_positive_real_agrees_with_the_closed_form_for_biquadratics(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> None:
    an, bn = np.array(a), np.array(b)
    lhs = (math.sqrt(an[2] * bn[0]) - math.sqrt(an[0] * bn[2])) ** 2
    assume(abs(lhs - an[1] * bn[1]) > 1e-6 * max(lhs, an[1] * bn[1]))
    assert bool(positive_real(an, bn)) == pr_biquadratic_closed_form(an, bn)


@st.composite
def non_pr(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    a = np.array(draw(st.tuples(coef, coef, coef)))
    b = np.array(draw(st.tuples(coef, coef, coef)))
    how = draw(st.sampled_from(["flip", "inequality"]))
    if how == "flip":
        i = draw(st.integers(0, 5))
        (a if i < 3 else b)[i % 3] *= -1.0
    else:
        # Positive coefficients with (sqrt(a0 b2) - sqrt(a2 b0))^2 > 1.05 a1 b1.
        gap = (math.sqrt(a[2] * b[0]) - math.sqrt(a[0] * b[2])) ** 2
        assume(gap > 0)
        a[1] = gap / (1.05 * b[1]) * draw(st.floats(min_value=1e-3, max_value=1.0))
    return a, b


@given(non_pr())
@settings(max_examples=300)
def test_random_non_pr_functions_are_always_refused(ab: tuple[np.ndarray, np.ndarray]) -> None:
    a, b = ab
    report = positive_real(a, b)
    assert not report and report.reason
    with pytest.raises(NotPositiveRealError):
        synthesize(a, b)
    with pytest.raises(NotPositiveRealError):
        bott_duffin(a, b)


# ---------------------------------------------------------------------------- Jiang & Smith quantities
def test_paper_approximations_are_rc_and_rl_types() -> None:
    q7 = jiang_smith(*EQ7)  # impedance 1/Y of the capacitor: RC type
    q8 = jiang_smith(*EQ8)  # impedance of the inductor: RL type
    assert q7.Kc < 0 and q7.W > 1 and q7.table2_row == "Kc <= 0, W >= 1"
    assert q8.Kc < 0 and q8.W < 1 and q8.table2_row == "Kc <= 0, W <= 1"
    assert q7.regular and q8.regular
    # W is the ratio of the natural frequencies of the impedance's zeros and poles.
    assert q7.W == pytest.approx(math.sqrt(288.37 / 1.0) / math.sqrt(0.08 / 23.07))
    with pytest.raises(ParameterError, match="six coefficients > 0"):
        jiang_smith([1.0, 1.0, 0.0], [1.0, 1.0, 1.0])


@given(a=st.tuples(coef, coef, coef), b=st.tuples(coef, coef, coef))
@settings(max_examples=300)
def test_kc_is_negative_exactly_when_poles_and_zeros_interlace(
    a: tuple[float, float, float], b: tuple[float, float, float]
) -> None:
    an, bn = np.array(a), np.array(b)
    assume(pr_biquadratic_closed_form(an, bn))
    q = jiang_smith(an, bn, kind="impedance")
    assume(abs(q.Kc) > 1e-6 * (1 + q.W**2) ** 2)
    zeros, poles = np.roots(an), np.roots(bn)
    real = bool(np.all(np.abs(zeros.imag) < 1e-12) and np.all(np.abs(poles.imag) < 1e-12))
    interlaced = False
    if real:
        marks = sorted([(abs(z.real), "z") for z in zeros] + [(abs(p.real), "p") for p in poles])
        interlaced = all(x[1] != y[1] for x, y in itertools.pairwise(marks))
    assert (q.Kc < 0) == interlaced


@given(a=st.tuples(coef, coef, coef), b=st.tuples(coef, coef, coef))
@settings(max_examples=200)
def test_lambda_is_the_regularity_margin(a: tuple[float, float, float], b: tuple[float, float, float]) -> None:
    an, bn = np.array(a), np.array(b)
    assume(pr_biquadratic_closed_form(an, bn))
    q = jiang_smith(an, bn, kind="impedance")
    assume(abs(q.lambda_z) > 1e-5 and abs(q.lambda_y) > 1e-5)
    assert (q.lambda_z >= 0) == brute_min_at_ends(an, bn)
    assert (q.lambda_y >= 0) == brute_min_at_ends(bn, an)


# ---------------------------------------------------------------------------- the paper's Eq. 7 and Eq. 8
@pytest.mark.parametrize(("target", "reactive"), [(EQ7, Capacitor), (EQ8, Inductor)])
def test_eq7_and_eq8_give_three_resistor_two_reactive_networks(
    target: tuple[list[float], list[float]], reactive: type
) -> None:
    rs = synthesize(*target)
    five = [r for r in rs if r.element_count == 5]
    assert {r.name.split(" (")[0] for r in five} >= {"Foster I", "Foster II", "Cauer I", "Cauer II"}
    for r in five:
        assert r.resistors == 3 and r.reactive == 2
        assert all(isinstance(e, (Resistor, reactive)) for e in r.network.elements())
        assert rel_err(r.network, *target, "admittance") < 1e-9
        assert r.max_rel_error <= VERIFY_RTOL
        assert all(math.isfinite(v) and v > 0 for v in r.values().values())
    assert rs[0].element_count == 5


def test_eq7_foster_values_match_an_independent_partial_fraction_expansion() -> None:
    # Z = 1/Y = R_inf + sum r_i / (s + sigma_i): each term is R_i = r_i / sigma_i in parallel with C_i = 1/r_i.
    num, den = EQ7
    r, p, k = signal.residue(den, num)
    foster = synthesize(*EQ7).pick("Foster I")
    values = foster.values()
    assert values["R1"] == pytest.approx(float(k[0]), rel=1e-9)
    expected = sorted((float((ri / -pi).real), float((1 / ri).real)) for ri, pi in zip(r, p))
    got = sorted([(values["R2"], values["C1"]), (values["R3"], values["C2"])])
    np.testing.assert_allclose(got, expected, rtol=1e-9)


def test_eq8_is_the_frequency_inverse_of_an_rc_problem() -> None:
    rl = synthesize(*EQ8).pick("Foster I")
    # Z(1/s) of an RL impedance is an RC impedance; its Foster I network inverted is the RL one.
    z_num, z_den = EQ8[1], EQ8[0]
    rc = synthesize(z_num[::-1], z_den[::-1], kind="impedance").pick("Foster I")
    np.testing.assert_allclose(
        sorted(element_value(e) for e in frequency_inverse(rc.network).elements()),
        sorted(element_value(e) for e in rl.network.elements()),
        rtol=1e-9,
    )


# ---------------------------------------------------------------------------- random PR biquadratics
@st.composite
def pr_biquadratic(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    a = np.array(draw(st.tuples(coef, coef, coef)))
    b = np.array(draw(st.tuples(coef, coef, coef)))
    gap = (math.sqrt(a[2] * b[0]) - math.sqrt(a[0] * b[2])) ** 2
    if gap > a[1] * b[1]:
        # Lift a1 just past the PR boundary (scaled by a factor >= 1 so some land near it).
        a[1] = gap / b[1] * draw(st.floats(min_value=1.0, max_value=50.0))
    return a, b


@given(pr_biquadratic(), st.sampled_from(["admittance", "impedance"]))
@settings(max_examples=500)
def test_random_pr_biquadratics_are_always_realised_and_verified(ab: tuple[np.ndarray, np.ndarray], kind: str) -> None:
    a, b = ab
    rs = synthesize(a, b, kind=kind)
    assert len(rs) >= 1
    for r in rs:
        assert r.max_rel_error <= VERIFY_RTOL
        assert rel_err(r.network, a, b, kind) < 10 * VERIFY_RTOL
        assert all(math.isfinite(v) and v > 0 for v in r.values().values())
    q = rs.quantities
    assert q is not None
    smallest = min(r.element_count for r in rs)
    margin = min(abs(q.lambda_c), abs(q.Kc))
    if margin > 1e-6:
        # Regular biquadratics have five-element (or reduced) series-parallel realisations;
        # the others need the Bott-Duffin construction.
        assert (smallest <= 5) == q.regular
        if not q.regular:
            assert [r.name for r in rs] == ["Bott-Duffin"]


# ---------------------------------------------------------------------------- the networks' own inverses
pos = st.floats(min_value=0.05, max_value=20.0)


def _js_a(R1: float, R2: float, R3: float, C: float, L: float) -> Network:
    return Resistor(R1) + (Capacitor(C) | Resistor(R2) | (Resistor(R3) + Inductor(L)))


def _js_b(R1: float, R2: float, R3: float, C: float, L: float) -> Network:
    return Resistor(R1) + (Capacitor(C) | (Resistor(R2) + (Resistor(R3) | Inductor(L))))


def _paper(R1: float, R2: float, R3: float, C: float, L: float) -> Network:
    return (Capacitor(C) | Resistor(R3)) + (Resistor(R1) | (Resistor(R2) + Inductor(L)))


def _impedance_coefficients(net: Network) -> tuple[np.ndarray, np.ndarray]:
    num, den = net.impedance().to_rational()
    return num / den[0], den / den[0]


@pytest.mark.parametrize(("build", "name"), [(_js_a, "JS-A"), (_js_b, "JS-B"), (_paper, "paper")])
@pytest.mark.parametrize("orientation", ["base", "dual", "inverse", "dual-inverse"])
@given(R1=pos, R2=pos, R3=pos, C=pos, L=pos)
@settings(max_examples=25)
def test_every_five_element_network_is_recovered_from_its_own_impedance(
    build: Callable[..., Network], name: str, orientation: str, R1: float, R2: float, R3: float, C: float, L: float
) -> None:
    net = build(R1, R2, R3, C, L)
    if orientation in ("inverse", "dual-inverse"):
        net = frequency_inverse(net)
    if orientation in ("dual", "dual-inverse"):
        net = dual(net)
    num, den = _impedance_coefficients(net)
    rs = synthesize(num, den, kind="impedance")
    wanted = name if orientation == "base" else f"{name} {orientation}"
    names = [r.name for r in rs]
    if wanted not in names:
        # The same network can come out under another quartet member's name when the target
        # also meets that member's condition (a duplicate is listed once), or, when the values
        # put a pole and a zero within 1e-9 of each other, as a verified lower-order network.
        same = any(str(r.network) == str(renumbered(net)) for r in rs)
        assert same or rs[0].element_count < 5, names
        return
    got = rs.pick(wanted).network
    assert str(got) == str(renumbered(net))
    np.testing.assert_allclose(
        [element_value(e) for e in got.elements()], [element_value(e) for e in net.elements()], rtol=1e-6
    )


def test_js_conditions_match_table_2() -> None:
    net = _js_a(1.0, 2.0, 0.5, 0.3, 4.0)
    num, den = _impedance_coefficients(net)
    q = jiang_smith(num, den, kind="impedance")
    assert q.Kc > 0 and q.W >= 1 and q.lambda_z >= 0
    assert q.table2_row == "Kc >= 0, W >= 1, lambda_c >= 0"
    r = synthesize(num, den, kind="impedance").pick("JS-A")
    assert r.condition == "Kc >= 0, W >= 1, lambda_Z >= 0" and r.family == "Kc >= 0"


# ---------------------------------------------------------------------------- reduced variants, general procedure
def test_reduced_element_variants() -> None:
    # lambda_Z = 0: the shunt R2 of JS-A opens, leaving four elements.
    net = Resistor(1.0) + (Capacitor(0.3) | (Resistor(0.5) + Inductor(4.0)))
    num, den = _impedance_coefficients(net)
    q = jiang_smith(num, den, kind="impedance")
    assert abs(q.lambda_z) < 1e-9
    rs = synthesize(num, den, kind="impedance")
    assert rs[0].element_count == 4 and rel_err(rs[0].network, num, den, "impedance") < 1e-9
    # An RC admittance with Y(0) = 0: Foster I has no parallel resistor, four elements.
    rc = synthesize([1.0, 2.0, 0.0], [1.0, 4.0, 3.0])
    assert rc[0].element_count == 4 and rc[0].reactive == 2
    # First order and constant.
    assert synthesize([1.0, 2.0], [3.0, 1.0])[0].element_count == 3
    only = synthesize([2.0], [1.0], kind="impedance")
    assert len(only) == 1 and str(only[0].network) == "R1" and only[0].values() == {"R1": 2.0}


def test_a_non_regular_biquadratic_needs_bott_duffin() -> None:
    num, den = [1.0, 1.0, 4.0], [1.0, 1.0, 1.0]
    q = jiang_smith(num, den, kind="impedance")
    assert q.Kc > 0 and q.lambda_c < 0 and not q.regular
    rs = synthesize(num, den, kind="impedance")
    assert [r.name for r in rs] == ["Bott-Duffin"]
    bd = rs[0]
    # Z is a minimum function (min Re Z(jw) = 0 inside the band): the classical eight elements.
    assert (bd.resistors, bd.reactive) == (2, 6)
    assert rel_err(bd.network, num, den, "impedance") < 1e-12


@pytest.mark.parametrize(
    ("num", "den"),
    [
        ([1.0, 0.0, 1.0], [1.0, 0.0]),  # series L and C
        ([1.0, 0.0, 5.0, 0.0, 4.0], [2.0, 0.0, 4.0, 0.0]),  # LC with poles at 0, ±j sqrt(2), infinity
        ([1.0, 3.0, 3.0, 1.0], [1.0, 1.0, 2.0]),  # third order
    ],
)
def test_general_procedure_on_other_pr_functions(num: list[float], den: list[float]) -> None:
    r = bott_duffin(num, den, kind="impedance")
    assert rel_err(r.network, num, den, "impedance") < 1e-9


def test_verify_rejects_bad_networks() -> None:
    net = Resistor(1.0) + Capacitor(1.0)
    assert verify(net, [1.0, 1.0], [1.0, 0.0], kind="impedance") < 1e-12
    assert verify(net, [1.0, 2.0], [1.0, 0.0], kind="impedance") > 0.1


# ---------------------------------------------------------------------------- preferred values
@pytest.mark.parametrize("series", ["E24", "E96"])
def test_rounding_to_preferred_values_reports_the_built_error(series: str) -> None:
    exact = synthesize(*EQ7).pick("Foster I")
    rounded = round_to_series(exact, series)
    mantissas = set(E_SERIES[series])
    for e in rounded.network.elements():
        v = element_value(e)
        m = round(v / 10 ** math.floor(math.log10(v)), 2)
        assert m in mantissas or m == 10.0
        assert v == nearest_preferred(v, series)
    s = 1j * W
    want = np.polyval(EQ7[0], s) / np.polyval(EQ7[1], s)
    got = 1 / z_of(rounded.network, s)
    assert rounded.max_rel_error == pytest.approx(float(np.max(np.abs(got - want) / np.abs(want))), rel=0.05)
    assert rounded.max_rel_error < (0.06 if series == "E24" else 0.015)
    assert series in rounded.describe()


def test_preferred_value_tables() -> None:
    e96 = "1.00 1.02 1.05 1.07 1.10 1.13 1.15 1.18 1.21 1.24 1.27 1.30 1.33 1.37 1.40 1.43 1.47 1.50 1.54 1.58"
    assert list(E_SERIES["E96"][:20]) == [float(x) for x in e96.split()]
    assert E_SERIES["E96"][-4:] == (9.09, 9.31, 9.53, 9.76)
    assert nearest_preferred(246.86, "E24") == 240.0 and nearest_preferred(0.0433463, "E96") == 0.0432
    assert nearest_preferred(9.6, "E24") == 10.0
    with pytest.raises(ParameterError, match="series"):
        nearest_preferred(1.0, "E5")
    with pytest.raises(ParameterError, match="component value"):
        nearest_preferred(-1.0)


# ---------------------------------------------------------------------------- the fractional chain
def test_paper_network_to_integer_order() -> None:
    fo = paper_network()
    io = integer_order_network(fo)  # Oustaloup, 2 cells, [1e-3, 1e3] rad/s: Eq. 7 and Eq. 8
    assert [er.element.name for er in io.elements] == ["Ca", "Lb"]
    ca, lb = io.elements
    np.testing.assert_allclose(ca.num, 0.08 * oustaloup(0.82, 1e-3, 1e3, 2).tf()[0], rtol=1e-12)
    assert (ca.chosen.resistors, ca.chosen.reactive, lb.chosen.resistors, lb.chosen.reactive) == (3, 2, 3, 2)
    assert all(isinstance(e, (Resistor, Capacitor)) for e in ca.chosen.network.elements())
    assert all(isinstance(e, (Resistor, Inductor)) for e in lb.chosen.network.elements())
    # The substituted network equals the approximated FO network, computed by the core's own
    # substitution of the approximation into the fractional admittance.
    approx_y = fo.admittance(oustaloup_approximation(1e-3, 1e3, 2)).freqresp(W)
    got = 1 / z_of(io.network, 1j * W)
    assert float(np.max(np.abs(got - approx_y) / np.abs(approx_y))) < 1e-8
    assert io.max_rel_error < 1e-8
    np.testing.assert_allclose(io.approximated_admittance(W), approx_y, rtol=1e-9)
    np.testing.assert_allclose(io.approximated().freqresp(W), approx_y, rtol=1e-7)
    names = [e.name for e in io.network.elements()]
    assert names[0].startswith("Ca.") and "R3" in names and names[-1].startswith("Lb.")


@pytest.mark.parametrize(("method", "cells"), [("matsuda", 3), ("refined", 2), ("oustaloup", 5)])
def test_chain_with_other_methods_and_orders(method: str, cells: int) -> None:
    fo = paper_network()
    io = integer_order_network(fo, method=method, cells=cells, prefer="Cauer I")
    approx_y = fo.admittance(approximation(method, cells=cells)).freqresp(W)
    got = 1 / z_of(io.network, 1j * W)
    assert float(np.max(np.abs(got - approx_y) / np.abs(approx_y))) < 1e-6
    assert all(er.chosen.name.startswith("Cauer I") for er in io.elements)


def test_chain_refusals() -> None:
    with pytest.raises(ParameterError, match="at least one fractional element"):
        integer_order_network(Resistor(1.0) + Capacitor(1.0))
    with pytest.raises(NotPositiveRealError, match="not passive"):
        approximate_element(FracCapacitor(0.1, 1.5, "Cx"))
    with pytest.raises(ParameterError, match="realisation"):
        approximate_element(FracCapacitor(0.1, 0.5, "Cx"), prefer="Brune")
    with pytest.raises(ParameterError, match="fractional capacitor or inductor"):
        approximate_element(Resistor(1.0))


# ---------------------------------------------------------------------------- network transforms
@given(R=pos, C=pos, L=pos, w=st.floats(min_value=1e-2, max_value=1e2))
@settings(max_examples=50)
def test_dual_and_frequency_inverse(R: float, C: float, L: float, w: float) -> None:
    net = (Resistor(R) + (Capacitor(C) | Inductor(L))) | FracCapacitor(C, 0.6)
    s = np.array([1j * w])
    np.testing.assert_allclose(impedance_at(dual(net), s), admittance_at(net, s), rtol=1e-12)
    np.testing.assert_allclose(impedance_at(frequency_inverse(net), s), impedance_at(net, 1 / s), rtol=1e-12)
    swapped = replace_elements(net, lambda e: Resistor(R) if isinstance(e, Inductor) else None)
    assert sum(isinstance(e, Resistor) for e in swapped.elements()) == 2


def test_one_network_built_by_several_procedures_is_listed_once_under_each_name() -> None:
    """A first-order target: Foster I and Cauer I give the same R + (R∥L), Foster II and Cauer II
    the same R∥(R + L); the list has two networks, not four, and either name picks each."""
    from fosusp_core.synthesis import network_key

    rs = synthesize([1.0, 2.0], [1.0, 1.0])
    keys = [network_key(r.network) for r in rs]
    assert len(rs) == 2 and len(set(keys)) == 2
    assert rs[0].name.startswith("Foster I (RL) = Cauer I (RL)") and rs[1].name == "Foster II (RL) = Cauer II (RL)"
    assert rs.pick("Cauer II") is rs[1] and rs.pick("Cauer I (RL)") is rs[0] and rs.pick("Foster II") is rs[1]
    second = synthesize([0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023])  # Eq. 8: five different networks
    assert [r.name for r in second][:4] == ["Foster I (RL)", "Foster II (RL)", "Cauer I (RL)", "Cauer II (RL)"]
    assert len({network_key(r.network) for r in second}) == len(second)
