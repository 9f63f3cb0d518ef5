"""Offline simulation of the quarter car.

Exact frequency-domain RMS
--------------------------
Under a stationary ISO 8608 road the variance of each index is::

    sigma^2 = integral_0^inf |H(j 2 pi f)|^2 Gq(f) df

with ``H`` the exact (fractional) response of :func:`fosusp_core.quarter_car.frequency_response`
and ``Gq`` the one-sided road PSD of :func:`fosusp_core.road.road_psd`. No time stepping: the
integral is taken on a log grid in ``ln f`` and the high-frequency tail (integrand ~ f^-2 or
faster) is added in closed form.

Time-domain runs
----------------
:func:`time_response` runs a sampled road through the car. Methods:

- ``"foh"`` (default), ``"zoh"`` and ``"tustin"``: the car as an integer-order state space
  (built by interconnection, :func:`quarter_car_model`), discretised exactly at the road's
  sample rate (:func:`fosusp_core.lti.discretise`) and simulated in blocks
  (:class:`fosusp_core.lti.DiscreteStateSpace`). Fractional elements are replaced by an
  Oustaloup approximation: the car's own ``approximation`` if it has one, else ``cells``
  zero/pole pairs over ``band`` (defaults :data:`DEFAULT_CELLS`, :data:`DEFAULT_BAND`).
  The first-order hold is the default because the road is a sampled continuous signal: the
  zero-order hold sees it half a sample late while the tyre-load output ``kt (zu - zr)`` uses
  the sample itself, which biases the tyre-load RMS up by 1.4 % at 1 kHz on Class C at 20 m/s
  (0.7 % at 2 kHz); with the first-order hold all three indices are within 0.03 % of the exact
  RMS at 1 kHz. A network whose approximation has no verified state space (the coefficient
  form A..H with non-commensurate orders: degree 61 at 10 cells) is refused with what to use
  instead.
- ``"gl"``: the exact fractional model by short-memory Grunwald-Letnikov stepping
  (:func:`fosusp_core.grunwald.quarter_car_gl`), the reference for the approximations.
- ``"fft"``: the exact frequency response (fractional elements exact) applied to the record's
  spectrum with zero padding; for transient inputs such as a bump it is the exact response.

Every run starts at rest in static equilibrium on the first road sample.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, Protocol

import numpy as np

from fosusp_core.errors import ParameterError, RealisationError
from fosusp_core.fotf import FOTF
from fosusp_core.grunwald import DEFAULT_MEMORY, quarter_car_gl
from fosusp_core.lti import DiscreteStateSpace, DiscretisationMethod, StateSpace, discretise, feedback, realise
from fosusp_core.oustaloup import DEFAULT_BAND, DEFAULT_CELLS, oustaloup_approximation
from fosusp_core.quarter_car import INDICES, QuarterCar, frequency_response
from fosusp_core.road import bump, road_psd

if TYPE_CHECKING:
    from numpy.typing import ArrayLike, NDArray

    from fosusp_core.networks import Approximation

__all__ = [
    "Indices",
    "rms_exact",
    "DEFAULT_CELLS",
    "DEFAULT_BAND",
    "Method",
    "Profile",
    "TimeResponse",
    "approximation_for",
    "plant_model",
    "network_model",
    "quarter_car_model",
    "discrete_model",
    "rest_state",
    "time_response",
    "rms_time",
    "bump_ptp",
    "bump_response",
    "BUMP_LEAD_IN",
    "LiftOff",
    "lift_off",
]

Method = Literal["foh", "zoh", "tustin", "gl", "fft"]

_CHECK_HZ = (1e-3, 1e3)  # where a closed-loop model is checked against the exact rational car
_FFT_TAPER = 2.0  # [s] raised-cosine return of a record's end to its start level
_FFT_TAIL = 20.0  # [s] of zeros after it, for the response to decay before wrapping


class Profile(Protocol):
    """Anything with uniformly sampled time ``t`` [s] and road displacement ``z`` [m] (a RoadProfile)."""

    @property
    def t(self) -> NDArray[np.float64]: ...

    @property
    def z(self) -> NDArray[np.float64]: ...


@dataclass(frozen=True)
class Indices:
    """One value per performance index (RMS or peak-to-peak), in SI units."""

    body_acc: float
    working_space: float
    tyre_load: float

    def as_dict(self) -> dict[str, float]:
        return {k: float(getattr(self, k)) for k in INDICES}

    def __getitem__(self, index: str) -> float:
        return float(getattr(self, index))


_GRID_CACHE: dict[tuple[float, float, int], NDArray[np.float64]] = {}


def _log_grid(f_lo: float, f_hi: float, points: int) -> NDArray[np.float64]:
    key = (f_lo, f_hi, points)
    if key not in _GRID_CACHE:
        _GRID_CACHE[key] = np.logspace(np.log10(f_lo), np.log10(f_hi), points)
    return _GRID_CACHE[key]


def rms_exact(
    car: QuarterCar,
    road_class: str,
    speed: float,
    *,
    f_lo: float = 1e-3,
    f_hi: float = 1e3,
    points: int = 1200,
    approx: Approximation | None = None,
) -> Indices:
    """Exact RMS of the three indices on an ISO 8608 road, by PSD integration.

    Parameters
    ----------
    car : QuarterCar
        The suspension (fractional elements evaluated exactly unless approximated).
    road_class : str
        ISO 8608 class ``"A"`` .. ``"H"``.
    speed : float
        Vehicle speed [m/s], > 0.
    f_lo, f_hi : float
        Integration grid [Hz]; the tail above ``f_hi`` is added analytically.
    points : int
        Log-grid points (1200 over 6 decades: converged to < 1e-8 relative).

    Returns
    -------
    Indices
        RMS body acceleration [m/s^2], working space [m], dynamic tyre load [N].

    Examples
    --------
    >>> from fosusp_core.quarter_car import passive_reference
    >>> r = rms_exact(passive_reference(), "C", 20.0)
    >>> 0.5 < r.body_acc < 3.0
    True
    """
    f = _log_grid(f_lo, f_hi, points)
    g = road_psd(f, road_class, speed)
    r = frequency_response(car, f, approx)
    lnf = np.log(f)
    out = {}
    for name in INDICES:
        integrand = np.abs(r[name]) ** 2 * g * f  # d(ln f) = df / f
        var = np.trapezoid(integrand, lnf) + integrand[-1]  # tail: I(f) ~ C f^-2 => int_F^inf = I(F) F
        out[name] = float(np.sqrt(var))
    return Indices(**out)


# ---------------------------------------------------------------------------- models
def approximation_for(
    car: QuarterCar, cells: int = DEFAULT_CELLS, band: tuple[float, float] = DEFAULT_BAND
) -> Approximation | None:
    """The approximation a time-domain run uses: the car's own, else ``cells`` over ``band``.

    ``None`` for a car that is already integer-order (passive, or an integer network).
    """
    if car.approximation is not None:
        return car._approx
    if car.is_fractional:
        return oustaloup_approximation(band[0], band[1], cells)
    return None


def plant_model(car: QuarterCar) -> StateSpace:
    """The mechanical quarter car with the network force as an input.

    States ``[zs, zs', zu, zu']`` [m, m/s]; inputs ``zr`` (road [m]) and ``force`` (the
    electrical strut force [N], tension positive like the spring force ``k (zs - zu)``);
    outputs ``body_acc`` [m/s^2], ``working_space`` [m], ``tyre_load`` [N] and
    ``rel_velocity`` = zs' - zu' [m/s]. Spring ``k``, damper ``c`` and the inerter's
    inertance ``b`` are inside: ``b`` couples the two masses through the mass matrix
    ``[[ms + b, -b], [-b, mu + b]]``.
    """
    b = car.inerter.b if car.inerter is not None else 0.0
    mass = np.array([[car.ms + b, -b], [-b, car.mu + b]])
    # Forces on [body, wheel] = stiff @ x + drive @ [zr, force].
    stiff = np.array([[-car.k, -car.c, car.k, car.c], [car.k, car.c, -car.k - car.kt, -car.c]])
    drive = np.array([[0.0, -1.0], [car.kt, 1.0]])
    acc_x = np.linalg.solve(mass, stiff)
    acc_u = np.linalg.solve(mass, drive)
    a = np.zeros((4, 4))
    a[0, 1] = a[2, 3] = 1.0
    a[1], a[3] = acc_x
    bm = np.zeros((4, 2))
    bm[1], bm[3] = acc_u
    c = np.array([acc_x[0], [1.0, 0.0, -1.0, 0.0], [0.0, 0.0, car.kt, 0.0], [0.0, 1.0, 0.0, -1.0]])
    d = np.array([acc_u[0], [0.0, 0.0], [-car.kt, 0.0], [0.0, 0.0]])
    return StateSpace(a, bm, c, d, inputs=("zr", "force"), outputs=(*INDICES, "rel_velocity"))


def network_model(
    car: QuarterCar,
    *,
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    output: Literal["force", "current"] = "force",
) -> StateSpace | None:
    """The external network (behind the winding resistance) as a verified state space.

    Parameters
    ----------
    car : QuarterCar
        Its inerter's network is realised (fractional elements approximated as in
        :func:`approximation_for`).
    output : {"force", "current"}
        ``"force"``: relative velocity [m/s] -> electrical strut force [N] (``Ke Ye / (1 + Rm Ye)``);
        ``"current"``: terminal voltage [V] -> current [A] (``Ye / (1 + Rm Ye)``).

    Returns
    -------
    StateSpace or None
        ``None`` when the car has no network.

    Raises
    ------
    RealisationError
        If the realisation does not reproduce the rational admittance (see :func:`fosusp_core.lti.realise`).
    """
    if car.inerter is None:
        return None
    approx = approximation_for(car, cells, band)
    if output == "force":
        g = car.inerter.electrical_impedance(approx)
        names = (("rel_velocity",), ("force",))
    elif output == "current":
        g = car.inerter.terminal_admittance(approx)
        names = (("voltage",), ("current",))
    else:
        raise ParameterError("network output", output, "'force' or 'current'")
    if g is None:
        return None
    try:
        return realise(g, inputs=names[0], outputs=names[1])
    except RealisationError as e:
        raise RealisationError(_unrealisable(car, cells, band, e)) from e


_EXACT_INSTEAD = (
    "allowed: the network as `elements:`, or an `approximation:` (wb, wh [rad/s], cells) that realises, "
    "or the exact methods 'fft' and 'gl', which need no state space"
)


def _unrealisable(car: QuarterCar, cells: int, band: tuple[float, float], cause: RealisationError) -> str:
    """What failed when a car's network has no state space, and what the user can do instead."""
    if car.approximation is not None:
        how = "its approximation (" + ", ".join(f"{k} = {v:g}" for k, v in car.approximation.items()) + ")"
    else:
        how = f"{cells} Oustaloup cells per fractional power over {band[0]:.3g}..{band[1]:.3g} rad/s"
    network = car.inerter.network if car.inerter is not None else None
    form = "element form"
    if isinstance(network, FOTF):
        # The coefficient form is approximated term by term: s^(a+b), s^a and s^b each get their
        # own cells and both polynomials carry the product of the three denominators, so
        # non-commensurate orders give degree 6 cells + 1 (61) against the element form's 2 cells.
        orders = np.concatenate([network.num_orders, network.den_orders])
        powers = sorted({float(q) for q in orders if q != round(q)}, reverse=True)
        form = "coefficient form with powers " + ", ".join(f"s^{q:g}" for q in powers)
    return (
        f"the network of {car.name!r} ({form}) has no state-space model for the time-domain methods "
        f"'foh', 'zoh' and 'tustin' or the bench with {how}: {cause}; {_EXACT_INSTEAD}"
    )


