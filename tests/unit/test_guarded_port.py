"""The circuit model under the passivity guard (fosusp_core.guarded_port): answers, trips, the reason."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.guarded_port import (
    GuardedPortConfig,
    GuardedPortOutput,
    GuardedPortState,
    guarded_start,
    guarded_step,
    trip_reason,
)
from fosusp_core.quarter_car import preset

from fosusp_core import hil
from fosusp_core import passivity_observer as po

FS = 1000.0
MODEL = hil.circuit_model(preset("fo_isd"), FS)
# At the Nyquist rate with one sample of delay the force of each sample acts on a velocity of
# the other sign: the emulated port delivers energy and the guard trips within a few samples.
NYQUIST = 0.05 * (-1.0) ** np.arange(300)
GUARD = po.ObserverConfig(fs=FS, energy_limit=0.1, window=1.0, delay=0.001)


def _run(cfg: GuardedPortConfig, velocity: np.ndarray) -> list[GuardedPortOutput]:
    state = guarded_start(cfg)
    outs = []
    for v in velocity:
        out, state = guarded_step(cfg, state, float(v))
        outs.append(out)
    return outs


def _network(velocity: np.ndarray) -> list[hil.CircuitOutput]:
    """The circuit model alone, from rest."""
    state = hil.circuit_start(MODEL)
    outs = []
    for v in velocity:
        out, state = hil.circuit_step(MODEL, state, float(v))
        outs.append(out)
    return outs


def test_the_guard_trips_where_the_observer_crosses_the_limit_and_commands_zero_from_the_next_answer() -> None:
    cfg = GuardedPortConfig(model=MODEL, guard=GUARD)
    outs = _run(cfg, NYQUIST)
    net = _network(NYQUIST)
    # The observer on the forces actually commanded (the network's up to the trip, then 0).
    trip = po.observe(GUARD, [o.force for o in outs], NYQUIST).tripped_at
    assert 5 < trip < 250, trip
    # The trip is the first sample whose own force, counted, takes the delivered energy past the limit.
    assert outs[trip].observer.delivered_window > GUARD.energy_limit >= outs[trip].guard.delivered_window
    assert [o.tripped_now for o in outs] == [k == trip for k in range(len(outs))]
    assert [o.guard.tripped for o in outs] == [k > trip for k in range(len(outs))]
    assert all(o.observer.tripped for o in outs[trip:]) and not any(o.observer.tripped for o in outs[:trip])
    # Up to and including the trip sample, the network's own answer; from the next one, 0 A and 0 N.
    for o, n in zip(outs[: trip + 1], net[: trip + 1]):
        assert (o.voltage, o.current, o.force) == (n.voltage, n.current, n.force)
    assert all(o.current == 0.0 and o.force == 0.0 for o in outs[trip + 1 :])
    assert net[trip + 1].current != 0.0  # the network itself still answers: the zero is the guard's
    # The network steps on behind the guard: its voltage stays the model's.
    assert [o.voltage for o in outs] == [n.voltage for n in net]


def test_the_observer_counts_the_forces_commanded_with_the_velocities_they_act_on() -> None:
    cfg = GuardedPortConfig(model=MODEL, guard=GUARD)
    outs = _run(cfg, NYQUIST)
    state = po.observer_start(GUARD)
    for k, (o, v) in enumerate(zip(outs, NYQUIST)):
        expected, state = po.observer_step(GUARD, state, force=o.force, velocity=float(v))
        assert o.observer == expected, k
        assert o.guard == (outs[k - 1].observer if k else po.ObserverOutput(0.0, 0.0, False))


def test_a_passive_answer_never_trips_and_is_the_network_unchanged() -> None:
    t = np.arange(2000) / FS
    slow = 0.02 * np.sin(2 * np.pi * 2.0 * t)  # a slow motion: the port absorbs energy
    cfg = GuardedPortConfig(model=MODEL, guard=GUARD)
    outs = _run(cfg, slow)
    net = _network(slow)
    assert not any(o.tripped_now or o.observer.tripped for o in outs)
    assert [(o.current, o.force) for o in outs] == [(n.current, n.force) for n in net]
    assert outs[-1].observer.delivered_run < 0.0  # absorbed, not delivered
    assert max(abs(n.current) for n in net) > 1e-3  # the motion really drove the network


def test_monitor_mode_has_no_guard_and_never_trips() -> None:
    cfg = GuardedPortConfig(model=MODEL)
    outs = _run(cfg, NYQUIST)  # the history that trips the guard in emulate mode
    net = _network(NYQUIST)
    assert not any(o.tripped_now or o.guard.tripped or o.observer.tripped for o in outs)
    assert [(o.voltage, o.current, o.force) for o in outs] == [(n.voltage, n.current, n.force) for n in net]
    assert all(o.observer == po.ObserverOutput(0.0, 0.0, False) for o in outs)
    assert guarded_start(cfg).observer is None
    with pytest.raises(ParameterError, match="without one nothing trips"):
        trip_reason(cfg, outs[0], 0)


def test_the_reason_names_the_energy_the_limit_the_window_the_sample_the_time_and_the_delay() -> None:
    guard = po.ObserverConfig(fs=FS, energy_limit=0.1, window=0.5, delay=0.003)
    cfg = GuardedPortConfig(model=MODEL, guard=guard)
    velocity = 0.05 * np.cos(np.pi * np.arange(600) / 3.0)  # half a period of 3 samples: the delay's
    outs = _run(cfg, velocity)
    trip = next(k for k, o in enumerate(outs) if o.tripped_now)
    reason = trip_reason(cfg, outs[trip], trip)
    delivered = max(outs[trip].observer.delivered_run, outs[trip].observer.delivered_window)
    assert delivered > guard.energy_limit
    assert reason.startswith(f"passivity guard: the emulated port delivered {delivered:.3g} J ")
    assert "(limit 0.1 J over the run or 0.5 s)" in reason
    assert f"by sample {trip} ({trip / FS:.3f} s)" in reason
    assert "with a 3 ms loop delay; drive current to zero, actuator to rest" in reason
    assert "\n" not in reason


def test_a_step_leaves_the_state_it_was_given_valid() -> None:
    cfg = GuardedPortConfig(model=MODEL, guard=GUARD)
    state = guarded_start(cfg)
    for v in NYQUIST[:20]:
        _, state = guarded_step(cfg, state, float(v))
    kept = GuardedPortState(state.circuit.copy(), state.observer, state.guard)
    assert state.observer is not None
    forces, powers = state.observer.forces.copy(), state.observer.powers.copy()
    first, after = guarded_step(cfg, state, 0.03)
    for v in NYQUIST[:50]:
        _, after = guarded_step(cfg, after, float(v))
    np.testing.assert_array_equal(state.circuit, kept.circuit)
    np.testing.assert_array_equal(state.observer.forces, forces)
    np.testing.assert_array_equal(state.observer.powers, powers)
    assert state.guard == kept.guard
    again, _ = guarded_step(cfg, state, 0.03)
    assert again == first


def test_the_guard_runs_at_the_models_rate() -> None:
    with pytest.raises(ParameterError, match="circuit model's sample rate, 1000 Hz"):
        GuardedPortConfig(model=MODEL, guard=po.ObserverConfig(fs=2000.0, energy_limit=1.0))
