"""Safety proof by property: 1000 random roads and limit settings, ramps, e-stops and AO volts.

Over random band-limited ISO 8608 roads (scaled to be safe or not), random actuator limits and an
e-stop at a random time, the command stream the actuator node emits
(:func:`fosusp_core.actuation.plan_run` + :func:`~fosusp_core.actuation.next_command`) never
exceeds the stroke, velocity or acceleration limit; an unsafe profile is refused before the first
sample, and the refusal names a real violation; and the volts that
:mod:`fosusp_core.command_output` makes of the stream for the INSTRON never exceed ±10 V, with the
last-line clamp never acting (the load-time check refuses any scale that could need it).
``tests/unit/test_actuation.py`` has the 200-case version without the volts path.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from fosusp_core.actuation import (
    PHASE_DONE,
    PHASE_STOPPING,
    ActuatorLimits,
    UnsafeProfileError,
    cosine_window,
    finite_differences,
    limit_margins,
    next_command,
    plan_run,
    start_stream,
    stop_samples,
)
from fosusp_core.command_output import AO_RANGE_V, CommandOutput, DisplacementScale, output_start, output_step
from fosusp_core.errors import ParameterError
from fosusp_core.road import band_limited, iso_road
from hypothesis import event, given, settings
from hypothesis import strategies as st

TOL = 1e-9


@st.composite
def limits(draw: st.DrawFn) -> ActuatorLimits:
    stop_time = draw(st.floats(0.05, 0.5))
    velocity = draw(st.floats(0.05, 2.0))
    need = math.pi * velocity / (2 * stop_time * 0.98)  # a stop from full velocity fits in stop_time
    acceleration = need * draw(st.floats(1.0, 20.0))
    return ActuatorLimits(
        stroke=draw(st.floats(0.01, 0.2)), velocity=velocity, acceleration=acceleration, stop_time=stop_time
    )


@st.composite
def outputs(draw: st.DrawFn, lim: ActuatorLimits) -> CommandOutput:
    offset = draw(st.floats(-0.5, 0.5)) * AO_RANGE_V
    frac = draw(st.floats(0.05, 1.0))  # of the largest scale the stroke allows
    sign = draw(st.sampled_from([1.0, -1.0]))
    return CommandOutput(DisplacementScale(sign * frac * (AO_RANGE_V - abs(offset)) / lim.stroke, offset), lim)


def _emit(plan, stop_at: int | None) -> tuple[np.ndarray, list]:  # type: ignore[no-untyped-def,type-arg]
    """Stream the plan as the actuator node does; from ``stop_at`` on, an e-stop is requested."""
    state, cmds = start_stream(), []
    while True:
        cmd, state = next_command(plan, state, stop="e-stop" if stop_at is not None and len(cmds) >= stop_at else "")
        if cmd.phase == PHASE_DONE:
            break
        cmds.append(cmd)
    return np.array([c.z for c in cmds]), cmds


def _real_violation(e: UnsafeProfileError, zc: np.ndarray, fs: float, lim: ActuatorLimits) -> bool:
    """Does the windowed profile really break ``e.quantity`` at ``e.time`` (independently of plan_run)?"""
    k = round(e.time * fs)
    v, a = finite_differences(zc, fs)
    if e.quantity == "stroke":
        return abs(zc[k]) > lim.stroke
    if e.quantity == "velocity":
        return abs(v[k]) > lim.velocity
    if e.quantity == "acceleration":
        return abs(a[k]) > lim.acceleration
    # e-stop travel: a stop from sample k, as the stream would play it, leaves the stroke
    return bool(np.max(np.abs(stop_samples(zc[k], v[k], fs, lim))) > lim.stroke)


@settings(max_examples=1000)
@given(
    lim=limits(),
    data=st.data(),
    fs=st.sampled_from([500.0, 1000.0]),
    road_class=st.sampled_from("ABCDE"),
    seed=st.integers(0, 2**16),
    level=st.floats(0.1, 1.3),
    duration=st.floats(0.6, 1.5),
    ramp=st.floats(0.05, 0.25),
    stop_frac=st.one_of(st.none(), st.floats(0.0, 1.0)),
)
def test_no_emitted_command_or_volt_exceeds_a_limit(
    lim: ActuatorLimits,
    data: st.DataObject,
    fs: float,
    road_class: str,
    seed: int,
    level: float,
    duration: float,
    ramp: float,
    stop_frac: float | None,
) -> None:
    road = np.asarray(band_limited(iso_road(road_class, 20.0, duration, fs=fs, seed=seed), 15.0).z)
    # Scale the road to ``level`` times the largest amplitude the limits allow for the raw road
    # (the ramps lower it, the e-stop reach raises it): about 4 in 5 profiles are safe.
    rv, ra = finite_differences(road, fs)
    fit = min(
        lim.stroke / np.max(np.abs(road)),
        lim.velocity / np.max(np.abs(rv[1:])),
        lim.acceleration / np.max(np.abs(ra[2:])),
    )
    profile = level * fit * road
    try:
        plan = plan_run(profile, fs, lim, ramp_in=ramp, ramp_out=ramp)
    except UnsafeProfileError as e:
        # Refused before the first sample (no plan exists to stream), for a real violation.
        n_in = n_out = round(ramp * fs)
        zc = profile * cosine_window(profile.size, n_in, n_out)
        assert abs(e.value) > e.limit and _real_violation(e, zc, fs, lim)
        event(f"refused: {e.quantity}")
        return
    event("accepted, e-stop" if stop_frac is not None else "accepted, no stop")
    stop_at = None if stop_frac is None else int(stop_frac * len(plan))
    z, cmds = _emit(plan, stop_at)
    v, a = finite_differences(np.append(z, z[-1]), fs)  # from rest, and held at the end
    assert np.max(np.abs(z)) <= lim.stroke + TOL
    assert np.max(np.abs(v)) <= lim.velocity + TOL
    assert np.max(np.abs(a)) <= lim.acceleration + TOL
    # The margins actuator_node reports on /diagnostics, from the commands' own z, v, a: never negative.
    margins = limit_margins(max(abs(c.z) for c in cmds), max(abs(c.v) for c in cmds), max(abs(c.a) for c in cmds), lim)
    assert min(margins.values()) >= -1e-9, margins
    if stop_at is not None:
        stopping = [c for c in cmds if c.phase == PHASE_STOPPING]
        assert len(stopping) <= lim.stop_time * fs + 1  # at rest within stop_time
        assert abs(v[-1]) < 1e-9
    # The AO path: volts for the INSTRON's external command input.
    out = data.draw(outputs(lim))
    volts, state = output_step(out, output_start(out), z)
    assert np.max(np.abs(volts)) <= AO_RANGE_V
    assert state.clamps == 0  # the last-line clamp never acted: the checks came first
    np.testing.assert_allclose(out.displacement.metres(volts[0]), z, rtol=0, atol=1e-12)


@settings(max_examples=200)
@given(lim=limits(), over=st.floats(1.0001, 3.0), offset=st.floats(-0.5, 0.5))
def test_a_scale_that_could_need_more_than_10_v_is_refused_at_load_time(
    lim: ActuatorLimits, over: float, offset: float
) -> None:
    off = offset * AO_RANGE_V
    scale = over * (AO_RANGE_V - abs(off)) / lim.stroke
    with pytest.raises(ParameterError, match=r"outputs\.displacement\.scale"):
        CommandOutput(DisplacementScale(scale, off), lim)


def test_limit_margins_are_one_at_rest_zero_at_the_limit_and_refuse_bad_peaks() -> None:
    lim = ActuatorLimits(stroke=0.04, velocity=0.5, acceleration=50.0, stop_time=0.5)
    assert limit_margins(0.0, 0.0, 0.0, lim) == {"stroke": 1.0, "velocity": 1.0, "acceleration": 1.0}
    m = limit_margins(0.04, 0.25, 60.0, lim)
    assert m["stroke"] == 0.0 and m["velocity"] == 0.5 and m["acceleration"] == pytest.approx(-0.2)
    with pytest.raises(ParameterError, match="peak velocity"):
        limit_margins(0.0, -1.0, 0.0, lim)
    with pytest.raises(ParameterError, match="peak stroke"):
        limit_margins(math.nan, 0.0, 0.0, lim)
