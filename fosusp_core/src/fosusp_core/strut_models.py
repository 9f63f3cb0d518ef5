"""Parameterised strut and network models for identification.

The strut's mechanical impedance [N s/m] (docs/PHYSICS.md §1-§3)::

    Z(s) = k / s + c + b s + Ke Yt(s) L(s),      Yt = Y / (1 + Rm Y)

with ``Y`` [S] the network's admittance in one of three forms:

- ``coefficients``: the fractional biquadratic (9), parameters ``A B C D F G H alpha beta``
  (``E = 1``). Adding a constant ``d`` to ``Y`` and ``-Ke d`` to ``c`` changes no ``Z``:
  ``c`` and the network's constant part cannot both be fitted, so one of them must be fixed.
- ``elements``: a topology (:func:`fosusp_core.networks_parse.parse_network`) whose element
  values are the parameters (named as in the topology: ``R1``, ``Ca`` ...), and the orders of
  the fractional elements (``alpha`` for the one fractional capacitor, ``beta`` for the one
  fractional inductor; ``order_<name>`` when there are several).
- ``integer``: the same topology with each fractional element replaced by a rational function
  of ``s`` (the paper's Eq. 7/8: the Oustaloup approximation's coefficients), parameters
  ``<name>_n<i>`` (numerator, coefficient of ``s^i``) and ``<name>_d<i>`` (monic denominator).
- ``passive``: no network (``Y = 0``, a strut without an inerter): ``k / s + c + b s`` alone.

``Ke`` [N s m^-1 S^-1] and ``Rm`` [ohm] are held at the suspension's values: ``Ke`` scales
``Y`` as a whole and cannot be told apart from the network's own scale. ``L(s)`` is the known
factor the bench's loop puts on the network's force (1 for a built network; the emulated
port's hold and delays otherwise, :func:`emulated_port_factor`). A model with
``mechanics=False`` is the network alone, ``Y(s)`` [S], for a measured port.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import ParameterError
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
    biquadratic_coefficients,
    element_value,
    paper_coefficients,
)

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fosusp_core.quarter_car import QuarterCar

__all__ = ["Form", "FORMS", "StrutModel", "strut_model", "emulated_port_factor", "design_network"]

Form = Literal["coefficients", "elements", "integer", "passive"]
FORMS: tuple[str, ...] = ("coefficients", "elements", "integer", "passive")
_MECH = (("k", "N/m"), ("c", "N s/m"), ("b", "kg"))
_COEFS = "ABCDFGH"
_ORDER_BOUNDS = (0.02, 1.98)
Leaf = Callable[[Element, "NDArray[np.complex128]"], "NDArray[np.complex128]"]


@dataclass(frozen=True, eq=False)
class StrutModel:
    """A strut (or network) model with named parameters.

    Attributes
    ----------
    form : str
        One of :data:`FORMS`.
    names, units : tuple of str
        Parameter names and units, in the order of every parameter vector.
    design : ndarray
        The design value of each parameter (the start of a fit).
    lower, upper : ndarray
        Bounds of each parameter.
    above : ndarray of bool
        Whether a parameter must lie above its lower bound rather than on or above it: an
        element's value (at 0 a resistor or an inductor is a short, a capacitor an open, and
        the network's admittance has a division by zero).
    mechanics : bool
        ``True``: ``Z(s)`` [N s/m] of the strut; ``False``: ``Y(s)`` [S] of the network alone.
    Ke, Rm : float
        Motor constant [N s m^-1 S^-1] and winding resistance [ohm], held.
    """

    form: str
    names: tuple[str, ...]
    units: tuple[str, ...]
    design: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    above: NDArray[np.bool_]
    mechanics: bool
    Ke: float
    Rm: float
    _admittance: Callable[[NDArray[np.float64], NDArray[np.complex128]], NDArray[np.complex128]] = field(repr=False)

    def index(self, name: str) -> int:
        """Position of parameter ``name``.

        Raises
        ------
        ParameterError
            Naming the parameters the model has.
        """
        if name not in self.names:
            raise ParameterError("parameter", name, "one of " + ", ".join(self.names))
        return self.names.index(name)

    def allowed(self, name: str) -> str:
        """The range parameter ``name`` may take, with its unit (e.g. ``"> 0 ohm"``, ``"0.02 .. 1.98"``).

        Raises
        ------
        ParameterError
            For a name the model does not have.

        Examples
        --------
        >>> from fosusp_core.quarter_car import fo_isd
        >>> model = strut_model("elements", fo_isd())
        >>> model.allowed("R1"), model.allowed("alpha"), model.allowed("b")
        ('> 0 ohm', '0.02 .. 1.98', '>= 0 kg')
        """
        i = self.index(name)
        lo, hi = float(self.lower[i]), float(self.upper[i])
        unit = "" if self.units[i] == "-" else f" {self.units[i]}"
        if math.isfinite(hi):
            return f"{lo:g} .. {hi:g}{unit}"
        return f"{'>' if self.above[i] else '>='} {lo:g}{unit}"

    def admits(self, name: str, value: float) -> bool:
        """Whether parameter ``name`` may take ``value`` (finite and within :meth:`allowed`).

        Raises
        ------
        ParameterError
            For a name the model does not have.
        """
        i = self.index(name)
        if not math.isfinite(value) or value > self.upper[i]:
            return False
        return bool(value > self.lower[i] if self.above[i] else value >= self.lower[i])

    def admittance(self, theta: NDArray[np.float64], s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        """The network's ``Y(s)`` [S] at parameters ``theta``."""
        return self._admittance(theta, s)

    def electrical(
        self, theta: NDArray[np.float64], s: NDArray[np.complex128], factor: NDArray[np.complex128] | None = None
    ) -> NDArray[np.complex128]:
        """``b s + Ke Yt(s) L(s)`` [N s/m]: the inerter's part of ``Z`` (``Y`` [S] for a network model)."""
        y = self._admittance(theta, s)
        if not self.mechanics:
            return y
        yt = y / (1.0 + self.Rm * y) if self.Rm else y
        el = self.Ke * yt * (factor if factor is not None else 1.0)
        out: NDArray[np.complex128] = theta[2] * s + el
        return out

    def __call__(
        self, theta: NDArray[np.float64], s: NDArray[np.complex128], factor: NDArray[np.complex128] | None = None
    ) -> NDArray[np.complex128]:
        """``Z(s)`` [N s/m] (or ``Y(s)`` [S] without mechanics) at parameters ``theta``.

        Several parameter vectors at once: ``theta`` of shape ``(p, k)``, one vector a column,
        with ``s`` (and ``factor``) of shape ``(m, 1)``, gives ``(m, k)``; one call in place of
        ``k`` (a fit's finite-difference Jacobian).

        Examples
        --------
        >>> from fosusp_core.quarter_car import fo_isd
        >>> model = strut_model("elements", fo_isd())
        >>> s = 2j * np.pi * np.array([1.0, 5.0])
        >>> both = model(np.stack([model.design, 1.1 * model.design], axis=1), s[:, None])
        >>> bool(np.allclose(both[:, 1], model(1.1 * model.design, s)))
        True
        """
        if not self.mechanics:
            return self._admittance(theta, s)
        out: NDArray[np.complex128] = theta[0] / s + theta[1] + self.electrical(theta, s, factor)
        return out


