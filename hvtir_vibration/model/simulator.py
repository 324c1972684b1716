# Copyright 2026 The hvtir_vibration authors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""The streaming model: advance on a fixed dt grid, return output samples with their times.

One class serves the live node (advance to "now" every timer tick, holding the latest
command) and offline replay (advance over a whole recorded command track).  The grid is
counted in whole steps from the start time, so feeding the same inputs in one call or in
many small calls gives the same samples (to round-off).
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.dlpf import LowPass
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model.config import GRIPPERS, ModelConfig
from hvtir_vibration.model.discrete import BlockPropagator, DiscreteSystem, discretise
from hvtir_vibration.model.equilibrium import is_restrained, static_displacement, unbalance_steady_state
from hvtir_vibration.model.inputs import input_rows, integrate_phase, static_input_rows
from hvtir_vibration.model.schedules import HeldSpeeds, SpeedSchedule, as_rotor_speeds
from hvtir_vibration.model.statespace import (
    REST_INPUTS, RESTING_SWITCHES, ContinuousSystem, continuous_system, rest_force,
)
from hvtir_vibration.model.structure import Structure, build_structure, contact_switch

#: Time tolerance (in steps) below which t_end counts as lying on the grid, at least.
_GRID_SLACK = 1e-9
#: The shortest grid step (s): a model keeps its samples, and 1e-9 s asked for 22 GB a second of them.
MIN_DT_S = 1e-5
#: s a model hovers unseen when it starts in steady hover (``VibrationModel.reset``): the lab
#: rig's slowest modes have rung down to ~1e-5 m/s² by then.
WARMUP_S = 3.0
#: ... and in units of the float resolution of the times: at ROS epoch times (~1.7e9 s)
#: a float second is only good to ~2.4e-7 s, so start + k dt may land a hair before k dt.
_GRID_SLACK_ULPS = 8.0


@dataclass(frozen=True)
class ModelSamples:
    """Grid samples (k = 1..K after the previous call's last sample)."""

    time_s: FloatArray  # (K,) s
    output_names: tuple[str, ...]
    outputs: FloatArray = field(repr=False)  # (K, p): accelerations m/s^2 (no gravity), forces N
    imu_names: tuple[str, ...]
    specific_force_mps2: FloatArray = field(repr=False)  # (K, q) virtual IMUs: a + g, DLPF'd
    rotor_speed_rads: FloatArray = field(repr=False)  # (K, 4)
    #: (K, 4) rad, each rotor's unbalance phase (integrated from its speed, as the inputs have it)
    rotor_phase_rad: FloatArray = field(repr=False)
    #: (K, m) the model's input rows at the samples (statespace.INPUT_NAMES: rotor forces N, g)
    inputs: FloatArray = field(repr=False)

    def __len__(self) -> int:
        return len(self.time_s)

    def output(self, name: str) -> FloatArray:
        return self.outputs[:, self.output_names.index(name)]

    def specific_force(self, name: str) -> FloatArray:
        return self.specific_force_mps2[:, self.imu_names.index(name)]

    @staticmethod
    def concatenate(parts: list[ModelSamples]) -> ModelSamples:
        if not parts:
            raise ValueError("nothing to concatenate")
        first = parts[0]
        if len(parts) == 1:  # a live tick's usual case: seven vstacks saved
            return first
        return ModelSamples(
            np.concatenate([p.time_s for p in parts]),
            first.output_names,
            np.vstack([p.outputs for p in parts]),
            first.imu_names,
            np.vstack([p.specific_force_mps2 for p in parts]),
            np.vstack([p.rotor_speed_rads for p in parts]),
            np.vstack([p.rotor_phase_rad for p in parts]),
            np.vstack([p.inputs for p in parts]),
        )


@dataclass(frozen=True)
class ModelCheckpoint:
    """Everything :meth:`VibrationModel.restore` needs to step again from one grid sample."""

    steps: int
    x: FloatArray
    u: FloatArray
    speeds: FloatArray
    phases: FloatArray
    engaged: frozenset[str]
    lowpass_state: FloatArray | None


def _contact_states(structure: Structure) -> list[frozenset[str]]:
    switches = structure.switches
    return [
        frozenset(combo)
        for r in range(len(switches) + 1)
        for combo in itertools.combinations(switches, r)
    ]


