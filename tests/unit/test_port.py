"""The measured network port (fosusp_core.port, hil.rig_port): prediction error and admittance."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.actuation import ActuatorLimits, plan_run
from fosusp_core.errors import ParameterError
from fosusp_core.port import (
    ErrorConfig,
    compare_admittance,
    error_start,
    error_step,
    port_admittance,
    prediction_error,
)
from fosusp_core.quarter_car import fo_isd, integer_isd, passive_reference
from fosusp_core.road import band_limited, iso_road
from fosusp_core.simulate import approximation_for

from fosusp_core import hil

FS = 1000.0
SERVO = hil.ActuatorDynamics(natural_frequency=80.0, damping=0.7, delay=0.001)


def _built_run(car, seconds: float):  # type: ignore[no-untyped-def]
    """The built rig on a Class C road, stepped as sim_rig does: port voltage, current, prediction."""
    limits = ActuatorLimits(stroke=0.1, velocity=1.2, acceleration=150.0, stop_time=0.5)
    road = band_limited(iso_road("C", 20.0, seconds, fs=FS, seed=1), 25.0)
    z = plan_run(road.z, FS, limits, ramp_in=1.0, ramp_out=1.0).z
    rig = hil.rig_model(car, FS, electrical="built", actuator=SERVO)
    circ = hil.circuit_model(car, FS)
    state, xn = hil.rig_start(rig, float(z[0])), hil.circuit_start(circ)
    out = np.empty((z.size, 3))
    for k in range(z.size):
        y, state = hil.rig_output(rig, state, float(z[k]))
        volts, amps = hil.rig_port(rig, state)
        predicted, xn = hil.circuit_step(circ, xn, float(y[3]))
        out[k] = volts, amps, predicted.current
        state = hil.rig_advance(rig, state, 0.0)
    return out


@pytest.mark.parametrize("car", [fo_isd(), integer_isd()], ids=lambda c: c.name)
def test_the_monitor_prediction_matches_the_built_network_within_one_percent(car) -> None:  # type: ignore[no-untyped-def]
    run = _built_run(car, 12.0)
    err = prediction_error(run[:, 2], run[:, 1])
    assert 0.05 < err < 1.0  # the zero-order hold on the velocity costs a little, not more


@pytest.mark.parametrize("car", [fo_isd(), integer_isd()], ids=lambda c: c.name)
def test_the_recorded_admittance_is_the_network_within_half_a_db_and_3_degrees(car) -> None:  # type: ignore[no-untyped-def]
    run = _built_run(car, 40.0)
    rng = np.random.default_rng(3)
    current = run[:, 1] + 0.01 * run[:, 1].std() * rng.standard_normal(run.shape[0])  # a transducer's noise
    measured = port_admittance(run[:, 0], current, FS, f_max=50.0)
    design = car.inerter.network_admittance(approximation_for(car))
    cmp = compare_admittance(measured, design, min_coherence=0.9, band=(0.5, 20.0))
    assert cmp.f.size > 500  # 40 s: 1/40 Hz bins
    assert cmp.worst_gain_db < 0.5 and cmp.worst_phase_deg < 3.0
    # The same record against a network that is 5 % off fails the check.
    wrong = compare_admittance(measured, 1.05 * design, band=(0.5, 20.0))
    assert wrong.worst_gain_db > 0.4


def test_the_port_is_only_there_with_a_built_network() -> None:
    rig = hil.rig_model(fo_isd(), FS)
    with pytest.raises(ParameterError, match="built"):
        hil.rig_port(rig, hil.rig_start(rig))
    assert hil.rig_model(passive_reference(), FS, electrical="built").port is None


def test_the_live_error_is_the_windowed_error_of_the_record() -> None:
    rng = np.random.default_rng(0)
    measured = np.sin(np.arange(3000) / 30.0)
    predicted = measured + 0.02 * rng.standard_normal(3000)
    cfg = ErrorConfig(FS, window=0.5)
    state = error_start(cfg)
    pct = []
    for p, m in zip(predicted, measured):
        e, state = error_step(cfg, state, predicted=float(p), measured=float(m))
        pct.append(e)
    for k in (499, 1234, 2999):
        assert pct[k] == pytest.approx(prediction_error(predicted[k - 499 : k + 1], measured[k - 499 : k + 1]))


def test_no_current_gives_no_error_figure_and_bad_records_are_refused() -> None:
    cfg = ErrorConfig(FS, window=0.01)
    e, _ = error_step(cfg, error_start(cfg), predicted=0.1, measured=0.0)
    assert np.isnan(e)
    with pytest.raises(ParameterError, match="carries current"):
        prediction_error([0.1, 0.2], [0.0, 0.0])
    with pytest.raises(ParameterError, match="equal length"):
        port_admittance(np.zeros(1000), np.zeros(999), FS)
    with pytest.raises(ParameterError, match="at least"):
        port_admittance(np.zeros(50), np.zeros(50), FS)
    with pytest.raises(ParameterError, match="window"):
        ErrorConfig(FS, window=0.0)
