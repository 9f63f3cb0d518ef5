"""Integer-order linear time-invariant models: realisation, discretisation, fast simulation.

A continuous model ``x' = A x + B u, y = C x + D u`` (:class:`StateSpace`) comes from a
rational :class:`~fosusp_core.fotf.FOTF` by :func:`realise` or from an interconnection
(:func:`feedback`). :func:`discretise` turns it into a :class:`DiscreteStateSpace`
``x[k+1] = Ad x[k] + Bd u[k], y[k] = Cd x[k] + Dd u[k]``, which simulates a whole record at
once (:meth:`DiscreteStateSpace.simulate`) or one sample at a time with explicit state
(:meth:`DiscreteStateSpace.step`, for streaming use).

Realisation
-----------
High-degree rational functions (an M-cell Oustaloup approximation per fractional element)
have polynomial coefficients spanning many decades, so :func:`realise` works in the scaled
variable ``x = s / w0`` (``w0`` the geometric mean of the pole magnitudes), realises there in
controller canonical form (``scipy.signal.tf2ss``'s), unscales the time axis and balances the
state matrix by a diagonal similarity of powers of two (exact in floating point). The result
is always checked against the rational function it came from; a disagreement raises
:class:`~fosusp_core.errors.RealisationError`.

Fast simulation
---------------
Block arithmetic instead of a loop over samples (see :class:`DiscreteStateSpace`): per block of
1024 samples, the free response of the block's initial state plus an FFT convolution with the
impulse response, with the state carried between blocks by ``Ad^1024``. It uses nothing but
powers of ``Ad`` (no eigen- or Schur decomposition, so no conditioning to check) and equals
the per-sample recursion to rounding.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np

from fosusp_core.errors import ParameterError, RealisationError

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.fotf import FOTF

__all__ = [
    "StateSpace",
    "DiscreteStateSpace",
    "DiscretisationMethod",
    "realise",
    "realisation_error",
    "feedback",
    "discretise",
    "REALISATION_RTOL",
]

DiscretisationMethod = Literal["zoh", "foh", "tustin"]

REALISATION_RTOL = 1e-6
"""Largest relative frequency-response error a realisation may have against its source."""

_CHECK_POINTS = 240


def _matrix(name: str, value: ArrayLike, shape: tuple[int, int]) -> NDArray[np.float64]:
    arr = np.asarray(value, dtype=float)
    if arr.size == 0 and 0 in shape:
        return np.zeros(shape)
    arr = np.atleast_2d(arr)
    if arr.shape != shape:
        raise ParameterError(f"{name} shape", arr.shape, f"{shape} for this model")
    if not np.all(np.isfinite(arr)):
        raise ParameterError(name, "non-finite entries", "finite numbers")
    return arr


def _dims(
    A: ArrayLike, B: ArrayLike, C: ArrayLike, D: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    d = np.atleast_2d(np.asarray(D, dtype=float))
    p, m = d.shape
    a = np.asarray(A, dtype=float)
    n = 0 if a.size == 0 else int(np.atleast_2d(a).shape[0])
    return (
        _matrix("A", A, (n, n)),
        _matrix("B", B, (n, m)),
        _matrix("C", C, (p, n)),
        _matrix("D", d, (p, m)),
    )


def _names(given: tuple[str, ...], prefix: str, count: int) -> tuple[str, ...]:
    if not given:
        return tuple(f"{prefix}{i}" for i in range(count))
    if len(given) != count:
        raise ParameterError(f"{prefix} names", given, f"{count} names")
    return tuple(given)


@dataclass(frozen=True, eq=False)
class StateSpace:
    """Continuous-time model ``x' = A x + B u``, ``y = C x + D u``.

    Parameters
    ----------
    A, B, C, D : ndarray
        State, input, output and feedthrough matrices, shapes ``(n, n)``, ``(n, m)``,
        ``(p, n)``, ``(p, m)``; time in seconds.
    inputs, outputs : tuple of str, optional
        Signal names (``("zr",)``); empty means ``u0, u1, ...`` and ``y0, y1, ...``.
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        a, b, c, d = _dims(self.A, self.B, self.C, self.D)
        object.__setattr__(self, "A", a)
        object.__setattr__(self, "B", b)
        object.__setattr__(self, "C", c)
        object.__setattr__(self, "D", d)
        object.__setattr__(self, "inputs", _names(self.inputs, "u", d.shape[1]))
        object.__setattr__(self, "outputs", _names(self.outputs, "y", d.shape[0]))

    @property
    def n_states(self) -> int:
        return int(self.A.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.D.shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self.D.shape[0])

    def input_index(self, name: str) -> int:
        """Position of the input called ``name``."""
        return _index(self.inputs, name, "input")

    def output_index(self, name: str) -> int:
        """Position of the output called ``name``."""
        return _index(self.outputs, name, "output")

    def freqresp(self, w: ArrayLike) -> NDArray[np.complex128]:
        """Frequency response ``C (jw I - A)^-1 B + D`` at ``w`` [rad/s], shape ``(len(w), p, m)``."""
        w_arr = np.atleast_1d(np.asarray(w, dtype=float))
        return _freqresp(self.A, self.B, self.C, self.D, 1j * w_arr)

    def poles(self) -> NDArray[np.complex128]:
        """Eigenvalues of ``A`` [rad/s]."""
        out: NDArray[np.complex128] = np.linalg.eigvals(self.A).astype(complex)
        return out

    def discretise(self, dt: float, method: DiscretisationMethod = "zoh") -> DiscreteStateSpace:
        """See :func:`discretise`."""
        return discretise(self, dt, method)


