"""Element trees from text: the short network string and nested mappings (parsed YAML).

Short string
------------
::

    network  := series
    series   := parallel ("+" parallel)*          "+"  connects in series
    parallel := factor (("||" | "|" | "∥") factor)*   "||" connects in parallel, binds tighter
    factor   := "(" network ")" | element
    element  := NAME ":" VALUE ["^" ORDER]

``NAME`` starts with ``R``, ``C`` or ``L`` (the kind) and may go on with letters, digits and
``_`` (``R3``, ``Ca``); a bare letter gets a name by position (``R1``, ``R2``, ..., ``Ca``,
``Lb`` for fractional elements). ``VALUE`` is in SI units (ohm, F, H; a fractional
capacitor's coefficient in F s^(order-1)). ``^ORDER`` makes a capacitor or inductor fractional,
order in (0, 2); ``^1`` is the ordinary element. The paper's network, with its element names,
reads::

    (Ca:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + Lb:0.28^0.88))

(with bare letters, ``(C:0.08^0.82 || R:246.86) + ...``, its resistors would be numbered by
position, R1 = 246.86 ohm, and not read as the paper's).

Mapping
-------
A string as above, or ``{"series": [...]}`` / ``{"parallel": [...]}`` of sub-trees, or an
element ``{"R": 4.69, "name": "R1"}``, ``{"C": 0.08, "order": 0.82}``, ``{"L": 0.28}``.

Examples
--------
>>> net = parse_network("(C:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + L:0.28^0.88))")
>>> str(net)
'(Ca∥R3) + (R1∥(R2 + Lb))'
>>> format_network(net)
'(Ca:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + Lb:0.28^0.88))'
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from fosusp_core.errors import ParameterError, UnknownKeyError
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
    replace_elements,
)

__all__ = ["parse_network", "network_from_mapping", "format_network", "EXAMPLE", "VALUE_RANGE"]

VALUE_RANGE = (1e-12, 1e12)
"""Element values a written network may hold [ohm, F, H or their fractional units]: beyond
them the admittance's coefficients overflow or vanish in a float (C:1e300 fails to factor)."""

EXAMPLE = "(Ca:0.08^0.82 || R3:246.86) + (R1:4.69 || (R2:0.15 + Lb:0.28^0.88))"
"""The paper's network as a short string, with the element names of its Table 1."""

_ALLOWED = "an element such as R:4.7, C:0.08, L:0.28^0.88 (kind R, C or L, ':' and a value) or '('"
_TOKEN = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)|(?P<name>[A-Za-z][A-Za-z0-9_]*)|(?P<op>\|\||[|∥+():^\-]))"
)


@dataclass(frozen=True)
class _Tok:
    kind: str  # "num", "name", "op", "end"
    text: str
    col: int  # 1-based column


def _tokens(text: str) -> list[_Tok]:
    out: list[_Tok] = []
    pos = 0
    while pos < len(text):
        if text[pos].isspace():
            pos += 1
            continue
        m = _TOKEN.match(text, pos)
        if m is None or m.end() == pos:
            raise ParameterError(f"network string at column {pos + 1}", text[pos], _ALLOWED + ", '+', '||' or ')'")
        kind = m.lastgroup or "op"
        out.append(_Tok(kind, m.group(kind), m.start(kind) + 1))
        pos = m.end()
    out.append(_Tok("end", "", len(text) + 1))
    return out


