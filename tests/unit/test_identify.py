"""Strut identification from offline records of the bench's sampled loop (fosusp_core.hil)."""

from __future__ import annotations

import dataclasses
import json
import math
import warnings
from functools import cache

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.frf import FRF, concatenate, lpm_frf, strut_frf
from fosusp_core.hil import ActuatorDynamics, SensorModel
from fosusp_core.identify import (
    BOOT_RATIO_BOUNDS,
    CHI2_LIMIT,
    MIN_SEGMENTS,
    FitError,
    FixError,
    PortRecord,
    StrutRecord,
    identify,
    identify_port,
    identify_records,
)
from fosusp_core.offline_loop import sampled_loop
from fosusp_core.quarter_car import QuarterCar, fo_isd, integer_isd, passive_reference
from fosusp_core.run_spec import run_spec_from_dict
from fosusp_core.simulate import approximation_for
from fosusp_core.strut_models import StrutModel, emulated_port_factor, strut_model

FS = 1000.0
ELEMENTS = {n: math.nan for n in ("R1", "R2", "R3", "Ca", "Lb")}
ACTUATOR = ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=1e-3)


def _road(seed: int, duration: float) -> np.ndarray:
    spec = {"road": {"type": "iso8608", "class": "C", "speed": 20.0, "duration": duration, "seed": seed}}
    return run_spec_from_dict({**spec, "band_limit": 25.0}).profile(FS).z


@cache
def _record(seed: int, duration: float, accel_noise: float, electrical: str = "built") -> StrutRecord:
    car = fo_isd()
    sensors = SensorModel(accel_noise=accel_noise, laser_resolution=1e-6, load_noise=2.0, seed=seed)
    lr = sampled_loop(car, _road(100 + seed, duration), FS, actuator=ACTUATOR, sensors=sensors, electrical=electrical)  # type: ignore[arg-type]
    return StrutRecord(lr["body_acc"], lr["working_space"], FS)


def test_the_estimate_is_the_strut_impedance() -> None:
    car = fo_isd()
    rec = _record(0, 60.0, 5e-3)
    est = strut_frf(rec.body_acc, rec.working_space, FS, ms=car.ms)
    # Against the rig's own realisation of the FO network (10 Oustaloup cells).
    true = car.strut_impedance(approximation_for(car))(2j * np.pi * est.f) / (2j * np.pi * est.f)
    err = np.abs(est.H / true - 1)
    assert est.f.min() >= 0.5 and est.f.max() <= 20.0 and est.size > 100
    assert float(np.median(err)) < 2e-3
    # The estimates' noise is honest: normalised errors of about unit RMS.
    z = np.abs(est.H - true) / est.std
    assert 0.7 < float(np.sqrt(np.mean(z**2))) < 2.0


def test_the_95_percent_intervals_cover_the_true_values_over_20_noise_seeds() -> None:
    """Element values held: k, c, b, alpha, beta fitted. The accelerometer noise is raised to
    0.3 m/s^2 RMS so that the statistical error, not the rig's 10-cell Oustaloup realisation of
    the FO network (a bias of c +0.5 %, alpha -0.0014 at the bench's 5e-3 m/s^2), is what the
    intervals have to cover."""
    car = fo_isd()
    truth = {"k": car.k, "c": car.c, "alpha": 0.82, "beta": 0.88}
    covered = dict.fromkeys(truth, 0)
    for seed in range(20):
        res = identify_records(
            [_record(seed, 30.0, 0.3)], strut_model("elements", car), ms=car.ms, fix=ELEMENTS, bootstrap=0
        )
        for name, value in truth.items():
            covered[name] += res[name].covers(value)
    print(f"\ncovered in 20 seeds: {covered}")
    assert all(n >= 17 for n in covered.values()), covered
    assert not all(n == 20 for n in covered.values()), "intervals that always cover may be too wide"