def _index(names: tuple[str, ...], name: str, kind: str) -> int:
    if name not in names:
        raise ParameterError(f"{kind} name", name, "one of " + ", ".join(names))
    return names.index(name)


def _freqresp(
    A: NDArray[np.float64],
    B: NDArray[np.float64],
    C: NDArray[np.float64],
    D: NDArray[np.float64],
    s: NDArray[np.complex128],
) -> NDArray[np.complex128]:
    n = A.shape[0]
    if n == 0:
        return np.broadcast_to(D.astype(complex), (s.size, *D.shape)).copy()
    resolvent = s[:, None, None] * np.eye(n)[None, :, :] - A[None, :, :]
    x = np.linalg.solve(resolvent, np.broadcast_to(B.astype(complex), (s.size, *B.shape)))
    out: NDArray[np.complex128] = (C @ x + D).astype(complex)
    return out


# ---------------------------------------------------------------------------- realisation
def _natural_scale(den: NDArray[np.float64]) -> float:
    nz = np.flatnonzero(den)
    hi, lo = int(nz[0]), int(nz[-1])
    if lo == hi:
        return 1.0
    # |d_lo / d_hi|^(1 / degree span) is the geometric mean of the non-zero root magnitudes.
    return float(abs(den[lo] / den[hi]) ** (1.0 / (lo - hi)))


def realisation_error(ss: StateSpace, g: FOTF, w: ArrayLike, *, output: int = 0, input: int = 0) -> float:
    """Largest relative difference of one channel of ``ss`` from ``g`` at ``w`` [rad/s].

    The difference is taken relative to ``|g|`` pointwise, floored at ``1e-12 max |g|`` so a
    zero of ``g`` does not count as an infinite error.
    """
    w_arr = np.atleast_1d(np.asarray(w, dtype=float))
    h = ss.freqresp(w_arr)[:, output, input]
    ref = g.freqresp(w_arr)
    scale = np.maximum(np.abs(ref), 1e-12 * float(np.max(np.abs(ref))) + np.finfo(float).tiny)
    return float(np.max(np.abs(h - ref) / scale))


