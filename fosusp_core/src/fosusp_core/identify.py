"""Estimate the tested strut from its records: ``k / s + c + b s + Ke Y(s)`` fitted to ``Z(jw) = F / v``.

The steps (docs/PHYSICS.md §1-§3 for the model, :mod:`fosusp_core.frf` for the estimate):

1. The impedance ``Z(jw)`` [N s/m] of each record, independent local-polynomial estimates
   with their noise (:func:`fosusp_core.frf.strut_frf`), over one or several records.
2. A start from a linear fit: for the coefficient form a Levy fit (the model multiplied out by
   its denominator is linear in its coefficients; one Sanathanan-Koerner reweighting), over a
   grid of the orders ``alpha``, ``beta``; for the element and integer forms the design's
   network, with ``k``, ``c``, ``b`` from the linear fit of ``Z - Ke Y``.
3. Weighted complex nonlinear least squares (:func:`scipy.optimize.least_squares`): residuals
   ``(Z_model - Z) / std``, real and imaginary parts, the weights being the estimates' noise
   (the coherence's ``(1 - coh) / coh`` in the H1 sense). Named parameters can be fixed.
4. 95 % confidence intervals from the Jacobian (covariance ``(J'J)^-1`` scaled by the
   reduced chi-square, Student's t), the correlation matrix, the residual; checked by a
   bootstrap over segments: the record is cut into segments, each estimated on its own, and
   the fit's linearised (Gauss-Newton) step is taken on resampled sets of segments. An interval
   that excludes the design value is checked by a likelihood ratio: the fit is made again with
   that parameter held at design, and if it fits as well (a rise of the residual sum of squares
   below chi-square(1)'s 95 % point in units of the noise), the interval is a linearisation
   around one of several equally good fits, not a determination.

:func:`identify_records` runs it on records (arrays), :func:`identify` on estimates.

Examples
--------
>>> from fosusp_core.quarter_car import fo_isd
>>> from fosusp_core.strut_models import strut_model
>>> model = strut_model("elements", fo_isd())
>>> model.names[:5]
('k', 'c', 'b', 'Ca', 'R3')
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
from scipy import optimize, stats  # type: ignore[import-untyped]

from fosusp_core.errors import FosuspError, ParameterError
from fosusp_core.fit_start import jw as _jw
from fosusp_core.fit_start import levy_start, mechanics_start
from fosusp_core.fit_start import weights as _weights
from fosusp_core.frf import FRF, concatenate, port_frf, split_segments, strut_frf
from fosusp_core.strut_models import StrutModel

if TYPE_CHECKING:
    from numpy.typing import NDArray

__all__ = [
    "FitError",
    "FixError",
    "Parameter",
    "Identification",
    "StrutRecord",
    "PortRecord",
    "identify",
    "identify_records",
    "identify_port",
    "levy_start",
    "DEFAULT_BAND",
    "DEFAULT_SEGMENT",
    "CHI2_LIMIT",
    "BOOT_RATIO_BOUNDS",
    "MIN_SEGMENTS",
    "RESIDUAL_LIMIT_PCT",
    "COHERENCE_FLOOR",
]

DEFAULT_BAND = (0.5, 20.0)
"""The band fitted [Hz]: the body and wheel-hop modes."""
DEFAULT_SEGMENT = 10.0
"""Length of a bootstrap segment [s]."""
CHI2_LIMIT = 10.0
"""Reduced chi-square above which the model does not describe the records. A model that fits
to the noise gives about 1 (the estimates' own noise is honest to a factor of about 2 in
variance, so 0.5-3 is usual); above 10 the model misses the data by more than three times its
noise on average, and intervals that assume the model is right mean nothing."""
BOOT_RATIO_BOUNDS = (0.2, 5.0)
"""Bootstrap over Jacobian spread outside which a parameter's intervals disagree. A bootstrap of
five or more segments estimates a spread to within a factor of about 2 (tests of a good fit see
0.4-2.5); a factor of 5 either way is a non-linear or flat direction (a value run off to where
the records no longer act on it), where the Jacobian interval is not to be trusted."""
MIN_SEGMENTS = 5
"""Fewer bootstrap segments than this make the bootstrap's own spread too uncertain to check the
intervals with (two segments resample to three distinct sets)."""
RESIDUAL_LIMIT_PCT = 10.0
"""RMS of ``|model - estimate| / |estimate|`` [%] above which the estimates are too far from the
fit to show whether the model describes them. A fit to a record that excites the band gives
0.1-0.5 %; where the excitation is weak (a band beyond the run's low-pass, the spectral zeros of a
bump) the estimates' own noise is tens of percent, chi-square stays near 1 (the noise is honest)
and only the residual says that the estimates there check nothing."""
COHERENCE_FLOOR = 0.8
"""Median coherence of an octave of the band below which that octave is mostly noise (a record
that excites it gives 0.99 and more)."""
_BOOTSTRAP = 400
Factor = Callable[["NDArray[np.float64]"], "NDArray[np.complex128]"]


class FitError(FosuspError, RuntimeError):
    """The fit did not converge (or gave no finite result): a run-time failure, not bad input."""


class FixError(ParameterError):
    """Parameters held (``fix``) that the model cannot take: bad input, raised before any fit.

    A held value outside its parameter's range (``name`` is ``"fix NAME"``, ``allowed`` the
    model's bounds and unit), every parameter held (nothing is left to fit), or, in the
    coefficient form, neither ``c`` nor a constant of ``Y`` held (``name`` is ``"fix"``). A
    command line shows it as its option: ``--`` before ``str()``.
    """


@dataclass(frozen=True)
class Parameter:
    """One identified parameter.

    Attributes
    ----------
    name, unit : str
        As in the model (:class:`fosusp_core.strut_models.StrutModel`).
    value : float
        The estimate (the held value when fixed).
    std : float
        Standard deviation from the Jacobian (0 when fixed, nan when on its bound).
    ci : (float, float)
        95 % confidence interval from the Jacobian (nan when on its bound).
    boot_std : float
        Standard deviation by the bootstrap over segments, scaled to the whole record
        (``boot_ratio * std``; nan without a bootstrap or when fixed).
    boot_ci : (float, float)
        95 % interval of the bootstrap (its percentiles, scaled the same way, about the estimate).
    boot_ratio : float
        The bootstrap's spread over the Jacobian's standard deviation on the same segments:
        about 1 when the Jacobian intervals hold.
    design : float
        The design value.
    fixed : bool
        Held, not fitted.
    at_bound : bool
        Fitted, but ended on a bound of its range (a value of 0, an order at an end of its
        range): the bound holds it there, not the records, so it has no interval and no
        bootstrap (``std``, ``ci`` and ``boot_*`` nan).
    """

    name: str
    unit: str
    value: float
    std: float
    ci: tuple[float, float]
    boot_std: float
    boot_ci: tuple[float, float]
    boot_ratio: float
    design: float
    fixed: bool
    at_bound: bool = False

    def covers(self, value: float) -> bool:
        """Whether ``value`` lies in the 95 % interval."""
        return self.ci[0] <= value <= self.ci[1]

    @property
    def determined(self) -> bool:
        """Whether the records determine it: fixed, or a 95 % interval narrower than the value
        itself (the whole width below ``|value|``: better than +-50 %). An interval that merely
        excludes zero (``c 998 [99.9, 1896]``) says its sign, not its size.
        A parameter on its bound is not: the bound holds it, whatever the records say."""
        if self.fixed:
            return True
        return not self.at_bound and self.ci[1] - self.ci[0] < abs(self.value)


@dataclass(frozen=True, eq=False)
class Identification:
    """A fitted strut (or network) and how well it is determined.

    Attributes
    ----------
    model : StrutModel
        The model fitted.
    theta : ndarray
        Every parameter's value (fixed ones included), in ``model.names`` order.
    parameters : tuple of Parameter
        The same, with intervals.
    free : tuple of str
        The fitted parameters, in the order of ``correlation``.
    correlation : ndarray
        Correlation matrix of the free parameters.
    frf : FRF
        The estimates fitted.
    fitted : ndarray
        The model at ``frf.f``.
    chi2_red : float
        Weighted residual sum of squares per degree of freedom (about 1 when the model fits
        to the noise).
    residual_rms_pct : float
        RMS of ``|Z_model - Z| / |Z|`` over the estimates [%].
    nfev : int
        Model evaluations of the nonlinear fit.
    segments : int
        Segments the bootstrap resampled (0: none).
    factor : ndarray or None
        The loop's factor on the network force at ``frf.f`` (None: a built network).
    design_fits_as_well : tuple of str
        The free parameters whose 95 % interval excludes their design value, while a fit with
        that value held fits as well (likelihood ratio at 95 %).
    """

    model: StrutModel
    theta: NDArray[np.float64]
    parameters: tuple[Parameter, ...]
    free: tuple[str, ...]
    correlation: NDArray[np.float64]
    frf: FRF
    fitted: NDArray[np.complex128]
    chi2_red: float
    residual_rms_pct: float
    nfev: int
    segments: int
    factor: NDArray[np.complex128] | None = None
    design_fits_as_well: tuple[str, ...] = ()

    def __getitem__(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(f"no parameter {name!r}; parameters: {', '.join(self.model.names)}")

    @property
    def undetermined(self) -> tuple[str, ...]:
        """The free parameters the records do not determine (:attr:`Parameter.determined`).

        Their values are one of many that fit equally well: nothing in the records' band acts
        on them (a pole or zero far outside it), or they trade off against each other
        (correlations near 1). Those whose intervals disagree (:attr:`disagreeing`) are among
        them: a narrow Jacobian interval of a value run off to where the records barely act on
        it (a resistor of 1e6 ohm in parallel, an open) is not a determination; nor is one whose
        design value fits as well as its interval says it does not (:attr:`design_fits_as_well`:
        an order of the coefficient form beside undetermined coefficients).
        """
        doubtful = set(self.disagreeing) | set(self.design_fits_as_well)
        return tuple(p.name for p in self.parameters if not p.determined or p.name in doubtful)

    @property
    def disagreeing(self) -> tuple[str, ...]:
        """The free parameters whose bootstrap and Jacobian intervals disagree: a bootstrap ratio
        outside :data:`BOOT_RATIO_BOUNDS`, judged only on :data:`MIN_SEGMENTS` or more segments.
        Their intervals are not to be trusted, so they are :attr:`undetermined` too."""
        if not self.bootstrap_checked:
            return ()
        lo, hi = BOOT_RATIO_BOUNDS
        return tuple(p.name for p in self.parameters if math.isfinite(p.boot_ratio) and not lo <= p.boot_ratio <= hi)

    @property
    def bootstrap_checked(self) -> bool:
        """Whether the bootstrap rests on enough segments (:data:`MIN_SEGMENTS`) to check the intervals."""
        return self.segments >= MIN_SEGMENTS and any(math.isfinite(p.boot_ratio) for p in self.parameters)

    @property
    def residual_large(self) -> bool:
        """Whether the residual exceeds :data:`RESIDUAL_LIMIT_PCT`: estimates too noisy to test the model by."""
        return self.residual_rms_pct > RESIDUAL_LIMIT_PCT

    @property
    def low_coherence(self) -> tuple[tuple[float, float, float], ...]:
        """The octaves of the band (from its lowest estimate up) whose median coherence is below
        :data:`COHERENCE_FLOOR`, as ``(from, to, median)`` [Hz, Hz, -]; an octave needs 3 estimates."""
        f, coh = self.frf.f, self.frf.coherence
        out = []
        lo, top = float(f.min()), float(f.max())
        while lo <= top:
            inside = (f >= lo) & (f < 2.0 * lo)
            if np.count_nonzero(inside) >= 3 and (m := float(np.median(coh[inside]))) < COHERENCE_FLOOR:
                out.append((lo, min(2.0 * lo, top), m))
            lo *= 2.0
        return tuple(out)

    @property
    def model_fits(self) -> bool:
        """Whether the model describes the records: a reduced chi-square up to :data:`CHI2_LIMIT`.

        When it does not, the intervals (which assume it does) say nothing about the strut."""
        return self.chi2_red <= CHI2_LIMIT

    def response(self, f_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted ``Z`` [N s/m] (or ``Y`` [S]) at ``f_hz``, without the loop's factor."""
        return self.model(self.theta, _jw(f_hz))

    def electrical(self, f_hz: NDArray[np.float64]) -> NDArray[np.complex128]:
        """The fitted ``b s + Ke Y(s)`` [N s/m] (or ``Y`` [S]) at ``f_hz``."""
        return self.model.electrical(self.theta, _jw(f_hz))


