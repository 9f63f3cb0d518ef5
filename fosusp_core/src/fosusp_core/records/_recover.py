"""Recovering a bag whose writer was killed.

Such a bag has no ``metadata.yaml`` and its MCAP file ends without a summary, often inside a
record. :func:`recover` reads it front to back with ``mcap``'s ``StreamReader``, keeps every
complete chunk (a chunk whose data does not decompress is skipped and counted), stops at the
truncated tail, and writes a new, complete bag from the messages it kept: same topics, types,
type hashes, QoS profiles and log times, the start manifest with outcome ``"recovered"``,
summary and ``metadata.yaml``. The new bag is built in a temporary folder and moved into place
only once complete, so a failure (a full disk) leaves the crashed bag as it was.

The same salvage serves a finished bag that readers refuse: an unreadable ``metadata.yaml``
(rebuilt) or a damaged chunk (a CRC mismatch, data that do not decompress: skipped, and its
log-time range reported). The loss is counted from what is found: when ``metadata.yaml`` or
the MCAP summary still give the message counts, the report gives the exact loss per topic;
only without either (a killed writer) is it the bound of the writer's open chunk.

In place (the default) the crashed MCAP file is kept as ``<name>.mcap.crashed`` inside the bag
folder and ``metadata.yaml`` is written last: until it exists the folder is still a crashed
bag, and ``recover`` can be run on it again.
"""

from __future__ import annotations

import dataclasses
import math
import os
import shutil
import struct
import tempfile
import zlib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from mcap.exceptions import McapError
from mcap.reader import make_reader
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import StreamReader, breakup_chunk
from rosbags.rosbag2.metadata import parse_qos
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from fosusp_core.atomic_files import fsync_folder, fsync_tree
from fosusp_core.errors import BagError, BagWriteError, YamlError
from fosusp_core.records._interfaces import Interfaces
from fosusp_core.records._manifest import RunManifest, iso_time
from fosusp_core.records._reader import BagLayout, _read_metadata, mcap_problem
from fosusp_core.records._writer import (
    CHUNKING_KEY,
    START_METADATA,
    BagWriter,
    Chunking,
    TopicSpec,
)
from fosusp_core.yaml_files import load_yaml_text

__all__ = ["CRASHED_SUFFIX", "RecoveryReport", "recover"]

CRASHED_SUFFIX = ".crashed"
"""Suffix the crashed MCAP file keeps after an in-place recovery."""


