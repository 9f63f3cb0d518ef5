"""Passive network synthesis of integer-order immittances.

A rational admittance or impedance is realised by a two-terminal network of positive
resistors, capacitors and inductors only if it is positive real (PR,
:mod:`fosusp_core.positive_real`). This module synthesises the networks (:func:`synthesize`,
:func:`bott_duffin`) from the procedures of :mod:`fosusp_core.synthesis_procedures`, picked by
the class of the target (for a biquadratic, the quantities of Jiang & Smith (2011),
:mod:`fosusp_core.jiang_smith`). Every network returned has been checked against its target
(:func:`require_realises`) over a band the caller gives: default :data:`VERIFY_BAND`;
``fosusp synthesize`` passes its ``--wb/--wh`` band. Rounding to E-series values is
:mod:`fosusp_core.rounded_networks`; fractional networks are turned into integer-order ones by
:mod:`fosusp_core.integer_order`.

Networks
--------
Each base procedure realises the impedance ``Z`` directly; its quartet mates come from the
transforms of :mod:`fosusp_core.networks`: the dual (realises ``1/Z`` of the base target) and the
frequency inverse (``Z(1/s)``).

- ``Foster I``, ``Foster II``, ``Cauer I``, ``Cauer II``: RC impedances (RL by frequency
  inversion) of any degree; for a biquadratic, three resistors and two reactive elements.
- ``JS-A``: ``R1 + (C∥R2∥(R3 + L))`` and ``JS-B``: ``R1 + (C∥(R2 + (R3∥L)))``: remove
  ``R1 = Z(inf)``, then the capacitor of the pole at infinity of ``1/(Z - R1)``, then the
  first-order RL remainder; realisable iff ``Kc >= 0``, ``W >= 1``, ``lambda_Z >= 0``.
- ``paper``: ``(C∥R3) + (R1∥(R2 + L))``, the topology of docs/PHYSICS.md §3.2, eq. (10) with integer-order
  elements: partial fractions of ``Z`` with one positive and one negative residue.
- ``Bott-Duffin``: any PR function. Poles and zeros on the imaginary axis are removed (Foster
  preamble), then the minimum of ``Re Z`` or ``Re Y`` as a resistor; a minimum function left
  with ``Z(j w0) = j X`` is split by Richards' theorem,
  ``Z = [Z(k) R(s) ∥ C] + [Z(k)/R(s) ∥ L]`` with ``Z(k)/k = X/w0``, ``C = 1/(k Z(k))``,
  ``L = Z(k)/k``, and ``R(s) = (k Z(s) - s Z(k)) / (k Z(k) - s Z(s))``.

An element whose value comes out zero or infinite (a boundary case such as ``lambda_Z = 0``)
is shorted or opened, which gives the reduced-element variants (four elements, or three for a
first-order function).


Examples
--------
>>> from fosusp_core.synthesis import synthesize
>>> best = synthesize([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])[0]   # paper Eq. 7
>>> best.name, best.resistors, best.reactive
('Foster I (RC)', 3, 2)
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import ParameterError, RealisationError
from fosusp_core.jiang_smith import JiangSmithQuantities, jiang_smith
from fosusp_core.networks import (
    Element,
    FracCapacitor,
    FracInductor,
    Network,
    Parallel,
    Resistor,
    Series,
    admittance_at,
    element_value,
    frequency_inverse,
    impedance_at,
    renumbered,
)
from fosusp_core.polynomials import cancel, coefficients, poly_str, reverse, value
from fosusp_core.positive_real import check_kind, require_positive_real
from fosusp_core.synthesis_procedures import (
    Node,
    NotRealisable,
    Sentinel,
    StepCounter,
    cauer1_rc,
    cauer2_rc,
    dual_node,
    foster1_rc,
    foster2_rc,
    interlaced_type,
    js_a,
    js_b,
    paper_topology,
    realise_general,
)

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "Kind",
    "VERIFY_BAND",
    "VERIFY_RTOL",
    "POINTS_PER_DECADE",
    "MIN_POINTS",
    "Realisation",
    "Synthesis",
    "synthesize",
    "bott_duffin",
    "verify",
    "require_realises",
    "check_grid",
    "check_points",
    "network_key",
    "band_text",
]

Kind = Literal["admittance", "impedance"]
VERIFY_BAND: tuple[float, float] = (1e-3, 1e3)
"""Default band [rad/s] over which a realisation is checked against its target: the paper's
approximation band (Eq. 7/8), for callers that give none."""
POINTS_PER_DECADE = 40
"""Check frequencies per decade of a verification band: the density of the 241 points over the
six decades of :data:`VERIFY_BAND`."""
MIN_POINTS = 241
"""Fewest check frequencies over any band."""
VERIFY_RTOL = 1e-6
"""Largest relative difference between a realisation's immittance and its target."""


