"""A run's tally of samples (fosusp_core.run_tally), driven with synthetic block sequences and times."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.run_tally import (
    RIG_COUNTS_KEPT,
    RunTally,
    TallyConfig,
    TallyState,
    tally_begin,
    tally_block,
    tally_count,
    tally_end,
    tally_poll,
    tally_rig_count,
    tally_start,
)

DT = 1e-3  # sample period [s]
WAIT = 3.0  # the nodes' FLUSH_WAIT_S [s]
SIM = TallyConfig(numbers_per_run=True, quiet=WAIT, rig_wait=WAIT)
CDAQ = TallyConfig(numbers_per_run=False, quiet=WAIT, rig_wait=WAIT)


class Feed:
    """Drives a tally as a node would, keeping every tally it settles and the time [s]."""

    def __init__(self, config: TallyConfig) -> None:
        self.config = config
        self.state = tally_start(config)
        self.now = 0.0
        self.tallies: list[RunTally] = []

    def _keep(self, step: tuple[RunTally | None, TallyState]) -> RunTally | None:
        tally, self.state = step
        if tally is not None:
            self.tallies.append(tally)
        return tally

    def blocks(self, first: int, count: int, size: int = 1, *, step: float = DT) -> RunTally | None:
        """``count`` consecutive blocks of ``size`` from sample ``first``, ``step`` [s] apart."""
        got = None
        for k in range(count):
            self.now += step
            got = (
                self._keep(
                    tally_block(self.config, self.state, seq=first + k * size, size=size, period=DT, now=self.now)
                )
                or got
            )
        return got

    def begin(self, run_id: str) -> RunTally | None:
        return self._keep(tally_begin(self.config, self.state, run_id=run_id))

    def end(self, run_id: str, commanded: int, reason: str = "") -> RunTally | None:
        return self._keep(
            tally_end(self.config, self.state, run_id=run_id, commanded=commanded, reason=reason, now=self.now)
        )

    def rig(self, run_id: str, samples: int) -> RunTally | None:
        return self._keep(tally_rig_count(self.config, self.state, run_id=run_id, samples=samples, now=self.now))

    def poll(self, after: float) -> RunTally | None:
        self.now += after
        return self._keep(tally_poll(self.config, self.state, now=self.now))


def test_a_clean_run_is_settled_complete_on_its_end_report() -> None:
    f = Feed(SIM)
    f.begin("r1")
    assert f.blocks(0, 500) is None
    assert f.rig("r1", 500) is None  # no end report yet: nothing to settle
    tally = f.end("r1", 500, "finished")
    assert tally == RunTally(
        "r1", samples=500, expected=500, commanded=500, gaps=0, missed=0, reason="finished", first=0
    )
    assert tally.complete
    assert f.state.run_id == "" and f.state.samples == 0 and f.state.end is None  # ready for the next run
    assert f.poll(10 * WAIT) is None and f.tallies == [tally]  # settled once


def test_a_run_whose_first_blocks_were_lost_counts_them_as_one_gap() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(30, 470)  # samples 0..29 never came
    f.rig("r1", 500)
    assert f.end("r1", 500) is None  # 470 < 500: waits for the rest while samples may still come
    assert f.poll(WAIT - 0.01) is None
    tally = f.poll(0.02)  # nothing came for WAIT: settled with what it has
    assert tally is not None and (tally.samples, tally.expected) == (470, 500)
    assert (tally.gaps, tally.missed) == (1, 30) and not tally.complete


def test_a_gap_inside_the_run_is_counted_with_the_samples_it_missed() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 100)
    f.blocks(105, 95)  # 100..104 lost
    f.rig("r1", 200)
    assert f.end("r1", 200) is None
    tally = f.poll(WAIT + 0.01)
    assert tally is not None and (tally.samples, tally.gaps, tally.missed, tally.complete) == (195, 1, 5, False)


def test_samples_that_trail_the_end_report_complete_the_run_when_they_come() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 300)
    f.rig("r1", 500)
    assert f.end("r1", 500) is None  # the node lags: 200 samples are still on their way
    assert f.poll(0.5) is None
    assert f.blocks(300, 199) is None
    tally = f.blocks(499, 1)  # the last sample settles it, without waiting for a timer
    assert tally is not None and tally.complete and tally.samples == 500


def test_samples_that_stop_short_of_the_count_give_an_incomplete_run_after_the_quiet_wait() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 300)
    f.rig("r1", 500)
    f.end("r1", 500)
    f.blocks(300, 100, step=0.5)  # still coming, slowly: the wait restarts with each block
    assert f.tallies == []
    assert f.poll(WAIT - 0.01) is None
    tally = f.poll(0.02)
    assert tally is not None and (tally.samples, tally.expected, tally.gaps) == (400, 500, 0) and not tally.complete


def test_the_rig_count_is_waited_for_and_can_exceed_the_commands() -> None:
    """In realtime the rig may make a few samples more than it was commanded: they are the run's."""
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 500)
    assert f.end("r1", 497) is None  # every commanded sample is in, but the rig has not counted yet
    assert f.blocks(500, 3) is None
    tally = f.rig("r1", 503)
    assert tally is not None and (tally.samples, tally.expected, tally.commanded) == (503, 503, 497) and tally.complete