# ---------------------------------------------------------------------------- records
@dataclass(frozen=True, eq=False)
class StrutRecord:
    """What a record gives the strut fit: body acceleration [m/s^2], working space [m], at ``fs`` [Hz]."""

    body_acc: NDArray[np.float64]
    working_space: NDArray[np.float64]
    fs: float


@dataclass(frozen=True, eq=False)
class PortRecord:
    """The network port's terminal voltage [V] and current [A], at ``fs`` [Hz]."""

    voltage: NDArray[np.float64]
    current: NDArray[np.float64]
    fs: float


# ---------------------------------------------------------------------------- the linear starts
# ---------------------------------------------------------------------------- the fit
def _held(model: StrutModel, fix: dict[str, float] | None) -> dict[str, float]:
    """The held values (nan: the design's), refused if the model cannot take them (:class:`FixError`;
    an unknown name: ParameterError)."""
    held = {k: (float(model.design[model.index(k)]) if math.isnan(v) else float(v)) for k, v in (fix or {}).items()}
    for name, value in held.items():
        if not model.admits(name, value):
            # Clipped into range it would fit something else than was asked, silently.
            raise FixError(f"fix {name}", value, model.allowed(name))
    if set(model.names) <= set(held):
        raise FixError(
            "fix",
            ",".join(held),
            f"a set that leaves at least one of this model's parameters free ({', '.join(model.names)}): "
            "with every one held nothing is left to fit",
        )
    if model.form == "coefficients" and model.mechanics and "c" not in held and not set("ABCD") & set(held):
        raise FixError(
            "fix",
            ",".join(held) or "(none)",
            "c or one of A, B, C, D held: a constant admittance in Y and the damper c are the same to the data",
        )
    return held


