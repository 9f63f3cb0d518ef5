"""Writing a run: a rosbag2 (version 9) MCAP bag with bounded chunks.

Chunk size and crash loss
-------------------------
MCAP keeps messages in chunks; the writer holds the open chunk in memory and writes it, zstd
compressed, when it closes. A writer killed mid-run (SIGKILL, power cut, OOM) leaves every
closed chunk in the file and loses the open one, so the open chunk bounds the loss.
:func:`chunking` sizes it from the expected byte rate of the recorded topics::

    byte_rate   = sum over topics of rate_hz * (cdr_bytes + 31)        [B/s]
    chunk_bytes = clamp(CHUNK_FILL * max_loss_s * byte_rate, 4 KiB, 1 MiB)
    chunk_span  = CHUNK_FILL * max_loss_s                              [s of log time]

``cdr_bytes`` is the serialised size of a typical message of the topic (its block length,
``frame_id``, 32-character strings) and 31 bytes is the MCAP message record around it (opcode,
length, channel id, sequence, log and publish time). A chunk closes when it reaches
``chunk_bytes`` *or* spans ``chunk_span`` of log time, whichever comes first, so at any rate
the open chunk holds at most ``chunk_span`` plus one message period of data: with the default
``max_loss_s = 1`` and ``CHUNK_FILL = 0.5`` a crash loses at most ~0.5 s, half the 1 s budget
(the margin covers a chunk being written when the process dies). For the /rig topics of
:data:`RIG_TOPICS` (three at 1 kHz of 116, 53 and 85 CDR bytes, the status at 10 Hz) that is
349 kB/s and chunks of 174 kB, one every 0.5 s, ~70 kB each after zstd for bench signals
(measured: 11 to 495 samples lost per SIGKILL, tests/reliability/test_bag_crash.py). What the
recorder has received but not yet written is lost too: on the wall clock that is its lag (the
poll period and any wait for a CPU); a lockstep loop running faster than the wall clock makes
that lag worth as many more samples. After each chunk the file is flushed to the operating
system (a killed process loses nothing the kernel has); ``fsync=True`` also forces it to the
disk, for power cuts, at one ``fsync`` per chunk.

Every chunk carries the CRC32 of its uncompressed records (MCAP ``uncompressed_crc``), so a
reader detects a flipped bit and names the damaged chunk instead of returning a wrong value.

The run manifest goes into the MCAP file as a metadata record before the first chunk (so a
crashed bag still says what it holds), followed by the files the bag keeps (attachments, see
:mod:`fosusp_core.records._attachments`), and, with the run's end and outcome, into the rosbag2
``custom_data`` when the bag is closed.
"""

from __future__ import annotations

import contextlib
import math
import os
import struct
import time
import zlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from io import BytesIO, StringIO
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Protocol

import numpy as np
from rosbags.interfaces import Qos, QosDurability, QosHistory, QosLiveliness, QosReliability, QosTime
from rosbags.rosbag2 import StoragePlugin, Writer, WriterError
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.rosbag2.storage_mcap import McapWriter, write_record, write_string, write_uint32

from fosusp_core.atomic_files import atomic_open
from fosusp_core.contract import (
    CIRCUIT_STATE_TOPIC,
    COMMAND_TOPIC,
    RIG_STATUS_TOPIC,
    SAMPLES_TOPIC,
    SENSOR_PROFILE,
    STATUS_PROFILE,
    QosSpec,
    StopCause,
)
from fosusp_core.errors import BagError, BagWriteError
from fosusp_core.records._attachments import BagAttachment, write_attachment, write_summary
from fosusp_core.records._batches import Batch, example_message
from fosusp_core.records._cdr import layout_of
from fosusp_core.records._interfaces import (
    ACTUATOR_COMMAND,
    CIRCUIT_STATE,
    DAQ_SAMPLES,
    RIG_STATUS,
    Interfaces,
    load_interfaces,
)
from fosusp_core.records._manifest import RunManifest
from fosusp_core.yaml_files import dump_yaml