def test_k_c_alpha_beta_with_the_element_values_held() -> None:
    car = fo_isd()
    res = identify_records([_record(1, 60.0, 5e-3)], strut_model("elements", car), ms=car.ms, fix=ELEMENTS)
    assert abs(res["k"].value / car.k - 1) < 0.01
    assert abs(res["c"].value / car.c - 1) < 0.01
    assert abs(res["alpha"].value - 0.82) < 0.01 and abs(res["beta"].value - 0.88) < 0.01
    assert 0.5 < res.chi2_red < 3.0
    assert res["Ca"].fixed and res["Ca"].std == 0.0
    # The bootstrap over segments agrees with the Jacobian to within a factor of 2 or so.
    assert all(0.4 < res[n].boot_ratio < 2.5 for n in ("k", "c", "alpha", "beta"))
    assert res.correlation.shape == (5, 5)
    assert np.allclose(np.diag(res.correlation), 1.0)


def test_two_records_together_narrow_the_intervals() -> None:
    car = fo_isd()
    model = strut_model("elements", car)
    one = identify_records([_record(1, 60.0, 5e-3)], model, ms=car.ms, fix=ELEMENTS, bootstrap=0)
    two = identify_records(
        [_record(1, 60.0, 5e-3), _record(2, 60.0, 5e-3)], model, ms=car.ms, fix=ELEMENTS, bootstrap=0
    )
    assert two.frf.size == 2 * one.frf.size
    assert two["beta"].std < 0.85 * one["beta"].std


def test_the_coefficient_form_needs_c_or_a_numerator_coefficient_held() -> None:
    car = fo_isd()
    rec = _record(1, 60.0, 5e-3)
    model = strut_model("coefficients", car)
    with pytest.raises(ParameterError, match="c or one of A, B, C, D"):
        identify_records([rec], model, ms=car.ms, bootstrap=0)
    res = identify_records([rec], model, ms=car.ms, fix={"c": math.nan}, bootstrap=0)
    f = np.linspace(0.5, 20.0, 200)
    true = car.strut_velocity_impedance()
    assert true is not None
    ratio = res.electrical(f) / true(2j * np.pi * f)
    assert np.abs(20 * np.log10(np.abs(ratio))).max() < 0.5
    assert np.abs(np.degrees(np.angle(ratio))).max() < 3.0


def test_an_emulated_network_is_identified_with_the_loop_factor() -> None:
    car = integer_isd()
    sensors = SensorModel(accel_noise=5e-3, laser_resolution=1e-6, load_noise=2.0, seed=1)
    lr = sampled_loop(car, _road(3, 60.0), FS, actuator=ACTUATOR, sensors=sensors, electrical="emulated")
    rec = StrutRecord(lr["body_acc"], lr["working_space"], FS)
    held = ("R1", "R2", "R3", "Ca_n0", "Ca_d0", "Ca_d1", "Lb_n2", "Lb_d0", "Lb_d1")
    fix = {n: math.nan for n in held}
    model = strut_model("integer", car)
    res = identify_records([rec], model, ms=car.ms, fix=fix, factor=emulated_port_factor(car, FS), bootstrap=0)
    bare = identify_records([rec], model, ms=car.ms, fix=fix, bootstrap=0)
    for name in ("k", "c", "Ca_n2", "Ca_n1", "Lb_n1", "Lb_n0"):
        assert abs(res[name].value / res[name].design - 1) < 0.02, name
    # Without the one-sample lag of the emulated force, b takes it up.
    assert abs(bare["b"].value / 10.0 - 1) > 3 * abs(res["b"].value / 10.0 - 1)


def test_bad_input_is_refused_by_name() -> None:
    car = fo_isd()
    rec = _record(1, 60.0, 5e-3)
    with pytest.raises(ParameterError, match="record length"):
        strut_frf(rec.body_acc[:3000], rec.working_space[:3000], FS, ms=car.ms)
    with pytest.raises(ParameterError, match="ms"):
        strut_frf(rec.body_acc, rec.working_space, FS, ms=-1.0)
    with pytest.raises(ParameterError, match="equal length"):
        lpm_frf(rec.working_space, rec.body_acc[:-1], FS, band=(0.5, 20.0))
    with pytest.raises(ParameterError, match="parameter"):
        identify_records([rec], strut_model("elements", car), ms=car.ms, fix={"Rx": 1.0})
    with pytest.raises(ParameterError, match="topology"):
        strut_model("integer", car.with_(inerter=None))
    with pytest.raises(ParameterError, match="records"):
        identify_records([], strut_model("elements", car), ms=car.ms)


