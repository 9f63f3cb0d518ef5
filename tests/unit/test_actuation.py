"""Actuator safety: plans are checked as emitted; stops are smooth and keep every limit."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.actuation import (
    PHASE_DONE,
    PHASE_RAMP_IN,
    PHASE_STOPPING,
    ActuatorLimits,
    UnsafeProfileError,
    cosine_window,
    finite_differences,
    next_command,
    plan_run,
    start_stream,
)
from fosusp_core.errors import ParameterError
from fosusp_core.road import band_limited, bump, iso_road
from hypothesis import given, settings
from hypothesis import strategies as st

FS = 1000.0


def _emit(plan, stop_at: int | None, extra: int = 800) -> np.ndarray:  # type: ignore[no-untyped-def]
    state, out = start_stream(), []
    for k in range(len(plan) + extra):
        cmd, state = next_command(plan, state, stop="e-stop" if stop_at is not None and k >= stop_at else "")
        out.append(cmd)
    return np.array([c.z for c in out]), out  # type: ignore[return-value]


def test_a_safe_road_streams_with_ramps_and_ends_at_rest() -> None:
    road = band_limited(iso_road("C", 20.0, 10.0, fs=FS, seed=3), 20.0)
    plan = plan_run(road.z, FS, ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=60.0))
    assert plan.z[0] == 0.0 and abs(plan.z[-1]) < 1e-4
    assert plan.phase[0] == PHASE_RAMP_IN
    z, cmds = _emit(plan, None)
    np.testing.assert_array_equal(z[: len(plan)], plan.z)
    assert cmds[-1].phase == PHASE_DONE


def test_unsafe_profile_is_refused_with_first_time_and_value() -> None:
    t = np.arange(0, 4.0, 1 / FS)
    z = np.where(t > 2.5, 0.2, 0.0) * np.sin(np.pi * np.clip(t - 2.5, 0, 1)) ** 2
    with pytest.raises(UnsafeProfileError) as err:
        plan_run(z, FS, ActuatorLimits(stroke=0.1, velocity=5.0, acceleration=100.0), ramp_out=0.2)
    e = err.value
    assert e.quantity == "stroke" and e.limit == 0.1
    assert 2.5 < e.time < 3.5 and abs(e.value) > 0.1
    assert "t = " in str(e) and "nothing was sent" in str(e)
    assert f"and peaks at {e.peak:+.6g} m at t = {e.peak_time:.4f} s" in str(e)
    fast = 0.01 * np.sin(2 * np.pi * 40 * t)  # 2.5 m/s peak velocity
    with pytest.raises(UnsafeProfileError, match="velocity"):
        plan_run(fast, FS, ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=1e4))
    with pytest.raises(UnsafeProfileError, match="acceleration"):
        plan_run(fast, FS, ActuatorLimits(stroke=0.1, velocity=5.0, acceleration=100.0))


def test_the_refusal_gives_the_peak_beside_the_first_sample_over_the_limit() -> None:
    """A bump of 30 m (millimetres typed as metres) low-passed at 15 Hz, as a campaign plays it:
    the filter's pre-ringing crosses the 0.1 m stroke first, barely; the peak, at the bump's
    crest, is a hundred times the limit, and the message says so."""
    z = band_limited(bump(30.0, 0.3, 10.0, fs=FS, lead_in=2.0, duration=5.0), 15.0).z
    with pytest.raises(UnsafeProfileError) as err:
        plan_run(z, FS, ActuatorLimits(stroke=0.1, velocity=2.0, acceleration=150.0))
    e = err.value
    assert e.quantity == "stroke" and 0.1 < abs(e.value) < 0.11 and e.time < 2.0  # before the bump starts
    windowed = z * cosine_window(z.size, 1000, 1000)  # the default 1 s ramps
    k = int(np.argmax(np.abs(windowed)))
    assert e.peak == windowed[k] and e.peak > 10.0
    assert e.peak_time == k / FS == pytest.approx(2.0 + 0.3 / 10.0 / 2, abs=2 / FS)  # the crest
    assert str(e) == (
        f"unsafe actuator profile refused: stroke {e.value:+.6g} m at t = {e.time:.4f} s exceeds the limit of "
        f"±0.1 m and peaks at {windowed[k]:+.6g} m at t = {k / FS:.4f} s; nothing was sent"
    )


def test_a_velocity_refusal_gives_the_velocity_peak() -> None:
    t = np.arange(0, 4.0, 1 / FS)
    z = 0.01 * np.sin(2 * np.pi * 40 * t)  # 2.5 m/s peak velocity
    with pytest.raises(UnsafeProfileError) as err:
        plan_run(z, FS, ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=1e4), ramp_in=1.0, ramp_out=1.0)
    e = err.value
    v, _ = finite_differences(z * cosine_window(z.size, 1000, 1000), FS)
    k = int(np.argmax(np.abs(v)))
    assert e.quantity == "velocity" and e.unit == "m/s" and abs(e.value) > 1.0 and e.time < k / FS
    assert (e.peak, e.peak_time) == (v[k], k / FS) and 2.3 < abs(e.peak) < 2.6
    assert f"and peaks at {v[k]:+.6g} m/s at t = {k / FS:.4f} s" in str(e)


def test_a_profile_that_is_not_finite_is_refused_without_a_peak() -> None:
    z = np.zeros(4000)
    z[2500] = np.nan
    with pytest.raises(UnsafeProfileError) as err:
        plan_run(z, FS, ActuatorLimits())
    assert err.value.quantity == "stroke" and err.value.time == 2.5
    assert str(err.value) == (
        "unsafe actuator profile refused: stroke +nan m at t = 2.5000 s exceeds the limit of ±0.1 m; nothing was sent"
    )


def test_bad_limits_are_refused() -> None:
    with pytest.raises(ParameterError, match="stroke = -1"):
        ActuatorLimits(stroke=-1.0)
    with pytest.raises(ParameterError, match="so a stop from"):
        ActuatorLimits(velocity=1.0, acceleration=1.0, stop_time=0.5)


def test_limits_are_given_by_name_so_no_reordering_can_swap_them() -> None:
    with pytest.raises(TypeError, match="positional"):
        ActuatorLimits(0.1, 0.5, 20.0, 0.5)  # type: ignore[call-arg]


limits_st = st.builds(
    ActuatorLimits,
    stroke=st.floats(0.03, 0.2),
    velocity=st.floats(0.3, 2.0),
    acceleration=st.floats(10.0, 200.0),
    stop_time=st.just(0.5),
).filter(lambda lim: lim.acceleration >= np.pi * lim.velocity / (2 * 0.5 * 0.98))


@settings(max_examples=200)
@given(
    limits=st.one_of(limits_st, st.just(ActuatorLimits(stroke=0.1, velocity=1.0, acceleration=60.0))),
    seed=st.integers(0, 2**16),
    scale=st.floats(0.2, 3.0),
    stop_frac=st.one_of(st.none(), st.floats(0.0, 1.0)),
)
def test_emitted_commands_never_exceed_a_limit(
    limits: ActuatorLimits, seed: int, scale: float, stop_frac: float | None
) -> None:
    road = band_limited(iso_road("C", 20.0, 3.0, fs=FS, seed=seed), 20.0)
    try:
        plan = plan_run(scale * road.z, FS, limits, ramp_in=0.5, ramp_out=0.5)
    except UnsafeProfileError as e:
        # Refused before the first sample: the refusal names a real violation of the raw plan.
        assert abs(e.value) > e.limit
        return
    stop_at = None if stop_frac is None else int(stop_frac * len(plan))
    z, cmds = _emit(plan, stop_at)
    v, a = finite_differences(z, FS)
    tol = 1e-9
    assert np.max(np.abs(z)) <= limits.stroke + tol
    assert np.max(np.abs(v)) <= limits.velocity + tol
    assert np.max(np.abs(a)) <= limits.acceleration + tol
    if stop_at is not None:
        stopping = [c for c in cmds if c.phase == PHASE_STOPPING]
        assert len(stopping) <= limits.stop_time * FS + 1
        assert abs(v[-1]) < 1e-9  # at rest
