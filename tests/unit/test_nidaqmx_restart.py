"""The AO command across starts, stops, e-stops, deactivations and activations (issue 15, finding 1).

An NI 9263 holds its last value while no task runs and a new task starts from whatever it
holds, so what the actuator sees is every sample the AO generated, activation after activation
(:meth:`nidaqmx_fakes.FakeRig.physical`), after what it held before the first. That command
must never jump: every step within the actuator's velocity and acceleration limits, whatever
the order of runs, stops, e-stops (the actuator's own smooth stop, or commands that stop
arriving), lifecycle deactivations and activations, and reconfigurations (a fresh backend,
which reads back where the actuator is). Checked on the backend with the autospecced nidaqmx,
by hand, as a property over at least 300 random sequences, and through the simulated servo
actuator of the bench physics (:func:`fosusp_core.offline_loop.actuator_response`).
"""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from bench_nodes.backends.nidaqmx_backend import NidaqmxBackend
from bench_nodes.backends.nidaqmx_errors import CommandUnderrun, NidaqmxError, UnsafeStart
from bench_nodes.backends.protocol import CHANNELS, DaqConfig, OutputSample
from fosusp_core.actuation import (
    PHASE_DONE,
    ActuatorLimits,
    CommandPlan,
    StreamState,
    finite_differences,
    next_command,
    plan_run,
    start_stream,
)
from fosusp_core.hil import ActuatorDynamics
from fosusp_core.offline_loop import actuator_response
from hypothesis import given, settings
from hypothesis import strategies as st
from nidaqmx_fakes import BENCH, COMMAND_VOLTS_PER_METRE, FS, PATIENT, FakeRig

LIMITS = ActuatorLimits(stroke=0.04, velocity=0.5, acceleration=50.0, stop_time=0.5)  # the bench file's
BLOCK = 50
SEQUENCES = 300
PATIENT_BENCH = {**yaml.safe_load(BENCH.read_text(encoding="utf-8")), **PATIENT}


def _plan(seed: int) -> CommandPlan:
    """A run as the actuator plans it: from 0 m at rest, ramped in and out, checked."""
    rng = np.random.default_rng(seed)
    duration = float(rng.uniform(0.8, 2.5))
    t = np.arange(0.0, duration, 1 / FS)
    amp, freq = float(rng.uniform(0.002, 0.012)), float(rng.uniform(0.5, 3.0))
    return plan_run(amp * np.sin(2 * np.pi * freq * t), FS, LIMITS, ramp_in=0.3, ramp_out=0.3)


def _check_continuous(z0: float, z: np.ndarray) -> None:
    """Every step of ``z`` [m], after rest at ``z0``, within the stroke, velocity and acceleration limits."""
    v, a = finite_differences(np.concatenate(([0.0, 0.0], z - z0)), FS)
    assert np.max(np.abs(z), initial=0.0) <= LIMITS.stroke + 1e-12
    assert np.max(np.abs(v), initial=0.0) <= LIMITS.velocity * (1 + 1e-9), f"velocity step {np.max(np.abs(v))} m/s"
    assert np.max(np.abs(a), initial=0.0) <= LIMITS.acceleration * (1 + 1e-9), f"acceleration {np.max(np.abs(a))}"