@dataclass(frozen=True, eq=False)
class RecoveryReport:
    """What :func:`recover` kept and lost.

    Attributes
    ----------
    source : Path
        The crashed MCAP file read.
    output : Path
        The recovered bag folder.
    messages : mapping of str to int
        Messages recovered per topic.
    chunks : int
        Complete chunks recovered.
    bad_chunks : int
        Complete chunks skipped because their data did not decompress.
    first_ns, last_good_ns : int or None
        Log time of the first and of the last recovered message [ns since the epoch].
    tail_bytes : int
        Bytes after the last complete record (a chunk being written, index records): lost.
    partial_chunk : (int, int) or None
        Log-time range [ns] of a chunk cut off in the tail, if its header survived.
    loss_bound_s : float or None
        The writer's chunk span: the most data [s] its open chunk can have held, hence the
        most a crash lost (``None`` for a bag not written by fosusp).
    rates_hz : mapping of str to float
        Recovered message rate per topic [Hz].
    manifest : RunManifest
        The manifest of the recovered bag.
    bad_chunk_ranges : tuple of (int, int)
        Log-time range [ns] of each skipped chunk, in file order.
    expected : mapping of str to int or None
        Messages per topic the bag held before the damage, if known.
    expected_from : str
        Where :attr:`expected` comes from: ``"metadata.yaml"``, ``"MCAP summary"`` or ``""``.
    """

    source: Path
    output: Path
    messages: Mapping[str, int]
    chunks: int
    bad_chunks: int
    first_ns: int | None
    last_good_ns: int | None
    tail_bytes: int
    partial_chunk: tuple[int, int] | None
    loss_bound_s: float | None
    rates_hz: Mapping[str, float] = field(default_factory=dict)
    manifest: RunManifest | None = None
    bad_chunk_ranges: tuple[tuple[int, int], ...] = ()
    expected: Mapping[str, int] | None = None
    expected_from: str = ""

    @property
    def total_messages(self) -> int:
        return sum(self.messages.values())

    @property
    def lost_seconds_at_least(self) -> float:
        """Data [s] known lost: up to the end of a cut-off chunk (0 if none was seen)."""
        if self.partial_chunk is None or self.last_good_ns is None:
            return 0.0
        return max(0.0, (self.partial_chunk[1] - self.last_good_ns) / 1e9)

    def lost_messages(self) -> dict[str, int] | None:
        """Messages lost per topic, counted against :attr:`expected`; ``None`` if unknown."""
        if self.expected is None:
            return None
        topics = sorted(set(self.expected) | set(self.messages))
        return {t: max(0, self.expected.get(t, 0) - self.messages.get(t, 0)) for t in topics}

    def max_lost_messages(self) -> dict[str, int]:
        """Upper bound of messages lost per topic by a killed writer: rate x (loss bound + one period).

        Empty when the loss is known exactly (:meth:`lost_messages`) or the bound is unknown.
        """
        if self.loss_bound_s is None or self.expected is not None:
            return {}
        return {t: math.ceil(r * self.loss_bound_s) + 1 for t, r in self.rates_hz.items() if r > 0}

    def describe(self) -> str:
        """Two lines for a person: what was kept, what was lost."""
        kept = (
            f"recovered {self.total_messages} messages on {len(self.messages)} topics from {self.chunks} complete "
            f"chunks, up to {iso_time(self.last_good_ns)}"
        )
        lost: list[str] = []
        if self.tail_bytes:
            lost.append(f"a {self.tail_bytes}-byte truncated tail")
        if self.partial_chunk is not None:
            lost.append(f"a cut-off chunk of {_span(self.partial_chunk)}")
        if self.bad_chunk_ranges:
            spans = "; ".join(_span(r) for r in self.bad_chunk_ranges)
            lost.append(f"{len(self.bad_chunk_ranges)} damaged chunk(s) skipped: {spans}")
        counted = self.lost_messages()
        if counted is not None:
            total = sum(counted.values())
            lost.append(f"{total} of {total + self.total_messages} messages (counted against {self.expected_from})")
        elif self.loss_bound_s is not None:
            lost.append(f"the writer's open chunk: at most {self.loss_bound_s:g} s after the last good time")
        return kept + "\n" + "lost: " + (", ".join(lost) if lost else "nothing")


def _span(r: tuple[int, int]) -> str:
    return f"log time {iso_time(r[0])} .. {iso_time(r[1])}"


def _start_info(meta: Metadata) -> tuple[RunManifest | None, Chunking | None]:
    data = meta.metadata
    manifest = RunManifest.from_custom_data(data, where="start record")
    chunk = None
    if CHUNKING_KEY in data:
        try:
            loaded = load_yaml_text(data[CHUNKING_KEY], source=f"start record: {CHUNKING_KEY}", strict=False)
        except YamlError:
            loaded = None  # a damaged record: recover without the chunk bounds
        if isinstance(loaded, Mapping):
            try:
                chunk = Chunking(
                    chunk_bytes=int(loaded["chunk_bytes"]),
                    chunk_span_s=float(loaded["chunk_span_s"]),
                    max_loss_s=float(loaded["max_loss_s"]),
                    byte_rate=float(loaded["byte_rate"]),
                )
            except (KeyError, TypeError, ValueError):
                chunk = None
    return manifest, chunk


def _partial_chunk(path: Path, at: int, size: int) -> tuple[int, int] | None:
    """Log-time range of a chunk record starting at byte ``at`` if its header survived."""
    if size - at < 9 + 16:
        return None
    with path.open("rb") as f:
        f.seek(at)
        head = f.read(25)
    if head[0] != 0x06:
        return None
    start, end = struct.unpack_from("<QQ", head, 9)
    return int(start), int(end)


