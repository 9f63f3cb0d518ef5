"""Bringing a graph's node processes up: each configured as soon as it is up, then all activated.

:func:`bring_up_nodes` waits for each node's lifecycle services on a thread of its own and
configures the node as soon as they answer, so that one node's start-up and configure (the
circuit model's filters, the rig's model) overlap the others'. Activation then goes in the
graph's bring-up order (:data:`~fosusp_bringup.graph_config.NODES`). A failure is reported for
the first node in that order that failed, in the node's own words.

:class:`BesideProcess` is a process a graph starts beside its nodes (the session's recorder,
:class:`~fosusp_bringup.recording.NodeProcess`): spawned with them, brought up after them.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

from fosusp_bringup.graph_error import GraphError, GraphFailure

if TYPE_CHECKING:
    from fosusp_bringup.launcher_node import _Monitor

__all__ = ["BesideProcess", "NodeReasons", "bring_up_nodes"]


class BesideProcess(Protocol):
    """A process started beside a graph's nodes (:class:`~fosusp_bringup.recording.NodeProcess`)."""

    name: str
    """Its node's name: its lifecycle services are ``/<name>/...``."""

    def spawn(self) -> None:
        """Start the process, unconfigured."""

    def bring_up(self, timeout: float = 60.0) -> None:
        """Configure and activate it; on failure it is stopped and the error raised."""

    def shutdown(self, timeout: float = 10.0) -> bool:
        """Stop it; True if it had to be killed."""


@dataclass(frozen=True)
class NodeReasons:
    """How the graph checks and explains its nodes during a bring-up.

    Attributes
    ----------
    check_alive : callable
        Raises the :class:`GraphError` of a node that has exited.
    failure : callable
        Node name -> why its transition failed (its /diagnostics ERROR or its log's tail).
    log_of : callable
        Node name -> `` (log: PATH)``, for an error about it.
    """

    check_alive: Callable[[], None]
    failure: Callable[[str], str]
    log_of: Callable[[str], str]


def bring_up_nodes(
    monitor: _Monitor, names: Sequence[str], *, deadline: float, startup_timeout: float, reasons: NodeReasons
) -> None:
    """Configure each node of ``names`` once it is up, then activate them in order.

    Parameters
    ----------
    monitor : _Monitor
        The launcher's node, which calls the nodes' lifecycle services.
    names : sequence of str
        The nodes, in bring-up order.
    deadline : float
        When the bring-up must be over (``time.monotonic``) [s].
    startup_timeout : float
        The configured bring-up time, for the error [s].
    reasons : NodeReasons
        The graph's checks and explanations of its nodes.

    Raises
    ------
    GraphError
        ``NOT_UP``: a node did not come up by ``deadline``; ``TRANSITION_FAILED``: one failed to
        configure or activate; ``NODE_EXITED``: one exited. The first node in ``names`` that failed.
    """
    from lifecycle_msgs.msg import Transition

    given_up = threading.Event()
    pool = ThreadPoolExecutor(max_workers=max(1, len(names)), thread_name_prefix="fosusp-configure")
    try:
        configured = [
            pool.submit(_configure_when_up, monitor, name, deadline, startup_timeout, reasons, given_up)
            for name in names
        ]
        for future in configured:
            future.result()
    finally:
        given_up.set()  # the threads still waiting for a node end
        pool.shutdown(wait=True)
    for name in names:
        reasons.check_alive()
        left = max(1.0, deadline - time.monotonic())
        if not monitor.change_state(name, Transition.TRANSITION_ACTIVATE, left, check=reasons.check_alive):
            raise GraphError(
                f"node {name} failed to activate: {reasons.failure(name)}{reasons.log_of(name)}",
                failure=GraphFailure.TRANSITION_FAILED,
            )


def _configure_when_up(
    monitor: _Monitor,
    name: str,
    deadline: float,
    startup_timeout: float,
    reasons: NodeReasons,
    given_up: threading.Event,
) -> None:
    """Wait for node ``name``'s lifecycle services, then configure it (a thread of :func:`bring_up_nodes`)."""
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState

    while not monitor.wait_matched(ChangeState, f"/{name}/change_state", 0.1):
        reasons.check_alive()
        if given_up.is_set():  # another node failed: the bring-up is over
            return
        if time.monotonic() > deadline:
            raise GraphError(
                f"node {name} did not come up within {startup_timeout:g} s{reasons.log_of(name)}",
                failure=GraphFailure.NOT_UP,
            )
    left = max(1.0, deadline - time.monotonic())
    if not monitor.change_state(name, Transition.TRANSITION_CONFIGURE, left, check=reasons.check_alive):
        raise GraphError(
            f"node {name} failed to configure: {reasons.failure(name)}{reasons.log_of(name)}",
            failure=GraphFailure.TRANSITION_FAILED,
        )
