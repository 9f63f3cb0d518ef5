"""NI-DAQmx failures as one-line backend errors, each with a stable ``kind`` the node can act on.

:func:`translate_error` turns an exception raised by nidaqmx into the :class:`NidaqmxError`
subclass its NI-DAQmx error code stands for, with what was being done and, where there is one,
what to do about it. The codes are NI's (``nidaqmx.error_codes.DAQmxErrors``); they are listed
here as numbers so this module needs no nidaqmx import (the driver may be missing).

- ``driver-missing`` (:class:`DriverMissing`): no NI-DAQmx, or an OS it does not support;
- ``driver-too-old`` (:class:`DriverTooOld`): an NI-DAQmx without a function nidaqmx calls;
- ``buffer-overrun`` (:class:`BufferOverrun`): -200279, -200222, -200613, -200361, -200010, -209829;
- ``intermediate-overrun`` (:class:`IntermediateOverrun`): -200283;
- ``ao-underflow`` (:class:`OutputUnderflow`): -200290, -200621, -200016, -200018;
- ``ao-intermediate-underflow`` (:class:`IntermediateUnderflow`): -200291;
- ``write-timeout`` (:class:`WriteTimeout`): -200292;
- ``read-timeout`` (:class:`ReadTimeout`): -200284, -200474;
- ``device-not-found`` (:class:`DeviceNotFound`): -200220, -200324, -201003, -200170, -201251, -201401;
- ``chassis-not-reserved`` (:class:`ChassisNotReserved`): -201388;
- ``reserved-by-another-host`` (:class:`ReservedByAnotherHost`): -201420;
- ``connection-lost`` (:class:`ConnectionLost`): -201390;
- ``resource-reserved`` (:class:`ResourceReserved`): -50103.

The network and reservation kinds are :class:`HardwareUnavailable` (``fosusp up --hw`` exits 2
on them, like a missing device).
"""

from __future__ import annotations

from typing import ClassVar, NoReturn

from bench_nodes.backends.protocol import BackendError

__all__ = [
    "NidaqmxError",
    "HardwareUnavailable",
    "DriverMissing",
    "DriverTooOld",
    "DeviceNotFound",
    "ChassisNotReserved",
    "ReservedByAnotherHost",
    "ConnectionLost",
    "ResourceReserved",
    "BenchFileError",
    "BufferOverrun",
    "IntermediateOverrun",
    "OutputUnderflow",
    "IntermediateUnderflow",
    "WriteTimeout",
    "ReadTimeout",
    "CommandUnderrun",
    "CommandJump",
    "UnsafeStart",
    "OVERRUN_CODES",
    "UNDERFLOW_CODES",
    "DEVICE_CODES",
    "TIMEOUT_CODES",
    "translate_error",
    "raise_translated",
]


class NidaqmxError(BackendError):
    """An NI-DAQmx failure, as one line; ``kind`` names it for the node, ``daqmx_code`` is NI's code."""

    kind: ClassVar[str] = "daqmx-error"

    def __init__(self, message: str, *, daqmx_code: int | None = None) -> None:
        super().__init__(" ".join(message.split()))
        self.daqmx_code = daqmx_code

    @property
    def reason(self) -> str:
        """The one-line message."""
        return str(self)


class HardwareUnavailable(NidaqmxError):
    """The driver or the hardware the bench file names is not there (``fosusp up --hw`` exits 2)."""

    kind = "hardware-unavailable"


class DriverMissing(HardwareUnavailable):
    """NI-DAQmx (the driver, or the nidaqmx package) is not installed or not supported here."""

    kind = "driver-missing"


class DriverTooOld(HardwareUnavailable):
    """NI-DAQmx is installed but lacks a function nidaqmx calls: a driver older than the package needs."""

    kind = "driver-too-old"


class DeviceNotFound(HardwareUnavailable):
    """The chassis, a module or a channel of the bench file is not present (or is another type)."""

    kind = "device-not-found"


class ChassisNotReserved(HardwareUnavailable):
    """The network chassis is not reserved for this host, so it runs no task (-201388)."""

    kind = "chassis-not-reserved"


class ReservedByAnotherHost(HardwareUnavailable):
    """Another host holds the network chassis' reservation (-201420); it is never overridden here."""

    kind = "reserved-by-another-host"


class ConnectionLost(HardwareUnavailable):
    """The network connection to the chassis was lost (-201390)."""

    kind = "connection-lost"


class ResourceReserved(HardwareUnavailable):
    """A resource of the device is in use by another task or program (-50103)."""

    kind = "resource-reserved"


