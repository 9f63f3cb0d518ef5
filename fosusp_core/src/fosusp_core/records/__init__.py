"""The on-disk run format: rosbag2 MCAP bags written, read and recovered without ROS.

A run is a rosbag2 bag, version 9 (ROS 2 Jazzy and later): a folder ``<run>/`` holding
``<run>.mcap`` (zstd-compressed chunks, summary, the rosbag2 metadata record) and
``metadata.yaml`` (topics with message counts, offered QoS profiles, RIHS01 type hashes, and
``custom_data``: the run manifest and the run spec as YAML text). A run of a drive file (a
file road) keeps that file too, as an MCAP attachment ``drive/<file name>``, written before the
first chunk and indexed in the summary: the bag holds the road that was asked for even when the
file moves or changes (:mod:`fosusp_core.records._drive`). ``ros2 bag info``,
``ros2 bag play``, Foxglove, ``mcap`` and rosbags open it; nothing here needs rclpy.

- :class:`BagWriter` records a run: raw CDR bytes as a ``raw=True`` subscription hands them
  over (:meth:`BagWriter.write`), or batches serialised from numpy arrays
  (:func:`daq_batch`, :func:`fields_batch`, :meth:`BagWriter.write_batches`). Chunks are
  bounded so a crash loses at most ``max_loss_s`` (default 1 s) of data; see
  :mod:`fosusp_core.records._writer` for the rule.
- :func:`read_run` reads a bag into numpy arrays (:class:`RunData`): every topic as columns,
  ``DaqSamples`` blocks expanded to per-sample channels with sequence numbers and times, the
  manifest, the kept drive file (:attr:`RunData.drive`, :class:`BagDrive`) and the RMS
  indices (:meth:`RunData.indices`).
- :func:`drive_attachment` makes the attachment of a run spec's drive file (its SHA-256
  checked), :class:`BagAttachment` and ``BagWriter(attachments=...)`` keep it, and
  :func:`drive_for` gives a recorded run's drive for ``RunSpec.profile(fs, drive=...)``.
- :func:`run_summaries` gives every node's summary of the run from the bag (counts, latency,
  faults, the passivity guard): the bag is the run's one record; :func:`network_on_rig` what
  they say of the network (built on the motor or emulated), :func:`drive_clamps` and
  :func:`clamp_note` whether the drive current was clamped at its limit.
- :func:`read_raw` gives the recorded messages undecoded (CDR bytes, log times, offered QoS),
  for re-publishing them (``fosusp replay --publish``).
- :func:`recover` rebuilds a bag whose writer was killed (no ``metadata.yaml``, no summary)
  or whose file was damaged (every intact chunk is kept) and reports what was lost and where
  (:class:`RecoveryReport`, :class:`Damage`); the attachments are kept.
- :func:`drain_step` decides when a stopped recording has all its messages (the recorder's
  drain, a streaming element: :class:`DrainConfig`, :class:`DrainState`), and :func:`run_end`
  gives a recording's outcome from the run controller's final status (:class:`RunEnd`).
- :func:`load_interfaces` registers the bench's message types from the ``.msg`` files of
  ``ros_ws/src/fosusp_interfaces`` (same RIHS01 hashes as rosidl).

Dependencies beyond numpy/scipy: ``rosbags``, ``mcap``, ``PyYAML``.
"""

from __future__ import annotations

from fosusp_core.records._attachments import BagAttachment
from fosusp_core.records._batches import Batch, daq_batch, fields_batch
from fosusp_core.records._cdr import Payloads
from fosusp_core.records._drain import DrainConfig, DrainDecision, DrainState, drain_start, drain_step
from fosusp_core.records._drive import DRIVE_MEDIA_TYPE, DRIVE_PREFIX, BagDrive, drive_attachment, drive_for
from fosusp_core.records._interfaces import (
    ACTUATOR_COMMAND,
    CIRCUIT_STATE,
    DAQ_SAMPLES,
    PACKAGE,
    PORT_SAMPLES,
    RIG_STATUS,
    RUN_SUMMARY,
    Interfaces,
    find_interface_dir,
    load_interfaces,
)
from fosusp_core.records._manifest import (
    CAUSES,
    MANIFEST_KEY,
    OUTCOMES,
    RUN_SPEC_KEY,
    RunEnd,
    RunManifest,
    iso_time,
    run_end,
    sha256_file,
    software_version,
)
from fosusp_core.records._rates import MIN_RATE_MESSAGES, MIN_RATE_SPAN_S, message_rate_hz
from fosusp_core.records._reader import (
    BagLayout,
    RawTopic,
    RunData,
    Samples,
    SeqStats,
    TopicArrays,
    locate_bag,
    read_raw,
    read_run,
)
from fosusp_core.records._recover import CRASHED_SUFFIX, Damage, RecoveryReport, recover
from fosusp_core.records._summaries import (
    DriveClamps,
    clamp_note,
    drive_clamps,
    network_of,
    network_on_rig,
    run_summaries,
)
from fosusp_core.records._writer import (
    CHUNK_FILL,
    CIRCUIT_TOPIC,
    COMMAND_TOPIC,
    DAQ_TOPIC,
    MAX_CHUNK_BYTES,
    MCAP_MESSAGE_OVERHEAD,
    MIN_CHUNK_BYTES,
    RIG_TOPICS,
    SENSOR_QOS,
    STATUS_QOS,
    STATUS_TOPIC,
    BagStorage,
    BagWriter,
    Chunking,
    Rosbag2McapStorage,
    TopicSpec,
    chunking,
    message_size,
)

__all__ = [
    # types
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
    # manifest
    "OUTCOMES",
    "MANIFEST_KEY",
    "RUN_SPEC_KEY",
    "CAUSES",
    "RunManifest",
    "software_version",
    "sha256_file",
    "iso_time",
    # the end of a recording
    "RunEnd",
    "run_end",
    "DrainConfig",
    "DrainState",
    "DrainDecision",
    "drain_start",
    "drain_step",
    # writing
    "DAQ_TOPIC",
    "COMMAND_TOPIC",
    "CIRCUIT_TOPIC",
    "STATUS_TOPIC",
    "RIG_TOPICS",
    "SENSOR_QOS",
    "STATUS_QOS",
    "TopicSpec",
    "CHUNK_FILL",
    "MIN_CHUNK_BYTES",
    "MAX_CHUNK_BYTES",
    "MCAP_MESSAGE_OVERHEAD",
    "Chunking",
    "chunking",
    "message_size",
    "BagStorage",
    "Rosbag2McapStorage",
    "BagWriter",
    "Batch",
    "Payloads",
    "daq_batch",
    "fields_batch",
    # files a bag keeps
    "BagAttachment",
    "BagDrive",
    "DRIVE_PREFIX",
    "DRIVE_MEDIA_TYPE",
    "drive_attachment",
    "drive_for",
    # reading
    "BagLayout",
    "locate_bag",
    "SeqStats",
    "TopicArrays",
    "Samples",
    "RunData",
    "read_run",
    "RawTopic",
    "read_raw",
    "MIN_RATE_SPAN_S",
    "MIN_RATE_MESSAGES",
    "message_rate_hz",
    # recovery
    "CRASHED_SUFFIX",
    "Damage",
    "RecoveryReport",
    "recover",
    "run_summaries",
    "network_of",
    "network_on_rig",
    "DriveClamps",
    "drive_clamps",
    "clamp_note",
]
