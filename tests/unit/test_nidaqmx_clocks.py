"""AI and AO on different clocks (issue 15, finding 3): the AO lead kept on the AO's own clock.

With an NI 9234 in the AI task its timebase (±50 ppm) clocks the AI, while the NI 9263 runs from
the chassis timebase: up to ~100 ppm apart, 360 samples an hour at 1 kHz against a lead of 150.
The fakes run the AO clock ``ao_ppm`` off the master AI clock
(:class:`nidaqmx_fakes.FakeRig`); over a simulated hour the lead must stay put, the drift be
measured and reported in ppm, and the command stay continuous.
"""

from __future__ import annotations

import collections
import math
from unittest.mock import create_autospec

import numpy as np
import pytest
import yaml
from bench_nodes.backends.ao_stream import Clocks, clocks_observe, clocks_start, warp_start, warp_step
from bench_nodes.backends.bench_file import load_bench
from bench_nodes.backends.nidaqmx_ao import DRIFT_SPAN_S, AoFeeder, AoTask, Counters
from bench_nodes.backends.protocol import OutputSample
from fosusp_core.actuation import finite_differences
from nidaqmx.stream_writers import AnalogMultiChannelWriter
from nidaqmx.task import Task
from nidaqmx_fakes import BENCH, COMMAND_VOLTS_PER_METRE, FS, FakeRig, configured, split_bench

HOUR = 3600.0


def _sine(k: np.ndarray) -> np.ndarray:
    """A slow command [m] at sample ``k`` of the AI clock: from rest, 5 mm at 0.7 Hz after a 2 s ramp-in."""
    t = k / FS
    ramp = np.where(t < 2.0, 0.5 * (1 - np.cos(np.pi * np.clip(t, 0, 2.0) / 2.0)), 1.0)
    return 0.005 * ramp * np.sin(2 * np.pi * 0.7 * t)


# ---------------------------------------------------------------------------- the pieces
def test_the_clocks_measure_the_drift_from_differences_so_a_read_offset_cancels() -> None:
    c = clocks_start(span=20000)
    assert math.isnan(c.drift_ppm) and c.ratio == 1.0 and c.step == 1.0
    offset = 0.7  # the AO count read a constant 0.7 samples after the AI's, every time
    for a in (50.0, 10000.0, 20050.0, 3.6e6):
        c = clocks_observe(c, a, a * (1 + 100e-6) + offset)
    assert c.drift_ppm == pytest.approx(100.0, abs=1e-6)
    assert c.step == pytest.approx(1 / (1 + 100e-6), rel=1e-12)
    wild = clocks_observe(Clocks(10.0, 0.0, 0.0), 1e6, 1e6 * 1.01)  # 1 %: not a clock, the correction is capped
    assert wild.drift_ppm == pytest.approx(1e4) and wild.step == pytest.approx(1 / (1 + 500e-6))


