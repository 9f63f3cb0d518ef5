"""Frequency responses from records: the strut's impedance and the port's admittance.

The strut's mechanical impedance ``Z(jw) = F / v`` [N s/m] is estimated from a bench record:

- the strut force from the body's equation of motion, ``F = -ms a`` [N] (tension positive, as
  the spring force ``k (zs - zu)``; ``a`` the measured body acceleration, ``ms`` the sprung mass:
  the inerter's ``b`` acts between the masses and is part of the strut);
- the relative velocity as the time derivative of the measured working space, ``V = jw X``:
  exact, where the bench's backward-difference velocity channel lags half a sample (3.6 deg at
  20 Hz at 1 kHz).

The estimator is the local polynomial method (LPM) of Pintelon and Schoukens, as in
:func:`fosusp_core.port.port_admittance`, applied to the dynamic stiffness ``T = F / X``
[N/m] (smooth in frequency: ``k + c s + ...``, where ``Z`` itself has the ``k / s`` pole) and
divided by ``jw``. A Welch H1 estimate with segments is biased here (~6 deg at 0.5 Hz with
4 s segments), because the network's memory outlasts any segment; the LPM's transient term
takes that up. The local fits are centred ``2n + 1`` bins apart, so every DFT bin is used by
exactly one of them: the estimates are then independent, and a fit to them can take its
confidence intervals from its Jacobian. The noise variance of each estimate is the local
residual's, smoothed over neighbouring estimates (a few residual degrees of freedom each would
make noisy weights).

The coherence given per estimate is the fraction of the output's local spectrum the input
(and the transient) explains: it plays the part of the ordinary coherence, and the estimate's
variance is ``|T|^2 (1 - coh) / (coh nu)`` in the same way as for H1.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> x = rng.standard_normal(20_000)
>>> y = 3.0 * x + 0.01 * rng.standard_normal(x.size)
>>> est = lpm_frf(x, y, 1000.0, band=(1.0, 100.0))
>>> bool(np.allclose(est.H, 3.0, rtol=1e-2))
True
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from fosusp_core.errors import ParameterError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

__all__ = [
    "FRF",
    "lpm_frf",
    "strut_frf",
    "port_frf",
    "split_segments",
    "concatenate",
    "min_record_samples",
    "MIN_ESTIMATES",
]

MIN_ESTIMATES = 8
"""Fewest independent estimates in the band a record must give."""
_SMOOTH = 5  # estimates each side over which the noise variance is averaged


@dataclass(frozen=True, eq=False)
class FRF:
    """Independent frequency-response estimates with their noise.

    Attributes
    ----------
    f : ndarray
        Frequencies [Hz] (centres of the local fits).
    H : ndarray
        The estimate (unit of the quantity: [N s/m] for a strut impedance, [S] for an admittance).
    std : ndarray
        Standard deviation of the complex estimate, same unit (``E |H - H0|^2 = std^2``).
    coherence : ndarray
        Local coherence in [0, 1] (see the module notes).
    source : ndarray of int
        Which record (or segment) each estimate comes from.
    """

    f: NDArray[np.float64]
    H: NDArray[np.complex128]
    std: NDArray[np.float64]
    coherence: NDArray[np.float64]
    source: NDArray[np.int64]

    @property
    def size(self) -> int:
        return int(self.f.size)

    def select(self, mask: NDArray[np.bool_]) -> FRF:
        """The estimates where ``mask`` is true."""
        return FRF(self.f[mask], self.H[mask], self.std[mask], self.coherence[mask], self.source[mask])


def _series(name: str, values: ArrayLike) -> NDArray[np.float64]:
    a = np.asarray(values, dtype=float)
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise ParameterError(name, f"shape {a.shape}", "a 1-D array of finite samples")
    return a


def lpm_frf(
    u: ArrayLike,
    y: ArrayLike,
    fs: float,
    *,
    band: tuple[float, float],
    half_width: int = 4,
    degree: int = 2,
    source: int = 0,
) -> FRF:
    """Independent LPM estimates of ``Y / U`` over ``band`` [Hz] from one record.

    Parameters
    ----------
    u, y : array_like
        Input and output records of equal length, at ``fs``.
    fs : float
        Sample rate [Hz], > 0.
    band : (float, float)
        Lowest and highest centre frequency [Hz], ``0 < lo < hi <= fs / 2``.
    half_width : int
        Bins each side of a local fit ``n`` (the fits are ``2n + 1`` bins apart), >= degree + 2.
    degree : int
        Degree of the local polynomials of the response and of the transient, >= 0.
    source : int
        Label stored with each estimate (the record's or segment's index).

    Raises
    ------
    ParameterError
        For unequal records, settings out of range, or a record that gives fewer than
        :data:`MIN_ESTIMATES` estimates in the band (too short).
    """
    uu, yy = _series("input record", u), _series("output record", y)
    if uu.shape != yy.shape:
        raise ParameterError("input, output records", f"{uu.size}, {yy.size} samples", "of equal length")
    if not (math.isfinite(fs) and fs > 0):
        raise ParameterError("fs", fs, "a finite number > 0 Hz")
    lo, hi = band
    if not (0 < lo < hi <= fs / 2):
        raise ParameterError("band", band, f"0 < low < high <= {fs / 2:g} Hz")
    if degree < 0 or half_width < degree + 2:
        raise ParameterError("half_width, degree", (half_width, degree), "degree >= 0 and half_width >= degree + 2")
    n = uu.size
    ks = _centres(n, fs, band, half_width)
    if ks.size < MIN_ESTIMATES:
        raise ParameterError(
            "record length",
            f"{n / fs:.3g} s",
            f"long enough for {MIN_ESTIMATES} estimates in {lo:g}..{hi:g} Hz "
            f"(at least {min_record_samples(fs, band, half_width=half_width) / fs:.3g} s)",
        )
    df = fs / n
    u_f, y_f = np.fft.rfft(uu - uu.mean()), np.fft.rfft(yy - yy.mean())
    r = np.arange(-half_width, half_width + 1)
    powers = np.vander(r, degree + 1, increasing=True).astype(complex)
    u_loc, y_loc = u_f[ks[:, None] + r], y_f[ks[:, None] + r]
    k_mat = np.concatenate([u_loc[:, :, None] * powers, np.broadcast_to(powers, (*u_loc.shape, degree + 1))], axis=2)
    kh = np.conj(np.swapaxes(k_mat, 1, 2))
    gram = kh @ k_mat
    theta = np.linalg.solve(gram, kh @ y_loc[:, :, None])[:, :, 0]
    res = y_loc - (k_mat @ theta[:, :, None])[:, :, 0]
    dof = r.size - 2 * (degree + 1)
    noise = np.sum(np.abs(res) ** 2, axis=1) / dof
    power = np.mean(np.abs(y_loc) ** 2, axis=1)
    cov00 = np.real(np.linalg.inv(gram)[:, 0, 0])
    with np.errstate(divide="ignore", invalid="ignore"):
        coherence = np.clip(np.where(power > 0, 1.0 - noise / power, 0.0), 0.0, 1.0)
    # The output noise spectrum is smooth, the single estimates of it are not (few dof each).
    box = np.ones(2 * min(_SMOOTH, (noise.size - 1) // 2) + 1)
    smooth = np.convolve(noise, box, "same") / np.convolve(np.ones(noise.size), box, "same")
    std = np.sqrt(np.maximum(smooth * cov00, 0.0))
    f = np.asarray(ks * df, dtype=np.float64)
    return FRF(f, theta[:, 0].astype(np.complex128), std, coherence, np.full(f.size, source, dtype=np.int64))


def _centres(n: int, fs: float, band: tuple[float, float], half_width: int) -> NDArray[np.int64]:
    """The DFT bins the local fits of an ``n``-sample record are centred on, inside ``band``."""
    if n <= 0:
        return np.zeros(0, dtype=np.int64)
    df = fs / n
    first = max(half_width + 1, math.ceil(band[0] / df - 1e-9))
    last = min(n // 2 - half_width - 1, math.floor(band[1] / df + 1e-9))
    return np.arange(first, last + 1, 2 * half_width + 1, dtype=np.int64)


def min_record_samples(fs: float, band: tuple[float, float], *, half_width: int = 4) -> int:
    """The fewest samples of a record that gives :data:`MIN_ESTIMATES` estimates in ``band``.

    Parameters
    ----------
    fs : float
        Sample rate [Hz], > 0.
    band : (float, float)
        Lowest and highest centre frequency [Hz], ``0 < lo < hi <= fs / 2``.
    half_width : int
        As for :func:`lpm_frf`.

    Returns
    -------
    int
        The least ``n`` for which :func:`lpm_frf` does not refuse the record as too short.

    Raises
    ------
    ParameterError
        For a band outside ``0 < lo < hi <= fs / 2``.

    Examples
    --------
    >>> min_record_samples(1000.0, (0.5, 20.0))
    3400
    """
    lo, hi = band
    if not (math.isfinite(fs) and fs > 0 and 0 < lo < hi <= fs / 2):
        raise ParameterError("band", band, f"0 < low < high <= {fs / 2:g} Hz")
    step = 2 * half_width + 1
    # The centres span at most (hi - lo) n / fs + 1 bins: no shorter record can hold enough.
    n = max(2 * (half_width + 1), math.floor(((MIN_ESTIMATES - 1) * step - 1) * fs / (hi - lo)))
    while _centres(n, fs, band, half_width).size < MIN_ESTIMATES:
        n += 1
    return n


def strut_frf(
    body_acc: ArrayLike,
    working_space: ArrayLike,
    fs: float,
    *,
    ms: float,
    band: tuple[float, float] = (0.5, 20.0),
    half_width: int = 4,
    degree: int = 2,
    source: int = 0,
) -> FRF:
    """The strut's impedance ``Z = F / v`` [N s/m] from body acceleration [m/s^2] and working space [m].

    ``F = -ms a`` and ``v = d(working space)/dt`` (see the module notes); ``ms`` [kg], > 0.

    Raises
    ------
    ParameterError
        As :func:`lpm_frf`, or for ``ms`` out of range.
    """
    if not (math.isfinite(ms) and ms > 0):
        raise ParameterError("ms (sprung mass)", ms, "a finite number > 0 kg")
    force = -ms * _series("body acceleration", body_acc)
    t = lpm_frf(working_space, force, fs, band=band, half_width=half_width, degree=degree, source=source)
    jw = 2j * np.pi * t.f
    return FRF(t.f, t.H / jw, t.std / np.abs(jw), t.coherence, t.source)


def port_frf(
    voltage: ArrayLike,
    current: ArrayLike,
    fs: float,
    *,
    band: tuple[float, float] = (0.5, 20.0),
    half_width: int = 4,
    degree: int = 2,
    source: int = 0,
) -> FRF:
    """The network's admittance ``I / V`` [S] from its terminal voltage [V] and current [A]."""
    return lpm_frf(voltage, current, fs, band=band, half_width=half_width, degree=degree, source=source)


def split_segments(n: int, fs: float, segment: float) -> list[slice]:
    """Consecutive slices of about ``segment`` seconds covering ``n`` samples (at least one)."""
    if not (math.isfinite(segment) and segment > 0):
        raise ParameterError("segment", segment, "a finite number > 0 s")
    count = max(1, int(n // max(1, round(segment * fs))))
    edges = np.linspace(0, n, count + 1).round().astype(int)
    return [slice(int(a), int(b)) for a, b in itertools.pairwise(edges)]


def concatenate(parts: list[FRF]) -> FRF:
    """Estimates of several records (or segments) together, sorted by frequency."""
    if not parts:
        raise ParameterError("frequency responses", 0, "at least one")
    f = np.concatenate([p.f for p in parts])
    order = np.argsort(f, kind="stable")
    return FRF(
        f[order],
        np.concatenate([p.H for p in parts])[order],
        np.concatenate([p.std for p in parts])[order],
        np.concatenate([p.coherence for p in parts])[order],
        np.concatenate([p.source for p in parts])[order],
    )