if TYPE_CHECKING:
    from rosbags.interfaces import Connection

__all__ = [
    "INFINITE",
    "SENSOR_QOS",
    "STATUS_QOS",
    "TopicSpec",
    "DAQ_TOPIC",
    "COMMAND_TOPIC",
    "CIRCUIT_TOPIC",
    "STATUS_TOPIC",
    "RIG_TOPICS",
    "CHUNK_FILL",
    "MIN_CHUNK_BYTES",
    "MAX_CHUNK_BYTES",
    "MCAP_MESSAGE_OVERHEAD",
    "START_METADATA",
    "CHUNKING_KEY",
    "Chunking",
    "message_size",
    "chunking",
    "BagStorage",
    "Rosbag2McapStorage",
    "BagWriter",
]

INFINITE = QosTime(9223372036, 854775807)
"""rosbag2's spelling of an infinite QoS duration (RMW_DURATION_INFINITE) in version 9 metadata."""


def _qos(spec: QosSpec) -> Qos:
    return Qos(
        history=QosHistory.KEEP_LAST,
        depth=spec.depth,
        reliability=QosReliability.RELIABLE if spec.reliable else QosReliability.BEST_EFFORT,
        durability=QosDurability.TRANSIENT_LOCAL if spec.transient_local else QosDurability.VOLATILE,
        deadline=INFINITE,
        lifespan=INFINITE,
        liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=INFINITE,
        avoid_ros_namespace_conventions=False,
    )


SENSOR_QOS = _qos(SENSOR_PROFILE)
"""Offered QoS of the 1 kHz streams (the contract's :data:`~fosusp_core.contract.SENSOR_PROFILE`)."""
STATUS_QOS = _qos(STATUS_PROFILE)
"""Offered QoS of the rig status (the contract's :data:`~fosusp_core.contract.STATUS_PROFILE`)."""


@dataclass(frozen=True, kw_only=True)
class TopicSpec:
    """A topic to record.

    Attributes
    ----------
    name : str
        Topic name, e.g. ``"/rig/daq/samples"``.
    msgtype : str
        Message type, e.g. ``"fosusp_interfaces/msg/DaqSamples"``.
    rate_hz : float
        Expected message rate [Hz] (for ``DaqSamples``: sample rate / block length).
    samples_per_message : int
        Block length N of ``DaqSamples`` messages (1 for other types).
    frame_id : str
        Typical header frame id (for the size estimate only).
    qos : tuple of Qos
        Offered QoS profiles stored with the topic.
    """

    name: str
    msgtype: str
    rate_hz: float
    samples_per_message: int = 1
    frame_id: str = "rig"
    qos: tuple[Qos, ...] = (SENSOR_QOS,)

    def __post_init__(self) -> None:
        if not self.name.startswith("/") or any(c.isspace() for c in self.name):
            raise BagError(f"topic name {self.name!r} is not allowed: must start with '/' and hold no spaces")
        if not (math.isfinite(self.rate_hz) and self.rate_hz > 0):
            raise BagError(f"{self.name}: rate_hz = {self.rate_hz!r} is not allowed: must be a finite number > 0 Hz")
        if self.samples_per_message < 1:
            raise BagError(f"{self.name}: samples_per_message = {self.samples_per_message!r} must be >= 1")


DAQ_TOPIC = SAMPLES_TOPIC
CIRCUIT_TOPIC = CIRCUIT_STATE_TOPIC
STATUS_TOPIC = RIG_STATUS_TOPIC

RIG_TOPICS = (
    TopicSpec(name=DAQ_TOPIC, msgtype=DAQ_SAMPLES, rate_hz=1000.0),
    TopicSpec(name=COMMAND_TOPIC, msgtype=ACTUATOR_COMMAND, rate_hz=1000.0),
    TopicSpec(name=CIRCUIT_TOPIC, msgtype=CIRCUIT_STATE, rate_hz=1000.0),
    TopicSpec(name=STATUS_TOPIC, msgtype=RIG_STATUS, rate_hz=10.0, qos=(STATUS_QOS,)),
)
"""The bench graph's /rig topics at 1 kHz, one sample per DaqSamples message (the simulated rig)."""

