"""The measured network port (fosusp_core.port, hil.rig_port): prediction error and admittance."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.actuation import ActuatorLimits, plan_run
from fosusp_core.errors import ParameterError
from fosusp_core.port import (
    KEEP_WINDOWS,
    ErrorConfig,
    ErrorState,
    compare_admittance,
    error_start,
    error_step,
    pairing_measure,
    pairing_predict,
    pairing_start,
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


class DictPairing:
    """The pairing as the circuit model node held it: a dict by sample number, pruned on measurement.

    :func:`pairing_predict` applies the same rule as a prediction block comes in (so that the
    predictions of a bench without port channels do not pile up); the two agree while fewer
    than ``KEEP_WINDOWS`` windows of predictions wait.
    """

    def __init__(self, cfg: ErrorConfig) -> None:
        self.cfg, self.predicted, self.state, self.pct = cfg, dict[int, float](), error_start(cfg), float("nan")

    def predict(self, seq: int, values: np.ndarray) -> None:
        for j, p in enumerate(values):
            self.predicted[seq + j] = float(p)

    def measure(self, seq: int, values: np.ndarray) -> None:
        for j, m in enumerate(values):
            p = self.predicted.pop(seq + j, None)
            if p is not None:
                self.pct, self.state = error_step(self.cfg, self.state, predicted=p, measured=float(m))
        if len(self.predicted) > 4 * self.cfg.samples:
            for k in sorted(self.predicted)[: len(self.predicted) - self.cfg.samples]:
                del self.predicted[k]


def test_predictions_and_measurements_pair_by_sample_number_across_blocks_as_the_dict_did() -> None:
    rng = np.random.default_rng(3)
    cfg = ErrorConfig(FS, window=0.2)  # 200 samples: the lag and the unmeasured stay under 4 windows
    ref, state = DictPairing(cfg), pairing_start(cfg)
    current = np.sin(np.arange(6000) / 40.0) + 0.1
    predicted = current + 0.01 * rng.standard_normal(current.size)
    seq_p = seq_m = 0
    pairs = 0
    while seq_m < 5000:
        if seq_p < 5500 and (seq_p - seq_m < 150 or rng.random() < 0.3):
            n = int(rng.integers(1, 40))
            if rng.random() > 0.05:  # a lost prediction block: those samples are passed over
                ref.predict(seq_p, predicted[seq_p : seq_p + n])
                state = pairing_predict(cfg, state, seq=seq_p, predicted=predicted[seq_p : seq_p + n])
            seq_p += n
        else:
            n = int(rng.integers(1, 60))
            if rng.random() > 0.05:  # a lost port block: its predictions wait
                before = state.seqs.size
                ref.measure(seq_m, current[seq_m : seq_m + n])
                pct, state = pairing_measure(cfg, state, seq=seq_m, measured=current[seq_m : seq_m + n])
                pairs += before - state.seqs.size
                assert pct == state.pct and (pct == ref.pct or (np.isnan(pct) and np.isnan(ref.pct)))
            seq_m += n
        assert state.seqs.tolist() == sorted(ref.predicted) and state.seqs.size <= KEEP_WINDOWS * cfg.samples
        np.testing.assert_array_equal(state.predicted, [ref.predicted[k] for k in sorted(ref.predicted)])
    assert pairs > 3000 and 0.5 < state.pct < 5.0  # most samples were paired, with a small error
    assert 0 < state.seqs.size - (seq_p - seq_m) < 2 * cfg.samples  # some predictions were never measured


def test_a_measured_block_pairs_in_its_own_order_and_passes_over_samples_with_no_prediction() -> None:
    cfg = ErrorConfig(FS, window=0.01)
    state = pairing_predict(cfg, pairing_start(cfg), seq=100, predicted=[1.0, 2.0, 3.0])
    state = pairing_predict(cfg, state, seq=103, predicted=[4.0, 5.0])
    state = pairing_predict(cfg, state, seq=90, predicted=[9.0])  # late, out of order
    state = pairing_predict(cfg, state, seq=101, predicted=[2.5])  # a second prediction replaces the first
    assert state.seqs.tolist() == [90, 100, 101, 102, 103, 104]
    assert state.predicted.tolist() == [9.0, 1.0, 2.5, 3.0, 4.0, 5.0]
    measured = [7.0, 2.0, 3.5, 4.0, 3.0]  # samples 99 .. 103: 99 has no prediction
    pct, new = pairing_measure(cfg, state, seq=99, measured=measured)
    expected, err = float("nan"), error_start(cfg)
    for p, m in zip([1.0, 2.5, 3.0, 4.0], measured[1:]):
        expected, err = error_step(cfg, err, predicted=p, measured=m)
    assert pct == expected and new.pct == expected
    np.testing.assert_array_equal(new.error.errors, err.errors)
    assert new.seqs.tolist() == [90, 104] and new.predicted.tolist() == [9.0, 5.0]
    # Nothing waiting for those samples: the error stays, nothing changes.
    again, same = pairing_measure(cfg, new, seq=99, measured=measured)
    assert again == pct and same.seqs.tolist() == [90, 104] and same.error.k == new.error.k


def test_predictions_nobody_measured_are_pruned_to_the_newest_window() -> None:
    cfg = ErrorConfig(FS, window=0.01)  # 10 samples
    n = cfg.samples
    state = pairing_start(cfg)
    state = pairing_predict(cfg, state, seq=0, predicted=np.arange(KEEP_WINDOWS * n, dtype=float))
    assert state.seqs.size == KEEP_WINDOWS * n  # exactly the limit: all kept
    _, state = pairing_measure(cfg, state, seq=10_000, measured=[1.0])  # pairs nothing
    assert state.seqs.size == KEEP_WINDOWS * n and np.isnan(state.pct)
    state = pairing_predict(cfg, state, seq=KEEP_WINDOWS * n, predicted=[99.0])  # one over: the newest window
    assert state.seqs.tolist() == list(range(KEEP_WINDOWS * n - n + 1, KEEP_WINDOWS * n + 1))
    assert state.predicted[-1] == 99.0
    # A measurement pairs with what is kept, not with what was dropped.
    pct, state = pairing_measure(cfg, state, seq=0, measured=np.ones(KEEP_WINDOWS * n - n + 1))
    assert np.isnan(pct) and state.seqs.size == n
    pct, state = pairing_measure(cfg, state, seq=KEEP_WINDOWS * n, measured=[100.0])
    assert pct == pytest.approx(1.0) and state.seqs.size == n - 1


def test_pairing_leaves_the_state_it_was_given_valid() -> None:
    cfg = ErrorConfig(FS, window=0.01)
    state = pairing_predict(cfg, pairing_start(cfg), seq=0, predicted=[1.0, 2.0, 3.0])
    seqs, values = state.seqs.copy(), state.predicted.copy()
    error = ErrorState(state.error.errors.copy(), state.error.measured.copy(), 0.0, 0.0, state.error.k)
    pct, after = pairing_measure(cfg, state, seq=0, measured=[1.1, 2.0])
    _ = pairing_predict(cfg, after, seq=3, predicted=[4.0])
    np.testing.assert_array_equal(state.seqs, seqs)
    np.testing.assert_array_equal(state.predicted, values)
    np.testing.assert_array_equal(state.error.errors, error.errors)
    assert state.error.k == error.k and np.isnan(state.pct)
    again, _ = pairing_measure(cfg, state, seq=0, measured=[1.1, 2.0])
    assert again == pct and after.seqs.tolist() == [2]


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
