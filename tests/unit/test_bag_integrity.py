"""Bag integrity: chunk CRCs, recovery that counts the true loss, self-contained bags.

Every bag here is written offline by :class:`fosusp_core.records.BagWriter` (no ROS graph) and
then damaged on purpose: a flipped bit, a cut at a byte offset, a zeroed chunk, a deleted
``metadata.yaml``. What is lost is known exactly (the arrays the bag was written from), so the
reports are checked against it.
"""

from __future__ import annotations

import contextlib
import json
import sys
import zlib
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_bringup.bag_suspension import car_from_manifest, suspension_record
from fosusp_bringup.fileio import load_strut
from fosusp_core.errors import BagError, FosuspError
from mcap.exceptions import EndOfFile
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from test_bag_cli import call, make_bag

from fosusp_core import hil, offline_loop, run_spec

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd


def chunk_records(mcap: Path) -> list[tuple[Chunk, int, int]]:
    """Every chunk of an MCAP file with its record's first and past-the-end byte offsets."""
    out: list[tuple[Chunk, int, int]] = []
    with mcap.open("rb") as f, contextlib.suppress(EndOfFile):  # a cut file just ends
        start = 8  # after the magic
        for r in StreamReader(f, emit_chunks=True).records:
            end = f.tell()
            if isinstance(r, Chunk):
                out.append((r, start, end))
            start = end
    return out


@pytest.fixture(scope="module")
def intact(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, np.ndarray]]:
    path = tmp_path_factory.mktemp("intact") / "run_i"
    return path, make_bag(path)


def copy_bag(src: Path, dest: Path) -> Path:
    dest.mkdir()
    for f in src.iterdir():
        (dest / f.name).write_bytes(f.read_bytes())
    return dest


# ---------------------------------------------------------------------------- chunk CRCs
def test_every_chunk_carries_the_crc_of_its_records(intact: tuple[Path, dict[str, np.ndarray]]) -> None:
    bag, _ = intact
    chunks = chunk_records(bag / "run_i.mcap")
    assert len(chunks) >= 10
    for c, _, _ in chunks:
        data = zstd.decompress(c.data)
        assert c.uncompressed_crc != 0 and c.uncompressed_crc == zlib.crc32(data)