CHUNK_FILL = 0.5
"""Fraction of the loss budget one chunk may span (see the module notes)."""
MIN_CHUNK_BYTES = 4096
MAX_CHUNK_BYTES = 1 << 20
MCAP_MESSAGE_OVERHEAD = 31
"""Bytes of an MCAP message record besides the payload: opcode 1, length 8, channel 2, sequence 4, two times 16."""

START_METADATA = "fosusp"
"""Name of the MCAP metadata record written before the first chunk."""
CHUNKING_KEY = "fosusp.chunking"

_CHUNK_CRC_AT = 33
"""Byte offset of ``uncompressed_crc`` in an MCAP chunk record: opcode 1, length 8, start, end and size 8 each."""


def message_size(interfaces: Interfaces, spec: TopicSpec) -> int:
    """Serialised size [bytes] of a typical message of ``spec`` (see the module notes)."""
    ts = interfaces.typestore
    if spec.msgtype not in ts.fielddefs:
        raise BagError(f"{spec.name}: unknown message type {spec.msgtype!r}")
    layout = layout_of(ts, spec.msgtype)
    if layout is not None:
        _, _, _, end = layout.offsets(len(spec.frame_id.encode()) + 1, spec.samples_per_message)
        return 4 + end
    try:
        return len(
            ts.serialize_cdr(example_message(ts, spec.msgtype, spec.samples_per_message, spec.frame_id), spec.msgtype)
        )
    except Exception as err:  # a type this estimate cannot build
        message = f"{spec.name}: cannot estimate the size of a {spec.msgtype} message: {err}"
        raise BagError(message) from err


@dataclass(frozen=True)
class Chunking:
    """How a bag is chunked (see the module notes).

    Attributes
    ----------
    chunk_bytes : int
        Uncompressed size at which a chunk closes [bytes].
    chunk_span_s : float
        Log-time span at which a chunk closes [s].
    max_loss_s : float
        The loss budget of a crash [s].
    byte_rate : float
        Expected rate of message bytes into chunks [B/s].
    """

    chunk_bytes: int
    chunk_span_s: float
    max_loss_s: float
    byte_rate: float

    def to_yaml(self) -> str:
        return dump_yaml(
            {
                "chunk_bytes": self.chunk_bytes,
                "chunk_span_s": self.chunk_span_s,
                "max_loss_s": self.max_loss_s,
                "byte_rate": self.byte_rate,
            }
        )


def chunking(interfaces: Interfaces, topics: Sequence[TopicSpec], *, max_loss_s: float = 1.0) -> Chunking:
    """The chunk size and span that keep a crash's loss within ``max_loss_s`` [s]."""
    if not (math.isfinite(max_loss_s) and 0.01 <= max_loss_s <= 60):
        raise BagError(f"max_loss_s = {max_loss_s!r} is not allowed: must be in [0.01, 60] s")
    rate = sum(t.rate_hz * (message_size(interfaces, t) + MCAP_MESSAGE_OVERHEAD) for t in topics)
    size = int(min(MAX_CHUNK_BYTES, max(MIN_CHUNK_BYTES, CHUNK_FILL * max_loss_s * rate)))
    return Chunking(chunk_bytes=size, chunk_span_s=CHUNK_FILL * max_loss_s, max_loss_s=max_loss_s, byte_rate=rate)


