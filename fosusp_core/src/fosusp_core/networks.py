"""Two-terminal electrical networks as trees of elements.

Leaves are resistors, capacitors, inductors and the fractional elements of the paper: a
fractional capacitor of admittance ``C s^a`` and a fractional inductor of admittance
``1 / (L s^b)``. Composites are series and parallel connections. ``a + b`` connects in
series and ``a | b`` in parallel, so the paper's network reads as it is drawn:

>>> from fosusp_core.networks import paper_network
>>> print(paper_network())
(Ca∥R3) + (R1∥(R2 + Lb))

Admittances are exact :class:`~fosusp_core.fotf.FOTF` objects. Passing ``approx`` (a
function ``mu -> FOTF`` approximating ``s**mu`` by an integer-order function) replaces every
fractional element by its approximation, which gives a rational admittance for time-domain
work.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, cast

import numpy as np

from fosusp_core.errors import ParameterError
from fosusp_core.fotf import FOTF, constant, fotf, s_pow

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Network",
    "Resistor",
    "Capacitor",
    "Inductor",
    "FracCapacitor",
    "FracInductor",
    "Series",
    "Parallel",
    "Approximation",
    "biquadratic",
    "biquadratic_coefficients",
    "BiquadCoefficients",
    "Disagreement",
    "disagreement",
    "paper_network",
    "paper_coefficients",
    "PAPER_ORDERS",
    "Element",
    "admittance_at",
    "impedance_at",
    "is_fractional",
    "dual",
    "frequency_inverse",
    "replace_elements",
    "renumbered",
    "element_value",
    "element_unit",
    "with_value",
]

Approximation = Callable[[float], FOTF]
"""A function ``mu -> FOTF`` returning an integer-order approximation of ``s**mu``."""


def _positive(name: str, value: float, unit: str) -> None:
    if not (np.isfinite(value) and value > 0):
        raise ParameterError(name, value, f"a finite number > 0 {unit}")


def _frac_unit(base: str, order: float) -> str:
    """The unit of a fractional element's coefficient: ``F s^(a-1)`` or ``H s^(b-1)``, evaluated.

    ``C s^a`` is an admittance [S], so ``C`` is in S s^a = F s^(a-1); ``L s^b`` is an
    impedance [ohm], so ``L`` is in ohm s^b = H s^(b-1).
    """
    exponent = round(order - 1.0, 9)
    return base if exponent == 0 else f"{base} s^{exponent:g}"


def _order(name: str, value: float) -> None:
    if not (np.isfinite(value) and 0.0 < value < 2.0):
        raise ParameterError(name, value, "in the open interval (0, 2)")


class Network(ABC):
    """Base of every two-terminal network (leaf or composite)."""

    @abstractmethod
    def admittance(self, approx: Approximation | None = None) -> FOTF:
        """Admittance Y(s) [S] as an FOTF; fractional elements replaced by ``approx`` if given."""

    def impedance(self, approx: Approximation | None = None) -> FOTF:
        """Impedance Z(s) = 1 / Y(s) [ohm]."""
        return self.admittance(approx).inv()

    @abstractmethod
    def elements(self) -> Iterator[Element]:
        """Every leaf, left to right."""

    def describe(self) -> str:
        """The topology followed by each element's value, with units."""
        values = ", ".join(e.value_str() for e in self.elements())
        return f"{self}  [{values}]"

    def __add__(self, other: Network) -> Series:
        return Series((self, other))

    def __or__(self, other: Network) -> Parallel:
        return Parallel((self, other))

    def _str_in(self, parent: type) -> str:
        return str(self)


class Element(Network):
    """A leaf. ``name`` is the label printed in topologies (e.g. ``"R1"``)."""

    name: str

    def elements(self) -> Iterator[Element]:
        yield self

    @abstractmethod
    def value_str(self) -> str:
        """The element's label and value with its unit."""

    def __str__(self) -> str:
        return self.name


@dataclass(frozen=True)
class Resistor(Element):
    """Resistor of resistance ``R`` [ohm]."""

    R: float = 1.0
    name: str = "R"

    def __post_init__(self) -> None:
        _positive(f"{self.name} resistance", self.R, "ohm")

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        return constant(1.0 / self.R)

    def value_str(self) -> str:
        return f"{self.name}={self.R:.6g} ohm"


@dataclass(frozen=True)
class Capacitor(Element):
    """Capacitor of capacitance ``C`` [F]: admittance ``C s``."""

    C: float = 1.0
    name: str = "C"

    def __post_init__(self) -> None:
        _positive(f"{self.name} capacitance", self.C, "F")

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        return s_pow(1.0, self.C)

    def value_str(self) -> str:
        return f"{self.name}={self.C:.6g} F"


