"""Hardware preflight for ``fosusp up --hw``: is everything the bench file names really there?

:func:`preflight` reads the bench file, asks NI-DAQmx for its driver version and devices, and
checks the chassis, every module (product type and slot) and every physical channel the bench
file uses. Then it reserves the network chassis for this host (:func:`reserve_chassis`): a
cDAQ-9188 that is not reserved runs no task, so a preflight that only read device properties
would pass on a chassis that cannot run. It returns a :class:`PreflightReport` (what was found,
the reservation, each input's coupling; printable) or raises:

- :class:`~bench_nodes.backends.nidaqmx_errors.DriverMissing` without nidaqmx or the NI-DAQmx
  driver (on a machine without the driver this takes well under a second: ``System.local()``
  raises ``nidaqmx.errors.DaqNotFoundError`` at once);
- :class:`~bench_nodes.backends.nidaqmx_errors.DeviceNotFound` listing everything missing or
  of the wrong type, in one line;
- :class:`~bench_nodes.backends.nidaqmx_errors.ReservedByAnotherHost` when another host holds the
  chassis (it is never overridden), :class:`~bench_nodes.backends.nidaqmx_errors.ConnectionLost`
  when the chassis does not answer, each with what to do;
- :class:`~bench_nodes.backends.nidaqmx_errors.BenchFileError` for a bad bench file
  (:func:`~bench_nodes.backends.bench_file.load_bench`).

All are :class:`~bench_nodes.backends.nidaqmx_errors.NidaqmxError`; ``str()`` is the one
line to print. As a command (exit 0 found, 2 not)::

    python -m bench_nodes.backends.nidaqmx_preflight config/bench_cdaq9188.yaml
"""

from __future__ import annotations

import sys
from collections.abc import Mapping
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from bench_nodes.backends.bench_file import load_bench
from bench_nodes.backends.nidaqmx_api import NidaqmxApi, real_api
from bench_nodes.backends.nidaqmx_errors import DeviceNotFound, NidaqmxError, raise_translated
from fosusp_core import lab_bench as bc

__all__ = ["FoundModule", "PreflightReport", "input_lines", "inventory", "reserve_chassis", "preflight", "main"]

RESERVED = "reserved for this host"
SIMULATED = "simulated chassis, nothing to reserve"


@dataclass(frozen=True)
class FoundModule:
    """A module of the bench file as NI-DAQmx sees it."""

    slot: int
    device: str
    product: str
    serial: str
    simulated: bool
    channels: tuple[str, ...]


@dataclass(frozen=True)
class PreflightReport:
    """What the preflight found: driver, chassis, modules, the channels in use."""

    bench: str
    driver_version: str
    chassis: str
    chassis_product: str
    modules: tuple[FoundModule, ...]
    channels: tuple[str, ...]
    reservation: str = ""
    inputs: tuple[str, ...] = ()

    def lines(self) -> list[str]:
        """The report as printable lines."""
        out = [
            f"bench file: {self.bench}",
            f"NI-DAQmx driver: {self.driver_version}",
            f"chassis: {self.chassis} ({self.chassis_product}): {self.reservation or 'reservation not checked'}",
        ]
        for m in self.modules:
            sim = ", simulated" if m.simulated else ""
            out.append(f"  slot {m.slot}: {m.device} {m.product} (serial {m.serial}{sim}): {', '.join(m.channels)}")
        out.append(f"channels in use: {', '.join(self.channels)}")
        if self.inputs:
            out.append("inputs:")
            out += [f"  {line}" for line in self.inputs]
        return out

    def __str__(self) -> str:
        return "\n".join(self.lines())


def _get(obj: Any, attr: str, default: Any = None) -> Any:
    try:
        return getattr(obj, attr)
    except Exception:  # a property NI-DAQmx cannot read for this device type reads as absent
        return default


def _serial(value: Any) -> str:
    """A device's serial number as NI MAX and the module's label print it: hexadecimal, upper case.

    >>> _serial(0x01ABCDEF), _serial(None)
    ('01ABCDEF', '?')
    """
    return f"{value:08X}" if isinstance(value, int) else "?"


def input_lines(bench: bc.LabBench) -> tuple[str, ...]:
    """Each input as the bench file sets it up: physical channel, module, excitation, coupling."""
    out: list[str] = []
    for name, ch in bench.inputs.items():
        if ch.kind == "derived":
            out.append(f"{name}: derived from {ch.derive_from}")
            continue
        product = bench.module(ch.slot).product
        iepe = f"IEPE {ch.excitation * 1000:g} mA, " if ch.excitation > 0 else ""
        if ch.coupling == "AC":
            coupling = f"AC coupled (high-pass, -3 dB at {ch.highpass_hz:g} Hz)"
        else:
            coupling = "DC coupled"
        out.append(f"{name}: {ch.physical} ({product}), {iepe}{coupling}")
    return tuple(out)