# ---------------------------------------------------------------------------- the network from the suspension
def design_network(car: QuarterCar | None) -> Network | None:
    """The element tree of ``car``'s network, or ``None`` (coefficients given, passive, no car)."""
    if car is None or car.inerter is None:
        return None
    net = car.inerter.network
    return net if isinstance(net, Network) else None


def _tree(net: Network, s: NDArray[np.complex128], leaf: Leaf) -> NDArray[np.complex128]:
    """Admittance of ``net`` [S] with every leaf's admittance from ``leaf``."""
    # Summed part by part rather than stacked: a leaf may be constant over s (a resistor) while
    # another varies with s and the parameter vectors (see StrutModel.__call__).
    if isinstance(net, Series):
        z = functools.reduce(np.add, [1.0 / _tree(p, s, leaf) for p in net.parts])
        out: NDArray[np.complex128] = 1.0 / z
        return out
    if isinstance(net, Parallel):
        total: NDArray[np.complex128] = functools.reduce(np.add, [_tree(p, s, leaf) for p in net.parts])
        return total
    if isinstance(net, Element):
        return leaf(net, s)
    raise ParameterError("network part", type(net).__name__, "an element or a series/parallel connection")


def _fractional(net: Network) -> list[Element]:
    return [e for e in net.elements() if isinstance(e, (FracCapacitor, FracInductor))]