@dataclass(frozen=True)
class Inductor(Element):
    """Inductor of inductance ``L`` [H]: admittance ``1 / (L s)``."""

    L: float = 1.0
    name: str = "L"

    def __post_init__(self) -> None:
        _positive(f"{self.name} inductance", self.L, "H")

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        return s_pow(-1.0, 1.0 / self.L)

    def value_str(self) -> str:
        return f"{self.name}={self.L:.6g} H"


@dataclass(frozen=True)
class FracCapacitor(Element):
    """Fractional capacitor: admittance ``C s^order``, ``C`` [F s^(order-1)], order in (0, 2)."""

    C: float = 1.0
    order: float = 0.5
    name: str = "Ca"

    def __post_init__(self) -> None:
        _positive(f"{self.name} capacitance", self.C, "F")
        _order(f"{self.name} order", self.order)

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        if approx is None:
            return s_pow(self.order, self.C)
        return self.C * approx(self.order)

    def value_str(self) -> str:
        return f"{self.name}={self.C:.6g} {_frac_unit('F', self.order)}, order {self.order:.6g}"


@dataclass(frozen=True)
class FracInductor(Element):
    """Fractional inductor: admittance ``1 / (L s^order)``, ``L`` [H s^(order-1)], order in (0, 2)."""

    L: float = 1.0
    order: float = 0.5
    name: str = "Lb"

    def __post_init__(self) -> None:
        _positive(f"{self.name} inductance", self.L, "H")
        _order(f"{self.name} order", self.order)

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        if approx is None:
            return s_pow(-self.order, 1.0 / self.L)
        return (1.0 / self.L) * approx(-self.order)

    def value_str(self) -> str:
        return f"{self.name}={self.L:.6g} {_frac_unit('H', self.order)}, order {self.order:.6g}"


@dataclass(frozen=True)
class _Composite(Network):
    parts: tuple[Network, ...] = field(default=())

    def __post_init__(self) -> None:
        if len(self.parts) < 2:
            raise ParameterError(f"{type(self).__name__} parts", len(self.parts), "at least 2 sub-networks")
        flat: list[Network] = []
        for p in self.parts:  # (a + b) + c is the same network as a + b + c
            flat.extend(p.parts if type(p) is type(self) and isinstance(p, _Composite) else (p,))
        object.__setattr__(self, "parts", tuple(flat))

    def elements(self) -> Iterator[Element]:
        for p in self.parts:
            yield from p.elements()


@dataclass(frozen=True)
class Series(_Composite):
    """Series connection: impedances add."""

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        z: FOTF = self.parts[0].impedance(approx)
        for p in self.parts[1:]:
            z = z + p.impedance(approx)
        return z.inv()

    def __str__(self) -> str:
        return " + ".join(p._str_in(Series) for p in self.parts)

    def _str_in(self, parent: type) -> str:
        return f"({self})"


@dataclass(frozen=True)
class Parallel(_Composite):
    """Parallel connection: admittances add."""

    def admittance(self, approx: Approximation | None = None) -> FOTF:
        y: FOTF = self.parts[0].admittance(approx)
        for p in self.parts[1:]:
            y = y + p.admittance(approx)
        return y

    def __str__(self) -> str:
        return "∥".join(p._str_in(Parallel) for p in self.parts)

    def _str_in(self, parent: type) -> str:
        return f"({self})"


# ---------------------------------------------------------------------------- biquadratic form
@dataclass(frozen=True)
class BiquadCoefficients:
    """``Y(s) = (A s^(a+b) + B s^a + C s^b + D) / (E s^(a+b) + F s^a + G s^b + H)``."""

    A: float
    B: float
    C: float
    D: float
    E: float
    F: float
    G: float
    H: float
    a: float
    b: float

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in "ABCDEFGHab"}


def biquadratic(
    A: float, B: float, C: float, D: float, E: float, F: float, G: float, H: float, a: float, b: float
) -> FOTF:
    """The fractional biquadratic admittance of the paper's Eq. (1) [S].

    Parameters
    ----------
    A, B, C, D : float
        Numerator coefficients of ``s^(a+b)``, ``s^a``, ``s^b`` and ``1``.
    E, F, G, H : float
        Denominator coefficients of the same powers.
    a, b : float
        Orders; ``a = b = 1`` gives the integer-order biquadratic.
    """
    q = [a + b, a, b, 0.0]
    return fotf([A, B, C, D], q, [E, F, G, H], q)


