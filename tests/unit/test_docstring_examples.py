"""Every module's docstring examples hold (the Examples sections are part of the API docs)."""

from __future__ import annotations

import doctest
import importlib
import pkgutil
from types import ModuleType

import pytest

PACKAGES = ("fosusp_core", "fosusp_bringup", "bench_nodes")


def _modules() -> list[str]:
    names: list[str] = []
    for package in PACKAGES:
        root = importlib.import_module(package)
        names.append(package)
        walked = pkgutil.walk_packages(root.__path__, prefix=f"{package}.")
        names += [m.name for m in walked if not m.name.endswith(".__main__")]  # importing it runs the CLI
    return sorted(names)


MODULES = _modules()

LEAST = {
    "fosusp_core.stretches": 2,
    "fosusp_core.metrics": 6,
    "fosusp_core.road": 4,
    "fosusp_core.drive_limit": 5,
    "fosusp_core.current_forecast": 3,
    "fosusp_core.records._drain": 1,
    "fosusp_core.records._manifest": 1,
    "fosusp_bringup.current_check": 3,
    "fosusp_bringup.record_holes": 1,
    "fosusp_bringup.campaign_plots": 1,
}
"""Modules whose examples are their main documentation: this many at least, so none goes unnoticed."""


def test_the_three_packages_are_walked() -> None:
    # A walk that found nothing would pass every example vacuously.
    assert len(MODULES) > 100
    assert {"fosusp_core.fotf", "fosusp_bringup.graph", "bench_nodes.backends.nidaqmx_preflight"} <= set(MODULES)
    assert set(LEAST) <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_the_examples_hold(name: str) -> None:
    module: ModuleType = importlib.import_module(name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)  # failures go to stdout
    assert result.failed == 0, f"{name}: {result.failed} of {result.attempted} examples failed (see the output)"
    least = LEAST.get(name, 0)
    assert result.attempted >= least, f"{name}: {result.attempted} examples, at least {least} expected"