class Operator:
    """daq_node and the actuator around one backend, step by step: each call one thing the bench does."""

    def __init__(self, rig: FakeRig, z0: float) -> None:
        rig.renew(np.array([z0 * COMMAND_VOLTS_PER_METRE, 0.0]))
        self.rig = rig
        self.z0 = z0
        self.errors: list[str] = []
        self.backend = self._configured()
        self.active = False
        self.plan: CommandPlan | None = None
        self.state: StreamState = start_stream()
        self.stopping = ""
        self.seq = 0

    def _configured(self) -> NidaqmxBackend:
        backend = NidaqmxBackend(PATIENT_BENCH, api=self.rig.api)
        backend.open()
        backend.configure(DaqConfig(FS, CHANNELS))
        self.rig.plan(backend)
        return backend

    def activate(self) -> None:
        if not self.active:
            self.backend.start(lambda block: None)
            self.active = True

    def deactivate(self) -> None:
        """The lifecycle's deactivate: the backend brings a moving command to rest and stops the tasks."""
        if self.active:
            self.rig.free = True
            self.backend.stop()
            self.rig.free = False
            self.active, self.plan = False, None

    def reconfigure(self) -> None:
        """Cleanup then configure: a fresh backend, which knows only where the actuator is."""
        self.deactivate()
        self.backend.close()
        self.backend = self._configured()

    def start_run(self, seed: int) -> None:
        if self.active and self.plan is None:
            self.plan, self.state, self.stopping, self.seq = _plan(seed), start_stream(), "", 0

    def stop_run(self, reason: str) -> None:
        """The actuator's stop or e-stop: its own smooth stop, streamed to the end."""
        if self.plan is not None:
            self.stopping = reason

    def run(self, blocks: int) -> None:
        for _ in range(blocks):
            if not self.active:
                return
            self.rig.step()
            try:
                self.backend.read_block(2.0)
            except NidaqmxError as err:
                self._recover(err)
                return
            self._send()

    def hang(self) -> None:
        """The actuator stops sending mid-run: the backend stops it and fails; error processing follows."""
        if not (self.active and self.plan is not None):
            return
        self.plan = None
        for _ in range(40):
            self.rig.step()
            try:
                self.backend.read_block(2.0)
            except CommandUnderrun as err:
                self._recover(err)
                return

    def finish(self) -> np.ndarray:
        """Deactivate and clean up; what the actuator was commanded, from the first sample [m]."""
        self.deactivate()
        self.backend.close()
        return self.rig.physical()[0] / COMMAND_VOLTS_PER_METRE

    def abandon(self) -> None:
        """After a failed check: end the producer thread, so the next sequence has the clock to itself."""
        self.rig.free = True
        try:
            self.backend.close()
        except NidaqmxError:
            pass

    def _send(self) -> None:
        if self.plan is None:
            return
        for _ in range(BLOCK):
            cmd, self.state = next_command(self.plan, self.state, stop=self.stopping)
            if cmd.phase == PHASE_DONE:
                self.plan = None
                return
            self.backend.write(OutputSample(self.seq, cmd.z, 0.0))
            self.seq += 1

    def _recover(self, err: NidaqmxError) -> None:
        """daq_node's error processing: release the device, configure afresh (inactive)."""
        self.errors.append(err.kind)
        self.rig.free = True
        self.backend.close()
        self.rig.free = False
        self.active, self.plan = False, None
        self.backend = self._configured()


# ---------------------------------------------------------------------------- by hand
def _stopped_away_from_zero(op: Operator) -> float:
    """A run e-stopped mid-way by the actuator: it comes to rest away from 0 m; returns where [m]."""
    op.activate()
    op.start_run(seed=3)
    op.run(14)
    op.stop_run("e-stop")
    op.run(14)
    assert op.plan is None  # the stop was streamed to its end
    z = op.rig.ao()[0, -1] / COMMAND_VOLTS_PER_METRE
    assert abs(z) > 1e-3
    return float(z)


def test_a_deactivate_and_activate_at_rest_away_from_zero_starts_the_ao_from_the_held_value() -> None:
    rig = FakeRig()
    op = Operator(rig, 0.0)
    z_rest = _stopped_away_from_zero(op)
    op.deactivate()
    assert op.backend.stats()["ao_held_m"] == pytest.approx(z_rest, abs=1e-15)
    n = len(rig.writes)
    op.activate()
    np.testing.assert_allclose(rig.writes[n][0], z_rest * COMMAND_VOLTS_PER_METRE, rtol=0, atol=1e-12)  # not 0 V
    assert rig.writes[n].shape == (2, 150) and np.all(rig.writes[n][1] == 0.0)  # at 0 A
    op.start_run(seed=5)  # the next run starts at 0 m: the backend ramps there first
    op.run(60)
    assert op.backend.counters.ao_ramp_samples > 1  # led in from the held value to the run's 0 m
    z = op.finish()
    _check_continuous(0.0, z)
    assert op.errors == []