def _source(bag: Path) -> Path:
    """The MCAP file of a crashed bag folder (or the kept original of an interrupted recovery)."""
    files = sorted(f for f in bag.glob("*.mcap") if f.is_file())
    if len(files) > 1:
        names = ", ".join(f.name for f in files)
        raise BagError(f"{bag}: holds several .mcap files ({names}); recover handles a bag with one")
    if files:
        return files[0]
    kept = sorted(f for f in bag.glob(f"*.mcap{CRASHED_SUFFIX}") if f.is_file())
    if kept and not (bag / "metadata.yaml").exists():
        return kept[0]
    raise BagError(f"{bag}: not a bag: no .mcap file to recover")


def recover(path: str | Path, *, out: str | Path | None = None) -> RecoveryReport:
    """Rebuild a bag whose writer was killed, or salvage one that readers refuse.

    Parameters
    ----------
    path : path
        The crashed or damaged bag folder (or its ``.mcap`` file).
    out : path, optional
        Write the recovered bag to this new folder and leave the crashed one untouched.
        Default: recover in place (the crashed file is kept as ``<name>.mcap.crashed``).

    Returns
    -------
    RecoveryReport

    Raises
    ------
    BagError
        If ``path`` is not a bag, is complete already (``metadata.yaml`` reads, the MCAP file
        is finished and no chunk is damaged), is not MCAP, or holds no complete chunk.
    BagWriteError
        If the recovered bag cannot be written (disk full, ``out`` exists); nothing is left
        behind and the crashed bag is unchanged.
    """
    p = Path(path)
    if not p.exists():
        raise BagError(f"{p}: no such file or folder; expected a crashed bag folder")
    bag = p.parent if p.is_file() else p
    mcap = p if p.is_file() else _source(bag)
    problem = mcap_problem(mcap, bag)
    if problem is not None and problem[0] != "truncated":
        raise BagError(problem[1])
    expected, metadata_reads = _expected_counts(bag, mcap, finished=problem is None)
    target = Path(out) if out is not None else None
    if target is not None and target.exists():
        raise BagWriteError(f"{target}: exists already; choose a new folder for the recovered bag")
    parent = target.parent if target is not None else bag
    name = target.name if target is not None else bag.name
    try:
        tmp = Path(tempfile.mkdtemp(dir=parent, prefix=f".{name}.", suffix=".recovering"))
    except OSError as err:
        message = f"{parent}: cannot create a temporary folder: {err.strerror or err}"
        raise BagWriteError(message) from err
    try:
        report = _rebuild(mcap, tmp / name, output=target if target is not None else bag, expected=expected)
        if problem is None and metadata_reads and not report.bad_chunk_ranges:
            raise BagError(
                f"{bag}: nothing to recover: the bag is complete (metadata.yaml reads, the MCAP file is "
                "finished and every chunk's CRC matches)"
            )
        built = tmp / name
        fsync_tree(built)  # the rebuilt files are on the disk before any name points at them
        if target is not None:
            os.rename(built, target)
            fsync_folder(target.parent)
        else:
            original = bag / f"{name}.mcap"
            if mcap.suffix == ".mcap":  # keep the crashed file (not when it is a kept one already)
                os.replace(mcap, mcap.with_name(mcap.name + CRASHED_SUFFIX))
            os.replace(built / f"{name}.mcap", original)
            os.replace(built / "metadata.yaml", bag / "metadata.yaml")  # the commit point
            fsync_folder(bag)
    except OSError as err:  # BagWriteError too: name the bag, not the temporary folder
        cause = err.__cause__ if isinstance(err, BagWriteError) and isinstance(err.__cause__, OSError) else err
        reason = cause.strerror if isinstance(cause, OSError) and cause.strerror else str(cause)
        message = f"{target if target is not None else bag}: cannot write the recovered bag: {reason}"
        raise BagWriteError(message) from err
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return report


@dataclass
class _Tally:
    """The messages copied so far: per topic their count and first and last log time [ns]."""

    counts: dict[str, int] = field(default_factory=dict)
    first: dict[str, int] = field(default_factory=dict)
    last: dict[str, int] = field(default_factory=dict)
    first_ns: int | None = None
    last_ns: int | None = None

    def add(self, topic: str, log_time: int) -> None:
        self.counts[topic] = self.counts.get(topic, 0) + 1
        self.first.setdefault(topic, log_time)
        self.last[topic] = log_time
        self.first_ns = log_time if self.first_ns is None else min(self.first_ns, log_time)
        self.last_ns = log_time if self.last_ns is None else max(self.last_ns, log_time)

    def rates_hz(self) -> dict[str, float]:
        """Mean message rate of each topic over its own span [Hz] (0 for a single message)."""
        c, f, la = self.counts, self.first, self.last
        return {t: (c[t] - 1) / ((la[t] - f[t]) / 1e9) if la[t] > f[t] else 0.0 for t in c}