def identify(
    frf: FRF,
    model: StrutModel,
    *,
    fix: dict[str, float] | None = None,
    factor: Factor | None = None,
    segments: Sequence[FRF] = (),
    bootstrap: int = _BOOTSTRAP,
    seed: int = 0,
) -> Identification:
    """Fit ``model`` to the estimates ``frf`` (see the module notes).

    Parameters
    ----------
    frf : FRF
        Independent estimates of ``Z`` [N s/m] (or ``Y`` [S] for a network model).
    model : StrutModel
        The parameterisation (:func:`fosusp_core.strut_models.strut_model`).
    fix : dict, optional
        Parameters held, name -> value (a value of nan holds the design value).
    factor : callable, optional
        ``f [Hz] -> L(jw)``, the loop's known factor on the network force (emulated port).
    segments : sequence of FRF
        Estimates of the record's segments, for the bootstrap (none: no bootstrap).
    bootstrap : int
        Bootstrap resamples, >= 0.
    seed : int
        Seed of the bootstrap's generator.

    Raises
    ------
    FixError
        For a held value outside its parameter's range, every parameter held, or an
        unidentifiable choice of held parameters (a :class:`ParameterError`).
    ParameterError
        For an unknown parameter name, or too few estimates.
    FitError
        If the fit does not converge.
    """
    held = _held(model, fix)
    free_idx = [i for i, n in enumerate(model.names) if n not in held]
    if frf.size <= len(free_idx):
        raise ParameterError(
            "record length (estimates in the band)",
            frf.size,
            f"more than the {len(free_idx)} parameters fitted: a longer record, or parameters held",
        )
    fac = factor(frf.f) if factor is not None else None
    fi = np.array(free_idx)
    theta0 = _start(model, frf, held, fac, {model.names[i] for i in free_idx})
    theta, sol, scale = _fit(model, frf, theta0, fi, fac)
    dof = 2 * frf.size - fi.size
    chi2 = float(np.sum(sol.fun**2)) / dof
    # A parameter on its bound is held there by the bound, not by the data: it gets no
    # interval (at_bound), and the others' intervals allow for it (see _covariance).
    inside = np.asarray(sol.active_mask) == 0
    std, corr = _covariance(np.asarray(sol.jac), chi2, inside, scale[fi])
    tq = float(stats.t.ppf(0.975, dof))
    boot = _bootstrap(model, theta, fi, scale, segments, factor, bootstrap, seed, inside=inside)
    fitted = model(theta, _jw(frf.f), fac)
    params = _parameters(model, theta, fi, std, tq, boot, at_bound=~inside)
    as_well = _design_fits_as_well(model, frf, theta, fi, fac, params, held, ssr=float(np.sum(sol.fun**2)), chi2=chi2)
    rel = np.abs(fitted - frf.H) / np.abs(frf.H)
    return Identification(
        model=model,
        theta=theta,
        parameters=params,
        free=tuple(model.names[i] for i in fi),
        correlation=corr,
        frf=frf,
        fitted=fitted,
        chi2_red=chi2,
        residual_rms_pct=100.0 * float(np.sqrt(np.mean(rel**2))),
        nfev=int(sol.nfev),
        segments=len(segments),
        factor=fac,
        design_fits_as_well=as_well,
    )


