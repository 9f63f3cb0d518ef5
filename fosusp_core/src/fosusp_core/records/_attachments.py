"""Files a bag keeps beside its messages: MCAP attachments, and the summary that indexes them.

A bag keeps a file its run depends on (a played drive file, :mod:`fosusp_core.records._drive`)
as an MCAP attachment record, written when the bag is opened, before the first chunk, so a
bag whose writer was killed still holds it. rosbags' MCAP writer indexes no attachments: its
summary section is written here instead, the same records in the same order with the
attachment indexes (op 0x0A), their summary offset and the statistics' ``attachment_count``
added, so ``mcap`` tools and readers list the attachments from the summary::

    data section:  header, start metadata, attachments, chunks (+ message indexes),
                   the rosbag2 metadata record, data end
    summary:       schemas, channels, chunk indexes, attachment indexes, metadata index,
                   statistics, summary offsets, footer
"""

from __future__ import annotations

import zlib
from dataclasses import dataclass
from io import BytesIO
from typing import TYPE_CHECKING

from rosbags.rosbag2.storage_mcap import (
    write_channel,
    write_record,
    write_schema,
    write_string,
    write_uint16,
    write_uint32,
    write_uint64,
)

from fosusp_core.errors import BagError

if TYPE_CHECKING:
    from collections.abc import Sequence
    from pathlib import Path
    from typing import BinaryIO

    from rosbags.rosbag2.storage_mcap import McapWriter

__all__ = ["BagAttachment", "Attached", "write_attachment", "write_summary", "read_attachments"]

_ATTACHMENT = 0x09
_ATTACHMENT_INDEX = 0x0A
_MAGIC = b"\x89MCAP\x30\r\n"


@dataclass(frozen=True)
class BagAttachment:
    """A file kept in a bag (an MCAP attachment).

    Attributes
    ----------
    name : str
        The attachment's name, e.g. ``"drive/drive.csv"``.
    media_type : str
        Its media type, e.g. ``"text/csv"``.
    data : bytes
        The file's bytes.
    log_time_ns, create_time_ns : int
        When it was recorded and when the file was made [ns since the epoch].
    """

    name: str
    media_type: str
    data: bytes
    log_time_ns: int
    create_time_ns: int

    def __post_init__(self) -> None:
        if not self.name or min(self.log_time_ns, self.create_time_ns) < 0:
            raise BagError(f"attachment {self.name!r}: needs a name and times >= 0 ns")


@dataclass(frozen=True)
class Attached:
    """An attachment written into the data section: its record's byte offset and length."""

    attachment: BagAttachment
    offset: int
    length: int


def write_attachment(bio: BinaryIO, att: BagAttachment) -> Attached:
    """Write the attachment record of ``att`` at the position of ``bio``; where it went.

    The record's CRC32 covers its fields from ``log_time`` to ``data``, as MCAP defines it.
    """
    rec = BytesIO()
    write_uint64(rec, att.log_time_ns)
    write_uint64(rec, att.create_time_ns)
    write_string(rec, att.name)
    write_string(rec, att.media_type)
    write_uint64(rec, len(att.data))
    rec.write(att.data)
    write_uint32(rec, zlib.crc32(rec.getbuffer()))
    offset = bio.tell()
    write_record(bio, _ATTACHMENT, rec)
    return Attached(att, offset, bio.tell() - offset)


def _attachment_index(bio: BinaryIO, a: Attached) -> None:
    rec = BytesIO()
    write_uint64(rec, a.offset)
    write_uint64(rec, a.length)
    write_uint64(rec, a.attachment.log_time_ns)
    write_uint64(rec, a.attachment.create_time_ns)
    write_uint64(rec, len(a.attachment.data))
    write_string(rec, a.attachment.name)
    write_string(rec, a.attachment.media_type)
    write_record(bio, _ATTACHMENT_INDEX, rec)