def test_a_rig_count_before_the_end_report_and_a_fault_counted_twice() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 200)
    f.rig("r1", 150)  # the fault, when it was detected
    f.rig("r1", 200)  # and again at the end: the count only grows
    f.rig("r1", 120)  # a stale report does not lower it
    assert f.state.rig_count("r1") == 200
    tally = f.end("r1", 180, "fault")
    assert tally is not None and (tally.expected, tally.reason, tally.complete) == (200, "fault", True)


def test_a_run_without_a_rig_count_waits_rig_wait_after_its_end() -> None:
    """The lab bench: no rig reports a count, and the cDAQ samples on after the run."""
    f = Feed(CDAQ)
    f.blocks(0, 100, 50)  # sampling before the run
    f.begin("r1")
    f.blocks(5000, 3, 50)
    assert f.end("r1", 120) is None
    f.blocks(5150, 4, 50, step=0.7)  # 2.8 s on: every commanded sample is in, but a rig may still count
    assert f.tallies == []
    tally = f.blocks(5350, 1, 50, step=0.7)  # 3.5 s: the wait is over
    assert tally is not None
    assert (tally.samples, tally.expected, tally.commanded) == (120, 120, 120)  # capped at what was expected
    assert (tally.gaps, tally.missed, tally.complete) == (0, 0, True)
    assert len(f.tallies) == 1


def test_without_a_rig_count_the_commanded_samples_are_awaited_past_rig_wait() -> None:
    f = Feed(CDAQ)
    f.begin("r1")
    f.blocks(0, 2, 50)
    f.end("r1", 120)
    assert f.poll(WAIT + 0.5) is not None  # no sample for WAIT: settled short
    assert f.tallies[0].samples == 100 and not f.tallies[0].complete


def test_a_node_that_does_not_hear_the_rig_settles_on_the_commanded_count() -> None:
    f = Feed(dataclasses.replace(SIM, rig_wait=0.0))
    f.begin("r1")
    f.blocks(0, 100)
    tally = f.end("r1", 100)
    assert tally is not None and (tally.expected, tally.complete) == (100, True)


@pytest.mark.parametrize(
    ("config", "samples", "gaps", "missed", "first"), [(SIM, 800, 2, 7100, 0), (CDAQ, 300, 0, 0, 7600)]
)
def test_per_run_and_continuous_numbering(
    config: TallyConfig, samples: int, gaps: int, missed: int, first: int
) -> None:
    """The same blocks: idle ones, a gap, the RUNNING status, the run's. Per run, the blocks taken
    before the RUNNING status are the run's and a run starts at sample 0 (this one lost its
    beginning); numbered on, the run starts at its RUNNING status and what came before is not its:
    its first sample is the first taken after the status (a record of it must hold that one)."""
    f = Feed(config)
    f.blocks(7000, 3, 100)  # taken before the status came (per run: the start of the run is lost)
    f.blocks(7400, 2, 100)  # a gap before the run's status
    f.begin("r1")
    f.blocks(7600, 3, 100)
    f.end("r1", 300)
    tally = f.poll(WAIT + 0.01)
    assert tally is not None and (tally.samples, tally.gaps, tally.missed) == (samples, gaps, missed)
    assert tally.first == first


