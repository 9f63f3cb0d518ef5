"""Tolerance analysis on top of :mod:`fosusp_core.sweep`: how component tolerances spread the indices.

Tolerance analysis (:func:`tolerance`)
--------------------------------------
A Monte Carlo over component tolerances: a tolerance study is a sweep study whose parameters
are all random draws (``{random: uniform, tol: 0.01}`` for a +-1 % resistor), so it is cached
and resumable like any sweep. For each index it reports the distribution and, per component,
the standardised regression coefficient (SRC) of a linear fit, the share of the index's
variance that component explains, and the Spearman rank correlation.

The shares are the fit's R^2 (the variance it explains; for tolerances of a few percent the
model is linear and R^2 ~ 1) split in proportion to the squared SRCs, so with the rest,
``1 - R^2``, they add up to the whole variance. The squared SRCs alone do not: they sum to R^2
only for uncorrelated draws, and a finite sample's draws are correlated by chance (50 draws of
two components gave 102.7 % and 0.7 % for an R^2 of 1.000).

:func:`sobol_indices` gives variance-based first-order and total Sobol indices as a cross-check
when the response is not linear: SciPy's sample (matrices A, B and the d matrices AB_i, A with
column i from B, from a scrambled Sobol sequence) and estimators (Saltelli 2010 for the first
order, Jansen for the total), on outputs centred by the mean of f(A) and f(B).

Each index carries a 95 % bootstrap interval over the base sample, as SALib does: the N rows
of A, B and every AB_i are resampled together with replacement (:data:`SOBOL_RESAMPLES` times,
seeded), the indices estimated on each resample, and the interval is the 2.5-97.5 % percentiles
of those estimates. The estimates themselves are noisy at small N (N = 64 gave a first-order
index of 0.367 above its total of 0.315, which the true indices cannot be; N = 512 gave
0.313/0.319): :meth:`SobolIndex.unsettled` is true when an interval's half-width exceeds
:data:`SOBOL_HALF_WIDTH` or the first-order index exceeds the total beyond both intervals,
and the answer then is a larger N.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from fosusp_core.errors import ParameterError, UnknownKeyError
from fosusp_core.executors import Executor, ProcessPool
from fosusp_core.result_stores import ResultStore
from fosusp_core.study import FLAG_UNIT, TOLERANCE_DRAW, Random, Study
from fosusp_core.sweep import Progress, SweepResult, evaluate_point, evaluate_points, run_study

if TYPE_CHECKING:
    from collections.abc import Callable, Sequence

    from numpy.typing import NDArray

__all__ = [
    "Distribution",
    "Sensitivity",
    "ToleranceResult",
    "tolerance",
    "linear_sensitivity",
    "variance_shares",
    "SOBOL_HALF_WIDTH",
    "SOBOL_RESAMPLES",
    "SobolIndex",
    "saltelli_sobol",
    "sobol_suggested_n",
    "sobol_indices",
]


# ---------------------------------------------------------------------------- tolerance
@dataclass(frozen=True)
class Distribution:
    """Distribution of one result column over the Monte Carlo sample (column's unit).

    ``draws`` counts the draws it is taken over: all of them, except for a peak frequency,
    which has no value (NaN) where its band has no peak (``*_at_edge``).
    """

    column: str
    nominal: float
    mean: float
    std: float
    p05: float
    p50: float
    p95: float
    lo: float
    hi: float
    draws: int = 0

    @property
    def cv(self) -> float:
        """Coefficient of variation std / |mean| [-]."""
        return self.std / abs(self.mean) if self.mean else math.inf


@dataclass(frozen=True)
class Sensitivity:
    """How much of one column's variance one component explains.

    Attributes
    ----------
    src : float
        Standardised regression coefficient (sign: direction of the effect).
    share : float
        Share of the column's variance explained through this component [-]: the linear fit's
        R^2 split in proportion to ``src**2`` (module notes); a column's shares sum to its R^2.
    spearman : float
        Spearman rank correlation of component and column.
    """

    column: str
    parameter: str
    src: float
    share: float
    spearman: float


@dataclass(frozen=True, eq=False)
class ToleranceResult:
    """The outcome of :func:`tolerance`: the sample, distributions and sensitivities."""

    sweep: SweepResult
    parameters: tuple[Random, ...]
    columns: tuple[str, ...]
    distributions: tuple[Distribution, ...]
    sensitivities: tuple[Sensitivity, ...]
    r2: Mapping[str, float] = field(default_factory=dict)
    flags: Mapping[str, int] = field(default_factory=dict)
    """Flag column (``body_acc_lf_at_edge``) -> draws where it is true (that band has no peak)."""

    def ranked(self, column: str) -> list[Sensitivity]:
        """The sensitivities of one column, largest variance share first.

        Raises
        ------
        UnknownKeyError
            For a column the study does not compute.
        """
        if column not in self.columns:
            raise UnknownKeyError("tolerance columns", column, list(self.columns))
        return sorted((s for s in self.sensitivities if s.column == column), key=lambda s: -s.share)

    def dominant(self, column: str) -> str:
        """The component explaining most of ``column``'s variance."""
        return self.ranked(column)[0].parameter


def linear_sensitivity(
    x: NDArray[np.float64], y: NDArray[np.float64]
) -> tuple[NDArray[np.float64], float, NDArray[np.float64]]:
    """Standardised regression coefficients, R^2 of the linear fit and Spearman correlations.

    Parameters
    ----------
    x : ndarray, shape (n, d)
        Inputs, one column per component (each must vary).
    y : ndarray, shape (n,)
        Output.

    Returns
    -------
    src : ndarray, shape (d,)
    r2 : float
    spearman : ndarray, shape (d,)

    Raises
    ------
    ParameterError
        With fewer samples than components + 2 or a constant input.

    Examples
    --------
    >>> rng = np.random.default_rng(0)
    >>> x = rng.normal(size=(500, 2))
    >>> src, r2, _ = linear_sensitivity(x, 3 * x[:, 0] + x[:, 1])
    >>> np.round(src**2, 1).tolist(), round(r2, 6)
    ([0.9, 0.1], 1.0)
    """
    from scipy.stats import spearmanr  # type: ignore[import-untyped,unused-ignore]

    n, d = x.shape
    if n < d + 2:
        raise ParameterError("samples", n, f">= {d + 2} for {d} components")
    sx, sy = x.std(axis=0), float(y.std())
    if np.any(sx == 0):
        raise ParameterError("component spread", sx.tolist(), "> 0 for every component")
    if sy == 0:
        return np.zeros(d), 1.0, np.zeros(d)
    zx, zy = (x - x.mean(axis=0)) / sx, (y - y.mean()) / sy
    beta, *_ = np.linalg.lstsq(zx, zy, rcond=None)
    resid = zy - zx @ beta
    r2 = 1.0 - float(resid @ resid) / float(zy @ zy)
    rho = np.array([spearmanr(x[:, j], y).statistic for j in range(d)], dtype=float)
    return np.asarray(beta, dtype=float), r2, rho


def variance_shares(src: NDArray[np.float64], r2: float) -> NDArray[np.float64]:
    """Each component's share of the variance [-]: ``r2`` split in proportion to ``src**2``.

    Parameters
    ----------
    src : ndarray, shape (d,)
        Standardised regression coefficients (:func:`linear_sensitivity`).
    r2 : float
        R^2 of the linear fit, the share of the variance it explains.

    Returns
    -------
    ndarray, shape (d,)
        Summing to ``r2`` (to 0 when every coefficient is 0).

    Examples
    --------
    >>> variance_shares(np.array([1.0, 0.2]), 0.999).round(4).tolist()  # src**2 sum to 1.04
    [0.9606, 0.0384]
    """
    sq = np.asarray(src, dtype=float) ** 2
    total = float(sq.sum())
    out: NDArray[np.float64] = sq * (min(max(r2, 0.0), 1.0) / total) if total > 0 else np.zeros_like(sq)
    return out


def tolerance(
    study: Study,
    *,
    executor: Executor | None = None,
    store: ResultStore | None = None,
    progress: Progress | None = None,
    chunk_size: int | None = None,
) -> ToleranceResult:
    """Monte Carlo over component tolerances: distributions and dominant components.

    Parameters
    ----------
    study : Study
        A study whose parameters are all :class:`~fosusp_core.study.Random` draws, e.g. from
        ``load_study(path, purpose="tolerance")``.
    executor, store, progress, chunk_size
        As for :func:`fosusp_core.sweep.run_study` (the sample is cached and resumable).

    Returns
    -------
    ToleranceResult

    Raises
    ------
    ParameterError
        If a parameter is not a random draw, or there are fewer samples than random parameters
        + 2 (the sensitivities' regression needs them).

    Examples
    --------
    >>> from fosusp_core.study_parse import study_from_dict
    >>> from fosusp_core.executors import InProcessExecutor
    >>> s = study_from_dict({"base": "fo_isd", "samples": 100, "parameters": {
    ...     "network.R1": {"random": "uniform", "tol": 0.05},
    ...     "network.R3": {"random": "uniform", "tol": 0.05}}}, purpose="tolerance")
    >>> tolerance(s, executor=InProcessExecutor()).dominant("tyre_load_rms")
    'network.R1'
    """
    randoms = []
    for p in study.parameters:
        if not isinstance(p, Random):
            raise ParameterError(f"parameters.{p.name}", p.describe(), TOLERANCE_DRAW)
        randoms.append(p)
    if study.samples < len(randoms) + 2:  # the regression's least: refused before any draw is computed
        raise ParameterError("samples", study.samples, f">= {len(randoms) + 2} for {len(randoms)} random parameters")
    res = run_study(study, executor=executor, store=store, progress=progress, chunk_size=chunk_size)
    names = study.names()
    x = np.column_stack([np.asarray(res.column(n), dtype=float) for n in names])
    nominal = evaluate_point(study)
    flags = {c: int(np.count_nonzero(res.column(c))) for c, u in study.value_columns() if u == FLAG_UNIT}
    columns, dists, sens, r2s = [], [], [], {}
    for c, _ in study.value_columns():
        y_all = np.asarray(res.column(c), dtype=float)
        ok = np.isfinite(y_all)
        if c in flags or (not ok.all() and np.count_nonzero(ok) < len(names) + 2):
            continue  # a flag, or a peak frequency with too few peaks to regress on: counted in flags
        y = y_all[ok]
        p05, p50, p95 = np.percentile(y, [5, 50, 95])
        mean, std, lo, hi = float(y.mean()), float(y.std(ddof=1)), float(y.min()), float(y.max())
        dists.append(
            Distribution(c, nominal[c], mean, std, float(p05), float(p50), float(p95), lo, hi, draws=int(y.size))
        )
        src, r2, rho = linear_sensitivity(x[ok], y)
        columns.append(c)
        r2s[c] = r2
        shares = variance_shares(src, r2)
        sens += [Sensitivity(c, n, float(src[j]), float(shares[j]), float(rho[j])) for j, n in enumerate(names)]
    return ToleranceResult(res, tuple(randoms), tuple(columns), tuple(dists), tuple(sens), r2s, flags)


# ---------------------------------------------------------------------------- Sobol indices
SOBOL_RESAMPLES = 300
"""Bootstrap resamples of the base sample behind each Sobol index's interval."""
SOBOL_HALF_WIDTH = 0.1
"""An interval half-width [-] above which a Sobol index is unsettled (a larger N is needed)."""


@dataclass(frozen=True)
class SobolIndex:
    """First-order and total Sobol index of one component for one column, with 95 % intervals [-].

    Attributes
    ----------
    s1, st : float
        First-order and total index (estimates: at small N, ``s1`` may be negative or above ``st``).
    s1_lo, s1_hi, st_lo, st_hi : float
        Their 95 % bootstrap percentile intervals (module notes).
    """

    s1: float
    st: float
    s1_lo: float
    s1_hi: float
    st_lo: float
    st_hi: float

    @property
    def half_width(self) -> float:
        """The wider of the two intervals' half-widths [-]."""
        return max(self.s1_hi - self.s1_lo, self.st_hi - self.st_lo) / 2

    @property
    def contradictory(self) -> bool:
        """The first-order index exceeds the total beyond both intervals (true indices cannot)."""
        return self.s1_lo > self.st_hi

    def unsettled(self, limit: float = SOBOL_HALF_WIDTH) -> bool:
        """Too uncertain to rank on: an interval wider than ``limit`` either side, or contradictory."""
        return self.half_width > limit or self.contradictory


def sobol_suggested_n(n: int, half_width: float, limit: float = SOBOL_HALF_WIDTH) -> int:
    """The base sample size expected to bring an interval ``half_width`` at ``n`` within ``limit``.

    The intervals shrink as ``1 / sqrt(n)``: the next power of 2 >= ``n (half_width / limit)^2``,
    and at least ``2 n``.

    Examples
    --------
    >>> sobol_suggested_n(64, 0.27)  # 64 * 7.3 = 467
    512
    """
    want = max(2 * n, math.ceil(n * (half_width / limit) ** 2))
    return 1 << (want - 1).bit_length()


def _saltelli_jansen(
    f_A: NDArray[np.float64], f_B: NDArray[np.float64], f_AB: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """SciPy's default estimators (Saltelli 2010 first order, Jansen total), centred on the sample.

    ``f_A``, ``f_B`` of shape (s, n), ``f_AB`` of shape (d, s, n) -> two (s, d) arrays; an output
    without variance gets indices 0. The centring makes the estimate independent of the outputs'
    offset, for the full sample and for each bootstrap resample alike.
    """
    mean = np.mean(np.concatenate([f_A, f_B], axis=-1), axis=-1, keepdims=True)
    a, b, ab = f_A - mean, f_B - mean, f_AB - mean
    var = np.var(np.concatenate([a, b], axis=-1), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        s1 = np.mean(b * (ab - a), axis=-1) / var
        st = 0.5 * np.mean((a - ab) ** 2, axis=-1) / var
    return np.nan_to_num(s1.T, nan=0.0, posinf=0.0, neginf=0.0), np.nan_to_num(st.T, nan=0.0, posinf=0.0, neginf=0.0)


def saltelli_sobol(
    func: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    dists: Sequence[Any],
    *,
    n: int,
    seed: int = 0,
    resamples: int = SOBOL_RESAMPLES,
) -> list[list[SobolIndex]]:
    """Sobol indices of every output of ``func`` with 95 % bootstrap intervals (module notes).

    Parameters
    ----------
    func : callable
        ``(d, m)`` inputs -> ``(s, m)`` outputs (``(m,)`` for a single output).
    dists : sequence
        One SciPy distribution (with ``ppf``) per input.
    n : int
        Base sample size, a power of 2; ``func`` sees ``n (d + 2)`` points.
    seed : int
        Seed of the sample and of the resampling.
    resamples : int
        Bootstrap resamples.

    Returns
    -------
    list of list of SobolIndex
        ``[output][input]``.

    Examples
    --------
    >>> from scipy import stats
    >>> u = [stats.uniform(), stats.uniform()]
    >>> (x1, x2), = saltelli_sobol(lambda x: 2 * x[0] + x[1], u, n=1024)
    >>> round(x1.s1, 1), round(x2.st, 1), x1.unsettled()  # analytic 0.8 and 0.2
    (0.8, 0.2, False)
    """
    from scipy import stats  # type: ignore[import-untyped,unused-ignore]

    seen: dict[str, NDArray[np.float64]] = {}

    def keep(f_A: NDArray[np.float64], f_B: NDArray[np.float64], f_AB: NDArray[np.float64]) -> Any:
        seen.update(f_A=f_A.copy(), f_B=f_B.copy(), f_AB=f_AB.copy())
        return _saltelli_jansen(f_A, f_B, f_AB)

    rng = np.random.default_rng(seed)
    stats.sobol_indices(func=func, n=n, dists=list(dists), method=keep, rng=rng)
    f_A, f_B, f_AB = seen["f_A"], seen["f_B"], seen["f_AB"]
    s1, st = _saltelli_jansen(f_A, f_B, f_AB)
    boot1, boot_t = np.empty((resamples, *s1.shape)), np.empty((resamples, *st.shape))
    for r in range(resamples):
        rows = rng.integers(0, n, size=n)
        boot1[r], boot_t[r] = _saltelli_jansen(f_A[:, rows], f_B[:, rows], f_AB[..., rows])
    lo1, hi1 = np.percentile(boot1, [2.5, 97.5], axis=0)
    lo_t, hi_t = np.percentile(boot_t, [2.5, 97.5], axis=0)
    return [
        [SobolIndex(*(float(v[i, j]) for v in (s1, st, lo1, hi1, lo_t, hi_t))) for j in range(s1.shape[1])]
        for i in range(s1.shape[0])
    ]


def _scipy_dist(p: Random) -> Any:
    from scipy import stats  # type: ignore[import-untyped,unused-ignore]

    if p.dist == "uniform":
        return stats.uniform(loc=p.lo, scale=p.hi - p.lo)
    if p.dist == "loguniform":
        return stats.loguniform(p.lo, p.hi)
    return stats.norm(loc=p.mean, scale=p.std)


def sobol_indices(
    study: Study, *, n: int = 256, executor: Executor | None = None, seed: int = 0
) -> dict[str, dict[str, SobolIndex]]:
    """First-order and total Sobol indices of every result column, with 95 % intervals.

    Costs ``n (d + 2)`` evaluations for ``d`` components (not cached); the estimators and the
    bootstrap interval are in the module notes (:func:`saltelli_sobol`).

    Parameters
    ----------
    study : Study
        A tolerance study (every parameter a random draw).
    n : int
        Base sample size, a power of 2 >= 16.
    executor : Executor or None
        Default a process pool (closed at the end).
    seed : int
        Seed of the sample and of the bootstrap.

    Returns
    -------
    dict
        ``{column: {parameter: SobolIndex}}`` for every quantity column
        (:meth:`~fosusp_core.study.Study.quantity_columns`: no peak frequencies, which are NaN
        where a band has no peak, and no flags).

    Raises
    ------
    ParameterError
        For ``n`` that is not a power of 2 >= 16 or a parameter that is not a random draw.
    """
    if n < 16 or n & (n - 1):
        raise ParameterError("n", n, "a power of 2 >= 16")
    params: list[Random] = []
    for p in study.parameters:
        if not isinstance(p, Random):
            raise ParameterError(f"parameters.{p.name}", p.name, "a random draw for Sobol indices")
        params.append(p)
    names = study.names()
    cols = study.quantity_columns()
    every = [c for c, _ in study.value_columns()]
    keep = [every.index(c) for c in cols]
    own = executor is None
    ex: Executor = ProcessPool() if executor is None else executor
    try:

        def func(xs: NDArray[np.float64]) -> NDArray[np.float64]:
            out: NDArray[np.float64] = evaluate_points(study, names, np.ascontiguousarray(xs.T), ex)[:, keep].T
            return out

        idx = saltelli_sobol(func, [_scipy_dist(p) for p in params], n=n, seed=seed)
    finally:
        if own:
            ex.close()
    return {c: dict(zip(names, idx[i], strict=True)) for i, c in enumerate(cols)}