@dataclass
class _Scan:
    """How far the read of the source got: chunks kept and skipped, bytes read (``good`` of ``size``)."""

    size: int
    chunks: int = 0
    bad_ranges: list[tuple[int, int]] = field(default_factory=list)
    good: int = 0
    chunk_bounds: Chunking | None = None


@dataclass(frozen=True)
class _Expected:
    """Messages per topic the bag held before the damage, and where that count comes from."""

    counts: Mapping[str, int] | None = None
    source: str = ""


def _rebuild(mcap: Path, dest: Path, *, output: Path, expected: _Expected) -> RecoveryReport:
    scan = _Scan(size=mcap.stat().st_size)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    topic_of: dict[int, str] = {}
    tally = _Tally()
    manifest: RunManifest | None = None
    writer: BagWriter | None = None
    try:
        with mcap.open("rb") as f:
            records = StreamReader(f, emit_chunks=True, record_size_limit=max(scan.size, 1)).records
            try:
                for rec in records:
                    pos = f.tell()
                    if pos > scan.size:
                        break
                    if isinstance(rec, Metadata) and rec.name == START_METADATA:
                        manifest, scan.chunk_bounds = _start_info(rec)
                    elif isinstance(rec, Chunk):
                        try:
                            inner = breakup_chunk(rec, validate_crc=True)
                        except Exception:  # a CRC mismatch, data that do not decompress: skip the chunk
                            scan.bad_ranges.append((rec.message_start_time, rec.message_end_time))
                            scan.good = pos
                            continue
                        for r in inner:
                            if isinstance(r, Schema):
                                schemas[r.id] = r
                            elif isinstance(r, Channel):
                                channels[r.id] = r
                            elif isinstance(r, Message):
                                if writer is None:
                                    writer = _new_writer(dest, manifest, scan.chunk_bounds, mcap, r.log_time)
                                if r.channel_id not in topic_of:
                                    topic_of[r.channel_id] = _add_topic(writer, channels, schemas, r.channel_id, mcap)
                                topic = topic_of[r.channel_id]
                                writer.write(topic, r.log_time, r.data)
                                tally.add(topic, r.log_time)
                        scan.chunks += 1
                    scan.good = pos
                else:  # the stream ended with the closing magic: nothing is cut off
                    scan.good = min(f.tell(), scan.size)
            except BagError:
                raise
            except BagWriteError:
                raise
            except Exception as err:  # the truncated tail: EndOfFile, struct.error, bad magic ...
                if scan.good == 0:
                    message = f"{mcap}: not an MCAP file: {' '.join(str(err).split()) or type(err).__name__}"
                    raise BagError(message) from err
        if writer is None:
            raise BagError(f"{mcap}: holds no complete chunk with messages: nothing to recover")
        return _close_recovered(writer, mcap, output, tally, scan, expected)
    except BaseException:
        if writer is not None:
            writer.abort()
        raise


def _close_recovered(
    writer: BagWriter, mcap: Path, output: Path, tally: _Tally, scan: _Scan, expected: _Expected
) -> RecoveryReport:
    """Close the rebuilt bag as recovered and report what was kept and lost."""
    tail = scan.size - scan.good
    partial = _partial_chunk(mcap, scan.good, scan.size) if tail else None
    last_ns = tally.last_ns
    assert last_ns is not None and tally.first_ns is not None
    bound = scan.chunk_bounds.chunk_span_s if scan.chunk_bounds is not None else None
    report = RecoveryReport(
        source=mcap,
        output=output,
        messages=dict(tally.counts),
        chunks=scan.chunks,
        bad_chunks=len(scan.bad_ranges),
        first_ns=tally.first_ns,
        last_good_ns=last_ns,
        tail_bytes=tail,
        partial_chunk=partial,
        loss_bound_s=bound,
        rates_hz=tally.rates_hz(),
        bad_chunk_ranges=tuple(scan.bad_ranges),
        expected=expected.counts,
        expected_from=expected.source,
    )
    lost = report.lost_messages()
    if tail:
        why = "writer died"
    else:
        why = f"salvaged ({len(scan.bad_ranges)} damaged chunk(s) skipped)" if scan.bad_ranges else "metadata rebuilt"
    reason = f"{why}; recovered {report.total_messages} messages up to {iso_time(last_ns)}"
    if lost is not None:
        reason += f", {sum(lost.values())} lost"
    writer.close("recovered", ended_ns=last_ns, reason=reason)
    return dataclasses.replace(report, manifest=writer.manifest)


