"""Finding what is still readable in a damaged or cut MCAP file.

:func:`readable` goes through an MCAP file and yields, in file order, the records of every chunk
that decompresses and whose CRC matches, and the schema, channel, metadata and attachment
records outside chunks (an attachment only if its CRC matches). What it cannot use it
describes on the :class:`Salvage` it fills: :class:`Damage` entries and a cut-off tail.
How it finds the chunks depends on what survived:

* The summary reads (a finished file): every chunk its chunk index lists is read at its offset
  and kept if it decompresses and its CRC matches. A chunk that does not is named by its number,
  bytes and log-time range from the index, so damage inside one chunk costs that chunk and no
  other. The message index records after a kept chunk are checked too: the fast reader needs
  them; a damaged one holds no messages (the rebuilt bag gets new ones) but is reported.
* No summary (a killed writer, a damaged summary): the data section is walked record by record.
  Where a record does not read, the walk resynchronises on the next chunk record that reads
  whole: an opcode 0x06 whose header is self-consistent (the record length equals its fields
  plus its compressed data, a 64-bit equality that noise does not satisfy, and a known
  compression) and whose data decompress and match their CRC. The bytes skipped are reported as
  unreadable, with the log-time gap they leave between the chunks around them. When no chunk
  follows, the file ends there: a killed writer's cut-off tail (a chunk header there, running
  past the end, gives its log-time range) or, in a file with its footer, damage that runs into
  the summary.

A record outside a chunk is taken only if it fits in the file and reads as its type: a damaged
length would otherwise send the walk past intact chunks.
"""

from __future__ import annotations

import io
import mmap
import struct
import zlib
from collections import Counter
from collections.abc import Callable, Generator, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from mcap.data_stream import ReadDataStream
from mcap.records import (
    Attachment,
    AttachmentIndex,
    Channel,
    Chunk,
    ChunkIndex,
    DataEnd,
    Footer,
    Header,
    McapRecord,
    Message,
    MessageIndex,
    Metadata,
    MetadataIndex,
    Schema,
    Statistics,
    SummaryOffset,
)
from mcap.stream_reader import breakup_chunk
from mcap.summary import Summary

from fosusp_core.records._manifest import iso_time

__all__ = ["DAMAGE_KINDS", "Damage", "Salvage", "readable"]

DAMAGE_KINDS = ("chunk", "unreadable", "index")
"""What a :class:`Damage` entry is about (see :attr:`Damage.kind`)."""

_MAGIC_SIZE = 8
_CHUNK = 0x06
_MESSAGE = 0x05
_ATTACHMENT = 0x09
_COMPRESSIONS = {b"": "", b"zstd": "zstd", b"lz4": "lz4"}
_MAX_UNCOMPRESSED = 1 << 32  # MCAP's own record size limit; a larger chunk is taken as damage
_READERS: dict[int, Callable[[ReadDataStream], Any]] = {
    0x01: Header.read,
    0x02: Footer.read,
    0x03: Schema.read,
    0x04: Channel.read,
    0x07: MessageIndex.read,
    0x08: ChunkIndex.read,
    0x09: Attachment.read,
    0x0A: AttachmentIndex.read,
    0x0B: Statistics.read,
    0x0C: Metadata.read,
    0x0D: MetadataIndex.read,
    0x0E: SummaryOffset.read,
    0x0F: DataEnd.read,
}

Buffer = bytes | mmap.mmap
Found = McapRecord | list[McapRecord]