_SHOWN_TERMS = 6
"""Most numerator terms an error message writes out: a degree-51 polynomial is a page, not a line."""


def realise(
    g: FOTF,
    *,
    w0: float | None = None,
    check_w: ArrayLike | None = None,
    rtol: float = REALISATION_RTOL,
    inputs: tuple[str, ...] = (),
    outputs: tuple[str, ...] = (),
) -> StateSpace:
    """A verified state-space realisation of a proper rational transfer function.

    Parameters
    ----------
    g : FOTF
        Rational (integer non-negative orders) and proper.
    w0 : float, optional
        Frequency scale [rad/s] of the realisation variable ``x = s / w0``; default the
        geometric mean of the denominator's root magnitudes.
    check_w : array_like, optional
        Angular frequencies [rad/s] at which the realisation is checked against ``g``; default
        240 log-spaced points over ``w0 * 1e-4 .. w0 * 1e4`` widened to cover 1 mHz..10 kHz.
    rtol : float
        Largest allowed relative error (see :func:`realisation_error`).
    inputs, outputs : tuple of str
        Signal names of the result.

    Raises
    ------
    ParameterError
        If ``g`` is not rational.
    RealisationError
        If ``g`` is improper, or the realisation disagrees with ``g`` by more than ``rtol``.
    """
    num, den = g.to_rational()
    den = np.trim_zeros(den, "f")
    num = np.trim_zeros(num, "f")
    if num.size > den.size:
        what = g if num.size <= _SHOWN_TERMS else f"({num.size} numerator and {den.size} denominator coefficients)"
        raise RealisationError(
            f"transfer function {what} is improper (numerator degree {num.size - 1} > denominator degree "
            f"{den.size - 1}): no state space realises it"
        )
    scale = _natural_scale(den) if w0 is None else float(w0)
    if not (np.isfinite(scale) and scale > 0):
        raise ParameterError("w0", w0, "a finite frequency > 0 rad/s")
    nx, dx = g.scaled(scale).to_rational()
    nx = np.trim_zeros(nx, "f")
    import scipy.linalg as sla  # type: ignore[import-untyped]  # imported when used

    a, b, c, d = _controller_form(nx if nx.size else np.zeros(1), np.trim_zeros(dx, "f"))
    # In x = s / w0 the model runs on the time axis tau = w0 t: d/dt = w0 d/dtau.
    a = a * scale
    b = b * scale
    if a.size:
        a, t = sla.matrix_balance(a, permute=False)
        tdiag = np.diag(t)
        b = b / tdiag[:, None]
        c = c * tdiag[None, :]
    ss = StateSpace(a, b, c, d, inputs=inputs, outputs=outputs)
    if check_w is None:
        lo = min(scale * 1e-4, 2 * np.pi * 1e-3)
        hi = max(scale * 1e4, 2 * np.pi * 1e4)
        check_w = np.logspace(np.log10(lo), np.log10(hi), _CHECK_POINTS)
    with np.errstate(over="ignore", invalid="ignore"):  # a non-finite response is reported below
        err = realisation_error(ss, g, check_w)
    if not np.isfinite(err):
        # A relative error of nan says nothing; what went wrong is the conditioning of the
        # polynomials, so name it and how far it is out of reach.
        raise RealisationError(
            f"state-space realisation of degree {ss.n_states} has a non-finite frequency response: "
            f"its denominator's coefficients span {_decades(dx):.0f} decades even in x = s / w0, "
            f"beyond double precision (a realisation must reproduce it within {rtol:g} relative)"
        )
    if not err <= rtol:
        raise RealisationError(
            f"state-space realisation of degree {ss.n_states} disagrees with its transfer function by "
            f"{err:.3g} relative (allowed {rtol:g})"
        )
    return ss