def _order_names(net: Network) -> dict[str, str]:
    frac = _fractional(net)
    caps = [e for e in frac if isinstance(e, FracCapacitor)]
    inds = [e for e in frac if isinstance(e, FracInductor)]
    if len(caps) <= 1 and len(inds) <= 1:
        return {**{e.name: "alpha" for e in caps}, **{e.name: "beta" for e in inds}}
    return {e.name: f"order_{e.name}" for e in frac}


_UNITS: Mapping[type, str] = {
    Resistor: "ohm",
    Capacitor: "F",
    Inductor: "H",
    FracCapacitor: "F s^(alpha-1)",
    FracInductor: "H s^(beta-1)",
}


def _element_leaf(values: Mapping[str, int], orders: Mapping[str, int]) -> Callable[[NDArray[np.float64]], Leaf]:
    def make(theta: NDArray[np.float64]) -> Leaf:
        def leaf(e: Element, s: NDArray[np.complex128]) -> NDArray[np.complex128]:
            v = theta[values[e.name]]
            out: NDArray[np.complex128]
            if isinstance(e, Resistor):
                out = np.full(np.broadcast_shapes(s.shape, np.shape(v)), 1.0 / v, dtype=complex)
            elif isinstance(e, Capacitor):
                out = v * s
            elif isinstance(e, Inductor):
                out = 1.0 / (v * s)
            elif isinstance(e, FracCapacitor):
                out = v * s ** theta[orders[e.name]]
            else:
                out = 1.0 / (v * s ** theta[orders[e.name]])
            return out

        return leaf

    return make


# ---------------------------------------------------------------------------- the three forms
def _coefficient_design(car: QuarterCar | None) -> dict[str, float]:
    """A..H (E = 1), alpha, beta of ``car``'s network; the paper's printed ones if it has none of this form."""
    if car is not None and car.inerter is not None and car.inerter.network is not None:
        net = car.inerter.network
        try:
            if isinstance(net, Network):
                orders = [float(e.order) for e in _fractional(net)]  # type: ignore[attr-defined]
                y = net.admittance()
            else:
                y = net
                num, _ = y.terms()
                qs = sorted(q for q in num if 0 < q)
                orders = [qs[0], qs[1]] if len(qs) >= 2 else []
            if len(orders) == 2:
                a, b = orders
                if abs(a - b) > 1e-9:
                    bq = biquadratic_coefficients(y, a, b)
                    return {**{k: getattr(bq, k) for k in _COEFS}, "alpha": a, "beta": b}
        except ParameterError:
            pass
    bq = biquadratic_coefficients(paper_coefficients(), 0.82, 0.88)
    return {**{k: getattr(bq, k) for k in _COEFS}, "alpha": 0.82, "beta": 0.88}


def _coefficient_admittance(theta: NDArray[np.float64], s: NDArray[np.complex128], at: int) -> NDArray[np.complex128]:
    a_, b_, c_, d_, f_, g_, h_, al, be = theta[at : at + 9]
    sa, sb = s**al, s**be
    num = a_ * sa * sb + b_ * sa + c_ * sb + d_
    den = sa * sb + f_ * sa + g_ * sb + h_
    out: NDArray[np.complex128] = num / den
    return out