def quarter_car_model(
    car: QuarterCar, *, cells: int = DEFAULT_CELLS, band: tuple[float, float] = DEFAULT_BAND
) -> StateSpace:
    """The closed-loop car: road ``zr`` [m] -> ``body_acc`` [m/s^2], ``working_space`` [m], ``tyre_load`` [N].

    Built by interconnection, never by multiplying polynomials: :func:`plant_model` with the
    relative velocity (a state, so no algebraic loop) fed through :func:`network_model`. The
    state is ``[zs, zs', zu, zu']`` followed by the network's states. The result is checked
    against the rational car (:func:`fosusp_core.quarter_car.frequency_response` with the same
    approximation) over 1 mHz..1 kHz.

    Raises
    ------
    RealisationError
        If the interconnected model disagrees with the rational car by more than 1e-6 relative.
    """
    plant = plant_model(car)
    net = network_model(car, cells=cells, band=band)
    if net is None:
        ss = StateSpace(plant.A, plant.B[:, :1], plant.C[:3], plant.D[:3, :1], inputs=("zr",), outputs=INDICES)
    else:
        loop = feedback(plant, net, measured="rel_velocity", actuated="force")
        ss = StateSpace(loop.A, loop.B, loop.C[:3], loop.D[:3], inputs=("zr",), outputs=INDICES)
    _check_car_model(ss, car, approximation_for(car, cells, band))
    return ss