def _design_fits_as_well(
    model: StrutModel,
    frf: FRF,
    theta: NDArray[np.float64],
    fi: NDArray[np.int64],
    fac: NDArray[np.complex128] | None,
    params: tuple[Parameter, ...],
    held: dict[str, float],
    *,
    ssr: float,
    chi2: float,
) -> tuple[str, ...]:
    """The determined free parameters whose interval excludes their design value but whose design
    value, held, fits as well: a rise of the sum of squares below ``chi2(1)``'s 95 % point times
    the noise's scale ``chi2``. Each is refitted from the fit found, from the usual start with it
    held and from the design, and the best taken (the coefficient form has several equally good
    fits: swapping the orders with their coefficients is one)."""
    limit = float(stats.chi2.ppf(0.95, 1)) * chi2
    out = []
    for i in fi if fi.size > 1 else ():
        p, d = params[i], float(model.design[i])
        if not p.determined or p.covers(d) or not model.lower[i] <= d <= model.upper[i]:
            continue
        rest = fi[fi != i]
        if _fits_as_well(model, frf, (theta, i, d), rest, fac, {**held, p.name: d}, ssr + limit):
            out.append(p.name)
    return tuple(out)


def _fits_as_well(
    model: StrutModel,
    frf: FRF,
    at: tuple[NDArray[np.float64], int, float],
    rest: NDArray[np.int64],
    fac: NDArray[np.complex128] | None,
    held: dict[str, float],
    ssr: float,
) -> bool:
    """Whether a fit of ``rest`` with parameter ``at[1]`` held at ``at[2]`` reaches a sum of squares
    below ``ssr``, from the design (coefficient form), from the fit found ``at[0]``, or from the
    usual start; the cheap starts first, and each refit held to a few iterations."""
    theta, i, value = at

    def starts() -> Iterator[NDArray[np.float64]]:
        if model.form == "coefficients":  # the other forms' usual start is the design itself
            yield model.design
        yield theta
        yield _start(model, frf, held, fac, {model.names[j] for j in rest})

    for start in starts():
        th0 = start.copy()
        th0[i] = value
        try:
            if float(np.sum(_fit(model, frf, th0, rest, fac, max_nfev=50 * rest.size)[1].fun ** 2)) < ssr:
                return True
        except FitError:
            continue
    return False


