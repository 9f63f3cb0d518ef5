"""The nidaqmx classes the NI-DAQmx backend reaches, and nothing else of nidaqmx.

:class:`NidaqmxApi` holds them (tests pass ``unittest.mock.create_autospec`` versions);
:func:`real_api` imports the real ones, or raises
:class:`~bench_nodes.backends.nidaqmx_errors.DriverMissing` without the nidaqmx package.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from bench_nodes.backends.nidaqmx_errors import DriverMissing, raise_translated

__all__ = ["NidaqmxApi", "real_api", "driver_version"]


@dataclass(frozen=True)
class NidaqmxApi:
    """The nidaqmx classes the backend calls (tests pass autospecs of them).

    Attributes
    ----------
    task : callable
        ``nidaqmx.Task``: ``task(new_task_name)``.
    reader : callable
        ``nidaqmx.stream_readers.AnalogMultiChannelReader``: ``reader(task.in_stream)``.
    writer : callable
        ``nidaqmx.stream_writers.AnalogMultiChannelWriter``: ``writer(task.out_stream, auto_start=False)``.
    scale : type
        ``nidaqmx.scale.Scale`` (its ``create_lin_scale``).
    system : type
        ``nidaqmx.system.System`` (its ``local()``).
    constants : module
        ``nidaqmx.constants``.
    """

    task: Callable[..., Any]
    reader: Callable[..., Any]
    writer: Callable[..., Any]
    scale: Any
    system: Any
    constants: Any


def real_api() -> NidaqmxApi:
    """The real nidaqmx classes; :class:`DriverMissing` if the nidaqmx package is not installed."""
    try:
        import nidaqmx  # type: ignore[import-untyped]
        import nidaqmx.constants  # type: ignore[import-untyped]
        import nidaqmx.scale  # type: ignore[import-untyped]
        import nidaqmx.stream_readers  # type: ignore[import-untyped]
        import nidaqmx.stream_writers  # type: ignore[import-untyped]
        import nidaqmx.system  # type: ignore[import-untyped]
    except ImportError as err:
        raise DriverMissing(f"the nidaqmx Python package is not installed ({err}); pip install nidaqmx") from err
    return NidaqmxApi(
        task=nidaqmx.Task,
        reader=nidaqmx.stream_readers.AnalogMultiChannelReader,
        writer=nidaqmx.stream_writers.AnalogMultiChannelWriter,
        scale=nidaqmx.scale.Scale,
        system=nidaqmx.system.System,
        constants=nidaqmx.constants,
    )


def driver_version(system: Any) -> str:
    """The NI-DAQmx driver's version, ``major.minor.update``, from ``nidaqmx.system.System``.

    Raises
    ------
    NidaqmxError
        Its kind (``driver-missing`` where there is no driver), translated from nidaqmx's error.
    """
    try:
        v = system.local().driver_version
    except Exception as err:
        raise_translated(err, "reading the NI-DAQmx driver version")
    return f"{v.major_version}.{v.minor_version}.{v.update_version}"