def _summary_offset(bio: BinaryIO, op: int, start: int, end: int) -> None:
    if start != end:
        rec = BytesIO()
        rec.write(bytes([op]))
        write_uint64(rec, start)
        write_uint64(rec, end - start)
        write_record(bio, 0x0E, rec)


def _statistics(bio: BinaryIO, w: McapWriter, attachments: int) -> None:
    rec = BytesIO()
    write_uint64(rec, sum(w.channel_stats.values()))
    write_uint16(rec, len(w.schemas))
    write_uint32(rec, len(w.channels))
    write_uint32(rec, attachments)
    write_uint32(rec, 1)  # the rosbag2 metadata record, the one rosbags indexes
    write_uint32(rec, len(w.chunks))
    write_uint64(rec, w.message_start_time)
    write_uint64(rec, w.message_end_time)
    write_uint32(rec, len(w.channel_stats) * 10)
    for cid, count in sorted(w.channel_stats.items()):
        write_uint16(rec, cid)
        write_uint64(rec, count)
    write_record(bio, 0x0B, rec)


def write_summary(w: McapWriter, metadata: str, attached: Sequence[Attached]) -> None:
    """Finish the MCAP file of ``w`` (its last chunk closed): rosbag2 metadata, summary, footer.

    What rosbags' ``McapWriter.close`` writes, with the attachment indexes of ``attached``
    (see the module notes); the file is closed.
    """
    bio = w.bio
    metadata_start = bio.tell()
    rec = BytesIO()
    write_string(rec, "rosbag2")
    sub = BytesIO()
    write_string(sub, "serialized_metadata")
    write_string(sub, metadata)
    write_uint32(rec, sub.tell())
    rec.write(sub.getbuffer())
    write_record(bio, 0x0C, rec)
    metadata_end = bio.tell()
    rec = BytesIO()
    write_uint32(rec, 0)
    write_record(bio, 0x0F, rec)  # data end

    starts = [bio.tell()]  # schemas, channels, chunk indexes, attachment indexes, metadata index
    for schema in w.schemas:
        write_schema(bio, schema)
    starts.append(bio.tell())
    for channel in w.channels:
        write_channel(bio, channel, w.schemas)
    starts.append(bio.tell())
    for chunk in w.chunks:
        write_record(bio, 0x08, chunk)
    starts.append(bio.tell())
    for a in attached:
        _attachment_index(bio, a)
    starts.append(bio.tell())
    rec = BytesIO()
    write_uint64(rec, metadata_start)
    write_uint64(rec, metadata_end - metadata_start)
    write_string(rec, "rosbag2")
    write_record(bio, 0x0D, rec)
    statistics_start = bio.tell()
    _statistics(bio, w, len(attached))
    offsets_start = bio.tell()
    ends = [*starts[1:], statistics_start, offsets_start]
    for op, start, end in zip((0x03, 0x04, 0x08, _ATTACHMENT_INDEX, 0x0D, 0x0B), [*starts, statistics_start], ends):
        _summary_offset(bio, op, start, end)

    rec = BytesIO()
    write_uint64(rec, starts[0])
    write_uint64(rec, offsets_start)
    write_uint32(rec, 0)  # no summary CRC, as rosbags
    write_record(bio, 0x02, rec)
    bio.write(_MAGIC)
    bio.close()


def read_attachments(mcap: Path) -> tuple[BagAttachment, ...]:
    """The attachments of a finished MCAP file, as its summary indexes them.

    Raises
    ------
    BagError
        Naming the file if an indexed attachment does not read.
    """
    from mcap.reader import make_reader

    try:
        with mcap.open("rb") as f:
            return tuple(
                BagAttachment(a.name, a.media_type, bytes(a.data), log_time_ns=a.log_time, create_time_ns=a.create_time)
                for a in make_reader(f).iter_attachments()
            )
    except BagError:
        raise
    except Exception as err:  # mcap raises McapError, struct.error, EndOfFile ... on damage
        raise BagError(f"{mcap}: an attachment does not read ({' '.join(str(err).split())[:200]})") from err
