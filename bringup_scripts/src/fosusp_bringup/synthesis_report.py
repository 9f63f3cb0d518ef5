"""Reports of ``fosusp synthesize`` and ``fosusp approximate``: ideal FO vs approximated vs built.

A report folder holds Bode plots (PNG, 1e-2..1e2 Hz, as the paper's Figs. 17-19) of each
fractional element and of the whole network (ideal fractional, integer-order approximation,
synthesised passive network and, with a series, the network rounded to preferred values), a
``report.md`` with every table, and ``results.json`` with the same numbers (keys carry units).

For a fractional network the suspension-level effect is computed on the paper's quarter car
(Table 1, :func:`fosusp_core.quarter_car.fo_isd`) with the network under test in the
mechatronic inerter: RMS of the three indices on an ISO 8608 Class C road at 20 m/s (exact PSD
integration), the LF/HF gain peaks, and the peak-to-peak over the 0.05 m x 0.3 m bump at 10 m/s
(exact response by FFT), for the FO network against each integer-order one, with the error in
percent of the FO value, as the paper's Tables 5-7.

matplotlib is imported inside the plotting functions and draws on the Agg canvas only.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.errors import ParameterError
from fosusp_core.integer_order import ElementRealisation, IntegerOrderNetwork
from fosusp_core.netlist import spice_deck
from fosusp_core.networks import Network, admittance_at, element_unit, element_value
from fosusp_core.quarter_car import GAIN_UNITS, INDICES, LABELS, UNITS, PeakGains, QuarterCar, fo_isd, peak_gains
from fosusp_core.rounded_networks import WIRING_RESISTANCE, build_notes, round_network, round_to_series
from fosusp_core.simulate import Indices, bump_ptp, rms_exact
from fosusp_core.synthesis import Realisation, Synthesis, band_text

if TYPE_CHECKING:
    from fosusp_core.jiang_smith import JiangSmithQuantities
    from fosusp_core.rounded_networks import RoundedRealisation
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BODE_HZ",
    "SuspensionComparison",
    "compare_suspensions",
    "write_chain_report",
    "write_synthesis_report",
    "write_element_report",
    "percent",
]

BODE_HZ = (1e-2, 1e2)
"""Frequency range [Hz] of the Bode plots."""
_DPI = 110


def percent(value: float, reference: float) -> float:
    """Error of ``value`` in percent of ``reference`` (the paper's Tables 5-7)."""
    return 100.0 * (value - reference) / reference


# ============================================================================ suspension level
@dataclass(frozen=True)
class SuspensionComparison:
    """The indices of the FO suspension and of each integer-order one.

    Attributes
    ----------
    names : tuple of str
        Suspension labels; the first is the fractional reference.
    road_class : str
        ISO 8608 class of the random road.
    speed : float
        Speed of the RMS run [m/s].
    bump : tuple of float
        Height [m], length [m], speed [m/s] of the 1 - cos bump.
    rms : dict of str to Indices
        RMS per suspension [m/s^2, m, N].
    peaks : dict of str to dict of str to PeakGains
        LF/HF gain peaks per suspension and index.
    ptp : dict of str to Indices
        Bump peak-to-peak per suspension [m/s^2, m, N].
    """

    names: tuple[str, ...]
    road_class: str
    speed: float
    bump: tuple[float, float, float]
    rms: dict[str, Indices]
    peaks: dict[str, dict[str, PeakGains]]
    ptp: dict[str, Indices]

    def rows(self) -> list[tuple[str, str, str, list[float]]]:
        """``(quantity, index, unit, [value per suspension])`` for every table row."""
        out: list[tuple[str, str, str, list[float]]] = []
        for i in INDICES:
            out.append(
                (
                    f"RMS, Class {self.road_class} at {self.speed:g} m/s",
                    i,
                    UNITS[i],
                    [self.rms[n][i] for n in self.names],
                )
            )
        for i in INDICES:
            out.append(("LF peak gain (< 4 Hz)", i, GAIN_UNITS[i], [self.peaks[n][i].lf_gain for n in self.names]))
            out.append(("HF peak gain (> 4 Hz)", i, GAIN_UNITS[i], [self.peaks[n][i].hf_gain for n in self.names]))
        h, length, v = self.bump
        for i in INDICES:
            label = f"bump peak-to-peak ({h:g} m x {length:g} m at {v:g} m/s)"
            out.append((label, i, UNITS[i], [self.ptp[n][i] for n in self.names]))
        return out


def compare_suspensions(
    fractional: Network,
    integer_order: Mapping[str, Network],
    *,
    base: QuarterCar | None = None,
    road_class: str = "C",
    speed: float = 20.0,
    bump: tuple[float, float, float] = (0.05, 0.3, 10.0),
) -> SuspensionComparison:
    """Indices of the quarter car with ``fractional`` and with each integer-order network.

    Parameters
    ----------
    fractional : Network
        The FO network (reference).
    integer_order : mapping of str to Network
        Label -> integer-order network.
    base : QuarterCar, optional
        The car whose inerter carries the networks (default the paper's FO-ISD, Table 1).
    road_class, speed : str, float
        Random road and speed [m/s] of the RMS.
    bump : tuple of float
        Height [m], length [m] and speed [m/s].
    """
    car = base if base is not None else fo_isd()
    if car.inerter is None:
        raise ParameterError("base suspension", car.name, "a suspension with a mechatronic inerter")
    cars = {"FO-ISD": car.with_(inerter=replace(car.inerter, network=fractional), approximation=None, name="FO-ISD")}
    for label, net in integer_order.items():
        cars[label] = car.with_(inerter=replace(car.inerter, network=net), approximation=None, name=label)
    h, length, v = bump
    return SuspensionComparison(
        tuple(cars),
        road_class,
        speed,
        bump,
        {n: rms_exact(c, road_class, speed) for n, c in cars.items()},
        {n: peak_gains(c) for n, c in cars.items()},
        {n: bump_ptp(c, height=h, length=length, speed=v, method="fft") for n, c in cars.items()},
    )


# ============================================================================ plots
def _bode_png(
    curves: Sequence[tuple[str, NDArray[np.complex128], str]],
    f_hz: NDArray[np.float64],
    path: Path,
    *,
    title: str,
    unit: str = "S",
) -> Path:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.5, 5.6), layout="constrained")
    FigureCanvasAgg(fig)
    mag_ax, ph_ax = fig.subplots(2, 1, sharex=True)
    for label, h, style in curves:
        mag_ax.semilogx(f_hz, 20 * np.log10(np.abs(h)), style, label=label, linewidth=1.4)
        ph_ax.semilogx(f_hz, np.degrees(np.unwrap(np.angle(h))), style, label=label, linewidth=1.4)
    mag_ax.set_ylabel(f"|Y| [dB re 1 {unit}]")
    ph_ax.set_ylabel("phase [deg]")
    ph_ax.set_xlabel("frequency [Hz]")
    mag_ax.set_title(title, fontsize=10)
    for ax in (mag_ax, ph_ax):
        ax.grid(True, which="both", linewidth=0.4, alpha=0.6)
    mag_ax.legend(fontsize=8)
    fig.savefig(path, dpi=_DPI, format="png", metadata={"Software": None})
    return path