@pytest.mark.parametrize(("config", "idle"), [(SIM, 0), (CDAQ, 700)])
def test_the_count_while_a_run_plays_rises_from_its_start_to_what_its_tally_settles(
    config: TallyConfig, idle: int
) -> None:
    """Between runs 0; from the run's RUNNING status its own samples (the idle ones numbered on are
    not its); after the end report no more than the run had (the cDAQ samples on); as settled."""
    f = Feed(config)
    f.blocks(0, idle // 100, 100)
    assert tally_count(config, f.state) == 0
    f.begin("r1")
    start = 0 if config.numbers_per_run else idle
    counts = []
    for k in range(5):
        f.blocks(start + 100 * k, 1, 100)
        counts.append(tally_count(config, f.state))
    assert counts == [100, 200, 300, 400, 500]
    f.end("r1", 450)  # the rig's count, 500, is still to come
    if not config.numbers_per_run:
        f.blocks(start + 500, 1, 100)  # the cDAQ samples on past the run's end: not the run's
    assert tally_count(config, f.state) == (500 if config.numbers_per_run else 450)
    tally = f.rig("r1", 500) or f.poll(WAIT + 0.01)
    assert tally is not None and tally.samples == 500
    assert tally_count(config, f.state) == 0  # settled: no run is tallied


def test_a_per_run_numbering_restarts_the_tally_at_sample_0() -> None:
    f = Feed(SIM)
    f.blocks(900, 5)  # the end of something else, after its tally
    f.blocks(0, 5)  # the next run's first samples, before its RUNNING status
    f.begin("r2")
    f.blocks(5, 95)
    f.rig("r2", 100)
    tally = f.end("r2", 100)
    assert tally is not None and tally.complete and (tally.samples, tally.gaps) == (100, 0)


def test_a_continuous_numbering_restarts_at_a_new_acquisition() -> None:
    f = Feed(CDAQ)
    f.blocks(0, 10, 50)
    f.begin("r1")
    f.blocks(500, 2, 50)
    f.blocks(0, 2, 50)  # a new acquisition (deactivated and activated): numbered from 0 again
    assert f.state.samples == 100 and f.state.gaps == 0


def test_repeated_and_foreign_statuses_change_nothing() -> None:
    f = Feed(SIM)
    f.begin("r1")
    f.blocks(0, 10)
    before = f.state
    f.begin("r1")  # the actuator repeats its status
    assert f.state == before
    assert f.end("other", 10) is None and f.state == before  # not the run being tallied
    assert f.end("", 10) is None and f.state == before
    f.rig("r1", 20)
    assert f.end("r1", 20) is None  # 10 < 20: waits
    pending = f.state.end
    assert f.end("r1", 10) is None and f.state.end == pending  # the first report of the end counts


def test_a_new_run_settles_the_previous_one_that_still_waits() -> None:
    f = Feed(CDAQ)
    f.begin("r1")
    f.blocks(0, 2, 50)
    f.rig("r1", 150)
    assert f.end("r1", 150) is None  # 100 of 150
    previous = f.begin("r2")
    assert previous is not None and previous.run_id == "r1" and previous.samples == 100 and not previous.complete
    assert f.state.run_id == "r2" and f.state.samples == 0  # r2's samples are its own
    f.blocks(100, 3, 50)
    assert f.end("r2", 150) is None
    tally = f.poll(WAIT + 0.01)
    assert tally is not None and tally.run_id == "r2" and tally.samples == 150


def test_idle_trimming_keeps_the_newest_idle_keep_and_nothing_is_dropped_in_a_run() -> None:
    cfg = TallyConfig(idle_keep=60.0)
    f = Feed(cfg)
    f.blocks(0, 100, 1000)  # 100 s at 1 kHz, no run
    assert f.state.samples == 60_000 and f.state.blocks == 60 and f.state.spans[0].first == 40_000
    f.begin("r")
    f.blocks(100_000, 100, 1000)
    assert f.state.samples == 160_000 and f.state.blocks == 160
    assert len(f.state.spans) == 1  # equal consecutive blocks are one span


def test_outside_a_run_the_newest_block_is_always_kept() -> None:
    f = Feed(TallyConfig(idle_keep=0.0))
    f.blocks(0, 10, 50)
    assert (f.state.blocks, f.state.samples, f.state.spans[0].first) == (1, 50, 450)


def _reference_trim(blocks: list[tuple[int, int]], idle_keep: float) -> list[tuple[int, int]]:
    """The block list a node kept before the tally: drop the oldest blocks that end before the
    newest ``idle_keep`` of samples, one at a time, never the newest."""
    seq, n = blocks[-1]
    keep_from = seq + n - int(idle_keep / DT)
    k = 0
    while k < len(blocks) - 1 and blocks[k][0] + blocks[k][1] <= keep_from:
        k += 1
    return blocks[k:]


@pytest.mark.parametrize("idle_keep", [0.0, 0.05, 0.2])
@pytest.mark.parametrize("seed", range(3))
def test_idle_trimming_drops_the_blocks_a_block_list_would(seed: int, idle_keep: float) -> None:
    """Random block sizes, gaps and restarts at 0: the tally keeps the blocks, samples and gaps
    that a list of the blocks, trimmed block by block, would."""
    rng = np.random.default_rng(seed)
    cfg = TallyConfig(idle_keep=idle_keep)
    state = tally_start(cfg)
    kept: list[tuple[int, int]] = []
    gaps = missed = 0
    seq = 0
    for _ in range(400):
        size = int(rng.choice([0, 1, 1, 1, 5, 50]))
        jump = int(rng.choice([0, 0, 0, 0, 0, 0, 3, -20])) if kept else 0
        seq = 0 if rng.random() < 0.02 else max(0, seq + jump)
        if seq == 0:
            kept, gaps, missed = [], 0, 0
        elif kept and seq != kept[-1][0] + kept[-1][1]:
            gaps, missed = gaps + 1, missed + max(0, seq - kept[-1][0] - kept[-1][1])
        kept = _reference_trim([*kept, (seq, size)], idle_keep)
        _, state = tally_block(cfg, state, seq=seq, size=size, period=DT, now=0.0)
        assert state.blocks == len(kept)
        assert state.samples == sum(n for _, n in kept)
        assert state.spans[0].first == kept[0][0]
        assert (state.gaps, state.missed) == (gaps, missed)
        seq += size


def test_the_state_given_is_not_changed() -> None:
    cfg = SIM
    state = tally_start(cfg)
    _, state = tally_begin(cfg, state, run_id="r1")
    _, state = tally_block(cfg, state, seq=0, size=10, period=DT, now=1.0)
    copy = dataclasses.replace(state)
    a = tally_block(cfg, state, seq=10, size=10, period=DT, now=1.01)
    b = tally_block(cfg, state, seq=10, size=10, period=DT, now=1.01)
    assert a == b and state == copy and state.samples == 10
    with pytest.raises(dataclasses.FrozenInstanceError):
        state.run_id = "x"  # type: ignore[misc]


def test_rig_counts_are_kept_for_the_newest_runs_only() -> None:
    f = Feed(SIM)
    for k in range(RIG_COUNTS_KEPT + 5):
        f.rig(f"r{k}", k)
    assert len(f.state.rig_counts) == RIG_COUNTS_KEPT
    assert f.state.rig_count("r0") is None and f.state.rig_count(f"r{RIG_COUNTS_KEPT + 4}") == RIG_COUNTS_KEPT + 4
    f.rig("", 10)  # no run id: ignored
    assert len(f.state.rig_counts) == RIG_COUNTS_KEPT


@pytest.mark.parametrize("field", ["quiet", "rig_wait", "idle_keep"])
@pytest.mark.parametrize("value", [-1.0, float("nan"), float("inf")])
def test_bad_settings_are_refused(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=field):
        TallyConfig(**{field: value})
    with pytest.raises(ValueError):  # the builtin it subclasses
        TallyConfig(**{field: value})


def test_a_block_of_negative_size_is_refused() -> None:
    with pytest.raises(ParameterError, match="block size"):
        tally_block(SIM, tally_start(SIM), seq=0, size=-1, period=DT, now=0.0)


def test_the_settings_are_keyword_only() -> None:
    with pytest.raises(TypeError):
        TallyConfig(True, 3.0)  # type: ignore[misc]
