"""The warning a command prints for a suspension unlike any road vehicle: a unit mistake, often.

The check is :func:`fosusp_core.plausibility.implausible` (masses, body mode, wheel hop). The
command runs all the same (a scaled rig may mean it) and says so on stderr first, as for a
network that is not passive (:mod:`fosusp_bringup.network_check`). A study's points are
checked too (:func:`warn_study_implausible`): one line for all of them.
"""

from __future__ import annotations

import sys
from typing import TYPE_CHECKING

from fosusp_core.plausibility import Implausible, PointsPlausibility, implausible, implausible_points

if TYPE_CHECKING:
    import numpy as np
    from fosusp_core.quarter_car import QuarterCar
    from fosusp_core.study import Study

__all__ = ["warn_if_implausible", "warn_study_implausible"]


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


def warn_study_implausible(
    cmd: str, study: Study, rows: tuple[tuple[str, ...], np.ndarray], what: str = "points"
) -> PointsPlausibility:
    """Print one ``fosusp CMD: warning: study NAME (base ...): N of M points are unlike ...`` line
    when some of ``rows`` (:func:`~fosusp_bringup.network_check.study_rows`) are unlike a road
    vehicle: a range typed in tonnes or kN/m. A base that is so is warned of on its own
    (:func:`warn_if_implausible`).

    Returns
    -------
    PointsPlausibility
        What was found (``implausible == 0``: nothing said).
    """
    car = study.base_car()
    result = implausible_points(car, *rows)
    if result.implausible:
        line = f"fosusp {cmd}: warning: study {study.name} (base {car.name}): {result.describe(what)}"
        print(line, file=sys.stderr)
    return result
