"""Parameter declarations with descriptors, ranges and set-time validation.

Every bench parameter is a :class:`fosusp_core.contract.ParamSpec` (name, type, default, range,
unit, description: written once, in the contract) and a node declares its tuple of them with
:meth:`Declarer.declare_all`. Each gets a description with its unit, a
``FloatingPointRange``/``IntegerRange`` the middleware enforces on every set (a params file at
start-up or a ``set_parameters`` call later), for a choice a list of allowed values checked by
an on-set callback, and for a bool the bool type. A bad value is refused with its name, the
value and the allowed range; at start-up that ends the process with exit code 2
(:func:`bench_nodes.runtime.run_node`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)

if TYPE_CHECKING:
    from collections.abc import Iterable

    from fosusp_core.contract import ParamSpec
    from rclpy.node import Node
    from rclpy.parameter import Parameter

__all__ = ["BadParameter", "Declarer"]


class BadParameter(ValueError):
    """A parameter value outside its allowed range (at declaration)."""


@dataclass
class _Choice:
    values: tuple[str, ...]


class Declarer:
    """Declares a node's parameters and validates text choices on every later set.

    Parameters
    ----------
    node : Node
        The node to declare on; a set-parameters callback is added to it.
    """

    def __init__(self, node: Node) -> None:
        self._node = node
        self._choices: dict[str, _Choice] = {}
        self._ranges: dict[str, str] = {}
        self._declared: set[str] = set()
        node.add_on_set_parameters_callback(self._validate)

    def _validate(self, params: list[Parameter[Any]]) -> SetParametersResult:
        for p in params:
            choice = self._choices.get(p.name)
            if choice is not None and p.value not in choice.values:
                allowed = ", ".join(repr(v) for v in choice.values)
                return SetParametersResult(successful=False, reason=f"{p.name} = {p.value!r}: must be one of {allowed}")
        return SetParametersResult(successful=True)

    def _declare(self, name: str, default: object, descriptor: ParameterDescriptor) -> object:
        from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

        self._declared.add(name)
        try:
            return self._node.declare_parameter(name, default, descriptor).value
        except InvalidParameterValueException as e:
            # The middleware's message names the range; add the unit-bearing description.
            raise BadParameter(
                f"{self._node.get_name()}: parameter {name}: {e}; allowed: {self._ranges.get(name, '')}"
            ) from e
        except InvalidParameterTypeException as e:
            kind = type(default).__name__
            raise BadParameter(
                f"{self._node.get_name()}: parameter {name} must be a {kind} ({e}); "
                f"write floats with a dot, e.g. 1.0; allowed: {self._ranges.get(name, '')}"
            ) from e

    def check_unknown(self) -> None:
        """Refuse parameters given (params file, command line) that the node does not declare.

        ROS ignores them silently; a misspelt key would then leave a default in force.
        """
        given = set(getattr(self._node, "_parameter_overrides", {}))
        unknown = sorted(given - self._declared - {"use_sim_time", "start_type_description_service"})
        if unknown:
            raise BadParameter(
                f"{self._node.get_name()}: unknown parameter {unknown[0]!r}; known: {', '.join(sorted(self._declared))}"
            )

    def given(self, name: str) -> bool:
        """True if ``name`` was set at start-up (params file or command line), not left at its default."""
        return name in getattr(self._node, "_parameter_overrides", {})

    def declare(self, spec: ParamSpec) -> object:
        """Declare ``spec`` on the node and return its value (the default or what start-up set).

        Raises
        ------
        BadParameter
            The value given at start-up is out of range, of the wrong type or not a choice.
        """
        if spec.kind in ("float", "int"):
            lo, hi = spec.lo, spec.hi
            assert lo is not None and hi is not None  # ParamSpec refuses a number without a range
            if spec.kind == "float":
                return self._number(spec.name, float(spec.default), lo, hi, spec.unit, spec.description)
            return self._integer(spec.name, int(spec.default), int(lo), int(hi), spec.description)
        if spec.kind == "choice":
            return self._choice(spec.name, str(spec.default), spec.choices, spec.description)
        if spec.kind == "bool":
            return self._flag(spec.name, bool(spec.default), spec.description)
        return self._text(spec.name, str(spec.default), spec.description)

    def declare_all(self, specs: Iterable[ParamSpec]) -> None:
        """Declare every spec of ``specs`` (a node's tuple in :mod:`fosusp_core.contract`), in order."""
        for spec in specs:
            self.declare(spec)

    def _number(self, name: str, default: float, lo: float, hi: float, unit: str, description: str) -> float:
        self._ranges[name] = f"{lo:g} .. {hi:g} {unit}"
        d = ParameterDescriptor(
            description=f"{description} [{unit}]",
            floating_point_range=[FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)],
        )
        return float(self._declare(name, float(default), d))  # type: ignore[arg-type]

    def _integer(self, name: str, default: int, lo: int, hi: int, description: str) -> int:
        self._ranges[name] = f"{lo} .. {hi}"
        d = ParameterDescriptor(
            description=description, integer_range=[IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
        )
        value = self._declare(name, int(default), d)
        assert isinstance(value, int)  # the middleware enforced the integer type
        return value

    def _choice(self, name: str, default: str, values: tuple[str, ...], description: str) -> str:
        self._choices[name] = _Choice(values)
        self._ranges[name] = "one of " + ", ".join(values)
        d = ParameterDescriptor(description=f"{description} (one of {', '.join(values)})")
        value = str(self._declare(name, default, d))
        if value not in values:  # a params-file override bypasses nothing, but say so plainly
            raise BadParameter(f"{self._node.get_name()}: parameter {name} = {value!r}: must be one of {values}")
        return value

    def _text(self, name: str, default: str, description: str) -> str:
        self._ranges[name] = "text"
        return str(self._declare(name, default, ParameterDescriptor(description=description)))

    def _flag(self, name: str, default: bool, description: str) -> bool:
        self._ranges[name] = "true or false"
        d = ParameterDescriptor(description=description, type=ParameterType.PARAMETER_BOOL)
        return bool(self._declare(name, bool(default), d))

    def get(self, name: str) -> object:
        """The parameter's current value (after any set since declaration)."""
        return self._node.get_parameter(name).value

    def f(self, name: str) -> float:
        """Current value of a float parameter."""
        return float(self._node.get_parameter(name).value)

    def i(self, name: str) -> int:
        """Current value of an integer parameter."""
        return int(self._node.get_parameter(name).value)

    def s(self, name: str) -> str:
        """Current value of a text parameter."""
        return str(self._node.get_parameter(name).value)
