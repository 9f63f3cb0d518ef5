"""The error of the bench graph and of every process the launcher runs beside it."""

from __future__ import annotations

from fosusp_core.errors import FosuspError

__all__ = ["GraphError"]


class GraphError(FosuspError, RuntimeError):
    """The graph cannot be brought up or used; ``str()`` says which node and why."""
