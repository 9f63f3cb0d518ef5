"""The bench's Fast DDS profile: participant and writer settings that the ROS QoS cannot express.

``fastdds_profiles.xml`` (beside this module) holds the default participant and DataWriter
profiles of every bench process; rmw_fastrtps applies its discovery range and each node's ROS
QoS on top of them.

- The reliable writers' heartbeat period is :data:`fosusp_core.contract.WRITER_HEARTBEAT_S`, so
  that the tail of a 1 kHz stream dropped in transport is repaired within the recorder's drain
  (measured: with Fast DDS's 3 s default, a 5,000-message burst to a busy reader lost its tail
  for 1.9 to 3.1 s in three runs of five; with 50 ms, in none).
- The participants' announcement period is :data:`fosusp_core.contract.PARTICIPANT_ANNOUNCEMENT_S`,
  so that a process that comes up late learns of the others within it (measured: with Fast
  DDS's 3 s default, six bring-ups of six waited 2.5-3 s for one node).

A lab that brings its own profile file (``FASTDDS_DEFAULT_PROFILES_FILE``, for DDS security or
its network) keeps it; it should set the same two periods there.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import MutableMapping
from pathlib import Path

__all__ = ["PROFILE_FILE", "PROFILE_VARIABLES", "use_bench_profile", "heartbeat_period", "announcement_period"]

PROFILE_FILE = Path(__file__).with_name("fastdds_profiles.xml")
PROFILE_VARIABLES = ("FASTDDS_DEFAULT_PROFILES_FILE", "FASTRTPS_DEFAULT_PROFILES_FILE")
"""Fast DDS 3 reads the first; the second is its older name, still honoured."""

_NS = {"dds": "http://www.eprosima.com"}


def use_bench_profile(environ: MutableMapping[str, str] | None = None) -> Path | None:
    """Point Fast DDS at the bench profile unless a profile file is already set.

    Call it before ``rclpy.init``: Fast DDS reads the variable when the first participant is made.

    Parameters
    ----------
    environ : MutableMapping[str, str], optional
        The environment to change (default ``os.environ``, this process's).

    Returns
    -------
    Path or None
        The profile now in use: the bench's, or the one already set; None for none.
    """
    env = os.environ if environ is None else environ
    for name in PROFILE_VARIABLES:
        if env.get(name):
            return Path(env[name])
    env[PROFILE_VARIABLES[0]] = str(PROFILE_FILE)
    return PROFILE_FILE


def heartbeat_period(path: Path = PROFILE_FILE) -> float:
    """The default writer profile's heartbeat period in ``path`` [s].

    Raises
    ------
    ValueError
        If the file has no default ``data_writer`` profile with a ``heartbeat_period``.
    """
    return _default_duration(path, "data_writer", "dds:times/dds:heartbeat_period")


def announcement_period(path: Path = PROFILE_FILE) -> float:
    """The default participant profile's announcement period (``leaseAnnouncement``) in ``path`` [s].

    Raises
    ------
    ValueError
        If the file has no default ``participant`` profile with a ``leaseAnnouncement``.
    """
    where = "dds:rtps/dds:builtin/dds:discovery_config/dds:leaseAnnouncement"
    return _default_duration(path, "participant", where)


def _default_duration(path: Path, kind: str, where: str) -> float:
    """The duration at ``where`` in the default ``kind`` profile of ``path`` [s]."""
    root = ET.parse(path).getroot()
    for profile in root.iterfind(f"dds:profiles/dds:{kind}", _NS):
        if profile.get("is_default_profile") != "true":
            continue
        period = profile.find(where, _NS)
        if period is not None:
            sec = int(period.findtext("dds:sec", "0", _NS))
            nanosec = int(period.findtext("dds:nanosec", "0", _NS))
            return sec + nanosec * 1e-9
    raise ValueError(f"{path}: no default {kind} profile with a {where.rsplit(':', 1)[-1]}")
