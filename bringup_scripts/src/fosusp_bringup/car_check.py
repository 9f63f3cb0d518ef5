"""The warning a command prints for a suspension unlike any road vehicle: a unit mistake, often.

The check is :func:`fosusp_core.plausibility.implausible` (masses, body mode, wheel hop). The
command runs all the same (a scaled rig may mean it) and says so on stderr first, as for a
network that is not passive (:mod:`fosusp_bringup.network_check`).
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from fosusp_core.plausibility import Implausible, implausible

if TYPE_CHECKING:
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["warn_if_implausible"]


def warn_if_implausible(cmd: str, car: QuarterCar, source: str = "") -> tuple[Implausible, ...]:
    """Print ``fosusp CMD: warning: SOURCE: ...`` per way ``car`` is unlike a road vehicle.

    Parameters
    ----------
    cmd : str
        The command, for the prefix (``"simulate"``).
    car : QuarterCar
        The suspension.
    source : str
        Where it came from (a file, ``preset:NAME``); default its name.

    Returns
    -------
    tuple of Implausible
        What was warned of (empty: nothing).
    """
    found = implausible(car)
    for item in found:
        print(f"fosusp {cmd}: warning: {source or car.name}: {item.message}", file=sys.stderr)
    return found
