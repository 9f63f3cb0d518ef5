"""NI-DAQmx failures as one-line backend errors, each with a stable ``kind`` the node can act on.

:func:`translate_error` turns an exception raised by nidaqmx into the :class:`NidaqmxError`
subclass its NI-DAQmx error code stands for. The codes are NI's
(``nidaqmx.error_codes.DAQmxErrors``), listed here as numbers so this module needs no nidaqmx
import (the driver may be missing).
"""

from __future__ import annotations

from typing import ClassVar

from bench_nodes.backends.protocol import BackendError

__all__ = [
    "NidaqmxError",
    "HardwareUnavailable",
    "DriverMissing",
    "DeviceNotFound",
    "BenchFileError",
    "BufferOverrun",
    "OutputUnderflow",
    "ReadTimeout",
    "CommandUnderrun",
    "OVERRUN_CODES",
    "UNDERFLOW_CODES",
    "DEVICE_CODES",
    "TIMEOUT_CODES",
    "translate_error",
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


class DeviceNotFound(HardwareUnavailable):
    """The chassis, a module or a channel of the bench file is not present (or is another type)."""

    kind = "device-not-found"


class BenchFileError(NidaqmxError):
    """The bench file is unreadable or wrong (the message names the key, value and allowed range)."""

    kind = "bench-file"


class BufferOverrun(NidaqmxError):
    """Samples were lost: the input buffer was overwritten before they were read."""

    kind = "buffer-overrun"


class OutputUnderflow(NidaqmxError):
    """The AO ran out of samples (regeneration is off, so it stopped and holds its last value)."""

    kind = "ao-underflow"


class ReadTimeout(NidaqmxError):
    """No block arrived within ``read_timeout`` (chassis disconnected, trigger never fired)."""

    kind = "read-timeout"


class CommandUnderrun(NidaqmxError):
    """Commands stopped arriving while the actuator moved; the backend stopped it smoothly."""

    kind = "command-underrun"


OVERRUN_CODES = frozenset({-200279, -200222, -200613, -200361, -200010, -209829})
"""SAMPLES_NO_LONGER_AVAILABLE, ACQ_STOPPED_TO_PREVENT_INPUT_BUFFER_OVERWRITE(_ONE_DATA_XFER_MECH),
INPUT_FIFO_OVERFLOW(_2, _3)."""
UNDERFLOW_CODES = frozenset({-200290, -200621, -200016, -200018})
"""GEN_STOPPED_TO_PREVENT_REGEN_OF_OLD_SAMPLES, OUTPUT_FIFO_UNDERFLOW_2, OUTPUT_FIFO_UNDERFLOW, DAC_UNDERFLOW."""
DEVICE_CODES = frozenset({-200220, -200324, -201003, -200170, -201251, -201401, -201388})
"""INVALID_DEVICE_ID, DEV_ABSENT_OR_UNAVAILABLE, DEV_CANNOT_BE_ACCESSED, PHYSICAL_CHAN_DOES_NOT_EXIST,
NETWORK_TARGET_NOT_FOUND, RETRIEVING_NETWORK_DEVICE_PROPERTIES, NETWORK_DEVICE_NOT_RESERVED_BY_HOST."""
TIMEOUT_CODES = frozenset({-200284, -200474})
"""SAMPLES_NOT_YET_AVAILABLE (read timeout), OPERATION_TIMED_OUT."""

_LINUX_NOTE = "NI-DAQmx for Linux supports Ubuntu, RHEL and openSUSE; install it on the lab machine or image"


def _first_line(text: str) -> str:
    for line in text.splitlines():
        if line.strip():
            return line.strip()
    return text.strip()


def translate_error(err: BaseException, doing: str) -> NidaqmxError:
    """The :class:`NidaqmxError` subclass for an exception raised by nidaqmx while ``doing`` something.

    ``nidaqmx.errors.DaqNotFoundError`` (no driver) derives from ``nidaqmx.errors.Error``, not
    ``DaqError``: it is matched by name, so this needs no nidaqmx import.
    """
    if isinstance(err, NidaqmxError):
        return err
    name = type(err).__name__
    text = _first_line(str(err)) or name
    if name in ("DaqNotFoundError", "DaqNotSupportedError", "DaqFunctionNotSupportedError"):
        return DriverMissing(f"NI-DAQmx is not available while {doing}: {text} ({_LINUX_NOTE})")
    code = getattr(err, "error_code", None)
    code = int(code) if isinstance(code, int) else None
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
