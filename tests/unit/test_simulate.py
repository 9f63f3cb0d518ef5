"""Time-domain simulation against the exact frequency-domain results.

Three independent routes to the same numbers:

(a) ``rms_exact``: PSD integration of the exact fractional response, no time stepping;
(b) the integer-order state space (Oustaloup cells for the fractional elements), discretised
    exactly and simulated in blocks;
(c) the Grunwald-Letnikov reference: exact fractional derivatives, stepped in time.

A single 60 s record scatters around the ensemble RMS by 1.5-4 % (one standard deviation,
measured over 64 seeds), so (a) is compared with (b) and (c) in ways free of that scatter: the
ensemble variance of each discrete scheme under the sampled road process, computed exactly, and
a Monte Carlo average over 64 records of 60 s. (b) and (c) on the same record are compared
directly.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable

import numpy as np
import pytest
import scipy.linalg as sla
from fosusp_core.errors import ParameterError, RealisationError
from fosusp_core.grunwald import gl_derivative, gl_weights, quarter_car_gl
from fosusp_core.oustaloup import oustaloup_approximation
from fosusp_core.quarter_car import (
    INDICES,
    QuarterCar,
    fo_isd,
    frequency_response,
    integer_isd,
    passive_reference,
)
from fosusp_core.road import N0, N00, bump, iso_level, iso_road
from fosusp_core.simulate import (
    DEFAULT_BAND,
    DEFAULT_CELLS,
    Indices,
    approximation_for,
    bump_ptp,
    discrete_model,
    network_model,
    plant_model,
    quarter_car_model,
    rest_state,
    rms_exact,
    rms_time,
    time_response,
)

from fosusp_core import grunwald, lti

CLASS, SPEED, FS = "C", 20.0, 1000.0
CARS: dict[str, Callable[[], QuarterCar]] = {"passive": passive_reference, "fo_isd": fo_isd, "integer_isd": integer_isd}


def _rel(got: Indices, want: Indices) -> dict[str, float]:
    return {k: got[k] / want[k] - 1.0 for k in INDICES}


def _road_ar1(road_class: str, speed: float, fs: float) -> tuple[float, float]:
    """The sampled ISO 8608 road as z[k+1] = phi z[k] + q e[k] (exact sampling of the OU process)."""
    alpha = 2 * np.pi * N00 * speed
    beta2 = (2 * np.pi * N0) ** 2 * iso_level(road_class) * speed / 2
    var = beta2 / (2 * alpha)
    phi = math.exp(-alpha / fs)
    return phi, math.sqrt(var * (1 - phi**2))


def _ensemble_rms_state_space(sys: lti.DiscreteStateSpace, road_class: str, speed: float) -> Indices:
    """Stationary RMS of the discrete model under the sampled road: a discrete Lyapunov equation."""
    phi, q = _road_ar1(road_class, speed, sys.fs)
    n = sys.n_states
    a = np.block([[sys.Ad, sys.Bd], [np.zeros((1, n)), np.array([[phi]])]])
    g = np.zeros((n + 1, 1))
    g[-1, 0] = q
    p = sla.solve_discrete_lyapunov(a, g @ g.T)
    c = np.hstack([sys.Cd, sys.Dd])
    return Indices(*np.sqrt(np.diag(c @ p @ c.T)))


def _responses_at(car: QuarterCar, s: np.ndarray) -> dict[str, np.ndarray]:
    """The exact responses (quarter_car's closed form) at complex s, principal branch of s^q."""
    t = car.strut_impedance()(s)
    s2 = s**2
    delta = (car.mu * s2 + car.kt) * (car.ms * s2 + t) + car.ms * s2 * t
    return {
        "body_acc": car.kt * t * s2 / delta,
        "working_space": -car.kt * car.ms * s2 / delta,
        "tyre_load": -car.kt * s2 * (car.mu * (car.ms * s2 + t) + car.ms * t) / delta,
    }


def _ensemble_rms_gl(car: QuarterCar, road_class: str, speed: float, fs: float) -> Indices:
    """Stationary RMS of the GL scheme (full memory), which is exactly H(delta(z) / h), over the road spectrum."""
    phi, q = _road_ar1(road_class, speed, fs)
    theta = np.concatenate([[0.0], np.logspace(-8, np.log10(np.pi), 40000)])
    zeta = np.exp(-1j * theta)
    s = grunwald.symbol(zeta) * fs
    s[0] = 1e-300  # every index has zero DC gain
    spec = q**2 / np.abs(1 - phi * zeta) ** 2
    r = _responses_at(car, s)
    return Indices(**{k: math.sqrt(np.trapezoid(np.abs(r[k]) ** 2 * spec, theta) / np.pi) for k in INDICES})


# ---------------------------------------------------------------------------- the models
@pytest.mark.parametrize("name", sorted(CARS))
def test_car_model_matches_the_rational_car(name: str) -> None:
    car = CARS[name]()
    ss = quarter_car_model(car)
    f = np.logspace(-2, 2.5, 120)
    want = frequency_response(car, f, approximation_for(car))
    got = ss.freqresp(2 * np.pi * f)
    for i, k in enumerate(INDICES):
        np.testing.assert_allclose(got[:, i, 0], want[k], rtol=1e-7, err_msg=k)


def test_inerter_couples_the_masses() -> None:
    # With inertance b the body feels the road at once: body_acc/zr -> kt b / (ms mu + b (ms + mu)).
    car = fo_isd()
    b = car.inerter.b  # type: ignore[union-attr]
    plant = plant_model(car)
    want = car.kt * b / (car.ms * car.mu + b * (car.ms + car.mu))
    assert plant.D[0, 0] == pytest.approx(want, rel=1e-12)
    assert plant_model(passive_reference()).D[0, 0] == 0.0


def test_network_model_force_is_ke_times_current() -> None:
    car = fo_isd()
    force = network_model(car, output="force")
    current = network_model(car, output="current")
    assert force is not None and current is not None
    w = np.logspace(-2, 4, 60)
    np.testing.assert_allclose(force.freqresp(w), car.inerter.Ke * current.freqresp(w), rtol=1e-9)  # type: ignore[union-attr]
    assert network_model(passive_reference()) is None


def test_corrupted_network_realisation_is_caught_in_the_car_model(monkeypatch: pytest.MonkeyPatch) -> None:
    real_form = lti._controller_form

    def corrupted(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, ...]:
        a, b, c, d = real_form(num, den)
        return a, b * (1 + 1e-5), c, d

    monkeypatch.setattr(lti, "_controller_form", corrupted)
    with pytest.raises(RealisationError):
        quarter_car_model(fo_isd())


# ---------------------------------------------------------------------------- (a) vs (b) vs (c)
@pytest.mark.parametrize("name", sorted(CARS))
def test_time_domain_ensemble_rms_matches_exact(name: str) -> None:
    """(b) vs (a) without sampling scatter: the exact stationary RMS of the discrete model driven by
    the sampled road (the Ornstein-Uhlenbeck process that iso_road samples exactly).

    Measured at 1 kHz with the default first-order hold and 10 cells: within 0.03 % for every
    index and car (the zero-order hold would bias the tyre load by +1.4 %).
    """
    car = CARS[name]()
    got = _ensemble_rms_state_space(discrete_model(car, FS), CLASS, SPEED)
    for k, e in _rel(got, rms_exact(car, CLASS, SPEED)).items():
        assert abs(e) < 0.02, (k, e)


def test_gl_reference_ensemble_rms_matches_exact() -> None:
    """(c) vs (a) without sampling scatter: the GL scheme is exactly the transfer function evaluated
    at s = delta(z) / h, so its stationary RMS under the sampled road is a frequency integral.

    Measured at 1 kHz: within 0.05 %.
    """
    car = fo_isd()
    got = _ensemble_rms_gl(car, CLASS, SPEED, FS)
    for k, e in _rel(got, rms_exact(car, CLASS, SPEED)).items():
        assert abs(e) < 0.02, (k, e)


@pytest.mark.parametrize("name", ["passive", "fo_isd"])
def test_monte_carlo_rms_of_60_s_runs_matches_exact(name: str) -> None:
    """(b) vs (a) on real generated roads: one 60 s record scatters by 1.5-4 % (1 sigma) around the
    ensemble value, so the mean square over 64 independent 60 s Class C records at 20 m/s is
    compared (standard error 0.2-0.5 %). Measured: within 0.4 %.
    """
    car = CARS[name]()
    sys = discrete_model(car, FS)
    ms = np.zeros(3)
    seeds = range(64)
    for seed in seeds:
        road = iso_road(CLASS, SPEED, 60.0, fs=FS, seed=seed)
        y, _ = sys.simulate(road.z, rest_state(sys, float(road.z[0])))
        ms += np.mean(y**2, axis=0)
    got = Indices(*np.sqrt(ms / len(seeds)))
    for k, e in _rel(got, rms_exact(car, CLASS, SPEED)).items():
        assert abs(e) < 0.02, (k, e)


def test_state_space_and_gl_agree_on_the_same_60_s_road() -> None:
    """(b) vs (c) directly, and both against the exact response to the same record (FFT of the
    exact fractional transfer function). Measured: (b) vs (c) within 0.05 %, each within 0.1 %
    of the exact response.
    """
    car = fo_isd()
    road = iso_road(CLASS, SPEED, 60.0, fs=FS, seed=11)
    b = time_response(car, road)
    c = time_response(car, road, method="gl")
    exact = time_response(car, road, method="fft")
    for k, e in _rel(b.rms(), c.rms()).items():
        assert abs(e) < 0.02, (k, e)
    for run in (b, c):
        for k, e in _rel(run.rms(), exact.rms()).items():
            assert abs(e) < 0.02, (run.method, k, e)
        for k in INDICES:  # the waveforms themselves, not only their RMS
            assert np.sqrt(np.mean((run[k] - exact[k]) ** 2)) < 0.02 * exact.rms()[k], (run.method, k)


def test_approximation_converges_with_cells() -> None:
    car = fo_isd()
    f = np.logspace(-1, np.log10(50.0), 300)
    exact = frequency_response(car, f)
    road = iso_road(CLASS, SPEED, 30.0, fs=FS, seed=5)
    ref = time_response(car, road, method="fft")
    freq_err, time_err = [], []
    for cells in (2, 4, 6, 8, DEFAULT_CELLS):
        approx = oustaloup_approximation(*DEFAULT_BAND, cells)
        r = frequency_response(car, f, approx)
        freq_err.append(max(float(np.max(np.abs(r[k] / exact[k] - 1))) for k in INDICES))
        run = time_response(car, road, cells=cells)
        time_err.append(max(float(np.sqrt(np.mean((run[k] - ref[k]) ** 2)) / ref.rms()[k]) for k in INDICES))
    assert all(a > b for a, b in itertools.pairwise(freq_err)), freq_err
    assert all(a > b for a, b in itertools.pairwise(time_err)), time_err
    assert freq_err[-1] < 0.005 and time_err[-1] < 0.005


# ---------------------------------------------------------------------------- the GL reference
def test_gl_stepping_is_the_convolution_quadrature_of_the_exact_model() -> None:
    """With full memory the stepping scheme equals H(delta(z) / h) applied to the input, which
    is evaluated independently here by FFT: this checks the stepping code, not the scheme."""
    car = fo_isd()
    prof = bump(0.05, 0.3, 10.0, fs=FS, lead_in=0.2, duration=3.0)
    run = quarter_car_gl(car, prof.z, 1.0 / FS, memory=None)
    nfft = 1 << 15
    zeta = np.exp(-2j * np.pi * np.arange(nfft // 2 + 1) / nfft)
    s = grunwald.symbol(zeta) * FS
    s[0] = 1e-300
    r = _responses_at(car, s)
    spec = np.fft.rfft(prof.z, nfft)
    for k in INDICES:
        want = np.fft.irfft(r[k] * spec, nfft)[: prof.z.size]
        np.testing.assert_allclose(getattr(run, k), want, rtol=0, atol=1e-8 * np.max(np.abs(want)), err_msg=k)


def test_short_memory_changes_little() -> None:
    car = fo_isd()
    road = iso_road(CLASS, SPEED, 20.0, fs=FS, seed=3)
    full = time_response(car, road, method="gl", memory=None).rms()
    short = time_response(car, road, method="gl", memory=2.0).rms()
    for k, e in _rel(short, full).items():
        assert abs(e) < 1e-3, (k, e)


def test_substeps_refine_the_gl_run() -> None:
    car = fo_isd()
    road = iso_road(CLASS, SPEED, 10.0, fs=FS, seed=4)
    one = quarter_car_gl(car, road.z, 1 / FS)
    two = quarter_car_gl(car, road.z, 1 / FS, substeps=2)
    assert two.body_acc.shape == one.body_acc.shape
    for k in INDICES:
        rms1, rms2 = (float(np.sqrt(np.mean(getattr(r, k) ** 2))) for r in (one, two))
        assert abs(rms2 / rms1 - 1) < 2e-3, k


@pytest.mark.parametrize(("scheme", "order"), [("gl", 1), ("bdf2", 2)])
def test_gl_derivative_converges_at_its_order(scheme: grunwald.Scheme, order: int) -> None:
    q = 0.82
    errors = []
    for h in (1e-2, 5e-3, 2.5e-3):
        t = np.arange(round(1 / h) + 1) * h
        d = gl_derivative(t**2, q, h, scheme=scheme)
        exact = 2 / math.gamma(3 - q) * t[-1] ** (2 - q)
        errors.append(abs(d[-1] - exact))
    rates = [math.log2(a / b) for a, b in itertools.pairwise(errors)]
    assert all(abs(r - order) < 0.15 for r in rates), rates


def test_gl_weights_are_the_binomial_recursion() -> None:
    import differint.differint as df

    np.testing.assert_allclose(gl_weights(0.82, 200, scheme="gl"), df.GLcoeffs(0.82, 200), rtol=1e-13)
    # (3/2 - 2 z + z^2 / 2)^q: its square must be the q = 2 weights.
    half = gl_weights(1.0, 50)
    np.testing.assert_allclose(np.convolve(half, half)[:51], gl_weights(2.0, 50), atol=1e-13)


def test_gl_refuses_an_approximated_car() -> None:
    with pytest.raises(ParameterError, match="approximation"):
        time_response(integer_isd(), iso_road(CLASS, SPEED, 1.0), method="gl")


# ---------------------------------------------------------------------------- bumps and details
def test_bump_ptp_time_domain_agrees_with_the_exact_fft_response() -> None:
    """Paper's bump (0.05 m x 0.3 m at 10 m/s). Measured: state space within 0.2 % of the exact
    FFT response, GL within 0.5 %; the FO-ISD lowers the body-acceleration peak-to-peak."""
    results = {}
    for name in ("passive", "fo_isd"):
        car = CARS[name]()
        exact = bump_ptp(car, method="fft")
        for method in ("foh", "gl"):
            got = bump_ptp(car, method=method)  # type: ignore[arg-type]
            assert all(math.isfinite(v) and v > 0 for v in got.as_dict().values())
            for k, e in _rel(got, exact).items():
                assert abs(e) < 0.02, (name, method, k, e)
        results[name] = exact
    assert results["fo_isd"].body_acc < results["passive"].body_acc


@pytest.mark.parametrize("method", ["foh", "zoh", "tustin", "gl", "fft"])
def test_runs_start_at_rest_on_the_first_road_sample(method: str) -> None:
    t = np.arange(3000) / FS
    r = time_response(fo_isd(), (t, np.full(t.size, 0.03)), method=method)  # type: ignore[arg-type]
    assert np.max(np.abs(r.body_acc)) < 1e-8
    assert np.max(np.abs(r.working_space)) < 1e-10
    assert np.max(np.abs(r.tyre_load)) < 1e-5


def test_rms_time_is_the_rms_of_the_time_response() -> None:
    car = passive_reference()
    road = iso_road(CLASS, SPEED, 10.0, seed=2)
    r = time_response(car, road)
    assert rms_time(car, road, discard=2.0) == r.rms(2.0)
    k = int(2.0 * FS)
    assert r.rms(2.0).body_acc == pytest.approx(float(np.sqrt(np.mean(r.body_acc[k:] ** 2))), rel=1e-12)
    assert r.ptp().tyre_load == pytest.approx(float(np.ptp(r.tyre_load)))


def test_bad_records_and_methods_are_refused() -> None:
    car = passive_reference()
    t = np.array([0.0, 0.001, 0.003, 0.004])
    with pytest.raises(ParameterError, match="time step"):
        time_response(car, (t, np.zeros(4)))
    t = np.arange(100) / FS
    with pytest.raises(ParameterError, match="method"):
        time_response(car, (t, np.zeros(100)), method="euler")  # type: ignore[arg-type]
    with pytest.raises(ParameterError, match="discard"):
        time_response(car, (t, np.zeros(100))).rms(discard=5.0)
