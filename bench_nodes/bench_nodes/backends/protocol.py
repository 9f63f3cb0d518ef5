"""The acquisition backend protocol of daq_node, for the simulated rig and NI-DAQmx alike.

daq_node is one node with one job: acquire the bench's synchronised samples, make sure they
are on ``/rig/daq/samples``, watch their health and keep each run's record. Where they come
from is a backend, chosen at bring-up by the node's ``backend`` parameter, never by a branch in
the node:

- :class:`bench_nodes.backends.sim_rig.SimRigBackend` (this stage): reads the simulated rig's
  samples. The simulated rig stands in for the bench *and* the cDAQ's hardware-timed stream, so
  it publishes ``/rig/daq/samples`` itself (the closed loop is then rig -> circuit model -> rig,
  two DDS hops as on the lab bench, where it is cDAQ -> circuit model -> cDAQ AO; a third hop
  through this node would cost ~0.1 ms of loop latency and ~0.2 ms of CPU per sample on the
  2-core bench PC). The backend says so with ``publishes = False``: the node then acquires the
  samples (health, run record) without publishing them a second time.
- :class:`bench_nodes.backends.nidaqmx_backend.NidaqmxBackend` (``nidaqmx``): an NI cDAQ-9188,
  hardware-timed AI, AO on the AI start trigger (docs/ROS.md, "NI-DAQmx without the driver"); ``publishes =
  True``. Its producer thread queues the blocks; the node takes them on its executor with
  ``pump`` (:class:`PumpedBackend`), so ``on_block`` and the publisher run on one thread.

The lifecycle maps onto the protocol: ``configure`` -> :meth:`open` then :meth:`configure`,
``activate`` -> :meth:`start`, ``deactivate`` -> :meth:`stop`, ``cleanup`` -> :meth:`close`.

Outputs (AO) are a separate protocol, :class:`OutputBackend`, because they are a property of the
hardware, not of every acquisition: on the lab bench the actuator controller's external
command and the motor drive's current command are NI 9263 channels the DAQ writes; in
simulation the rig *is* the actuator controller and the drive, and takes those commands off
``/rig/actuator/command`` and ``/rig/circuit/state`` itself (passing them through the DAQ node
would add a DDS hop to the closed loop for nothing). A hardware backend implements both
protocols (:class:`DaqBackend`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Protocol, runtime_checkable

from fosusp_core.contract import DAQ_STATUS_TOPIC

if TYPE_CHECKING:
    import numpy as np
    from fosusp_core.drive_limit import CurrentLimit, LimitState
    from fosusp_core.load_watch import BenchLoadLimit
    from numpy.typing import NDArray

__all__ = [
    "DAQ_STATUS_TOPIC",
    "CHANNELS",
    "PORT_CHANNELS",
    "DaqConfig",
    "SampleBlock",
    "OutputSample",
    "AcquisitionBackend",
    "OutputBackend",
    "DaqBackend",
    "PumpedBackend",
    "DescribedBackend",
    "LoadLimitedBackend",
    "DriveLimitedBackend",
    "BackendError",
]

"""daq_node's acquisition state (RigStatus: ARMED while acquiring, IDLE, FAULT with the reason).

The actuator's interlock: it accepts no run unless the DAQ says ARMED here (TRANSIENT_LOCAL, so
a late joiner sees the current state)."""

CHANNELS = ("body_acc", "working_space", "relative_velocity", "tyre_load", "actuator_disp")
"""Acquired channels in DaqSamples order: [m/s^2], [m], [m/s], [N], [m]."""

PORT_CHANNELS = ("port_voltage", "port_current")
"""Optional extra channels: the motor's terminal voltage [V] and current [A] (the network port).