def biquadratic_coefficients(y: FOTF, a: float, b: float) -> BiquadCoefficients:
    """Read A..H (normalised to E = 1) from an admittance of biquadratic form.

    Raises
    ------
    ParameterError
        If ``y`` has a power of s other than ``a + b``, ``a``, ``b`` and ``0``, or E = 0.
    """
    powers = [a + b, a, b, 0.0]
    num, den = y.terms()

    def pick(poly: dict[float, float], side: str) -> list[float]:
        out = [0.0] * 4
        for q, c in poly.items():
            idx = [i for i, p in enumerate(powers) if abs(p - q) < 1e-9]
            if not idx:
                raise ParameterError(f"{side} power s^{q:g}", c, f"only powers {sorted(set(powers), reverse=True)}")
            out[idx[0]] += c
        return out

    n, d = pick(num, "numerator"), pick(den, "denominator")
    if d[0] == 0.0:
        raise ParameterError("E (denominator coefficient of s^(a+b))", 0.0, "non-zero")
    e = d[0]
    return BiquadCoefficients(*(v / e for v in n), *(v / e for v in d), a=a, b=b)  # type: ignore[misc]


# ---------------------------------------------------------------------------- comparison
@dataclass(frozen=True)
class Disagreement:
    """Largest difference of two frequency responses over a band."""

    max_db: float
    max_deg: float
    at_hz_db: float
    at_hz_deg: float
    band_hz: tuple[float, float]

    def __str__(self) -> str:
        return (
            f"max |dB| difference {self.max_db:.3f} dB at {self.at_hz_db:.3g} Hz, "
            f"max phase difference {self.max_deg:.3f} deg at {self.at_hz_deg:.3g} Hz "
            f"over {self.band_hz[0]:g}..{self.band_hz[1]:g} Hz"
        )


def disagreement(g1: FOTF, g2: FOTF, band_hz: tuple[float, float] = (0.01, 100.0), points: int = 600) -> Disagreement:
    """Maximum magnitude [dB] and phase [deg] difference between two responses.

    Examples
    --------
    >>> from fosusp_core.networks import paper_network, paper_coefficients, disagreement
    >>> d = disagreement(paper_network().admittance(), paper_coefficients())
    >>> d.max_db > 0
    True
    """
    f = np.logspace(np.log10(band_hz[0]), np.log10(band_hz[1]), points)
    w = 2 * np.pi * f
    h1, h2 = g1.freqresp(w), g2.freqresp(w)
    ddb: NDArray[np.float64] = np.abs(20 * np.log10(np.abs(h1) / np.abs(h2)))
    ddeg: NDArray[np.float64] = np.abs(np.degrees(np.angle(h1 / h2)))
    i, j = int(np.argmax(ddb)), int(np.argmax(ddeg))
    return Disagreement(float(ddb[i]), float(ddeg[j]), float(f[i]), float(f[j]), band_hz)


# ---------------------------------------------------------------------------- the paper's network
PAPER_ORDERS: Mapping[str, float] = {"a": 0.82, "b": 0.88}
_PAPER_ELEMENTS: Mapping[str, float] = {"R1": 4.69, "R2": 0.15, "R3": 246.86, "Ca": 0.08, "Lb": 0.28}
_PAPER_COEFFS: Mapping[str, float] = {
    "A": 0.21,
    "B": 3.70,
    "C": 0.01,
    "D": 0.20,
    "E": 1.0,
    "F": 0.52,
    "G": 2.88,
    "H": 49.13,
}


def paper_network(
    *,
    R1: float = 4.69,
    R2: float = 0.15,
    R3: float = 246.86,
    Ca: float = 0.08,
    a: float = 0.82,
    Lb: float = 0.28,
    b: float = 0.88,
) -> Network:
    """The paper's external network, ``(Ca s^a ∥ R3)`` in series with ``(R1 ∥ (R2 + Lb s^b))``.

    Defaults are the paper's Table 1; the topology is the reconstruction of docs/PHYSICS.md §3.2 and §12.
    """
    return Series(
        (
            Parallel((FracCapacitor(Ca, a, "Ca"), Resistor(R3, "R3"))),
            Parallel((Resistor(R1, "R1"), Series((Resistor(R2, "R2"), FracInductor(Lb, b, "Lb"))))),
        )
    )


def paper_coefficients(**overrides: float) -> FOTF:
    """The paper's printed A..H (E = 1 assumed, not printed) with orders a = 0.82, b = 0.88."""
    values = {**_PAPER_COEFFS, **PAPER_ORDERS, **overrides}
    return biquadratic(**values)