def inventory(bench: bc.LabBench, system: Any, *, driver_version: str = "") -> PreflightReport:
    """Check the devices of ``system`` (an ``nidaqmx.system.System``) against ``bench``.

    Raises
    ------
    DeviceNotFound
        One line listing everything missing or of another type than the bench file says.
    """
    devices: dict[str, Any] = {}
    for dev in system.devices:
        devices[str(dev.name)] = dev
    seen = ", ".join(f"{n} ({_get(d, 'product_type', '?')})" for n, d in devices.items()) or "no devices"
    missing: list[str] = []
    chassis = devices.get(bench.chassis_name)
    if chassis is None:
        missing.append(f"chassis {bench.chassis_name} ({bench.chassis.product}) not found")
    elif str(chassis.product_type) != bench.chassis.product:
        missing.append(f"{bench.chassis_name} is a {chassis.product_type}, the bench file says {bench.chassis.product}")
    in_use = [(c.slot, c.physical) for c in bench.inputs.values() if c.physical]
    in_use += [(c.slot, c.physical) for c in bench.outputs.values()]
    used: dict[int, list[str]] = {}
    for slot_no, phys in in_use:
        used.setdefault(slot_no, []).append(phys)
    found: list[FoundModule] = []
    for m in bench.modules:
        dev = devices.get(m.device)
        if dev is None:
            missing.append(f"slot {m.slot}: module {m.device} ({m.product}) not found")
            continue
        product = str(dev.product_type)
        if product != m.product:
            missing.append(f"slot {m.slot}: {m.device} is a {product}, the bench file says {m.product}")
            continue
        slot = _get(dev, "compact_daq_slot_num")
        if isinstance(slot, int) and slot != m.slot:
            missing.append(f"{m.device} ({m.product}) is in slot {slot}, the bench file says slot {m.slot}")
            continue
        chans = _get(dev.ai_physical_chans if m.type.direction == "ai" else dev.ao_physical_chans, "channel_names", [])
        names = tuple(str(n) for n in chans)
        for phys in used.get(m.slot, []):
            if phys not in names:
                missing.append(f"slot {m.slot}: channel {phys} not found on {m.device} (it has {', '.join(names)})")
        found.append(
            FoundModule(
                m.slot, m.device, product, _serial(_get(dev, "serial_num")), bool(_get(dev, "is_simulated")), names
            )
        )
    if missing:
        raise DeviceNotFound(f"{bench.source or 'bench'}: " + "; ".join(missing) + f" (NI-DAQmx sees: {seen})")
    channels = tuple(phys for _, phys in in_use)
    return PreflightReport(
        bench.source,
        driver_version,
        bench.chassis_name,
        bench.chassis.product,
        tuple(found),
        channels,
        inputs=input_lines(bench),
    )


def reserve_chassis(bench: bc.LabBench, system: Any) -> str:
    """Reserve the bench's network chassis for this host; returns the reservation state, printable.

    Reserving a chassis this host already holds changes nothing; another host's reservation is
    never overridden (that host may be running), so it is an error with what to do. A simulated
    chassis needs no reservation.

    Raises
    ------
    DeviceNotFound
        The chassis is not among ``system.devices``.
    ReservedByAnotherHost, ConnectionLost, NidaqmxError
        What NI-DAQmx said, one line (see :mod:`bench_nodes.backends.nidaqmx_errors`).
    """
    chassis = next((d for d in system.devices if str(d.name) == bench.chassis_name), None)
    if chassis is None:
        raise DeviceNotFound(f"{bench.source or 'bench'}: chassis {bench.chassis_name} not found to reserve")
    if _get(chassis, "is_simulated") is True:
        return SIMULATED
    try:
        chassis.reserve_network_device(override_reservation=False)
    except Exception as err:
        raise_translated(err, f"reserving the chassis {bench.chassis_name} for this host")
    return RESERVED


def preflight(bench: str | Path | Mapping[str, Any] | bc.LabBench, *, api: NidaqmxApi | None = None) -> PreflightReport:
    """Check the bench file and the hardware it names; see the module notes.

    Parameters
    ----------
    bench : path, mapping or LabBench
        The bench file.
    api : NidaqmxApi, optional
        The nidaqmx classes (default: the real ones).

    Raises
    ------
    BenchFileError, DriverMissing, DeviceNotFound, NidaqmxError
        One line each (``str()``); all derive from ``NidaqmxError``.
    """
    config = load_bench(bench)
    api = api if api is not None else real_api()
    try:
        system = api.system.local()
        v = system.driver_version
        version = f"{v.major_version}.{v.minor_version}.{v.update_version}"
    except Exception as err:
        raise_translated(err, "reading the NI-DAQmx driver version")
    try:
        report = inventory(config, system, driver_version=version)
    except NidaqmxError:
        raise
    except Exception as err:
        raise_translated(err, "listing the NI-DAQmx devices")
    return replace(report, reservation=reserve_chassis(config, system))


def main(argv: list[str] | None = None) -> int:
    """``python -m bench_nodes.backends.nidaqmx_preflight BENCH.yaml``: 0 if all found, else 2."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1 or args[0] in ("-h", "--help"):
        print("usage: python -m bench_nodes.backends.nidaqmx_preflight BENCH.yaml", file=sys.stderr)
        return 2
    try:
        report = preflight(args[0])
    except NidaqmxError as err:
        print(f"hardware preflight failed [{err.kind}]: {err}", file=sys.stderr)
        return 2
    print(report)
    return 0


if __name__ == "__main__":
    sys.exit(main())