def _controller_form(
    num: NDArray[np.float64], den: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """``A, B, C, D`` of ``num / den`` (descending powers, ``den[0] != 0``) in controller canonical form.

    The matrices of ``scipy.signal.tf2ss``, its trimming of leading numerator coefficients within
    1e-14 of zero included, without importing ``scipy.signal``: that import takes a second (its
    docstrings are rewritten as it loads), on the critical path of a node's configure.
    """
    num, den = num / den[0], den / den[0]
    lead = next((i for i, v in enumerate(num) if abs(v) > 1e-14), num.size - 1)
    num = np.concatenate((np.zeros(den.size - (num.size - lead)), num[lead:]))
    d = num[:1].reshape(1, 1)
    if den.size == 1:  # a gain: scipy's one state that nothing drives or sees
        return np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1)), d
    a = np.vstack((-den[None, 1:], np.eye(den.size - 2, den.size - 1)))
    b = np.eye(den.size - 1, 1)
    c = num[None, 1:] - num[0] * den[None, 1:]
    return a, b, c, d


def _decades(poly: NDArray[np.float64]) -> float:
    """Decades between the largest and the smallest non-zero coefficient magnitude."""
    mags = np.abs(poly[poly != 0.0])
    return float(np.log10(mags.max() / mags.min())) if mags.size else 0.0


def feedback(plant: StateSpace, element: StateSpace, *, measured: str, actuated: str) -> StateSpace:
    """Close a loop: ``element`` maps the plant output ``measured`` onto the plant input ``actuated``.

    The closed loop keeps the plant's other inputs and all its outputs; its state is the plant
    state followed by the element state. The plant must not feed ``actuated`` through to
    ``measured`` directly (``D = 0`` there), so the loop has no algebraic part.

    Raises
    ------
    ParameterError
        For unknown signal names, a multi-channel element, or an algebraic loop.
    """
    if element.n_inputs != 1 or element.n_outputs != 1:
        raise ParameterError("element channels", (element.n_inputs, element.n_outputs), "one input and one output")
    i_u = plant.input_index(actuated)
    i_y = plant.output_index(measured)
    if plant.D[i_y, i_u] != 0.0:
        raise ParameterError(
            f"plant feedthrough {actuated} -> {measured}", float(plant.D[i_y, i_u]), "0 (no algebraic loop)"
        )
    keep = [j for j in range(plant.n_inputs) if j != i_u]
    bu = plant.B[:, [i_u]]
    du = plant.D[:, [i_u]]
    cy = plant.C[[i_y], :]
    dy = plant.D[[i_y], :][:, keep]
    ae, be, ce, de = element.A, element.B, element.C, element.D
    # u_fb = ce xe + de (cy xp + dy u): substitute into both state equations and the outputs.
    a = np.block([[plant.A + bu @ de @ cy, bu @ ce], [be @ cy, ae]])
    b = np.vstack([plant.B[:, keep] + bu @ de @ dy, be @ dy])
    c = np.hstack([plant.C + du @ de @ cy, du @ ce])
    d = plant.D[:, keep] + du @ de @ dy
    return StateSpace(a, b, c, d, inputs=tuple(plant.inputs[j] for j in keep), outputs=plant.outputs)


