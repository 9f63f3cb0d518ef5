"""recorder_node: every /rig/** topic and /diagnostics, raw CDR, into one rosbag2 MCAP bag per run.

The node subscribes with ``raw=True`` (the CDR bytes as they arrived, never deserialised) to
the bench's known topics (:data:`fosusp_core.records.RIG_TOPICS`, ``/rig/actuator/status``,
``/diagnostics``) and to any other ``/rig/**`` topic the graph advertises
(``get_topic_names_and_types``, polled every ``discovery_period``), with the QoS of
``bench_nodes/qos.py`` that the publishers offer. The subscriptions live from ``configure``
on, so discovery is complete before a run starts; messages are written only while a run is
being recorded. The data topics (up to 1 kHz each) are not delivered one by one: their messages
wait in the DDS reader and are taken every ``poll_period`` (:mod:`bench_nodes.polled`), each
logged at the time its reader received it. The status topics and ``/diagnostics`` come by
callback, logged when they are delivered.

Run control (services, reusing the bench's own types):

- ``/recorder/start`` (``fosusp_interfaces/srv/StartRun``): looks for new ``/rig/**`` topics at
  once, then refuses with ``not ready: ...`` while a publisher the graph advertises is not yet
  matched by the recorder's subscription (its first messages would be lost); otherwise ``run_id`` and ``spec_yaml``, a
  YAML mapping ``{manifest: {...}, run_spec: TEXT}``; ``manifest`` holds the
  :class:`~fosusp_core.records.RunManifest` fields (suspension, speed, road_seed,
  bench_config_sha256, extra ...) except the times and outcome, which the recorder fills in.
  The bag is ``<bag_dir>/<run_id>/<run_id>.mcap`` (+ ``metadata.yaml``) written through
  :class:`fosusp_core.records.BagWriter` (zstd, chunks bounded so a crash loses <= ``max_loss_s``).
  A file road's drive file is read at its path and kept in the bag
  (:func:`fosusp_core.records.drive_attachment`); a file that does not read, or whose SHA-256 is
  not the spec's ``road.sha256``, is refused with ``BAD_SPEC`` naming the file.
- ``/recorder/stop`` (``StopRun``): close the bag once the data topics have been quiet for
  ``drain_quiet`` (every message in flight is in; a message dropped in transport is resent within
  the writers' heartbeat period, :data:`fosusp_core.contract.WRITER_HEARTBEAT_S`, set by
  ``bench_nodes/fastdds_profiles.xml``) or after ``drain_timeout``: a tick every 0.05 s takes the
  queued messages and asks :func:`fosusp_core.records.drain_step`. A run the run controller
  ended is summarised by every node: the quiet close then also waits for each summary
  publisher's ``/rig/run/summary`` of the run (a summary can trail the data on a loaded
  machine), up to ``drain_timeout``. The outcome comes
  from the run's final state on ``/rig/actuator/status`` (:func:`fosusp_core.records.run_end`:
  finished -> completed, or stopped on request, fault, estop); without one it is ``aborted``
  with the stop reason. ``metadata.yaml`` appears when the bag is closed, and
  ``<bag>/recorder.json`` then holds the message counts.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

from fosusp_core.contract import (
    DIAGNOSTICS_TOPIC,
    RECORDER_PARAMS,
    RECORDER_REQUIRED_TOPICS,
    RECORDER_START_SERVICE,
    RECORDER_STOP_SERVICE,
    RIG_PREFIX,
    RIG_STATUS_TOPIC,
    RUN_STATUS_TOPIC,
    SUMMARY_TOPIC,
    Refusal,
    StopCause,
    run_id_problem,
)
from fosusp_core.errors import FosuspError
from fosusp_core.records import (
    RIG_TOPICS,
    STATUS_QOS,
    BagWriter,
    DrainConfig,
    DrainState,
    RunEnd,
    RunManifest,
    TopicSpec,
    drain_start,
    drain_step,
    drive_attachment,
    load_interfaces,
    run_end,
)
from fosusp_core.yaml_files import load_yaml_text
from fosusp_interfaces.msg import RigStatus, RunSummary
from fosusp_interfaces.srv import StartRun, StopRun
from rclpy.serialization import deserialize_message

from bench_nodes.polled import PolledSubscription
from bench_nodes.qos import DIAGNOSTICS, SENSOR, STATUS, matching
from bench_nodes.runtime import BenchNode, run_node, write_json

if TYPE_CHECKING:
    from collections.abc import Mapping

    from rclpy.qos import QoSProfile

__all__ = ["RecorderNode", "KNOWN_TOPICS", "main"]

ACTUATOR_STATUS = RUN_STATUS_TOPIC
KNOWN_TOPICS: dict[str, str] = {
    **{t.name: t.msgtype for t in RIG_TOPICS},
    ACTUATOR_STATUS: "fosusp_interfaces/msg/RigStatus",
    DIAGNOSTICS_TOPIC: "diagnostic_msgs/msg/DiagnosticArray",
}
"""Topics subscribed at configure (name -> message type); others under /rig are discovered."""
REQUIRED_TOPICS = RECORDER_REQUIRED_TOPICS
"""The bench loop's data topics: the recorder starts no run before it has matched each."""
_SLOW = {RIG_STATUS_TOPIC: 10.0, ACTUATOR_STATUS: 10.0, DIAGNOSTICS_TOPIC: 5.0}  # expected rates [Hz]
DRAIN_PERIOD_S = 0.05
"""How often a stopped recording takes its queued messages and asks whether the drain is over."""


