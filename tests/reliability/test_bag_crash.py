"""A recording killed with SIGKILL loses at most 1 s of data, and recover() gets the rest back.

A real writer runs in a subprocess: every /rig topic at 1 kHz (DAQ samples, actuator commands,
circuit states) plus the rig status at 10 Hz, through ``records.BagWriter``, paced by the wall
clock (as the recorder node receives them) or as fast as it can (lockstep simulation, where
only the data time counts). After writing sample i on every topic it appends i to a side file,
so the test knows exactly what the writer had been handed when it was killed. The recovered
bag must open in rosbags' AnyReader, hold an unbroken prefix 0..K of every topic, and miss at
most the last 1 s (1000 samples) of what the writer reported; the drive file the bag keeps
(an attachment written when the bag is opened) is recovered whole.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_core.errors import BagError
from rosbags.highlevel import AnyReader

ROOT = Path(__file__).resolve().parents[2]

WRITER = r"""
import sys, time
import numpy as np
from pathlib import Path
import fosusp_core.records as R
from fosusp_core.errors import BagError

bag, side_path, mode, drive = Path(sys.argv[1]), sys.argv[2], sys.argv[3], Path(sys.argv[4])
I = R.load_interfaces()
n = 120_000
t0 = time.time_ns() // 1_000_000 * 1_000_000
stamps = t0 + np.arange(n, dtype=np.int64) * 1_000_000
rng = np.random.default_rng(5)
sig = {k: rng.normal(size=n) for k in ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp")}
daq = R.daq_batch(I, sig, t0_ns=t0).payloads
cmd = R.fields_batch(I, R.COMMAND_TOPIC, R.ACTUATOR_COMMAND, stamp_ns=stamps,
                     fields={"seq": np.arange(n), "displacement": sig["actuator_disp"], "phase": 2}).payloads
circ = R.fields_batch(I, R.CIRCUIT_TOPIC, R.CIRCUIT_STATE, stamp_ns=stamps,
                      fields={"seq": np.arange(n), "velocity": sig["relative_velocity"]}).payloads
k = n // 100
status = R.fields_batch(I, R.STATUS_TOPIC, R.RIG_STATUS, stamp_ns=stamps[::100],
                        fields={"seq": np.arange(k), "state": 2, "run_id": bag.name,
                                "samples": np.arange(k) * 100}).payloads
manifest = R.RunManifest(run_id=bag.name, started_ns=t0, speed=20.0, road_seed=9,
                         spec_yaml="road: {class: C, seed: 9}\n")
kept = R.BagAttachment("drive/drive.csv", "text/csv", drive.read_bytes(), log_time_ns=t0, create_time_ns=t0)
w = R.BagWriter(bag, manifest, interfaces=I, attachments=(kept,))
side = open(side_path, "w", buffering=1)
print("ready", flush=True)
for i in range(n):
    if mode == "realtime":
        wait = stamps[i] - time.time_ns()
        if wait > 0:
            time.sleep(wait / 1e9)
        log = time.time_ns
    else:
        log = lambda: int(stamps[i]) + 300_000
    w.write(R.DAQ_TOPIC, log(), daq[i])
    w.write(R.COMMAND_TOPIC, log(), cmd[i])
    w.write(R.CIRCUIT_TOPIC, log(), circ[i])
    if i % 100 == 0:
        w.write(R.STATUS_TOPIC, log(), status[i // 100])
    side.write(f"{i}\n")
"""


DRIVE = "".join(f"{i / 1000:.3f},{0.001 * (i % 7):.4f}\n" for i in range(100_000)).encode()
"""The drive file the crashed bag keeps (100 s at 1 kHz, 1.4 MB)."""


def last_written(side: Path) -> int:
    lines = side.read_text().split("\n")
    complete = [x for x in lines[:-1] if x]  # the last piece may be cut mid-line
    return int(complete[-1])


def kill_writer_and_recover(
    tmp_path: Path, mode: str, wait_samples: int, extra_s: float
) -> tuple[int, R.RunData, R.RecoveryReport]:
    bag, side = tmp_path / "crashed_run", tmp_path / "written.txt"
    drive = tmp_path / "drive.csv"
    drive.write_bytes(DRIVE)
    proc = subprocess.Popen(
        [sys.executable, "-c", WRITER, str(bag), str(side), mode, str(drive)],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 40
        while time.monotonic() < deadline:
            if side.exists() and side.stat().st_size > 0 and last_written(side) >= wait_samples:
                break
            assert proc.poll() is None, proc.stderr.read() if proc.stderr else ""
            time.sleep(0.02)
        else:
            pytest.fail(f"the writer did not reach {wait_samples} samples in 40 s")
        time.sleep(extra_s)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait(timeout=10)
    assert proc.returncode == -signal.SIGKILL
    written = last_written(side)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError, match="fosusp bag recover"):
        R.read_run(bag)  # a crashed bag is refused with a pointer to recover
    report = R.recover(bag)
    return written, R.read_run(bag), report


@pytest.mark.parametrize("extra_s", [0.0, 0.23, 0.47])
def test_sigkill_in_real_time_loses_at_most_one_second(tmp_path: Path, extra_s: float) -> None:
    written, data, report = kill_writer_and_recover(tmp_path, "realtime", 2500, extra_s)
    bag = tmp_path / "crashed_run"
    with AnyReader([bag]) as reader:
        assert reader.message_count == sum(report.messages.values()) == data.message_count
    assert (bag / f"{bag.name}.mcap{R.CRASHED_SUFFIX}").is_file()
    kept = {}
    for topic in (R.DAQ_TOPIC, R.COMMAND_TOPIC, R.CIRCUIT_TOPIC):
        seq = data.topics[topic]["seq"].astype(np.int64)
        np.testing.assert_array_equal(seq, np.arange(seq.size))  # an unbroken prefix
        kept[topic] = int(seq[-1])
        lost = written - kept[topic]
        # -1: the kill can land after sample i reached the bag, before the side log says so.
        assert -1 <= lost <= 1000, f"{topic}: lost {lost} samples of 1 kHz data"
    assert data.samples is not None and data.samples.gaps == R.SeqStats(0, 0, 0)
    assert report.loss_bound_s == 0.5 and report.last_good_ns == data.end_ns
    assert data.manifest is not None and data.manifest.outcome == "recovered"
    assert data.manifest.road_seed == 9 and data.manifest.spec_yaml == "road: {class: C, seed: 9}\n"
    assert data.drive is not None and data.drive.data == DRIVE  # written before the first chunk: all there
    bound = report.max_lost_messages()
    assert all(written - kept[t] <= bound[t] for t in kept)
    print(
        f"\nrealtime kill +{extra_s:.2f} s: writer reported sample {written}, recovered up to "
        f"{kept[R.DAQ_TOPIC]}: lost {written - kept[R.DAQ_TOPIC]} samples "
        f"({(written - kept[R.DAQ_TOPIC]) / 1000:.3f} s), tail {report.tail_bytes} bytes"
    )


def test_sigkill_as_fast_as_possible_loses_at_most_one_second_of_data_time(tmp_path: Path) -> None:
    written, data, report = kill_writer_and_recover(tmp_path, "fast", 20_000, 0.3)
    seq = data.topics[R.DAQ_TOPIC]["seq"].astype(np.int64)
    np.testing.assert_array_equal(seq, np.arange(seq.size))
    lost = written - int(seq[-1])
    # -1: the kill can land after sample i reached the bag, before the side log says so.
    assert -1 <= lost <= 1000, f"lost {lost} samples (ms of data time)"
    assert report.chunks >= (seq.size / 1000) / 0.5 - 1
    assert data.drive is not None and data.drive.name == "drive/drive.csv" and data.drive.data == DRIVE
    print(f"\nfast kill: writer reported sample {written}, recovered {seq.size}: lost {lost} samples of data time")


def test_recover_refuses_a_complete_bag_and_rerun(tmp_path: Path) -> None:
    written, _, _ = kill_writer_and_recover(tmp_path, "fast", 3000, 0.0)
    assert written >= 3000
    with pytest.raises(BagError, match="nothing to recover"):
        R.recover(tmp_path / "crashed_run")