#: The most the rotors' unbalance may turn between grid samples at hover (rad).  Its force enters
#: as samples joined by straight lines (the first-order hold), exact for a ramp, not for a
#: sinusoid: at 0.35 rad a step (2 ms on the lab config) the vibration at gripper_e is 1.4 %
#: short of the continuous model's, at 5 ms 14 %, and past pi it aliases (a review's figures).
MAX_UNBALANCE_TURN_RAD = 0.35


def takes_grid_step(config: ModelConfig, dt_s: float) -> bool:
    """Whether the model takes a grid step of ``dt_s`` with ``config``: its unbalance turns at most
    MAX_UNBALANCE_TURN_RAD a step at hover."""
    return config.rotors.hover_speed * dt_s <= MAX_UNBALANCE_TURN_RAD


class VibrationModel:
    """The HVTIR-line model stepping on a grid of ``dt`` seconds from ``start_time_s``.

    It starts in steady hover at ``initial_speeds_rads`` (default: all rotors at hover
    speed) with every contact engaged unless ``engaged`` says otherwise.  In steady hover
    the rotors have turned at that speed since time 0 of the *phase clock*: their unbalance
    phase is the configured phase plus speed × ``phase_clock_s`` (default: the model's own
    start time), so two models started at different moments on one clock (the live
    prediction, the simulated robot, replay of their recording) agree on the phase.  ``dlpf_cfg``
    passes the virtual IMU outputs through the MPU6050 low-pass of that setting.

    ``inputs_only`` steps the rotors and the input rows but not the state: the samples' outputs
    are NaN.  The contact force observer carries the state itself and needs only the inputs,
    which cost a fifth of a step.  Its state is the model's after a reset (its hover,
    stepped as usual) and unknown once it has stepped.
    """

    # the state, set by reset() (and restore()): [displacements, velocities], the input row
    # at the latest grid sample, and the rotors' speeds (rad/s) and unbalance phases (rad)
    _x: FloatArray
    _u: FloatArray
    _speeds: FloatArray
    _phases: FloatArray

    def __init__(
        self,
        config: ModelConfig,
        *,
        dt: float = 1e-3,
        start_time_s: float = 0.0,
        initial_speeds_rads: FloatArray | None = None,
        engaged: frozenset[str] | None = None,
        dlpf_cfg: int | None = None,
        phase_clock_s: float | None = None,
        block: int = 32,
        inputs_only: bool = False,
    ):
        if not (math.isfinite(dt) and dt >= MIN_DT_S):
            raise HvtirError(f"dt must be a time step of at least {MIN_DT_S:g} s, got {dt!r}")
        if not takes_grid_step(config, dt):
            raise HvtirError(
                f"dt {dt!r} s: the rotors' unbalance turns {config.rotors.hover_speed * dt:.2f} rad a step at hover "
                f"({config.rotors.hover_speed:.1f} rad/s), more than the {MAX_UNBALANCE_TURN_RAD} rad the "
                f"first-order hold follows (dt <= {MAX_UNBALANCE_TURN_RAD / config.rotors.hover_speed * 1e3:.1f} ms)")
        if inputs_only and dlpf_cfg is not None:
            raise HvtirError("a model stepping its inputs only has no outputs to low-pass: give no dlpf_cfg")
        self.inputs_only = inputs_only
        self.config = config
        self.dt = float(dt)
        self.structure = build_structure(config)
        self._continuous: dict[frozenset[str], ContinuousSystem] = {}
        self._propagators: dict[frozenset[str], BlockPropagator] = {}
        for state in _contact_states(self.structure):
            system = continuous_system(self.structure, state)
            self._continuous[state] = system
            self._propagators[state] = BlockPropagator(discretise(system, self.dt), block)
        acc_names = tuple(p.name for p in self.structure.accelerations)
        self.output_names = self.structure.output_names
        self.imu_names = acc_names
        self._imu_columns = np.arange(len(acc_names))
        self._lowpass = (
            LowPass.for_dlpf(dlpf_cfg, 1.0 / self.dt, len(acc_names)) if dlpf_cfg is not None else None
        )
        all_engaged = frozenset(self.structure.switches)
        self.reset(
            start_time_s,
            initial_speeds_rads if initial_speeds_rads is not None else self.hover_speeds,
            all_engaged if engaged is None else frozenset(engaged),
            phase_clock_s=phase_clock_s,
        )

    # -- state -------------------------------------------------------------------------
    @property
    def hover_speeds(self) -> FloatArray:
        return np.full(len(self.structure.rotor_points), self.config.rotors.hover_speed)

    @property
    def time_s(self) -> float:
        """s, time of the latest grid sample (the model's state)."""
        return self._start_s + self._steps * self.dt

    @property
    def engaged(self) -> frozenset[str]:
        return self._engaged

    @property
    def state(self) -> FloatArray:
        """[displacements (m, rad), velocities] over ``structure.dofs``."""
        if self.inputs_only and self._steps:
            raise HvtirError("this model steps its inputs only: its state is known at a reset, not after steps")
        return self._x.copy()

    @state.setter
    def state(self, x: FloatArray) -> None:
        x = np.asarray(x, dtype=float)
        if x.shape != self._x.shape:
            raise HvtirError(f"state must have shape {self._x.shape}, got {x.shape}")
        self._x = x.copy()

    @property
    def rotor_speeds_rads(self) -> FloatArray:
        """rad/s, each rotor's speed at ``time_s``."""
        return self._speeds.copy()

    @property
    def rotor_phases_rad(self) -> FloatArray:
        """rad, unbalance phase of each rotor at ``time_s``."""
        return self._phases.copy()

    @property
    def system(self) -> ContinuousSystem:
        """The continuous system of the present contact state."""
        return self._continuous[self._engaged]

    @property
    def contact_states(self) -> tuple[frozenset[str], ...]:
        """Every set of engaged contact switches the model steps in."""
        return tuple(self._continuous)

    def continuous_system(self, engaged: frozenset[str]) -> ContinuousSystem:
        return self._continuous[frozenset(engaged)]

    def discrete_system(self, engaged: frozenset[str]) -> DiscreteSystem:
        """The exact first-order-hold discretisation at ``dt`` the model steps with in that contact state."""
        return self._propagators[frozenset(engaged)].system

    @property
    def imu_filter_state(self) -> FloatArray | None:
        """(2, q) the virtual IMUs' DLPF state (lfilter's, per imu_names column); None without a DLPF."""
        return None if self._lowpass is None else self._lowpass.state

    @property
    def input_row(self) -> FloatArray:
        """(m,) the input at the latest grid sample (first-order hold: the next step starts from it)."""
        return self._u.copy()

    def reset(
        self, time_s: float, speeds_rads: FloatArray, engaged: frozenset[str] | None = None,
        *, phase_clock_s: float | None = None,
    ) -> None:
        """Restart in steady hover at ``speeds_rads``, on a grid starting at ``time_s``.

        Used at start-up and when the clock jumps back (a bag played in a loop).  The steady
        state is the discrete model's: it hovers ``WARMUP_S`` unseen first.  With both
        grippers open the robot is not held and has no steady state of its own: it starts
        from the hover state on the line (both grippers engaged) and flies free from there.
        """
        speeds = as_rotor_speeds(speeds_rads)
        if engaged is not None:
            unknown = sorted(set(engaged) - set(self.structure.switches))
            if unknown:  # a gripper's name ("e") for its contact's: a KeyError on the contact states before
                raise HvtirError(f"engaged: unknown contacts {unknown}; "
                                 f"expected some of {list(self.structure.switches)}")
            self._engaged = frozenset(engaged)
        actual = self._engaged
        if not is_restrained(self._continuous[actual]):  # start as if held, then let go
            self._engaged = frozenset(self.structure.switches)
        system = self._continuous[self._engaged]
        warmup = round(WARMUP_S / self.dt)
        self._start_s = float(time_s) - warmup * self.dt
        self._steps = 0
        self._speeds = speeds
        clock_s = time_s if phase_clock_s is None else phase_clock_s
        initial = np.array(self.config.rotors.unbalance_phases, dtype=float)
        phases = np.mod(initial + speeds * clock_s, 2.0 * np.pi) if clock_s else initial
        self._phases = phases - speeds * (warmup * self.dt)
        self._u = input_rows(self.config.rotors, self.config.gravity, speeds[None, :], self._phases[None, :])[0]
        u_static = static_input_rows(self.config.rotors, self.config.gravity, speeds[None, :])[0]
        x_static = static_displacement(system, u_static)
        x_h, v_h = unbalance_steady_state(system, self.config.rotors, speeds, self._phases)
        self._x = np.concatenate([x_static + x_h, v_h])
        if self._lowpass is not None:
            y0 = self._propagators[self._engaged].system.output(self._x, self._u)
            self._lowpass.reset(y0[self._imu_columns] + self.config.gravity)
        # The continuous steady state is not quite the discrete one (the grid holds the unbalance
        # as a first-order hold) and the DLPF starts as if its input were constant: both ring in
        # the lightly damped modes for seconds.  A model that has hovered for a while (the live
        # node, a model restarted beside it) has no such ring, so hover unseen first.
        self._advance(warmup, HeldSpeeds(speeds), propagate=True)
        self._start_s, self._steps = float(time_s), 0
        self._phases = np.mod(self._phases, 2.0 * np.pi)
        self._engaged = actual

    def checkpoint(self) -> ModelCheckpoint:
        """The model at its latest grid sample (arrays are not shared with the model)."""
        lowpass = None if self._lowpass is None else self._lowpass.state
        return ModelCheckpoint(self._steps, self._x.copy(), self._u.copy(), self._speeds.copy(),
                               self._phases.copy(), self._engaged, lowpass)

    def restore(self, checkpoint: ModelCheckpoint) -> None:
        """Go back to ``checkpoint`` (of this model, on its present grid)."""
        self._steps = checkpoint.steps
        self._x, self._u = checkpoint.x.copy(), checkpoint.u.copy()
        self._speeds, self._phases = checkpoint.speeds.copy(), checkpoint.phases.copy()
        self._engaged = checkpoint.engaged
        if self._lowpass is not None:
            self._lowpass.state = checkpoint.lowpass_state

    def set_contact(self, gripper: str, engaged: bool) -> None:
        """Engage or open a gripper from the present grid time on; the state carries over.

        A gripper engages where it finds the line, with no force: its contact's rest force (an
        input, ``statespace.REST_INPUTS``) is that of the extension at the switch, held from the
        present sample (the first-order hold's start) on.  A model stepping its inputs only has
        no state of its own to take it from: its user (the observer) sets its own.
        """
        if gripper not in GRIPPERS:
            raise HvtirError(f"unknown gripper {gripper!r}; expected one of {GRIPPERS}")
        switch = contact_switch(gripper)
        if engaged and switch not in self._engaged:
            self._u = self._u.copy()
            self._u[REST_INPUTS.start + RESTING_SWITCHES.index(switch)] = rest_force(self.structure, switch, self._x)
        self._engaged = self._engaged | {switch} if engaged else self._engaged - {switch}

    # -- stepping ------------------------------------------------------------------------
    def steps_until(self, t_end_s: float) -> int:
        """Whole grid steps from the present sample up to ``t_end_s`` (0 if it is not later)."""
        resolution = _GRID_SLACK_ULPS * float(np.spacing(max(abs(t_end_s), abs(self._start_s))))
        slack = max(_GRID_SLACK, resolution / self.dt)
        steps = math.floor((t_end_s - self._start_s) / self.dt + slack) - self._steps
        return max(steps, 0)

    def advance_to(self, t_end_s: float, schedule: SpeedSchedule) -> ModelSamples:
        """Every grid sample in (time_s, t_end_s]."""
        return self.advance(self.steps_until(t_end_s), schedule)

    def advance(self, steps: int, schedule: SpeedSchedule) -> ModelSamples:
        """The next ``steps`` grid samples, rotor speeds taken from ``schedule`` at each."""
        return self._advance(steps, schedule, propagate=not self.inputs_only)

    def _advance(self, steps: int, schedule: SpeedSchedule, *, propagate: bool) -> ModelSamples:
        k = self._steps + np.arange(1, steps + 1, dtype=float)  # whole numbers: k * dt as with int64 k
        times = self._start_s + k * self.dt
        speeds = np.asarray(schedule.speeds_at(times), dtype=float).reshape(steps, len(self._speeds))
        if steps and not (speeds.min() >= 0.0 and speeds.max() < math.inf):  # NaN fails both
            raise HvtirError("speed schedule gave non-finite or negative rotor speeds")
        phases = integrate_phase(self._phases, self._speeds, speeds, self.dt)
        u = input_rows(self.config.rotors, self.config.gravity, speeds, phases, self._u[REST_INPUTS])
        if propagate:
            outputs, self._x = self._propagators[self._engaged].run(self._x, np.vstack([self._u, u]))
            specific = outputs[:, self._imu_columns] + self.config.gravity
        else:
            outputs = np.full((steps, len(self.output_names)), np.nan)
            specific = np.full((steps, len(self.imu_names)), np.nan)
        if steps:
            self._u = u[-1]
            self._speeds, self._phases = speeds[-1], phases[-1]
            self._steps += steps
        if self._lowpass is not None:
            specific = self._lowpass.apply(specific)
        return ModelSamples(times, self.output_names, outputs, self.imu_names, specific, speeds, phases, u)