@dataclass(frozen=True, eq=False)
class Realisation:
    """One verified network for a target immittance.

    Attributes
    ----------
    name : str
        E.g. ``"Foster I (RC)"``, ``"JS-A dual"``, ``"Bott-Duffin"``.
    family : str
        The class it belongs to (``"Kc <= 0"``, ``"Kc >= 0"``, ``"paper topology"``, ``"general"``).
    condition : str
        The realisability condition of this network.
    network : Network
        Elements named ``R1.., C1.., L1..``.
    kind : str
        ``"admittance"`` or ``"impedance"``: what the target is.
    num, den : ndarray
        The target's coefficients, highest power first.
    max_rel_error : float
        Largest ``|F_net - F| / |F|`` over :attr:`verify_band`.
    verify_band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] the network was checked over.
    """

    name: str
    family: str
    condition: str
    network: Network
    kind: str
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    max_rel_error: float
    verify_band: tuple[float, float]

    @property
    def topology(self) -> str:
        """The network's topology (``+`` series, ``∥`` parallel)."""
        return str(self.network)

    @property
    def element_count(self) -> int:
        """Number of elements."""
        return sum(1 for _ in self.network.elements())

    @property
    def resistors(self) -> int:
        """Number of resistors."""
        return sum(1 for e in self.network.elements() if isinstance(e, Resistor))

    @property
    def reactive(self) -> int:
        """Number of capacitors and inductors."""
        return self.element_count - self.resistors

    def values(self) -> dict[str, float]:
        """Element name -> value [ohm, F or H]."""
        return {e.name: element_value(e) for e in self.network.elements()}

    def describe(self) -> str:
        """Name, topology, element values and verification, one element per line."""
        lines = [
            f"{self.name}: {self.topology}  ({self.resistors} R + {self.reactive} reactive; {self.condition})",
        ]
        lines += [f"    {e.value_str()}" for e in self.network.elements()]
        lines.append(f"    verified: max relative error {self.max_rel_error:.2e} over {band_text(self.verify_band)}")
        return "\n".join(lines)


def band_text(band: tuple[float, float]) -> str:
    """``"0.001..1000 rad/s"``: a band as the reports print it."""
    return f"{band[0]:g}..{band[1]:g} rad/s"


def _check_band(band: tuple[float, float]) -> tuple[float, float]:
    lo, hi = (float(band[0]), float(band[1]))
    if not (0.0 < lo < hi and math.isfinite(hi)):
        raise ParameterError("verification band", band, "(w_lo, w_hi) [rad/s] with 0 < w_lo < w_hi, both finite")
    return lo, hi


def check_points(band: tuple[float, float]) -> int:
    """Number of check frequencies over ``band``: :data:`POINTS_PER_DECADE`, at least :data:`MIN_POINTS`.

    A wide band gets as dense a grid as the default one (241 over :data:`VERIFY_BAND`, which
    this returns for it): 721 points over 1e-9..1e9 rad/s. A narrower band keeps 241.

    Raises
    ------
    ParameterError
        If ``band`` is not ``0 < w_lo < w_hi``, both finite.

    Examples
    --------
    >>> check_points(VERIFY_BAND), check_points((1e-9, 1e9)), check_points((1.0, 10.0))
    (241, 721, 241)
    """
    lo, hi = _check_band(band)
    decades = math.log10(hi) - math.log10(lo)
    return max(MIN_POINTS, 1 + math.ceil(round(POINTS_PER_DECADE * decades, 9)))


