"""The identification fit's start: linear least squares before the nonlinear fit.

A weighted complex nonlinear least-squares fit (:func:`fosusp_core.identify.identify`) needs a
start near the optimum. For the coefficient form, :func:`levy_start` fits
``Z D = (k / s + c + b s) D + Ke N`` (linear in the coefficients for fixed orders) over a grid
of orders, Levy's linearisation followed by one Sanathanan-Koerner reweighting by ``1 / |D|``;
:func:`mechanics_start` takes ``k``, ``c`` and ``b`` by linear least squares with the network
held. Both weight each estimate by ``1 / std``, as the fit does.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fosusp_core.frf import FRF
    from fosusp_core.strut_models import StrutModel

__all__ = ["ORDER_GRID", "jw", "levy_start", "mechanics_start", "weights"]

ORDER_GRID = np.round(np.arange(0.1, 1.95, 0.15), 2)
"""The orders alpha, beta the coefficient form's start is tried at."""


def jw(f_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
    out: NDArray[np.complex128] = (2j * np.pi * np.asarray(f_hz, dtype=float)).astype(np.complex128)
    return out


def weights(frf: FRF) -> NDArray[np.float64]:
    out: NDArray[np.float64] = 1.0 / np.maximum(frf.std, 1e-300)
    return out


def _solve(
    rows: NDArray[np.complex128] | NDArray[np.float64], rhs: NDArray[np.complex128] | NDArray[np.float64]
) -> NDArray[np.float64]:
    a = np.vstack([rows.real, rows.imag])
    y = np.concatenate([rhs.real, rhs.imag])
    scale = np.linalg.norm(a, axis=0)
    scale[scale == 0] = 1.0
    x, *_ = np.linalg.lstsq(a / scale, y, rcond=None)
    out: NDArray[np.float64] = x / scale
    return out


def mechanics_start(
    model: StrutModel, theta: NDArray[np.float64], frf: FRF, factor: NDArray[np.complex128] | None, free: set[str]
) -> NDArray[np.float64]:
    """``k``, ``c``, ``b`` by linear least squares of ``Z - Ke Y`` with the network held."""
    s = jw(frf.f)
    out = theta.copy()
    held = out.copy()
    held[:3] = 0.0
    rest = frf.H - model(held, s, factor)
    cols = [i for i in range(3) if model.names[i] in free]
    if not cols:
        return out
    basis = np.stack([1.0 / s, np.ones_like(s), s], axis=1)
    w = weights(frf)[:, None]
    known = sum((basis[:, i] * theta[i] for i in range(3) if i not in cols), np.zeros_like(s))
    x = _solve(basis[:, cols] * w, (rest - known) * w[:, 0])
    out[cols] = x
    return out


def levy_start(
    model: StrutModel, frf: FRF, fixed: dict[str, float], factor: NDArray[np.complex128] | None = None
) -> NDArray[np.float64]:
    """The coefficient form's start: Levy fits over a grid of orders, the best by the weighted residual.

    ``Z D = (k / s + c + b s) D + Ke N`` (``N``, ``D`` the biquadratic's numerator and
    denominator, ``E = 1``) is linear in ``F, G, H`` and the products, for fixed orders. The
    loop's factor is taken at its mean over the band (it is close to 1).
    """
    s = jw(frf.f)
    w = weights(frf)
    lf = complex(np.mean(factor)) if factor is not None and model.mechanics else 1.0
    at = 3 if model.mechanics else 0
    grids = [[fixed[n]] if n in fixed else list(ORDER_GRID) for n in ("alpha", "beta")]
    best, best_cost = model.design.copy(), math.inf
    for al in grids[0]:
        for be in grids[1]:
            theta = _levy(model, frf, s, w, al, be, lf, at, fixed)
            if theta is None:
                continue
            for name, v in fixed.items():
                theta[model.index(name)] = v
            theta = np.clip(theta, model.lower, model.upper)
            r = (model(theta, s, factor) - frf.H) * w
            cost = float(np.sum(np.abs(r) ** 2))
            if math.isfinite(cost) and cost < best_cost:
                best, best_cost = theta, cost
    return best


def _levy(
    model: StrutModel,
    frf: FRF,
    s: NDArray[np.complex128],
    w: NDArray[np.float64],
    al: float,
    be: float,
    lf: complex,
    at: int,
    fixed: dict[str, float],
) -> NDArray[np.float64] | None:
    powers = [al + be, al, be, 0.0]
    sq = np.stack([s**q for q in powers], axis=1)
    z = frf.H
    ke = model.Ke * lf if model.mechanics else 1.0
    shifts = (-1.0, 0.0, 1.0) if model.mechanics else (0.0,)
    den_w = np.ones_like(w)
    x = None
    for _ in range(2):  # Levy, then one Sanathanan-Koerner reweighting by 1 / |D|
        ww = (w * den_w)[:, None]
        rows = [z[:, None] * sq[:, 1:]]
        rows += [-(s[:, None] ** i) * sq for i in shifts]
        a = np.concatenate(rows, axis=1) * ww
        try:
            x = _solve(a, -z * sq[:, 0] * ww[:, 0])
        except np.linalg.LinAlgError:
            return None
        d = np.concatenate([[1.0], x[:3]])
        den = sq @ d
        if not np.all(np.isfinite(den)) or np.any(den == 0):
            return None
        den_w = 1.0 / np.abs(den)
    assert x is not None
    d = np.concatenate([[1.0], x[:3]])
    p = x[3:].reshape(len(shifts), 4)
    theta = model.design.copy()
    if model.mechanics:
        dn = float(d @ d)
        theta[0] = float(p[0] @ d) / dn
        theta[2] = float(p[2] @ d) / dn
        c = fixed.get("c", model.design[1])
        if "c" not in fixed:
            # c from a fixed numerator coefficient, if one is; else the design's.
            for j, n in enumerate("ABCD"):
                if n in fixed and d[j] != 0:
                    c = (p[1][j] - ke.real * fixed[n]) / d[j]
                    break
        theta[1] = c
        num = (p[1] - c * d) / ke.real
    else:
        num = p[0]
    theta[at : at + 4] = num
    theta[at + 4 : at + 7] = d[1:]
    theta[at + 7], theta[at + 8] = al, be
    return theta