def _gain_png(cars: Mapping[str, QuarterCar], path: Path) -> Path:
    from fosusp_core.quarter_car import frequency_response
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    f = np.linspace(0.1, 15.0, 600)
    fig = Figure(figsize=(7.5, 7.0), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(3, 1, sharex=True)
    styles = ["-", "--", ":", "-."]
    for k, (name, car) in enumerate(cars.items()):
        r = frequency_response(car, f)
        for ax, index in zip(axes, INDICES):
            ax.plot(f, np.abs(r[index]), styles[k % len(styles)], label=name, linewidth=1.3)
    for ax, index in zip(axes, INDICES):
        ax.set_ylabel(f"{LABELS[index]}\n[{GAIN_UNITS[index]}]", fontsize=8)
        ax.grid(True, linewidth=0.4, alpha=0.6)
    axes[0].legend(fontsize=8)
    axes[-1].set_xlabel("frequency [Hz]")
    fig.savefig(path, dpi=_DPI, format="png", metadata={"Software": None})
    return path


# ============================================================================ tables
def _g(x: float) -> str:
    return f"{x:.6g}"


def _md_table(head: Sequence[str], rows: Sequence[Sequence[str]]) -> list[str]:
    lines = ["| " + " | ".join(head) + " |", "|" + "|".join("---" for _ in head) + "|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return lines


def _poly(c: NDArray[np.float64]) -> str:
    n = c.size - 1
    parts = []
    for i, v in enumerate(c):
        p = n - i
        parts.append(f"{v:.6g}" + ("" if p == 0 else (" s" if p == 1 else f" s^{p}")))
    return " + ".join(parts).replace("+ -", "- ")


def _realisation_json(r: Realisation) -> dict[str, Any]:
    return {
        "name": r.name,
        "family": r.family,
        "condition": r.condition,
        "topology": r.topology,
        "resistors": r.resistors,
        "reactive": r.reactive,
        "values_SI": r.values(),
        "max_rel_error": r.max_rel_error,
        "verify_band_rad_s": list(r.verify_band),
    }


def _realisation_rows(rs: Sequence[Realisation], chosen: Realisation | None) -> list[list[str]]:
    rows = []
    for r in rs:
        mark = " (chosen)" if chosen is not None and r is chosen else ""
        values = ", ".join(e.value_str() for e in r.network.elements())
        rows.append(
            [
                r.name + mark,
                r.topology,
                f"{r.resistors} R + {r.reactive}",
                r.condition,
                values,
                f"{r.max_rel_error:.1e}",
            ]
        )
    return rows


_REAL_HEAD = ["realisation", "topology", "elements", "condition", "values", "max rel. error"]


def _element_section(er: ElementRealisation, series: str | None) -> tuple[list[str], dict[str, Any]]:
    ap = er.approximation
    band_err = ap.error_report()
    hz_err = ap.error_report((2 * math.pi * BODE_HZ[0], 2 * math.pi * BODE_HZ[1]))
    q = er.realisations.quantities
    lines = [
        f"### {er.element.name}: {er.element.value_str()}",
        "",
        f"- approximation: {ap.describe()}",
        f"- admittance Y(s) = ({_poly(er.num)}) / ({_poly(er.den)}) [S]",
        f"- zeros [rad/s]: {', '.join(_g(z) for z in ap.zpk()[0])}",
        f"- poles [rad/s]: {', '.join(_g(p) for p in ap.zpk()[1])}",
        f"- error vs the exact element over the band: {band_err}",
        f"- error over {BODE_HZ[0]:g}..{BODE_HZ[1]:g} Hz: {hz_err}",
    ]
    if q is not None:
        lines.append(f"- Jiang & Smith quantities of the impedance 1/Y: {q}")
    lines += ["", *_md_table(_REAL_HEAD, _realisation_rows(er.realisations.realisations, er.chosen)), ""]
    data: dict[str, Any] = {
        "element": er.element.name,
        "description": er.element.value_str(),
        "value": element_value(er.element),
        "unit": element_unit(er.element),
        "order": float(getattr(er.element, "order", 1.0)),
        "approximation": {
            "method": ap.method,
            "mu": ap.mu,
            "band_rad_s": list(ap.band),
            "cells": ap.cells,
            "order": ap.order,
            "parameters": dict(ap.parameters),
            "zeros_rad_s": ap.zpk()[0].tolist(),
            "poles_rad_s": ap.zpk()[1].tolist(),
        },
        "admittance_num_S": er.num.tolist(),
        "admittance_den": er.den.tolist(),
        "error_band": _err_json(band_err),
        "error_bode_band": _err_json(hz_err),
        "realisations": [_realisation_json(r) for r in er.realisations],
        "chosen": er.chosen.name,
    }
    if series is not None:
        rr = round_to_series(er.chosen, series)
        lines += [f"- {rr.describe()}", ""]
        data["rounded"] = _rounded_json(rr, series)
    return lines, data


def _err_json(e: Any) -> dict[str, float]:
    return {"max_db": e.max_db, "rms_db": e.rms_db, "max_deg": e.max_deg, "rms_deg": e.rms_deg}


def _notes(built: Network) -> tuple[list[str], list[dict[str, Any]]]:
    """The notes on the network the netlist holds: Markdown lines and their JSON."""
    notes = build_notes(built)
    if not notes:
        return [], []
    lines = ["## Notes on building it", "", *[f"- {n.text}" for n in notes], ""]
    data = [{"element": n.element, "value_ohm": n.value, "below_ohm": WIRING_RESISTANCE, "note": n.text} for n in notes]
    return lines, data


def _write(out: Path, lines: Sequence[str], data: Mapping[str, Any]) -> None:
    (out / "report.md").write_text("\n".join(lines) + "\n", encoding="utf-8")
    (out / "results.json").write_text(json.dumps(data, indent=2, sort_keys=False) + "\n", encoding="utf-8")


def _element_plot(er: ElementRealisation, series: str | None, out: Path) -> Path:
    f = np.logspace(math.log10(BODE_HZ[0]), math.log10(BODE_HZ[1]), 400)
    s = 2j * math.pi * f
    curves = [
        ("ideal fractional", admittance_at(er.element, s), "k-"),
        (f"approximated ({er.approximation.method}, order {er.approximation.order})", _ratio(er.num, er.den, s), "C0-"),
        (f"synthesised: {er.chosen.name}", admittance_at(er.chosen.network, s), "C1--"),
    ]
    if series is not None:
        curves.append((f"rounded to {series}", admittance_at(round_network(er.chosen.network, series), s), "C2:"))
    return _bode_png(
        curves, f, out / f"bode_{_safe(er.element.name)}.png", title=f"{er.element.value_str()}: admittance"
    )


def _ratio(num: NDArray[np.float64], den: NDArray[np.float64], s: ArrayLike) -> NDArray[np.complex128]:
    s_arr = np.asarray(s, dtype=complex)
    out: NDArray[np.complex128] = np.asarray(np.polyval(num, s_arr) / np.polyval(den, s_arr), dtype=complex)
    return out


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "_-" else "_" for ch in name)


# ============================================================================ reports
def write_element_report(er: ElementRealisation, out: Path, *, series: str | None = None) -> dict[str, Any]:
    """Report of one approximated element (``fosusp approximate``) into the folder ``out``."""
    lines, data = _element_section(er, series)
    png = _element_plot(er, series, out)
    (out / "netlist.cir").write_text(spice_deck(er.chosen.network, output="netlist_ac.txt"), encoding="utf-8")
    note_lines, notes = _notes(er.chosen.network)
    lines = ["# Integer-order realisation of one fractional element", "", f"![Bode]({png.name})", "", *lines]
    _write(
        out, [*lines, *note_lines], {"element": data, "notes": notes, "figures": [png.name], "netlist": "netlist.cir"}
    )
    return data


def write_synthesis_report(
    result: Synthesis, out: Path, *, chosen: Realisation, series: str | None = None
) -> dict[str, Any]:
    """Report of the synthesis of a rational immittance (``fosusp synthesize --num/--den``)."""
    f = np.logspace(math.log10(BODE_HZ[0]), math.log10(BODE_HZ[1]), 400)
    s = 2j * math.pi * f
    target = _ratio(result.num, result.den, s)
    kind = result.kind

    def response(net: Network) -> NDArray[np.complex128]:
        y = admittance_at(net, s)
        inv: NDArray[np.complex128] = 1.0 / y
        return y if kind == "admittance" else inv

    curves = [("target", target, "k-"), (f"synthesised: {chosen.name}", response(chosen.network), "C1--")]
    data: dict[str, Any] = {
        "kind": kind,
        "num": result.num.tolist(),
        "den": result.den.tolist(),
        "realisations": [_realisation_json(r) for r in result],
        "refused": [{"name": n, "reason": why} for n, why in result.rejected],
        "chosen": chosen.name,
        "verify_band_rad_s": list(result.verify_band),
    }
    symbol = "Y" if kind == "admittance" else "Z"
    lines = [
        f"# Passive synthesis of {kind} {symbol}(s) = ({_poly(result.num)}) / ({_poly(result.den)})",
        "",
    ]
    if result.quantities is not None:
        q = result.quantities
        lines += [f"Jiang & Smith quantities of the impedance: {q}", ""]
        data["jiang_smith"] = _jiang_smith_json(q)
    lines += _md_table(_REAL_HEAD, _realisation_rows(result.realisations, chosen))
    if series is not None:
        rr = round_to_series(chosen, series)
        curves.append((f"rounded to {series}", response(rr.network), "C2:"))
        lines += ["", f"- {rr.describe()}"]
        data["rounded"] = _rounded_json(rr, series)
    unit = "S" if kind == "admittance" else "ohm"
    png = _bode_png(curves, f, out / "bode.png", title=f"{kind}: target and realisation", unit=unit)
    (out / "netlist.cir").write_text(spice_deck(chosen.network, output="netlist_ac.txt"), encoding="utf-8")
    note_lines, data["notes"] = _notes(chosen.network)
    lines = [*lines[:2], f"![Bode]({png.name})", "", *lines[2:], "", *note_lines]
    data["figures"] = [png.name]
    data["netlist"] = "netlist.cir"
    _write(out, lines, data)
    return data


def _jiang_smith_json(q: JiangSmithQuantities) -> dict[str, Any]:
    """The Jiang & Smith quantities of the impedance, as ``synthesis.json`` holds them."""
    return {
        "U": q.U,
        "V": q.V,
        "W": q.W,
        "Kc": q.Kc,
        "lambda_Z": q.lambda_z,
        "lambda_Y": q.lambda_y,
        "lambda_c": q.lambda_c,
        "table2_row": q.table2_row,
    }


def _rounded_json(rr: RoundedRealisation, series: str) -> dict[str, Any]:
    """A realisation rounded to a preferred-value series and its worst errors, for ``synthesis.json``."""
    return {
        "series": series,
        "values_SI": {e.name: element_value(e) for e in rr.network.elements()},
        "max_rel_error": rr.max_rel_error,
        "max_db": rr.max_db,
        "max_deg": rr.max_deg,
        "band_rad_s": list(rr.band),
    }


def _chain_curves(
    io: IntegerOrderNetwork, rounded: Network | None, series: str | None, f: NDArray[np.float64]
) -> list[tuple[str, NDArray[np.complex128], str]]:
    """The network admittance curves of the Bode plot: fractional, approximated, built, rounded."""
    s = 2j * math.pi * f
    curves = [
        ("ideal fractional", admittance_at(io.fractional, s), "k-"),
        ("approximated", io.approximated_admittance(2 * math.pi * f), "C0-"),
        ("synthesised integer-order", admittance_at(io.network, s), "C1--"),
    ]
    if rounded is not None:
        curves.append((f"rounded to {series}", admittance_at(rounded, s), "C2:"))
    return curves


def _integer_order_nets(io: IntegerOrderNetwork, rounded: Network | None, series: str | None) -> dict[str, Network]:
    """The integer-order networks compared with the fractional one, by suspension label."""
    io_nets: dict[str, Network] = {"IO-ISD": io.network}
    if rounded is not None:
        io_nets[f"IO-ISD {series}"] = rounded
    return io_nets


def _quarter_cars(fractional: Network, io_nets: Mapping[str, Network]) -> dict[str, QuarterCar]:
    """The paper's FO-ISD quarter car with each network in its mechatronic inerter."""
    car = fo_isd()
    assert car.inerter is not None
    return {
        n: car.with_(inerter=replace(car.inerter, network=net), name=n)
        for n, net in {"FO-ISD": fractional, **io_nets}.items()
    }


def _chain_head(io: IntegerOrderNetwork, figures: Sequence[str]) -> list[str]:
    """The report's title, the two networks, their agreement and the figures."""
    return [
        "# Integer-order realisation of a fractional network",
        "",
        f"Fractional network: `{io.fractional.describe()}`",
        "",
        f"Integer-order network ({sum(1 for _ in io.network.elements())} elements): `{io.network}`",
        "",
        f"It matches the approximated network within {io.max_rel_error:.2e} (relative admittance) over "
        f"{band_text(io.verify_band)}.",
        "",
        *[f"![{name}]({name})" for name in figures],
        "",
        "## Elements",
        "",
    ]


def _rounded_section(
    io: IntegerOrderNetwork, rounded: Network, series: str | None, f: NDArray[np.float64]
) -> tuple[list[str], dict[str, Any]]:
    """What rounding to ``series`` changes against the approximated network: Markdown lines and JSON."""
    w = 2 * math.pi * f
    ref = io.approximated_admittance(w)
    got = admittance_at(rounded, 1j * w)
    ratio = got / ref
    data_round: dict[str, Any] = {
        "series": series,
        "values_SI": {e.name: element_value(e) for e in rounded.elements()},
        "max_rel_error_vs_approximated": float(np.max(np.abs(got - ref) / np.abs(ref))),
        "max_db": float(np.max(np.abs(20 * np.log10(np.abs(ratio))))),
        "max_deg": float(np.max(np.abs(np.degrees(np.angle(ratio))))),
    }
    lines = [
        "",
        f"Rounded to {series}: admittance error against the approximated network over "
        f"{BODE_HZ[0]:g}..{BODE_HZ[1]:g} Hz: max {100 * data_round['max_rel_error_vs_approximated']:.3g} % "
        f"({data_round['max_db']:.3g} dB, {data_round['max_deg']:.3g} deg).",
    ]
    return lines, data_round


def _suspension_section(cmp: SuspensionComparison) -> tuple[list[str], list[dict[str, Any]]]:
    """The suspension-level table (values and errors against the FO one): Markdown lines and JSON."""
    head = ["quantity", "index", "unit", *cmp.names, *(f"{n} error %" for n in cmp.names[1:])]
    rows = []
    table = []
    for quantity, index, unit, values in cmp.rows():
        errs = [percent(v, values[0]) for v in values[1:]]
        rows.append([quantity, LABELS[index], unit, *(_g(v) for v in values), *(f"{e:+.3f}" for e in errs)])
        table.append(
            {
                "quantity": quantity,
                "index": index,
                "unit": unit,
                "values": dict(zip(cmp.names, values)),
                "error_percent": dict(zip(cmp.names[1:], errs)),
            }
        )
    lines = ["", "## Suspension-level effect (paper Table 1 quarter car)", "", *_md_table(head, rows), ""]
    return lines, table


def write_chain_report(
    io: IntegerOrderNetwork,
    out: Path,
    *,
    series: str | None = None,
    comparison: SuspensionComparison | None = None,
) -> dict[str, Any]:
    """Report of a fractional network turned integer-order (``fosusp synthesize NETWORK``).

    Parameters
    ----------
    io : IntegerOrderNetwork
        From :func:`fosusp_core.integer_order.integer_order_network`.
    out : Path
        Existing, empty folder.
    series : str, optional
        Also round the network to this E series and report what that changes.
    comparison : SuspensionComparison, optional
        Precomputed suspension-level comparison (default: computed here).

    Returns
    -------
    dict
        What ``results.json`` holds.
    """
    f = np.logspace(math.log10(BODE_HZ[0]), math.log10(BODE_HZ[1]), 400)
    rounded = round_network(io.network, series) if series is not None else None
    figures = [_element_plot(er, series, out).name for er in io.elements]
    curves = _chain_curves(io, rounded, series, f)
    figures.append(_bode_png(curves, f, out / "bode_network.png", title="network admittance").name)
    io_nets = _integer_order_nets(io, rounded, series)
    cmp = comparison if comparison is not None else compare_suspensions(io.fractional, io_nets)
    figures.append(_gain_png(_quarter_cars(io.fractional, io_nets), out / "suspension_gains.png").name)
    (out / "netlist.cir").write_text(
        spice_deck(rounded if rounded is not None else io.network, output="netlist_ac.txt"), encoding="utf-8"
    )

    lines = _chain_head(io, figures)
    elements = []
    for er in io.elements:
        sec, element = _element_section(er, series)
        lines += sec
        elements.append(element)
    lines += ["## Integer-order network values", ""]
    lines += _md_table(
        ["element", "value"], [[e.name, f"{element_value(e):.6g} {element_unit(e)}"] for e in io.network.elements()]
    )
    data_round: dict[str, Any] | None = None
    if rounded is not None:
        round_lines, data_round = _rounded_section(io, rounded, series, f)
        lines += round_lines
    suspension_lines, table = _suspension_section(cmp)
    note_lines, notes = _notes(rounded if rounded is not None else io.network)
    lines += [*suspension_lines, *note_lines]
    data = {
        "fractional_network": io.fractional.describe(),
        "integer_order_network": io.network.describe(),
        "max_rel_error_vs_approximated": io.max_rel_error,
        "verify_band_rad_s": list(io.verify_band),
        "elements": elements,
        "rounded": data_round,
        "suspension": table,
        "notes": notes,
        "figures": figures,
        "netlist": "netlist.cir",
    }
    _write(out, lines, data)
    return data