def check_grid(band: tuple[float, float], points: int) -> NDArray[np.float64]:
    """Log-spaced check frequencies [rad/s]; the inner ones are moved off round numbers.

    A lossless sub-network (series LC, parallel LC tank) evaluated exactly at its resonance
    gives 0 * inf; round numbers such as 1 rad/s are where synthesised resonances fall.

    Raises
    ------
    ParameterError
        If ``band`` is not ``0 < w_lo < w_hi``, both finite.
    """
    _check_band(band)
    x = np.linspace(math.log10(band[0]), math.log10(band[1]), points)
    x[1:-1] += 1e-3 * (math.sqrt(2.0) - 1.0) * (x[1] - x[0])
    out: NDArray[np.float64] = 10.0**x
    return out


def verify(
    network: Network,
    num: ArrayLike,
    den: ArrayLike,
    *,
    kind: str = "admittance",
    band: tuple[float, float] = VERIFY_BAND,
    points: int | None = None,
) -> float:
    """Largest relative difference between ``network``'s immittance and ``num/den`` over ``band``.

    Parameters
    ----------
    network : Network
        Integer-order elements only.
    num, den : array_like
        Target coefficients, highest power first.
    kind : {"admittance", "impedance"}
        Compare the network's admittance or impedance.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s], log-spaced ``points``.
    points : int, optional
        Number of check frequencies; default :func:`check_points` of ``band``.

    Returns
    -------
    float
        ``max |F_net(jw) - F(jw)| / |F(jw)|``.

    Raises
    ------
    RealisationError
        If an element value is not positive and finite or the network holds a fractional element.
    ParameterError
        For a bad ``kind`` or ``band``.
    """
    check_kind(kind)
    for e in network.elements():
        v = element_value(e)
        if not (math.isfinite(v) and v > 0) or isinstance(e, (FracCapacitor, FracInductor)):
            raise RealisationError(f"element {e.value_str()} is not a positive, finite R, L or C")
    w = check_grid(band, check_points(band) if points is None else points)
    s = 1j * w
    got = admittance_at(network, s) if kind == "admittance" else impedance_at(network, s)
    n, d = coefficients(num, den)
    want = value(n, d, s)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        err = np.abs(got - want) / np.abs(want)
    if not np.all(np.isfinite(err)):
        return math.inf
    return float(np.max(err))


if TYPE_CHECKING:
    _Procedure = Callable[[NDArray[np.float64], NDArray[np.float64]], Node]
_Orientation = Literal["base", "inverse", "dual", "dual-inverse"]


def _oriented(
    proc: _Procedure, orientation: _Orientation, z_num: NDArray[np.float64], z_den: NDArray[np.float64]
) -> Node:
    """Apply ``proc`` to the target its quartet mate needs and transform the network back."""
    if orientation == "base":
        return proc(z_num, z_den)
    if orientation == "inverse":
        n, d = reverse(z_num, z_den)
        node = proc(n, d)
        return node if isinstance(node, Sentinel) else frequency_inverse(node)
    if orientation == "dual":
        return dual_node(proc(z_den, z_num))
    n, d = reverse(z_den, z_num)
    node = proc(n, d)
    return dual_node(node if isinstance(node, Sentinel) else frequency_inverse(node))


_JS_CONDITIONS: dict[str, str] = {
    "base": "Kc >= 0, W >= 1, lambda_Z >= 0",
    "dual-inverse": "Kc >= 0, W >= 1, lambda_Y >= 0",
    "inverse": "Kc >= 0, W <= 1, lambda_Z >= 0",
    "dual": "Kc >= 0, W <= 1, lambda_Y >= 0",
}
_ORIENTATIONS: tuple[_Orientation, ...] = ("base", "dual-inverse", "inverse", "dual")


