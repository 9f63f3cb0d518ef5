"""Integer-order state spaces: realisation, interconnection, discretisation, fast simulation."""

from __future__ import annotations

import subprocess
import warnings
from sys import executable

import numpy as np
import pytest
import scipy.signal as sig
from fosusp_core.errors import ParameterError, RealisationError
from fosusp_core.fotf import FOTF, from_rational, s_pow
from fosusp_core.lti import DiscreteStateSpace, StateSpace, discretise, feedback, realisation_error, realise
from fosusp_core.networks import paper_network
from fosusp_core.oustaloup import oustaloup_approximation
from fosusp_core.quarter_car import fo_isd, integer_isd
from fosusp_core.simulate import discrete_model, network_model, plant_model

from fosusp_core import lti


def _mass_spring_damper(m: float = 2.0, c: float = 3.0, k: float = 800.0) -> StateSpace:
    """Force [N] -> displacement [m], states [x, x']."""
    return StateSpace([[0.0, 1.0], [-k / m, -c / m]], [[0.0], [1.0 / m]], [[1.0, 0.0]], [[0.0]])


def _loop(sys: DiscreteStateSpace, u: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Reference: the recursion, one sample at a time."""
    x = x0.copy()
    ys = []
    for uk in u:
        ys.append(sys.Cd @ x + sys.Dd @ np.atleast_1d(uk))
        x = sys.Ad @ x + sys.Bd @ np.atleast_1d(uk)
    return np.array(ys), x


def _random_stable(n: int, m: int, p: int, seed: int, dt: float = 1e-3) -> DiscreteStateSpace:
    rng = np.random.default_rng(seed)
    q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    eig = rng.uniform(0.3, 0.9995, n)
    t = np.diag(eig) + np.triu(rng.standard_normal((n, n)), 1) * 0.3  # non-normal on purpose
    return DiscreteStateSpace(
        q @ t @ q.T, rng.standard_normal((n, m)), rng.standard_normal((p, n)), rng.standard_normal((p, m)), dt
    )


# ---------------------------------------------------------------------------- discretisation
def test_zoh_step_response_matches_the_analytic_solution() -> None:
    m, c, k, force = 2.0, 3.0, 800.0, 5.0
    dt = 1e-3
    sys = discretise(_mass_spring_damper(m, c, k), dt, "zoh")
    n = 3000
    y, _ = sys.simulate(np.full(n, force))
    t = np.arange(n) * dt
    wn = np.sqrt(k / m)
    zeta = c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - zeta**2)
    exact = force / k * (1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t)))
    np.testing.assert_allclose(y[:, 0], exact, rtol=0, atol=1e-12 * force / k)


def test_foh_is_exact_for_a_ramp_and_has_no_half_sample_lag() -> None:
    # x' = -a x + u with u = t from rest: x(t) = t / a - (1 - exp(-a t)) / a^2, exactly piecewise linear input.
    a, dt = 7.0, 0.01
    ss = StateSpace([[-a]], [[1.0]], [[1.0]], [[0.0]])
    t = np.arange(400) * dt
    exact = t / a - (1 - np.exp(-a * t)) / a**2
    foh = discretise(ss, dt, "foh")
    y, _ = foh.simulate(t, foh.state_from([0.0], [0.0]))
    np.testing.assert_allclose(y[:, 0], exact, rtol=0, atol=1e-13)
    # The zero-order hold sees the ramp half a sample late: off by about dt / (2 a) once settled.
    zoh, _ = discretise(ss, dt, "zoh").simulate(t)
    lag = (exact - zoh[:, 0])[-1]
    assert 0.95 * dt / (2 * a) < lag < 1.05 * dt / (2 * a)


@pytest.mark.parametrize("method", ["zoh", "foh"])
def test_hold_discretisations_agree_with_scipy(method: lti.DiscretisationMethod) -> None:
    ss = _mass_spring_damper()
    d = discretise(ss, 2e-3, method)
    ad, bd, cd, dd, _ = sig.cont2discrete((ss.A, ss.B, ss.C, ss.D), 2e-3, method=method)
    for got, want in ((d.Ad, ad), (d.Bd, bd), (d.Cd, cd), (d.Dd, dd)):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_tustin_has_the_bilinear_frequency_response() -> None:
    ss = _mass_spring_damper()
    dt = 2e-3
    d = discretise(ss, dt, "tustin")
    f = np.array([0.5, 3.0, 20.0, 100.0])
    # Tustin: H_d(exp(j w dt)) = H((2 / dt) tanh(j w dt / 2)) exactly.
    s_equiv = (2 / dt) * np.tanh(1j * 2 * np.pi * f * dt / 2)
    want = np.array([(ss.C @ np.linalg.solve(si * np.eye(2) - ss.A, ss.B) + ss.D)[0, 0] for si in s_equiv])
    np.testing.assert_allclose(d.freqresp(f)[:, 0, 0], want, rtol=1e-10)


def test_state_from_maps_a_rest_state_to_a_fixed_point() -> None:
    ss = _mass_spring_damper()
    x_rest, u = np.array([5.0 / 800.0, 0.0]), 5.0  # static deflection under 5 N
    methods: tuple[lti.DiscretisationMethod, ...] = ("zoh", "foh", "tustin")
    for method in methods:
        d = discretise(ss, 1e-3, method)
        xi = d.state_from(x_rest, [u])
        np.testing.assert_allclose(d.Ad @ xi + d.Bd @ [u], xi, atol=1e-15, err_msg=method)
        np.testing.assert_allclose(d.Cd @ xi + d.Dd @ [u], [x_rest[0]], rtol=1e-12, err_msg=method)


def test_bad_discretisation_settings_are_refused() -> None:
    with pytest.raises(ParameterError, match="dt"):
        discretise(_mass_spring_damper(), 0.0)
    with pytest.raises(ParameterError, match="method"):
        discretise(_mass_spring_damper(), 1e-3, "euler")  # type: ignore[arg-type]


# ---------------------------------------------------------------------------- fast simulation
@pytest.mark.parametrize("samples", [1, 7, 1024, 2048, 5000])
def test_block_simulation_equals_the_per_sample_loop(samples: int) -> None:
    sys = _random_stable(9, 2, 3, seed=samples)
    rng = np.random.default_rng(1)
    u = rng.standard_normal((samples, 2))
    x0 = rng.standard_normal(9)
    y, x_end = sys.simulate(u, x0)
    y_ref, x_ref = _loop(sys, u, x0)
    scale = np.max(np.abs(y_ref))
    assert np.max(np.abs(y - y_ref)) <= 1e-10 * scale
    assert np.max(np.abs(x_end - x_ref)) <= 1e-10 * np.max(np.abs(x_ref))


@pytest.mark.parametrize("make", [integer_isd, fo_isd])
def test_car_model_block_simulation_equals_the_loop(make: object) -> None:
    sys = discrete_model(make())  # type: ignore[operator]
    rng = np.random.default_rng(2)
    u = np.cumsum(rng.standard_normal(6000)) * 1e-4  # a random-walk road [m]
    x0 = rng.standard_normal(sys.n_states) * 1e-3
    y, x_end = sys.simulate(u, x0)
    y_ref, x_ref = _loop(sys, u, x0)
    np.testing.assert_array_less(np.max(np.abs(y - y_ref), axis=0), 1e-10 * np.max(np.abs(y_ref), axis=0))
    assert np.max(np.abs(x_end - x_ref)) <= 1e-10 * np.max(np.abs(x_ref))


def test_records_chain_through_the_final_state() -> None:
    sys = _random_stable(5, 1, 2, seed=3)
    u = np.random.default_rng(4).standard_normal(3000)
    y_all, x_all = sys.simulate(u)
    y1, x1 = sys.simulate(u[:1300])
    y2, x2 = sys.simulate(u[1300:], x1)
    np.testing.assert_allclose(np.vstack([y1, y2]), y_all, rtol=0, atol=1e-12 * np.max(np.abs(y_all)))
    np.testing.assert_allclose(x2, x_all, rtol=0, atol=1e-12 * np.max(np.abs(x_all)))


def test_state_trajectory_equals_the_loop() -> None:
    sys = _random_stable(6, 2, 1, seed=5)
    rng = np.random.default_rng(6)
    u = rng.standard_normal((1500, 2))
    x0 = rng.standard_normal(6)
    xs = sys.states(u, x0)
    x = x0.copy()
    ref = [x]
    for uk in u:
        x = sys.Ad @ x + sys.Bd @ uk
        ref.append(x)
    np.testing.assert_allclose(xs, np.array(ref), rtol=0, atol=1e-11 * np.max(np.abs(ref)))


def test_step_is_pure_and_repeated_equals_the_block_simulation() -> None:
    net = network_model(fo_isd())
    assert net is not None
    elements = [
        discretise(net, 1e-3),  # velocity -> force, for the circuit-model node
        discretise(plant_model(fo_isd()), 1e-3),  # (zr, force) -> indices, for the rig simulator
    ]
    rng = np.random.default_rng(7)
    for sys in elements:
        u = rng.standard_normal((800, sys.n_inputs)) * 0.05
        state = sys.initial_state()
        before = state.copy()
        y0, _ = sys.step(state, u[0])
        np.testing.assert_array_equal(state, before)  # not modified
        ys = []
        for uk in u:
            y, state = sys.step(state, uk)
            ys.append(y)
        y_block, x_block = sys.simulate(u)
        np.testing.assert_allclose(np.array(ys), y_block, rtol=0, atol=1e-10 * np.max(np.abs(y_block)))
        np.testing.assert_allclose(state, x_block, rtol=0, atol=1e-10 * max(1.0, np.max(np.abs(x_block))))
        np.testing.assert_array_equal(y0, ys[0])


def test_step_refuses_a_wrong_input_shape() -> None:
    sys = discretise(plant_model(fo_isd()), 1e-3)
    with pytest.raises(ParameterError, match="input sample shape"):
        sys.step(sys.initial_state(), 0.01)  # two inputs: zr and force


# ---------------------------------------------------------------------------- realisation
@pytest.mark.parametrize("cells", [2, 7, 13])
def test_realisation_reproduces_a_high_degree_network_admittance(cells: int) -> None:
    g = paper_network().admittance(oustaloup_approximation(2 * np.pi * 1e-3, 2 * np.pi * 1e3, cells))
    ss = realise(g)
    assert ss.n_states == 2 * cells
    w = np.logspace(-3, 5, 500)
    assert realisation_error(ss, g, w) < 1e-9
    assert np.all(ss.poles().real < 0)


def test_realisation_of_a_simple_function() -> None:
    g = from_rational([2.0, 1.0], [1.0, 3.0, 2.0])  # (2 s + 1) / ((s + 1)(s + 2))
    ss = realise(g)
    np.testing.assert_allclose(np.sort(ss.poles().real), [-2.0, -1.0], rtol=1e-12)
    w = np.array([0.0, 0.5, 10.0])
    np.testing.assert_allclose(ss.freqresp(w)[:, 0, 0], g.freqresp(w), rtol=1e-12)


def test_the_controller_form_is_scipys_tf2ss() -> None:
    rng = np.random.default_rng(7)
    cases = [([0.0], [2.0]), ([3.0], [2.0]), ([1e-20, 1.0, 2.0], [1.0, 3.0, 2.0]), ([0.0, 0.0], [1.0, 1.0])]
    for _ in range(300):  # degrees 0..11, coefficients over ten decades, some leading ones within 1e-14
        k = int(rng.integers(1, 12))
        den = rng.standard_normal(k) * 10 ** rng.uniform(-5, 5, k)
        num = rng.standard_normal(int(rng.integers(1, k + 1))) * 10 ** rng.uniform(-5, 5)
        if rng.random() < 0.2:
            num[0] = 1e-15 * den[0]
        cases.append((list(num), list(den)))
    for num, den in cases:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", sig.BadCoefficients)  # scipy's word on the trimmed ones
            want = sig.tf2ss(num, den)
        got = lti._controller_form(np.array(num), np.array(den))
        for w, g in zip(want, got, strict=True):
            np.testing.assert_array_equal(g, w, err_msg=f"{num} / {den}")


def test_realising_the_circuit_model_does_not_import_scipy_signal() -> None:
    # Its import takes a second, on the critical path of the circuit model's configure.
    code = (
        "import sys; from fosusp_core import hil; from fosusp_core.quarter_car import fo_isd; "
        "hil.circuit_model(fo_isd(), 1000.0); hil.rig_model(fo_isd(), 1000.0, electrical='built'); "
        "print(sorted(m for m in sys.modules if m.startswith('scipy.signal')))"
    )
    out = subprocess.run([executable, "-c", code], check=True, capture_output=True, text=True).stdout
    assert out.strip() == "[]"


def test_corrupted_realisation_is_caught(monkeypatch: pytest.MonkeyPatch) -> None:
    real_form = lti._controller_form

    def corrupted(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
        a, b, c, d = real_form(num, den)
        a = a.copy()
        a[0, -1] *= 1 + 1e-4  # a tiny error in one coefficient
        return a, b, c, d

    g = paper_network().admittance(oustaloup_approximation(2 * np.pi * 1e-3, 2 * np.pi * 1e3, 5))
    monkeypatch.setattr(lti, "_controller_form", corrupted)
    with pytest.raises(RealisationError, match="disagrees"):
        realise(g)


def test_improper_and_fractional_functions_are_refused() -> None:
    with pytest.raises(RealisationError, match=r"transfer function \(1 s\^2.*\) is improper"):
        realise(from_rational([1.0, 0.0, 0.0], [1.0, 1.0]))
    # A long polynomial is not written out: the message stays one readable line.
    with pytest.raises(RealisationError) as info:
        realise(from_rational(np.ones(52), np.ones(51)))
    assert str(info.value).startswith("transfer function (52 numerator and 51 denominator coefficients) is improper")
    assert len(str(info.value)) < 200
    with pytest.raises(ParameterError, match="orders"):
        realise(s_pow(0.5))


# ---------------------------------------------------------------------------- interconnection
def test_feedback_equals_the_closed_loop_transfer_function() -> None:
    # Plant: u1 (disturbance), u2 (actuation) -> y1 = x, y2 = x' of a mass-spring-damper.
    plant = StateSpace(
        [[0.0, 1.0], [-400.0, -1.0]],
        [[0.0, 0.0], [0.5, -0.5]],
        [[1.0, 0.0], [0.0, 1.0]],
        [[0.0, 0.0], [0.0, 0.0]],
        inputs=("d", "f"),
        outputs=("x", "v"),
    )
    damper: FOTF = from_rational([30.0, 5.0], [1.0, 40.0])  # force per velocity, with a lag
    loop = feedback(plant, realise(damper, inputs=("v",), outputs=("f",)), measured="v", actuated="f")
    assert loop.inputs == ("d",)
    w = np.logspace(-1, 3, 50)
    s = 1j * w
    # x = 0.5 (d - Z v) / (s^2 + s + 400), v = s x  =>  x / d = 0.5 / (s^2 + s + 400 + 0.5 Z s)
    want = 0.5 / (s**2 + s + 400 + 0.5 * damper.freqresp(w) * s)
    np.testing.assert_allclose(loop.freqresp(w)[:, 0, 0], want, rtol=1e-10)


def test_feedback_refuses_an_algebraic_loop() -> None:
    plant = StateSpace([[-1.0]], [[1.0, 1.0]], [[1.0]], [[0.0, 2.0]], inputs=("d", "f"), outputs=("y",))
    gain = StateSpace(np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), [[3.0]])
    with pytest.raises(ParameterError, match="algebraic loop"):
        feedback(plant, gain, measured="y", actuated="f")
