"""Jiang & Smith (2011) quantities of a biquadratic immittance: its class in their Table 2.

Canonical form and quantities
-----------------------------
A biquadratic impedance ``Z(s) = (a2 s^2 + a1 s + a0) / (b2 s^2 + b1 s + b0)`` with all six
coefficients > 0 is, after scaling frequency by ``Omega = (a0 b0 / (a2 b2))^(1/4)`` and impedance
by ``k``, the canonical form of Jiang & Smith::

    Z_c(s) = (s^2 + 2 U sqrt(W) s + W) / (W s^2 + 2 V sqrt(W) s + 1)

``U`` and ``V`` are the damping ratios of the zeros and the poles, ``W = w_zeros / w_poles`` the
ratio of their natural frequencies. Derived here (the network quartets of
:mod:`fosusp_core.synthesis` map ``W`` to ``1/W`` under duality and frequency inversion, and swap
``U`` and ``V`` under duality):

- ``Kc = (1 - W^2)^2 + 4 W (U W - V)(U - V W)``, the resultant of the canonical numerator and
  denominator. ``Kc <= 0`` exactly when poles and zeros are real and interlace, i.e. ``Z`` is an
  RC impedance (``W >= 1``) or an RL impedance (``W <= 1``).
- ``lambda_Z`` >= 0 exactly when ``min Re Z(jw)`` is attained at ``w = 0`` or ``w = inf``::

      lambda_Z = 4 V (U W - V) - (W^2 - 1)          (W >= 1)
      lambda_Z = 4 V W (U - V W) - (1 - W^2)        (W <= 1)

  and ``lambda_Y`` is the same for the admittance ``1/Z`` (``U <-> V``, ``W -> 1/W``).
  ``lambda_c = max(lambda_Z, lambda_Y) >= 0`` is regularity in Jiang & Smith's sense.

The conditions of the paper's Table 2 follow: ``Kc <= 0`` (W >= 1 or W <= 1) is realised by the
RC or RL Foster and Cauer networks, two reactive elements of one kind and three resistors;
``Kc >= 0, lambda_c >= 0`` (W >= 1 or W <= 1) by the quartets of five-element networks with one
capacitor and one inductor (:mod:`fosusp_core.synthesis_procedures`), each network with its own
sign condition on ``lambda_Z`` or ``lambda_Y``. A PR biquadratic with ``Kc > 0`` and ``lambda_c < 0`` is not
regular: no series-parallel network with two reactive elements realises it, and the general
Bott-Duffin procedure is used.

Examples
--------
>>> jiang_smith([23.07, 43.00, 0.08], [1.0, 537.54, 288.37]).table2_row   # paper Eq. 7
'Kc <= 0, W >= 1'
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError
from fosusp_core.polynomials import coefficients
from fosusp_core.positive_real import check_kind

if TYPE_CHECKING:
    from numpy.typing import ArrayLike

__all__ = [
    "JiangSmithQuantities",
    "jiang_smith",
]


@dataclass(frozen=True)
class JiangSmithQuantities:
    """Canonical-form quantities of a biquadratic impedance (see the module notes).

    Attributes
    ----------
    k : float
        Impedance scale: ``Z(s) = k W Z_c(s / Omega)`` [ohm].
    omega : float
        Frequency scale ``Omega`` [rad/s].
    U, V, W : float
        Damping ratios of the zeros and poles of ``Z``, and ``W = w_zeros / w_poles``.
    Kc : float
        Resultant of the canonical numerator and denominator (<= 0: RC or RL type).
    lambda_z, lambda_y, lambda_c : float
        Regularity margins of ``Z``, of ``Y = 1/Z``, and their maximum.
    """

    k: float
    omega: float
    U: float
    V: float
    W: float
    Kc: float
    lambda_z: float
    lambda_y: float
    lambda_c: float

    @property
    def regular(self) -> bool:
        """Jiang & Smith regular (``Kc <= 0`` or ``lambda_c >= 0``)."""
        return self.Kc <= 0 or self.lambda_c >= 0

    @property
    def table2_row(self) -> str:
        """The realisation condition row of the paper's Table 2 the function falls into."""
        w = "W >= 1" if self.W >= 1 else "W <= 1"
        if self.Kc <= 0:
            return f"Kc <= 0, {w}"
        if self.lambda_c >= 0:
            return f"Kc >= 0, {w}, lambda_c >= 0"
        return f"Kc >= 0, {w}, lambda_c < 0: not regular (Bott-Duffin)"

    def __str__(self) -> str:
        return (
            f"U = {self.U:.6g}, V = {self.V:.6g}, W = {self.W:.6g}, Kc = {self.Kc:.6g}, "
            f"lambda_Z = {self.lambda_z:.6g}, lambda_Y = {self.lambda_y:.6g} -> {self.table2_row}"
        )


def _lambda(U: float, V: float, W: float) -> float:
    if W >= 1:
        return 4 * V * (U * W - V) - (W * W - 1)
    return 4 * V * W * (U - V * W) - (1 - W * W)


def jiang_smith(num: ArrayLike, den: ArrayLike, *, kind: str = "admittance") -> JiangSmithQuantities:
    """Jiang & Smith quantities of a biquadratic, taken for its impedance ``Z`` (``1/Y`` for admittances).

    Parameters
    ----------
    num, den : array_like
        Three coefficients each, highest power first, all > 0.
    kind : {"admittance", "impedance"}
        What ``num/den`` is.

    Returns
    -------
    JiangSmithQuantities
        ``U, V, W, Kc, lambda_Z, lambda_Y, lambda_c`` and the Table 2 row.

    Raises
    ------
    ParameterError
        Unless both polynomials are quadratics with positive coefficients (the canonical form
        needs all six; degenerate biquadratics are synthesised without it).

    Examples
    --------
    >>> q = jiang_smith([23.07, 43.00, 0.08], [1.0, 537.54, 288.37])   # paper Eq. 7 (admittance)
    >>> q.table2_row
    'Kc <= 0, W >= 1'
    """
    check_kind(kind)
    n, d = coefficients(num, den)
    z_num, z_den = (d, n) if kind == "admittance" else (n, d)
    if z_num.size != 3 or z_den.size != 3 or np.any(z_num <= 0) or np.any(z_den <= 0):
        raise ParameterError(
            "biquadratic coefficients", [n.tolist(), d.tolist()], "two quadratics with all six coefficients > 0"
        )
    a2, a1, a0 = (float(v) for v in z_num)
    b2, b1, b0 = (float(v) for v in z_den)
    omega = (a0 * b0 / (a2 * b2)) ** 0.25
    W = math.sqrt(a0 * b2 / (a2 * b0))
    U = a1 / (2 * math.sqrt(a0 * a2))
    V = b1 / (2 * math.sqrt(b0 * b2))
    k = a2 / (b2 * W)
    Kc = (1 - W * W) ** 2 + 4 * W * (U * W - V) * (U - V * W)
    lz = _lambda(U, V, W)
    ly = _lambda(V, U, 1 / W)
    return JiangSmithQuantities(k, omega, U, V, W, Kc, lz, ly, max(lz, ly))