# ---------------------------------------------------------------------------- storage
class _BoundedMcapWriter(McapWriter):
    """rosbags' MCAP storage with our chunk bounds, a start metadata record and attachments, a
    flush per chunk, and a summary that indexes the attachments."""

    def __init__(
        self,
        path: Path,
        compression: CompressionMode,
        *,
        chunk_bytes: int,
        chunk_span_ns: int,
        start_metadata: Mapping[str, str],
        fsync: bool,
        attachments: Sequence[BagAttachment] = (),
    ) -> None:
        super().__init__(path, compression)
        self._chunk_bytes = chunk_bytes
        self._chunk_span_ns = chunk_span_ns
        self._fsync = fsync
        self.custom_data: dict[str, str] = {}  # what the metadata record must hold (set at close)
        rec = BytesIO()
        write_string(rec, START_METADATA)
        body = BytesIO()
        for key, value in start_metadata.items():
            write_string(body, key)
            write_string(body, value)
        write_uint32(rec, body.tell())
        rec.write(body.getbuffer())
        write_record(self.bio, 0x0C, rec)
        self._attached = [write_attachment(self.bio, a) for a in attachments]
        self._sync()

    def _sync(self) -> None:
        self.bio.flush()
        if self._fsync:
            os.fsync(self.bio.fileno())

    def write(self, connection: Connection, timestamp: int, data: bytes | memoryview) -> None:
        super().write(connection, timestamp, data)
        chunk = self.chunk
        if chunk.bio.tell() >= self._chunk_bytes or (
            chunk.message_end_time - chunk.message_start_time >= self._chunk_span_ns
        ):
            self.close_chunk()

    def close_chunk(self) -> None:
        # rosbags writes uncompressed_crc = 0 (unchecked); the CRC32 of the uncompressed records
        # goes into the chunk header afterwards, so every reader can detect a damaged chunk.
        crc = zlib.crc32(self.chunk.bio.getbuffer())
        start = self.bio.tell()
        super().close_chunk()
        end = self.bio.tell()
        self.bio.seek(start + _CHUNK_CRC_AT)
        self.bio.write(struct.pack("<I", crc))
        self.bio.seek(end)
        self._sync()

    def close(self, version: int, metadata: str) -> None:
        # The rosbag2 metadata record (what `ros2 bag info x.mcap` reads without metadata.yaml)
        # gets the custom data exactly, as metadata.yaml does (_keep_custom_data).
        # The summary indexes the attachments too, which rosbags' close would not (_attachments).
        kept = _with_custom_data(metadata, self.custom_data, within=None)
        if self.chunk.bio.tell():
            self.close_chunk()
        write_summary(self, metadata if kept is None else kept.strip(), self._attached)


