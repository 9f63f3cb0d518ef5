"""The lab's load limit detector as a streaming element: the simulated rig's check on every sample of a run."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.load_watch import (
    BenchLoadLimit,
    LoadWatch,
    LoadWatchState,
    watch_begin,
    watch_block,
    watch_end,
    watch_for_bench,
)
from fosusp_core.rig_control import load_limit_reason

CFG = LoadWatch(limit=9000.0, static_load=7232.0)


def test_the_first_crossing_of_a_run_trips_once_with_the_rigs_reason() -> None:
    loads = np.array([0.0, -1000.0, 1500.0, -1768.0, -1769.0, -3000.0])  # |7232 - x| > 9000 from x < -1768
    trip, state = watch_block(CFG, watch_begin(LoadWatchState(), "r1"), loads[:3], seq=1000)
    assert trip is None and state == LoadWatchState("r1")
    trip, state = watch_block(CFG, state, loads[3:], seq=1003)
    assert trip is not None and (trip.run_id, trip.seq) == ("r1", 1004)
    assert trip.reason == load_limit_reason(-1769.0, 7232.0, 9000.0)
    assert state.tripped and watch_block(CFG, state, loads, seq=1006) == (None, state)
    pull = watch_block(CFG, watch_begin(LoadWatchState(), "r2"), [16233.0], seq=0)[0]  # the actuator pulls
    assert pull is not None and "pushes -9001 N" in pull.reason


def test_nothing_is_watched_outside_a_run_and_each_run_starts_untripped() -> None:
    idle = LoadWatchState()
    assert watch_block(CFG, idle, [-50000.0], seq=0) == (None, idle)
    tripped = watch_block(CFG, watch_begin(idle, "r1"), [-50000.0], seq=0)[1]
    assert watch_begin(tripped, "r1") is tripped  # the run's RUNNING status, repeated
    assert watch_end(tripped, "r0") is tripped  # another run's end
    assert watch_end(tripped, "r1") == idle
    assert watch_begin(tripped, "r2") == LoadWatchState("r2")


@pytest.mark.parametrize(("limit", "static"), [(0.0, 7232.0), (-1.0, 7232.0), (float("nan"), 7232.0), (1e4, np.inf)])
def test_a_limit_or_static_load_that_is_no_force_is_refused(limit: float, static: float) -> None:
    with pytest.raises(ParameterError):
        LoadWatch(limit=limit, static_load=static)


def test_a_limit_the_channel_cannot_show_is_refused_naming_the_file_and_the_bound() -> None:
    channel = (-10000.0, 10000.0)
    assert watch_for_bench(BenchLoadLimit(17231.0, channel, "b.yaml"), 7232.0) == LoadWatch(17231.0, 7232.0)
    with pytest.raises(ParameterError) as err:
        watch_for_bench(BenchLoadLimit(17232.0, channel, "b.yaml"), 7232.0)
    msg = str(err.value)
    assert msg.startswith("b.yaml: limits.load = 17232.0 is not allowed: must be < 17232 N: tyre_load reads")
    assert "-2768 .. 17232 N" in msg