def _check_car_model(ss: StateSpace, car: QuarterCar, approx: Approximation | None) -> None:
    f = np.logspace(np.log10(_CHECK_HZ[0]), np.log10(_CHECK_HZ[1]), 200)
    ref = frequency_response(car, f, approx)
    got = ss.freqresp(2 * np.pi * f)
    for i, name in enumerate(INDICES):
        r = ref[name]
        scale = np.maximum(np.abs(r), 1e-12 * float(np.max(np.abs(r))))
        err = float(np.max(np.abs(got[:, i, 0] - r) / scale))
        if not err <= 1e-6:
            raise RealisationError(
                f"closed-loop state space of {car.name!r} disagrees with its transfer function for {name} "
                f"by {err:.3g} relative (allowed 1e-06); {_EXACT_INSTEAD}"
            )


def discrete_model(
    car: QuarterCar,
    fs: float = 1000.0,
    *,
    method: DiscretisationMethod = "foh",
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
) -> DiscreteStateSpace:
    """:func:`quarter_car_model` discretised at ``fs`` [Hz] (first-order hold by default, see the module notes)."""
    if not (np.isfinite(fs) and fs > 0):
        raise ParameterError("fs (sample rate)", fs, "a finite number > 0 Hz")
    return discretise(quarter_car_model(car, cells=cells, band=band), 1.0 / fs, method)


