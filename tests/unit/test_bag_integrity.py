"""Bag integrity: chunk CRCs, recovery that counts the true loss, self-contained bags.

Every bag here is written offline by :class:`fosusp_core.records.BagWriter` (no ROS graph) and
then damaged on purpose: a flipped bit, a cut at a byte offset, a zeroed chunk, a deleted
``metadata.yaml``. What is lost is known exactly (the arrays the bag was written from), so the
reports are checked against it.
"""

from __future__ import annotations

import contextlib
import sys
import zlib
from pathlib import Path

import fosusp_core.records as R
import numpy as np
import pytest
from fosusp_core.errors import BagError
from mcap.exceptions import EndOfFile
from mcap.records import Chunk
from mcap.stream_reader import StreamReader
from test_bag_cli import call, make_bag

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
        with pytest.raises(BagError, match=r"chunk 4 of \d+ \(byte \d+, log time .* \.\. .*\) is damaged"):
            R.read_run(bag)
