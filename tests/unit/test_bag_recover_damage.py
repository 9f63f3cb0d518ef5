"""Recovery after damage in the middle of a bag: every intact chunk comes back.

A bag is written offline (:func:`test_bag_cli.make_bag`, no ROS graph), then stretches of its
MCAP file are overwritten with noise: the end of one chunk's data through the header of the
next, once or twice. What each chunk held is read from the undamaged file first, so the tests
know exactly which messages are intact and which are lost, and check that recovery returns
every intact message byte for byte, whether it finds the chunks by the summary's chunk index
(summary intact), by resynchronising on the next chunk header (footer cut off, summary
overwritten, a killed writer), and that the report names each damaged stretch, counts the
true loss, and calls a truncated tail only what really is one.
"""

from __future__ import annotations

import contextlib
import json
import struct
from collections import Counter
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_core.errors import BagError
from mcap.exceptions import EndOfFile
from mcap.records import Channel, Chunk, Message
from mcap.stream_reader import StreamReader, breakup_chunk
from test_bag_cli import call, make_bag

Msg = tuple[str, int, bytes]  # topic, log time [ns], CDR bytes


def chunks_of(mcap: Path) -> list[tuple[int, int, Chunk, list[Msg]]]:
    """Every chunk of an MCAP file: its record's byte range, the record, and its messages."""
    out: list[tuple[int, int, Chunk, list[Msg]]] = []
    topics: dict[int, str] = {}
    with mcap.open("rb") as f, contextlib.suppress(EndOfFile):  # a killed writer's file just ends
        start = 8
        for r in StreamReader(f, emit_chunks=True).records:
            end = f.tell()
            if isinstance(r, Chunk):
                msgs = []
                for x in breakup_chunk(r, validate_crc=True):
                    if isinstance(x, Channel):
                        topics[x.id] = x.topic
                    elif isinstance(x, Message):
                        msgs.append((topics[x.channel_id], x.log_time, x.data))
                out.append((start, end, r, msgs))
            start = end
    return out


def messages_of(bag: Path) -> Counter[Msg]:
    """The messages of a readable bag, as a multiset of (topic, log time, bytes)."""
    got: Counter[Msg] = Counter()
    for topic, raw in R.read_raw(bag).items():
        p = raw.payloads
        for t, s, n in zip(raw.log_time_ns.tolist(), p.starts.tolist(), p.lengths.tolist(), strict=True):
            got[(topic, int(t), bytes(p.flat[s : s + n]))] += 1
    return got


def copy_bag(src: Path, dest: Path) -> Path:
    dest.mkdir()
    for f in src.iterdir():
        (dest / f.name).write_bytes(f.read_bytes())
    return dest


def overwrite(mcap: Path, regions: list[tuple[int, int]], seed: int = 3) -> None:
    """Overwrite the bytes ``[a, b)`` of each region with noise."""
    raw = bytearray(mcap.read_bytes())
    rng = np.random.default_rng(seed)
    for a, b in regions:
        raw[a:b] = rng.integers(0, 256, size=b - a, dtype=np.uint8).tobytes()
    mcap.write_bytes(bytes(raw))


def across(chunks: list[tuple[int, int, Chunk, list[Msg]]], k: int) -> tuple[int, int]:
    """A region from the middle of chunk k's data through the header of chunk k + 1."""
    (a0, a1, _, _), (b0, b1, _, _) = chunks[k], chunks[k + 1]
    return (a0 + a1) // 2, (b0 + b1) // 2


def damaged_copy(
    finished: Path, tmp_path: Path, where: list[int]
) -> tuple[Path, Path, list[tuple[int, int, Chunk, list[Msg]]], list[tuple[int, int]]]:
    """A copy of ``finished`` with noise across the end of each chunk ``where`` and the next:
    the bag, its MCAP file, its chunks as they were and the regions overwritten."""
    bag = copy_bag(finished, tmp_path / "run_r")
    mcap = bag / "run_r.mcap"
    chunks = chunks_of(mcap)
    regions = [across(chunks, k) for k in where]
    overwrite(mcap, regions)
    return bag, mcap, chunks, regions


@pytest.fixture(scope="module")
def finished(tmp_path_factory: pytest.TempPathFactory) -> Path:
    path = tmp_path_factory.mktemp("resync") / "run_r"
    make_bag(path)
    return path