@dataclass(frozen=True)
class Damage:
    """A stretch of an MCAP file that recovery could not use.

    Attributes
    ----------
    kind : str
        ``"chunk"``: a chunk record whose data do not decompress or fail their CRC (or, with a
        summary, a listed chunk not found at its offset); its messages are lost.
        ``"unreadable"``: bytes that read as no record; what they held is unknown.
        ``"index"``: message index or summary records; they hold no messages and the rebuilt
        bag gets new ones.
    offset, end : int
        The bytes ``[offset, end)`` of the file.
    start_ns, end_ns : int or None
        Log time [ns since the epoch] the loss covers: a chunk's own range (from the chunk
        index, else its header); for unreadable bytes, from the end of the chunk before them to
        the start of the chunk after them (``None`` where there is none).
    chunk, chunks : int
        The chunk's number (from 1) and how many the chunk index lists (0 without an index).
    why : str
        What was wrong, for the record.
    """

    kind: str
    offset: int
    end: int
    start_ns: int | None = None
    end_ns: int | None = None
    chunk: int = 0
    chunks: int = 0
    why: str = ""

    @property
    def span(self) -> tuple[int, int] | None:
        """The log-time range ``(start_ns, end_ns)``, or ``None`` if either end is unknown."""
        if self.start_ns is None or self.end_ns is None:
            return None
        return self.start_ns, self.end_ns

    def describe(self, *, origin_ns: int | None = None) -> str:
        """Where the damage is, for a person: log time first, then chunk and bytes.

        With ``origin_ns`` (the record's first log time), a damaged chunk's span is also given
        in seconds into the record."""
        if self.kind == "unreadable":
            gap = f"after log time {iso_time(self.start_ns)}" if self.start_ns is not None else "before"
            if self.end_ns is not None:
                before = f"before log time {iso_time(self.end_ns)}"
                gap = f"{gap} and {before}" if self.start_ns is not None else before
            elif self.start_ns is None:
                gap = "with no readable chunk around them"
            return f"bytes {self.offset}..{self.end} ({self.end - self.offset} bytes, {gap})"
        where = f"bytes {self.offset}..{self.end}"
        if self.chunk:
            where = f"chunk {self.chunk} of {self.chunks}, {where}"
        if self.kind == "index":
            return where
        into = ""
        if origin_ns is not None and self.start_ns is not None and self.end_ns is not None:
            into = f", {(self.start_ns - origin_ns) / 1e9:.3f}..{(self.end_ns - origin_ns) / 1e9:.3f} s into the record"
        return f"log time {iso_time(self.start_ns)} .. {iso_time(self.end_ns)}{into} ({where})"


@dataclass
class Salvage:
    """What a read of an MCAP file has found so far; :func:`readable` fills it as it goes.

    Attributes
    ----------
    size : int
        Bytes in the file.
    finished : bool
        The file ends with the MCAP magic (its writer finished it).
    chunks : int
        Chunks kept (decompressed, CRC matched).
    damage : list of Damage
        What could not be used, in file order.
    tail_at : int or None
        First byte of the cut-off tail of a file with no footer.
    partial : (int, int) or None
        Log-time range [ns] of a chunk cut off in the tail, if its header survived.
    """

    size: int
    finished: bool
    chunks: int = 0
    damage: list[Damage] = field(default_factory=list)
    tail_at: int | None = None
    partial: tuple[int, int] | None = None

    @property
    def tail_bytes(self) -> int:
        return 0 if self.tail_at is None else self.size - self.tail_at


@dataclass(frozen=True)
class _Head:
    """A chunk record's header fields, once they are consistent with each other."""

    offset: int
    end: int
    start_ns: int
    end_ns: int
    size: int
    crc: int
    compression: str
    data_at: int
    data_len: int


def _head(buf: Buffer, at: int) -> _Head | None:
    """The header of a chunk record at byte ``at`` if it is self-consistent, else ``None``.

    The record may run past the end of the file (a cut-off chunk): only the header is read.
    """
    if at + 49 > len(buf) or buf[at] != _CHUNK:
        return None
    length, start, end, size, crc, clen = struct.unpack_from("<QQQQII", buf, at + 1)
    if clen > 4 or at + 49 + clen > len(buf) or size > _MAX_UNCOMPRESSED:
        return None
    compression = _COMPRESSIONS.get(bytes(buf[at + 41 : at + 41 + clen]))
    (data_len,) = struct.unpack_from("<Q", buf, at + 41 + clen)
    if compression is None or length != 40 + clen + data_len or (compression == "" and size != data_len):
        return None
    return _Head(at, at + 9 + length, start, end, size, crc, compression, at + 49 + clen, data_len)


def _open(buf: Buffer, head: _Head) -> list[McapRecord] | str:
    """The records of a complete chunk, or why they cannot be had (decompression, CRC)."""
    chunk = Chunk(
        compression=head.compression,
        data=bytes(buf[head.data_at : head.data_at + head.data_len]),
        message_end_time=head.end_ns,
        message_start_time=head.start_ns,
        uncompressed_crc=head.crc,
        uncompressed_size=head.size,
    )
    try:
        return breakup_chunk(chunk, validate_crc=True)
    except Exception as err:  # zstd, lz4, CRC and record errors: whatever it is, the chunk is damaged
        return " ".join(str(err).split())[:200] or type(err).__name__


