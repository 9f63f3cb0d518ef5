"""The drive file a bag keeps: a file road's requested road, in the bag itself.

A run spec of a file road names its drive file by path (``road: {type: file, path, sha256}``).
A path stops meaning anything once the file moves or is edited, so the recorder reads the file
when the run starts (:func:`drive_attachment`: the SHA-256 checked against the spec's) and the
bag keeps its bytes as an MCAP attachment ``drive/<file name>`` (``text/csv``). Every later
reader of the requested road takes the drive from the bag (:func:`drive_for`); a bag recorded
before bags kept their drive falls back to the path, checked against the spec's ``sha256``.

Examples
--------
>>> drive_attachment("road: {type: bump, height: 0.04, length: 0.3, speed: 10.0}", log_time_ns=0) is None
True
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from fosusp_core.errors import FosuspError, ParameterError
from fosusp_core.records._attachments import BagAttachment

if TYPE_CHECKING:
    from collections.abc import Sequence
    from pathlib import Path

    from fosusp_core.run_spec import RunSpec

__all__ = ["DRIVE_PREFIX", "DRIVE_MEDIA_TYPE", "BagDrive", "drive_attachment", "drive_of", "drive_for"]

DRIVE_PREFIX = "drive/"
"""Name prefix of the attachment that keeps a run's drive file (``drive/<file name>``)."""
DRIVE_MEDIA_TYPE = "text/csv"


@dataclass(frozen=True)
class BagDrive:
    """The drive file a bag keeps.

    Attributes
    ----------
    name : str
        The attachment's name, ``drive/<file name>``.
    data : bytes
        The file's bytes, as the run played them.
    sha256 : str
        Their SHA-256 (64 lowercase hex digits).
    """

    name: str
    data: bytes
    sha256: str


def drive_attachment(spec_yaml: str, *, log_time_ns: int) -> BagAttachment | None:
    """The attachment that keeps the drive file of the run spec ``spec_yaml``; ``None`` for another road.

    The file is read at ``road.path`` and must have the spec's ``road.sha256`` if it gives one.
    A spec that does not read as a run spec gives ``None`` too: the actuator refuses it.

    Parameters
    ----------
    spec_yaml : str
        The run spec as YAML text.
    log_time_ns : int
        The run's start [ns since the epoch]: the attachment's log and create time.

    Raises
    ------
    ParameterError
        Naming ``road.path``: the file does not read, or it is not the file of ``road.sha256``.
    """
    from fosusp_core.run_spec import check_drive, run_spec_from_yaml

    try:
        spec = run_spec_from_yaml(spec_yaml) if spec_yaml.strip() else None
    except (FosuspError, ValueError):
        return None
    if spec is None or spec.kind != "file":
        return None
    path = str(spec.road["path"])
    try:
        with open(path, "rb") as fh:
            raw = fh.read()
    except OSError as e:
        raise ParameterError("road.path", path, f"a drive file the recorder can read to keep in the bag ({e})") from e
    check_drive(raw, path=path, sha256=spec.road.get("sha256"))
    name = DRIVE_PREFIX + os.path.basename(path)
    return BagAttachment(name, DRIVE_MEDIA_TYPE, raw, log_time_ns=log_time_ns, create_time_ns=log_time_ns)


def drive_of(attachments: Sequence[BagAttachment]) -> BagDrive | None:
    """The drive among a bag's attachments (the first named ``drive/...``), ``None`` if there is none."""
    for a in attachments:
        if a.name.startswith(DRIVE_PREFIX):
            return BagDrive(a.name, a.data, hashlib.sha256(a.data).hexdigest())
    return None


class _Recorded(Protocol):
    """What :func:`drive_for` takes of a read bag (a :class:`~fosusp_core.records.RunData`)."""

    @property
    def path(self) -> Path: ...

    @property
    def drive(self) -> BagDrive | None: ...


def drive_for(run: _Recorded, spec: RunSpec) -> bytes | None:
    """The drive file's bytes for ``spec``'s profile of the recorded ``run``: from the bag.

    Pass it as ``spec.profile(fs, drive=...)``, which checks it against ``road.sha256``. A bag
    that keeps no drive (recorded before bags kept them) gives the file at ``road.path``.

    Parameters
    ----------
    run : RunData
        The recorded run.
    spec : RunSpec
        Its run spec (the manifest's ``spec_yaml``).

    Returns
    -------
    bytes or None
        ``None`` for a road that is not a file.

    Raises
    ------
    ParameterError
        Naming ``road.path`` and the bag: it keeps no drive, and the file does not read.
    """
    if spec.kind != "file":
        return None
    if run.drive is not None:
        return run.drive.data
    path = str(spec.road["path"])
    try:
        with open(path, "rb") as fh:
            return fh.read()
    except OSError as e:
        why = f"a readable drive file: the bag {run.path} does not keep its drive, and the file does not read ({e})"
        raise ParameterError("road.path", path, why) from e
