"""A drive-file run's bag keeps its drive: an MCAP attachment that standard tools list, our reader
reads, recovery keeps, and the report's readers take instead of the file at the path."""

from __future__ import annotations

import hashlib
import json
import math
import os
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_core.errors import ParameterError
from fosusp_core.run_spec import run_spec_from_yaml
from mcap.reader import make_reader
from test_bag_cli import CHANNELS, T0, call

FS = 1000.0
N = 3000


def drive_file(path: Path, n: int = 4000) -> Path:
    t = np.arange(n) / FS
    path.write_text(
        "time_s,displacement_m\n" + "".join(f"{a!r},{0.002 * math.sin(7 * a)!r}\n" for a in t.tolist()),
        encoding="utf-8",
    )
    return path


def spec_of(drive: Path, sha: str | None = None) -> str:
    sha = sha if sha is not None else hashlib.sha256(drive.read_bytes()).hexdigest()
    return f"road: {{type: file, path: {drive}, speed: 20.0, sha256: {sha}}}\n"


def drive_bag(path: Path, drive: Path, *, close: bool = True) -> R.BagAttachment:
    """A 3 s DAQ recording of a run of ``drive``, its drive kept as the recorder keeps it."""
    interfaces = R.load_interfaces()
    spec = spec_of(drive)
    att = R.drive_attachment(spec, log_time_ns=T0)
    assert att is not None
    manifest = R.RunManifest(run_id=path.name, started_ns=T0, spec_yaml=spec)
    w = R.BagWriter(path, manifest, interfaces=interfaces, topics=R.RIG_TOPICS[:1], attachments=(att,))
    sig = {k: np.sin(np.arange(N) / 100.0) for k in CHANNELS}
    w.write_batches(R.daq_batch(interfaces, sig, t0_ns=T0))
    if close:
        w.close(ended_ns=T0 + (N - 1) * 1_000_000)
    else:
        w.abort()
    return att


def mcap_attachments(mcap: Path) -> tuple[list[tuple[str, str, bytes, int]], list[str], int]:
    """What the ``mcap`` package finds: the attachments, the summary's index, the statistics' count."""
    with mcap.open("rb") as f:
        reader = make_reader(f)
        found = [(a.name, a.media_type, bytes(a.data), a.log_time) for a in reader.iter_attachments()]
        assert all(a.create_time == a.log_time for a in reader.iter_attachments())  # both the run's start
        summary = reader.get_summary()
    assert summary is not None and summary.statistics is not None
    return found, [i.name for i in summary.attachment_indexes], summary.statistics.attachment_count


def test_the_bag_keeps_the_drive_as_an_indexed_mcap_attachment(tmp_path: Path) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    raw = drive.read_bytes()
    bag = tmp_path / "run_d"
    drive_bag(bag, drive)
    found, indexed, count = mcap_attachments(bag / "run_d.mcap")
    assert found == [("drive/drive.csv", "text/csv", raw, T0)]
    assert indexed == ["drive/drive.csv"] and count == 1
    data = R.read_run(bag)
    assert data.drive == R.BagDrive("drive/drive.csv", raw, hashlib.sha256(raw).hexdigest())
    assert data.samples is not None and len(data.samples) == N  # the messages read as before
    with (bag / "run_d.mcap").open("rb") as f:
        summary = make_reader(f).get_summary()
    assert summary is not None and summary.chunk_indexes
    first_chunk = min(c.chunk_start_offset for c in summary.chunk_indexes)
    assert summary.attachment_indexes[0].offset < first_chunk  # written before the first chunk