class _Rosbag2Writer(Writer):
    """rosbags' rosbag2 writer (version 9, MCAP) on a storage made by ``factory``."""

    def __init__(self, path: Path, factory: Callable[[Path, CompressionMode], _BoundedMcapWriter]) -> None:
        super().__init__(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._factory = factory

    def open(self) -> None:
        try:
            self.path.mkdir(mode=0o755, parents=True)
        except FileExistsError as err:
            raise WriterError(f"{self.path} exists already, not overwriting.") from err
        self.storage = self._factory(self.path, self.compression_mode)

    def close(self) -> None:
        storage = self.storage
        if isinstance(storage, _BoundedMcapWriter):
            storage.custom_data = dict(self.custom_data)
        super().close()


class BagStorage(Protocol):
    """Where a :class:`BagWriter` puts messages: one bag on disk."""

    @property
    def path(self) -> Path:
        """The bag folder."""
        ...

    def add_topic(self, spec: TopicSpec, *, msgdef: str, type_hash: str) -> None:
        """Declare a topic before its first message."""
        ...

    def write(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one serialised (CDR) message received at ``log_time_ns`` [ns since the epoch]."""
        ...

    def close(self, custom_data: Mapping[str, str]) -> None:
        """Finish the bag: last chunk, summary, metadata with ``custom_data``."""
        ...

    def abort(self) -> None:
        """Stop without finishing (the bag is left as a crash would leave it)."""
        ...


def _with_custom_data(text: str, custom_data: Mapping[str, str], *, within: str | None) -> str | None:
    """rosbag2 metadata YAML ``text`` holding ``custom_data`` exactly; ``None`` if it does already.

    rosbags dumps the metadata with ruamel.yaml, whose emitter can lose a backslash where it wraps
    a long double-quoted line right after an escape (ruamel 0.19: ``"... \\n# ..."`` reads back as
    ``"...  n# ..."``). A manifest holding a backslash (a suspension file's comment with a Windows
    path) would come back changed, and its sha256 no longer match. Read back, and where it
    differs dumped again without wrapping. ``within`` names the mapping that holds
    ``custom_data`` (``metadata.yaml``'s ``rosbag2_bagfile_information``; ``None`` for the MCAP
    metadata record, which holds that mapping's content itself).
    """
    from ruamel.yaml import YAML

    loaded = YAML(typ="safe").load(text)
    info = loaded[within] if within is not None else loaded
    if dict(info.get("custom_data") or {}) == dict(custom_data):
        return None
    info["custom_data"] = dict(custom_data)
    out = YAML(typ="safe")
    out.default_flow_style = False
    out.width = 1 << 30  # no wrapping, so nothing to break
    dumped = StringIO()
    out.dump(loaded, dumped)
    return dumped.getvalue()


def _keep_custom_data(metadata: Path, custom_data: Mapping[str, str]) -> None:
    """Make sure ``metadata.yaml`` holds ``custom_data`` exactly (:func:`_with_custom_data`);
    rewrite it, atomically, if it does not."""
    kept = _with_custom_data(metadata.read_text(encoding="utf-8"), custom_data, within="rosbag2_bagfile_information")
    if kept is None:
        return
    with atomic_open(metadata, "w") as f:
        f.write(kept)


class Rosbag2McapStorage:
    """A rosbag2 version 9 bag with one zstd-chunked MCAP file, written with rosbags.

    Parameters
    ----------
    path : path
        Bag folder to create (must not exist); the file is ``<path>/<path.name>.mcap``.
    chunk : Chunking
        Chunk bounds.
    start_metadata : mapping of str to str
        Entries of the metadata record written before the first chunk.
    fsync : bool
        Force each chunk to the disk (power-cut safety) rather than only to the OS.
    attachments : sequence of BagAttachment
        Files to keep in the bag, written after the start metadata record.
    """

    def __init__(
        self,
        path: Path,
        *,
        chunk: Chunking,
        start_metadata: Mapping[str, str],
        fsync: bool = False,
        attachments: Sequence[BagAttachment] = (),
    ) -> None:
        self._path = path

        def factory(p: Path, mode: CompressionMode) -> _BoundedMcapWriter:
            return _BoundedMcapWriter(
                p,
                mode,
                chunk_bytes=chunk.chunk_bytes,
                chunk_span_ns=int(chunk.chunk_span_s * 1e9),
                start_metadata=start_metadata,
                fsync=fsync,
                attachments=attachments,
            )

        self._writer = _Rosbag2Writer(path, factory)
        self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._writer.open()
        self._connections: dict[str, Connection] = {}

    @property
    def path(self) -> Path:
        return self._path

    def add_topic(self, spec: TopicSpec, *, msgdef: str, type_hash: str) -> None:
        self._connections[spec.name] = self._writer.add_connection(
            spec.name, spec.msgtype, msgdef=msgdef, rihs01=type_hash, offered_qos_profiles=spec.qos
        )

    def write(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        self._writer.write(self._connections[topic], log_time_ns, data)

    def close(self, custom_data: Mapping[str, str]) -> None:
        for key, value in custom_data.items():
            self._writer.set_custom_data(key, value)
        self._writer.close()
        _keep_custom_data(self._path / "metadata.yaml", custom_data)

    def abort(self) -> None:
        self._writer.abort()


# ---------------------------------------------------------------------------- writer
class BagWriter:
    """Record one run into a new bag folder.

    Parameters
    ----------
    path : path
        Bag folder to create; it must not exist. The MCAP file is ``<path>/<name>.mcap``.
    manifest : RunManifest
        The run (outcome ``"running"`` until :meth:`close`).
    topics : sequence of TopicSpec
        Topics to record (default :data:`RIG_TOPICS`); their rates size the chunks.
    interfaces : Interfaces, optional
        Message types (default :func:`~fosusp_core.records.load_interfaces`).
    max_loss_s : float
        Most data [s] a crash of this writer may lose (see the module notes).
    fsync : bool
        Force every chunk to the disk, not only to the operating system.
    storage : callable, optional
        ``storage(path, chunk=..., start_metadata=..., fsync=..., attachments=...) ->
        BagStorage``; default :class:`Rosbag2McapStorage`.
    chunk : Chunking, optional
        Chunk bounds to use instead of computing them from the topics and ``max_loss_s``.
    attachments : sequence of BagAttachment
        Files the bag keeps (a played drive file), written when it is opened, before the first
        chunk, so a crashed bag still holds them.

    Notes
    -----
    :meth:`write` takes the CDR bytes a ``raw=True`` subscription hands over, unchanged.
    Used as a context manager the bag is closed on exit, with outcome ``"aborted"`` and the
    exception as reason if the block raised. A bag whose writer dies without closing has no
    ``metadata.yaml``; :func:`~fosusp_core.records.recover` rebuilds it.

    Raises
    ------
    BagWriteError
        If the folder exists or cannot be created, or a write fails (disk full ...).
    BagError
        For an unknown topic or message type.
    """

    def __init__(
        self,
        path: str | Path,
        manifest: RunManifest,
        *,
        topics: Sequence[TopicSpec] = RIG_TOPICS,
        interfaces: Interfaces | None = None,
        max_loss_s: float = 1.0,
        fsync: bool = False,
        storage: Callable[..., BagStorage] | None = None,
        chunk: Chunking | None = None,
        attachments: Sequence[BagAttachment] = (),
    ) -> None:
        self.path = Path(path)
        self.interfaces = interfaces if interfaces is not None else load_interfaces()
        names = [t.name for t in topics]
        if len(set(names)) != len(names):
            raise BagError(f"topics {names} name a topic twice")
        self.topics: dict[str, TopicSpec] = {t.name: t for t in topics}
        self.manifest = manifest
        self.chunking = chunk if chunk is not None else chunking(self.interfaces, topics, max_loss_s=max_loss_s)
        defs = {t.name: (self.interfaces.msgdef(t.msgtype), self.interfaces.type_hash(t.msgtype)) for t in topics}
        if self.path.exists():
            raise BagWriteError(f"{self.path}: exists already; a bag is never overwritten")
        start = {**manifest.custom_data(), CHUNKING_KEY: self.chunking.to_yaml()}
        make = storage if storage is not None else Rosbag2McapStorage
        try:
            self._storage: BagStorage = make(
                self.path, chunk=self.chunking, start_metadata=start, fsync=fsync, attachments=attachments
            )
            for t in topics:
                msgdef, type_hash = defs[t.name]
                self._storage.add_topic(t, msgdef=msgdef, type_hash=type_hash)
        except (OSError, WriterError) as err:
            message = f"{self.path}: cannot create the bag: {_reason(err)}"
            raise BagWriteError(message) from err
        self.counts: dict[str, int] = dict.fromkeys(names, 0)
        self.first_ns: int | None = None
        self.last_ns: int | None = None
        self._closed = False

    def add_topic(self, spec: TopicSpec) -> None:
        """Declare one more topic (e.g. a publisher that appeared mid-run); chunk bounds stay."""
        if self._closed:
            raise BagError(f"{self.path}: the bag is closed")
        if spec.name in self.topics:
            raise BagError(f"{self.path}: topic {spec.name!r} is already declared")
        msgdef, type_hash = self.interfaces.msgdef(spec.msgtype), self.interfaces.type_hash(spec.msgtype)
        try:
            self._storage.add_topic(spec, msgdef=msgdef, type_hash=type_hash)
        except (OSError, WriterError) as err:
            message = f"{self.path}: cannot add topic {spec.name}: {_reason(err)}"
            raise BagWriteError(message) from err
        self.topics[spec.name] = spec
        self.counts[spec.name] = 0

    def _check(self, topic: str) -> None:
        if self._closed:
            raise BagError(f"{self.path}: the bag is closed")
        if topic not in self.topics:
            raise BagError(f"{self.path}: topic {topic!r} was not declared; declared: {', '.join(self.topics)}")

    def write(self, topic: str, log_time_ns: int, data: bytes | memoryview) -> None:
        """Append one message: its CDR bytes as received, at ``log_time_ns`` [ns since the epoch]."""
        self._check(topic)
        try:
            self._storage.write(topic, log_time_ns, data)
        except OSError as err:
            message = f"{self.path}: cannot write {topic}: {_reason(err)}"
            raise BagWriteError(message) from err
        self.counts[topic] += 1
        if self.first_ns is None or log_time_ns < self.first_ns:
            self.first_ns = log_time_ns
        if self.last_ns is None or log_time_ns > self.last_ns:
            self.last_ns = log_time_ns

    def write_batches(self, *batches: Batch) -> None:
        """Append the messages of several batches interleaved in log-time order (stable)."""
        for b in batches:
            self._check(b.topic)
        if not batches:
            return
        times = np.concatenate([b.log_time_ns for b in batches])
        which = np.concatenate([np.full(len(b.payloads), k, dtype=np.int64) for k, b in enumerate(batches)])
        row = np.concatenate([np.arange(len(b.payloads), dtype=np.int64) for b in batches])
        order = np.argsort(times, kind="stable")
        flats = [memoryview(b.payloads.flat.data) for b in batches]
        starts = [b.payloads.starts.tolist() for b in batches]
        lengths = [b.payloads.lengths.tolist() for b in batches]
        topics = [b.topic for b in batches]
        write = self._storage.write
        try:
            for t, k, i in zip(times[order].tolist(), which[order].tolist(), row[order].tolist()):
                s = starts[k][i]
                write(topics[k], t, flats[k][s : s + lengths[k][i]])
        except OSError as err:
            message = f"{self.path}: cannot write: {_reason(err)}"
            raise BagWriteError(message) from err
        for b in batches:
            self.counts[b.topic] += len(b.payloads)
        lo, hi = int(times.min()), int(times.max())
        self.first_ns = lo if self.first_ns is None else min(self.first_ns, lo)
        self.last_ns = hi if self.last_ns is None else max(self.last_ns, hi)

    def close(
        self,
        outcome: str = "completed",
        *,
        ended_ns: int | None = None,
        reason: str = "",
        cause: StopCause = StopCause.NONE,
    ) -> Path:
        """Finish the bag with the run's end; returns the bag folder.

        ``ended_ns`` defaults to now.
        """
        if self._closed:
            return self.path
        end = ended_ns if ended_ns is not None else time.time_ns()
        final = self.manifest.ended(outcome, ended_ns=max(end, self.manifest.started_ns), reason=reason, cause=cause)
        custom = {**final.custom_data(), CHUNKING_KEY: self.chunking.to_yaml()}
        self._closed = True
        try:
            self._storage.close(custom)
        except OSError as err:
            message = f"{self.path}: cannot finish the bag: {_reason(err)}"
            raise BagWriteError(message) from err
        self.manifest = final
        return self.path

    def abort(self) -> None:
        """Stop without finishing: the bag is left as a crash leaves it (see :func:`recover`)."""
        if not self._closed:
            self._closed = True
            with contextlib.suppress(OSError):  # e.g. the full disk that made the caller give up
                self._storage.abort()

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        if exc is None:
            self.close()
        elif isinstance(exc, OSError):
            self.abort()
        else:
            self.close("aborted", reason=" ".join(f"{type(exc).__name__}: {exc}".split()))


def _reason(err: BaseException) -> str:
    if isinstance(err, OSError) and err.strerror:
        return err.strerror
    return " ".join(str(err).split())
