"""The error of the bench graph and of every process the launcher runs beside it.

:attr:`GraphError.failure` says what kind of failure it is (:class:`GraphFailure`): a client of
the session (a drive-iteration loop, a live view) decides on it, never on the text, which is for
people and names the node, the value and the log.
"""

from __future__ import annotations

from enum import IntEnum

from fosusp_core.errors import FosuspError

__all__ = ["GraphError", "GraphFailure"]


class GraphFailure(IntEnum):
    """What kind of failure a :class:`GraphError` is."""

    OTHER = 0
    """None of the kinds below."""
    MISUSE = 1
    """A call the session or graph cannot take: out of order (a run before ``start()``,
    ``close()`` from the run's own callback) or with options that do not go together."""
    FOLDER = 2
    """A folder or lock file that cannot be made or opened."""
    DOMAIN_IN_USE = 3
    """Another bench graph on this machine runs in the ROS domain asked for."""
    NODE_EXITED = 4
    """A node's process ended while the graph needed it: bring-up, a run's start, a
    reconfiguration (its log tells why)."""
    NOT_UP = 5
    """A node, or the rig's ARMED, did not come within its time (the startup timeout, or the
    reconfiguration's)."""
    TRANSITION_FAILED = 6
    """A node failed a lifecycle transition (configure, activate, deactivate, cleanup)."""
    PARAMETER_REFUSED = 7
    """A node refused a parameter value."""
    SERVICE = 8
    """A bench service was not there, or did not answer, in time."""
    GRAPH_DOWN = 9
    """The session's graph broke earlier: close the session."""
    RECONFIGURE = 10
    """A reconfiguration was refused or failed (the nodes are back on their earlier values)."""
    RUN_REFUSED = 11
    """The bench refused a run (``RunRefused.code`` says why)."""
    RUN_FAILED = 12
    """A run the command needed did not finish (``fosusp demo``)."""
    RECORDER = 13
    """The recorder cannot be brought up, refused a recording, exited, did not answer in time or
    did not close a bag in time."""
    EMULATION_REFUSED = 14
    """Emulate mode cannot run on this bench for this strut."""

    @property
    def label(self) -> str:
        """The kind as a word: its name in lower case."""
        return self.name.lower()


class GraphError(FosuspError, RuntimeError):
    """The graph cannot be brought up or used; ``str()`` says which node and why.

    Parameters
    ----------
    message : str
        One line for people.
    failure : GraphFailure, optional
        What kind of failure it is (default: the class's own, :attr:`failure`).

    Examples
    --------
    >>> err = GraphError("start() the session first", failure=GraphFailure.MISUSE)
    >>> err.failure is GraphFailure.MISUSE, str(err)
    (True, 'start() the session first')
    """

    failure: GraphFailure = GraphFailure.OTHER
    """What kind of failure it is: decide on this, never on the text."""

    def __init__(self, message: str, *, failure: GraphFailure | None = None) -> None:
        super().__init__(message)
        if failure is not None:
            self.failure = failure