def test_the_warp_passes_commands_bit_for_bit_on_equal_clocks_and_is_seamless_across_blocks() -> None:
    rng = np.random.default_rng(1)
    x = np.vstack((np.cumsum(rng.normal(0, 1e-5, 5000)), rng.normal(0, 1, 5000)))
    out, _ = warp_step(warp_start(0.0), x, 1.0)
    assert np.array_equal(out, x)
    step = 1 / (1 + 1e-3)  # the AO a thousand ppm fast: one sample more per thousand
    whole, _ = warp_step(warp_start(0.0), x, step)
    parts, w = [], warp_start(0.0)
    for chunk in np.array_split(x, 37, axis=1):
        y, w = warp_step(w, chunk, step)
        parts.append(y)
    np.testing.assert_allclose(np.concatenate(parts, axis=1), whole, rtol=0, atol=1e-9)  # positions summed apart
    assert whole.shape[1] == 5004  # 1 + floor(4999 / step): 5 more in 5000
    ramp = np.vstack((np.arange(1.0, 11.0), np.zeros(10)))  # linear: interpolation is exact
    y, _ = warp_step(warp_start(0.0), ramp, 0.75)
    np.testing.assert_allclose(y[0], 1 + 0.75 * np.arange(y.shape[1]), rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------- an hour, block by block
@pytest.mark.parametrize("ppm", [100.0, -100.0])
def test_an_hour_of_streaming_with_clocks_100_ppm_apart_keeps_the_lead(ppm: float) -> None:
    """The AO feeder alone, the AO consuming at its own clock, commands arriving on the AI's."""
    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    d["block_size"] = 500  # 7,200 blocks an hour; the checks below scale with the block
    bench = load_bench(d)
    task = create_autospec(Task, instance=True, spec_set=True)
    writer = create_autospec(AnalogMultiChannelWriter, instance=True, spec_set=True)
    written: list[np.ndarray] = []
    writer.write_many_sample.side_effect = lambda data, timeout=10.0: written.append(data[0].copy()) or data.shape[1]
    # (volts: the displacement row at 200 V/m)
    feeder = AoFeeder(bench, AoTask(task, writer, 2, bench.buffer_samples(bench.rate_hz)), 0.0, Counters())
    feeder.prefill()
    block, lead = bench.block_size, bench.ao_lead_blocks * bench.block_size
    leads = []
    queue: collections.deque[OutputSample] = collections.deque()
    for k in range(int(HOUR * FS) // block):
        acquired = (k + 1) * block  # the AI's samples; the AO has played its own clock's worth
        generated = min(math.floor(acquired * (1 + ppm * 1e-6)), feeder.written)
        assert generated < feeder.written, f"the AO ran dry at {acquired / FS:.0f} s"
        error = feeder.service(queue, acquired, generated, stopping=False)
        assert error is None
        leads.append(feeder.lead)
        z = _sine(np.arange(k * block, (k + 1) * block, dtype=float))
        queue.extend(OutputSample(j, zj, 0.0) for j, zj in enumerate(z.tolist(), start=k * block))
    leads_arr = np.array(leads)
    measured = int(DRIFT_SPAN_S * FS) // block
    assert feeder.clocks.drift_ppm == pytest.approx(ppm, abs=0.5)  # a count is whole: +-1 sample an hour
    # Counting samples would have moved the lead by 360 samples; on the AO's clock it stays put.
    assert np.all(np.abs(leads_arr[measured:] - lead) <= block + 3), (leads_arr.min(), leads_arr.max())
    assert abs(np.median(leads_arr[-1000:]) - np.median(leads_arr[measured : measured + 1000])) <= 2
    # Nor is the lead made up by holding the command where it barely moves (the sine's peaks): after
    # the first block at rest, only the few samples lost before the drift was measured.
    assert feeder.counters.ao_held <= block + 5, feeder.counters
    z = np.concatenate(written) / COMMAND_VOLTS_PER_METRE
    v, a = finite_differences(z, FS)
    assert np.max(np.abs(v)) <= 0.5 and np.max(np.abs(a)) <= 50.0
    assert np.max(np.abs(z)) == pytest.approx(0.005, rel=1e-3)  # the whole sine went out


def test_an_hour_on_the_backend_with_the_ao_clock_100_ppm_fast_keeps_the_lead_and_reports_the_drift() -> None:
    d = yaml.safe_load(BENCH.read_text(encoding="utf-8"))
    # A block a second keeps an hour to 3600 blocks; the long read timeout keeps a loaded machine
    # from turning a pause of the test into a timeout (the AI buffer must cover it).
    d.update(block_size=1000, ao_lead_blocks=2, buffer_seconds=40.0, read_timeout=30.0, queue_blocks=4)
    rig = FakeRig()
    rig.ao_ppm = 100.0  # the chassis timebase against the NI 9234's
    backend = configured(rig, d)
    backend.start(lambda b: None)
    lead = 2000
    leads: list[int] = []
    for k in range(int(HOUR)):  # one block a second
        rig.step()
        assert backend.read_block(30.0) is not None
        z = _sine(np.arange(k * 1000, (k + 1) * 1000, dtype=float))
        for j, zj in enumerate(z.tolist(), start=k * 1000):
            backend.write(OutputSample(j, zj, 0.0))
        leads.append(int(backend.stats()["ao_lead_samples"]))
    s = backend.stats()
    assert s["error"] == "" and s["ao_drift_ppm"] == pytest.approx(100.0, abs=0.5)
    late = np.array(leads[60:])
    # Read before the block's commands go out; the first 20 s, before the drift is measured, cost a few.
    assert late.min() >= lead - 6 and late.max() <= lead + 3, (late.min(), late.max())
    assert abs(late[-600:].mean() - late[:600].mean()) <= 2  # counting samples: 360 fewer after the hour
    rig.free = True
    backend.stop()
    z = rig.physical()[0] / COMMAND_VOLTS_PER_METRE
    v, a = finite_differences(z, FS)
    assert np.max(np.abs(v)) <= 0.5 and np.max(np.abs(a)) <= 50.0
    info = backend.run_info()["clocks"]
    assert info["ao_drift_ppm"] == pytest.approx(100.0, abs=0.5)
    backend.close()


def test_split_modes_two_ai_tasks_drifting_apart_are_measured_and_reported() -> None:
    d = split_bench()
    d.update(block_size=1000, ao_lead_blocks=2, buffer_seconds=40.0, read_timeout=30.0, queue_blocks=4)
    rig = FakeRig()
    rig.task_ppm["fosusp_ai_dsa"] = 100.0  # the NI 9234's timebase against the chassis'
    backend = configured(rig, d)
    backend.start(lambda b: None)
    for _ in range(200):  # 200 s
        rig.step()
        assert backend.read_block(30.0) is not None
    s = backend.stats()
    assert s["ai_split_drift_ppm"] == pytest.approx(100.0, abs=10.0)  # +-1 sample in 200 s is 5 ppm
    assert s["ai_split_offset_samples"] == pytest.approx(20.0, abs=1.0)  # 0.1 sample a second
    assert s["ao_drift_ppm"] == pytest.approx(0.0, abs=1e-9)  # the AO shares the master's chassis clock
    clocks = backend.run_info()["clocks"]
    assert clocks["ai_split_offset_samples"] == s["ai_split_offset_samples"] and "not corrected" in clocks["corrected"]
    rig.free = True
    backend.close()