class _Parser:
    def __init__(self, text: str) -> None:
        self.text = text
        self.toks = _tokens(text)
        self.i = 0

    def peek(self) -> _Tok:
        return self.toks[self.i]

    def take(self) -> _Tok:
        tok = self.toks[self.i]
        self.i += 1
        return tok

    def fail(self, tok: _Tok, allowed: str) -> ParameterError:
        shown = tok.text if tok.kind != "end" else "end of text"
        return ParameterError(f"network string at column {tok.col}", shown, allowed)

    def network(self) -> Network:
        parts = [self.parallel()]
        while self.peek().text == "+":
            self.take()
            parts.append(self.parallel())
        return parts[0] if len(parts) == 1 else Series(tuple(parts))

    def parallel(self) -> Network:
        parts = [self.factor()]
        while self.peek().text in ("||", "|", "∥"):
            self.take()
            parts.append(self.factor())
        return parts[0] if len(parts) == 1 else Parallel(tuple(parts))

    def factor(self) -> Network:
        tok = self.peek()
        if tok.text == "(":
            self.take()
            inner = self.network()
            close = self.take()
            if close.text != ")":
                raise self.fail(close, "')' closing the '(' at column " + str(tok.col) + ", '+' or '||'")
            return inner
        if tok.kind == "name":
            return self.element()
        raise self.fail(tok, _ALLOWED)

    def number(self, what: str) -> float:
        sign = 1.0
        if self.peek().text == "-":
            self.take()
            sign = -1.0
        tok = self.take()
        if tok.kind != "num":
            raise self.fail(tok, f"a number (the {what})")
        return sign * float(tok.text)

    def element(self) -> Network:
        name_tok = self.take()
        name = name_tok.text
        kind = name[0].upper()
        if kind not in "RCL":
            raise self.fail(name_tok, "an element name starting with R, C or L")
        colon = self.take()
        if colon.text != ":":
            raise self.fail(colon, f"':' and the value of {name}")
        value = self.number(f"value of {name}")
        order: float | None = None
        if self.peek().text == "^":
            caret = self.take()
            if kind == "R":
                raise self.fail(caret, f"'+', '||' or ')' after {name}: a resistor has no order")
            order = self.number(f"order of {name}")
        given = name if len(name) > 1 else ""
        return _make(kind, given, value, order, where=f"{name} at column {name_tok.col}")


_QUANTITY = {"R": ("resistance", "ohm"), "C": ("capacitance", "F"), "L": ("inductance", "H")}


def _make(kind: str, name: str, value: float, order: float | None, *, where: str) -> Element:
    """An element of ``kind``; an empty ``name`` is filled in later by position."""
    label = name or "?"
    quantity, unit = _QUANTITY[kind]
    if not (math.isfinite(value) and value > 0):
        raise ParameterError(f"{where} {quantity}", value, f"a finite number > 0 {unit}")
    lo, hi = VALUE_RANGE
    if not lo <= value <= hi:
        raise ParameterError(f"{where} {quantity}", value, f"in {lo:g} .. {hi:g} {unit}")
    if order is not None and not (math.isfinite(order) and 0.0 < order < 2.0):
        raise ParameterError(f"{where} order", order, "in the open interval (0, 2)")
    if kind == "R":
        return Resistor(value, label)
    if order is None or order == 1.0:
        return Capacitor(value, label) if kind == "C" else Inductor(value, label)
    return FracCapacitor(value, order, label) if kind == "C" else FracInductor(value, order, label)


_DEFAULT_PREFIX = {Resistor: "R", Capacitor: "C", Inductor: "L", FracCapacitor: "Ca", FracInductor: "Lb"}


def _named(network: Network) -> Network:
    """Fill in the names of unnamed elements (``?``) by position; refuse duplicate names."""
    given = [e.name for e in network.elements() if e.name != "?"]
    dupes = sorted({n for n in given if given.count(n) > 1})
    if dupes:
        raise ParameterError("element name", dupes[0], "used once only (names key substitutions and netlists)")
    used = set(given)
    counters: dict[str, int] = {}

    def fresh(e: Element) -> Network | None:
        if e.name != "?":
            return None
        prefix = _DEFAULT_PREFIX[type(e)]
        fractional = isinstance(e, (FracCapacitor, FracInductor))
        while True:
            counters[prefix] = counters.get(prefix, 0) + 1
            k = counters[prefix]
            candidate = prefix if fractional and k == 1 else f"{prefix}{k}"
            if candidate not in used:
                used.add(candidate)
                renamed: Element = replace(e, name=candidate)  # type: ignore[type-var]
                return renamed

    return replace_elements(network, fresh)


def parse_network(text: str) -> Network:
    """Parse the short network string (see the module notes).

    Parameters
    ----------
    text : str
        E.g. ``"(C:0.08^0.82 || R:246.86) + (R:4.69 || (R:0.15 + L:0.28^0.88))"``.

    Returns
    -------
    Network

    Raises
    ------
    ParameterError
        Naming the column and what was expected there, or the element value that is out of
        range (values > 0, orders in (0, 2), names used once).

    Examples
    --------
    >>> str(parse_network("R:1 + C:2 || L:3"))
    'R1 + (C1∥L1)'
    """
    if not isinstance(text, str) or not text.strip():
        raise ParameterError("network string", text, "a non-empty string such as " + EXAMPLE)
    p = _Parser(text)
    net = p.network()
    end = p.peek()
    if end.kind != "end":
        raise p.fail(end, "'+', '||' or the end of the network")
    return _named(net)