def _rational_design(e: Element, approx: Callable[[float], object]) -> tuple[list[float], list[float]]:
    """Numerator (highest power first) and monic denominator of the element's admittance approximated."""
    from fosusp_core.fotf import FOTF

    mu = float(e.order) if isinstance(e, FracCapacitor) else -float(e.order)  # type: ignore[attr-defined]
    g = approx(mu)
    assert isinstance(g, FOTF)
    scale = e.C if isinstance(e, FracCapacitor) else 1.0 / e.L  # type: ignore[attr-defined]
    num, den = g.to_rational()
    lead = float(den[0])
    return [float(v) * scale / lead for v in num], [float(v) / lead for v in den[1:]]


def _integer_parts(
    net: Network, car: QuarterCar | None, base: int
) -> tuple[list[str], list[float], dict[str, tuple[int, int, int]]]:
    """Names, design values and ``name -> (first index, numerator length, denominator length)``."""
    from fosusp_core.oustaloup import oustaloup_approximation
    from fosusp_core.quarter_car import PAPER_APPROXIMATION

    settings = dict(car.approximation) if car is not None and car.approximation is not None else PAPER_APPROXIMATION
    approx = oustaloup_approximation(float(settings["wb"]), float(settings["wh"]), int(settings["cells"]))
    names: list[str] = []
    values: list[float] = []
    where: dict[str, tuple[int, int, int]] = {}
    for e in _fractional(net):
        num, den = _rational_design(e, approx)
        where[e.name] = (base + len(names), len(num), len(den))
        deg = len(num) - 1
        names += [f"{e.name}_n{deg - i}" for i in range(len(num))]
        names += [f"{e.name}_d{len(den) - 1 - i}" for i in range(len(den))]
        values += num + den
    return names, values, where


def _poly(c: NDArray[np.float64], s: NDArray[np.complex128], *, monic: bool = False) -> NDArray[np.complex128]:
    """``sum c[i] s^(n-1-i)`` by Horner's rule; ``monic``: with a leading coefficient 1 before ``c``."""
    out = np.ones(s.shape, dtype=complex) if monic else np.zeros(s.shape, dtype=complex)
    for v in c:
        out = out * s + v
    return out


Admittance = Callable[["NDArray[np.float64]", "NDArray[np.complex128]"], "NDArray[np.complex128]"]


@dataclass(frozen=True)
class _Part:
    """The network's share of a model: its parameters and its admittance."""

    names: list[str]
    units: list[str]
    design: list[float]
    orders_at: list[int]
    values_at: list[int]
    admittance: Admittance


