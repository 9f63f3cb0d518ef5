"""No module of the product over 800 lines (ruff has no module-length rule; functions are held to
60 statements by ruff's PLR0915, see ruff.toml).

The product is ``fosusp_core/src``, ``bringup_scripts/src`` and ``bench_nodes``; tests and
benchmarks are not held to the module limit.
"""

from __future__ import annotations

from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PRODUCT = ("fosusp_core/src", "bringup_scripts/src", "bench_nodes")
MAX_LINES = 800
# Colcon and setuptools write copies of the sources here; they are not the product's modules.
_GENERATED = {"build", "install", "log", "__pycache__"}


def _modules() -> dict[str, int]:
    """Line count of every product module, keyed by its path relative to ROOT."""
    out: dict[str, int] = {}
    for top in PRODUCT:
        for path in sorted((ROOT / top).rglob("*.py")):
            rel = path.relative_to(ROOT)
            if _GENERATED.isdisjoint(rel.parts) and not any(p.endswith(".egg-info") for p in rel.parts):
                out[rel.as_posix()] = len(path.read_text(encoding="utf-8").splitlines())
    return out


def test_the_product_is_where_this_test_looks() -> None:
    modules = _modules()
    for top in PRODUCT:
        assert any(name.startswith(top + "/") for name in modules), f"no module under {top}"


def test_no_product_module_is_over_800_lines() -> None:
    over = {name: n for name, n in _modules().items() if n > MAX_LINES}
    assert not over, "modules over 800 lines (split them by concept): " + ", ".join(
        f"{name} ({n} lines)" for name, n in sorted(over.items())
    )