# ---------------------------------------------------------------------------- discretisation
def discretise(ss: StateSpace, dt: float, method: DiscretisationMethod = "zoh") -> DiscreteStateSpace:
    """Discretise a continuous model at the sample interval ``dt`` [s].

    Parameters
    ----------
    ss : StateSpace
        The continuous model.
    dt : float
        Sample interval [s], > 0.
    method : {"zoh", "foh", "tustin"}
        ``"zoh"`` (default): exact for inputs held constant over each sample (a DAC, a sampled
        command), from one matrix exponential of ``[[A, B], [0, 0]] dt``. Every pole maps exactly
        to ``exp(p dt)``, so fast stiff modes stay exact and stable at any rate.
        ``"foh"``: exact for inputs linear between samples (the triangle hold of Franklin and
        Powell), from one matrix exponential of ``[[A, B, 0], [0, 0, I / dt], [0, 0, 0]] dt``;
        the state is then ``x - G1 u`` and ``Dd = D + C G1``. It has no half-sample lag: a
        sampled continuous signal (a road) is reproduced to second order, which matters when an
        output is a small difference of a state and the input (tyre load ``kt (zu - zr)``).
        ``"tustin"``: bilinear transform, the trapezoidal rule (second order, warps
        frequencies near Nyquist).

    Raises
    ------
    ParameterError
        For a bad interval or method.
    """
    if not (np.isfinite(dt) and dt > 0):
        raise ParameterError("dt (sample interval)", dt, "a finite number > 0 s")
    n, m = ss.n_states, ss.n_inputs
    import scipy.linalg as sla  # imported when used

    if method == "zoh":
        aug = np.zeros((n + m, n + m))
        aug[:n, :n] = ss.A * dt
        aug[:n, n:] = ss.B * dt
        e = sla.expm(aug)
        ad, bd, cd, dd = e[:n, :n], e[:n, n:], ss.C.copy(), ss.D.copy()
        state_map = None
    elif method == "foh":
        aug = np.zeros((n + 2 * m, n + 2 * m))
        aug[:n, :n] = ss.A * dt
        aug[:n, n : n + m] = ss.B * dt
        aug[n : n + m, n + m :] = np.eye(m)
        e = sla.expm(aug)
        phi, g0, g1 = e[:n, :n], e[:n, n : n + m], e[:n, n + m :]
        # x[k+1] = phi x[k] + g0 u[k] + g1 (u[k+1] - u[k]); the state x - g1 u makes it causal.
        ad, bd, cd, dd = phi, g0 + (phi - np.eye(n)) @ g1, ss.C.copy(), ss.D + ss.C @ g1
        state_map = (np.eye(n), -g1)
    elif method == "tustin":
        # Trapezoidal rule (I - hA/2) x[k+1] = (I + hA/2) x[k] + hB/2 (u[k] + u[k+1]), made causal
        # with the state (I - hA/2) x - hB/2 u.
        half_a, half_b = ss.A * (dt / 2), ss.B * (dt / 2)
        lu = sla.lu_factor(np.eye(n) - half_a)
        ad = (np.eye(n) + half_a) @ sla.lu_solve(lu, np.eye(n))
        bd = (ad + np.eye(n)) @ half_b
        cd = sla.lu_solve(lu, ss.C.T, trans=1).T  # C (I - hA/2)^-1
        dd = ss.D + cd @ half_b
        state_map = (np.eye(n) - half_a, -half_b)
    else:
        raise ParameterError("discretisation method", method, "'zoh', 'foh' or 'tustin'")
    return DiscreteStateSpace(
        ad, bd, cd, dd, float(dt), inputs=ss.inputs, outputs=ss.outputs, method=method, state_map=state_map
    )


_BLOCK = 1024  # samples per block of the block simulator


@dataclass(frozen=True)
class _Blocks:
    """Precomputed block operators for outputs ``y = C x + D u`` over blocks of ``L`` samples."""

    free: NDArray[np.float64]  # (n, L * p): x_b -> outputs over the block (C Ad^j x_b)
    impulse_fft: NDArray[np.complex128]  # (p, m, L + 1): rfft of the impulse response h_0..h_{L-1}, length 2L
    reach: NDArray[np.float64]  # (L * m, n): block inputs -> state at the next block start
    carry: NDArray[np.float64]  # (n, n): Ad^L


def _powers(a: NDArray[np.float64], count: int) -> NDArray[np.float64]:
    """``Ad^0 .. Ad^(count-1)``, shape ``(count, n, n)``, by doubling (log2(count) batched products)."""
    n = a.shape[0]
    out = np.empty((count, n, n))
    out[0] = np.eye(n)
    have, step = 1, a.copy()
    while have < count:
        take = min(have, count - have)
        out[have : have + take] = out[:take] @ step  # A^(have + j) = A^j A^have
        have += take
        step = step @ step
    return out