def _element_form(net: Network, base: int) -> _Part:
    elements = list(net.elements())
    order_names = _order_names(net)
    value_at = {e.name: base + i for i, e in enumerate(elements)}
    names = [e.name for e in elements]
    units = [_UNITS[type(e)] for e in elements]
    design = [element_value(e) for e in elements]
    order_at: dict[str, int] = {}
    for e in _fractional(net):
        order_at[e.name] = base + len(names)
        names.append(order_names[e.name])
        units.append("-")
        design.append(float(e.order))  # type: ignore[attr-defined]
    make = _element_leaf(value_at, order_at)

    def admittance(theta: NDArray[np.float64], s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        return _tree(net, s, make(theta))

    return _Part(names, units, design, list(order_at.values()), list(value_at.values()), admittance)


def _integer_form(net: Network, car: QuarterCar | None, base: int) -> _Part:
    plain = [e for e in net.elements() if not isinstance(e, (FracCapacitor, FracInductor))]
    value_at = {e.name: base + i for i, e in enumerate(plain)}
    names = [e.name for e in plain]
    units = [_UNITS[type(e)] for e in plain]
    design = [element_value(e) for e in plain]
    rat_names, rat_values, where = _integer_parts(net, car, base + len(names))
    if not where:
        raise ParameterError("topology", str(net), "a fractional element to replace in the integer form")
    plain_leaf = _element_leaf(value_at, {})

    def admittance(theta: NDArray[np.float64], s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        inner = plain_leaf(theta)

        def leaf(e: Element, ss: NDArray[np.complex128]) -> NDArray[np.complex128]:
            if e.name not in where:
                return inner(e, ss)
            at, nn, nd = where[e.name]
            num = _poly(theta[at : at + nn], ss)
            den = _poly(theta[at + nn : at + nn + nd], ss, monic=True)
            out: NDArray[np.complex128] = num / den
            return out

        return _tree(net, s, leaf)

    values_at = list(value_at.values())
    return _Part(names + rat_names, units + ["-"] * len(rat_names), design + rat_values, [], values_at, admittance)


def strut_model(
    form: str,
    car: QuarterCar | None,
    *,
    topology: Network | None = None,
    mechanics: bool = True,
) -> StrutModel:
    """The model of ``form`` for ``car``'s strut (design values and ``Ke``, ``Rm`` from it).

    Parameters
    ----------
    form : str
        ``coefficients``, ``elements`` or ``integer`` (see the module notes).
    car : QuarterCar or None
        The design. Without one (or without an inerter) the paper's values start the fit and
        ``Ke`` is the default.
    topology : Network, optional
        The network's topology and start values (default: ``car``'s own element tree).
    mechanics : bool
        ``True`` for the strut ``Z(s)``, ``False`` for the network ``Y(s)`` alone.

    Raises
    ------
    ParameterError
        For an unknown form, ``elements`` / ``integer`` without a topology, ``passive`` with a
        topology or without mechanics (it has no network to fit alone).

    Examples
    --------
    >>> from fosusp_core.quarter_car import passive_reference
    >>> m = strut_model("passive", passive_reference())
    >>> m.names, m.design.tolist(), m.Ke
    (('k', 'c', 'b'), [49000.0, 2900.0, 0.0], 0.0)
    """
    from fosusp_core.inerter import DEFAULT_KE

    if form not in FORMS:
        raise ParameterError("model form", form, "one of " + ", ".join(FORMS))
    if form == "passive":
        return _passive_model(car, topology=topology, mechanics=mechanics)
    inerter = car.inerter if car is not None else None
    ke = inerter.Ke if inerter is not None else DEFAULT_KE
    rm = inerter.Rm if inerter is not None else 0.0
    names: list[str] = []
    units: list[str] = []
    design: list[float] = []
    if mechanics:
        mech = (car.k, car.c, inerter.b if inerter is not None else 0.0) if car is not None else (5e4, 1e3, 10.0)
        names, units, design = [n for n, _ in _MECH], [u for _, u in _MECH], list(mech)
    part = _network_part(form, car, topology, base=len(names))
    names += part.names
    units += part.units
    design += part.design

    d = np.asarray(design, dtype=float)
    lower = np.zeros(d.size)
    upper = np.full(d.size, np.inf)
    for i in part.orders_at:
        lower[i], upper[i] = _ORDER_BOUNDS
    above = np.zeros(d.size, dtype=bool)
    above[part.values_at] = True
    return StrutModel(
        form, tuple(names), tuple(units), d, lower, upper, above, mechanics, float(ke), float(rm), part.admittance
    )


def _network_part(form: str, car: QuarterCar | None, topology: Network | None, *, base: int) -> _Part:
    """The network's parameters of ``form`` after ``base`` mechanical ones, and its admittance."""
    if form == "coefficients":
        values = _coefficient_design(car)

        def admittance(theta: NDArray[np.float64], s: NDArray[np.complex128]) -> NDArray[np.complex128]:
            return _coefficient_admittance(theta, s, base)

        return _Part(
            names=[*_COEFS, "alpha", "beta"],
            units=["-"] * 9,
            design=[values[n] for n in (*_COEFS, "alpha", "beta")],
            orders_at=[base + 7, base + 8],
            values_at=[],
            admittance=admittance,
        )
    net = topology if topology is not None else design_network(car)
    if net is None:
        raise ParameterError("topology", None, f"a network topology for the {form} form (--topology)")
    elements = list(net.elements())
    if len({e.name for e in elements}) != len(elements):
        raise ParameterError("topology", str(net), "element names used once")
    return _element_form(net, base) if form == "elements" else _integer_form(net, car, base)


def _passive_model(car: QuarterCar | None, *, topology: Network | None, mechanics: bool) -> StrutModel:
    """``k / s + c + b s`` with no network (``Y = 0``, ``Ke = 0``): a strut without an inerter."""
    if topology is not None:
        raise ParameterError("topology", str(topology), "none for the passive form (a strut without a network)")
    if not mechanics:
        raise ParameterError("model", "network", "the strut (mechanics) for the passive form: it has no network")
    mech = (car.k, car.c, car.inerter.b if car.inerter is not None else 0.0) if car is not None else (5e4, 1e3, 0.0)
    d = np.asarray(mech, dtype=float)

    def admittance(theta: NDArray[np.float64], s: NDArray[np.complex128]) -> NDArray[np.complex128]:
        return np.zeros(s.shape, dtype=complex)

    names, units = tuple(n for n, _ in _MECH), tuple(u for _, u in _MECH)
    lower, upper, above = np.zeros(3), np.full(3, np.inf), np.zeros(3, dtype=bool)
    return StrutModel("passive", names, units, d, lower, upper, above, True, 0.0, 0.0, admittance)


def emulated_port_factor(
    car: QuarterCar,
    fs: float,
    *,
    delay: float = 0.0,
    drive_bandwidth: float = 0.0,
    cells: int | None = None,
    band: tuple[float, float] | None = None,
) -> Callable[[NDArray[np.float64]], NDArray[np.complex128]]:
    """``f [Hz] -> L(jw)``: what an emulated loop makes of the network's force, over the network itself.

    The circuit model steps the network discretised with a zero-order hold on the sampled
    velocity, and the drive holds its current over the next sample (:mod:`fosusp_core.hil`):
    the body acceleration read at ``t_k`` carries the force held over ``[k-1, k)``, so the
    strut force ``-ms a`` of the record holds the network's answer one sample late. Per
    velocity that is ``Kf Yd(e^(jwT)) e^(-jwT)`` (``Yd`` the discrete network, velocity to
    current), and a drive ``delay`` [s] and current loop of ``drive_bandwidth`` [Hz] add
    ``e^(-jw delay) / (1 + jw / wc)``. Divided by ``Ke Yt(jw)`` of the same realisation this
    is close to one sample's delay and nearly the same for any network near the design, so a
    fit can hold it.
    """
    from fosusp_core.hil import circuit_model
    from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS, approximation_for

    inerter = car.inerter
    c = cells if cells is not None else DEFAULT_CELLS
    bd = band if band is not None else DEFAULT_BAND
    circ = circuit_model(car, fs, cells=c, band=bd)
    el = inerter.electrical_impedance(approximation_for(car, c, bd)) if inerter is not None else None

    def factor(f_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        w = 2 * np.pi * np.asarray(f_hz, dtype=float)
        if el is None:
            return np.ones(w.shape, dtype=complex)
        zinv = np.exp(-1j * w / fs)
        # Yd(z) = C (zI - A)^-1 B + D, per velocity [A s/m].
        eye = np.eye(circ.n_states)
        yd = np.array([circ.C @ np.linalg.solve(eye / zi - circ.Ad, circ.Bd) + circ.D for zi in zinv], dtype=complex)
        lag = 1.0 / (1.0 + 1j * w / (2 * np.pi * drive_bandwidth)) if drive_bandwidth > 0 else 1.0
        out: NDArray[np.complex128] = circ.Kf * yd * zinv / el(1j * w) * np.exp(-1j * w * delay) * lag
        return out

    return factor