def _candidates(
    z_num: NDArray[np.float64], z_den: NDArray[np.float64]
) -> list[tuple[str, str, str, Callable[[], Node]]]:
    """(name, family, condition, builder) for every procedure that applies to the impedance."""
    out: list[tuple[str, str, str, Callable[[], Node]]] = []
    kind = interlaced_type(z_num, z_den)
    biquad = z_num.size == 3 and z_den.size == 3 and bool(np.all(z_num > 0) and np.all(z_den > 0))
    if kind is not None:
        tag = "RC" if kind == "rc" else "RL"
        w = "W >= 1" if kind == "rc" else "W <= 1"
        cond = f"Kc <= 0, {w}" if biquad else f"{tag} impedance (real interlaced poles and zeros)"
        orient: _Orientation = "base" if kind == "rc" else "inverse"
        for name, proc in (
            ("Foster I", foster1_rc),
            ("Foster II", foster2_rc),
            ("Cauer I", cauer1_rc),
            ("Cauer II", cauer2_rc),
        ):
            out.append((f"{name} ({tag})", "Kc <= 0", cond, _bind(proc, orient, z_num, z_den)))
    if biquad:
        for label, proc in (("JS-A", js_a), ("JS-B", js_b)):
            for o in _ORIENTATIONS:
                name = label if o == "base" else f"{label} {o}"
                out.append((name, "Kc >= 0", _JS_CONDITIONS[o], _bind(proc, o, z_num, z_den)))
        for o in _ORIENTATIONS:
            name = "paper" if o == "base" else f"paper {o}"
            cond = "real poles of the target's quartet form, residues of opposite sign"
            out.append((name, "paper topology", cond, _bind(paper_topology, o, z_num, z_den)))
    return out


def _bind(proc: _Procedure, o: _Orientation, n: NDArray[np.float64], d: NDArray[np.float64]) -> Callable[[], Node]:
    def build() -> Node:
        return _oriented(proc, o, n, d)

    return build


