"""Acquisition backends of daq_node, by name (the ``backend`` parameter picks one at bring-up)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

from bench_nodes.backends.protocol import AcquisitionBackend, BackendError

if TYPE_CHECKING:
    from rclpy.node import Node

__all__ = ["BACKENDS", "make_backend"]


def _sim(node: Node) -> AcquisitionBackend:
    from bench_nodes.backends.sim_rig import SimRigBackend

    return SimRigBackend(node)


def _nidaqmx(node: Node) -> AcquisitionBackend:
    # Imported only when chosen: the simulated graph never loads nidaqmx. The bench file comes
    # with DaqConfig.device["bench"] at configure; blocks are taken off on the executor (pump).
    from bench_nodes.backends.nidaqmx_backend import NidaqmxBackend

    return NidaqmxBackend(deliver="executor")


BACKENDS: dict[str, Callable[[Node], AcquisitionBackend]] = {"sim": _sim, "nidaqmx": _nidaqmx}
"""The acquisition backends by name: ``sim`` (the simulated rig) and ``nidaqmx`` (the lab's cDAQ)."""


def make_backend(name: str, node: Node) -> AcquisitionBackend:
    """The backend called ``name`` for ``node``."""
    try:
        factory = BACKENDS[name]
    except KeyError as err:
        raise BackendError(f"no acquisition backend {name!r} in this build; available: {', '.join(BACKENDS)}") from err
    return factory(node)
