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

"""Synthetic landings with a known contact force, to check the observer against the truth.

**Synthetic**: the "true" robot is the lab model with parameter offsets (``model.offsets``),
landing on the reference profile (MODEL.md §6); each sensor reads its point's vertical
specific force through the MPU6050 signal chain the sample bag uses (datasheet noise, a
chip drawn within the datasheet's bias and sensitivity tolerances, DLPF, quantisation).
The observer runs on the nominal model with the same commands.  Errors are taken over the
deceleration (the paper's window), for the whole contact force and for its dynamic part
(the force less its 50 ms moving mean: the static part is not observable from
accelerometers, a robot at rest reads g whatever it weighs).
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

import numpy as np
from scipy.signal import lfilter

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.model import GRIPPERS, LandingProfile, ModelConfig, ModelSamples, VibrationModel
from hvtir_vibration.model.discrete import BlockPropagator, discretise
from hvtir_vibration.model.statespace import point_force_inputs
from hvtir_vibration.model.offsets import apply_offsets
from hvtir_vibration.mpu6050.sensor_model import ChipSettings, SensorModel, simulate_readings
from hvtir_vibration.observe.kalman import ContactForceObserver, ObserverSamples
from hvtir_vibration.observe.system import ObservedSensor, ObserverNoise, augmented_system

#: The rig's three sensors (config/replay.yaml), read here on their vertical axis.
LAB_SENSORS = (ObservedSensor("gripper", "gripper_e"), ObservedSensor("line_e", "line_e"),
               ObservedSensor("line_f", "line_f"))
#: The parameter mismatch of issue #10.
MISMATCH = ("rotors.unbalance_amplitude*=1.3", "contact.stiffness*=0.8", "robot.gripper_arm.damping*=1.5")
#: s the sensors run before the landing's record starts: a chip's DLPF starts as if its input
#: were constant (``dlpf.LowPass``), which a sensor powered long before never sees.
PRE_ROLL_S = 0.5
#: Width of the moving mean taken off for the dynamic part (s).
DYNAMIC_WINDOW_S = 0.05


#: Hover before the landing (s), in which the observer learns the sensors' biases (as the sample bag's extra hover).
HOVER_S = 1.5


def landing_profile(config: ModelConfig) -> LandingProfile:
    return LandingProfile(config.rotors.hover_speed, hold_s=HOVER_S)


@dataclass(frozen=True)
class ForcePulse:
    """An unmodelled vertical force (N, up) on the line at model point ``point`` over [start_s, end_s)."""

    point: str
    start_s: float
    end_s: float
    force_n: float


def gusts(time_s: FloatArray, points: Sequence[str], noise: ObserverNoise, rng: np.random.Generator,
          ) -> dict[str, FloatArray]:
    """Vertical forces (N) on the line at ``points``, drawn from the observer's own model of them:
    first-order Gauss-Markov, stationary 1σ ``noise.line_force_n``, correlation ``noise.force_correlation_s``.

    The robot model's landing with them still holds two things the observer does not assume:
    the forces ramp between samples, as the model takes its inputs, where the observer holds
    them, and they ran before its start (README, "Contact force observer").
    """
    dt = float(time_s[1] - time_s[0])
    alpha = math.exp(-dt / noise.force_correlation_s)
    drive = noise.line_force_n * math.sqrt(1.0 - alpha ** 2)
    forces = {}
    for point in points:
        steps = drive * rng.standard_normal(len(time_s))
        steps[0] = 0.0  # the first value is the stationary draw, put in as the filter's state
        forces[point], _ = lfilter([1.0], [1.0, -alpha], steps, zi=[noise.line_force_n * rng.standard_normal()])
    return forces


def _with_line_forces(truth: VibrationModel, samples: ModelSamples, u_before: FloatArray, x_before: FloatArray,
                      line_forces: dict[str, FloatArray]) -> tuple[FloatArray, FloatArray]:
    """(accelerations (K, q), contact forces (K, 2)) of ``truth`` over ``samples``' inputs plus a vertical
    force (N, up; K values) at each model point of ``line_forces``: the model's own discretisation with
    the forces as more inputs, taken between samples as it takes the others (a first-order hold)."""
    continuous = truth.continuous_system(truth.engaged)
    probes = {p.name: p.point for p in continuous.structure.accelerations}
    b, d = point_force_inputs(continuous, [probes[point] for point in line_forces])
    extended = discretise(replace(continuous, b=np.hstack([continuous.b, b]), d=np.hstack([continuous.d, d])),
                          truth.dt)
    forces = np.column_stack(list(line_forces.values()))
    inputs = np.hstack([np.vstack([u_before, samples.inputs]), np.vstack([np.zeros(forces.shape[1]), forces])])
    outputs, _ = BlockPropagator(extended).run(x_before, inputs)
    names = continuous.structure.output_names
    imus = [names.index(n) for n in samples.imu_names]
    contacts = [names.index(f"contact_{g}") for g in GRIPPERS]
    return outputs[:, imus], outputs[:, contacts]


@dataclass(frozen=True)
class SyntheticLanding:
    """A landing of the offset robot: measurements (K, q) on the grid, the true contact forces (K, 2)."""

    time_s: FloatArray
    measured_mps2: FloatArray
    true_contact_n: FloatArray
    window_s: tuple[float, float]


def synthetic_landing(
    config: ModelConfig, offsets: Sequence[str] = (), *, seed: int, dlpf_cfg: int = 3,
    sensors: Sequence[ObservedSensor] = LAB_SENSORS, outage_s: tuple[float, float] | None = None,
    pulse: ForcePulse | None = None, silent: Sequence[str] | None = None, gusts_like: ObserverNoise | None = None,
) -> SyntheticLanding:
    """The offset robot's landing as its sensors read it; the ``silent`` sensors (by name; None:
    every one) silent (NaN) over ``outage_s``; ``pulse`` a force on the line the model knows nothing of;
    ``gusts_like`` the line forces at the contact points that observer noise assumes (:func:`gusts`)."""
    profile = landing_profile(config)
    truth = VibrationModel(apply_offsets(config, list(offsets)) if offsets else config, start_time_s=-PRE_ROLL_S)
    u_before, x_before = truth.input_row, truth.state
    everything = truth.advance_to(profile.duration_s, profile)
    specific = everything.specific_force_mps2
    forces = contact_forces(everything.output)
    rng = np.random.default_rng(seed)
    line_forces = {} if gusts_like is None else gusts(
        everything.time_s, [f"line_{g}" for g in GRIPPERS], gusts_like, np.random.default_rng([seed, 1]))
    if pulse is not None:
        inside = (everything.time_s >= pulse.start_s) & (everything.time_s < pulse.end_s)
        line_forces[pulse.point] = line_forces.get(pulse.point, 0.0) + np.where(inside, pulse.force_n, 0.0)
    if line_forces:
        accelerations, forces = _with_line_forces(truth, everything, u_before, x_before, line_forces)
        specific = accelerations + config.gravity
    recorded = everything.time_s > 1e-9
    columns = []
    for sensor in sensors:
        vertical = np.zeros((len(everything), 3))
        vertical[:, 2] = specific[:, everything.imu_names.index(sensor.point)]
        readings = simulate_readings(vertical, np.zeros_like(vertical), rng, model=SensorModel.typical(rng),
                                     settings=ChipSettings(dlpf_cfg=dlpf_cfg))
        columns.append(readings.accel_mps2[recorded, 2])
    measured = np.column_stack(columns)
    time_s = everything.time_s[recorded]
    if outage_s is not None:
        out = np.array([silent is None or s.name in silent for s in sensors])
        measured[np.ix_((time_s >= outage_s[0]) & (time_s < outage_s[1]), out)] = np.nan
    return SyntheticLanding(time_s, measured, forces[recorded], profile.ramp_window_s)


def own_model_landing(config: ModelConfig, noise: ObserverNoise = ObserverNoise(), *, seed: int,
                      dlpf_cfg: int = 3, sensors: Sequence[ObservedSensor] = LAB_SENSORS) -> SyntheticLanding:
    """A landing drawn from the observer's own model: the Monte-Carlo check of the filter itself.

    **Synthetic**: the nominal model's augmented system (``observe.system``) on the reference
    landing, stepped with process and measurement noise drawn from its own Q and R, from a
    state drawn about the observer's start with its covariance (the unbalance the model's).
    Here, and only here, the filter's assumptions all hold: its NIS should average 1 at every
    sensor and its errors match its 1σ.  On the other landings a gap is what they hold that the
    filter does not assume (no force on the line, a force that ramps between samples, one that
    ran before the start), not a filter error.
    """
    profile = landing_profile(config)
    model = VibrationModel(config, dlpf_cfg=dlpf_cfg)
    a = augmented_system(model, model.engaged, sensors, noise, dlpf_cfg)
    x, p = ContactForceObserver(model, sensors, noise, dlpf_cfg=dlpf_cfg).belief
    start_input = model.input_row
    samples = model.advance_to(profile.duration_s, profile)
    inputs = np.vstack([start_input, samples.inputs])
    rng = np.random.default_rng(seed)
    x = x + _gaussian(p, rng, 1)[0]
    process, noise_of_reading = _gaussian(a.q, rng, len(samples)), _gaussian(a.r, rng, len(samples))
    states = np.empty((len(samples), len(x)))
    for k in range(len(samples)):
        x = a.f @ x + a.g0 @ inputs[k] + a.g1 @ inputs[k + 1] + process[k]
        states[k] = x
    measured = states @ a.h.T + inputs[1:] @ a.j.T + noise_of_reading
    forces = (states @ a.outputs.T + inputs[1:] @ a.output_inputs.T)[:, :len(GRIPPERS)]
    return SyntheticLanding(samples.time_s, measured, forces, profile.ramp_window_s)


def _gaussian(covariance: FloatArray, rng: np.random.Generator, count: int) -> FloatArray:
    """(count, n) draws of N(0, ``covariance``), which may be singular (a noise that drives some states only)."""
    variances, axes = np.linalg.eigh(covariance)
    draws: FloatArray = (rng.standard_normal((count, len(variances))) * np.sqrt(np.clip(variances, 0.0, None))) @ axes.T
    return draws


@dataclass(frozen=True)
class ForceErrors:
    """RMS errors (N) over the window, per gripper (GRIPPERS order)."""

    estimate_whole: FloatArray
    open_loop_whole: FloatArray
    estimate_dynamic: FloatArray
    open_loop_dynamic: FloatArray
    estimate_sigma: FloatArray  # mean 1σ the observer gave for the whole force


def dynamic_part(force: FloatArray, dt: float) -> FloatArray:
    """``force`` (K, n) less its centred moving mean over DYNAMIC_WINDOW_S."""
    width = max(int(round(DYNAMIC_WINDOW_S / dt)), 1)
    kernel = np.ones(width) / width
    moving_mean: FloatArray = np.column_stack([np.convolve(f, kernel, mode="same") for f in force.T])
    return force - moving_mean


def observe_landing(
    config: ModelConfig, landing: SyntheticLanding, noise: ObserverNoise = ObserverNoise(), *,
    dlpf_cfg: int = 3, sensors: Sequence[ObservedSensor] = LAB_SENSORS,
) -> tuple[ObserverSamples, FloatArray]:
    """(the observer's estimates, the open-loop contact forces (K, 2)) of the nominal model on ``landing``."""
    profile = landing_profile(config)
    model = VibrationModel(config, dlpf_cfg=dlpf_cfg)
    observer = ContactForceObserver(model, sensors, noise, dlpf_cfg=dlpf_cfg)
    samples = model.advance_to(profile.duration_s, profile)
    estimate = observer.update(samples, landing.measured_mps2)
    return estimate, contact_forces(samples.output)


def force_errors(landing: SyntheticLanding, estimate: ObserverSamples, open_loop: FloatArray) -> ForceErrors:
    dt = float(landing.time_s[1] - landing.time_s[0])
    inside = (landing.time_s >= landing.window_s[0]) & (landing.time_s <= landing.window_s[1])
    estimate_whole, estimate_dynamic = rms_errors(contact_forces(estimate.output), landing.true_contact_n, inside, dt)
    open_loop_whole, open_loop_dynamic = rms_errors(open_loop, landing.true_contact_n, inside, dt)
    return ForceErrors(estimate_whole, open_loop_whole, estimate_dynamic, open_loop_dynamic,
                       contact_forces(estimate.sigma)[inside].mean(axis=0))


def contact_forces(of: Callable[[str], FloatArray]) -> FloatArray:
    """(K, 2) the contact forces (GRIPPERS order) of a per-output accessor: ``samples.output``, ``estimates.sigma``."""
    return np.column_stack([of(f"contact_{g}") for g in GRIPPERS])


def rms_errors(force: FloatArray, reference: FloatArray, inside: BoolArray,
               dt: float) -> tuple[FloatArray, FloatArray]:
    """RMS over the samples ``inside`` of ``force`` - ``reference`` (K, n), per column: whole, dynamic part."""
    def rms(error: FloatArray) -> FloatArray:
        mean_square: FloatArray = np.mean(error[inside] ** 2, axis=0)
        return np.sqrt(mean_square)

    return rms(force - reference), rms(dynamic_part(force, dt) - dynamic_part(reference, dt))
