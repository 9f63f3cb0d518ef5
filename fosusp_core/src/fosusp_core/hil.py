"""The sampled bench loop: simulated rig, circuit model and their exact discrete physics.

A hardware-in-the-loop (HIL) run closes the strut's electrical loop through a sampled
controller: at every sample ``k`` the rig's sensors are read, the circuit model turns the
measured relative velocity into a motor-drive current command, and the drive holds that
current until the next sample. This module holds that discrete loop as pure functions, so
the ROS nodes (``bench_nodes``), an offline re-run (:func:`fosusp_core.offline_loop.sampled_loop`)
and the tests all step exactly the same arithmetic. What a run plays (road, band limit, ramps)
is a run specification, :mod:`fosusp_core.run_spec`.

The rig
-------
:func:`rig_model` discretises the bench plant: the quarter car of
:func:`fosusp_core.simulate.plant_model` (inertance ``b`` inside), driven at the tyre patch by
the actuator, with the strut's electrical force as a second input. The two inputs are held
differently, both from one matrix exponential:

- the *displacement command* with a first-order hold: the servo-hydraulic actuator moves
  continuously between command samples. In lockstep the rig steps ``k -> k+1`` only once
  command ``k+1`` has arrived, so the hold is causal there; in the causal state
  ``xi = x - G1 c`` (see :func:`fosusp_core.lti.discretise`) a step needs only command ``k``.
- the *electrical force* with a zero-order hold: the motor drive holds its current command
  over a sample, so the zero-order hold is the exact physics of that channel.

Actuator dynamics (:class:`ActuatorDynamics`): a second-order servo loop
``xa'' = wn^2 (c - xa) - 2 zeta wn xa'`` behind a transport delay of whole samples; with
``natural_frequency = 0`` the actuator is ideal (``zr = c``). The delay is a FIFO of commands
in the rig state.

The sample at ``k`` is what the sensors read at ``t_k``: the force then acting is the one held
over ``[k-1, k)`` (the current command for ``[k, k+1)`` is computed from this very sample),
so the body acceleration sees ``f[k-1]``. Sensors (:class:`SensorModel`): accelerometer noise
[m/s^2 RMS], laser quantisation of the working space [m], load-cell noise [N RMS], and on a
built network's port (:func:`rig_port`) voltage [V RMS] and current [A RMS] noise, seeded; the
port's noise is a stream of its own, so the other channels read the same with or without it.
The relative velocity fed to the circuit model is the plant's (a velocity transducer), the
actuator displacement the servo's own LVDT reading, both exact.

The circuit model
-----------------
:func:`circuit_model` is the external network behind the motor: relative velocity ``v``
[m/s] -> terminal voltage ``Kv v`` [V] -> network current [A] (``Ye / (1 + Rm Ye)``, the
realisation of :func:`fosusp_core.simulate.network_model`, FO elements through their Oustaloup
approximation) -> strut force ``Kf i`` [N], with ``Kv Kf = Ke``. The network is discretised
with a zero-order hold on the sampled velocity and steps on the measured ``v[k]``, giving the
current for ``[k, k+1)``. How ``Ke`` splits into ``Kv`` and ``Kf`` does not change any force,
only the reported current and voltage: :func:`motor_constants` takes ``Kv = Kf = sqrt(Ke)`` by
default, which is the ideal PM motor with equal torque and back-EMF constants in SI units
(``kt_motor = ke_motor``) behind the ball screw.

Two ways of closing the loop (``electrical``):

- ``"emulated"``: the motor drive follows the circuit model's current command (emulate mode:
  any network on the bench without building it); the rig applies ``Kf i_cmd``, the command
  within the drive's current limit (``current_limit``: beyond it clamped and counted in the
  rig's state, as on the lab bench, :mod:`fosusp_core.drive_limit`).
- ``"built"``: the network is physically on the motor terminals (continuous, inside the rig
  model); the circuit model then only predicts current, voltage and force (monitor mode).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import TYPE_CHECKING, Literal

import numpy as np
import scipy.linalg as sla  # type: ignore[import-untyped]

from fosusp_core.drive_limit import NO_LIMIT, CurrentLimit, LimitState, limit_step
from fosusp_core.errors import ParameterError
from fosusp_core.lti import DiscreteStateSpace, StateSpace, discretise, feedback
from fosusp_core.simulate import DEFAULT_BAND, DEFAULT_CELLS, network_model, plant_model

if TYPE_CHECKING:
    from numpy.typing import NDArray

    from fosusp_core.inerter import MechatronicInerter
    from fosusp_core.quarter_car import QuarterCar

__all__ = [
    "Electrical",
    "RIG_OUTPUTS",
    "ActuatorDynamics",
    "DriveDynamics",
    "SensorModel",
    "motor_constants",
    "RigModel",
    "RigState",
    "rig_model",
    "rig_start",
    "rig_output",
    "rig_advance",
    "rig_drive_off",
    "rig_port",
    "CircuitModel",
    "CircuitOutput",
    "circuit_model",
    "circuit_start",
    "circuit_step",
]

Electrical = Literal["emulated", "built"]

RIG_OUTPUTS = ("body_acc", "working_space", "tyre_load", "rel_velocity", "actuator_disp")
"""What the rig's sensors read, in this order: [m/s^2], [m], [N], [m/s], [m]."""