# ---------------------------------------------------------------------------- direct evaluation and transforms
def impedance_at(network: Network, s: ArrayLike) -> NDArray[np.complex128]:
    """Impedance [ohm] of ``network`` at complex frequencies ``s`` [rad/s], straight from the tree.

    Unlike :meth:`Network.impedance` no polynomial is formed, so the result stays accurate for
    large networks (the sum of products grows no common factors). Fractional powers take the
    principal branch.

    Examples
    --------
    >>> z = impedance_at(Resistor(2.0) + Capacitor(0.5), [1j])
    >>> complex(z[0])
    (2-2j)
    """
    s_arr = np.atleast_1d(np.asarray(s, dtype=complex))
    with np.errstate(divide="ignore", invalid="ignore"):
        out: NDArray[np.complex128] = _impedance(network, s_arr)
    return out


def admittance_at(network: Network, s: ArrayLike) -> NDArray[np.complex128]:
    """Admittance [S] of ``network`` at complex frequencies ``s`` [rad/s] (see :func:`impedance_at`)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        out: NDArray[np.complex128] = 1.0 / impedance_at(network, s)
    return out


def _impedance(net: Network, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
    if isinstance(net, Resistor):
        return np.full(s.shape, net.R, dtype=complex)
    if isinstance(net, Capacitor):
        out: NDArray[np.complex128] = 1.0 / (net.C * s)
        return out
    if isinstance(net, Inductor):
        ind: NDArray[np.complex128] = net.L * s
        return ind
    if isinstance(net, FracCapacitor):
        frac_c: NDArray[np.complex128] = 1.0 / (net.C * s**net.order)
        return frac_c
    if isinstance(net, FracInductor):
        frac_l: NDArray[np.complex128] = net.L * s**net.order
        return frac_l
    if isinstance(net, Series):
        z: NDArray[np.complex128] = np.sum([_impedance(p, s) for p in net.parts], axis=0)
        return z
    if isinstance(net, Parallel):
        total: NDArray[np.complex128] = 1.0 / np.sum([1.0 / _impedance(p, s) for p in net.parts], axis=0)
        return total
    raise ParameterError("network element", type(net).__name__, "a resistor, capacitor, inductor or series/parallel")


def is_fractional(network: Network) -> bool:
    """True if ``network`` holds a fractional capacitor or inductor."""
    return any(isinstance(e, (FracCapacitor, FracInductor)) for e in network.elements())


def _map(network: Network, leaf: Callable[[Element], Network], swap: bool) -> Network:
    if isinstance(network, Element):
        return leaf(network)
    if isinstance(network, (Series, Parallel)):
        parts = tuple(_map(p, leaf, swap) for p in network.parts)
        series = isinstance(network, Series) != swap
        return Series(parts) if series else Parallel(parts)
    raise ParameterError("network node", type(network).__name__, "an element or a series/parallel connection")


def _dual_element(e: Element) -> Network:
    if isinstance(e, Resistor):
        return Resistor(1.0 / e.R, e.name)
    if isinstance(e, Capacitor):
        return Inductor(e.C, e.name)
    if isinstance(e, Inductor):
        return Capacitor(e.L, e.name)
    if isinstance(e, FracCapacitor):
        return FracInductor(e.C, e.order, e.name)
    if isinstance(e, FracInductor):
        return FracCapacitor(e.L, e.order, e.name)
    raise ParameterError("network element", type(e).__name__, "a resistor, capacitor or inductor")


def _inverse_element(e: Element) -> Network:
    if isinstance(e, Resistor):
        return e
    if isinstance(e, Capacitor):
        return Inductor(1.0 / e.C, e.name)
    if isinstance(e, Inductor):
        return Capacitor(1.0 / e.L, e.name)
    if isinstance(e, FracCapacitor):
        return FracInductor(1.0 / e.C, e.order, e.name)
    if isinstance(e, FracInductor):
        return FracCapacitor(1.0 / e.L, e.order, e.name)
    raise ParameterError("network element", type(e).__name__, "a resistor, capacitor or inductor")


def dual(network: Network) -> Network:
    """The dual network: series and parallel swapped, ``R -> 1/R``, ``C -> L`` and ``L -> C``.

    Its impedance is, in value, the admittance of ``network``: ``Z_dual(s) = Y(s)``. Element names
    are kept (call :func:`renumbered` for fresh ones).

    Examples
    --------
    >>> net = Resistor(2.0) + Capacitor(3.0)
    >>> d = dual(net)
    >>> bool(np.allclose(impedance_at(d, [2j]), admittance_at(net, [2j])))
    True
    """
    return _map(network, _dual_element, swap=True)


def frequency_inverse(network: Network) -> Network:
    """The frequency-inverted network: ``C -> L = 1/C`` and ``L -> C = 1/L``, topology kept.

    Its impedance is ``Z(1/s)``.

    Examples
    --------
    >>> net = Resistor(2.0) | Capacitor(3.0)
    >>> inv = frequency_inverse(net)
    >>> bool(np.allclose(impedance_at(inv, [2j]), impedance_at(net, [1 / 2j])))
    True
    """
    return _map(network, _inverse_element, swap=False)


def replace_elements(
    network: Network, replacement: Mapping[str, Network] | Callable[[Element], Network | None]
) -> Network:
    """Substitute sub-networks for elements.

    Parameters
    ----------
    network : Network
        The topology.
    replacement : mapping of str to Network, or callable
        By element name, or a function of the element returning its replacement or ``None``
        (keep the element).

    Returns
    -------
    Network
        The same topology with the replacements in place.

    Raises
    ------
    ParameterError
        If a name in the mapping is not an element of ``network``.

    Examples
    --------
    >>> net = paper_network()
    >>> str(replace_elements(net, {"Ca": Resistor(1.0, "Rx") + Capacitor(2.0, "Cx")}))
    '((Rx + Cx)∥R3) + (R1∥(R2 + Lb))'
    """
    if isinstance(replacement, Mapping):
        names = {e.name for e in network.elements()}
        missing = sorted(set(replacement) - names)
        if missing:
            raise ParameterError("element to replace", missing[0], "one of " + ", ".join(sorted(names)))
        table = dict(replacement)

        def by_name(e: Element) -> Network | None:
            return table.get(e.name)

        pick: Callable[[Element], Network | None] = by_name
    else:
        pick = replacement

    def leaf(e: Element) -> Network:
        new = pick(e)
        return e if new is None else new

    return _map(network, leaf, swap=False)


_PREFIX: Mapping[type, str] = {
    Resistor: "R",
    Capacitor: "C",
    Inductor: "L",
    FracCapacitor: "Ca",
    FracInductor: "Lb",
}


def renumbered(network: Network) -> Network:
    """The same network with elements named ``R1, R2, ..., C1, ..., L1, ...`` left to right.

    Examples
    --------
    >>> str(renumbered(Resistor(1.0, "x") + (Capacitor(1.0, "y") | Resistor(2.0, "z"))))
    'R1 + (C1∥R2)'
    """
    counts: dict[str, int] = {}

    def leaf(e: Element) -> Network:
        prefix = _PREFIX.get(type(e), "X")
        counts[prefix] = counts.get(prefix, 0) + 1
        renamed: Element = replace(cast("Resistor", e), name=f"{prefix}{counts[prefix]}")  # every leaf is a dataclass
        return renamed

    return _map(network, leaf, swap=False)


def element_value(e: Element) -> float:
    """The element's main value: R [ohm], C [F] or L [H] (fractional: the coefficient)."""
    if isinstance(e, Resistor):
        return e.R
    if isinstance(e, (Capacitor, FracCapacitor)):
        return e.C
    if isinstance(e, (Inductor, FracInductor)):
        return e.L
    raise ParameterError("network element", type(e).__name__, "a resistor, capacitor or inductor")


def element_unit(e: Element) -> str:
    """The unit of :func:`element_value`: ``ohm``, ``F``, ``H``, or for a fractional element
    ``F s^(a-1)`` / ``H s^(b-1)`` with its order put in (``F s^-0.18`` for ``a = 0.82``)."""
    if isinstance(e, Resistor):
        return "ohm"
    if isinstance(e, FracCapacitor):
        return _frac_unit("F", e.order)
    if isinstance(e, FracInductor):
        return _frac_unit("H", e.order)
    if isinstance(e, Capacitor):
        return "F"
    if isinstance(e, Inductor):
        return "H"
    raise ParameterError("network element", type(e).__name__, "a resistor, capacitor or inductor")


def with_value(e: Element, value: float) -> Element:
    """A copy of ``e`` with its main value (see :func:`element_value`) changed, validated again."""
    if isinstance(e, Resistor):
        return replace(e, R=value)
    if isinstance(e, (Capacitor, FracCapacitor)):
        return replace(e, C=value)
    if isinstance(e, (Inductor, FracInductor)):
        return replace(e, L=value)
    raise ParameterError("network element", type(e).__name__, "a resistor, capacitor or inductor")