@pytest.mark.parametrize("which", [0, 5, -1])
def test_a_flipped_bit_is_detected_and_located(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str], which: int
) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    mcap = bag / "run_i.mcap"
    chunks = chunk_records(mcap)
    chunk, start, _ = chunks[which]
    number = which % len(chunks) + 1
    raw = bytearray(mcap.read_bytes())
    # Flip one bit in the stored CRC: the data decompress as before, only the CRC tells.
    raw[start + 33] ^= 0x10
    mcap.write_bytes(bytes(raw))
    with pytest.raises(BagError) as err:
        R.read_run(bag)
    msg = str(err.value)
    assert "\n" not in msg and str(mcap) in msg
    assert f"chunk {number} of {len(chunks)}" in msg and "CRC32" in msg
    assert R.iso_time(chunk.message_start_time) in msg and R.iso_time(chunk.message_end_time) in msg
    for args in (("bag", "info", bag), ("bag", "export", bag, "--out", tmp_path / "x"), ("replay", bag)):
        rc, _, errtext = call(capsys, *args)
        assert rc == 2 and f"chunk {number} of {len(chunks)}" in errtext and len(errtext.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_a_flipped_bit_in_the_data_is_detected(intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    mcap = bag / "run_i.mcap"
    chunks = chunk_records(mcap)
    _, start, end = chunks[3]
    raw = bytearray(mcap.read_bytes())
    for bit in range(8):  # whatever zstd makes of the flipped bit, the chunk is refused
        damaged = bytearray(raw)
        damaged[(start + end) // 2] ^= 1 << bit
        mcap.write_bytes(bytes(damaged))
        with pytest.raises(BagError, match=r"chunk 4 of \d+ \(byte \d+, log time .* \.\. .*\) is damaged") as err:
            R.read_run(bag)
        assert str(err.value).endswith(f"; `fosusp bag recover {bag}` keeps the whole chunks")  # what to do


# ---------------------------------------------------------------------------- recover counts the true loss
def counts_of(bag: Path) -> dict[str, int]:
    """Messages per topic; a declared topic without messages is not rebuilt, so it is left out."""
    return {t: a.count for t, a in R.read_run(bag).topics.items() if a.count}


@pytest.mark.parametrize("fraction", [0.1, 0.18, 0.27, 0.35, 0.44, 0.52, 0.61, 0.73, 0.82, 0.9])
def test_recover_reports_the_true_loss_of_a_cut_bag(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, fraction: float
) -> None:
    full = counts_of(intact[0])
    bag = copy_bag(intact[0], tmp_path / "run_i")
    mcap = bag / "run_i.mcap"
    raw = mcap.read_bytes()
    mcap.write_bytes(raw[: int(fraction * len(raw))])
    report = R.recover(bag, out=tmp_path / "rec")
    kept = counts_of(tmp_path / "rec")
    true_loss = {t: full[t] - kept.get(t, 0) for t in full}
    assert report.expected_from == "metadata.yaml"
    lost = report.lost_messages()
    assert lost is not None and {t: n for t, n in lost.items() if t in full} == true_loss
    assert sum(true_loss.values()) > 0 and report.max_lost_messages() == {}
    assert f"{sum(true_loss.values())} of {sum(full.values())} messages" in report.describe()


def test_recover_of_a_cut_in_the_summary_reports_no_loss(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path
) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    mcap = bag / "run_i.mcap"
    mcap.write_bytes(mcap.read_bytes()[:-30])  # the footer and the end magic
    report = R.recover(bag, out=tmp_path / "rec")
    lost = report.lost_messages()
    assert lost is not None and set(lost.values()) == {0} and report.tail_bytes > 0


def test_recover_of_an_intact_mcap_without_metadata_loses_nothing(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    (bag / "metadata.yaml").unlink()
    rc, out, err = call(capsys, "bag", "recover", bag)
    assert rc == 0, err
    assert "lost: 0 of" in out and "counted against MCAP summary" in out and "at most" not in out
    assert "fosusp bag info" not in out  # nothing is missing: no hint where
    assert counts_of(bag) == counts_of(intact[0])


@pytest.mark.parametrize("content", [b"", b"\x00\xff\xfe binary \x89MCAP", b"rosbag2_bagfile_information: [\n"])
def test_recover_rebuilds_an_unreadable_metadata_yaml(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, content: bytes
) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    (bag / "metadata.yaml").write_bytes(content)
    with pytest.raises(BagError):
        R.read_run(bag)
    report = R.recover(bag)
    assert report.expected_from == "MCAP summary" and set(report.lost_messages().values()) == {0}
    data = R.read_run(bag)
    assert {t: a.count for t, a in data.topics.items()} == counts_of(intact[0])
    assert data.samples is not None
    np.testing.assert_array_equal(data.samples["tyre_load"], intact[1]["tyre_load"])
    assert data.manifest is not None and data.manifest.outcome == "recovered"
    with pytest.raises(BagError, match="nothing to recover"):
        R.recover(bag)


def test_recover_salvages_a_bag_with_a_corrupt_chunk(
    intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    full = counts_of(intact[0])
    bag = copy_bag(intact[0], tmp_path / "run_i")
    mcap = bag / "run_i.mcap"
    chunks = chunk_records(mcap)
    chunk, _, end = chunks[6]
    raw = bytearray(mcap.read_bytes())
    raw[end - 300 : end - 200] = bytes(100)  # inside its zstd data
    mcap.write_bytes(bytes(raw))
    with pytest.raises(BagError, match="chunk 7 of"):
        R.read_run(bag)
    text = copy_bag(bag, tmp_path / "run_t")
    rc, out, err = call(capsys, "bag", "recover", text)
    span = f"log time {R.iso_time(chunk.message_start_time)} .. {R.iso_time(chunk.message_end_time)}"
    assert rc == 0 and "1 damaged chunk(s) skipped: " + span in out and "lost per topic:" in out, err
    rc, out, err = call(capsys, "bag", "recover", bag, "--json")
    assert rc == 0, err
    doc = json.loads(out)
    assert doc["bad_chunk_ranges_ns"] == [[chunk.message_start_time, chunk.message_end_time]]
    data = R.read_run(bag)
    s = data.samples
    assert s is not None
    daq_times = R.read_run(intact[0]).topics[R.DAQ_TOPIC].log_time_ns
    gone = np.setdiff1d(daq_times, data.topics[R.DAQ_TOPIC].log_time_ns)
    assert gone.size == daq_times.size - len(s) > 0 and doc["lost_messages"][R.DAQ_TOPIC] == gone.size
    assert gone.min() >= chunk.message_start_time and gone.max() <= chunk.message_end_time
    assert sum(doc["lost_messages"].values()) == sum(full.values()) - data.message_count
    np.testing.assert_array_equal(s["body_acc"], intact[1]["body_acc"][s.seq])
    assert data.manifest is not None and "1 damaged chunk(s) skipped" in data.manifest.reason


def test_recover_of_a_complete_bag_is_refused(intact: tuple[Path, dict[str, np.ndarray]], tmp_path: Path) -> None:
    bag = copy_bag(intact[0], tmp_path / "run_i")
    before = {p.name: p.read_bytes() for p in bag.iterdir()}
    with pytest.raises(BagError, match="nothing to recover"):
        R.recover(bag)
    assert {p.name: p.read_bytes() for p in bag.iterdir()} == before


# ---------------------------------------------------------------------------- self-contained bags
def record_with_file(path: Path, suspension_file: Path) -> Path:
    """A 12 s run of the strut in ``suspension_file`` through the bench's sampled loop, recorded
    with the manifest entry the bench session writes for it."""
    fs, t0 = 1000.0, 1_790_000_000_000_000_000
    spec = {"road": {"type": "iso8608", "class": "C", "speed": 15.0, "duration": 12.0, "seed": 5}, "band_limit": 15.0}
    z = run_spec.run_spec_from_dict(spec).profile(fs).z
    loop = offline_loop.sampled_loop(load_strut(str(suspension_file)), z, fs)
    channels = {name: loop.readings[:, i] for i, name in enumerate(hil.RIG_OUTPUTS)}
    channels["relative_velocity"] = channels.pop("rel_velocity")
    manifest = R.RunManifest(
        run_id=path.name, started_ns=t0, speed=15.0, suspension=suspension_record(str(suspension_file))
    )
    w = R.BagWriter(path, manifest, topics=R.RIG_TOPICS[:1])
    w.write_batches(R.daq_batch(R.load_interfaces(), channels, t0_ns=t0))
    w.close(ended_ns=t0 + int(12e9))
    return path


def test_validate_works_on_a_bag_whose_suspension_file_was_deleted(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    src = Path(__file__).resolve().parents[2] / "config" / "suspensions" / "integer_isd.yaml"
    strut = tmp_path / "my_strut.yaml"
    strut.write_text(src.read_text())
    bag = record_with_file(tmp_path / "run_s", strut)
    manifest = R.read_run(bag).manifest
    assert manifest is not None and manifest.suspension["yaml"] == src.read_text()
    rc, with_file, err = call(capsys, "validate", bag, "--json", "--suspension", str(strut))
    assert rc == 0, err
    strut.unlink()
    rc, out, err = call(capsys, "validate", bag, "--json")
    assert rc == 0, err
    doc, before = json.loads(out), json.loads(with_file)
    assert doc["suspension"] == f"{strut} (kept in the bag)"
    for k in ("body_acc_rms_predicted_m_s2", "working_space_rms_predicted_m", "tyre_load_rms_predicted_N"):
        assert doc[k] == before[k]
    assert abs(doc["body_acc_rms_error_pct"]) < 1.0  # the same strut as recorded
    rc, _, err = call(capsys, "validate", bag, "--suspension", str(strut))  # named explicitly: it is gone
    assert rc == 2 and str(strut) in err and len(err.strip().splitlines()) == 1


def test_a_bag_without_a_kept_suspension_names_the_missing_file(tmp_path: Path) -> None:
    with pytest.raises(FosuspError, match=r"no such file|does not exist|cannot read"):
        car_from_manifest({"spec": str(tmp_path / "gone.yaml")}, where="bag")
    with pytest.raises(ValueError, match="bag: the manifest names no suspension"):
        car_from_manifest({}, where="bag")


# ---------------------------------------------------------------------------- campaign report
def test_report_of_a_campaign_with_one_corrupt_bag_marks_that_run(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from fosusp_bringup.campaign_report import load_campaign_results

    root = tmp_path / "camp"
    (root / "bags").mkdir(parents=True)
    road = {"type": "iso8608", "class": "C", "speed": 15.0, "duration": 8.0, "seed": 4}
    runs = {}
    for r in range(3):
        rid = f"passive_v15_r{r}"
        make_bag(root / "bags" / rid)
        runs[rid] = {"status": "completed", "bag": f"bags/{rid}", "suspension": "passive", "road": "C",
                     "speed": 15.0, "repetition": r}  # fmt: skip
    index = {"name": "c", "reference": "passive", "suspensions": {"passive": "preset:passive"}, "speeds": [15.0],
             "roads": {"C": road}, "runs": runs, "planned": list(runs)}  # fmt: skip
    (root / "campaign.json").write_text(json.dumps(index))
    mcap = root / "bags" / "passive_v15_r1" / "passive_v15_r1.mcap"
    _, start, _ = chunk_records(mcap)[2]
    raw = bytearray(mcap.read_bytes())
    raw[start + 33] ^= 0x01  # its CRC
    mcap.write_bytes(bytes(raw))
    res = load_campaign_results(root)
    assert sorted(r.run_id for r in res.runs) == ["passive_v15_r0", "passive_v15_r2"]
    (bad,) = res.failed
    assert bad["run_id"] == "passive_v15_r1" and bad["outcome"] == "unreadable"
    assert str(mcap) in bad["reason"] and "chunk 3 of" in bad["reason"] and "\n" not in bad["reason"]
    assert res.missing == []
    rc, _, err = call(capsys, "report", root, "--out", tmp_path / "rep")
    assert rc == 0, err
    failed = (tmp_path / "rep" / "tables" / "failed.csv").read_text()
    assert "passive_v15_r1" in failed and "unreadable" in failed and "chunk 3 of" in failed