_REL_VELOCITY = RIG_OUTPUTS.index("rel_velocity")
_ROWS = (*RIG_OUTPUTS, "port_force")  # the continuous rig's outputs: the built network's force last
_SENSED = (0, 1, 2)  # body_acc, working_space, tyre_load: the channels with sensor models


def _finite(name: str, value: float, lo: float, unit: str, *, strict: bool = False) -> float:
    v = float(value)
    ok = math.isfinite(v) and (v > lo if strict else v >= lo)
    if not ok:
        raise ParameterError(name, value, f"a finite number {'>' if strict else '>='} {lo:g} {unit}")
    return v


@dataclass(frozen=True, kw_only=True)
class ActuatorDynamics:
    """Servo-hydraulic actuator: second-order position loop behind a transport delay.

    Parameters
    ----------
    natural_frequency : float
        Closed-loop natural frequency of the servo [Hz], >= 0; 0 makes the actuator ideal
        (the tyre patch follows the command exactly, no delay allowed then either).
    damping : float
        Damping ratio of the servo loop [-], > 0.
    delay : float
        Transport delay of the command [s], >= 0, a whole number of sample periods at the rig
        rate (checked by :func:`rig_model`).
    """

    natural_frequency: float = 0.0
    damping: float = 0.7
    delay: float = 0.0

    def __post_init__(self) -> None:
        _finite("actuator natural_frequency", self.natural_frequency, 0.0, "Hz")
        _finite("actuator damping", self.damping, 0.0, "", strict=True)
        _finite("actuator delay", self.delay, 0.0, "s")
        if self.natural_frequency == 0.0 and self.delay != 0.0:
            raise ParameterError("actuator delay", self.delay, "0 s for an ideal actuator (natural_frequency = 0)")

    @property
    def ideal(self) -> bool:
        return self.natural_frequency == 0.0

    def delay_samples(self, fs: float) -> int:
        """The delay in whole samples at ``fs`` [Hz]; a delay off the sample grid is refused."""
        n = round(self.delay * fs)
        if abs(n - self.delay * fs) > 1e-6:
            raise ParameterError("actuator delay", self.delay, f"a whole number of sample periods (1 / {fs:g} Hz)")
        return int(n)


@dataclass(frozen=True, kw_only=True)
class DriveDynamics:
    """The motor drive of an emulated network: the loop's transport delay and current-loop lag.

    In emulate mode the current the circuit model computes from the velocity of sample ``k``
    is meant for ``[k, k+1)``. A real I/O path delivers it late: the drive applies it over
    ``[k+d, k+d+1)`` (``d = delay * fs``; on a cDAQ the AO lead, 150 ms with the sample bench
    file), through a current loop of finite bandwidth (a first-order lag). Both make the
    emulated impedance less passive than the network it stands for
    (:mod:`fosusp_core.passivity`).

    Parameters
    ----------
    delay : float
        Transport delay beyond the one-sample hold [s], >= 0, a whole number of sample periods
        (checked by :func:`rig_model`).
    bandwidth : float
        The drive's current-loop -3 dB bandwidth [Hz], >= 0; 0 is an ideal drive.
    """

    delay: float = 0.0
    bandwidth: float = 0.0

    def __post_init__(self) -> None:
        _finite("drive delay", self.delay, 0.0, "s")
        _finite("drive bandwidth", self.bandwidth, 0.0, "Hz")

    @property
    def ideal(self) -> bool:
        return self.delay == 0.0 and self.bandwidth == 0.0

    def delay_samples(self, fs: float) -> int:
        """The delay in whole samples at ``fs`` [Hz]; a delay off the sample grid is refused."""
        n = round(self.delay * fs)
        if abs(n - self.delay * fs) > 1e-6:
            raise ParameterError("drive delay", self.delay, f"a whole number of sample periods (1 / {fs:g} Hz)")
        return int(n)