def _record(buf: Buffer, at: int, end: int) -> tuple[int, McapRecord | None] | None:
    """``(length, record)`` of a non-chunk record at ``at`` that fits before ``end`` and reads.

    ``record`` is ``None`` for an opcode this reader does not know (MCAP lets readers skip those).
    """
    if at + 9 > end:
        return None
    op = buf[at]
    (length,) = struct.unpack_from("<Q", buf, at + 1)
    if op in (0, _CHUNK) or at + 9 + length > end:
        return None
    read = _READERS.get(op)
    if read is None and op != _MESSAGE:
        return length, None
    body = bytes(buf[at + 9 : at + 9 + length])
    if op == _ATTACHMENT and (length < 4 or zlib.crc32(body[:-4]) != int.from_bytes(body[-4:], "little")):
        return None  # a kept file whose bytes changed: unreadable, not a wrong file
    stream = ReadDataStream(io.BytesIO(body))
    try:
        rec = Message.read(stream, length) if read is None else read(stream)
    except Exception:  # struct.error, EndOfFile, UnicodeDecodeError ...: not a record of its type
        return None
    return (length, rec) if isinstance(rec, McapRecord) else None


def _resync(buf: Buffer, start: int, end: int, *, cut: bool) -> _Head | None:
    """The next chunk at or after ``start``, before ``end``: a self-consistent header whose data
    decompress and match their CRC, or (``cut``: the file has no footer) the header of a chunk
    that runs past the end of the file."""
    at = start
    while True:
        at = buf.find(b"\x06", at, end)
        if at < 0:
            return None
        head = _head(buf, at)
        if head is not None and head.end > len(buf) and cut:
            return head
        if head is not None and head.end <= end and isinstance(_open(buf, head), list):
            return head
        at += 1


def _walk(buf: Buffer, pos: int, state: Salvage, *, stop: int | None) -> Generator[Found, None, int | None]:
    """Walk records from ``pos`` to ``stop`` (default: the data end); return the data end's offset."""
    end = state.size if stop is None else stop
    last_ns: int | None = None
    while pos < end:
        head = _head(buf, pos)
        if head is not None and head.end <= end:
            got = _open(buf, head)
            if isinstance(got, str):
                state.damage.append(Damage("chunk", pos, head.end, head.start_ns, head.end_ns, why=got))
            else:
                state.chunks += 1
                yield got
            last_ns, pos = head.end_ns, head.end
            continue
        if head is not None and stop is None and not state.finished:  # a chunk cut off by the end of the file
            state.tail_at, state.partial = pos, (head.start_ns, head.end_ns)
            return None
        rec = None if head is not None else _record(buf, pos, end)
        if rec is not None:
            if isinstance(rec[1], (DataEnd, Footer)) and stop is None:
                return pos
            if isinstance(rec[1], (Schema, Channel, Metadata, Attachment)):
                yield rec[1]
            pos += 9 + rec[0]
            continue
        found = _resync(buf, pos + 1, end, cut=stop is None and not state.finished)
        if found is None:
            if stop is None and not state.finished:
                state.tail_at, state.partial = pos, _partial(buf, pos)
            else:
                state.damage.append(Damage("unreadable", pos, end, last_ns, None, why="no record reads here"))
            return None
        state.damage.append(
            Damage("unreadable", pos, found.offset, last_ns, found.start_ns, why="no record reads here")
        )
        pos = found.offset
    return None


def _partial(buf: Buffer, at: int) -> tuple[int, int] | None:
    """Log-time range of a chunk record starting at ``at`` cut off inside its header."""
    if len(buf) - at < 25 or buf[at] != _CHUNK:
        return None
    start, end = struct.unpack_from("<QQ", buf, at + 9)
    return int(start), int(end)


def _cut_summary(buf: Buffer, pos: int, state: Salvage) -> None:
    """Find where the summary of a file without footer is cut: the tail after its last record."""
    while pos < state.size:
        rec = _record(buf, pos, state.size)
        if rec is None:
            state.tail_at = pos
            return
        pos += 9 + rec[0]