_ELEMENT_KEYS = {"R": "ohm", "C": "F", "L": "H"}


def _number(where: str, v: Any) -> float:
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ParameterError(where, v, "a number")
    return float(v)


def _at(where: str, key: str) -> str:
    """The place of ``key`` below ``where`` in the tree (``where`` empty: the top)."""
    return f"{where}.{key}" if where else key


def _from(data: Any, where: str) -> Network:
    if isinstance(data, str):
        return parse_network(data)
    if not isinstance(data, Mapping):
        raise ParameterError(
            where or "network", data, "a network string, a {series: [...]}/{parallel: [...]} mapping or an element"
        )
    for key in ("series", "parallel"):
        if key in data:
            extra = sorted(set(data) - {key})
            if extra:
                raise UnknownKeyError(where or "network", str(extra[0]), [key])
            items = data[key]
            if not isinstance(items, Sequence) or isinstance(items, str):
                raise ParameterError(_at(where, key), items, "a list of at least 2 sub-networks")
            # The parts first: an error inside one is the error, whatever the length of the list.
            parts = tuple(_from(item, f"{_at(where, key)}[{i}]") for i, item in enumerate(items))
            if len(parts) < 2:
                raise ParameterError(
                    _at(where, key), items, f"a list of at least 2 sub-networks (one alone is written without {key}:)"
                )
            return Series(parts) if key == "series" else Parallel(parts)
    kinds = [k for k in _ELEMENT_KEYS if k in data]
    allowed = ["series", "parallel", "R", "C", "L", "order", "name"]
    here = where or "network"
    if len(kinds) != 1:
        raise ParameterError(here, dict(data), "exactly one of series, parallel, R, C or L")
    for key in data:
        if key not in (kinds[0], "order", "name"):
            raise UnknownKeyError(here, str(key), allowed)
    kind = kinds[0]
    value = _number(_at(where, kind), data[kind])
    order = _number(_at(where, "order"), data["order"]) if "order" in data else None
    if kind == "R" and order is not None:
        raise ParameterError(_at(where, "order"), order, "absent: a resistor has no order")
    name = data.get("name", "")
    if not isinstance(name, str) or (name and not re.fullmatch(r"[A-Za-z][A-Za-z0-9_.]*", name)):
        raise ParameterError(_at(where, "name"), name, "a name of letters, digits, '_' or '.', starting with a letter")
    return _make(kind, name, value, order, where=here)


def network_from_mapping(data: Any, *, where: str = "network") -> Network:
    """Build a network from a parsed YAML value (see the module notes).

    Parameters
    ----------
    data : str or mapping
        The tree.
    where : str
        Prefix for error messages (e.g. the file and key).

    Raises
    ------
    ParameterError, UnknownKeyError
        Naming the place in the tree, the value and what is allowed.

    Examples
    --------
    >>> str(network_from_mapping({"series": [{"R": 1.0}, {"parallel": [{"C": 0.1, "order": 0.5}, {"R": 2.0}]}]}))
    'R1 + (Ca∥R2)'
    """
    return _named(_from(data, where))


def _format(net: Network, top: bool) -> str:
    if isinstance(net, Element):
        if isinstance(net, Resistor):
            return f"{net.name}:{net.R:.10g}"
        if isinstance(net, Capacitor):
            return f"{net.name}:{net.C:.10g}"
        if isinstance(net, Inductor):
            return f"{net.name}:{net.L:.10g}"
        if isinstance(net, FracCapacitor):
            return f"{net.name}:{net.C:.10g}^{net.order:.10g}"
        if isinstance(net, FracInductor):
            return f"{net.name}:{net.L:.10g}^{net.order:.10g}"
        raise ParameterError("network element", type(net).__name__, "a resistor, capacitor or inductor")
    if isinstance(net, (Series, Parallel)):
        joiner = " + " if isinstance(net, Series) else " || "
        body = joiner.join(_format(p, False) for p in net.parts)
        return body if top else f"({body})"
    raise ParameterError("network node", type(net).__name__, "an element or a series/parallel connection")


def format_network(network: Network) -> str:
    """The short string of ``network`` (parsed back by :func:`parse_network` to the same network).

    Element names must be valid short-string names (letters, digits, ``_``).
    """
    return _format(network, True)