def rest_state(model: DiscreteStateSpace, zr0: float) -> NDArray[np.float64]:
    """The discrete state of a car model at rest on a road held at ``zr0`` [m].

    For :func:`discrete_model` (input ``zr``) and for a discretised :func:`plant_model` (inputs
    ``zr``, ``force``, the force then zero): both masses at ``zr0``, velocities zero, the
    network unexcited (its states zero), mapped to the discrete state exactly
    (:meth:`fosusp_core.lti.DiscreteStateSpace.state_from`) rather than solved for, since the
    slow Oustaloup modes make ``I - Ad`` nearly singular.
    """
    x = np.zeros(model.n_states)
    x[0] = x[2] = zr0
    u = np.zeros(model.n_inputs)
    u[model.input_index("zr")] = zr0
    return model.state_from(x, u)


# ---------------------------------------------------------------------------- time responses
@dataclass(frozen=True, eq=False)
class TimeResponse:
    """A simulated record: time [s], the three indices and the road [m].

    Attributes
    ----------
    t : ndarray
        Sample times [s].
    body_acc, working_space, tyre_load : ndarray
        Body acceleration [m/s^2], suspension working space zs - zu [m], dynamic tyre load
        kt (zu - zr) [N].
    zr : ndarray
        Road displacement [m].
    method : str
        How it was computed (``"foh"``, ``"zoh"``, ``"tustin"``, ``"gl"``, ``"fft"``).
    """

    t: NDArray[np.float64]
    body_acc: NDArray[np.float64]
    working_space: NDArray[np.float64]
    tyre_load: NDArray[np.float64]
    zr: NDArray[np.float64]
    method: str

    def __getitem__(self, index: str) -> NDArray[np.float64]:
        if index not in INDICES:
            raise KeyError(f"unknown index {index!r}; known: {', '.join(INDICES)}")
        out: NDArray[np.float64] = getattr(self, index)
        return out

    def _window(self, discard: float) -> slice:
        if not (np.isfinite(discard) and 0 <= discard < self.t[-1] - self.t[0]):
            raise ParameterError("discard", discard, f"in [0, {self.t[-1] - self.t[0]:g}) s")
        return slice(int(np.searchsorted(self.t, self.t[0] + discard)), None)

    def rms(self, discard: float = 0.0) -> Indices:
        """RMS of each index, leaving out the first ``discard`` seconds."""
        sl = self._window(discard)
        return Indices(**{k: float(np.sqrt(np.mean(self[k][sl] ** 2))) for k in INDICES})

    def ptp(self) -> Indices:
        """Peak-to-peak of each index over the whole record."""
        return Indices(**{k: float(np.ptp(self[k])) for k in INDICES})


def _road_arrays(road: Profile | tuple[ArrayLike, ArrayLike]) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    if isinstance(road, tuple):
        t_in, z_in = road
    else:
        t_in, z_in = road.t, road.z
    t = np.asarray(t_in, dtype=float)
    z = np.asarray(z_in, dtype=float)
    if t.ndim != 1 or t.shape != z.shape or t.size < 2:
        raise ParameterError("road record", (t.shape, z.shape), "1-D t and z of the same length >= 2")
    steps = np.diff(t)
    dt = float(np.mean(steps))
    if not (dt > 0 and np.all(np.abs(steps - dt) <= 1e-6 * dt)):
        raise ParameterError("road time step", (float(steps.min()), float(steps.max())), "uniform and > 0 s")
    if not np.all(np.isfinite(z)):
        raise ParameterError("road displacement", "non-finite samples", "finite numbers [m]")
    return t, z, dt


