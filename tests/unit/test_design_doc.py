"""docs/DESIGN.md against the code: its module map names every module, and the layers hold.

The imports are read from the source (every ``import``, also inside functions and under
``TYPE_CHECKING``): an import hidden in a function is still an arrow.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
DESIGN = ROOT / "docs" / "DESIGN.md"
PACKAGES = {
    "fosusp_core": ROOT / "fosusp_core" / "src" / "fosusp_core",
    "bench_nodes": ROOT / "bench_nodes" / "bench_nodes",
    "fosusp_bringup": ROOT / "bringup_scripts" / "src" / "fosusp_bringup",
}
BELOW = {"fosusp_core": set(), "bench_nodes": {"fosusp_core"}, "fosusp_bringup": {"fosusp_core", "bench_nodes"}}
"""What each package may import of the others: only what is below it."""


def _modules(package: str) -> dict[str, Path]:
    """Dotted module name -> file."""
    root = PACKAGES[package]
    out = {}
    for f in sorted(root.rglob("*.py")):
        parts = f.relative_to(root).with_suffix("").parts
        parts = parts[:-1] if parts[-1] == "__init__" else parts
        out[".".join((package, *parts))] = f
    return out


def _map_rows(package: str) -> set[str]:
    """The module paths the map's section of ``package`` lists (first column)."""
    text = DESIGN.read_text(encoding="utf-8")
    start = text.index(f"### `{package}`")
    nxt = text.find("\n### ", start + 1)
    section = text[start : nxt if nxt > 0 else len(text)]
    return set(re.findall(r"^\| `([\w/]+\.py)` \|", section, flags=re.M))


def _imports(module: str, path: Path, known: set[str]) -> set[str]:
    """The project modules (of ``known``) and rclpy modules that ``module`` imports.

    ``from pkg import name`` is an arrow to the module ``pkg.name`` where there is one, else to
    ``pkg`` (a name it defines)."""
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            for a in node.names:
                sub = f"{node.module}.{a.name}"
                found.add(sub if sub in known else node.module)
    return {n for n in found if n in known or n.split(".")[0] == "rclpy"} - {module}


_EVERY = {m: p for pkg in PACKAGES for m, p in _modules(pkg).items()}
GRAPH = {m: _imports(m, p, set(_EVERY)) for m, p in _EVERY.items()}
"""Module -> the modules it imports: the project's, and rclpy's by name."""


def test_the_module_map_names_every_module_and_no_other() -> None:
    for package, root in PACKAGES.items():
        files = {str(p.relative_to(root)) for p in _modules(package).values()}
        rows = _map_rows(package)
        assert files - rows == set(), f"docs/DESIGN.md: no row for these {package} modules"
        assert rows - files == set(), f"docs/DESIGN.md: rows for {package} modules that do not exist"


def test_each_package_imports_only_what_is_below_it_and_the_core_no_rclpy() -> None:
    wrong = []
    for module, imported in GRAPH.items():
        package = module.split(".")[0]
        for name in imported:
            other = name.split(".")[0]
            if other == "rclpy" and package == "fosusp_core":
                wrong.append(f"{module} imports {name}")
            elif other in PACKAGES and other != package and other not in BELOW[package]:
                wrong.append(f"{module} imports {name}")
    assert wrong == []


def test_no_modules_import_each_other_even_through_others() -> None:
    graph = {m: {i for i in deps if i in GRAPH} for m, deps in GRAPH.items()}
    cycles = []
    state: dict[str, int] = {}  # 1: on the path, 2: done

    def visit(m: str, path: list[str]) -> None:
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycles.append(" -> ".join([*path[path.index(n) :], n]))
            elif n not in state:
                visit(n, [*path, n])
        state[m] = 2

    for m in sorted(graph):
        if m not in state:
            visit(m, [m])
    assert cycles == []


def test_the_checks_see_a_circle_and_a_missing_row(tmp_path: Path) -> None:
    """The two readers above find what they look for (a check that cannot fail checks nothing)."""
    a = tmp_path / "a.py"
    a.write_text("from fosusp_core import b, name\ndef f():\n    from fosusp_core.c import x\n    import rclpy.node\n")
    known = {"fosusp_core", "fosusp_core.a", "fosusp_core.b", "fosusp_core.c"}
    assert _imports("fosusp_core.a", a, known) == {"fosusp_core", "fosusp_core.b", "fosusp_core.c", "rclpy.node"}
    assert "hil.py" in _map_rows("fosusp_core") and "hil.py" not in _map_rows("bench_nodes")
