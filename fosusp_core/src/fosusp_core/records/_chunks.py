"""MCAP chunk records read by hand: where a chunk is, and its records with the CRC checked.

The fast reader takes chunks straight from the file; a damaged one is named by its number, byte
offset and log-time range, so that a user knows which stretch of the run is lost.
"""

from __future__ import annotations

import struct
import sys
import zlib
from dataclasses import dataclass
from pathlib import Path

from fosusp_core.errors import BagError
from fosusp_core.records._manifest import iso_time

if sys.version_info >= (3, 14):
    from compression import zstd
else:
    from backports import zstd

__all__ = ["ChunkPlace", "chunk_data"]


def _one_line(err: BaseException) -> str:
    text = " ".join(str(err).split()) or type(err).__name__
    return text if len(text) < 300 else text[:297] + "..."


@dataclass(frozen=True)
class ChunkPlace:
    """Where a chunk is, for a message naming it: file, number, byte offset, log-time range.

    Attributes
    ----------
    path : Path
        The MCAP file.
    number, count : int
        The chunk's position in the file (from 1 in messages) and how many chunks it has
        (0 when unknown, as in a file read front to back).
    offset : int
        Byte offset of the chunk record.
    start_ns, end_ns : int
        Log time of the chunk's first and last message [ns since the epoch].
    """

    path: Path
    number: int
    count: int
    offset: int
    start_ns: int
    end_ns: int

    @property
    def time_range(self) -> str:
        """The chunk's log-time range as ISO 8601 UTC text."""
        return f"{iso_time(self.start_ns)} .. {iso_time(self.end_ns)}"

    def damaged(self, why: str) -> str:
        """One line: this chunk is damaged, and why."""
        of = f" of {self.count}" if self.count else ""
        return (
            f"{self.path}: chunk {self.number + 1}{of} (byte {self.offset}, log time {self.time_range}) "
            f"is damaged: {why}"
        )


def chunk_data(raw: bytes, where: ChunkPlace) -> bytes:
    """The uncompressed records of the chunk record ``raw`` (opcode first), CRC checked.

    Raises
    ------
    BagError
        Naming the chunk and its time range if the record is cut short, its compression is
        unknown, its data does not decompress, or its CRC32 differs from ``uncompressed_crc``
        (a CRC of 0 means "not computed" in MCAP and is not checked).
    """
    try:
        size, crc, clen = struct.unpack_from("<QII", raw, 25)
        compression = raw[41 : 41 + clen].decode()
        (body_len,) = struct.unpack_from("<Q", raw, 41 + clen)
    except (struct.error, UnicodeDecodeError) as err:
        raise BagError(where.damaged(f"unreadable chunk header ({_one_line(err)})")) from err
    body = raw[49 + clen : 49 + clen + body_len]
    if len(body) != body_len:
        raise BagError(where.damaged("its data is cut short"))
    if compression == "zstd":
        try:
            data = zstd.decompress(body)
        except Exception as err:  # ZstdError and kin: damaged compressed data
            raise BagError(where.damaged(f"its zstd data does not decompress ({_one_line(err)})")) from err
    elif compression == "":
        data = body
    else:
        raise BagError(where.damaged(f"compression {compression!r} is not supported (zstd or none)"))
    if len(data) != size:
        raise BagError(where.damaged(f"{len(data)} bytes uncompressed, its header says {size}"))
    if crc and zlib.crc32(data) != crc:
        raise BagError(where.damaged(f"CRC32 {zlib.crc32(data):08x} of its data differs from the recorded {crc:08x}"))
    return data
