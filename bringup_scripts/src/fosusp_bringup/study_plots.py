"""The figures of the parameter studies: sweeps, Pareto fronts and tolerance draws.

One PNG per objective of a sweep (heatmaps with contours for two axes, curves for one,
histograms for random draws), the front of ``fosusp optimize`` and the draws of ``fosusp
tolerance``. The base design is marked in every panel; points where a band has no peak (its
largest gain at the band's edge) are marked and named (:data:`EDGE_LABEL`). Figures are drawn
on bare matplotlib Figures with the Agg canvas (no pyplot, no GUI) and written atomically.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from fosusp_core.atomic_files import atomic_open
from fosusp_core.quarter_car import INDICES, LABELS
from fosusp_core.study import FLAG_UNIT, Grid, Random, Study, Values
from fosusp_core.sweep import SweepResult, evaluate_point

if TYPE_CHECKING:
    from fosusp_core.design import ParetoResult
    from fosusp_core.tolerance import ToleranceResult
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from numpy.typing import NDArray

__all__ = ["EDGE_LABEL", "save_figure", "plot_sweep", "plot_pareto", "plot_tolerance"]

_DPI = 110

EDGE_LABEL = "no peak: the gain at the band's edge"
"""Legend of the points a figure marks where a band has no peak (``*_at_edge``)."""


def _edge_mask(columns: Mapping[str, Any], gains: Sequence[str]) -> NDArray[np.bool_] | None:
    """The points where a band of one of the gain columns ``gains`` (``*_lf_gain``) has no peak, or ``None``."""
    flags = [c.replace("_gain", "_at_edge") for c in gains if c.endswith(("_lf_gain", "_hf_gain"))]
    masks = [np.asarray(columns[f], dtype=bool) for f in flags if f in columns]
    mask = np.logical_or.reduce(masks) if masks else None
    return mask if mask is not None and mask.any() else None


def _figure(rows: int, cols: int, *, w: float, h: float) -> tuple[Figure, list[list[Axes]]]:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(w * cols, 0.8 + h * rows), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(rows, cols, squeeze=False)
    return fig, [list(r) for r in axes]


def _column_label(column: str, unit: str) -> str:
    index = next((i for i in INDICES if column.startswith(i)), None)
    what = column[len(index) + 1 :].replace("_", " ") if index else column
    head = LABELS[index] if index else ""
    return f"{head} {what} [{unit}]".strip()


def _param_label(study: Study, name: str) -> str:
    return f"{name} [{study.units()[name]}]"


def _few_xticks(ax: Axes) -> None:
    """At most 5 x ticks: a spread of a fraction of a percent needs 5-6 digits a tick, and matplotlib's
    default count ran them together (``1.217751.22001``)."""
    from matplotlib.ticker import MaxNLocator

    ax.xaxis.set_major_locator(MaxNLocator(nbins=4))


def save_figure(fig: Figure, path: Path) -> Path:
    """Write ``fig`` to ``path`` atomically (its format from the suffix); returns ``path``."""
    with atomic_open(path, "wb", parents=True) as f:
        fig.savefig(f, dpi=_DPI, format=path.suffix.removeprefix(".") or "png")
    return path


def _minimum(values: NDArray[np.float64], edge: NDArray[np.bool_] | None) -> int | None:
    """Index of the least value among the points with a peak (``edge``: those without), or ``None``.

    A gain at the band's edge is no peak: its value is where the band was cut, not an optimum.

    >>> _minimum(np.array([1.0, 2.0, 3.0]), np.array([True, False, False]))
    1
    >>> _minimum(np.array([1.0, 2.0]), np.array([True, True])) is None
    True
    """
    ok = np.isfinite(values) & (np.ones(values.shape, dtype=bool) if edge is None else ~edge)
    return int(np.flatnonzero(ok)[np.argmin(values[ok])]) if ok.any() else None


def plot_sweep(study: Study, res: SweepResult, out: Path, stem: str) -> list[Path]:
    """One PNG per objective: heatmaps with contours (2-D), curves (1-D) or histograms (random).

    The base design (the paper's Table 1 for ``fo_isd``) is marked in every panel, and each
    panel's minimum too.
    """
    axes = [p for p in study.parameters if isinstance(p, (Grid, Values))]
    random = any(isinstance(p, Random) for p in study.parameters)
    base = study.base_values()
    base_obj = evaluate_point(study)
    units = study.units()
    label = study.base_car().name
    paths = []
    for obj in study.objectives:
        cols = [c for c, u in obj.columns() if u not in ("Hz", FLAG_UNIT)]  # peak frequencies, flags: marked
        if random or not axes or len(axes) > 2:
            fig = _histograms(study, res, cols, base_obj, units)
        elif len(axes) == 1:
            fig = _curves(study, res, axes[0], cols, base, base_obj, units, label)
        else:
            fig = _heatmaps(study, res, (axes[0], axes[1]), cols, base, units, label)
        road = f", ISO 8608 class {study.road_class} at {study.speed:g} m/s" if obj.name.startswith("rms") else ""
        fig.suptitle(f"{study.name}: {obj.name}{road}")
        paths.append(save_figure(fig, out / f"{stem}.{obj.name}.png"))
    return paths


def _is_log(p: Grid | Values) -> bool:
    return isinstance(p, Grid) and p.scale == "log"


def _curves(
    study: Study,
    res: SweepResult,
    axis: Grid | Values,
    cols: Sequence[str],
    base: dict[str, float],
    base_obj: dict[str, float],
    units: dict[str, str],
    label: str,
) -> Figure:
    ncols = 3 if len(cols) % 3 == 0 else 1
    nrows = math.ceil(len(cols) / ncols)
    fig, grid = _figure(nrows, ncols, w=4.2 if ncols == 3 else 7.0, h=2.8)
    x = np.asarray(res.column(axis.name), dtype=float)
    order = np.argsort(x, kind="stable")
    for k, c in enumerate(cols):
        ax = grid[k // ncols][k % ncols]
        y = np.asarray(res.column(c), dtype=float)
        ax.plot(x[order], y[order], color="C0", lw=1.5)
        edge = _edge_mask(res.table.columns, [c])
        if edge is not None:
            ax.plot(x[edge], y[edge], "o", mfc="none", color="C1", ms=9, mew=1.5, zorder=5, label=EDGE_LABEL)
        i = _minimum(y, edge)
        if i is not None:
            ax.plot(x[i], y[i], "v", color="C2", ms=7, label=f"minimum at {x[i]:.4g}")
        ax.axvline(base[axis.name], color="C3", ls="--", lw=1)
        ax.plot(base[axis.name], base_obj[c], "*", color="C3", ms=11, label=f"{label}: {base[axis.name]:.4g}")
        if _is_log(axis):
            ax.set_xscale("log")
        ax.set_xlabel(_param_label(study, axis.name))
        ax.set_ylabel(_column_label(c, units[c]))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    for k in range(len(cols), nrows * ncols):
        grid[k // ncols][k % ncols].set_visible(False)
    return fig


def _heatmaps(
    study: Study,
    res: SweepResult,
    axes: tuple[Grid | Values, Grid | Values],
    cols: Sequence[str],
    base: dict[str, float],
    units: dict[str, str],
    label: str,
) -> Figure:
    ncols = min(3, len(cols))
    nrows = math.ceil(len(cols) / ncols)
    fig, grid = _figure(nrows, ncols, w=4.4, h=3.6)
    shape = tuple(len(a.values()) for a in axes)
    x = np.asarray(res.column(axes[0].name), dtype=float).reshape(shape)[:, 0]
    y = np.asarray(res.column(axes[1].name), dtype=float).reshape(shape)[0, :]
    for k, c in enumerate(cols):
        ax = grid[k // ncols][k % ncols]
        z = np.asarray(res.column(c), dtype=float).reshape(shape).T  # rows along the second parameter
        mesh = ax.pcolormesh(x, y, z, shading="auto", cmap="viridis")
        cs = ax.contour(x, y, z, levels=8, colors="k", linewidths=0.6)
        ax.clabel(cs, fontsize=6, fmt="%.4g")
        fig.colorbar(mesh, ax=ax, label=_column_label(c, units[c]))
        edge = _edge_mask(res.table.columns, [c])
        if edge is not None:
            at = edge.reshape(shape).T
            xx, yy = np.meshgrid(x, y)
            ax.plot(xx[at], yy[at], "o", mfc="none", color="C1", ms=4, label=EDGE_LABEL)
        least = _minimum(z.ravel(), None if edge is None else edge.reshape(shape).T.ravel())
        if least is not None:
            j, i = np.unravel_index(least, z.shape)
            ax.plot(x[i], y[j], "x", color="w", ms=9, mew=2, label="minimum")
        ax.plot(base[axes[0].name], base[axes[1].name], "*", color="C3", mec="w", ms=13, label=label)
        if _is_log(axes[0]):
            ax.set_xscale("log")
        if _is_log(axes[1]):
            ax.set_yscale("log")
        ax.set_xlabel(_param_label(study, axes[0].name))
        ax.set_ylabel(_param_label(study, axes[1].name))
        ax.legend(fontsize=7, loc="upper right")
    for k in range(len(cols), nrows * ncols):
        grid[k // ncols][k % ncols].set_visible(False)
    return fig


def _histograms(
    study: Study, res: SweepResult, cols: Sequence[str], base_obj: dict[str, float], units: dict[str, str]
) -> Figure:
    ncols = min(3, len(cols))
    nrows = math.ceil(len(cols) / ncols)
    fig, grid = _figure(nrows, ncols, w=4.2, h=2.8)
    for k, c in enumerate(cols):
        ax = grid[k // ncols][k % ncols]
        y = np.asarray(res.column(c), dtype=float)
        _, bins, _ = ax.hist(y, bins=40, color="C0", alpha=0.8)
        edge = _edge_mask(res.table.columns, [c])
        if edge is not None:
            ax.hist(y[edge], bins=list(bins), color="C1", alpha=0.8, label=EDGE_LABEL)
        ax.axvline(base_obj[c], color="C3", ls="--", label="nominal")
        _few_xticks(ax)
        ax.set_xlabel(_column_label(c, units[c]))
        ax.set_ylabel("count")
        ax.legend(fontsize=7)
    for k in range(len(cols), nrows * ncols):
        grid[k // ncols][k % ncols].set_visible(False)
    return fig


def plot_pareto(study: Study, res: ParetoResult, path: Path) -> Path:
    """Pairwise projections of the front (coloured by the remaining objective), base design marked."""
    units = study.units()
    objs = list(res.objectives)
    pairs = [(i, j) for i in range(len(objs)) for j in range(i + 1, len(objs))]
    fig, grid = _figure(1, len(pairs), w=4.4, h=3.8)
    front = res.front_objectives()
    ev = np.column_stack([np.asarray(res.evaluated.columns[c], dtype=float) for c in objs])
    label = study.base_car().name
    for k, (i, j) in enumerate(pairs):
        ax = grid[0][k]
        ax.scatter(ev[:, i], ev[:, j], s=3, color="0.85", label="evaluated", rasterized=True)
        rest = [m for m in range(len(objs)) if m not in (i, j)]
        colour: Any = front[:, rest[0]] if rest else "C0"
        cmap = "viridis" if rest else None  # two objectives: one colour, no colour map
        sc = ax.scatter(front[:, i], front[:, j], s=8, c=colour, cmap=cmap, label="Pareto front")
        edge = _edge_mask(res.front.columns, [objs[i], objs[j]])
        if edge is not None:
            ax.plot(front[edge, i], front[edge, j], "o", mfc="none", color="C1", ms=6, label=EDGE_LABEL)
        if rest:
            fig.colorbar(sc, ax=ax, label=_column_label(objs[rest[0]], units[objs[rest[0]]]))
        ax.plot(res.baseline[objs[i]], res.baseline[objs[j]], "*", color="C3", mec="k", ms=14, label=label)
        ax.plot(
            res.common_point[objs[i]],
            res.common_point[objs[j]],
            "D",
            color="w",
            mec="k",
            ms=7,
            label=f"best common gain ({100 * res.common_gain:+.1f} %)",
        )
        lo_x, hi_x = np.percentile(front[:, i], [0, 100])
        lo_y, hi_y = np.percentile(front[:, j], [0, 100])
        pad_x, pad_y = 0.15 * (hi_x - lo_x or 1.0), 0.15 * (hi_y - lo_y or 1.0)
        bx, by = res.baseline[objs[i]], res.baseline[objs[j]]
        ax.set_xlim(min(lo_x, bx) - pad_x, max(hi_x, bx) + pad_x)
        ax.set_ylim(min(lo_y, by) - pad_y, max(hi_y, by) + pad_y)
        ax.set_xlabel(_column_label(objs[i], units[objs[i]]))
        ax.set_ylabel(_column_label(objs[j], units[objs[j]]))
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(f"{study.name}: Pareto front over {', '.join(res.names)} ({len(res.front)} points)")
    return save_figure(fig, path)


def plot_tolerance(study: Study, res: ToleranceResult, path: Path) -> Path:
    """Histogram of each index (nominal and 5/95 % marked) over the variance share per component."""
    units = study.units()
    cols = list(res.columns)
    fig, grid = _figure(2, len(cols), w=4.2, h=2.9)
    names = [p.name for p in res.parameters]
    for k, c in enumerate(cols):
        d = res.distributions[k]
        ax = grid[0][k]
        y = np.asarray(res.sweep.column(c), dtype=float)
        _, bins, _ = ax.hist(y[np.isfinite(y)], bins=40, color="C0", alpha=0.8)  # a peak frequency: its peaks
        edge = _edge_mask(res.sweep.table.columns, [c])
        if edge is not None:
            ax.hist(y[edge], bins=list(bins), color="C1", alpha=0.8, label=EDGE_LABEL)
        ax.axvline(d.nominal, color="C3", ls="--", label="nominal")
        for q in (d.p05, d.p95):
            ax.axvline(q, color="k", ls=":", lw=1)
        _few_xticks(ax)
        ax.set_xlabel(_column_label(c, units[c]))
        ax.set_ylabel("count")
        ax.set_title(f"std {d.std:.3g} ({100 * d.cv:.2f} %)", fontsize=9)
        ax.legend(fontsize=7)
        share = {s.parameter: s.share for s in res.sensitivities if s.column == c}
        bx = grid[1][k]
        vals = [100 * share[n] for n in names]
        bx.barh(range(len(names)), vals, color=["C3" if n == res.dominant(c) else "C0" for n in names])
        bx.set_yticks(range(len(names)), names, fontsize=8)
        bx.invert_yaxis()
        bx.set_xlabel("share of variance [%] (R^2 split by SRC^2)")
        bx.set_title(f"linear R^2 = {res.r2[c]:.3f}", fontsize=9)
    items = [f"{p.name} {p.describe()}" for p in res.parameters]
    spreads = "\n".join("; ".join(items[i : i + 4]) for i in range(0, len(items), 4))
    fig.suptitle(f"{study.name}: {res.sweep.n_points} draws\n{spreads}", fontsize=9)
    return save_figure(fig, path)