def _qos_for(name: str, offered: Any = None) -> QoSProfile:
    """The subscription QoS for ``name``: the bench profile, or one matching an offered profile."""
    if name in (RIG_STATUS_TOPIC, ACTUATOR_STATUS):
        return STATUS
    if name == DIAGNOSTICS_TOPIC:
        return DIAGNOSTICS
    if name in KNOWN_TOPICS or offered is None:
        return SENSOR
    return matching(offered)


def _matched(sub: Any) -> int:
    """Publishers matched to a polled or a callback subscription."""
    if isinstance(sub, PolledSubscription):
        return sub.publisher_count()
    return int(sub.get_publisher_count())


def _spec(name: str, msgtype: str) -> TopicSpec:
    if name in (RIG_STATUS_TOPIC, ACTUATOR_STATUS):
        return TopicSpec(name=name, msgtype=msgtype, rate_hz=_SLOW[name], qos=(STATUS_QOS,))
    known = {t.name: t for t in RIG_TOPICS}
    if name in known:
        return known[name]
    return TopicSpec(name=name, msgtype=msgtype, rate_hz=_SLOW.get(name, 1000.0))


@dataclass
class _Recording:
    run_id: str
    writer: BagWriter
    since_ns: int  # the manifest's start: a polled message received earlier is not this run's
    stop_reason: str = ""
    drain: DrainState | None = None  # from the stop on
    final: RunEnd | None = None  # from the run's final /rig/actuator/status
    last_log: dict[str, int] = field(default_factory=dict)  # per polled topic, its last log time [ns]
    summarised: set[str] = field(default_factory=set)  # the nodes whose summary of this run is in the bag


