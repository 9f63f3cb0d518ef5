"""Dotted parameter names into a suspension: what a study may vary, its unit and value.

Names (:func:`known_parameters`): ``ms``, ``mu``, ``kt``, ``k``, ``c``, ``inerter.b``,
``inerter.Ke``, ``inerter.Rm``, ``network.<element>`` for each element of the network
(``network.R1``, ``network.Ca``, ...), ``network.<element>.order`` for a fractional element,
``network.a`` and ``network.b`` for the orders of the fractional capacitor and inductor (when
the network has one of each), and ``road.speed``. :func:`apply_parameters` sets them on a
validated copy of the suspension.

Examples
--------
>>> from fosusp_core.quarter_car import fo_isd
>>> car = apply_parameters(fo_isd(), {"k": 40000.0, "network.R1": 10.0})
>>> car.k, parameter_value(car, "network.R1"), parameter_unit(car, "network.R1")
(40000.0, 10.0, 'ohm')
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from fosusp_core.errors import UnknownKeyError
from fosusp_core.networks import (
    Capacitor,
    Element,
    FracCapacitor,
    FracInductor,
    Inductor,
    Network,
    Parallel,
    Resistor,
    Series,
)
from fosusp_core.quarter_car import QuarterCar

__all__ = [
    "known_parameters",
    "parameter_unit",
    "parameter_value",
    "apply_parameters",
    "network_parameter_paths",
]

_TOP = ("ms", "mu", "kt", "k", "c")
_TOP_UNITS: Mapping[str, str] = {"ms": "kg", "mu": "kg", "kt": "N/m", "k": "N/m", "c": "N s/m"}
_INERTER_UNITS: Mapping[str, str] = {"b": "kg", "Ke": "N s m^-1 S^-1", "Rm": "ohm"}
_ORDER_ALIASES: Mapping[str, type] = {"a": FracCapacitor, "b": FracInductor}


def _network(car: QuarterCar) -> Network | None:
    if car.inerter is None or not isinstance(car.inerter.network, Network):
        return None
    return car.inerter.network


def _element_fields(e: Element) -> dict[str, tuple[str, str]]:
    """``suffix -> (dataclass field, unit)`` for one element: its value and, if fractional, order."""
    if isinstance(e, Resistor):
        return {"": ("R", "ohm")}
    if isinstance(e, Capacitor):
        return {"": ("C", "F")}
    if isinstance(e, Inductor):
        return {"": ("L", "H")}
    if isinstance(e, FracCapacitor):
        return {"": ("C", "F s^(a-1)"), ".order": ("order", "-")}
    if isinstance(e, FracInductor):
        return {"": ("L", "H s^(b-1)"), ".order": ("order", "-")}
    return {}


def _network_paths(net: Network) -> dict[str, tuple[str, str, str]]:
    """``dotted name -> (element name, field, unit)`` for every settable network value."""
    out: dict[str, tuple[str, str, str]] = {}
    elements = list(net.elements())
    for e in elements:
        for suffix, (fld, unit) in _element_fields(e).items():
            out[f"network.{e.name}{suffix}"] = (e.name, fld, unit)
    for alias, kind in _ORDER_ALIASES.items():
        hits = [e for e in elements if isinstance(e, kind)]
        # The paper writes the orders as a and b; with one element of each kind that is unambiguous.
        if len(hits) == 1 and f"network.{alias}" not in out:
            out[f"network.{alias}"] = (hits[0].name, "order", "-")
    return out


def network_parameter_paths(car: QuarterCar) -> dict[str, tuple[str, str, str]]:
    """``dotted name -> (element name, field, unit)`` for every settable value of ``car``'s network.

    Empty without a network. Two names with the same ``(element name, field)`` set the same
    value (``network.a`` and ``network.Ca.order``).
    """
    net = _network(car)
    return _network_paths(net) if net is not None else {}


def known_parameters(car: QuarterCar) -> list[str]:
    """Every parameter name a study may vary on ``car``, e.g. ``["c", "inerter.b", "k", ...]``.

    Examples
    --------
    >>> from fosusp_core.quarter_car import fo_isd
    >>> "network.R1" in known_parameters(fo_isd())
    True
    """
    names = [*_TOP, "road.speed"]
    if car.inerter is not None:
        names += [f"inerter.{n}" for n in _INERTER_UNITS]
    net = _network(car)
    if net is not None:
        names += list(_network_paths(net))
    return sorted(names)


def _unknown(car: QuarterCar, name: str) -> UnknownKeyError:
    return UnknownKeyError("study parameters", name, known_parameters(car))


def parameter_unit(car: QuarterCar, name: str) -> str:
    """Unit of a parameter, e.g. ``"N/m"`` for ``k``.

    Raises
    ------
    UnknownKeyError
        If ``name`` is not one of :func:`known_parameters`.
    """
    if name in _TOP_UNITS:
        return _TOP_UNITS[name]
    if name == "road.speed":
        return "m/s"
    if name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
        return _INERTER_UNITS[name[8:]]
    net = _network(car)
    paths = _network_paths(net) if net is not None else {}
    if name in paths:
        return paths[name][2]
    raise _unknown(car, name)


def parameter_value(car: QuarterCar, name: str, *, speed: float = math.nan) -> float:
    """Current value of a parameter on ``car`` (``road.speed`` returns ``speed``).

    Raises
    ------
    UnknownKeyError
        If ``name`` is not one of :func:`known_parameters`.
    """
    if name in _TOP:
        return float(getattr(car, name))
    if name == "road.speed":
        return float(speed)
    if name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
        return float(getattr(car.inerter, name[8:]))
    net = _network(car)
    paths = _network_paths(net) if net is not None else {}
    if name in paths:
        el, fld, _ = paths[name]
        element = next(e for e in net.elements() if e.name == el) if net is not None else None
        return float(getattr(element, fld))
    raise _unknown(car, name)


def _rewrite(net: Network, changes: Mapping[str, Mapping[str, float]]) -> Network:
    if isinstance(net, Element):
        upd = changes.get(net.name)
        return dataclasses.replace(net, **upd) if upd else net  # type: ignore[type-var]
    if isinstance(net, (Series, Parallel)):
        return type(net)(tuple(_rewrite(p, changes) for p in net.parts))
    return net


def apply_parameters(car: QuarterCar, changes: Mapping[str, float]) -> QuarterCar:
    """A validated copy of ``car`` with the named parameters set (``road.speed`` is ignored).

    Parameters
    ----------
    car : QuarterCar
        The base suspension.
    changes : mapping of str to float
        Dotted parameter names (:func:`known_parameters`) and their new values, in SI units.

    Returns
    -------
    QuarterCar
        The changed copy (``car`` itself when nothing changes).

    Raises
    ------
    UnknownKeyError
        For a name that is not a parameter of ``car``.
    ParameterError
        For a value outside the parameter's range (from the constructors).

    Examples
    --------
    >>> from fosusp_core.quarter_car import fo_isd
    >>> car = apply_parameters(fo_isd(), {"k": 40000.0, "network.R1": 10.0})
    >>> car.k, parameter_value(car, "network.R1")
    (40000.0, 10.0)
    """
    top: dict[str, float] = {}
    inerter: dict[str, float] = {}
    network: dict[str, dict[str, float]] = {}
    paths: dict[str, tuple[str, str, str]] | None = None
    for name, value in changes.items():
        v = float(value)
        if name in _TOP:
            top[name] = v
        elif name == "road.speed":
            continue
        elif name.startswith("inerter.") and car.inerter is not None and name[8:] in _INERTER_UNITS:
            inerter[name[8:]] = v
        else:
            if paths is None:
                net = _network(car)
                paths = _network_paths(net) if net is not None else {}
            if name not in paths:
                raise _unknown(car, name)
            el, fld, _ = paths[name]
            network.setdefault(el, {})[fld] = v
    if not (top or inerter or network):
        return car
    new_inerter = car.inerter
    if new_inerter is not None and (inerter or network):
        net = _network(car)
        if network and net is not None:
            inerter["network"] = _rewrite(net, network)  # type: ignore[assignment]
        new_inerter = dataclasses.replace(new_inerter, **inerter)  # type: ignore[arg-type]
    return car.with_(**top, inerter=new_inerter)