def _target(
    num: ArrayLike, den: ArrayLike, kind: str
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Validated target, PR-checked: (num, den) as given, and the reduced impedance (z_num, z_den)."""
    check_kind(kind)
    n, d = coefficients(num, den)
    require_positive_real(n, d, kind=kind)
    rn, rd = cancel(n, d)
    z_num, z_den = (rd, rn) if kind == "admittance" else (rn, rd)
    return n, d, z_num, z_den


def require_realises(
    network: Network,
    num: ArrayLike,
    den: ArrayLike,
    *,
    kind: str = "admittance",
    band: tuple[float, float] = VERIFY_BAND,
    name: str = "network",
) -> float:
    """The check every returned realisation passed: :func:`verify` within :data:`VERIFY_RTOL` over ``band``.

    Parameters
    ----------
    network : Network
        Integer-order elements only.
    num, den : array_like
        Target coefficients, highest power first.
    kind : {"admittance", "impedance"}
        What the target is.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s], :func:`check_points` of it.
    name : str
        What the error message calls the network (e.g. ``"Foster I (RC)"``).

    Returns
    -------
    float
        The largest relative error, at most :data:`VERIFY_RTOL`.

    Raises
    ------
    RealisationError
        If the error is larger, naming the band; or as :func:`verify`.

    Examples
    --------
    >>> from fosusp_core.networks import Capacitor, Parallel, Resistor
    >>> net = Parallel((Resistor(1.0, "R1"), Capacitor(1e-10, "C1")))   # 1 S, up to 1e-7 at 1e3 rad/s
    >>> require_realises(net, [1.0], [1.0]) < VERIFY_RTOL
    True
    """
    err = verify(network, num, den, kind=kind, band=band)
    if not err <= VERIFY_RTOL:
        n, d = coefficients(num, den)
        msg = (
            f"{name} realisation {network.describe()} of {kind} ({poly_str(n)}) / ({poly_str(d)}) "
            f"differs from its target by {err:.3g} (relative) over {band_text(band)}, more than {VERIFY_RTOL:g}"
        )
        raise RealisationError(msg)
    return err


def _finish(
    name: str,
    family: str,
    condition: str,
    node: Node,
    kind: str,
    n: NDArray[np.float64],
    d: NDArray[np.float64],
    band: tuple[float, float],
) -> Realisation:
    if isinstance(node, Sentinel):
        raise NotRealisable(f"the network reduces to a {node.name.lower()} circuit")
    net = renumbered(node)
    err = require_realises(net, n, d, kind=kind, band=band, name=name)
    return Realisation(name, family, condition, net, kind, n, d, err, verify_band=band)


def bott_duffin(
    num: ArrayLike, den: ArrayLike, *, kind: str = "admittance", band: tuple[float, float] = VERIFY_BAND
) -> Realisation:
    """Realise any PR function by the general procedure (Foster preamble, resistance removal, Bott-Duffin).

    Parameters
    ----------
    num, den : array_like
        Coefficients, highest power first.
    kind : {"admittance", "impedance"}
        What the target is.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] the network is checked over (:func:`require_realises`).

    Returns
    -------
    Realisation
        Named ``"Bott-Duffin"`` if a Bott-Duffin step was needed (a non-regular function), else
        ``"general (no Bott-Duffin step)"``.

    Raises
    ------
    NotPositiveRealError
        If the target is not PR (no network is built).
    ParameterError
        For malformed coefficients, kind or band.
    RealisationError
        If the network fails its verification.

    Examples
    --------
    >>> r = bott_duffin([1.0, 1.0, 4.0], [1.0, 1.0, 1.0], kind="impedance")   # not regular
    >>> r.name, r.reactive
    ('Bott-Duffin', 6)
    """
    n, d, z_num, z_den = _target(num, den, kind)
    return _bott_duffin(n, d, z_num, z_den, kind, _check_band(band))


def _bott_duffin(
    n: NDArray[np.float64],
    d: NDArray[np.float64],
    z_num: NDArray[np.float64],
    z_den: NDArray[np.float64],
    kind: str,
    band: tuple[float, float],
) -> Realisation:
    count = StepCounter()
    try:
        node = realise_general(z_num, z_den, count)
        name = "Bott-Duffin" if count.bott_duffin_steps else "general (no Bott-Duffin step)"
        return _finish(name, "general", "any positive-real function", node, kind, n, d, band)
    except NotRealisable as err:
        msg = f"general synthesis of the PR {kind} ({poly_str(n)}) / ({poly_str(d)}) failed: {err}"
        raise RealisationError(msg) from err


@dataclass(frozen=True, eq=False)
class Synthesis:
    """Every verified realisation of one target, and the candidates that were refused.

    Iterating, indexing and ``len`` go over :attr:`realisations`.

    Attributes
    ----------
    kind : str
        ``"admittance"`` or ``"impedance"``.
    num, den : ndarray
        The target's coefficients, highest power first.
    realisations : tuple of Realisation
        Fewest elements first.
    rejected : tuple of (str, str)
        ``(name, reason)`` of every network whose conditions held but which failed its
        verification (ill-conditioned element values); never returned as a realisation.
    quantities : JiangSmithQuantities or None
        For a biquadratic with six positive coefficients.
    verify_band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] every network was checked over.
    """

    kind: str
    num: NDArray[np.float64]
    den: NDArray[np.float64]
    realisations: tuple[Realisation, ...]
    rejected: tuple[tuple[str, str], ...]
    quantities: JiangSmithQuantities | None
    verify_band: tuple[float, float]

    def __iter__(self) -> Iterator[Realisation]:
        return iter(self.realisations)

    def __getitem__(self, i: int) -> Realisation:
        return self.realisations[i]

    def __len__(self) -> int:
        return len(self.realisations)

    def pick(self, name: str | None = None) -> Realisation:
        """The realisation called ``name`` (or whose name starts with it); default the first.

        A network two procedures build is one realisation named ``"A = B"``: either name picks it.

        Raises
        ------
        ParameterError
            If no realisation matches.
        """
        if name is None:
            return self.realisations[0]
        names = [(r, r.name.split(" = ")) for r in self.realisations]  # "Foster I (RC) = Cauer II (RC)"
        picks = [r for r, ns in names if name in ns] or [r for r, ns in names if any(n.startswith(name) for n in ns)]
        if not picks:
            raise ParameterError("realisation", name, "one of " + ", ".join(r.name for r in self.realisations))
        return picks[0]


def network_key(network: Network) -> str:
    """What tells two networks apart: their connections and element values, not the order of
    their parts or their elements' names (``R1∥C1`` and ``C1∥R1`` are one network).

    Examples
    --------
    >>> from fosusp_core.networks import Capacitor, Parallel, Resistor
    >>> a = Parallel((Resistor(1.0, "R1"), Capacitor(2.0, "C1")))
    >>> b = Parallel((Capacitor(2.0, "Cx"), Resistor(1.0, "Rx")))
    >>> network_key(a) == network_key(b), network_key(a)
    (True, 'P(Capacitor=2,Resistor=1)')
    """
    if isinstance(network, (Series, Parallel)):
        return f"{type(network).__name__[0]}({','.join(sorted(network_key(p) for p in network.parts))})"
    assert isinstance(network, Element)
    return f"{type(network).__name__}={element_value(network):.9g}"


def _one_per_network(found: list[Realisation]) -> list[Realisation]:
    """One realisation per network (:func:`network_key`), in the order first found, named after
    every procedure that built it (``"Foster I (RC) = Cauer II (RC)"``)."""
    out: list[Realisation] = []
    at: dict[str, int] = {}
    for r in found:
        key = network_key(r.network)
        if key in at:
            first = out[at[key]]
            out[at[key]] = dataclasses.replace(first, name=f"{first.name} = {r.name}")
        else:
            at[key] = len(out)
            out.append(r)
    return out


def synthesize(
    num: ArrayLike,
    den: ArrayLike,
    *,
    kind: str = "admittance",
    general: bool = True,
    band: tuple[float, float] = VERIFY_BAND,
) -> Synthesis:
    """Every network this module knows that realises the PR immittance ``num/den``, each verified.

    Parameters
    ----------
    num, den : array_like
        Coefficients, highest power first (any degree; the five-element families need a
        biquadratic).
    kind : {"admittance", "impedance"}
        What the target is.
    general : bool
        Include the general (Bott-Duffin) realisation, which exists for every PR function.
    band : tuple of float
        ``(w_lo, w_hi)`` [rad/s] every network is checked over (:func:`require_realises`, with
        :func:`check_points` frequencies): the band the target is meant for, e.g. the band of
        the approximation it came from. Default :data:`VERIFY_BAND`.

    Returns
    -------
    Synthesis
        The realisations, fewest elements first, then in the order Foster, Cauer,
        Jiang-Smith quartets, paper topology, general; networks identical to an earlier one
        are left out.

    Raises
    ------
    NotPositiveRealError
        If the target is not PR, with the reason; no network is built.
    ParameterError
        For malformed coefficients, kind or band.
    RealisationError
        If no network passes its verification (relative error at most :data:`VERIFY_RTOL`
        over ``band``).

    Examples
    --------
    >>> rs = synthesize([0.0082, 5.43, 3.57], [1.0, 1.52, 0.0023])   # paper Eq. 8
    >>> [r.name for r in rs][:4]
    ['Foster I (RL)', 'Foster II (RL)', 'Cauer I (RL)', 'Cauer II (RL)']
    """
    n, d, z_num, z_den = _target(num, den, kind)
    band = _check_band(band)
    found: list[Realisation] = []
    rejected: list[tuple[str, str]] = []
    for name, family, cond, build in _candidates(z_num, z_den):
        try:
            found.append(_finish(name, family, cond, build(), kind, n, d, band))
        except NotRealisable:
            continue
        except RealisationError as err:
            rejected.append((name, str(err)))
    if general:
        try:
            found.append(_bott_duffin(n, d, z_num, z_den, kind, band))
        except RealisationError as err:
            rejected.append(("general", str(err)))
    out = _one_per_network(found)
    if not out:
        reasons = "; ".join(f"{name}: {why}" for name, why in rejected)
        raise RealisationError(
            f"no network for the {kind} ({poly_str(n)}) / ({poly_str(d)}) passed its check: {reasons}"
        )
    order = {r.name: i for i, r in enumerate(out)}
    out.sort(key=lambda r: (r.element_count, order[r.name]))
    try:
        q: JiangSmithQuantities | None = jiang_smith(n, d, kind=kind)
    except ParameterError:
        q = None
    return Synthesis(kind, n, d, tuple(out), tuple(rejected), q, verify_band=band)