def _fft_response(car: QuarterCar, z: NDArray[np.float64], dt: float) -> dict[str, NDArray[np.float64]]:
    n = z.size
    dev = z - z[0]  # every index has zero DC gain, so the level z[0] itself causes no response
    # The FFT frame is periodic: a record that ends away from its start level returns to it
    # smoothly, and the zeros after that let the response decay before it wraps onto the start.
    taper_n = int(round(_FFT_TAPER / dt))
    taper = dev[-1] * 0.5 * (1 + np.cos(np.pi * np.arange(1, taper_n + 1) / taper_n))
    total = n + taper_n + int(round(_FFT_TAIL / dt))
    nfft = 1 << int(np.ceil(np.log2(total)))
    x = np.zeros(nfft)
    x[:n] = dev
    x[n : n + taper_n] = taper
    spec = np.fft.rfft(x)
    r = frequency_response(car, np.fft.rfftfreq(nfft, dt))
    return {k: np.fft.irfft(r[k] * spec, nfft)[:n] for k in INDICES}


def time_response(
    car: QuarterCar,
    road: Profile | tuple[ArrayLike, ArrayLike],
    *,
    method: Method = "foh",
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    memory: float | None = DEFAULT_MEMORY,
) -> TimeResponse:
    """Time response of the car to a sampled road, starting at rest on the first sample.

    Parameters
    ----------
    car : QuarterCar
        The suspension.
    road : RoadProfile or (t, zr)
        Uniformly sampled road: times [s] and displacement [m]; its rate is the simulation rate.
    method : {"foh", "zoh", "tustin", "gl", "fft"}
        See the module notes. ``"gl"`` needs a car without an approximation.
    cells, band : int, (float, float)
        Oustaloup cells and band [rad/s] for a fractional car under ``"foh"``/``"zoh"``/``"tustin"``.
    memory : float or None
        Short memory [s] for ``"gl"`` (``None``: full history).

    Returns
    -------
    TimeResponse
        Body acceleration [m/s^2], working space [m], tyre load [N] at the road's samples.

    Examples
    --------
    >>> import numpy as np
    >>> from fosusp_core.quarter_car import passive_reference
    >>> t = np.arange(0, 2, 1e-3)
    >>> r = time_response(passive_reference(), (t, 0.01 * (t > 0.5)))
    >>> bool(abs(r.working_space[-1]) < 1e-3)
    True
    """
    t, z, dt = _road_arrays(road)
    if method in ("foh", "zoh", "tustin"):
        model = discrete_model(car, 1.0 / dt, method=method, cells=cells, band=band)
        y, _ = model.simulate(z, rest_state(model, float(z[0])))
        out = {k: y[:, i].copy() for i, k in enumerate(INDICES)}
    elif method == "gl":
        run = quarter_car_gl(car, z, dt, memory=memory)
        out = {"body_acc": run.body_acc, "working_space": run.working_space, "tyre_load": run.tyre_load}
    elif method == "fft":
        out = _fft_response(car, z, dt)
    else:
        raise ParameterError("method", method, "one of 'foh', 'zoh', 'tustin', 'gl', 'fft'")
    return TimeResponse(t, out["body_acc"], out["working_space"], out["tyre_load"], z, str(method))


def rms_time(
    car: QuarterCar,
    road: Profile | tuple[ArrayLike, ArrayLike],
    *,
    method: Method = "foh",
    discard: float = 0.0,
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    memory: float | None = DEFAULT_MEMORY,
) -> Indices:
    """RMS of the three indices of a time-domain run (see :func:`time_response`).

    ``discard`` [s] leaves out the start of the record (the run starts at rest, not in the
    road's stationary state).
    """
    return time_response(car, road, method=method, cells=cells, band=band, memory=memory).rms(discard)


BUMP_LEAD_IN = 1.0
"""Flat road before the bump in :func:`bump_response` [s]: the bump starts at this time."""


