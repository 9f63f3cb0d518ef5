"""rclpy inside the test process, for node tests that spin real nodes by hand (no child processes).

The ``ros`` fixture (``tests/conftest.py``) sets the isolated environment of ``ros_env`` first;
:class:`Ros` then initialises rclpy with the node parameters a test gives and spins an executor
until a condition holds or a deadline passes.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from rclpy.executors import SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


class Ros:
    """rclpy in this process, in the isolated environment of ``ros_env``; nodes spun by hand."""

    def __init__(self) -> None:
        self.executor: SingleThreadedExecutor | None = None
        self.nodes: list[Any] = []

    def init(self, **params: Any) -> None:
        args = ["test", "--ros-args"]
        for k, v in params.items():
            args += ["-p", f"{k}:={v}"]
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
        self.executor = SingleThreadedExecutor()

    def add(self, node: Any) -> Any:
        assert self.executor is not None
        self.executor.add_node(node)
        self.nodes.append(node)
        return node

    def spin_until(self, done: Callable[[], bool], timeout: float = 5.0) -> bool:
        assert self.executor is not None
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if done():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return done()

    def close(self) -> None:
        if self.executor is not None:
            self.executor.shutdown(timeout_sec=1.0)
        for node in self.nodes:
            node.destroy_node()
        if rclpy.ok():
            rclpy.shutdown()
