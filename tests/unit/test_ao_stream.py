"""The AO command guard: starts from the held value, ramps within the limits, refuses jumps."""

from __future__ import annotations

import numpy as np
import pytest
from bench_nodes.backends.ao_stream import (
    RAMP_SHARE,
    guard_extend,
    guard_start,
    guard_step,
    is_moving,
    move_samples,
)
from fosusp_core.actuation import ActuatorLimits, finite_differences, next_command, plan_run, start_stream

FS = 1000.0
LIMITS = ActuatorLimits(stroke=0.04, velocity=0.5, acceleration=50.0, stop_time=0.5)


def _steps(z0: float, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Velocity and acceleration of ``z`` after rest at ``z0``, as the actuator sees them."""
    v, a = finite_differences(np.concatenate(([z0, z0], z)) - z0, FS)
    return v[2:], a[2:]


@pytest.mark.parametrize(("z0", "z1"), [(0.0, 0.0123), (0.03, -0.038), (-0.02, -0.0199), (0.01, 0.01)])
def test_a_move_goes_rest_to_rest_within_half_of_each_limit(z0: float, z1: float) -> None:
    z = move_samples(z0, z1, FS, LIMITS)
    assert z[-1] == z1
    v, a = _steps(z0, np.concatenate((z, [z1, z1])))
    assert np.max(np.abs(v)) <= RAMP_SHARE * LIMITS.velocity + 1e-12
    assert np.max(np.abs(a)) <= RAMP_SHARE * LIMITS.acceleration + 1e-9
    assert abs(v[-1]) < 1e-12  # at rest at the end


def test_a_plan_from_where_the_ao_rests_is_passed_unchanged() -> None:
    t = np.arange(0, 2.0, 1 / FS)
    plan = plan_run(0.01 * np.sin(2 * np.pi * 2.0 * t), FS, LIMITS, ramp_in=0.3, ramp_out=0.3)
    out, source, guard, refused = guard_step(guard_start(0.0), plan.z, FS, LIMITS)
    assert refused == "" and np.array_equal(out, plan.z) and np.array_equal(source, np.arange(plan.z.size))
    assert (guard.z_prev, guard.z_last) == (plan.z[-2], plan.z[-1])


def test_a_run_from_zero_after_a_stop_elsewhere_is_led_in_by_a_ramp() -> None:
    held = 0.0137  # a stop came to rest here (z0 + v0 T / 2)
    t = np.arange(0, 1.0, 1 / FS)
    plan = plan_run(0.005 * np.sin(2 * np.pi * 3.0 * t), FS, LIMITS, ramp_in=0.3, ramp_out=0.3)
    guard = guard_extend(guard_start(held), np.full(200, held))
    out, source, guard, refused = guard_step(guard, plan.z[:300], FS, LIMITS)
    ramp = source == 0
    n_ramp = int(np.count_nonzero(ramp))
    assert refused == "" and n_ramp > 1 and out[n_ramp - 1] == plan.z[0]  # the ramp ends on the first command
    np.testing.assert_array_equal(out[n_ramp:], plan.z[1:300])  # then the plan, unchanged
    np.testing.assert_array_equal(source, np.concatenate((np.zeros(n_ramp, dtype=np.int64), np.arange(1, 300))))
    rest, _, guard, _ = guard_step(guard, plan.z[300:], FS, LIMITS)  # the rest of the plan follows
    v, a = _steps(held, np.concatenate((out, rest)))
    assert np.max(np.abs(v)) <= LIMITS.velocity and np.max(np.abs(a)) <= LIMITS.acceleration * (1 + 1e-9)
    assert not guard.ramped


def test_a_jump_while_moving_and_a_moving_stream_after_a_ramp_are_refused() -> None:
    t = np.arange(0, 1.0, 1 / FS)
    plan = plan_run(0.01 * np.sin(2 * np.pi * 2.0 * t), FS, LIMITS, ramp_in=0.2, ramp_out=0.2)
    out, _, guard, refused = guard_step(guard_start(0.0), plan.z[:400], FS, LIMITS)
    assert refused == "" and is_moving(guard, FS, LIMITS)
    jump = plan.z[400:450] + 0.005
    out, source, guard2, refused = guard_step(guard, jump, FS, LIMITS)
    assert out.size == 0 and "command 0" in refused and "jumps while the actuator moved" in refused
    assert guard2 == guard  # nothing was taken
    # A stream already moving, 10 mm away from where the AO rests: one ramp, then its next step is refused.
    moving = 0.01 + 0.0004 * np.arange(1, 20)  # 0.4 m/s
    out, source, guard, refused = guard_step(guard_start(0.0), moving, FS, LIMITS)
    assert np.all(source == 0) and out[-1] == moving[0]  # the ramp to the first command only
    assert "command 1" in refused and "right after a lead-in ramp" in refused


def test_a_stream_starting_beyond_the_stroke_is_refused_and_non_finite_commands_hold() -> None:
    out, _, _, refused = guard_step(guard_start(0.0), np.array([0.05, 0.05]), FS, LIMITS)
    assert out.size == 0 and "beyond the stroke limit ±0.04 m" in refused
    z = np.array([1e-6, np.nan, 2e-6, np.inf, 3e-6])
    out, source, guard, refused = guard_step(guard_start(0.0), z, FS, LIMITS)
    assert refused == "" and np.array_equal(source, np.arange(5)) and guard.z_last == 3e-6
    assert np.isnan(out[1]) and np.isinf(out[3])  # passed as they are: the output stage holds and counts them


def test_a_stop_from_where_the_guard_is_and_a_hold_keep_it_consistent() -> None:
    t = np.arange(0, 1.0, 1 / FS)
    plan = plan_run(0.01 * np.sin(2 * np.pi * 2.0 * t), FS, LIMITS, ramp_in=0.2, ramp_out=0.2)
    state, z = start_stream(), []
    for k in range(600):
        cmd, state = next_command(plan, state, stop="e-stop" if k >= 350 else "")
        z.append(cmd.z)
    _, _, guard, refused = guard_step(guard_start(0.0), np.array(z), FS, LIMITS)
    assert refused == "" and not is_moving(guard, FS, LIMITS) and guard.z_last != 0.0  # at rest away from zero
    held = guard_extend(guard, np.full(10, guard.z_last))
    assert held.z_prev == held.z_last == guard.z_last