@dataclass(frozen=True, kw_only=True)
class SensorModel:
    """Measurement errors of the rig's sensors.

    Parameters
    ----------
    accel_noise : float
        Accelerometer noise on the body acceleration [m/s^2 RMS], >= 0.
    laser_resolution : float
        Quantisation step of the laser displacement sensor (working space) [m], >= 0 (0: none).
    load_noise : float
        Load-cell noise on the dynamic tyre load [N RMS], >= 0.
    seed : int
        Seed of the noise generator (:func:`numpy.random.default_rng`), >= 0.
    port_voltage_noise : float
        Noise on the measured port voltage, the motor's terminals [V RMS], >= 0.
    port_current_noise : float
        Noise on the measured port current [A RMS], >= 0.

    Examples
    --------
    >>> s = SensorModel(port_voltage_noise=1.5e-3, port_current_noise=0.02, seed=1)
    >>> volts, amps = s.apply_port(np.zeros(50_000), np.zeros(50_000), s.port_generator().standard_normal((50_000, 2)))
    >>> round(float(volts.std()), 4), round(float(amps.std()), 3)
    (0.0015, 0.02)
    """

    accel_noise: float = 0.0
    laser_resolution: float = 0.0
    load_noise: float = 0.0
    seed: int = 0
    port_voltage_noise: float = 0.0
    port_current_noise: float = 0.0

    def __post_init__(self) -> None:
        _finite("accel_noise", self.accel_noise, 0.0, "m/s^2")
        _finite("laser_resolution", self.laser_resolution, 0.0, "m")
        _finite("load_noise", self.load_noise, 0.0, "N")
        _finite("port_voltage_noise", self.port_voltage_noise, 0.0, "V")
        _finite("port_current_noise", self.port_current_noise, 0.0, "A")
        if isinstance(self.seed, bool) or not isinstance(self.seed, (int, np.integer)) or self.seed < 0:
            raise ParameterError("sensor seed", self.seed, "an integer >= 0")

    def generator(self) -> np.random.Generator:
        """A fresh noise generator; drawing 3 normals per sample from it gives :meth:`apply`'s noise."""
        return np.random.default_rng(int(self.seed))

    def port_generator(self) -> np.random.Generator:
        """A fresh generator of the port's noise; 2 normals per sample (voltage, current) give
        :meth:`apply_port`'s noise.

        The seed's first child (:meth:`numpy.random.SeedSequence.spawn`), independent of
        :meth:`generator`'s stream: the other channels' noise stays what it was, port or no port.
        """
        return np.random.default_rng(np.random.SeedSequence(int(self.seed)).spawn(1)[0])

    def apply(self, y: NDArray[np.float64], noise: NDArray[np.float64]) -> NDArray[np.float64]:
        """Sensor readings from true outputs.

        Parameters
        ----------
        y : ndarray
            True rig outputs, shape ``(..., 5)`` in :data:`RIG_OUTPUTS` order.
        noise : ndarray
            Standard normal draws, shape ``(..., 3)`` (one row per sample, from :meth:`generator`
            in sample order).
        """
        out = np.array(y, dtype=float, copy=True)
        out[..., 0] += self.accel_noise * noise[..., 0]
        if self.laser_resolution > 0:
            out[..., 1] = np.round(out[..., 1] / self.laser_resolution) * self.laser_resolution
        out[..., 2] += self.load_noise * noise[..., 2]
        return out

    def apply_one(self, y: NDArray[np.float64], noise: NDArray[np.float64]) -> list[float]:
        """:meth:`apply` for one sample, in plain floats (the same arithmetic, bit for bit).

        The streaming rig calls this once per sample; numpy's per-call overhead would be most
        of its cost there.
        """
        out = [float(v) for v in y]
        out[0] += self.accel_noise * float(noise[0])
        q = self.laser_resolution
        if q > 0:
            out[1] = round(out[1] / q) * q  # half to even, as numpy.round
        out[2] += self.load_noise * float(noise[2])
        return out

    def apply_port(
        self, voltage: NDArray[np.float64], current: NDArray[np.float64], noise: NDArray[np.float64]
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Port readings from the true terminal voltage [V] and current [A] (:func:`rig_port`).

        Parameters
        ----------
        voltage, current : ndarray
            True port voltage [V] and current [A], shape ``(N,)``.
        noise : ndarray
            Standard normal draws, shape ``(N, 2)`` (one row per sample, from
            :meth:`port_generator` in sample order).

        Returns
        -------
        (ndarray, ndarray)
            The measured voltage [V] and current [A].
        """
        v = np.asarray(voltage, dtype=float) + self.port_voltage_noise * noise[:, 0]
        i = np.asarray(current, dtype=float) + self.port_current_noise * noise[:, 1]
        return v, i

    def apply_port_one(self, voltage: float, current: float, noise: NDArray[np.float64]) -> tuple[float, float]:
        """:meth:`apply_port` for one sample, in plain floats (the same arithmetic, bit for bit)."""
        return (
            float(voltage) + self.port_voltage_noise * float(noise[0]),
            float(current) + self.port_current_noise * float(noise[1]),
        )


def motor_constants(inerter: MechatronicInerter | None, force_per_current: float | None = None) -> tuple[float, float]:
    """The motor's ``(Kv, Kf)``: terminal voltage per relative velocity [V s/m], force per current [N/A].

    ``Kv Kf = Ke`` (:class:`fosusp_core.inerter.MechatronicInerter`). By default
    ``Kv = Kf = sqrt(Ke)``, the ideal PM motor with ``kt_motor = ke_motor`` in SI units (for
    the paper's 10 mm lead and ``kt ke = 0.0177``: ``kt = ke = 0.133``, ``Kf = 83.6 N/A``).
    A strut without an inerter has no motor: ``(0, 0)``.

    Parameters
    ----------
    inerter : MechatronicInerter or None
        The strut's inerter.
    force_per_current : float, optional
        ``Kf`` [N/A], > 0, when the motor's torque constant is known (``(2 pi / lead) kt_motor``).
    """
    if inerter is None:
        return 0.0, 0.0
    if force_per_current is None:
        k = math.sqrt(inerter.Ke)
        return k, k
    kf = _finite("force_per_current", force_per_current, 0.0, "N/A", strict=True)
    return inerter.Ke / kf, kf


# ---------------------------------------------------------------------------- the rig
def _drive_lag(plant: StateSpace, bandwidth: float) -> StateSpace:
    """``plant`` with its force input behind the drive's first-order current loop (last state)."""
    wc = 2 * np.pi * bandwidth
    n = plant.n_states
    a = np.block([[plant.A, plant.B[:, [1]]], [np.zeros((1, n)), np.array([[-wc]])]])
    b = np.block([[plant.B[:, [0]], np.zeros((n, 1))], [np.array([[0.0, wc]])]])
    c = np.hstack([plant.C, plant.D[:, [1]]])
    d = np.hstack([plant.D[:, [0]], np.zeros((plant.n_outputs, 1))])
    return StateSpace(a, b, c, d, inputs=plant.inputs, outputs=plant.outputs)


def _bench_plant(
    car: QuarterCar,
    actuator: ActuatorDynamics,
    electrical: Electrical,
    cells: int,
    band: tuple[float, float],
    drive: DriveDynamics,
) -> StateSpace:
    """Continuous bench: inputs (command [m], force [N]) -> :data:`RIG_OUTPUTS` and ``port_force``.

    ``port_force`` [N] is the force of a built network (zero when the network is emulated):
    what the motor's terminal current makes of it.
    """
    plant = plant_model(car)  # inputs zr, force; outputs body_acc, ws, tyre, rel_velocity
    # Road displacement as an extra output, so the actuator reading comes out of the same model.
    zero_row = np.zeros((1, plant.n_states))
    plant = StateSpace(
        plant.A,
        plant.B,
        np.vstack([plant.C, zero_row, zero_row]),
        np.vstack([plant.D, [[1.0, 0.0], [0.0, 0.0]]]),
        inputs=plant.inputs,
        outputs=_ROWS,
    )
    if electrical == "built":
        net = network_model(car, cells=cells, band=band, output="force")
        if net is not None:
            closed = feedback(plant, net, measured="rel_velocity", actuated="force")
            # The network's force ce xe + de v, v the relative velocity (no feedthrough from zr).
            iv = _REL_VELOCITY
            c = closed.C.copy()
            c[-1] = np.hstack([net.D @ plant.C[[iv]], net.C])[0]
            # Keep a force input (unused by the physics: the drive is not commanded) so every
            # rig model has the same two inputs.
            plant = StateSpace(
                closed.A,
                np.hstack([closed.B, np.zeros((closed.n_states, 1))]),
                c,
                np.hstack([closed.D, np.zeros((closed.n_outputs, 1))]),
                inputs=("zr", "force"),
                outputs=_ROWS,
            )
    elif electrical != "emulated":
        raise ParameterError("electrical", electrical, "'emulated' or 'built'")
    elif drive.bandwidth > 0:
        plant = _drive_lag(plant, drive.bandwidth)
    if actuator.ideal:
        return StateSpace(plant.A, plant.B, plant.C, plant.D, inputs=("command", "force"), outputs=_ROWS)
    # Series connection: command -> servo (states xa, xa') -> zr -> plant.
    wn = 2 * np.pi * actuator.natural_frequency
    zeta = actuator.damping
    aa = np.array([[0.0, 1.0], [-(wn**2), -2 * zeta * wn]])
    ba = np.array([[0.0], [wn**2]])
    n = plant.n_states
    bz, bf = plant.B[:, [0]], plant.B[:, [1]]
    dz, df = plant.D[:, [0]], plant.D[:, [1]]
    ca = np.array([[1.0, 0.0]])  # zr = xa
    a = np.block([[aa, np.zeros((2, n))], [bz @ ca, plant.A]])
    b = np.block([[ba, np.zeros((2, 1))], [np.zeros((n, 1)), bf]])
    c = np.hstack([dz @ ca, plant.C])
    d = np.hstack([np.zeros((plant.n_outputs, 1)), df])
    return StateSpace(a, b, c, d, inputs=("command", "force"), outputs=_ROWS)


@dataclass(frozen=True, eq=False)
class RigModel:
    """The rig discretised at ``fs``: command first-order hold, force zero-order hold.

    In the causal state ``xi``::

        y[k]     = C xi[k] + Dc c[k] + Df f[k-1]
        xi[k+1]  = Ad xi[k] + Bc c[k] + Bf f[k]

    with ``c[k]`` the command acting at ``k`` (after the transport delay) and ``f`` the held
    electrical force (in emulate mode ``Kf`` times the drive current command of
    ``drive_delay`` samples before, within ``current_limit``); ``xi = x + Tc c`` for the
    continuous state ``x``, and ``rest`` is the continuous state at rest per metre of
    displacement (ones on the position states: actuator, body, wheel; velocities and network
    states zero).
    """

    Ad: NDArray[np.float64]
    Bc: NDArray[np.float64]
    Bf: NDArray[np.float64]
    C: NDArray[np.float64]
    Dc: NDArray[np.float64]
    Df: NDArray[np.float64]
    Tc: NDArray[np.float64]
    rest: NDArray[np.float64]
    fs: float
    delay: int
    Kf: float
    electrical: str
    continuous: StateSpace
    drive_delay: int = 0
    port: _PortRow | None = None
    current_limit: CurrentLimit = NO_LIMIT

    @property
    def n_states(self) -> int:
        return int(self.Ad.shape[0])


def rig_model(
    car: QuarterCar,
    fs: float = 1000.0,
    *,
    actuator: ActuatorDynamics | None = None,
    electrical: Electrical = "emulated",
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    force_per_current: float | None = None,
    drive: DriveDynamics | None = None,
    current_limit: float = math.inf,
) -> RigModel:
    """The rig of ``car`` discretised at ``fs`` [Hz] (see the module notes).

    Parameters
    ----------
    car : QuarterCar
        The suspension on the rig.
    fs : float
        Sample rate [Hz], > 0.
    actuator : ActuatorDynamics, optional
        Servo dynamics; default ideal.
    electrical : {"emulated", "built"}
        Force commanded by the circuit model, or the network built on the motor terminals.
    cells, band : int, (float, float)
        Oustaloup cells and band [rad/s] for a fractional network in ``"built"`` mode.
    force_per_current : float, optional
        Motor ``Kf`` [N/A] (see :func:`motor_constants`).
    drive : DriveDynamics, optional
        The emulated drive's loop delay and current-loop bandwidth; default ideal. Only for
        ``"emulated"`` (a built network is not commanded).
    current_limit : float
        The emulated drive's current limit [A], > 0: a larger command is clamped to it and
        counted (:mod:`fosusp_core.drive_limit`); default none. Only for ``"emulated"``.
    """
    rate = _finite("fs (sample rate)", fs, 0.0, "Hz", strict=True)
    act = actuator if actuator is not None else ActuatorDynamics()
    delay = act.delay_samples(rate)
    drv = drive if drive is not None else DriveDynamics()
    limit = _drive_limit(electrical, drv, current_limit)
    drive_delay = drv.delay_samples(rate)
    ss = _bench_plant(car, act, electrical, cells, band, drv)
    n = ss.n_states
    phi, bc, g0f, g1c, dc = _holds(ss, 1.0 / rate)
    kv, kf = motor_constants(car.inerter, force_per_current)
    rest = np.zeros(n)
    # State order of _bench_plant: [xa, xa'] (servo only), then [zs, zs', zu, zu'], then the
    # built network's states.
    first = 0 if act.ideal else 2
    rest[[first, first + 2]] = 1.0
    if not act.ideal:
        rest[0] = 1.0
    m = len(RIG_OUTPUTS)
    built = electrical == "built" and car.inerter is not None
    return RigModel(
        Ad=phi,
        Bc=bc,
        Bf=g0f,
        C=ss.C[:m].copy(),
        Dc=dc[:m].copy(),
        Df=ss.D[:m, 1].copy(),
        Tc=-g1c,
        rest=rest,
        fs=rate,
        delay=delay,
        Kf=kf if electrical == "emulated" else 0.0,
        electrical=str(electrical),
        continuous=StateSpace(ss.A, ss.B, ss.C[:m], ss.D[:m], inputs=ss.inputs, outputs=RIG_OUTPUTS),
        drive_delay=drive_delay,
        port=_PortRow(ss.C[m].copy(), float(dc[m]), kv, kf, car.inerter.Rm) if built and car.inerter else None,
        current_limit=limit,
    )


def _drive_limit(electrical: Electrical, drive: DriveDynamics, current_limit: float) -> CurrentLimit:
    """The emulated drive's current limit; a built network takes neither a drive nor a limit.

    Raises
    ------
    ParameterError
        A non-ideal drive or a finite limit with ``electrical`` ``"built"``, or a bad limit.
    """
    if electrical == "built" and not drive.ideal:
        raise ParameterError("drive", drive, "an ideal drive with electrical 'built' (the network is not commanded)")
    limit = CurrentLimit(limit=current_limit)
    if electrical == "built" and math.isfinite(limit.limit):
        raise ParameterError("current limit", current_limit, "none (inf) with electrical 'built' (no drive commanded)")
    return limit


def _holds(ss: StateSpace, dt: float) -> tuple[NDArray[np.float64], ...]:
    """``ss`` discretised over ``dt`` [s] with the command on a first-order hold and the force on
    a zero-order hold: ``(phi, Bc, Bf, g1c, Dc)`` of the state ``xi = x - g1c c``."""
    n = ss.n_states
    # One exponential for both holds: states [x, c, f, w], w = c[k+1] - c[k] the command ramp
    # over the sample (normalised time theta = t / dt, so dc/dtheta = w).
    aug = np.zeros((n + 3, n + 3))
    aug[:n, :n] = ss.A * dt
    aug[:n, n] = ss.B[:, 0] * dt
    aug[:n, n + 1] = ss.B[:, 1] * dt
    aug[n, n + 2] = 1.0
    e = sla.expm(aug)
    phi, g0c, g0f, g1c = e[:n, :n], e[:n, n], e[:n, n + 1], e[:n, n + 2]
    # x[k+1] = phi x + g0c c[k] + g1c (c[k+1] - c[k]) + g0f f[k]; xi = x - g1c c removes c[k+1].
    bc = g0c + (phi - np.eye(n)) @ g1c
    dc = ss.D[:, 0] + ss.C @ g1c
    return phi, bc, g0f, g1c, dc


@dataclass(frozen=True, eq=False)
class _PortRow:
    """A built network's terminals in the rig's causal state: force row, motor constants, Rm."""

    C: NDArray[np.float64]
    Dc: float
    Kv: float
    Kf: float
    Rm: float


@dataclass(frozen=True, eq=False)
class RigState:
    """Where the rig is: causal state, pending delayed commands, held force, command in use.

    Attributes
    ----------
    xi : ndarray
        Causal discrete state at the current sample.
    pending : tuple of float
        Commands received but not yet acting (the transport delay), oldest first [m].
    command : float
        The command acting at the current sample [m] (set by :func:`rig_output`).
    force : float
        Electrical force held over the previous sample, ``f[k-1]`` [N].
    k : int
        Current sample index.
    currents : tuple of float
        Drive current commands given but not yet applied (the drive's loop delay), oldest
        first [A], within the current limit.
    drive_limit : LimitState
        The drive's current limit so far: its clamps, the largest command [A].
    """

    xi: NDArray[np.float64]
    pending: tuple[float, ...]
    command: float
    force: float
    k: int
    currents: tuple[float, ...] = ()
    drive_limit: LimitState = field(default_factory=LimitState)


def rig_start(model: RigModel, z0: float = 0.0) -> RigState:
    """The rig at rest on the command ``z0`` [m]: masses and actuator at ``z0``, no force."""
    x = model.rest * z0
    xi: NDArray[np.float64] = x + model.Tc * z0
    pending = (float(z0),) * model.delay
    currents = (0.0,) * model.drive_delay
    return RigState(xi=xi, pending=pending, command=float(z0), force=0.0, k=0, currents=currents)


def rig_output(model: RigModel, state: RigState, command: float) -> tuple[NDArray[np.float64], RigState]:
    """The true outputs at sample ``k`` once command ``k`` [m] has arrived.

    Returns the outputs in :data:`RIG_OUTPUTS` order and the state with the acting command set
    (the command that arrived goes through the delay line first).
    """
    if model.delay:
        acting, pending = state.pending[0], (*state.pending[1:], float(command))
    else:
        acting, pending = float(command), state.pending
    y: NDArray[np.float64] = model.C @ state.xi + model.Dc * acting + model.Df * state.force
    return y, RigState(state.xi, pending, acting, state.force, state.k, state.currents, state.drive_limit)


def rig_advance(model: RigModel, state: RigState, current: float) -> RigState:
    """Step ``k -> k+1`` with the drive current command given at ``k`` [A].

    The drive takes it within its current limit (clamped and counted in the state, as the
    lab's outputs do) and applies it ``model.drive_delay`` samples later (force ``Kf i``); with
    no delay, over ``[k, k+1)``. A built network's rig commands no drive: nothing is limited.
    """
    given, limited = float(current), state.drive_limit
    if model.electrical == "emulated":
        given, limited = limit_step(model.current_limit, limited, given)
    if model.drive_delay:
        applied, currents = state.currents[0], (*state.currents[1:], given)
    else:
        applied, currents = given, state.currents
    f = model.Kf * applied
    xi = model.Ad @ state.xi + model.Bc * state.command + model.Bf * f
    return RigState(xi, state.pending, state.command, f, state.k + 1, currents, limited)


def rig_port(model: RigModel, state: RigState) -> tuple[float, float]:
    """The motor's terminal voltage [V] and current [A] at the current sample (a built network).

    The current is the built network's force over ``Kf``; the voltage is the back-EMF
    ``Kv v`` less the winding's drop ``Rm i``, so voltage to current is the network's own
    admittance. Call after :func:`rig_output` (the acting command is part of the state). These
    are the true terminals; what the port's channels read is :meth:`SensorModel.apply_port_one`
    of them.

    Raises
    ------
    ParameterError
        If the rig has no built network.
    """
    port = model.port
    if port is None:
        raise ParameterError("rig electrical", model.electrical, "'built' with a network, to measure the port")
    v = float(model.C[_REL_VELOCITY] @ state.xi + model.Dc[_REL_VELOCITY] * state.command)
    i = float(port.C @ state.xi + port.Dc * state.command) / port.Kf
    return port.Kv * v - port.Rm * i, i


def rig_drive_off(state: RigState) -> RigState:
    """The drive switched off: the current commands still in its delay line are dropped."""
    zeros = (0.0,) * len(state.currents)
    return RigState(state.xi, state.pending, state.command, state.force, state.k, zeros, state.drive_limit)


# ---------------------------------------------------------------------------- the circuit model
@dataclass(frozen=True, eq=False)
class CircuitModel:
    """The external network as a discrete ``velocity -> current`` model (zero-order hold).

    ``i[k] = C xn[k] + D v[k]``, ``xn[k+1] = Ad xn[k] + Bd v[k]`` with ``v`` [m/s] and ``i`` [A];
    voltage ``Kv v`` [V], force ``Kf i`` [N]. No network: zero states, zero current.
    """

    Ad: NDArray[np.float64]
    Bd: NDArray[np.float64]
    C: NDArray[np.float64]
    D: float
    Kv: float
    Kf: float
    fs: float

    @property
    def n_states(self) -> int:
        return int(self.Ad.shape[0])

    @cached_property
    def stacked(self) -> NDArray[np.float64]:
        """``[C; Ad]``: the output row over the state update (one product per step)."""
        out: NDArray[np.float64] = np.vstack([self.C.reshape(1, -1), self.Ad])
        return out

    @cached_property
    def stacked_input(self) -> NDArray[np.float64]:
        """``[D; Bd]``."""
        out: NDArray[np.float64] = np.concatenate([[self.D], self.Bd])
        return out


@dataclass(frozen=True)
class CircuitOutput:
    """One circuit-model sample: voltage [V], current [A], strut force [N] (tension positive)."""

    voltage: float
    current: float
    force: float


def circuit_model(
    car: QuarterCar,
    fs: float = 1000.0,
    *,
    cells: int = DEFAULT_CELLS,
    band: tuple[float, float] = DEFAULT_BAND,
    force_per_current: float | None = None,
) -> CircuitModel:
    """The network of ``car``'s inerter as a streaming model at ``fs`` [Hz].

    Any network: the FO network through its Oustaloup realisation (``cells`` over ``band``
    [rad/s], or the car's own approximation), an integer-order network, or none.
    """
    rate = _finite("fs (sample rate)", fs, 0.0, "Hz", strict=True)
    kv, kf = motor_constants(car.inerter, force_per_current)
    net = network_model(car, cells=cells, band=band, output="current") if car.inerter is not None else None
    if net is None:
        z = np.zeros((0, 0))
        return CircuitModel(z, np.zeros((0, 1))[:, 0], np.zeros((1, 0))[0], 0.0, kv, kf, rate)
    # Velocity in, current out: the voltage Kv v scales the input column.
    vel = StateSpace(net.A, net.B * kv, net.C, net.D * kv, inputs=("rel_velocity",), outputs=("current",))
    d: DiscreteStateSpace = discretise(vel, 1.0 / rate, "zoh")
    return CircuitModel(d.Ad, d.Bd[:, 0].copy(), d.Cd[0].copy(), float(d.Dd[0, 0]), kv, kf, rate)


def circuit_start(model: CircuitModel) -> NDArray[np.float64]:
    """The network at rest (no stored charge or flux)."""
    return np.zeros(model.n_states)


def circuit_step(
    model: CircuitModel, state: NDArray[np.float64], velocity: float
) -> tuple[CircuitOutput, NDArray[np.float64]]:
    """The network's answer to the measured relative velocity ``v[k]`` [m/s], and its next state.

    The current is the command for ``[k, k+1)``; a pure function (``state`` is not modified).
    """
    v = float(velocity)
    # One product for output and update: [C; Ad] xn + [D; Bd] v.
    out = model.stacked @ state + model.stacked_input * v
    i = float(out[0])
    new: NDArray[np.float64] = out[1:]
    return CircuitOutput(model.Kv * v, i, model.Kf * i), new