A backend acquires them when its bench file has those inputs; a :class:`SampleBlock` then
carries them in ``data`` beside :data:`CHANNELS`."""


class BackendError(RuntimeError):
    """The device cannot do what was asked (not found, bad configuration, overrun)."""


@dataclass(frozen=True)
class DaqConfig:
    """What an acquisition is configured with.

    Parameters
    ----------
    rate_hz : float
        Sample rate [Hz] (the bench rate).
    channels : tuple of str
        Channels to acquire, a subset of :data:`CHANNELS` in that order.
    device : mapping
        Backend-specific settings from the node's parameters (for NI-DAQmx: chassis, physical
        channels, scales and calibration; for the simulated rig: the signal topic).
    """

    rate_hz: float
    channels: tuple[str, ...] = CHANNELS
    device: Mapping[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, eq=False)
class SampleBlock:
    """``N >= 1`` consecutive synchronised samples, one array of length ``N`` per channel.

    Attributes
    ----------
    seq : int
        Sequence number of the first sample: from 0 at each run's start when the backend
        ``numbers_per_run``, else from 0 at the acquisition's start (see
        :class:`AcquisitionBackend`).
    stamp_ns : int
        Acquisition time of the first sample [ns, wall clock].
    sample_period : float
        Time between samples [s].
    data : mapping of str to ndarray
        Channel name (:data:`CHANNELS`, and :data:`PORT_CHANNELS` when the bench has them) ->
        samples in SI units.
    """

    seq: int
    stamp_ns: int
    sample_period: float
    data: Mapping[str, NDArray[np.float64]]

    def __len__(self) -> int:
        return int(next(iter(self.data.values())).size) if self.data else 0


@dataclass(frozen=True)
class OutputSample:
    """One analogue output update: actuator displacement command [m] and drive current [A]."""

    seq: int
    displacement: float
    current: float


@runtime_checkable
class AcquisitionBackend(Protocol):
    """Acquires sample blocks. All methods may raise :class:`BackendError`.

    Attributes
    ----------
    name : str
        The backend's name (the node's ``backend`` parameter value).
    publishes : bool
        True if daq_node must publish the blocks on ``/rig/daq/samples``; False if the device's
        samples are already there (the simulated rig), so the node only acquires them.
    numbers_per_run : bool
        True if the samples are numbered from 0 at each run's start (the simulated rig makes
        samples only in a run); False if they are numbered on from the acquisition's start,
        across runs (a hardware-timed acquisition, which samples between runs too).
    """

    name: str
    publishes: bool
    numbers_per_run: bool

    def open(self) -> None:
        """Find and reserve the device."""

    def configure(self, config: DaqConfig) -> None:
        """Set up channels, rate and scales; nothing is acquired yet."""

    def start(self, on_block: Callable[[SampleBlock], None]) -> None:
        """Start acquiring: every block is handed to ``on_block`` as soon as it is complete.

        ``on_block`` may be called from the node's executor (simulation) or from the driver's
        own thread (NI-DAQmx every-N-samples event); it must only convert and publish.
        """

    def read_block(self, timeout: float) -> SampleBlock | None:
        """Poll for the next block instead of a callback; ``None`` after ``timeout`` [s]."""

    def stop(self) -> None:
        """Stop acquiring (the device stays configured)."""

    def close(self) -> None:
        """Release the device."""


@runtime_checkable
class OutputBackend(Protocol):
    """Writes analogue outputs (hardware only, see the module notes)."""

    name: str

    def open(self) -> None: ...

    def configure(self, config: DaqConfig) -> None: ...

    def start(self, on_block: Callable[[SampleBlock], None]) -> None: ...

    def write(self, sample: OutputSample) -> None:
        """Put one output sample on the AO channels (regeneration off: every sample once)."""

    def stop(self) -> None: ...

    def close(self) -> None: ...


class DaqBackend(AcquisitionBackend, OutputBackend, Protocol):
    """A device that both acquires and outputs on one clock (the NI cDAQ)."""


@runtime_checkable
class PumpedBackend(Protocol):
    """An acquisition that queues its blocks for the node's executor (a driver thread fills the queue).

    daq_node polls :meth:`pump` on a timer while active (the EventsExecutor has no guard
    conditions to be woken by). A backend without ``pump`` hands its blocks over itself.
    """

    def pump(self, max_blocks: int | None = None) -> int:
        """Hand the queued blocks to ``on_block``; raises the error that ended the acquisition."""
        ...

    def stats(self) -> Mapping[str, int | float | str]:
        """Counters for /diagnostics (blocks, dropped blocks, AO samples, ...)."""
        ...


@runtime_checkable
class DescribedBackend(Protocol):
    """A device that describes its acquisition for the run record (the cDAQ: coupling, delays, clocks)."""

    def run_info(self) -> Mapping[str, Any]:
        """JSON-ready facts about the acquisition that a run's record must keep."""
        ...


@runtime_checkable
class LoadLimitedBackend(Protocol):
    """A bench whose file sets a load limit (the cDAQ's ``limits.load``): daq_node watches its tyre load.

    The simulated rig watches its own load (its ``load_limit``), so its backend has none.
    """

    @property
    def load_limit(self) -> BenchLoadLimit | None:
        """The bench's load limit and its load channel, once configured; None: the bench file sets none."""
        ...


@runtime_checkable
class DriveLimitedBackend(Protocol):
    """An output that commands the motor drive's current within a limit (the cDAQ's ``outputs.current``).

    Its clamps are counted from the start of the output on (:mod:`fosusp_core.drive_limit`);
    daq_node takes a run's share (:func:`fosusp_core.drive_limit.limit_since`) for its summary.
    """

    def drive_limit(self) -> tuple[CurrentLimit, LimitState] | None:
        """The current limit and its state since the output started; None: no current output running."""
        ...
