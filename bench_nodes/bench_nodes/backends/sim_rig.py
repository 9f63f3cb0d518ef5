"""The simulated acquisition: reads the samples of sim_rig_node.

In simulation the rig publishes what its sensors read, sample by sample, on
``/rig/daq/samples``, standing in for the cDAQ's hardware-timed stream (see
:mod:`bench_nodes.backends.protocol` for why it is not relayed). This backend subscribes to them
on the DAQ node and hands each message on as a :class:`SampleBlock`, exactly as the NI-DAQmx
backend will hand on what the cDAQ acquired. Nothing is computed here.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from typing import TYPE_CHECKING

import numpy as np
from fosusp_core.contract import SAMPLES_TOPIC
from fosusp_interfaces.msg import DaqSamples

from bench_nodes.backends.protocol import CHANNELS, BackendError, DaqConfig, SampleBlock
from bench_nodes.polled import PolledSubscription
from bench_nodes.qos import SENSOR

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["SimRigBackend", "SAMPLES_TOPIC", "block_from_msg", "msg_from_block"]


def block_from_msg(msg: DaqSamples) -> SampleBlock:
    """A DaqSamples message as a :class:`SampleBlock` (arrays copied out of the message)."""
    data = {ch: np.asarray(getattr(msg, ch), dtype=float) for ch in CHANNELS}
    stamp = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
    return SampleBlock(int(msg.seq), stamp, float(msg.sample_period), data)


def msg_from_block(block: SampleBlock, frame_id: str = "rig") -> DaqSamples:
    """A :class:`SampleBlock` as a DaqSamples message."""
    msg = DaqSamples()
    msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(block.stamp_ns, 1_000_000_000)
    msg.header.frame_id = frame_id
    msg.seq = block.seq
    msg.sample_period = block.sample_period
    for ch in CHANNELS:
        setattr(msg, ch, block.data[ch].tolist())
    return msg


class SimRigBackend:
    """Acquisition from the simulated rig (see the module notes).

    The samples wait in a :class:`~bench_nodes.polled.PolledSubscription` (no executor wakes on
    them) and daq_node takes them on its ``poll_period`` timer through :meth:`pump`, as it takes
    the cDAQ driver's queued blocks: the DAQ is off the closed loop and must not compete with it
    for the CPU at every sample.

    Parameters
    ----------
    node : Node
        The DAQ node; the subscription's helper node shares its context.
    """

    name = "sim"
    publishes = False  # the rig's samples are on /rig/daq/samples already
    numbers_per_run = True  # the rig numbers its samples from 0 in each run

    def __init__(self, node: Node) -> None:
        self._node = node
        self._sub: PolledSubscription[DaqSamples] | None = None
        self._config: DaqConfig | None = None
        self._on_block: Callable[[SampleBlock], None] | None = None
        self._blocks = 0

    def open(self) -> None:
        self._blocks = 0

    def configure(self, config: DaqConfig) -> None:
        unknown = [c for c in config.channels if c not in CHANNELS]
        if unknown:
            raise BackendError(f"the simulated rig has no channel {unknown[0]!r}; it has {', '.join(CHANNELS)}")
        self._config = config

    def start(self, on_block: Callable[[SampleBlock], None]) -> None:
        """Start reading the rig's samples.

        The reader is made here (at the DAQ node's activation, after every node has configured)
        so that the circuit model's reader is matched first: the rig's writer serves its readers
        in the order they matched, and the loop's reader goes first.
        """
        if self._config is None:
            raise BackendError("start before configure")
        if self._sub is None:
            topic = str(self._config.device.get("topic", SAMPLES_TOPIC))
            self._sub = PolledSubscription(self._node, DaqSamples, topic, SENSOR)
        self._on_block = on_block

    def pump(self, max_blocks: int | None = None) -> int:
        """Hand every sample message queued since the last pump to ``on_block``, oldest first."""
        if self._sub is None or self._on_block is None:
            return 0
        msgs = self._sub.take(max_blocks)
        for msg in msgs:
            self._on_block(block_from_msg(msg))
        self._blocks += len(msgs)
        return len(msgs)

    def stats(self) -> Mapping[str, int | float | str]:
        return {"blocks": self._blocks}

    def read_block(self, timeout: float) -> SampleBlock | None:
        """The oldest sample message not yet taken, polling for up to ``timeout`` [s]."""
        deadline = time.monotonic() + timeout
        while self._sub is not None:
            got = self._sub.take(1)
            if got:
                self._blocks += 1
                return block_from_msg(got[0])
            if time.monotonic() >= deadline:
                break
            time.sleep(0.001)
        return None

    def stop(self) -> None:
        self._on_block = None
        if self._sub is not None:
            self._sub.destroy()
            self._sub = None

    def close(self) -> None:
        self.stop()
        self._config = None