def check_recovery(
    bag: Path, out: Path, chunks: list[tuple[int, int, Chunk, list[Msg]]], regions: list[tuple[int, int]]
) -> R.RecoveryReport:
    """Recover ``bag`` into ``out``; every chunk the regions miss must come back whole."""
    hit = [any(a < e and s < b for a, b in regions) for s, e, _, _ in chunks]
    intact = Counter(m for (_, _, _, msgs), h in zip(chunks, hit, strict=True) if not h for m in msgs)
    lost = Counter(m for (_, _, _, msgs), h in zip(chunks, hit, strict=True) if h for m in msgs)
    assert 0 < sum(lost.values()) and any(hit)
    report = R.recover(bag, out=out)
    assert messages_of(out) == intact  # every intact chunk's messages, byte for byte, and nothing else
    assert report.chunks == hit.count(False) and report.total_messages == sum(intact.values())
    spans = [d.span for d in report.damage if d.kind != "index"]
    assert all(s is not None for s in spans)
    for _, t, _ in lost:  # the report's log-time spans cover every lost message
        assert any(s is not None and s[0] <= t <= s[1] for s in spans), R.iso_time(t)
    covered = [(d.offset, d.end) for d in report.damage if d.kind in ("chunk", "unreadable")]
    for a, b in regions:  # ... and its byte ranges cover the damage at both ends
        assert any(x <= a < y for x, y in covered) and any(x < b <= y for x, y in covered)
    data = R.read_run(out)
    assert data.manifest is not None and data.manifest.outcome == "recovered"
    return report


@pytest.mark.parametrize("where", [[4], [2, 6]], ids=["one region", "two regions"])
def test_recover_with_the_summary_keeps_every_chunk_its_index_lists_intact(
    finished: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str], where: list[int]
) -> None:
    bag, _, chunks, regions = damaged_copy(finished, tmp_path, where)
    with pytest.raises(BagError, match="is damaged"):
        R.read_run(bag)
    report = check_recovery(bag, tmp_path / "rec", chunks, regions)
    damaged = [d for d in report.damage if d.kind == "chunk"]
    assert [d.chunk for d in damaged] == [n + 1 for k in where for n in (k, k + 1)]
    for d in damaged:  # named by number, bytes and log time, all from the chunk index
        start, end, c, _ = chunks[d.chunk - 1]
        assert (d.chunks, d.offset, d.end) == (len(chunks), start, end)
        assert (d.start_ns, d.end_ns) == (c.message_start_time, c.message_end_time)
    assert report.tail_bytes == 0 and report.partial_chunk is None and report.bad_chunks == len(damaged)
    expected = Counter(t for t, _, _ in (m for k in where for n in (k, k + 1) for m in chunks[n][3]))
    lost = report.lost_messages()
    assert lost is not None and {t: n for t, n in lost.items() if n} == dict(expected)
    text = report.describe()
    assert "truncated" not in text and f"{len(damaged)} damaged chunk(s) skipped: " in text
    first = min(c.message_start_time for _, _, c, _ in chunks)
    for d in damaged:  # and in seconds from the record's first message, a damaged first chunk's or not
        assert d.start_ns is not None and d.end_ns is not None
        span = f"log time {R.iso_time(d.start_ns)} .. {R.iso_time(d.end_ns)}"
        into = f"{(d.start_ns - first) / 1e9:.3f}..{(d.end_ns - first) / 1e9:.3f} s into the record"
        assert f"{span}, {into} (chunk {d.chunk} of {len(chunks)}, bytes {d.offset}..{d.end})" in text
    rc, out, err = call(capsys, "bag", "recover", bag, "--out", tmp_path / "text")
    assert rc == 0, err
    assert (
        out.splitlines()[-1] == f"where the samples are missing (seq and seconds): fosusp bag info {tmp_path / 'text'}"
    )
    rc, out, err = call(capsys, "bag", "info", tmp_path / "text")
    assert rc == 0 and "missing seq " in out, err  # and there they are
    rc, out, err = call(capsys, "bag", "recover", bag, "--json")
    assert rc == 0, err
    doc = json.loads(out)
    assert [(x["kind"], x["chunk"], x["offset"], x["end"]) for x in doc["damage"]] == [
        ("chunk", d.chunk, d.offset, d.end) for d in damaged
    ]
    assert doc["tail_bytes"] == 0 and sum(doc["lost_messages"].values()) == sum(expected.values())


def _cut_footer(mcap: Path) -> None:
    mcap.write_bytes(mcap.read_bytes()[:-30])


def _overwrite_summary(mcap: Path) -> None:
    raw = mcap.read_bytes()
    (summary_start,) = struct.unpack_from("<Q", raw, len(raw) - 8 - 20)  # the footer's first field
    overwrite(mcap, [(summary_start, summary_start + 300)], seed=11)