def _expected_counts(bag: Path, mcap: Path, *, finished: bool) -> tuple[_Expected, bool]:
    """What the bag held before the damage, and whether its ``metadata.yaml`` reads.

    The counts come from ``metadata.yaml`` if it reads, else from the summary of a finished
    MCAP file; neither survives a killed writer.
    """
    meta = bag / "metadata.yaml"
    if meta.is_file():
        try:
            info = _read_metadata(BagLayout(bag, meta, ()))
            entries = info.get("topics_with_message_count") or []
            counts: dict[str, int] = {}
            for e in entries:
                name = str(e["topic_metadata"]["name"])
                counts[name] = counts.get(name, 0) + int(e["message_count"])
            return _Expected(counts, "metadata.yaml"), True
        except (BagError, KeyError, TypeError, ValueError):
            pass  # an unreadable metadata.yaml: recover rebuilds it
    if finished:
        try:
            with mcap.open("rb") as f:
                summary = make_reader(f).get_summary()
            if summary is not None and summary.statistics is not None:
                by_topic: dict[str, int] = {}
                for cid, n in summary.statistics.channel_message_counts.items():
                    topic = summary.channels[cid].topic
                    by_topic[topic] = by_topic.get(topic, 0) + n
                return _Expected(by_topic, "MCAP summary"), False
        except (McapError, OSError, struct.error, KeyError, ValueError, zlib.error):
            pass  # a damaged summary: count nothing
    return _Expected(), False


def _new_writer(
    dest: Path, manifest: RunManifest | None, chunk: Chunking | None, mcap: Path, first_ns: int
) -> BagWriter:
    base = manifest if manifest is not None else RunManifest(run_id=dest.name, started_ns=max(0, first_ns))
    typestore = get_typestore(Stores.EMPTY)
    interfaces = Interfaces(typestore=typestore, msg_dir=mcap, types=())
    bounds = (
        chunk if chunk is not None else Chunking(chunk_bytes=1 << 18, chunk_span_s=0.5, max_loss_s=1.0, byte_rate=0.0)
    )
    return BagWriter(dest, base, topics=(), interfaces=interfaces, chunk=bounds)


def _add_topic(
    writer: BagWriter, channels: Mapping[int, Channel], schemas: Mapping[int, Schema], cid: int, mcap: Path
) -> str:
    if cid not in channels:
        raise BagError(f"{mcap}: a message refers to channel {cid}, which the file never defines")
    ch = channels[cid]
    if ch.schema_id not in schemas:
        raise BagError(f"{mcap}: channel {ch.topic} refers to schema {ch.schema_id}, which the file never defines")
    schema = schemas[ch.schema_id]
    if ch.message_encoding != "cdr" or schema.encoding != "ros2msg":
        raise BagError(
            f"{mcap}: channel {ch.topic} is {ch.message_encoding}/{schema.encoding}: only cdr/ros2msg can be recovered"
        )
    ts = writer.interfaces.typestore
    if schema.name not in ts.fielddefs:
        try:
            ts.register(get_types_from_msg(schema.data.decode("utf-8"), schema.name))
        except Exception as err:  # rosbags raises several kinds on a bad definition
            message = f"{mcap}: schema of {schema.name} does not parse: {' '.join(str(err).split())}"
            raise BagError(message) from err
    qos_text = ch.metadata.get("offered_qos_profiles", "")
    try:
        qos = tuple(parse_qos(qos_text)) if qos_text else ()
    except Exception:  # unreadable QoS metadata: keep the topic without it
        qos = ()
    writer.add_topic(TopicSpec(name=ch.topic, msgtype=schema.name, rate_hz=1.0, qos=qos))
    return ch.topic
