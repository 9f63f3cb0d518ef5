"""The suspension a bag was recorded with, kept in the bag itself.

A run's manifest names its suspension (``suspension.spec``: ``preset:NAME`` or the path of a
suspension YAML). A path stops meaning anything once the file moves or changes, so the
manifest also keeps the file's text (``suspension.yaml``) and its SHA-256
(``suspension.sha256``): :func:`suspension_record` makes that entry when the run starts, and
:func:`car_from_manifest` builds the strut from it, without the file. A preset needs no copy:
the software version in the manifest pins it.
"""

from __future__ import annotations

import hashlib
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from fosusp_core.quarter_car import QuarterCar

__all__ = ["suspension_record", "car_from_manifest", "recorded_as"]


def suspension_record(spec: str) -> dict[str, str]:
    """The manifest's ``suspension`` entry for ``spec``: the spec, and a file's text and SHA-256.

    Parameters
    ----------
    spec : str
        ``preset:NAME``, the path of a suspension YAML, or ``""`` (unknown).

    Returns
    -------
    dict of str to str
        ``{"spec": spec}``, plus ``yaml`` (the file's text) and ``sha256`` for a readable file.
        A file that cannot be read as UTF-8 text is left out: the graph reports it when it loads it.

    Examples
    --------
    >>> suspension_record("preset:passive")
    {'spec': 'preset:passive'}
    """
    out = {"spec": spec}
    if not spec or spec.startswith("preset:"):
        return out
    try:
        raw = Path(spec).read_bytes()
        text = raw.decode("utf-8")
    except (OSError, UnicodeDecodeError):
        return out
    out["yaml"] = text
    out["sha256"] = hashlib.sha256(raw).hexdigest()
    return out


def car_from_manifest(suspension: Mapping[str, Any], *, where: str) -> QuarterCar:
    """The strut a run was recorded with, from its manifest's ``suspension`` entry.

    The YAML text kept in the bag is used when there is one (the file may have moved or
    changed since); otherwise the spec (a preset, or a file that must still exist).

    Parameters
    ----------
    suspension : mapping
        The manifest's ``suspension`` (``spec``, and ``yaml`` for a file).
    where : str
        What to name in messages (the bag).

    Raises
    ------
    FosuspError
        One line naming ``where``: no suspension named, or one that does not build.
    """
    from fosusp_core.errors import FosuspError, YamlError
    from fosusp_core.quarter_car import from_dict
    from fosusp_core.yaml_files import load_yaml_text

    from fosusp_bringup.fileio import ConfigError, load_strut

    spec = str(suspension.get("spec") or "")
    text = suspension.get("yaml")
    if isinstance(text, str) and text.strip():
        source = f"{where}: the suspension kept in its manifest (from {spec or 'an unnamed file'})"
        try:
            data = load_yaml_text(text, source=source)
        except YamlError as e:
            raise ConfigError(" ".join(str(e).split())) from e
        if not isinstance(data, Mapping):
            raise ConfigError(f"{source}: is not a mapping")
        if "name" not in data:
            data = {**data, "name": Path(spec).stem or "suspension"}
        try:
            # A record of what ran: its motor constants may predate the kt = ke check, and the
            # mechanics took only their product, so they are read as they were.
            return from_dict(data, check_motor_pair=False)
        except (FosuspError, TypeError, ValueError) as e:
            raise ConfigError(f"{source}: invalid suspension: {' '.join(str(e).split())}") from e
    if not spec:
        raise ConfigError(f"{where}: the manifest names no suspension; give --suspension")
    return load_strut(spec)


def recorded_as(car: QuarterCar, suspension: Mapping[str, Any], *, where: str) -> bool:
    """Whether a bag's manifest ``suspension`` entry builds ``car``'s design.

    Same design, not same name (:func:`fosusp_core.quarter_car.same_design`): a preset and a
    file of its values are one. An entry that names no suspension, or one that does not build,
    is not ``car``.

    Parameters
    ----------
    car : QuarterCar
        The suspension a command was given (``--suspension``).
    suspension : mapping
        The manifest's ``suspension`` entry (:func:`suspension_record`).
    where : str
        The bag, for :func:`car_from_manifest`.

    Returns
    -------
    bool
    """
    from fosusp_core.errors import FosuspError
    from fosusp_core.quarter_car import same_design

    if not any(suspension.get(k) for k in ("sha256", "yaml", "spec")):
        return False
    try:
        return same_design(car, car_from_manifest(suspension, where=where))
    except FosuspError:
        return False
