"""Messages for a bag from arrays: batches of serialised messages with their log times.

:func:`daq_batch` makes ``DaqSamples`` blocks from per-channel arrays and :func:`fields_batch`
messages of any bench type from per-field arrays; both give a :class:`Batch`, which
:meth:`fosusp_core.records.BagWriter.write_batches` writes. Fixed-layout types are encoded with
numpy (:mod:`fosusp_core.records._cdr`), the others with rosbags.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from rosbags.interfaces import Nodetype

from fosusp_core.contract import SAMPLES_TOPIC
from fosusp_core.errors import BagError
from fosusp_core.records._cdr import HEADER, Payloads, encode, fields_of, layout_of
from fosusp_core.records._interfaces import DAQ_SAMPLES, Interfaces

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray
    from rosbags.typesys.store import Typestore

__all__ = ["Batch", "example_message", "daq_batch", "fields_batch"]


@dataclass(frozen=True, eq=False)
class Batch:
    """Serialised messages of one topic with their log times [ns], for :meth:`BagWriter.write_batches`."""

    topic: str
    log_time_ns: NDArray[np.int64]
    payloads: Payloads

    def __post_init__(self) -> None:
        if self.log_time_ns.shape != (len(self.payloads),):
            raise BagError(f"{self.topic}: {self.log_time_ns.size} log times for {len(self.payloads)} messages")


def example_message(typestore: Typestore, msgtype: str, n: int, frame_id: str, text: str = "x" * 32) -> object:
    """A message of ``msgtype`` with sequences of ``n`` elements and strings ``text``."""
    kwargs: dict[str, Any] = {}
    for name, node, detail in fields_of(typestore, msgtype):
        if node == Nodetype.NAME:
            sub = str(detail)
            stamp: Any = example_message(typestore, "builtin_interfaces/msg/Time", n, "")
            kwargs[name] = (
                typestore.types[HEADER](stamp=stamp, frame_id=frame_id)
                if sub == HEADER
                else example_message(typestore, sub, n, frame_id, text)
            )
        elif node == Nodetype.BASE:
            base = detail[0]
            kwargs[name] = text if "string" in str(base) else (False if base == "bool" else 0)
        elif node == Nodetype.SEQUENCE:
            (inner_node, inner), _ = detail
            count = n if inner_node == Nodetype.BASE and inner[0] not in ("string", "wstring") else 0
            kwargs[name] = np.zeros(count, dtype=np.float64 if inner[0] == "float64" else np.uint8)
        else:
            (inner_node, inner), length = detail
            kwargs[name] = np.zeros(length, dtype=np.float64 if inner[0] == "float64" else np.uint8)
    return typestore.types[msgtype](**kwargs)


def daq_batch(
    interfaces: Interfaces,
    channels: Mapping[str, ArrayLike],
    *,
    t0_ns: int,
    sample_period: float = 1e-3,
    seq0: int = 0,
    block: int = 1,
    topic: str = SAMPLES_TOPIC,
    frame_id: str = "rig",
    latency_ns: int = 0,
) -> Batch:
    """``DaqSamples`` messages of ``block`` samples each from per-channel arrays.

    Parameters
    ----------
    interfaces : Interfaces
        Message types.
    channels : mapping of str to array_like
        ``body_acc`` [m/s^2], ``working_space`` [m], ``relative_velocity`` [m/s],
        ``tyre_load`` [N], ``actuator_disp`` [m]: equal-length 1-D arrays, a whole number of
        blocks; a missing channel is recorded as zeros.
    t0_ns : int
        Acquisition time of the first sample [ns since the epoch].
    sample_period : float
        Time between samples [s].
    seq0 : int
        Sequence number of the first sample.
    block : int
        Samples per message (N).
    latency_ns : int
        Log (receive) time after the acquisition time of a block's last sample [ns].
    """
    layout = layout_of(interfaces.typestore, DAQ_SAMPLES)
    if layout is None:
        raise BagError(f"{DAQ_SAMPLES} has no fixed layout in {interfaces.msg_dir}")
    unknown = sorted(set(channels) - set(layout.sequences))
    if unknown:
        raise BagError(f"unknown DaqSamples channel {unknown[0]!r}; channels: {', '.join(layout.sequences)}")
    arrays = {k: np.asarray(v, dtype=np.float64) for k, v in channels.items()}
    sizes = {a.shape for a in arrays.values()}
    if len(sizes) != 1 or len(next(iter(sizes))) != 1:
        raise BagError(f"DaqSamples channels must be 1-D arrays of one length, got shapes {sorted(sizes)}")
    n = next(iter(sizes))[0]
    if block < 1 or n % block:
        raise BagError(f"{n} samples is not a whole number of blocks of {block}")
    if not (math.isfinite(sample_period) and sample_period > 0):
        raise BagError(f"sample_period = {sample_period!r} is not allowed: must be a finite number > 0 s")
    m = n // block
    period_ns = sample_period * 1e9
    stamps = t0_ns + np.round(np.arange(m) * block * period_ns).astype(np.int64)
    seqs = {k: arrays[k].reshape(m, block) if k in arrays else np.zeros((m, block)) for k in layout.sequences}
    rows = encode(
        layout,
        count=m,
        stamp_ns=stamps,
        frame_id=frame_id,
        scalars={"seq": seq0 + np.arange(m, dtype=np.uint64) * block, "sample_period": sample_period},
        sequences=seqs,
    )
    log = stamps + int(round((block - 1) * period_ns)) + latency_ns
    return Batch(topic, log, Payloads.from_rows(rows))


def fields_batch(
    interfaces: Interfaces,
    topic: str,
    msgtype: str,
    *,
    stamp_ns: ArrayLike,
    fields: Mapping[str, ArrayLike],
    frame_id: str = "rig",
    log_time_ns: ArrayLike | None = None,
) -> Batch:
    """Messages of any bench type from per-field arrays (one value per message).

    ``stamp_ns`` gives the header stamps [ns since the epoch] and the message count; the log
    times default to the stamps. Fixed-layout types are encoded with numpy, the others (e.g.
    ``RigStatus``, whose strings are given as sequences of ``str``) with rosbags.
    """
    ts = interfaces.typestore
    stamps = np.asarray(stamp_ns, dtype=np.int64).reshape(-1)
    m = stamps.size
    log = stamps if log_time_ns is None else np.asarray(log_time_ns, dtype=np.int64).reshape(-1)
    layout = layout_of(ts, msgtype)
    if layout is not None and not layout.sequences:
        rows = encode(layout, count=m, stamp_ns=stamps, frame_id=frame_id, scalars=fields)
        return Batch(topic, log, Payloads.from_rows(rows))
    if msgtype not in ts.fielddefs:
        raise BagError(f"{topic}: unknown message type {msgtype!r}")
    defs = fields_of(ts, msgtype)
    names = {n for n, _, _ in defs}
    for key in fields:
        if key not in names:
            raise BagError(f"{msgtype} has no field {key!r}; fields: {', '.join(sorted(names))}")
    cls = ts.types[msgtype]
    header_cls, time_cls = ts.types[HEADER], ts.types["builtin_interfaces/msg/Time"]
    columns: dict[str, list[Any]] = {}
    for k, v in fields.items():
        if isinstance(v, str):
            col: list[Any] = [v] * m
        elif isinstance(v, (list, tuple)):
            col = list(v)
        else:
            arr = np.asarray(v)
            col = list(np.broadcast_to(arr, (m,))) if arr.ndim == 0 else list(arr.reshape(-1))
        if len(col) != m:
            raise BagError(f"{topic}: field {k!r} has {len(col)} values for {m} messages")
        columns[k] = col

    def messages() -> Iterator[bytes]:
        template: dict[str, Any] = {}
        example = example_message(ts, msgtype, 0, frame_id, "")
        for name, _, _ in defs:
            template[name] = getattr(example, name)
        for i in range(m):
            kwargs = dict(template)
            sec, nsec = divmod(int(stamps[i]), 1_000_000_000)
            if "header" in kwargs:
                kwargs["header"] = header_cls(stamp=time_cls(sec=sec, nanosec=nsec), frame_id=frame_id)
            for k, col in columns.items():
                v = col[i]
                kwargs[k] = v.item() if isinstance(v, np.generic) else v
            yield bytes(ts.serialize_cdr(cls(**kwargs), msgtype))

    try:
        payloads = Payloads.from_bytes(list(messages()))
    except (TypeError, ValueError, OverflowError) as err:
        message = f"{topic}: cannot serialise {msgtype}: {err}"
        raise BagError(message) from err
    return Batch(topic, log, payloads)
