"""The mechatronic inerter: a ball-screw inerter driving a PM motor loaded by a network.

Its velocity-domain impedance (force / relative velocity) is::

    B(s) = b s + Ke * Ye(s) / (1 + Rm Ye(s))

with ``b`` the mechanical inertance [kg], ``Ye`` the external network's admittance [S],
``Rm`` the motor winding resistance [ohm] and ``Ke = (2 pi / lead)^2 kt_motor ke_motor``
[N s m^-1 S^-1] the force per relative velocity per siemens of terminal admittance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from fosusp_core.errors import ParameterError
from fosusp_core.fotf import FOTF, constant, s_pow
from fosusp_core.networks import Approximation, Network

__all__ = [
    "MechatronicInerter",
    "ke_from_motor",
    "DEFAULT_KE",
    "DEFAULT_LEAD",
    "DEFAULT_KT_KE",
    "DEFAULT_KT_MOTOR",
    "KT_KE_TOLERANCE",
]

DEFAULT_LEAD = 0.010
"""Ball-screw lead [m/rev] (reconstructed, docs/PHYSICS.md §12)."""
DEFAULT_KT_KE = 0.0177
"""Product of motor torque constant [N m/A] and back-EMF constant [V s/rad] (docs/PHYSICS.md §2, §12)."""
DEFAULT_KT_MOTOR = round(math.sqrt(DEFAULT_KT_KE), 9)
"""The motor's torque constant [N m/A], equal to its back-EMF constant [V s/rad]: 0.133041347.

Nine digits, as the shipped suspension files write it, so a file and its preset agree exactly.
"""
KT_KE_TOLERANCE = 0.05
"""How far [relative] a motor's torque and back-EMF constants may differ before they are refused.

For a permanent-magnet motor the two are one number in SI units (the power balance
``kt i w = ke w i``). Datasheet values of one motor agree within a few percent; the torque
constant drops a little with magnetic saturation at high current. A larger gap is a unit slip
(V/krpm against V s/rad is a factor 104.7) or a product typed as one of the constants.
"""


def ke_from_motor(lead: float, kt_motor: float, ke_motor: float, *, check_pair: bool = True) -> float:
    """``Ke = (2 pi / lead)^2 kt_motor ke_motor`` [N s m^-1 S^-1].

    Parameters
    ----------
    lead : float
        Ball-screw lead [m/rev], > 0.
    kt_motor : float
        Motor torque constant [N m/A], > 0.
    ke_motor : float
        Motor back-EMF constant [V s/rad], > 0, equal to ``kt_motor`` within
        :data:`KT_KE_TOLERANCE`.
    check_pair : bool
        ``False`` takes any two constants: only their product enters ``Ke`` (a recording's
        suspension ran with it, whatever the split).

    Raises
    ------
    ParameterError
        For a value that is not a finite number > 0, or constants that differ by more than
        :data:`KT_KE_TOLERANCE` (named ``ke_motor``).

    Examples
    --------
    >>> round(ke_from_motor(0.010, DEFAULT_KT_MOTOR, DEFAULT_KT_MOTOR))
    6988
    """
    for name, v, unit in (("lead", lead, "m/rev"), ("kt_motor", kt_motor, "N m/A"), ("ke_motor", ke_motor, "V s/rad")):
        if not (math.isfinite(v) and v > 0):
            raise ParameterError(name, v, f"a finite number > 0 {unit}")
    if check_pair and abs(ke_motor / kt_motor - 1.0) > KT_KE_TOLERANCE:
        raise ParameterError(
            "ke_motor",
            ke_motor,
            f"equal to kt_motor = {kt_motor:g} within {100 * KT_KE_TOLERANCE:g} %: a permanent-magnet motor's "
            "back-EMF constant [V s/rad] and torque constant [N m/A] are one number in SI units (V/krpm x 0.00955 "
            "= V s/rad); to set only their product, give Ke instead",
        )
    return (2 * math.pi / lead) ** 2 * kt_motor * ke_motor


DEFAULT_KE = ke_from_motor(DEFAULT_LEAD, DEFAULT_KT_MOTOR, DEFAULT_KT_MOTOR)
"""Default ``Ke`` ~ 6.99e3 N s m^-1 S^-1 (10 mm lead, kt = ke = 0.133041347, their product 0.0177)."""


@dataclass(frozen=True, eq=False)
class MechatronicInerter:
    """Ball-screw inerter + PM motor + external network.

    Parameters
    ----------
    b : float
        Mechanical inertance [kg], >= 0.
    network : Network or FOTF or None
        The external network (an element tree, or its admittance as an FOTF, e.g. from
        coefficients A..H). ``None`` leaves the motor terminals open (no electrical force).
    Ke : float
        Force per relative velocity per siemens [N s m^-1 S^-1], > 0.
    Rm : float
        Motor winding resistance [ohm], >= 0 (0 = negligible).
    """

    b: float
    network: Network | FOTF | None = None
    Ke: float = DEFAULT_KE
    Rm: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.b) and self.b >= 0):
            raise ParameterError("b (inertance)", self.b, "a finite number >= 0 kg")
        if not (math.isfinite(self.Ke) and self.Ke > 0):
            raise ParameterError("Ke", self.Ke, "a finite number > 0 N s m^-1 S^-1")
        if not (math.isfinite(self.Rm) and self.Rm >= 0):
            raise ParameterError("Rm (winding resistance)", self.Rm, "a finite number >= 0 ohm")

    def network_admittance(self, approx: Approximation | None = None) -> FOTF | None:
        """Ye(s) [S] as seen at the motor terminals, without the winding resistance."""
        if self.network is None:
            return None
        if isinstance(self.network, FOTF):
            return self.network if approx is None else self.network.substitute(approx)
        return self.network.admittance(approx)

    def terminal_admittance(self, approx: Approximation | None = None) -> FOTF | None:
        """``Ye / (1 + Rm Ye)`` [S]: the network behind the winding resistance."""
        ye = self.network_admittance(approx)
        if ye is None or self.Rm == 0.0:
            return ye
        return ye.feedback(constant(self.Rm))

    def electrical_impedance(self, approx: Approximation | None = None) -> FOTF | None:
        """``Ke Ye / (1 + Rm Ye)`` [N s/m]: the electrical part of B(s)."""
        y = self.terminal_admittance(approx)
        return None if y is None else self.Ke * y

    def impedance(self, approx: Approximation | None = None) -> FOTF:
        """B(s) = b s + Ke Ye/(1 + Rm Ye) [N s/m]."""
        mech = s_pow(1.0, self.b)
        el = self.electrical_impedance(approx)
        return mech if el is None else mech + el