class RecorderNode(BenchNode):
    """The recorder (see the module notes)."""

    def __init__(self) -> None:
        super().__init__("recorder")
        p = self.params
        p.declare_all(RECORDER_PARAMS)
        self.subs: dict[str, Any] = {}
        """Per topic, its subscription: a :class:`PolledSubscription` for a data topic, else a callback one."""
        self.types: dict[str, str] = {}
        self.recording: _Recording | None = None
        self.interfaces: Any = None
        self.last_bag = ""
        self.create_service(StartRun, RECORDER_START_SERVICE, self.on_start)
        self.create_service(StopRun, RECORDER_STOP_SERVICE, self.on_stop)
        self.create_timer(DRAIN_PERIOD_S, self.drain)
        self._discovery: Any = None
        self._poll_timer: Any = None
        self._run_status: Any = None

    # ------------------------------------------------------------------ lifecycle
    def configure(self) -> None:
        p = self.params
        self.interfaces = load_interfaces()
        folder = p.s("bag_dir")
        self.bag_dir = Path(folder) if folder else self.run_dir / "bags"
        self.max_loss = p.f("max_loss_s")
        self.drain_rule = DrainConfig(
            quiet=p.f("drain_quiet"), timeout=p.f("drain_timeout"), status_topics=frozenset(_SLOW)
        )
        for name, msgtype in KNOWN_TOPICS.items():
            self._subscribe(name, msgtype)
        self._run_status = self.create_subscription(RigStatus, ACTUATOR_STATUS, self.on_run_status, STATUS)
        self._discovery = self.create_timer(p.f("discovery_period"), self.discover)
        self._poll_timer = self.create_timer(p.f("poll_period"), self.poll)

    def cleanup(self) -> None:
        try:
            self._close(run_end(None, reason="recorder cleaned up during the recording"))
        finally:  # a bag that failed to close still leaves nothing subscribed
            for sub in self.subs.values():
                if isinstance(sub, PolledSubscription):
                    sub.destroy()
                elif sub is not None:
                    self.destroy_subscription(sub)
            self.subs.clear()
            if self._run_status is not None:  # made again at the next configure
                self.destroy_subscription(self._run_status)
                self._run_status = None
            for timer in (self._discovery, self._poll_timer):
                if timer is not None:
                    self.destroy_timer(timer)
            self._discovery = self._poll_timer = None

    def finish(self) -> None:
        self._close(run_end(None, reason="recorder stopped during the recording"))
        super().finish()

    def diagnostic_values(self) -> Mapping[str, str]:
        r = self.recording
        out = {"lifecycle": self.lifecycle, "topics": str(len(self.subs)), "last_bag": self.last_bag}
        if r is not None:
            out["run_id"] = r.run_id
            out.update({f"count{k}": str(v) for k, v in r.writer.counts.items()})
        return out

    # ------------------------------------------------------------------ topics
    def _subscribe(self, name: str, msgtype: str, offered: Any = None) -> None:
        if name in self.subs:
            return
        try:
            self.interfaces.type_hash(msgtype)
        except FosuspError as e:
            self.get_logger().warning(f"not recording {name}: {e}")
            self.subs[name] = None
            return
        self.types[name] = msgtype
        if name not in _SLOW:
            # A data topic comes at up to 1 kHz: taken in batches by poll(), not woken for each
            # message (bench_nodes/polled.py); its reader's history holds 2 s, the period 20 ms.
            self.subs[name] = PolledSubscription(self, self._ros_type(msgtype), name, _qos_for(name, offered), raw=True)
            return
        self.subs[name] = self.create_subscription(
            self._ros_type(msgtype),
            name,
            lambda data, topic=name: self.on_message(topic, data),
            _qos_for(name, offered),
            raw=True,
        )

    @staticmethod
    def _ros_type(msgtype: str) -> Any:
        import importlib

        pkg, _, cls = msgtype.split("/")
        return getattr(importlib.import_module(f"{pkg}.msg"), cls)

    def discover(self) -> None:
        for name, types in self.get_topic_names_and_types():
            if name in self.subs or not name.startswith(RIG_PREFIX) or not types:
                continue
            infos = self.get_publishers_info_by_topic(name)
            self._subscribe(name, types[0], infos[0].qos_profile if infos else None)
            r = self.recording
            if r is not None and self.subs.get(name) is not None and name not in r.writer.topics:
                r.writer.add_topic(_spec(name, types[0]))

    # ------------------------------------------------------------------ data
    def poll(self) -> None:
        """Take every data topic's queued messages; written with their receive times while recording.

        Outside a recording they are dropped, as a callback drops them, and so is what a reader
        received before the recording's start (``started_ns`` of its manifest). Within a topic
        the log times never go back.
        """
        r = self.recording
        for topic, sub in self.subs.items():
            if isinstance(sub, PolledSubscription):
                last = r.last_log.get(topic, 0) if r is not None else 0
                for data, received_ns in sub.take_received():
                    if r is not None and received_ns >= r.since_ns:
                        # A reliable repair arrives after messages sent later; the reader hands it
                        # over in order, and its log time is kept in that order too (a replay
                        # publishes by log time).
                        last = max(last, received_ns)
                        self._write(topic, last, data)
                if r is not None:
                    r.last_log[topic] = last

    def on_message(self, topic: str, data: bytes) -> None:
        self._write(topic, time.time_ns(), data)

    def _write(self, topic: str, log_time_ns: int, data: bytes) -> None:
        r = self.recording
        if r is None:
            return
        if topic not in r.writer.topics:
            r.writer.add_topic(_spec(topic, self.types[topic]))
        r.writer.write(topic, log_time_ns, data)
        if topic == SUMMARY_TOPIC:  # a few a run: read for the drain, which waits for every node's
            summary = deserialize_message(data, RunSummary)
            if summary.run_id == r.run_id:
                r.summarised.add(str(summary.node))

    def on_run_status(self, msg: RigStatus) -> None:
        r = self.recording
        if r is None or msg.run_id != r.run_id:
            return
        cause = StopCause.received(int(msg.cause), StopCause.NONE)
        end = run_end(int(msg.state), cause, reason=str(msg.reason))
        if end is not None:
            r.final = end

    def unmatched(self) -> list[str]:
        """Topics whose first messages a run started now would lose.

        A publisher this node's graph view shows but its subscription has not matched yet, and
        a required topic (parameter ``required_topics``) with no matched publisher at all: on a
        loaded machine discovery of one node's participant can trail another's by seconds, and
        a publisher not discovered yet is not counted by ``count_publishers`` either.
        """
        out = []
        for name, sub in self.subs.items():
            if sub is not None and _matched(sub) < self.count_publishers(name):
                out.append(name)
        for required in (t.strip() for t in self.params.s("required_topics").split(",")):
            if required and required not in out:
                sub = self.subs.get(required)
                if sub is None or _matched(sub) == 0:
                    out.append(required)
        return out

    # ------------------------------------------------------------------ run control
    def on_start(self, req: StartRun.Request, resp: StartRun.Response) -> StartRun.Response:
        resp.accepted, resp.duration = False, 0.0
        if self.lifecycle != "active":
            resp.code, resp.message = int(Refusal.NOT_ACTIVE), f"refused: the recorder is {self.lifecycle}, not active"
            return resp
        if self.recording is not None:
            resp.code, resp.message = int(Refusal.BUSY), f"refused: run {self.recording.run_id!r} is being recorded"
            return resp
        # A topic found by the discovery timer only after the run started would lose its first
        # messages (seen: /rig/daq/port, made in built mode, missed samples 0..22): look now.
        self.discover()
        unmatched = self.unmatched()
        if unmatched:
            resp.code = int(Refusal.NOT_READY)
            resp.message = f"not ready: publishers of {', '.join(unmatched)} are not matched yet"
            return resp
        run_id = req.run_id
        bad_id = run_id_problem(run_id)
        if bad_id is None and (self.bag_dir / run_id).exists():
            bag = self.bag_dir / run_id
            bad_id = f"run id {run_id!r} names a bag that exists already ({bag}): a bag is never overwritten"
        if bad_id is not None:
            resp.code, resp.message = int(Refusal.BAD_RUN_ID), f"refused: {bad_id}"
            return resp
        try:
            doc = load_yaml_text(req.spec_yaml, source="spec_yaml") if req.spec_yaml.strip() else {}
            if not isinstance(doc, dict) or set(doc) - {"manifest", "run_spec"}:
                raise ValueError("spec_yaml must be a mapping with 'manifest' and 'run_spec' only")
            fields = dict(doc.get("manifest") or {})
            for key in ("run_id", "started_ns", "ended_ns", "outcome", "reason", "cause"):
                if key in fields:
                    raise ValueError(f"manifest key {key!r} is filled in by the recorder")
            manifest = RunManifest(
                run_id=run_id, started_ns=time.time_ns(), spec_yaml=str(doc.get("run_spec") or ""), **fields
            )
            topics = [_spec(n, self.types[n]) for n, s in self.subs.items() if s is not None]
            drive = drive_attachment(manifest.spec_yaml, log_time_ns=manifest.started_ns)
            writer = BagWriter(
                self.bag_dir / run_id,
                manifest,
                topics=topics,
                interfaces=self.interfaces,
                max_loss_s=self.max_loss,
                attachments=() if drive is None else (drive,),
            )
        except (FosuspError, ValueError, TypeError) as e:  # a YamlError is a ValueError
            resp.code, resp.message = int(Refusal.BAD_SPEC), f"refused: {' '.join(str(e).split())}"
            return resp
        self.recording = _Recording(run_id, writer, since_ns=manifest.started_ns)
        resp.accepted, resp.code = True, int(Refusal.ACCEPTED)
        resp.message = str(writer.path)
        self.get_logger().info(f"recording {run_id} into {writer.path} ({len(topics)} topics)")
        return resp

    def on_stop(self, req: StopRun.Request, resp: StopRun.Response) -> StopRun.Response:
        r = self.recording
        if r is None:
            resp.accepted, resp.message = False, "no recording in progress"
            return resp
        if r.drain is None:
            r.stop_reason = req.reason or "stopped on request"
            r.drain = drain_start(self.drain_rule, now=time.monotonic(), counts=r.writer.counts)
        resp.accepted, resp.message = True, str(r.writer.path)
        return resp

    def drain(self) -> None:
        r = self.recording
        if r is None or r.drain is None:
            return
        self.poll()
        awaiting = self._summaries_awaited(r)
        decision, r.drain = drain_step(
            self.drain_rule, r.drain, now=time.monotonic(), counts=r.writer.counts, awaiting=awaiting
        )
        if decision.close:
            self._close(r.final or run_end(None, reason=r.stop_reason), why=decision.value)

    def _summaries_awaited(self, r: _Recording) -> int:
        """Run summaries not in the bag yet: one per other node that publishes them (this node has
        a summary publisher of its own, and writes none), once the run controller has ended the
        run (a refused run is summarised by no one)."""
        if r.final is None:
            return 0
        publishers = self.count_publishers(SUMMARY_TOPIC) - 1
        return max(0, publishers - len(r.summarised))

    def _close(self, end: RunEnd, *, why: str = "") -> None:
        r = self.recording
        if r is None:
            return
        self.recording = None
        path = r.writer.close(end.outcome, reason=end.reason, cause=end.cause)
        self.last_bag = str(path)
        summary = {"run_id": r.run_id, "outcome": end.outcome, "reason": end.reason, "cause": r.writer.manifest.cause}
        write_json(path / "recorder.json", {**summary, "counts": dict(r.writer.counts)})
        drained = f" (drain: {why})" if why else ""
        self.get_logger().info(f"closed {path}: {end.outcome}{drained} {dict(r.writer.counts)}")


def main(argv: list[str] | None = None) -> int:
    return run_node(RecorderNode, argv)


if __name__ == "__main__":
    sys.exit(main())