def bump_response(
    car: QuarterCar,
    *,
    height: float = 0.05,
    length: float = 0.3,
    speed: float = 10.0,
    fs: float = 1000.0,
    method: Method = "foh",
    tail: float = 5.0,
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    memory: float | None = DEFAULT_MEMORY,
) -> TimeResponse:
    """Time response to a 1 - cos bump (docs/PHYSICS.md §5.2: 0.05 m x 0.3 m at 10 m/s).

    Parameters
    ----------
    height, length : float
        Bump height and length [m].
    speed : float
        Vehicle speed [m/s].
    fs : float
        Sample rate [Hz].
    method : {"foh", "zoh", "tustin", "gl", "fft"}
        ``"fft"`` is the exact response (fractional elements exact, no approximation).
    tail : float
        Flat road after the bump [s] (:data:`BUMP_LEAD_IN` of flat road precedes it), long
        enough for the response to settle.
    cells, band, memory
        As for :func:`time_response`.

    Returns
    -------
    TimeResponse
        The record, the bump starting at ``t = BUMP_LEAD_IN``.
    """
    lead_in = BUMP_LEAD_IN
    prof = bump(height, length, speed, fs=fs, lead_in=lead_in, duration=lead_in + length / speed + tail)
    return time_response(car, prof, method=method, cells=cells, band=band, memory=memory)


def bump_ptp(
    car: QuarterCar,
    *,
    height: float = 0.05,
    length: float = 0.3,
    speed: float = 10.0,
    fs: float = 1000.0,
    method: Method = "foh",
    tail: float = 5.0,
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    memory: float | None = DEFAULT_MEMORY,
) -> Indices:
    """Peak-to-peak of each index over a 1 - cos bump (the record of :func:`bump_response`)."""
    return bump_response(
        car, height=height, length=length, speed=speed, fs=fs, method=method, tail=tail, cells=cells,
        band=band, memory=memory,
    ).ptp()  # fmt: skip


@dataclass(frozen=True)
class LiftOff:
    """Whether, when and by how much a tyre would leave the road.

    The linear quarter car has the tyre pull on the road whenever the dynamic tyre load
    ``kt (zu - zr)`` (positive: the contact force drops) exceeds the static wheel load; a real
    tyre leaves the road there and the model's indices after that moment no longer hold.

    Attributes
    ----------
    static_load : float
        Static wheel load [N] the dynamic load is held against.
    time : float or None
        First sample time [s] at which the dynamic load exceeds it; ``None`` if it never does.
    exceedance : float
        Largest ``tyre_load - static_load`` [N]; > 0 exactly when the tyre leaves the road.
    time_off : float
        Total time [s] the tyre would be off the road (samples above the static load).
    """

    static_load: float
    time: float | None
    exceedance: float
    time_off: float

    @property
    def lifts(self) -> bool:
        """True if the tyre would leave the road."""
        return self.time is not None


def lift_off(t: ArrayLike, tyre_load: ArrayLike, static_load: float) -> LiftOff:
    """Where a dynamic tyre load history would lift the tyre off the road.

    Parameters
    ----------
    t : array_like
        Sample times [s], uniformly spaced.
    tyre_load : array_like
        Dynamic tyre load ``kt (zu - zr)`` [N] at ``t`` (positive: less contact force).
    static_load : float
        Static wheel load [N], > 0 (:attr:`QuarterCar.static_wheel_load`).

    Returns
    -------
    LiftOff

    Raises
    ------
    ParameterError
        For a static load <= 0, or ``t`` and ``tyre_load`` not 1-D, of one length >= 1, finite.

    Examples
    --------
    >>> r = lift_off([0.0, 0.1, 0.2, 0.3], [0.0, 900.0, 1200.0, -500.0], 1000.0)
    >>> r.time, r.exceedance, r.lifts
    (0.2, 200.0, True)
    """
    tt = np.asarray(t, dtype=float)
    load = np.asarray(tyre_load, dtype=float)
    if not (np.isfinite(static_load) and static_load > 0):
        raise ParameterError("static wheel load", static_load, "a finite number > 0 N")
    if tt.ndim != 1 or tt.shape != load.shape or tt.size < 1:
        raise ParameterError("tyre load record", (tt.shape, load.shape), "1-D t and tyre load of the same length >= 1")
    if not (np.all(np.isfinite(tt)) and np.all(np.isfinite(load))):
        raise ParameterError("tyre load record", "non-finite samples", "finite times [s] and loads [N]")
    above = load > static_load
    dt = float(np.mean(np.diff(tt))) if tt.size > 1 else 0.0
    first = float(tt[int(np.argmax(above))]) if np.any(above) else None
    return LiftOff(float(static_load), first, float(np.max(load) - static_load), float(np.count_nonzero(above) * dt))