def test_a_fresh_backend_reads_back_where_the_actuator_is_and_starts_from_there() -> None:
    rig = FakeRig()
    op = Operator(rig, 0.0)
    z_rest = _stopped_away_from_zero(op)
    op.reconfigure()  # cleanup, configure: a new backend that never wrote the AO
    assert rig.order[-1] == "read actuator position"
    assert op.backend.stats()["ao_held_m"] == pytest.approx(z_rest, abs=1e-12)
    n = len(rig.writes)
    op.activate()
    np.testing.assert_allclose(rig.writes[n][0], z_rest * COMMAND_VOLTS_PER_METRE, rtol=0, atol=1e-9)
    op.start_run(seed=8)
    op.run(50)
    ramped = op.backend.counters.ao_ramp_samples
    assert ramped > 1  # led in from the held value to the run's 0 m
    _check_continuous(0.0, op.finish())


def test_an_actuator_beyond_the_stroke_is_not_started() -> None:
    rig = FakeRig()
    rig.renew(np.array([0.045 * COMMAND_VOLTS_PER_METRE, 0.0]))  # 45 mm: beyond the 40 mm stroke limit
    backend = NidaqmxBackend(BENCH, api=rig.api)
    backend.open()
    with pytest.raises(UnsafeStart, match=r"the actuator is at \+45 mm, beyond the bench file's stroke limit ±40 mm"):
        backend.configure(DaqConfig(FS, CHANNELS))
    assert UnsafeStart.kind == "unsafe-start"
    assert [c.args for c in rig.task_cls.call_args_list] == [("fosusp_ai_probe",)]  # nothing else was made


# ---------------------------------------------------------------------------- the property
OPS = ("start", "run", "stop", "e-stop", "hang", "deactivate", "activate", "reconfigure")
_sequence = st.lists(st.tuples(st.sampled_from(OPS), st.integers(1, 8)), min_size=1, max_size=12)


def test_every_sequence_of_runs_stops_e_stops_and_lifecycle_transitions_keeps_the_command_continuous() -> None:
    rig = FakeRig(reuse_tasks=True)  # one set of autospecs, handed out again: 300 sequences in a minute
    done: list[int] = []

    @settings(max_examples=SEQUENCES, deadline=None, database=None)
    @given(ops=_sequence, z0=st.floats(-0.03, 0.03), seed=st.integers(0, 2**16))
    def sequence(ops: list[tuple[str, int]], z0: float, seed: int) -> None:
        op = Operator(rig, z0)
        try:
            _play(op, ops, seed)
            z = op.finish()
        finally:
            op.abandon()
        _check_continuous(z0, z)
        assert set(op.errors) <= {"command-underrun"}, op.errors  # only the hangs fail, and smoothly
        done.append(len(ops))

    sequence()
    assert len(done) >= SEQUENCES


def _play(op: Operator, ops: list[tuple[str, int]], seed: int) -> None:
    for k, (what, n) in enumerate(ops):
        if what == "start":
            op.activate()  # a run needs an acquisition: the actuator's interlock
            op.start_run(seed + k)
            op.run(n)
        elif what == "run":
            op.run(n)
        elif what in ("stop", "e-stop"):
            op.stop_run(what)
            op.run(n)
        elif what == "hang":
            op.hang()
        elif what == "deactivate":
            op.deactivate()
        elif what == "activate":
            op.activate()
            op.run(n)
        else:
            op.reconfigure()


# ---------------------------------------------------------------------------- through the servo
def test_the_simulated_servo_actuator_is_not_kicked_when_a_run_restarts_at_rest_away_from_zero() -> None:
    rig = FakeRig()
    op = Operator(rig, 0.0)
    _stopped_away_from_zero(op)
    op.deactivate()
    op.activate()
    op.start_run(seed=11)
    op.run(70)
    command = op.finish()
    assert op.errors == []
    servo = ActuatorDynamics(natural_frequency=30.0, damping=0.7)  # a servo-hydraulic position loop
    zr = actuator_response(command, FS, servo)
    _, a = finite_differences(zr, FS)
    # The servo filters the command: where the command keeps within 50 m/s^2, so does the actuator
    # (the step from the held 3.9 mm to 0 m that a start at 0 m made kicks it to about 100 m/s^2).
    assert np.max(np.abs(a[2:])) <= LIMITS.acceleration, f"{np.max(np.abs(a[2:])):.4g} m/s^2"
    assert op.backend.counters.ao_ramp_samples > 1  # the run was led in from where the AO rested
