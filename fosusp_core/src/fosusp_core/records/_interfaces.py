"""The bench's message types: registered from the ``.msg`` text of ``fosusp_interfaces``.

No ROS runtime: rosbags parses the ``.msg`` files (``get_types_from_msg``) on top of its
built-in ROS 2 Kilted store (``std_msgs/msg/Header``, ``builtin_interfaces/msg/Time``) and
computes the same RIHS01 type hashes as rosidl, so a bag written here carries the hashes a
live graph advertises.
"""

from __future__ import annotations

import re
import sys
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore

from fosusp_core.errors import BagError

if TYPE_CHECKING:
    from rosbags.interfaces.typing import Typesdict
    from rosbags.typesys.store import Typestore

__all__ = [
    "PACKAGE",
    "DAQ_SAMPLES",
    "PORT_SAMPLES",
    "ACTUATOR_COMMAND",
    "CIRCUIT_STATE",
    "RIG_STATUS",
    "RUN_SUMMARY",
    "Interfaces",
    "find_interface_dir",
    "load_interfaces",
    "units_of_msg",
]

PACKAGE = "fosusp_interfaces"
DAQ_SAMPLES = f"{PACKAGE}/msg/DaqSamples"
ACTUATOR_COMMAND = f"{PACKAGE}/msg/ActuatorCommand"
CIRCUIT_STATE = f"{PACKAGE}/msg/CircuitState"
PORT_SAMPLES = f"{PACKAGE}/msg/PortSamples"
RIG_STATUS = f"{PACKAGE}/msg/RigStatus"
RUN_SUMMARY = f"{PACKAGE}/msg/RunSummary"

_REPO_MSG_DIR = Path("ros_ws", "src", PACKAGE, "msg")


@dataclass(frozen=True, eq=False)
class Interfaces:
    """A typestore holding the bench's message types.

    Attributes
    ----------
    typestore : rosbags Typestore
        ROS 2 Kilted base types plus every ``.msg`` of ``msg_dir``.
    msg_dir : Path
        Folder the ``.msg`` files were read from.
    types : tuple of str
        The custom type names, e.g. ``"fosusp_interfaces/msg/DaqSamples"``.
    units : mapping
        Custom type name -> field -> unit, as the ``.msg`` comments give them
        (:func:`units_of_msg`).
    """

    typestore: Typestore
    msg_dir: Path
    types: tuple[str, ...]
    units: Mapping[str, Mapping[str, str]] = field(default_factory=dict)

    def _known(self, msgtype: str) -> None:
        if msgtype not in self.typestore.fielddefs:
            raise BagError(
                f"unknown message type {msgtype!r}: known custom types are {', '.join(self.types)} "
                f"(from {self.msg_dir}) and the ROS 2 Kilted standard types"
            )

    def msgdef(self, msgtype: str) -> str:
        """The ``ros2msg`` definition stored in a bag's schema (the type and its dependencies)."""
        self._known(msgtype)
        text, _ = self.typestore.generate_msgdef(msgtype, ros_version=2)
        return text

    def type_hash(self, msgtype: str) -> str:
        """The RIHS01 type hash, as rosidl computes it (``"RIHS01_<64 hex digits>"``)."""
        self._known(msgtype)
        return self.typestore.hash_rihs01(msgtype)


_FIELD = re.compile(r"^\s*[A-Za-z_][\w/]*(?:\[\d*\])?\s+([a-z_]\w*)\s*(?:#(.*))?$")
_UNIT = re.compile(r"\[([^\]]+)\]")


def units_of_msg(text: str) -> dict[str, str]:
    """Field -> unit of a ``.msg`` definition: the first ``[unit]`` in each field's comment.

    The ``.msg`` files are where the bench's units are written (SI, REP 103); exports and
    reports take them from there. Constants and fields without a bracketed unit are left out.

    Parameters
    ----------
    text : str
        The ``.msg`` file's text.

    Returns
    -------
    dict of str to str
        Field name -> unit as written, e.g. ``{"body_acc": "m/s^2"}``.

    Examples
    --------
    >>> units_of_msg("uint8 MODE_A = 0  # [s]\\nfloat64[] body_acc  # acceleration [m/s^2], + up\\nstring run_id")
    {'body_acc': 'm/s^2'}
    """
    units: dict[str, str] = {}
    for line in text.splitlines():
        m = _FIELD.match(line)
        unit = _UNIT.search(m.group(2) or "") if m else None
        if m and unit:
            units[m.group(1)] = unit.group(1).strip()
    return units


def _candidates() -> list[Path]:
    here = Path(__file__).resolve()
    found = [parent / _REPO_MSG_DIR for parent in here.parents]
    # Installed interface package (ament share folder of this interpreter's prefix).
    found.append(Path(sys.prefix, "share", PACKAGE, "msg"))
    return found


def find_interface_dir() -> Path:
    """Folder of the ``fosusp_interfaces`` ``.msg`` files.

    Looks for ``ros_ws/src/fosusp_interfaces/msg`` in the folders above this source file (the
    repository checkout), then for the installed package's ``share/fosusp_interfaces/msg``.

    Raises
    ------
    BagError
        If neither exists; pass the folder to :func:`load_interfaces` instead.
    """
    for candidate in _candidates():
        if candidate.is_dir() and any(candidate.glob("*.msg")):
            return candidate
    tried = ", ".join(str(c) for c in _candidates()[-2:])
    raise BagError(f"cannot find the {PACKAGE} .msg files (tried {tried}); pass msg_dir explicitly")


def load_interfaces(msg_dir: str | Path | None = None) -> Interfaces:
    """Register the bench's message types from their ``.msg`` files.

    Parameters
    ----------
    msg_dir : path, optional
        Folder holding ``DaqSamples.msg`` etc.; default :func:`find_interface_dir`.

    Raises
    ------
    BagError
        If the folder has no ``.msg`` file or one does not parse.
    """
    folder = Path(msg_dir) if msg_dir is not None else find_interface_dir()
    files = sorted(folder.glob("*.msg")) if folder.is_dir() else []
    if not files:
        raise BagError(f"{folder}: no .msg files; expected the {PACKAGE}/msg folder")
    typestore = get_typestore(Stores.ROS2_KILTED)
    types: Typesdict = {}
    units: dict[str, dict[str, str]] = {}
    for path in files:
        name = f"{PACKAGE}/msg/{path.stem}"
        try:
            text = path.read_text(encoding="utf-8")
            types.update(get_types_from_msg(text, name))
            units[name] = units_of_msg(text)
        except (OSError, UnicodeDecodeError, TypesysError) as err:
            message = f"{path}: cannot register {name}: {' '.join(str(err).split())}"
            raise BagError(message) from err
    typestore.register(types)
    return Interfaces(
        typestore=typestore,
        msg_dir=folder,
        types=tuple(sorted(t for t in types if t.startswith(PACKAGE))),
        units=units,
    )
