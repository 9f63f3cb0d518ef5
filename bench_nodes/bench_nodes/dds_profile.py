"""The bench's Fast DDS profile: writer settings that the ROS QoS cannot express.

``fastdds_profiles.xml`` (beside this module) is the default DataWriter profile of every bench
process; rmw_fastrtps applies each node's ROS QoS on top of it. It sets the reliable writers'
heartbeat period to :data:`fosusp_core.contract.WRITER_HEARTBEAT_S`, so that the tail of a
1 kHz stream dropped in transport is repaired within the recorder's drain (measured: with Fast
DDS's 3 s default, a 5,000-message burst to a busy reader lost its tail for 1.9 to 3.1 s in
three runs of five; with 50 ms, in none).

A lab that brings its own profile file (``FASTDDS_DEFAULT_PROFILES_FILE``, for DDS security or
its network) keeps it; it should set the same heartbeat period there.
"""

from __future__ import annotations

import os
import xml.etree.ElementTree as ET
from collections.abc import MutableMapping
from pathlib import Path

__all__ = ["PROFILE_FILE", "PROFILE_VARIABLES", "use_bench_profile", "heartbeat_period"]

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
    root = ET.parse(path).getroot()
    for writer in root.iterfind("dds:profiles/dds:data_writer", _NS):
        if writer.get("is_default_profile") != "true":
            continue
        period = writer.find("dds:times/dds:heartbeat_period", _NS)
        if period is not None:
            sec = int(period.findtext("dds:sec", "0", _NS))
            nanosec = int(period.findtext("dds:nanosec", "0", _NS))
            return sec + nanosec * 1e-9
    raise ValueError(f"{path}: no default data_writer profile with a heartbeat_period")