@pytest.mark.parametrize("band", [(0.5, 20.0), (0.5, 200.0), (2.0, 30.0)])
def test_the_shortest_record_the_estimate_takes_is_known_before_it_is_made(band: tuple[float, float]) -> None:
    from fosusp_core.frf import MIN_ESTIMATES, min_record_samples

    n = min_record_samples(FS, band)
    x = np.random.default_rng(0).standard_normal(n)
    assert lpm_frf(x, 2.0 * x, FS, band=band).size >= MIN_ESTIMATES
    with pytest.raises(ParameterError, match=f"at least {n / FS:.3g} s"):
        lpm_frf(x[:-1], 2.0 * x[:-1], FS, band=band)


def test_a_fit_that_cannot_converge_is_a_fit_error() -> None:
    car = fo_isd()
    est = strut_frf(_record(1, 60.0, 5e-3).body_acc, _record(1, 60.0, 5e-3).working_space, FS, ms=car.ms)
    broken = type(est)(est.f, est.H * np.nan, est.std, est.coherence, est.source)
    with pytest.raises(FitError):
        identify(broken, strut_model("elements", car), fix=ELEMENTS)


def _b_below_zero() -> tuple[QuarterCar, StrutModel, FRF]:
    """Estimates of the FO-ISD strut whose records say an inertance of -3 kg (b below its bound)."""
    car = fo_isd()
    model = strut_model("elements", car)
    f = np.linspace(0.5, 20.0, 200)
    s = 2j * np.pi * f
    h = model(model.design, s, None) - (car.inerter.b + 3.0) * s  # type: ignore[union-attr]
    rng = np.random.default_rng(0)
    std = 1e-3 * np.abs(h)
    noisy = h + std / math.sqrt(2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    return car, model, FRF(f, noisy, std, np.full(f.size, 0.99), np.zeros(f.size, dtype=np.int64))


def test_a_parameter_the_fit_leaves_on_its_bound_has_no_interval_and_is_not_determined() -> None:
    """The records say b < 0 (a mass the strut force did not account for): b ends on its lower
    bound, 0. It is held there by the bound, not by the data, so it gets no interval, is named
    undetermined, and the results file says so without a NaN in it."""
    from fosusp_bringup.identify_cmd import results_json

    car, model, frf = _b_below_zero()
    res = identify(frf, model, fix=ELEMENTS | {"alpha": math.nan, "beta": math.nan})
    b = res["b"]
    assert b.at_bound and 0.0 <= b.value < 1e-9 and not b.fixed  # a hair inside: the model stays finite
    assert math.isnan(b.std) and all(math.isnan(x) for x in b.ci)
    assert not b.determined and res.undetermined == ("b",)
    assert not b.covers(0.0)
    assert res["k"].determined and not res["k"].at_bound
    out = results_json(res, car, {"bags": []})
    row = next(p for p in out["parameters"] if p["name"] == "b")
    assert row["at_bound"] is True and row["ci95"] == [None, None] and row["std"] is None
    assert out["undetermined"] == ["b"]
    json.dumps(out, allow_nan=False)


def test_the_others_intervals_allow_for_a_parameter_on_its_bound() -> None:
    """b on its bound (as above) is not taken as held at 0: the intervals of the parameters that
    trade off against it are their marginal ones, wider than with b held there."""
    _, model, frf = _b_below_zero()
    held = ELEMENTS | {"alpha": math.nan}
    res = identify(frf, model, fix=held)
    at_zero = identify(frf, model, fix=held | {"b": 0.0})
    assert res["b"].at_bound
    widening = {n: res[n].std / at_zero[n].std for n in ("k", "c", "beta")}
    print(f"\ninterval widths against b held at 0: {widening}")
    assert all(w >= 1.0 - 1e-6 for w in widening.values()) and max(widening.values()) > 1.05


def test_an_interval_that_is_one_of_two_equally_good_fits_is_not_a_determination() -> None:
    """The coefficient form is unchanged by swapping the orders together with the coefficients
    they carry (alpha, B, F with beta, C, G). With a design that is the swapped twin of the strut
    recorded, the fit lands on one of the two: every interval that excludes its design value then
    belongs to one of two equally good fits, and is not a determination."""
    model = strut_model("coefficients", fo_isd())
    names = list(model.names)
    true = model.design.copy()
    twin = true.copy()
    for a, b in (("alpha", "beta"), ("B", "C"), ("F", "G")):
        twin[names.index(a)], twin[names.index(b)] = true[names.index(b)], true[names.index(a)]
    f = np.geomspace(0.05, 200.0, 200)
    h = model(true, 2j * np.pi * f, None)
    np.testing.assert_allclose(model(twin, 2j * np.pi * f, None), h, rtol=1e-12)
    rng = np.random.default_rng(3)
    std = 1e-5 * np.abs(h)
    noisy = h + std / math.sqrt(2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    frf = FRF(f, noisy, std, np.full(f.size, 0.99), np.zeros(f.size, dtype=np.int64))
    landed_on_design = []
    for design in (true, twin):
        res = identify(frf, dataclasses.replace(model, design=design), fix={"c": math.nan})
        excluded = {p.name for p in res.parameters if p.determined and not p.fixed and not p.covers(p.design)}
        print(f"\nexcluded {sorted(excluded)}, fits as well {res.design_fits_as_well}, undetermined {res.undetermined}")
        assert excluded <= set(res.design_fits_as_well)
        on_design = not {"alpha", "beta"} & excluded
        assert ({"alpha", "beta"} <= set(res.undetermined)) is not on_design
        landed_on_design.append(on_design)
    assert sorted(landed_on_design) == [False, True]  # the same fit both times: one design is its twin


def _needed_error(model: StrutModel, free: list[str], f: np.ndarray) -> dict[str, float]:
    """The relative error per estimate of ``model`` at ``f`` (on ``log Y``) at which the 95 %
    intervals of ``free`` (fitted together, everything else known) are 5 % wide: the
    Cramer-Rao bound, at the design."""
    s = 2j * np.pi * f
    y0 = np.log(model(model.design, s, None))
    columns = []
    for name in free:
        th = model.design.copy()
        th[model.index(name)] *= 1.0 + 1e-6
        g = (np.log(model(th, s, None)) - y0) / 1e-6  # d log Y / d log theta
        columns.append(np.concatenate([g.real, g.imag]))
    jac = np.array(columns).T
    unit_std = np.sqrt(np.diag(np.linalg.pinv(jac.T @ jac, rcond=1e-300)))
    return {n: float(0.05 / 1.96 / sd) for n, sd in zip(free, unit_std, strict=True)}


@pytest.mark.parametrize("mechanics", [False, True], ids=["port", "strut"])
def test_no_band_the_bench_can_excite_determines_the_eq_7_8_coefficients(mechanics: bool) -> None:
    """Why the integer form's out-of-band coefficients are held (issue 18's "within 5 % of Eq. 7/8").

    A 60 s record of the shipped identification spec gives 131 estimates in 0.5-20 Hz with a
    median relative error of 7e-4 (FO-ISD, the bench's sensor noise). With the ten
    coefficients free over 0.01-500 Hz (hours of record, up to the DAQ's Nyquist frequency), at
    the port or on the strut, 5 % intervals on them all would need 2,000 estimates each better
    than 1e-5 (Eq. 7's: 2e-7; Eq. 8's d0: 2.4e-9). In band, ``s^2`` is small beside ``d1 s`` in
    Eq. 7's denominator, so scaling its five coefficients together leaves ``Y`` unchanged; only
    the pole at 537 rad/s tells them apart, and R1 in series masks it. Eq. 8's ``d0`` places a
    pole at 1.5e-3 rad/s. With those six held, the four in-band coefficients need only about
    what a record gives."""
    model = strut_model("integer", integer_isd(), mechanics=mechanics)
    coefficients = [n for n in model.names if n.startswith(("Ca_", "Lb_"))]
    every = _needed_error(model, coefficients, np.geomspace(0.01, 500.0, 2000))
    print(f"\nrelative error per estimate for 5 % intervals, all ten free: {every}")
    assert len(every) == 10 and max(every.values()) < 1e-5
    assert all(every[n] < 1e-6 for n in ("Ca_n2", "Ca_n1", "Ca_n0", "Ca_d1", "Ca_d0", "Lb_d0"))
    in_band = _needed_error(model, ["Ca_n2", "Ca_n1", "Lb_n1", "Lb_n0"], np.geomspace(0.5, 20.0, 131))
    print(f"the four in-band ones, the other six held: {in_band}")
    assert min(in_band.values()) > 1e-3


def _frf_of(model: StrutModel, theta: np.ndarray, seed: int, rel: float = 1e-3) -> FRF:
    """Noisy estimates of ``model`` at ``theta`` over 0.5-20 Hz (std ``rel`` of the value)."""
    f = np.linspace(0.5, 20.0, 200)
    h = model(theta, 2j * np.pi * f, None)
    rng = np.random.default_rng(seed)
    std = rel * np.abs(h)
    noisy = h + std / math.sqrt(2) * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
    return FRF(f, noisy, std, np.full(f.size, 0.99), np.full(f.size, seed, dtype=np.int64))


def test_a_fit_with_every_free_parameter_on_a_bound_reports_them_and_does_not_fail() -> None:
    car = fo_isd()
    model = strut_model("elements", car)
    theta = model.design.copy()
    frf = _frf_of(model, theta, 0)
    frf = FRF(frf.f, frf.H - (car.inerter.b + 3.0) * 2j * np.pi * frf.f, frf.std, frf.coherence, frf.source)  # type: ignore[union-attr]
    held = {n: math.nan for n in model.names if n != "b"}
    res = identify(frf, model, fix=held, segments=[frf, frf])
    assert res.free == ("b",) and res["b"].at_bound and res.undetermined == ("b",)
    assert res.correlation.shape == (1, 1) and np.all(np.isfinite(res.fitted))


def test_an_element_driven_to_zero_leaves_the_model_and_the_bootstrap_finite() -> None:
    """An inductance the records put at 0: 1/(Lb s) at exactly 0 would be nan everywhere."""
    car = fo_isd()
    model = strut_model("elements", car)
    theta = model.design.copy()
    theta[model.index("Lb")] *= 1e-9
    segments = [_frf_of(model, theta, seed) for seed in (1, 2, 3)]
    frf = concatenate(segments)
    held = {n: math.nan for n in model.names if n not in ("Lb", "R2")}
    res = identify(frf, model, fix=held, segments=segments)
    assert np.all(np.isfinite(res.fitted)) and math.isfinite(res.residual_rms_pct)
    assert np.all(np.isfinite(res.response(frf.f)))
    lb = res["Lb"]
    print(f"\nLb {lb.value:.3g} (design {lb.design:.3g}), at bound {lb.at_bound}, ci {lb.ci}")
    assert math.isfinite(res["R2"].boot_ratio) and math.isfinite(res["R2"].std)


def test_each_parameter_has_the_range_a_held_value_must_lie_in() -> None:
    car = fo_isd()
    elements = strut_model("elements", car)
    assert [elements.allowed(n) for n in ("k", "c", "b", "R1", "Ca", "Lb", "alpha", "beta")] == [
        ">= 0 N/m", ">= 0 N s/m", ">= 0 kg", "> 0 ohm", "> 0 F s^(alpha-1)", "> 0 H s^(beta-1)",
        "0.02 .. 1.98", "0.02 .. 1.98",
    ]  # fmt: skip
    assert elements.admits("b", 0.0) and not elements.admits("R1", 0.0) and elements.admits("R1", 1e-9)
    assert elements.admits("alpha", 1.98) and not elements.admits("alpha", 1.99)
    assert not any(elements.admits("k", v) for v in (-1.0, math.inf, math.nan))
    integer = strut_model("integer", integer_isd())
    assert integer.allowed("R1") == "> 0 ohm" and integer.allowed("Ca_d0") == ">= 0"
    coefficients = strut_model("coefficients", car)
    assert coefficients.allowed("D") == ">= 0" and coefficients.admits("D", 0.0)
    with pytest.raises(ParameterError, match="one of k, c, b"):
        elements.allowed("Rx")


@pytest.mark.parametrize(
    ("name", "value", "allowed"),
    [
        ("R1", -3.0, "> 0 ohm"),
        ("Lb", 0.0, "> 0 H s^(beta-1)"),
        ("beta", 0.0, "0.02 .. 1.98"),
        ("c", -1.0, ">= 0 N s/m"),
    ],
)
def test_a_held_value_outside_its_range_is_refused_not_clipped(name: str, value: float, allowed: str) -> None:
    """Clipped, R1 = -3 was held at 0: a division by zero in the model and a fit of something else."""
    car = fo_isd()
    model = strut_model("elements", car)
    frf = _frf_of(model, model.design, 0)
    fix = ELEMENTS | {name: value}
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(FixError) as info:
            identify(frf, model, fix=fix)
    e = info.value
    assert isinstance(e, ValueError) and (e.name, e.value, e.allowed) == (f"fix {name}", value, allowed)
    assert str(e) == f"fix {name} = {value!r} is not allowed: must be {allowed}"
    # Before any estimate is made: a record far too short for the band would say so otherwise.
    short = StrutRecord(np.zeros(10), np.zeros(10), FS)
    with pytest.raises(FixError, match=f"fix {name} = "):
        identify_records([short], model, ms=car.ms, fix=fix)


def test_every_parameter_held_leaves_nothing_to_fit_and_is_refused() -> None:
    car = fo_isd()
    for model in (strut_model("elements", car), strut_model("coefficients", car)):
        frf = _frf_of(model, model.design, 0)
        every = {n: math.nan for n in model.names}
        with pytest.raises(FixError) as info:
            identify(frf, model, fix=every)
        assert info.value.name == "fix"
        assert str(info.value).endswith(
            f"must be a set that leaves at least one of this model's parameters free ({', '.join(model.names)}): "
            "with every one held nothing is left to fit"
        )
        one_free = {n: math.nan for n in model.names[1:]}
        assert identify(frf, model, fix=one_free, bootstrap=0).free == (model.names[0],)
    network = strut_model("elements", car, mechanics=False)
    port = PortRecord(np.zeros(10), np.zeros(10), FS)
    with pytest.raises(FixError, match="nothing is left to fit"):
        identify_port([port], network, fix={n: math.nan for n in network.names})


def test_a_model_that_misses_the_estimates_by_far_more_than_their_noise_does_not_fit() -> None:
    """b held at 0.88 kg (Lb's order in the suspension YAML) for a 10 kg strut: the intervals
    that come out assume a model the estimates refute; ``model_fits`` says so."""
    car = fo_isd()
    model = strut_model("elements", car)
    frf = _frf_of(model, model.design, 0)
    good = identify(frf, model, fix=ELEMENTS, bootstrap=0)
    bad = identify(frf, model, fix=ELEMENTS | {"b": 0.88}, bootstrap=0)
    assert good.chi2_red < 3 and good.model_fits
    assert bad.chi2_red > CHI2_LIMIT and not bad.model_fits


def test_estimates_too_noisy_to_test_the_model_by_are_told_apart_from_a_model_that_misses() -> None:
    """Noise of 50 % with honest std: chi-square about 1 (the noise is as estimated), yet the
    estimates check nothing. Only the residual, and the coherence where it is low, say so."""
    from fosusp_core.identify import COHERENCE_FLOOR, RESIDUAL_LIMIT_PCT

    car = fo_isd()
    model = strut_model("elements", car)
    good = identify(_frf_of(model, model.design, 0), model, fix=ELEMENTS, bootstrap=0)
    assert not good.residual_large and good.low_coherence == ()
    noisy = _frf_of(model, model.design, 0, rel=0.5)
    coherence = np.where(noisy.f >= 8.0, 0.5, 0.99)  # the octaves from 8 Hz up mostly noise
    noisy = FRF(noisy.f, noisy.H, noisy.std, coherence, noisy.source)
    res = identify(noisy, model, fix=ELEMENTS, bootstrap=0)
    assert res.model_fits and res.chi2_red < 2  # chi-square sees nothing wrong
    assert res.residual_rms_pct > RESIDUAL_LIMIT_PCT and res.residual_large
    # Octaves of the band from its lowest estimate (0.5 Hz): 8-16 Hz and the 16-20 Hz left of the next.
    assert [(lo, hi) for lo, hi, _ in res.low_coherence] == [(8.0, 16.0), (16.0, 20.0)]
    assert all(m == 0.5 < COHERENCE_FLOOR for *_, m in res.low_coherence)


def test_intervals_that_disagree_with_the_bootstrap_are_undetermined_on_enough_segments() -> None:
    car = fo_isd()
    model = strut_model("elements", car)
    segments = [_frf_of(model, model.design, seed) for seed in range(MIN_SEGMENTS)]
    res = identify(concatenate(segments), model, fix=ELEMENTS, segments=segments)
    assert res.bootstrap_checked and res.disagreeing == () and res.undetermined == ()
    lo, hi = BOOT_RATIO_BOUNDS
    assert all(lo <= res[n].boot_ratio <= hi for n in res.free)
    k = res["k"]
    assert k.determined  # its interval is narrow: only the bootstrap says it is not to be trusted
    for ratio in (lo / 2, hi * 2):
        off = dataclasses.replace(
            res, parameters=tuple(dataclasses.replace(p, boot_ratio=ratio) if p is k else p for p in res.parameters)
        )
        assert off.disagreeing == ("k",) and off.undetermined == ("k",)
        # On fewer segments the bootstrap's own spread is too rough to judge it by.
        thin = dataclasses.replace(off, segments=MIN_SEGMENTS - 1)
        assert not thin.bootstrap_checked and thin.disagreeing == () and thin.undetermined == ()


def test_determined_means_an_interval_narrower_than_the_value_not_one_that_excludes_zero() -> None:
    """``c 997.857 [99.8616, 1895.85]``: zero is outside, but the value is known to +-90 %."""
    from fosusp_core.identify import Parameter

    def param(lo: float, hi: float) -> Parameter:
        nan2 = (math.nan, math.nan)
        return Parameter("c", "N s/m", 997.857, (hi - lo) / 3.92, (lo, hi), math.nan, nan2, math.nan, 1000.0, False)

    assert not param(99.8616, 1895.85).determined
    assert not param(498.9, 1496.8).determined  # exactly +-50 %: the width equals the value
    assert param(600.0, 1400.0).determined


def test_a_passive_strut_is_k_and_c_with_no_network() -> None:
    car = passive_reference()
    model = strut_model("passive", car)
    assert model.names == ("k", "c", "b") and model.Ke == 0.0
    assert model.design.tolist() == [car.k, car.c, 0.0]
    truth = np.array([car.k * 1.02, car.c * 0.97, 0.0])
    res = identify(_frf_of(model, truth, 0), model, fix={"b": 0.0}, bootstrap=0)
    assert res.free == ("k", "c") and res.model_fits
    assert abs(res["k"].value / truth[0] - 1) < 1e-3 and abs(res["c"].value / truth[1] - 1) < 1e-3
    assert np.all(res.electrical(np.array([1.0, 10.0])) == 0)
    with pytest.raises(ParameterError, match="passive form"):
        strut_model("passive", car, mechanics=False)