class BenchFileError(NidaqmxError):
    """The bench file is unreadable or wrong (the message names the key, value and allowed range)."""

    kind = "bench-file"


class BufferOverrun(NidaqmxError):
    """Samples were lost: the input buffer was overwritten before they were read."""

    kind = "buffer-overrun"


class IntermediateOverrun(BufferOverrun):
    """Samples were lost between the chassis and the host buffer (-200283): the link could not keep up."""

    kind = "intermediate-overrun"


class OutputUnderflow(NidaqmxError):
    """The AO ran out of samples (regeneration is off, so it stopped and holds its last value)."""

    kind = "ao-underflow"


class IntermediateUnderflow(OutputUnderflow):
    """The AO ran out of samples between the host buffer and the chassis (-200291)."""

    kind = "ao-intermediate-underflow"


class WriteTimeout(NidaqmxError):
    """The AO buffer had no room for the samples within the timeout (-200292)."""

    kind = "write-timeout"


class ReadTimeout(NidaqmxError):
    """No block arrived within ``read_timeout`` (chassis disconnected, trigger never fired)."""

    kind = "read-timeout"


class CommandUnderrun(NidaqmxError):
    """Commands stopped arriving while the actuator moved; the backend stopped it smoothly."""

    kind = "command-underrun"


class CommandJump(NidaqmxError):
    """A command could not be reached within the limits from the one before; the backend stopped smoothly."""

    kind = "command-jump"


class UnsafeStart(NidaqmxError):
    """The AO cannot start from where the actuator is (beyond the stroke limit): nothing was started."""

    kind = "unsafe-start"


OVERRUN_CODES = frozenset({-200279, -200222, -200613, -200361, -200010, -209829})
"""SAMPLES_NO_LONGER_AVAILABLE, ACQ_STOPPED_TO_PREVENT_INPUT_BUFFER_OVERWRITE(_ONE_DATA_XFER_MECH),
INPUT_FIFO_OVERFLOW(_2, _3)."""
UNDERFLOW_CODES = frozenset({-200290, -200621, -200016, -200018})
"""GEN_STOPPED_TO_PREVENT_REGEN_OF_OLD_SAMPLES, OUTPUT_FIFO_UNDERFLOW_2, OUTPUT_FIFO_UNDERFLOW, DAC_UNDERFLOW."""
DEVICE_CODES = frozenset({-200220, -200324, -201003, -200170, -201251, -201401})
"""INVALID_DEVICE_ID, DEV_ABSENT_OR_UNAVAILABLE, DEV_CANNOT_BE_ACCESSED, PHYSICAL_CHAN_DOES_NOT_EXIST,
NETWORK_TARGET_NOT_FOUND, RETRIEVING_NETWORK_DEVICE_PROPERTIES."""
TIMEOUT_CODES = frozenset({-200284, -200474})
"""SAMPLES_NOT_YET_AVAILABLE (read timeout), OPERATION_TIMED_OUT."""

_INTERMEDIATE_OVERRUN = -200283  # ACQ_STOPPED_TO_PREVENT_INTERMEDIATE_BUFFER_OVERFLOW
_INTERMEDIATE_UNDERFLOW = -200291  # GEN_STOPPED_TO_PREVENT_INTERMEDIATE_BUFFER_REGEN_OF_OLD_SAMPLES
_WRITE_TIMEOUT = -200292  # SAMPLES_CAN_NOT_YET_BE_WRITTEN
_NOT_RESERVED = -201388  # NETWORK_DEVICE_NOT_RESERVED_BY_HOST
_RESERVED_ELSEWHERE = -201420  # NETWORK_DEVICE_RESERVED_BY_ANOTHER_HOST
_CONNECTION_LOST = -201390  # NETWORK_STATUS_CONNECTION_LOST
_RESOURCE_RESERVED = -50103  # PAL_RESOURCE_RESERVED

_LINUX_NOTE = "NI-DAQmx for Linux supports Ubuntu, RHEL and openSUSE; install it on the lab machine or image"


