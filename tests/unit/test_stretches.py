"""Contiguous stretches of a sampled record: split at its holes, its repeats and its mask."""

from __future__ import annotations

import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.stretches import Stretches, contiguous_stretches

FS = 1000.0


def test_a_whole_record_is_one_stretch_whatever_its_jitter() -> None:
    t = np.arange(5000) / FS + np.random.default_rng(0).uniform(-0.2, 0.2, 5000) / FS  # stamps jitter
    s = contiguous_stretches(t, FS)
    assert s == Stretches(((0, 5000),), 5000, 5000)
    assert s.held == 5000


def test_holes_split_the_record_and_the_span_counts_what_was_lost() -> None:
    n = 10_000
    lost = np.r_[2000:2003, 7000:7400]  # a 3-sample hole and a lost block
    t = np.delete(np.arange(n) / FS, lost)
    s = contiguous_stretches(t, FS)
    assert s.bounds == ((0, 2000), (2000, 6997), (6997, n - lost.size))
    assert (s.size, s.span, s.held) == (n - lost.size, n, n - lost.size)
    # One sample missing is a step of two periods: a hole too.
    assert contiguous_stretches(np.delete(np.arange(100) / FS, [50]), FS).bounds == ((0, 50), (50, 99))


def test_a_repeat_or_a_step_back_ends_a_stretch() -> None:
    t = np.arange(100) / FS
    twice = np.insert(t, 60, t[59])  # a sample written twice
    assert contiguous_stretches(twice, FS).bounds == ((0, 60), (60, 101))
    back = np.concatenate([t[:70], t[40:]])  # a block published again
    assert contiguous_stretches(back, FS).bounds == ((0, 70), (70, 130))


def test_the_mask_takes_its_samples_and_splits_where_it_leaves_some_out() -> None:
    n = 8000
    t = np.delete(np.arange(n) / FS, np.r_[4000:4100])
    ramps = (t >= 1.0) & (t <= t[-1] - 1.0)
    s = contiguous_stretches(t, FS, mask=ramps)
    assert s.bounds == ((1000, 4000), (4000, 6900))
    assert s.span == 6000  # 1.0 s .. 6.999 s, as if whole
    inner = ramps.copy()
    inner[2500:2510] = False  # left out within a stretch: it splits there too
    assert contiguous_stretches(t, FS, mask=inner).bounds == ((1000, 2500), (2510, 4000), (4000, 6900))
    none = contiguous_stretches(t, FS, mask=np.zeros(t.size, bool))
    assert (none.bounds, none.span, none.held) == ((), 0, 0)


def test_at_least_keeps_the_long_stretches() -> None:
    s = Stretches(((0, 100), (100, 130), (130, 400)), 400, 450)
    assert s.at_least(100) == Stretches(((0, 100), (130, 400)), 400, 450)
    assert s.at_least(1000).bounds == ()


def test_bad_inputs_say_what_is_allowed() -> None:
    with pytest.raises(ParameterError, match="t = 'an array of shape \\(2, 2\\)' is not allowed: must be a 1-D"):
        contiguous_stretches(np.zeros((2, 2)), FS)
    with pytest.raises(ParameterError, match="finite stamps"):
        contiguous_stretches([0.0, np.nan], FS)
    with pytest.raises(ParameterError, match="fs = 0 is not allowed"):
        contiguous_stretches([0.0, 1.0], 0)
    with pytest.raises(ParameterError, match=r"mask = '3 values' .* one per stamp of t \(2\)"):
        contiguous_stretches([0.0, 1.0], FS, mask=[True, True, False])