def _start(
    model: StrutModel, frf: FRF, held: dict[str, float], fac: NDArray[np.complex128] | None, free: set[str]
) -> NDArray[np.float64]:
    """Where the fit starts: a Levy fit (coefficient form) or the design, the held values in,
    the mechanics from a linear fit, all inside the model's bounds."""
    if model.form == "coefficients":
        theta0 = levy_start(model, frf, held, fac)
    else:
        theta0 = model.design.copy()
        for k, v in held.items():
            theta0[model.index(k)] = v
    if model.mechanics:
        theta0 = mechanics_start(model, theta0, frf, fac, free)
        theta0[:3] = np.maximum(theta0[:3], 0.0)
    out: NDArray[np.float64] = np.clip(theta0, model.lower, model.upper)
    return out


def _fit(
    model: StrutModel,
    frf: FRF,
    theta0: NDArray[np.float64],
    fi: NDArray[np.int64],
    fac: NDArray[np.complex128] | None,
    *,
    max_nfev: int | None = None,
) -> tuple[NDArray[np.float64], optimize.OptimizeResult, NDArray[np.float64]]:
    """Weighted complex least squares of the free parameters ``fi`` from ``theta0``.

    Returns every parameter's value (the solver's: one it left on a bound is a hair inside, where
    the model is still finite, e.g. an inductance of 1e-20 H rather than 0), the solver's result
    and the scale the free ones were fitted in.

    Raises
    ------
    FitError
        If the solver fails or does not converge.
    """
    s = _jw(frf.f)
    scale = np.where(np.abs(theta0) > 0, np.abs(theta0), 1.0)
    w = _weights(frf) * math.sqrt(2.0)

    def full(u: NDArray[np.float64]) -> NDArray[np.float64]:
        th = theta0.copy()
        th[fi] = u * scale[fi]
        return th

    def residuals(us: NDArray[np.float64]) -> NDArray[np.float64]:
        """The residuals at each column of ``us`` (free parameters, scaled), in one model call."""
        th = np.repeat(theta0[:, None], us.shape[1], axis=1)
        th[fi] = us * scale[fi, None]
        r = (model(th, s[:, None], None if fac is None else fac[:, None]) - frf.H[:, None]) * w[:, None]
        return np.concatenate([r.real, r.imag])

    lo = model.lower[fi] / scale[fi]
    hi = model.upper[fi] / scale[fi]
    u0 = np.clip(theta0[fi] / scale[fi], lo + 1e-12, np.where(np.isfinite(hi), hi - 1e-12, hi))
    try:
        sol = optimize.least_squares(
            lambda u: residuals(u[:, None])[:, 0],
            u0,
            jac=lambda u: _forward_jacobian(residuals, u, lo, hi),
            bounds=(lo, hi),
            x_scale="jac",
            method="trf",
            max_nfev=max_nfev or 400 * fi.size,
        )
    except (ValueError, FloatingPointError) as e:
        raise FitError(f"the fit failed: {e}") from e
    if sol.status <= 0 or not np.all(np.isfinite(sol.x)) or not np.all(np.isfinite(sol.fun)):
        raise FitError(f"the fit did not converge ({sol.message}; {sol.nfev} evaluations)")
    return full(sol.x), sol, scale