def _package_version() -> str:
    """nidaqmx's version, without importing it (the driver may be missing)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("nidaqmx")
    except PackageNotFoundError:
        return "(not installed)"


def _first_line(text: str) -> str:
    for line in text.splitlines():
        if line.strip():
            return line.strip()
    return text.strip()


def _by_code(code: int, doing: str, text: str) -> NidaqmxError | None:
    """The error of a code with a class of its own, with what to do; None for the others."""
    suffix = f" (NI-DAQmx error {code})"
    if code == _INTERMEDIATE_OVERRUN:
        return IntermediateOverrun(
            f"samples were lost between the chassis and the host while {doing}: {text}{suffix}; the network "
            f"link or the host could not keep up (another load on the link or the CPU, a lower rate)",
            daqmx_code=code,
        )
    if code == _INTERMEDIATE_UNDERFLOW:
        return IntermediateUnderflow(
            f"AO underflow between the host and the chassis while {doing}, the output stopped: {text}{suffix}; "
            f"raise ao_lead_blocks or find what delays the host",
            daqmx_code=code,
        )
    if code == _WRITE_TIMEOUT:
        return WriteTimeout(
            f"the AO buffer had no room within the write timeout while {doing}: {text}{suffix}; the AO is not "
            f"generating (its start trigger never fired?) or more was written than its buffer holds",
            daqmx_code=code,
        )
    if code == _NOT_RESERVED:
        return ChassisNotReserved(
            f"the network chassis is not reserved for this host while {doing}: {text}{suffix}; the preflight "
            f"(fosusp up --hw) reserves it, or reserve it with the NI-DAQmx configuration tools",
            daqmx_code=code,
        )
    if code == _RESERVED_ELSEWHERE:
        return ReservedByAnotherHost(
            f"the network chassis is reserved by another host while {doing}: {text}{suffix}; release it on "
            f"that host (or override the reservation by hand once that host is done): fosusp never overrides it",
            daqmx_code=code,
        )
    if code == _CONNECTION_LOST:
        return ConnectionLost(
            f"the network connection to the chassis was lost while {doing}: {text}{suffix}; check its power, "
            f"Ethernet link and address (ping it), then configure again",
            daqmx_code=code,
        )
    if code == _RESOURCE_RESERVED:
        return ResourceReserved(
            f"a device resource is in use by another task or program while {doing}: {text}{suffix}; close the "
            f"other user (a second fosusp, a test panel, another program), then configure again",
            daqmx_code=code,
        )
    return None


def translate_error(err: BaseException, doing: str) -> NidaqmxError:
    """The :class:`NidaqmxError` subclass for an exception raised by nidaqmx while ``doing`` something.

    A new error keeps ``err`` as its ``__cause__``; a :class:`NidaqmxError` is returned as it is.
    ``nidaqmx.errors.DaqNotFoundError`` (no driver) derives from ``nidaqmx.errors.Error``, not
    ``DaqError``: it is matched by name, so this needs no nidaqmx import.
    """
    if isinstance(err, NidaqmxError):
        return err
    new = _translated(err, doing)
    new.__cause__ = err
    return new


def raise_translated(err: BaseException, doing: str) -> NoReturn:
    """Raise :func:`translate_error` of ``err``: from ``err``, or ``err`` itself, its cause kept.

    For an ``except Exception as err`` block: ``raise translate_error(err, ...) from err`` would
    make an error that is already a :class:`NidaqmxError` its own cause.
    """
    raise translate_error(err, doing)


def _translated(err: BaseException, doing: str) -> NidaqmxError:
    name = type(err).__name__
    text = _first_line(str(err)) or name
    if name in ("DaqNotFoundError", "DaqNotSupportedError"):
        return DriverMissing(f"NI-DAQmx is not available while {doing}: {text} ({_LINUX_NOTE})")
    if name == "DaqFunctionNotSupportedError":
        return DriverTooOld(
            f"the installed NI-DAQmx lacks a function while {doing}: {text} "
            f"(upgrade NI-DAQmx to the version nidaqmx {_package_version()} supports)"
        )
    code = getattr(err, "error_code", None)
    code = int(code) if isinstance(code, int) else None
    if code is not None:
        own = _by_code(code, doing, text)
        if own is not None:
            return own
    suffix = f" (NI-DAQmx error {code})" if code is not None else ""
    if code in OVERRUN_CODES:
        return BufferOverrun(f"input buffer overrun while {doing}, samples were lost: {text}{suffix}", daqmx_code=code)
    if code in UNDERFLOW_CODES:
        return OutputUnderflow(f"AO underflow while {doing}, the output stopped: {text}{suffix}", daqmx_code=code)
    if code in DEVICE_CODES:
        return DeviceNotFound(f"device not found while {doing}: {text}{suffix}", daqmx_code=code)
    if code in TIMEOUT_CODES:
        return ReadTimeout(f"timed out while {doing}: {text}{suffix}", daqmx_code=code)
    return NidaqmxError(f"NI-DAQmx failed while {doing}: {name}: {text}{suffix}", daqmx_code=code)
