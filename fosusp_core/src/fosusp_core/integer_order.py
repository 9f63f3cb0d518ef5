"""Fractional networks as integer-order passive networks: approximate, synthesise, substitute.

Each fractional element of a network is approximated by an integer-order admittance
(:mod:`fosusp_core.oustaloup`, the paper's Eq. 7/8 by default), that admittance is synthesised
(:func:`fosusp_core.synthesis.synthesize`), and the chosen sub-network replaces the element in
the topology. Every sub-network, and the result against the approximated network, is checked
over the approximation band ``[wb, wh]``: for the paper's Eq. 7/8 (the defaults) that is
:data:`~fosusp_core.synthesis.VERIFY_BAND`.

Examples
--------
>>> from fosusp_core.networks import paper_network
>>> io = integer_order_network(paper_network())
>>> [er.chosen.name for er in io.elements]
['Foster I (RC)', 'Foster I (RL)']
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import NotPositiveRealError, ParameterError, RealisationError
from fosusp_core.fotf import FOTF, from_rational
from fosusp_core.networks import (
    Element,
    FracCapacitor,
    FracInductor,
    Network,
    Parallel,
    Series,
    admittance_at,
    is_fractional,
    replace_elements,
)
from fosusp_core.oustaloup import OustaloupApprox, approximate
from fosusp_core.polynomials import value
from fosusp_core.synthesis import VERIFY_RTOL, Realisation, Synthesis, band_text, check_grid, check_points, synthesize

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "ElementRealisation",
    "IntegerOrderNetwork",
    "approximate_element",
    "integer_order_network",
]


@dataclass(frozen=True, eq=False)
class ElementRealisation:
    """A fractional element, its integer-order approximation and the passive networks for it.

    Attributes
    ----------
    element : Element
        The fractional capacitor or inductor.
    approximation : OustaloupApprox
        Of ``s**order`` (capacitor) or ``s**-order`` (inductor).
    num, den : ndarray
        The approximated admittance of the element [S], highest power first.
    realisations : Synthesis
        Every verified network for that admittance.
    chosen : Realisation
        The one substituted into the topology.
    """

    element: Element
    approximation: OustaloupApprox
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    realisations: Synthesis
    chosen: Realisation

    def admittance(self) -> FOTF:
        """The approximated admittance [S] as an FOTF."""
        return from_rational(self.num, self.den)


@dataclass(frozen=True, eq=False)
class IntegerOrderNetwork:
    """A fractional network turned into an integer-order passive network.

    Attributes
    ----------
    fractional : Network
        The original network.
    elements : tuple of ElementRealisation
        One per fractional element, in the order of the tree; the elements of each of its
        realisations are named as in ``network`` (``<element>.<R1|C1|...>``).
    network : Network
        The topology with every fractional element replaced by its chosen sub-network; the
        sub-network's elements are named ``<element>.<R1|C1|...>``.
    max_rel_error : float
        Largest relative difference between ``network``'s admittance and the approximated
        admittance (fractional elements replaced by their approximations) over :attr:`verify_band`.
    verify_band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] of that check and of every element's synthesis: the
        approximation band.
    """

    fractional: Network
    elements: tuple[ElementRealisation, ...]
    network: Network
    max_rel_error: float
    verify_band: tuple[float, float]

    def approximated_admittance(self, w: ArrayLike) -> NDArray[np.complex128]:
        """Admittance [S] of the topology with each fractional element's approximated admittance, at ``w`` [rad/s]."""
        w_arr = np.atleast_1d(np.asarray(w, dtype=float))
        return _approximated(self.fractional, {er.element.name: er for er in self.elements}, w_arr)

    def approximated(self) -> FOTF:
        """The same as an FOTF (rational), for transfer-function work."""
        table = {er.element.name: er for er in self.elements}

        def leaf(e: Element) -> FOTF:
            if e.name in table:
                return table[e.name].admittance()
            return e.admittance()

        return _fotf_admittance(self.fractional, leaf)


def _fotf_admittance(net: Network, leaf: Callable[[Element], FOTF]) -> FOTF:
    if isinstance(net, Element):
        return leaf(net)
    if isinstance(net, Series):
        z = _fotf_admittance(net.parts[0], leaf).inv()
        for p in net.parts[1:]:
            z = z + _fotf_admittance(p, leaf).inv()
        return z.inv()
    if isinstance(net, Parallel):
        y = _fotf_admittance(net.parts[0], leaf)
        for p in net.parts[1:]:
            y = y + _fotf_admittance(p, leaf)
        return y
    raise ParameterError("network node", type(net).__name__, "an element or a series/parallel connection")


