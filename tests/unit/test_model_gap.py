"""fosusp_core.model_gap: the window's expected spread against a Monte-Carlo, and the split of a
bench run's gap on offline records of the bench's sampled loop (no graph)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fosusp_core.actuation import cosine_window
from fosusp_core.errors import ParameterError
from fosusp_core.model_gap import (
    FACTORS,
    GapSplit,
    predict_run,
    road_change_cov,
    road_window_cov,
    split_gap,
    window_cov,
    window_grid,
    window_ratio_cov,
)
from fosusp_core.quarter_car import INDICES, integer_isd, passive_reference
from fosusp_core.road import iso_road
from fosusp_core.simulate import bump_ptp, rms_exact, time_response

from fosusp_core import hil, offline_loop, run_spec

FS = 1000.0
SERVO = hil.ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=0.001)  # config/bench_sim.yaml
SENSORS = hil.SensorModel(accel_noise=5e-3, laser_resolution=1e-6, load_noise=2.0, seed=1)


@pytest.fixture(scope="module")
def long_responses() -> list[dict[str, np.ndarray]]:
    """Two 2000 s passive quarter-car responses to Class C at 20 m/s, sampled at 400 Hz."""
    car = passive_reference()
    out = []
    for seed in (1, 2):
        r = time_response(car, iso_road("C", 20.0, 2000.0, fs=400.0, seed=seed))
        out.append({k: np.asarray(r[k])[4000:] for k in INDICES})  # the start-at-rest transient left out
    return out


@pytest.mark.parametrize(("seconds", "ms_tol", "rms_over"), [(0.5, 0.02, (0.0, 0.06)), (6.0, 0.06, (-0.05, 0.07))])
def test_window_spread_matches_a_monte_carlo(
    long_responses: list[dict[str, np.ndarray]], seconds: float, ms_tol: float, rms_over: tuple[float, float]
) -> None:
    fs = 400.0
    n = int(seconds * fs)
    cov = road_window_cov(passive_reference(), "C", 20.0, n, fs)
    for k in INDICES:
        ms = np.concatenate([np.mean(r[k][: (r[k].size // n) * n].reshape(-1, n) ** 2, axis=1) for r in long_responses])
        rms = np.sqrt(ms)
        ms_cov = float(ms.std(ddof=1) / ms.mean())
        rms_cov = float(rms.std(ddof=1) / rms.mean())
        # (23) is exact for the mean square; (24), its first-order RMS, errs on the wide side.
        assert 2 * cov[k] == pytest.approx(ms_cov, rel=ms_tol), (k, seconds, ms.size)
        assert rms_over[0] < cov[k] / rms_cov - 1 < rms_over[1], (k, seconds, cov[k], rms_cov)
    # Without the finite-window weights (1 - |l|/N) of (23) the short windows would be off.
    if seconds < 1:
        assert cov.working_space > 0.3


@pytest.fixture(scope="module")
def paired_responses() -> dict[str, dict[str, np.ndarray]]:
    """The integer ISD and the passive strut on the same three 2000 s Class C roads at 20 m/s, 400 Hz."""
    out: dict[str, dict[str, list[np.ndarray]]] = {"passive": {k: [] for k in INDICES}, "isd": {k: [] for k in INDICES}}
    for seed in (1, 2, 3):
        road = iso_road("C", 20.0, 2000.0, fs=400.0, seed=seed)
        for name, car in (("passive", passive_reference()), ("isd", integer_isd())):
            r = time_response(car, road)
            for k in INDICES:
                out[name][k].append(np.asarray(r[k])[4000:])
    return {name: {k: np.concatenate(v) for k, v in d.items()} for name, d in out.items()}


def _window_mean_squares(y: np.ndarray, n: int) -> np.ndarray:
    return np.mean(y[: (y.size // n) * n].reshape(-1, n) ** 2, axis=1)


def test_change_spread_matches_a_monte_carlo(paired_responses: dict[str, dict[str, np.ndarray]]) -> None:
    fs, n = 400.0, 2400  # the campaign's 6 s windows
    cov = road_change_cov(integer_isd(), passive_reference(), "C", 20.0, n, fs)
    cars = {"passive": passive_reference(), "isd": integer_isd()}
    alone = {name: road_window_cov(car, "C", 20.0, n, fs) for name, car in cars.items()}
    for k in INDICES:
        ms = {name: _window_mean_squares(y[k], n) for name, y in paired_responses.items()}
        ratio = np.sqrt(ms["isd"] / ms["passive"])
        mc = float(ratio.std(ddof=1) / ratio.mean())  # ~1000 windows: within 2-3 % of its own expectation
        # (26) is first order: it errs on the wide side, by 4-9 % here (the module notes).
        assert 0.0 < cov[k] / mc - 1.0 < 0.12, (k, cov[k], mc)
        # The same road drives both struts: the change scatters far less than either RMS ...
        independent = math.hypot(alone["passive"][k], alone["isd"][k])
        assert cov[k] < 0.75 * independent, (k, cov[k], independent)
        # ... and its mean over many windows is the exact model's change (no bias of the window).
        exact = rms_exact(integer_isd(), "C", 20.0)[k] / rms_exact(passive_reference(), "C", 20.0)[k]
        assert float(np.mean(ratio)) == pytest.approx(exact, abs=3 * mc / math.sqrt(ratio.size)), k
    assert 0.07 < cov.working_space < 0.12 and cov.tyre_load < cov.body_acc < cov.working_space


def test_ratio_cov_limits_and_bad_input() -> None:
    n = 20_000
    f = window_grid(n, FS)
    g = np.where((f >= 5.0) & (f < 45.0), 1.0, 0.0)
    one = window_cov(g, n, FS)
    assert window_ratio_cov(g, 9.0 * g, 3.0 * g, n, FS) == pytest.approx(0.0, abs=1e-6)  # b = 3 a
    assert window_ratio_cov(g, g, 0.0 * g, n, FS) == pytest.approx(math.sqrt(2.0) * one, rel=1e-9)  # independent
    # A cross PSD of pure phase (b a delayed a) is not the same as a coherent one: the lags count.
    delayed = g * np.exp(-2j * np.pi * f * 0.5)  # b = a 0.5 s later
    assert 0.1 * one < window_ratio_cov(g, g, delayed, n, FS) < math.sqrt(2.0) * one
    assert math.isnan(window_ratio_cov(np.zeros(f.size), g, 0.0 * g, n, FS))
    with pytest.raises(ParameterError, match="cross_psd"):
        window_ratio_cov(g, g, g[:-1], n, FS)
    with pytest.raises(ParameterError, match="psd_b"):
        window_ratio_cov(g, -g, g, n, FS)
    same = road_change_cov(passive_reference(), passive_reference(), "C", 20.0, 4000, FS)
    assert all(v == pytest.approx(0.0, abs=1e-6) for v in same.as_dict().values())


def test_window_cov_of_white_noise_and_bad_input() -> None:
    n = 20_000
    f = window_grid(n, FS)
    assert f[0] == 0 and f[-1] == FS / 2 and f.size - 1 >= 2 * n
    g = np.where((f >= 5.0) & (f < 45.0), 1.0, 0.0)
    assert window_cov(g, n, FS) == pytest.approx(0.5 / math.sqrt(40.0 * n / FS), rel=0.01)
    assert math.isnan(window_cov(np.zeros(f.size), n, FS))
    with pytest.raises(ParameterError, match="psd"):
        window_cov(g[:-1], n, FS)
    with pytest.raises(ParameterError, match="psd"):
        window_cov(-g, n, FS)
    with pytest.raises(ParameterError, match="window samples"):
        window_grid(0, FS)


def test_split_multiplies_back_to_the_gap() -> None:
    s = split_gap(
        0.93,
        {"on_drive": 0.94, "commanded": 0.95, "ramped": 0.99, "requested": 1.01, "exact": 1.07},
        expected_spread=0.05,
    )
    product = math.prod(1.0 + v for v in s.factors().values())
    assert product - 1.0 == pytest.approx(s.gap, rel=1e-12)
    assert list(s.factors()) == list(FACTORS)
    assert (1 + s.tracking) * (1 + s.band_limit) * (1 + s.ramps) - 1 == pytest.approx(s.road, rel=1e-12)
    assert s.window == pytest.approx(1.01 / 1.07 - 1) and s.strut == pytest.approx(0.93 / 0.94 - 1)
    no_commands = split_gap(0.93, {"on_drive": 0.94, "ramped": 0.99, "requested": 1.01, "exact": 1.07})
    assert math.isnan(no_commands.tracking) and math.isnan(no_commands.band_limit)
    assert no_commands.road == pytest.approx(s.road)
    with pytest.raises(ParameterError, match="exact"):
        split_gap(1.0, {"on_drive": 1.0, "ramped": 1.0, "requested": 1.0})
    assert isinstance(s, GapSplit)


def _bench_record(
    car: object, spec: run_spec.RunSpec, ramps: float = 1.0
) -> tuple[np.ndarray, offline_loop.LoopResponse]:
    """What the simulated bench records of a run: the commands and the sampled loop with servo and sensors."""
    z = spec.profile(FS).z
    n_ramp = round(ramps * FS)
    commands = z * cosine_window(z.size, n_ramp, n_ramp)
    return commands, offline_loop.sampled_loop(car, commands, FS, actuator=SERVO, sensors=SENSORS)  # type: ignore[arg-type]


def test_random_road_run_is_split_into_road_window_and_strut() -> None:
    car = integer_isd()
    spec = run_spec.run_spec_from_dict(
        {"road": {"type": "iso8608", "class": "C", "speed": 15.0, "duration": 5.0, "seed": 4}, "band_limit": 15.0}
    )
    commands, bench = _bench_record(car, spec)
    mask = (bench.t >= 1.0) & (bench.t <= bench.t[-1] - 1.0)
    pred = predict_run(
        car, spec, drive=bench["actuator_disp"], commanded=commands, window=mask, fs=FS, ramps=(1.0, 1.0)
    )
    assert set(pred.rms) == {"on_drive", "commanded", "ramped", "requested", "exact"} and pred.ptp == {}
    assert pred.rms["exact"] == rms_exact(car, "C", 15.0)
    for k in INDICES:
        measured = float(np.sqrt(np.mean(bench[k][mask] ** 2)))
        s = split_gap(measured, {n: v[k] for n, v in pred.rms.items()}, expected_spread=pred.window_cov[k])
        assert abs(s.strut) < 0.005, (k, s)  # the model on the measured drive is the bench
        assert abs(s.tracking) < 0.01, (k, s)  # an 80 Hz servo follows a 15 Hz road
        assert abs(s.window) < 3 * pred.window_cov[k], (k, s)
        assert 0.05 < pred.window_cov[k] < 0.4
        # (a)'s time history, drawn beside the record's: its RMS over the window is (a)'s.
        history = pred.on_drive[k]
        assert history.size == mask.size and float(np.sqrt(np.mean(history[mask] ** 2))) == pred.rms["on_drive"][k]
        assert np.max(np.abs(history - bench[k])) < 0.05 * np.max(np.abs(bench[k]))
    tyre = split_gap(
        float(np.sqrt(np.mean(bench["tyre_load"][mask] ** 2))), {n: v["tyre_load"] for n, v in pred.rms.items()}
    )
    assert tyre.band_limit < -0.1  # the wheel hop is cut by the 15 Hz band limit
    # The wrong strut in the model: the remainder shows it.
    wrong = predict_run(passive_reference(), spec, drive=bench["actuator_disp"], window=mask, fs=FS, ramps=(1.0, 1.0))
    assert "commanded" not in wrong.rms
    off = {k: float(np.sqrt(np.mean(bench[k][mask] ** 2))) / wrong.rms["on_drive"][k] - 1 for k in INDICES}
    assert off["body_acc"] < -0.03, off  # the passive strut's softer body would have shaken less


def test_bump_run_has_exact_peak_to_peak_and_no_window_spread() -> None:
    car = passive_reference()
    road = {"type": "bump", "height": 0.05, "length": 0.3, "speed": 10.0, "lead_in": 1.5, "duration": 3.0}
    spec = run_spec.run_spec_from_dict({"road": road, "band_limit": 15.0})
    commands, bench = _bench_record(car, spec)
    mask = (bench.t >= 1.0) & (bench.t <= bench.t[-1] - 1.0)
    pred = predict_run(car, spec, drive=bench["actuator_disp"], commanded=commands, window=mask, fs=FS, ramps=(1, 1))
    assert pred.window_cov.as_dict() == {k: 0.0 for k in INDICES}
    exact = bump_ptp(car, height=0.05, length=0.3, speed=10.0, method="fft")
    for k in INDICES:
        assert pred.ptp["exact"][k] == pytest.approx(exact[k], rel=2e-3), k
        assert np.ptp(bench[k]) == pytest.approx(pred.ptp["on_drive"][k], rel=0.01), k
    # Played through a 15 Hz band limit, the 33 Hz bump loses most of its body acceleration peak.
    assert pred.ptp["commanded"]["body_acc"] < 0.8 * pred.ptp["requested"]["body_acc"]
    # As it is, the bump lifts the tyre off the road, in the exact model: its tyre load exceeds
    # the static wheel load, and the prediction says so (the report warns with it).
    lift = pred.lift_off["exact"]
    assert lift.lifts and lift.static_load == pytest.approx(car.static_wheel_load)
    assert lift.exceedance > 1000.0 and 0.0 < lift.time_off < 0.05  # by 1.3 kN, for 14 ms
    assert 1.5 < lift.time < 1.6  # within the 30 ms bump after the 1.5 s lead-in, or just after it
    assert all(v.lifts for v in pred.lift_off.values())
    with pytest.raises(ParameterError, match="drive"):
        predict_run(car, spec, drive=bench["actuator_disp"][:100], window=mask, fs=FS, ramps=(1, 1))