def _index_problem(buf: Buffer, ci: ChunkIndex, records: Sequence[McapRecord]) -> str:
    """Why the message index records of a kept chunk would not serve a reader ('' if they do)."""
    lo = ci.chunk_start_offset + ci.chunk_length
    hi = lo + ci.message_index_length
    times: dict[int, Counter[int]] = {}
    for r in records:
        if isinstance(r, Message):
            times.setdefault(r.channel_id, Counter())[r.log_time] += 1
    if ci.message_index_offsets and set(ci.message_index_offsets) != set(times):
        return "its chunk index lists message indexes of other channels than the chunk holds"
    for cid, at in ci.message_index_offsets.items():
        rec = _record(buf, at, hi) if lo <= at else None
        index = rec[1] if rec is not None else None
        if not isinstance(index, MessageIndex) or index.channel_id != cid:
            return f"the message index of channel {cid} at byte {at} does not read"
        if Counter(t for t, _ in index.records) != times[cid]:
            return f"the message index of channel {cid} at byte {at} does not match the chunk's messages"
    return ""


def _indexed(buf: Buffer, indexes: Sequence[ChunkIndex], state: Salvage) -> Iterator[Found]:
    """The chunks the chunk index lists, each read at its offset."""
    for k, ci in enumerate(indexes):
        at, end = ci.chunk_start_offset, ci.chunk_start_offset + ci.chunk_length
        place = {"start_ns": ci.message_start_time, "end_ns": ci.message_end_time, "chunk": k + 1}
        head = _head(buf, at)
        if head is None or head.end != end or end > state.size:
            why = (
                "no chunk record at the offset its index gives" if head is None else "its record does not fit its index"
            )
            state.damage.append(Damage("chunk", at, end, chunks=len(indexes), why=why, **place))
            continue
        got = _open(buf, head)
        if isinstance(got, str):
            state.damage.append(Damage("chunk", at, end, chunks=len(indexes), why=got, **place))
            continue
        problem = _index_problem(buf, ci, got)
        if not problem and head.size != ci.uncompressed_size:
            problem = f"its chunk index says {ci.uncompressed_size} bytes uncompressed, the chunk {head.size}"
        if problem:
            state.damage.append(
                Damage("index", end, end + ci.message_index_length, chunks=len(indexes), why=problem, **place)
            )
        state.chunks += 1
        yield got


def _chunk_indexes(summary: Summary | None) -> list[ChunkIndex] | None:
    """The summary's chunk indexes in file order, if there are any and as many as its statistics say."""
    if summary is None or not summary.chunk_indexes:
        return None
    if summary.statistics is not None and summary.statistics.chunk_count != len(summary.chunk_indexes):
        return None
    return sorted(summary.chunk_indexes, key=lambda c: c.chunk_start_offset)


def readable(buf: Buffer, state: Salvage, *, summary: Summary | None, no_summary: str = "") -> Iterator[Found]:
    """Yield the readable records of the MCAP file in ``buf``, filling ``state`` with what is not.

    Parameters
    ----------
    buf : bytes or mmap
        The whole file.
    state : Salvage
        Filled as the records are yielded: chunks kept, damage, a cut-off tail.
    summary : mcap Summary, optional
        The file's summary if it reads: its chunk indexes say where every chunk is.
    no_summary : str
        Why a finished file has no usable summary, for its ``"index"`` damage entry.

    Yields
    ------
    McapRecord or list of McapRecord
        A schema, channel, metadata or attachment record outside chunks, or the records of a
        kept chunk.
    """
    indexes = _chunk_indexes(summary)
    if indexes is not None:
        yield from _walk(buf, _MAGIC_SIZE, state, stop=indexes[0].chunk_start_offset)
        yield from _indexed(buf, indexes, state)
        return
    data_end = yield from _walk(buf, _MAGIC_SIZE, state, stop=None)
    if data_end is None:
        return
    if state.finished:
        why = no_summary or "its summary lists no chunks"
        state.damage.append(Damage("index", data_end, state.size - _MAGIC_SIZE, why=why))
    else:
        _cut_summary(buf, data_end, state)