def approximate_element(
    element: Element,
    *,
    method: str = "oustaloup",
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 2,
    b: float = 10.0,
    d: float = 9.0,
    prefer: str | None = None,
) -> ElementRealisation:
    """Approximate one fractional element and synthesise its admittance.

    Parameters
    ----------
    element : FracCapacitor or FracInductor
        Admittance ``C s^a`` or ``1 / (L s^b)``.
    method, wb, wh, cells, b, d
        See :func:`fosusp_core.oustaloup.approximate`; the defaults are the paper's Eq. 7/8
        (Oustaloup, 2 cells, [1e-3, 1e3] rad/s). Every realisation is checked over ``[wb, wh]``.
    prefer : str, optional
        Name (or name prefix) of the realisation to choose, e.g. ``"Cauer I"``; default the first
        of :func:`synthesize` (fewest elements, Foster first).

    Returns
    -------
    ElementRealisation

    Raises
    ------
    ParameterError
        If ``element`` is not fractional, or ``prefer`` matches no realisation.
    NotPositiveRealError
        If the approximation is not PR (orders above 1 are not passive).

    Examples
    --------
    >>> er = approximate_element(FracCapacitor(0.08, 0.82, "Ca"))
    >>> np.round(er.num, 2).tolist()
    [23.07, 43.01, 0.08]
    """
    if isinstance(element, FracCapacitor):
        ap = approximate(element.order, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d)
        scale = element.C
    elif isinstance(element, FracInductor):
        ap = approximate(-element.order, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d)
        scale = 1.0 / element.L
    else:
        raise ParameterError("element to approximate", element.name, "a fractional capacitor or inductor")
    num, den = ap.tf(whole=True)
    num = scale * num / den[0]
    den = den / den[0]
    try:
        rs = synthesize(num, den, kind="admittance", band=ap.band)
    except NotPositiveRealError as err:
        msg = f"the approximation of {element.value_str()} is not passive: {err}"
        raise NotPositiveRealError(msg) from err
    return ElementRealisation(element, ap, num, den, rs, rs.pick(prefer))


def _prefixed(network: Network, prefix: str) -> Network:
    def leaf(e: Element) -> Network:
        renamed: Element = replace(e, name=f"{prefix}.{e.name}")  # type: ignore[type-var]
        return renamed

    return replace_elements(network, leaf)


def _in_topology(er: ElementRealisation) -> ElementRealisation:
    """``er`` with every realisation's elements named as in the substituted topology (``Ca.R1``).

    The sub-networks come named ``R1``, ``C1``, ...; inside a topology that has its own ``R1``
    (the paper's network) the bare names would read as the input's elements.
    """
    prefix = er.element.name
    renamed = tuple(replace(r, network=_prefixed(r.network, prefix)) for r in er.realisations)
    chosen = renamed[er.realisations.realisations.index(er.chosen)]
    return replace(er, realisations=replace(er.realisations, realisations=renamed), chosen=chosen)


def integer_order_network(
    network: Network,
    *,
    method: str = "oustaloup",
    wb: float = 1e-3,
    wh: float = 1e3,
    cells: int = 2,
    b: float = 10.0,
    d: float = 9.0,
    prefer: str | None = None,
) -> IntegerOrderNetwork:
    """Replace every fractional element by the passive network of its approximation.

    Each fractional element is approximated (:func:`approximate_element`), its admittance
    synthesised, and the chosen sub-network substituted into the topology. The result is
    checked against the approximated network over the approximation band ``[wb, wh]``, at
    :func:`~fosusp_core.synthesis.check_points` frequencies.

    Parameters
    ----------
    network : Network
        E.g. :func:`fosusp_core.networks.paper_network`.
    method, wb, wh, cells, b, d, prefer
        See :func:`approximate_element`.

    Returns
    -------
    IntegerOrderNetwork

    Raises
    ------
    ParameterError
        If ``network`` has no fractional element.
    RealisationError
        If the substituted network differs from the approximated one by more than
        :data:`VERIFY_RTOL` over ``[wb, wh]``.

    Examples
    --------
    >>> from fosusp_core.networks import paper_network
    >>> io = integer_order_network(paper_network())
    >>> io.max_rel_error < 1e-6, sum(1 for _ in io.network.elements())
    (True, 13)
    """
    if not is_fractional(network):
        raise ParameterError("network", str(network), "a network with at least one fractional element")
    ers = tuple(
        _in_topology(approximate_element(e, method=method, wb=wb, wh=wh, cells=cells, b=b, d=d, prefer=prefer))
        for e in network.elements()
        if isinstance(e, (FracCapacitor, FracInductor))
    )
    subs = {er.element.name: er.chosen.network for er in ers}
    names = [e.name for e in network.elements()]
    if len(set(names)) != len(names):
        raise ParameterError("element names", names, "distinct names (they key the substitution)")
    io_net = replace_elements(network, subs)
    band = (float(wb), float(wh))
    w = check_grid(band, check_points(band))
    approx_y = _approximated(network, {er.element.name: er for er in ers}, w)
    got = admittance_at(io_net, 1j * w)
    err = float(np.max(np.abs(got - approx_y) / np.abs(approx_y)))
    if not err <= VERIFY_RTOL:
        msg = (
            f"integer-order network {io_net} differs from the approximated network by {err:.3g} (relative) "
            f"over {band_text(band)}"
        )
        raise RealisationError(msg)
    return IntegerOrderNetwork(network, ers, io_net, err, verify_band=band)


def _approximated(
    network: Network, table: dict[str, ElementRealisation], w: NDArray[np.float64]
) -> NDArray[np.complex128]:
    """Admittance of ``network`` with each fractional element replaced by its approximated admittance."""
    s = 1j * w

    def imp(net: Network) -> NDArray[np.complex128]:
        if isinstance(net, Element):
            if net.name in table:
                er = table[net.name]
                out: NDArray[np.complex128] = 1.0 / value(er.num, er.den, s)
                return out
            return 1.0 / admittance_at(net, s)
        if isinstance(net, Series):
            total: NDArray[np.complex128] = np.sum([imp(p) for p in net.parts], axis=0)
            return total
        if isinstance(net, Parallel):
            par: NDArray[np.complex128] = 1.0 / np.sum([1.0 / imp(p) for p in net.parts], axis=0)
            return par
        raise ParameterError("network node", type(net).__name__, "an element or a series/parallel connection")

    y: NDArray[np.complex128] = 1.0 / imp(network)
    return y