def _blocks(
    ad: NDArray[np.float64], bd: NDArray[np.float64], c: NDArray[np.float64], d: NDArray[np.float64]
) -> _Blocks:
    n, m, p, length = ad.shape[0], bd.shape[1], c.shape[0], _BLOCK
    pw = _powers(ad, length + 1)  # Ad^0 .. Ad^L
    obs = c[None, :, :] @ pw[:length]  # (L, p, n): C Ad^j
    ctrl = pw[:length] @ bd[None, :, :]  # (L, n, m): Ad^j Bd
    h = np.empty((length, p, m))
    h[0] = d
    h[1:] = c[None, :, :] @ ctrl[:-1]  # h_j = C Ad^(j-1) Bd
    impulse_fft = np.fft.rfft(np.moveaxis(h, 0, -1), n=2 * length, axis=-1)
    # State at the next block start: sum_i Ad^(L-1-i) Bd u_i, laid out to multiply the flat block input.
    reach = ctrl[::-1].transpose(0, 2, 1).reshape(length * m, n)
    free = obs.transpose(2, 0, 1).reshape(n, length * p)
    return _Blocks(free, impulse_fft, reach, pw[length])


@dataclass(frozen=True, eq=False)
class DiscreteStateSpace:
    """Discrete-time model ``x[k+1] = Ad x[k] + Bd u[k]``, ``y[k] = Cd x[k] + Dd u[k]``.

    Parameters
    ----------
    Ad, Bd, Cd, Dd : ndarray
        Shapes ``(n, n)``, ``(n, m)``, ``(p, n)``, ``(p, m)``.
    dt : float
        Sample interval [s].
    inputs, outputs : tuple of str, optional
        Signal names.
    method : str
        How it was discretised (``"zoh"``, ``"foh"``, ``"tustin"`` or ``"given"``).
    state_map : (ndarray, ndarray), optional
        ``(Tx, Tu)`` with discrete state ``= Tx x + Tu u`` for a continuous state ``x`` and
        input ``u`` (see :meth:`state_from`); ``None``: the states are the same.

    Notes
    -----
    :meth:`simulate` is exact block arithmetic, not an approximation of :meth:`step`: the record
    is cut into blocks of 1024 samples; within a block the response is the free response from
    the block's initial state (``C Ad^j x_b``, one matrix product for all blocks) plus the
    zero-state response (a convolution with the first 1024 impulse-response samples, by FFT),
    and the state is carried from block to block with ``Ad^1024``. Only the short carry
    recursion (one step per block) is a Python loop. The operators are built once per model
    from powers of ``Ad`` computed by repeated squaring.

    Examples
    --------
    >>> import numpy as np
    >>> sys = DiscreteStateSpace([[0.5]], [[1.0]], [[1.0]], [[0.0]], 0.001)
    >>> x = sys.initial_state()
    >>> y, x = sys.step(x, 1.0)
    >>> y, x = sys.step(x, 1.0)
    >>> float(y[0]), float(x[0])
    (1.0, 1.5)
    """

    Ad: NDArray[np.float64]
    Bd: NDArray[np.float64]
    Cd: NDArray[np.float64]
    Dd: NDArray[np.float64]
    dt: float
    inputs: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    method: str = field(default="given")
    state_map: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None

    def __post_init__(self) -> None:
        a, b, c, d = _dims(self.Ad, self.Bd, self.Cd, self.Dd)
        if self.state_map is not None:
            n, m = a.shape[0], b.shape[1]
            tx, tu = self.state_map
            object.__setattr__(
                self, "state_map", (_matrix("state_map[0]", tx, (n, n)), _matrix("state_map[1]", tu, (n, m)))
            )
        if not (np.isfinite(self.dt) and self.dt > 0):
            raise ParameterError("dt (sample interval)", self.dt, "a finite number > 0 s")
        object.__setattr__(self, "Ad", a)
        object.__setattr__(self, "Bd", b)
        object.__setattr__(self, "Cd", c)
        object.__setattr__(self, "Dd", d)
        object.__setattr__(self, "inputs", _names(self.inputs, "u", d.shape[1]))
        object.__setattr__(self, "outputs", _names(self.outputs, "y", d.shape[0]))

    @property
    def n_states(self) -> int:
        return int(self.Ad.shape[0])

    @property
    def n_inputs(self) -> int:
        return int(self.Dd.shape[1])

    @property
    def n_outputs(self) -> int:
        return int(self.Dd.shape[0])

    @property
    def fs(self) -> float:
        """Sample rate [Hz]."""
        return 1.0 / self.dt

    def input_index(self, name: str) -> int:
        return _index(self.inputs, name, "input")

    def output_index(self, name: str) -> int:
        return _index(self.outputs, name, "output")

    # ------------------------------------------------------------------ streaming
    def initial_state(self) -> NDArray[np.float64]:
        """The zero state (a fresh array; the model holds no state of its own)."""
        return np.zeros(self.n_states)

    def state_from(self, x: ArrayLike, u: ArrayLike) -> NDArray[np.float64]:
        """The discrete state that corresponds to the continuous state ``x`` [its units] with input ``u``.

        The hold discretisations keep the state only up to an input term (``"foh"``: ``x - G1 u``;
        ``"tustin"``: ``(I - A dt/2) x - B dt/2 u``); a known continuous state, such as a rest
        state, is carried over exactly with this map instead of being solved for.
        """
        xc = np.asarray(x, dtype=float)
        uk = np.atleast_1d(np.asarray(u, dtype=float))
        if xc.shape != (self.n_states,):
            raise ParameterError("continuous state shape", xc.shape, f"({self.n_states},)")
        if uk.shape != (self.n_inputs,):
            raise ParameterError("input sample shape", uk.shape, f"({self.n_inputs},)")
        if self.state_map is None:
            return xc.copy()
        tx, tu = self.state_map
        out: NDArray[np.float64] = tx @ xc + tu @ uk
        return out

    def step(self, state: ArrayLike, u: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """One sample: outputs ``y[k]`` and the next state ``x[k+1]`` from ``x[k]`` and ``u[k]``.

        A pure function of its arguments: ``state`` is not modified.

        Parameters
        ----------
        state : array_like
            ``x[k]``, shape ``(n,)``.
        u : float or array_like
            ``u[k]``, shape ``(m,)`` (a scalar for a single input).

        Returns
        -------
        y : ndarray
            ``(p,)`` outputs at sample k.
        new_state : ndarray
            ``x[k+1]``.
        """
        x = np.asarray(state, dtype=float)
        uk = np.atleast_1d(np.asarray(u, dtype=float))
        if uk.shape != (self.n_inputs,):
            raise ParameterError("input sample shape", uk.shape, f"({self.n_inputs},)")
        y: NDArray[np.float64] = self.Cd @ x + self.Dd @ uk
        new: NDArray[np.float64] = self.Ad @ x + self.Bd @ uk
        return y, new

    # ------------------------------------------------------------------ block simulation
    @cached_property
    def _output_blocks(self) -> _Blocks:
        return _blocks(self.Ad, self.Bd, self.Cd, self.Dd)

    @cached_property
    def _state_blocks(self) -> _Blocks:
        n, m = self.n_states, self.n_inputs
        return _blocks(self.Ad, self.Bd, np.eye(n), np.zeros((n, m)))

    def _inputs(self, u: ArrayLike) -> NDArray[np.float64]:
        arr = np.asarray(u, dtype=float)
        if arr.ndim == 1 and self.n_inputs == 1:
            arr = arr[:, None]
        if arr.ndim != 2 or arr.shape[1] != self.n_inputs:
            raise ParameterError("input record shape", arr.shape, f"(samples, {self.n_inputs})")
        if not np.all(np.isfinite(arr)):
            raise ParameterError("input record", "non-finite samples", "finite numbers")
        return arr

    def _x0(self, x0: ArrayLike | None) -> NDArray[np.float64]:
        if x0 is None:
            return self.initial_state()
        x = np.asarray(x0, dtype=float)
        if x.shape != (self.n_states,):
            raise ParameterError("initial state shape", x.shape, f"({self.n_states},)")
        return x

    def _run(
        self, blk: _Blocks, p: int, u: NDArray[np.float64], x0: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        length, m, n = _BLOCK, self.n_inputs, self.n_states
        nsamp = u.shape[0]
        nb = max(1, -(-nsamp // length))
        ub = np.zeros((nb * length, m))
        ub[:nsamp] = u
        ub = ub.reshape(nb, length, m)
        # Block-start states: x_{b+1} = Ad^L x_b + (reach @ u_b); the only loop, one pass per block.
        drive = ub.reshape(nb, length * m) @ blk.reach
        starts = np.empty((nb, n))
        x = x0
        for b in range(nb):
            starts[b] = x
            x = blk.carry @ x + drive[b]
        y = (starts @ blk.free).reshape(nb, length, p)
        spec = np.fft.rfft(ub, n=2 * length, axis=1)  # (nb, L + 1, m)
        zs = np.einsum("bfm,pmf->bfp", spec, blk.impulse_fft)
        y += np.fft.irfft(zs, n=2 * length, axis=1)[:, :length, :]
        y_flat: NDArray[np.float64] = y.reshape(nb * length, p)[:nsamp]
        # x holds the state after the padded record; the state after sample N comes from the last block start.
        last = (nsamp - 1) // length
        r = nsamp - last * length
        tail = ub[last, :r]
        x_end: NDArray[np.float64] = np.linalg.matrix_power(self.Ad, r) @ starts[last] + blk.reach[
            (length - r) * m :
        ].T @ tail.reshape(r * m)
        return y_flat, x_end

    def simulate(self, u: ArrayLike, x0: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Outputs for a whole input record, without a per-sample Python loop.

        Parameters
        ----------
        u : array_like
            Inputs ``u[0..N-1]``, shape ``(N, m)`` (or ``(N,)`` for one input).
        x0 : array_like, optional
            Initial state ``x[0]``; default zero.

        Returns
        -------
        y : ndarray
            Outputs ``y[0..N-1]``, shape ``(N, p)``.
        x_end : ndarray
            The state ``x[N]`` after the last sample: passing it as ``x0`` of the next record
            continues the run exactly as :meth:`step` would.
        """
        uu = self._inputs(u)
        x = self._x0(x0)
        if self.n_states == 0:
            return uu @ self.Dd.T, x
        return self._run(self._output_blocks, self.n_outputs, uu, x)

    def states(self, u: ArrayLike, x0: ArrayLike | None = None) -> NDArray[np.float64]:
        """State trajectory ``x[0..N]``, shape ``(N + 1, n)``, for the input record ``u``."""
        uu = self._inputs(u)
        x = self._x0(x0)
        if self.n_states == 0:
            return np.zeros((uu.shape[0] + 1, 0))
        xs, x_end = self._run(self._state_blocks, self.n_states, uu, x)
        out: NDArray[np.float64] = np.vstack([xs, x_end[None, :]])
        return out

    def freqresp(self, f_hz: ArrayLike) -> NDArray[np.complex128]:
        """Response ``Cd (z I - Ad)^-1 Bd + Dd`` at ``z = exp(j 2 pi f dt)``, shape ``(len(f), p, m)``."""
        f = np.atleast_1d(np.asarray(f_hz, dtype=float))
        return _freqresp(self.Ad, self.Bd, self.Cd, self.Dd, np.exp(2j * np.pi * f * self.dt))
