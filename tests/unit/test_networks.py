"""Networks as element trees, the paper's network both ways, and the mechatronic inerter."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.inerter import DEFAULT_KE, MechatronicInerter, ke_from_motor
from fosusp_core.networks import (
    Capacitor,
    FracCapacitor,
    FracInductor,
    Inductor,
    Resistor,
    biquadratic_coefficients,
    disagreement,
    paper_coefficients,
    paper_network,
)
from hypothesis import given
from hypothesis import strategies as st

W = np.logspace(-2, 3, 80)
pos = st.floats(min_value=1e-2, max_value=1e3)
order = st.floats(min_value=0.05, max_value=1.95)


def test_topology_prints_as_drawn() -> None:
    assert str(paper_network()) == "(Ca∥R3) + (R1∥(R2 + Lb))"
    net = (Resistor(1.0, "R1") + Capacitor(2.0, "C1")) | Inductor(3.0, "L1")
    assert str(net) == "(R1 + C1)∥L1"
    assert "C1=2 F" in net.describe()


@given(R1=pos, R2=pos, R3=pos, Ca=pos, a=order, Lb=pos, b=order)
def test_paper_network_admittance_is_exact(
    R1: float, R2: float, R3: float, Ca: float, a: float, Lb: float, b: float
) -> None:
    net = paper_network(R1=R1, R2=R2, R3=R3, Ca=Ca, a=a, Lb=Lb, b=b)
    s = 1j * W
    z = 1 / (Ca * s**a + 1 / R3) + 1 / (1 / R1 + 1 / (R2 + Lb * s**b))
    np.testing.assert_allclose(net.admittance().freqresp(W), 1 / z, rtol=1e-7)
    np.testing.assert_allclose(net.impedance().freqresp(W), z, rtol=1e-7)


def test_paper_coefficients_from_elements_are_closed_form() -> None:
    R1, R2, R3, Ca, Lb = 4.69, 0.15, 246.86, 0.08, 0.28
    k = biquadratic_coefficients(paper_network().admittance(), 0.82, 0.88)
    den = R1 * R3 * Ca * Lb
    expected = {
        "A": 1 / R1,
        "B": (R1 + R2) / (R1 * Lb),
        "C": 1 / (R1 * R3 * Ca),
        "D": (R1 + R2) / den,
        "E": 1.0,
        "F": R2 / Lb,
        "G": (R1 + R3) / (R1 * R3 * Ca),
        "H": (R3 * (R1 + R2) + R1 * R2) / den,
    }
    for key, value in expected.items():
        assert getattr(k, key) == pytest.approx(value, rel=1e-12), key


def test_element_and_coefficient_forms_disagree_as_documented() -> None:
    # docs/PHYSICS.md §3.3: with Ca = 0.08 F the printed A..H are reproduced only to within 8 %
    # (C, D, G and H, which scale with 1 / Ca), and a capacitance near 0.075 F makes them agree better.
    printed = paper_coefficients()
    d008 = disagreement(paper_network().admittance(), printed)
    d0075 = disagreement(paper_network(Ca=0.075).admittance(), printed)
    assert 0.1 < d008.max_db < 3.0
    assert d008.max_deg > 0.5
    assert d0075.max_db < d008.max_db
    k = biquadratic_coefficients(paper_network().admittance(), 0.82, 0.88)
    for key, value in {"A": 0.21, "B": 3.70, "F": 0.52}.items():
        assert abs(getattr(k, key) / value - 1) < 0.10
    assert "dB" in str(d008) and "Hz" in str(d008)


def test_biquadratic_reader_refuses_other_powers() -> None:
    with pytest.raises(ParameterError, match="only powers"):
        biquadratic_coefficients(paper_network().admittance(), 0.5, 0.5)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Resistor(-1.0, "R1"), "R1 resistance = -1.0"),
        (lambda: Capacitor(0.0, "C1"), "C1 capacitance = 0.0"),
        (lambda: FracCapacitor(0.08, 2.5, "Ca"), r"Ca order = 2.5 .*\(0, 2\)"),
        (lambda: FracInductor(0.28, 0.0, "Lb"), r"Lb order = 0.0 .*\(0, 2\)"),
        (lambda: Inductor(float("nan"), "L1"), "L1 inductance"),
    ],
)
def test_bad_element_values_name_the_element(make: object, match: str) -> None:
    with pytest.raises(ParameterError, match=match):
        make()  # type: ignore[operator]


def test_mechatronic_inerter_impedance() -> None:
    assert DEFAULT_KE == pytest.approx(7.0e3, rel=0.01)  # docs/PHYSICS.md §2
    assert ke_from_motor(0.02, 0.1, 0.104) == pytest.approx((2 * np.pi / 0.02) ** 2 * 0.0104)
    net = paper_network()
    ye = net.admittance().freqresp(W)
    s = 1j * W
    plain = MechatronicInerter(b=10.0, network=net)
    np.testing.assert_allclose(plain.impedance().freqresp(W), 10.0 * s + DEFAULT_KE * ye, rtol=1e-7)
    lossy = MechatronicInerter(b=10.0, network=net, Rm=0.5)
    np.testing.assert_allclose(lossy.impedance().freqresp(W), 10.0 * s + DEFAULT_KE * ye / (1 + 0.5 * ye), rtol=1e-7)
    coeff = MechatronicInerter(b=0.0, network=paper_coefficients(), Ke=100.0)
    np.testing.assert_allclose(coeff.impedance().freqresp(W), 100.0 * paper_coefficients().freqresp(W), rtol=1e-7)
    assert MechatronicInerter(b=5.0).electrical_impedance() is None
    with pytest.raises(ParameterError, match="b \\(inertance\\) = -1"):
        MechatronicInerter(b=-1.0)
    with pytest.raises(ParameterError, match="lead"):
        ke_from_motor(0.0, 1.0, 1.0)