def _forward_jacobian(
    residuals: Callable[[NDArray[np.float64]], NDArray[np.float64]],
    u: NDArray[np.float64],
    lo: NDArray[np.float64],
    hi: NDArray[np.float64],
) -> NDArray[np.float64]:
    """scipy's ``"2-point"`` Jacobian at ``u`` (its steps, bounds ``lo``, ``hi``, rounding and
    column-major order: the same numbers, the same fit) from one call of ``residuals`` on all
    the stepped vectors, a column each, instead of one call per column."""
    h = np.sqrt(np.finfo(float).eps) * np.where(u >= 0, 1.0, -1.0) * np.maximum(1.0, np.abs(u))
    below, above = u - lo, hi - u
    fits = np.abs(h) <= np.maximum(below, above)
    h = np.where(((u + h < lo) | (u + h > hi)) & fits, -h, h)
    h = np.where(fits, h, np.where(above >= below, above, -below))
    dx = (u + h) - u
    f = residuals(np.column_stack([u, u[:, None] + np.diag(h)]))
    out: NDArray[np.float64] = np.asfortranarray((f[:, 1:] - f[:, :1]) / dx)
    return out


def _covariance(
    jac: NDArray[np.float64], chi2: float, inside: NDArray[np.bool_], scale: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Standard deviations and correlations of the free parameters from the scaled Jacobian;
    those not ``inside`` their bounds get none (0).

    The intervals of those inside are not conditional on the ones on a bound: their covariance
    is the marginal one, ``(G_ii - G_ib G_bb^+ G_bi)^-1`` (the Schur complement of the Gram
    matrix). Held at the bound, a coefficient that trades off against the order would leave the
    order a narrow interval the records do not give. The bound block's pseudo-inverse keeps a
    column of a hair-inside value (an inductance of 1e-20 H, a huge derivative) from swamping
    the rest, as a floored inverse of the whole matrix would."""
    n = inside.size
    cov = np.zeros((n, n))
    if inside.any():
        bound = ~inside & np.all(np.isfinite(jac), axis=0)
        gram = jac[:, inside].T @ jac[:, inside]
        if bound.any():
            cross = jac[:, inside].T @ jac[:, bound]
            gram = gram - cross @ np.linalg.pinv(jac[:, bound].T @ jac[:, bound], rcond=1e-12) @ cross.T
        cov[np.ix_(inside, inside)] = _inverse(gram) * chi2 * np.outer(scale[inside], scale[inside])
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(divide="ignore", invalid="ignore"):
        corr = cov / np.outer(std, std)
    return std, np.where(np.isfinite(corr), corr, 0.0)


def _inverse(gram: NDArray[np.float64]) -> NDArray[np.float64]:
    """``gram^-1``; a direction the data do not determine gets a huge variance, not none (as pinv)."""
    lam, vec = np.linalg.eigh(gram)
    floor = max(float(lam.max()), 1e-300) * 1e-15
    out: NDArray[np.float64] = (vec / np.maximum(lam, floor)) @ vec.T
    return out


def _parameters(
    model: StrutModel,
    theta: NDArray[np.float64],
    fi: NDArray[np.int64],
    std: NDArray[np.float64],
    tq: float,
    boot: tuple[NDArray[np.float64], NDArray[np.float64]] | None,
    *,
    at_bound: NDArray[np.bool_],
) -> tuple[Parameter, ...]:
    out = []
    pos = {int(i): j for j, i in enumerate(fi)}
    for i, name in enumerate(model.names):
        v = float(theta[i])
        if i in pos:
            j = pos[i]
            bound = bool(at_bound[j])
            sd = math.nan if bound else float(std[j])
            if boot is not None and not bound:
                ratio, spread = boot
                bstd = float(ratio[j]) * sd
                lo, hi = np.percentile(spread[:, j], [2.5, 97.5])
                bci, br = (v + float(lo) * sd, v + float(hi) * sd), float(ratio[j])
            else:
                bstd, bci, br = math.nan, (math.nan, math.nan), math.nan
            ci = (v - tq * sd, v + tq * sd)
            out.append(
                Parameter(name, model.units[i], v, sd, ci, bstd, bci, br, float(model.design[i]), False, at_bound=bound)
            )
        else:
            nan2 = (math.nan, math.nan)
            out.append(
                Parameter(name, model.units[i], v, 0.0, (v, v), math.nan, nan2, math.nan, float(model.design[i]), True)
            )
    return tuple(out)


def _residuals(model: StrutModel, theta: NDArray[np.float64], seg: FRF, factor: Factor | None) -> NDArray[np.float64]:
    fac = factor(seg.f) if factor is not None else None
    r = (model(theta, _jw(seg.f), fac) - seg.H) * _weights(seg) * math.sqrt(2.0)
    return np.concatenate([r.real, r.imag])


def _bootstrap(
    model: StrutModel,
    theta: NDArray[np.float64],
    fi: NDArray[np.int64],
    scale: NDArray[np.float64],
    segments: Sequence[FRF],
    factor: Factor | None,
    count: int,
    seed: int,
    *,
    inside: NDArray[np.bool_],
) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
    """Linearised bootstrap over segments: Gauss-Newton steps from ``theta`` on resampled segments.

    The segments are estimated on their own, with fewer estimates at low frequency than the
    whole record; their spread is therefore set against their own Jacobian intervals. Returns
    that ratio per free parameter (about 1 when the Jacobian intervals are right) and the
    resampled steps in units of those intervals, laid out over ``fi``. Only the parameters
    ``inside`` their bounds are resampled; one on a bound gets nan (the bound holds it).
    """
    if count <= 0 or len(segments) < 2 or not inside.any():
        return None
    layout, fi = fi, fi[inside]
    grams, grads = [], []
    for seg in segments:

        def res(th: NDArray[np.float64], seg: FRF = seg) -> NDArray[np.float64]:
            return _residuals(model, th, seg, factor)

        r0 = res(theta)
        jac = np.empty((r0.size, fi.size))
        for j, i in enumerate(fi):
            h = 1e-6 * scale[i]
            th = theta.copy()
            th[i] += h
            jac[:, j] = (res(th) - r0) / (h / scale[i])
        grams.append(jac.T @ jac)
        grads.append(jac.T @ r0)
    g, q = np.array(grams), np.array(grads)
    rng = np.random.default_rng(seed)
    picks = rng.integers(0, len(segments), size=(count, len(segments)))
    steps = np.empty((count, fi.size))
    for b, pick in enumerate(picks):
        steps[b] = np.linalg.lstsq(g[pick].sum(axis=0), -q[pick].sum(axis=0), rcond=None)[0]
    # The segments' own Jacobian intervals, to hold the bootstrap's spread against.
    rows = sum(2 * seg.size for seg in segments)
    chi2 = float(np.sum([np.sum(_residuals(model, theta, seg, factor) ** 2) for seg in segments])) / (rows - fi.size)
    jac_std = np.sqrt(np.maximum(np.diag(_inverse(g.sum(axis=0))) * chi2, 1e-300))
    ratio = np.full(layout.size, math.nan)
    spread = np.full((count, layout.size), math.nan)
    ratio[inside] = np.std(steps, axis=0, ddof=1) / jac_std
    spread[:, inside] = (steps - steps.mean(axis=0)) / jac_std
    return ratio, spread


# ---------------------------------------------------------------------------- from records
def _segment_frfs(
    records: Sequence[StrutRecord | PortRecord],
    estimate: Callable[[StrutRecord | PortRecord, slice, int], FRF],
    segment: float,
) -> list[FRF]:
    out: list[FRF] = []
    for rec in records:
        n = rec.body_acc.size if isinstance(rec, StrutRecord) else rec.voltage.size
        for sl in split_segments(n, rec.fs, segment):
            try:
                out.append(estimate(rec, sl, len(out)))
            except ParameterError:
                continue  # a segment too short for the band leaves the bootstrap, not the fit
    return out


def identify_records(
    records: Sequence[StrutRecord],
    model: StrutModel,
    *,
    ms: float,
    band: tuple[float, float] = DEFAULT_BAND,
    fix: dict[str, float] | None = None,
    factor: Factor | None = None,
    segment: float = DEFAULT_SEGMENT,
    bootstrap: int = _BOOTSTRAP,
    seed: int = 0,
) -> Identification:
    """The strut fitted to records (see the module notes); ``ms`` [kg] the sprung mass.

    Raises
    ------
    FixError
        Held parameters the model cannot take (see :func:`identify`), before any estimate is made.
    ParameterError
        No record, a record too short for the band, or an unknown parameter held.
    FitError
        If the fit does not converge.
    """
    if not records:
        raise ParameterError("records", 0, "at least one")
    _held(model, fix)  # refused before the estimates are made
    whole = concatenate(
        [strut_frf(r.body_acc, r.working_space, r.fs, ms=ms, band=band, source=i) for i, r in enumerate(records)]
    )

    def seg(rec: StrutRecord | PortRecord, sl: slice, i: int) -> FRF:
        assert isinstance(rec, StrutRecord)
        return strut_frf(rec.body_acc[sl], rec.working_space[sl], rec.fs, ms=ms, band=band, source=i)

    parts = _segment_frfs(records, seg, segment) if bootstrap > 0 else []
    return identify(whole, model, fix=fix, factor=factor, segments=parts, bootstrap=bootstrap, seed=seed)


def identify_port(
    records: Sequence[PortRecord],
    model: StrutModel,
    *,
    band: tuple[float, float] = DEFAULT_BAND,
    fix: dict[str, float] | None = None,
    segment: float = DEFAULT_SEGMENT,
    bootstrap: int = _BOOTSTRAP,
    seed: int = 0,
) -> Identification:
    """The network ``Y(s)`` fitted to the port's voltage and current (``model.mechanics`` false).

    Raises
    ------
    FixError
        Held parameters the model cannot take (see :func:`identify`), before any estimate is made.
    ParameterError
        A strut model, no record, a record too short for the band, or an unknown parameter held.
    FitError
        If the fit does not converge.
    """
    if model.mechanics:
        raise ParameterError("model", model.form, "a network model (mechanics=False) for the port")
    if not records:
        raise ParameterError("records", 0, "at least one")
    _held(model, fix)  # refused before the estimates are made
    whole = concatenate([port_frf(r.voltage, r.current, r.fs, band=band, source=i) for i, r in enumerate(records)])

    def seg(rec: StrutRecord | PortRecord, sl: slice, i: int) -> FRF:
        assert isinstance(rec, PortRecord)
        return port_frf(rec.voltage[sl], rec.current[sl], rec.fs, band=band, source=i)

    parts = _segment_frfs(records, seg, segment) if bootstrap > 0 else []
    return identify(whole, model, fix=fix, segments=parts, bootstrap=bootstrap, seed=seed)
