"""Subscriptions that no executor serves: their messages wait in the DDS reader until taken.

An off-loop reader of a 1 kHz stream (the DAQ recording the simulated rig's samples, the
actuator pacing its commands on them) does not need each sample the moment it is published.
Served by the executor, every sample wakes its process: a context switch, the executor's
dispatch and a Python callback, on the same two cores the closed loop needs at that moment.
Measured here in lockstep, the DAQ spent 164 us and the actuator 241 us of CPU per sample that
way. A :class:`PolledSubscription` lives on a hidden helper node of the same context (the same
DDS participant) that is never added to an executor, so nothing wakes on a sample; the node's
timer takes everything queued at once (``rcl_take`` in a loop), as rclcpp's
``Subscription::take`` pattern does.

Delivery is unchanged: the reader is RELIABLE and acknowledges samples as they enter its
history, not when they are taken, so a writer never waits on a polling reader; the history
depth (:data:`bench_nodes.qos.STALL_BUDGET_S`) must hold what arrives between two polls.
"""

from __future__ import annotations

import itertools
import weakref
from typing import TYPE_CHECKING, Any, Generic, TypeVar

from rclpy.node import Node

if TYPE_CHECKING:
    from rclpy.qos import QoSProfile

__all__ = ["PolledSubscription", "destroy_owned", "owner_name"]

MsgT = TypeVar("MsgT")
_ids = itertools.count()
_POLLED = "_polled_"
_OWNED: weakref.WeakKeyDictionary[Node, list[PolledSubscription[Any]]] = weakref.WeakKeyDictionary()


def owner_name(node_name: str) -> str:
    """The node a reader found in the graph belongs to: a helper node's owner, else itself."""
    if node_name.startswith("_") and _POLLED in node_name:
        return node_name[1:].rsplit(_POLLED, 1)[0]
    return node_name


class PolledSubscription(Generic[MsgT]):
    """A subscription to ``topic`` whose messages are taken with :meth:`take`, never delivered.

    Parameters
    ----------
    owner : Node
        The node it belongs to; the helper node (``_<owner>_polled_<n>``, hidden from
        ``ros2 node list``) shares its context.
    msg_type : type
        The message class.
    topic : str
        The topic name (absolute).
    qos : QoSProfile
        As for any subscription; the depth must hold a poll period of messages.
    raw : bool
        Take the messages as their serialised CDR bytes (no deserialisation), as a recorder does.
    """

    def __init__(self, owner: Node, msg_type: type[MsgT], topic: str, qos: QoSProfile, *, raw: bool = False) -> None:
        self.topic = topic
        self.raw = raw
        self._node: Node | None = Node(
            f"_{owner.get_name()}{_POLLED}{next(_ids)}",
            context=owner.context,
            use_global_arguments=False,
            enable_rosout=False,
            start_parameter_services=False,
        )
        self._type = msg_type
        self._sub = self._node.create_subscription(msg_type, topic, _never, qos, raw=raw)
        owned = _OWNED.setdefault(owner, [])
        owned[:] = [s for s in owned if s._node is not None]
        owned.append(self)

    def _take(self, limit: int | None) -> list[tuple[Any, Any]]:
        out: list[tuple[Any, Any]] = []
        if self._node is None:
            return out
        handle = self._sub.handle
        with handle:
            while limit is None or len(out) < limit:
                got = handle.take_message(self._type, self.raw)
                if got is None:
                    break
                out.append(got)
        return out

    def take(self, limit: int | None = None) -> list[MsgT]:
        """Every message queued (at most ``limit``), oldest first; empty when none is.

        With ``raw`` the messages are their CDR bytes, as they arrived.
        """
        return [msg for msg, _ in self._take(limit)]

    def take_received(self, limit: int | None = None) -> list[tuple[Any, int]]:
        """As :meth:`take`, each message with the time its reader received it [ns, system clock].

        That is when it arrived, not when it was taken: a message's time does not depend on the
        poll period.
        """
        return [(msg, int(info["received_timestamp"])) for msg, info in self._take(limit)]

    def publisher_count(self) -> int:
        """Publishers matched to this subscription."""
        return 0 if self._node is None else int(self._sub.get_publisher_count())

    def destroy(self) -> None:
        """Remove the subscription and its helper node (idempotent)."""
        if self._node is not None:
            self._node.destroy_node()
            self._node = None


def destroy_owned(owner: Node) -> None:
    """Destroy every polled subscription made for ``owner`` (idempotent).

    A node being destroyed calls it: a helper node left alive would keep the process's DDS
    participant, and its shared memory, alive past the node (a bench node destroys its helpers
    when it deactivates or cleans up, but not on an exception that ends its spin).
    """
    for sub in _OWNED.pop(owner, []):
        sub.destroy()


def _never(msg: object) -> None:  # pragma: no cover - no executor ever serves the helper node
    raise AssertionError("a polled subscription was served by an executor")