def test_a_killed_writers_bag_cut_mid_chunk_keeps_its_drive_when_recovered(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    raw = drive.read_bytes()
    bag = tmp_path / "run_k"
    drive_bag(bag, drive, close=False)
    mcap = bag / "run_k.mcap"
    os.truncate(mcap, mcap.stat().st_size - 5000)  # the writer died writing a chunk
    rc, out, err = call(capsys, "bag", "recover", bag, "--json")
    assert rc == 0, err
    report = json.loads(out)
    assert report["tail_bytes"] > 0 and report["total_messages"] > 0
    found, indexed, count = mcap_attachments(mcap)
    assert found == [("drive/drive.csv", "text/csv", raw, T0)] and indexed == ["drive/drive.csv"] and count == 1
    data = R.read_run(bag)
    assert data.drive is not None and data.drive.data == raw
    assert data.manifest is not None and data.manifest.outcome == "recovered"


def test_a_damaged_attachment_is_not_kept_as_the_drive(tmp_path: Path) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    bag = tmp_path / "run_x"
    drive_bag(bag, drive, close=False)
    mcap = bag / "run_x.mcap"
    buf = bytearray(mcap.read_bytes())
    at = buf.find(b"0.001,")
    buf[at] = ord("9")  # one digit of the kept drive flipped: its CRC no longer matches
    mcap.write_bytes(bytes(buf))
    report = R.recover(bag)
    assert any(d.kind == "unreadable" for d in report.damage)
    assert R.read_run(bag).drive is None


def test_the_recorders_attachment_checks_the_file_against_the_spec(tmp_path: Path) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    spec = spec_of(drive)
    att = R.drive_attachment(spec, log_time_ns=T0)
    assert att is not None and att.data == drive.read_bytes() and att.name == "drive/drive.csv"
    assert R.drive_attachment("road: {type: bump, height: 0.04, length: 0.3, speed: 10.0}", log_time_ns=T0) is None
    assert R.drive_attachment("", log_time_ns=T0) is None
    drive.write_text(drive.read_text().replace("time_s", "t_s"))
    with pytest.raises(ParameterError, match="changed after the run was planned") as e:
        R.drive_attachment(spec, log_time_ns=T0)
    assert e.value.name == "road.path" and str(drive) in str(e.value)
    drive.unlink()
    with pytest.raises(ParameterError, match="the recorder can read") as e:
        R.drive_attachment(spec, log_time_ns=T0)
    assert str(drive) in str(e.value)


def test_the_requested_road_comes_from_the_bag_after_the_file_is_gone(tmp_path: Path) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    bag = tmp_path / "run_r"
    drive_bag(bag, drive)
    data = R.read_run(bag)
    assert data.manifest is not None
    spec = run_spec_from_yaml(data.manifest.spec_yaml)
    z = spec.profile(FS).z
    drive.write_text("0.0,1.0\n0.001,1.0\n")  # edited: another road at the same path
    np.testing.assert_array_equal(spec.profile(FS, drive=R.drive_for(data, spec)).z, z)
    drive.unlink()
    np.testing.assert_array_equal(spec.profile(FS, drive=R.drive_for(data, spec)).z, z)


def test_an_older_bag_without_its_drive_reads_the_path_and_says_so_when_it_is_gone(tmp_path: Path) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    bag = tmp_path / "run_o"
    w = R.BagWriter(bag, R.RunManifest(run_id="run_o", started_ns=T0, spec_yaml=spec_of(drive)), topics=())
    w.close(ended_ns=T0)
    data = R.read_run(bag)
    assert data.drive is None
    assert data.manifest is not None
    spec = run_spec_from_yaml(data.manifest.spec_yaml)
    assert R.drive_for(data, spec) == drive.read_bytes()
    drive.write_text(drive.read_text().replace("time_s", "t_s"))
    with pytest.raises(ParameterError, match="changed after the run was planned"):
        spec.profile(FS, drive=R.drive_for(data, spec))
    drive.unlink()
    with pytest.raises(ParameterError, match="does not keep its drive") as e:
        R.drive_for(data, spec)
    assert str(drive) in str(e.value) and str(bag) in str(e.value)


def test_bag_info_prints_the_kept_drive_on_one_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    drive = drive_file(tmp_path / "drive.csv")
    sha = hashlib.sha256(drive.read_bytes()).hexdigest()
    bag = tmp_path / "run_i"
    drive_bag(bag, drive)
    rc, out, err = call(capsys, "bag", "info", bag)
    assert rc == 0, err
    lines = [line for line in out.splitlines() if line.startswith("          drive ")]
    size = len(drive.read_bytes()) / 1000
    assert lines == [
        f"          drive drive/drive.csv: 4000 samples, {size:.1f} kB, sha256 {sha[:16]}..., kept in the bag"
    ]
    rc, out, _ = call(capsys, "bag", "info", bag, "--json")
    assert rc == 0 and json.loads(out)["drive"] == {
        "name": "drive/drive.csv",
        "bytes": len(drive.read_bytes()),
        "sha256": sha,
    }