@pytest.mark.parametrize("where", [[4], [2, 6]], ids=["one region", "two regions"])
@pytest.mark.parametrize("summary", ["footer cut", "summary overwritten"])
def test_recover_without_the_summary_resynchronises_on_the_next_chunk(
    finished: Path, tmp_path: Path, where: list[int], summary: str
) -> None:
    bag, mcap, chunks, regions = damaged_copy(finished, tmp_path, where)
    (_cut_footer if summary == "footer cut" else _overwrite_summary)(mcap)
    report = check_recovery(bag, tmp_path / "rec", chunks, regions)
    assert report.expected_from == "metadata.yaml"
    lost = report.lost_messages()
    assert lost is not None and sum(lost.values()) == sum(len(chunks[n][3]) for k in where for n in (k, k + 1))
    kinds = Counter(d.kind for d in report.damage)
    # each region: chunk k's header reads (its data do not), chunk k + 1's does not (unreadable)
    assert kinds["chunk"] == kinds["unreadable"] == len(where)
    text = report.describe()
    if summary == "footer cut":  # the cut is a tail, of the summary only; the damage is not
        assert 0 < report.tail_bytes < 100 and f"a {report.tail_bytes}-byte truncated tail" in text
        assert kinds["index"] == 0
    else:
        assert report.tail_bytes == 0 and "truncated" not in text and kinds["index"] == 1
        assert "summary does not read" in text
    unread = [d for d in report.damage if d.kind == "unreadable"]
    for d in unread:  # the log-time gap the stretch leaves: from the chunk before to the chunk after
        before = max(c.message_end_time for s, _, c, _ in chunks if s < d.offset)
        after = min(c.message_start_time for s, _, c, _ in chunks if s >= d.end)
        assert (d.start_ns, d.end_ns) == (before, after)
        assert f"bytes {d.offset}..{d.end} ({d.end - d.offset} bytes, after log time {R.iso_time(before)}" in text


def test_recover_of_a_killed_writer_with_damage_keeps_every_intact_chunk_and_bounds_the_loss(
    tmp_path: Path,
) -> None:
    bag = tmp_path / "killed"
    make_bag(bag, close=False)
    mcap = bag / "killed.mcap"
    chunks = chunks_of(mcap)
    regions = [across(chunks, 3)]
    overwrite(mcap, regions)
    full = Counter(t for _, _, _, msgs in chunks for t, _, _ in msgs)
    report = check_recovery(bag, tmp_path / "rec", chunks, regions)
    assert report.expected is None and report.loss_bound_s == 0.5
    got = Counter(t for t, _, _ in messages_of(tmp_path / "rec"))
    bound = report.max_lost_messages()
    assert bound and all(full[t] - got[t] <= bound[t] for t in full)  # the bound holds with the damage
    manifest = R.read_run(tmp_path / "rec").manifest
    assert manifest is not None and manifest.reason.startswith("writer died (1 damaged chunk(s) skipped")


def test_a_damaged_message_index_alone_is_rebuilt_and_loses_nothing(finished: Path, tmp_path: Path) -> None:
    bag = copy_bag(finished, tmp_path / "run_r")
    mcap = bag / "run_r.mcap"
    chunks = chunks_of(mcap)
    end, next_start = chunks[3][1], chunks[4][0]
    overwrite(mcap, [(end + 20, next_start - 5)])  # the message index records after chunk 4
    with pytest.raises(BagError, match="message index"):
        R.read_run(bag)
    before = messages_of(finished)
    report = R.recover(bag)  # not refused as complete
    assert messages_of(bag) == before and report.bad_chunks == 0 and report.chunks == len(chunks)
    (d,) = report.damage
    assert d.kind == "index" and d.chunk == 4 and d.offset == end
    lost = report.lost_messages()
    assert lost is not None and set(lost.values()) == {0}
    assert "holding no messages, rebuilt" in report.describe() and "damaged chunk" not in report.describe()


def test_recover_of_100_kB_of_noise_in_a_finished_bag_keeps_every_chunk_after_it(
    finished: Path, tmp_path: Path
) -> None:
    """The damage a reviewer found dropping every chunk after it: 100 kB of noise in the middle
    of a finished file, its footer and summary intact."""
    bag = copy_bag(finished, tmp_path / "run_r")
    mcap = bag / "run_r.mcap"
    chunks = chunks_of(mcap)
    start = chunks[3][0] + 500
    regions = [(start, start + 100_000)]
    overwrite(mcap, regions)
    report = check_recovery(bag, tmp_path / "rec", chunks, regions)
    after = [c for c in chunks if c[0] >= start + 100_000]
    assert len(after) >= 5 and report.chunks == len(chunks) - len(report.damage)
    assert report.tail_bytes == 0 and "truncated" not in report.describe()


def test_after_unreadable_bytes_the_walk_waits_for_a_chunk_that_reads_whole(tmp_path: Path) -> None:
    """Noise over chunk 4's message index and inside chunk 5's data, chunk 5's header intact: the
    walk does not resume on that header (its data do not read) but on chunk 6, and the gap it
    reports covers chunk 5's log time."""
    bag = tmp_path / "killed"
    make_bag(bag, close=False)
    mcap = bag / "killed.mcap"
    chunks = chunks_of(mcap)
    end4, (s5, e5, c5, _) = chunks[3][1], chunks[4]
    regions = [(end4 + 3, s5 - 3), (s5 + 200, (s5 + e5) // 2)]
    overwrite(mcap, regions)
    report = check_recovery(bag, tmp_path / "rec", chunks, regions)
    (d,) = report.damage
    assert (d.kind, d.offset, d.end) == ("unreadable", end4, chunks[5][0])
    assert d.start_ns == chunks[3][2].message_end_time and d.end_ns == chunks[5][2].message_start_time
    assert d.start_ns <= c5.message_start_time and c5.message_end_time <= d.end_ns
