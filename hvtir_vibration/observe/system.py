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

"""The observer's model: the vibration model's exact discretisation, augmented for estimation.

State X = [x | d | n | z | b] per contact state, on the model's dt grid:
- x: the model's state (DOF displacements, velocities), stepped by the same first-order
  hold discretisation the model uses (``VibrationModel.discrete_system``);
- d: unmodelled forces (N): per gripper, the error of the model's contact force (acting up
  on the gripper and down on the line, as the contact does: the model's contact stiffness
  or damping may be wrong), and per contact point an external force on the line (wind, an
  impact); first-order Gauss–Markov processes (a random walk would make their constant part,
  which accelerometers cannot see, grow without bound).  The estimated contact force is the
  model's contact element force of the estimated state plus its error state;
- n: each sensor's white accelerometer noise, carried one step as a state because the
  chip filters it through its DLPF: filtered noise is coloured, and a Kalman filter wants
  white measurement noise;
- z: each sensor's DLPF state (``dlpf.BiquadStateSpace``), exactly as the virtual IMUs filter;
- b: each sensor's bias on its vertical axis (m/s²), a slow random walk.

Measurement of sensor i: m = h z_i + j (a_i + g + n_i) + b_i + v, with a_i the model's
vertical acceleration of its point (no gravity) and v the quantisation (white).
Known inputs: the model's input rows u[k], u[k+1] (rotor forces and g).
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.dlpf import LowPass
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model import GRIPPERS, VibrationModel
from hvtir_vibration.model.discrete import discretise
from hvtir_vibration.model.elements import Point
from hvtir_vibration.model.statespace import GRAVITY_INPUT, point_force_inputs
from hvtir_vibration.model.structure import contact_switch
from hvtir_vibration.mpu6050.ranges import STANDARD_GRAVITY_MPS2, accel_mps2_per_lsb
from hvtir_vibration.mpu6050.sensor_model import ACCEL_ZERO_G_TOLERANCE_MPS2, SENSITIVITY_TOLERANCE

#: The unmodelled forces, in the order of X's d part.
DISTURBANCES: tuple[str, ...] = tuple(f"contact_{g}" for g in GRIPPERS) + tuple(f"line_{g}" for g in GRIPPERS)


def _disturbance_points(probes: dict[str, Point]) -> list[Point]:
    """Where each of DISTURBANCES acts: a contact error on gripper minus line, a line force on the line."""
    pairs = [Point(probes[f"gripper_{g}"].terms + tuple((n, -w) for n, w in probes[f"line_{g}"].terms))
             for g in GRIPPERS]
    return pairs + [probes[f"line_{g}"] for g in GRIPPERS]


@dataclass(frozen=True)
class ObserverNoise:
    """Noise levels of the observer (SI units); the sensor figures are the MPU6050 datasheet's."""

    accel_noise_density_g_rthz: float = 400e-6  # datasheet: 400 µg/√Hz
    accel_range_g: int = 2  # for the quantisation step (one LSB, uniform)
    #: bias drift (m/s² per √s): the datasheet's ±0.35 mg/°C over a slow temperature change
    bias_walk_mps2_rts: float = 1e-3
    #: 1σ of a sensor's bias before any is learned (m/s²): the datasheet's zero-g tolerance (its
    #: widest axis) and sensitivity tolerance (at 1 g), each uniform over its range
    initial_bias_mps2: float = math.hypot(float(np.max(ACCEL_ZERO_G_TOLERANCE_MPS2)),
                                          SENSITIVITY_TOLERANCE * STANDARD_GRAVITY_MPS2) / math.sqrt(3.0)
    #: stationary 1σ of each contact force error (N): the error of the contact element's force.
    #: A contact stiffness off by a factor of 2 either way moves the contact force by 0.012-0.024 N
    #: RMS over the reference landing, its damping by < 1e-5 N (the lab model, MODEL.md section 6
    #: landing).  It was 1 N, some 50 times that: the filter then took the sensors' noise for
    #: contact force (the estimate's floor) and its NIS sat below its band.  A force the model
    #: lacks between gripper and line (a catch impact, slip) is larger and is not covered by this.
    contact_force_n: float = 0.025
    #: stationary 1σ of each unmodelled vertical force on the line at a contact point (N): a pulse
    #: or gust the model knows nothing of
    line_force_n: float = 1.0
    #: their correlation time (s): shorter than a second, longer than the model's fast modes
    force_correlation_s: float = 0.02
    #: 1σ of each component of the rotors' unbalance error (a, b) before any is learned, relative
    #: to the model's unbalance (``observe.unbalance``): MODEL.md's A = 1 N at hover and its
    #: in-phase rotors are assumptions, so the true unbalance may be anywhere from none to about
    #: twice the model's, at any phase
    unbalance_error: float = 1.0
    #: memory of the unbalance error's estimate (s): the landing's deceleration takes 2 s and
    #: the estimate should follow a change within a fraction of it; it follows a phase slip of
    #: up to about 1 rad/s (a rotor 0.6 % off its commanded hover speed)
    unbalance_memory_s: float = 1.0

    def __post_init__(self) -> None:
        for name in ("accel_noise_density_g_rthz", "bias_walk_mps2_rts", "initial_bias_mps2", "contact_force_n",
                     "line_force_n", "force_correlation_s", "unbalance_error", "unbalance_memory_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0.0):
                raise ConfigError(f"observer noise {name} must be a finite number >= 0, got {value!r}")
        for name in ("force_correlation_s", "unbalance_error", "unbalance_memory_s"):
            if not getattr(self, name) > 0.0:
                raise ConfigError(f"observer noise {name} must be positive")

    def accel_sigma_mps2(self, dt: float) -> float:
        """1σ of one sample of the white noise (m/s²) at a 1/dt sample rate."""
        return self.accel_noise_density_g_rthz * STANDARD_GRAVITY_MPS2 * math.sqrt(0.5 / dt)

    @property
    def quantisation_sigma_mps2(self) -> float:
        return accel_mps2_per_lsb(self.accel_range_g) / math.sqrt(12.0)


@dataclass(frozen=True)
class ObservedSensor:
    """A measured accelerometer as the observer sees it: its vertical specific force at a model point."""

    name: str
    point: str  # one of the model's imu_names


@dataclass(frozen=True)
class Layout:
    """Where each part of X sits."""

    plant: slice[int, int, None]
    forces: slice[int, int, None]
    noise: slice[int, int, None]
    filters: slice[int, int, None]  # 2 per sensor, sensor-major
    biases: slice[int, int, None]
    size: int


@dataclass(frozen=True)
class AugmentedSystem:
    """X[k+1] = F X[k] + G0 u[k] + G1 u[k+1] + w,  m[k] = H X[k] + J u[k] + v  (w ~ Q, v ~ R).

    ``outputs`` rows give, from X: the contact forces (N, as the model's wrenches) then the
    vertical vibration of each model point (m/s², no gravity, unfiltered).
    """

    engaged: frozenset[str]
    dt: float
    layout: Layout
    f: FloatArray = field(repr=False)
    g0: FloatArray = field(repr=False)
    g1: FloatArray = field(repr=False)
    h: FloatArray = field(repr=False)
    j: FloatArray = field(repr=False)
    q: FloatArray = field(repr=False)
    r: FloatArray = field(repr=False)
    output_names: tuple[str, ...]
    outputs: FloatArray = field(repr=False)  # (o, size)
    output_inputs: FloatArray = field(repr=False)  # (o, m): the feedthrough of u (vibration; contacts' rest force)
    #: each sensor's DLPF input e = a + g + n as rows over X and u, and the DLPF (None: unfiltered)
    filter_input_x: FloatArray = field(repr=False)  # (q, size)
    filter_input_u: FloatArray = field(repr=False)  # (q, m)
    lowpass: LowPass | None = field(repr=False)

    def initial_state(self, plant_state: FloatArray, u: FloatArray,
                      filter_state: FloatArray | None = None) -> FloatArray:
        """X for a model at ``plant_state`` with input ``u``: no unmodelled force, noise or bias.

        ``filter_state`` (2, q) is each sensor's DLPF state as the model has it (lfilter's,
        after the present sample); without it the filters start settled on their present input.
        """
        x = np.zeros(self.layout.size)
        x[self.layout.plant] = plant_state
        if self.lowpass is not None:
            bq = self.lowpass.state_space()
            for i, e in enumerate(self.filter_input_x @ x + self.filter_input_u @ u):
                start = self.layout.filters.start + 2 * i
                if filter_state is None:
                    x[start:start + 2] = self.lowpass.steady_state(e)
                else:  # X holds the state before the present sample's input went in: one step back
                    x[start:start + 2] = np.linalg.solve(bq.f, filter_state[:, i] - bq.g * e)
        return x


def _layout(states: int, forces: int, sensors: int, filtered: bool) -> Layout:
    plant = slice(0, states)
    f = slice(plant.stop, plant.stop + forces)
    n = slice(f.stop, f.stop + sensors)
    z = slice(n.stop, n.stop + (2 * sensors if filtered else 0))
    b = slice(z.stop, z.stop + sensors)
    return Layout(plant, f, n, z, b, b.stop)


def augmented_system(
    model: VibrationModel,
    engaged: frozenset[str],
    sensors: Sequence[ObservedSensor],
    noise: ObserverNoise,
    dlpf_cfg: int | None,
) -> AugmentedSystem:
    """The augmented system of ``model`` in contact state ``engaged`` (see the module doc)."""
    continuous = model.continuous_system(engaged)
    structure = continuous.structure
    probes = {p.name: p.point for p in structure.accelerations}
    unknown = [s.point for s in sensors if s.point not in probes]
    if unknown:
        raise ConfigError(f"observed sensor point(s) {unknown} are not model points; expected one of {sorted(probes)}")
    plant = model.discrete_system(engaged)
    dt = plant.dt
    b_d, d_d = point_force_inputs(continuous, _disturbance_points(probes))
    for i, g in enumerate(GRIPPERS):
        if contact_switch(g) not in engaged:  # no contact, no contact force error
            b_d[:, i] = 0.0
            d_d[:, i] = 0.0
    # forces held over a step (zero-order hold): their Gauss-Markov value is piecewise constant
    held = discretise(replace(continuous, b=b_d, d=d_d), dt)
    gamma_d = held.e0 + held.e1
    s, m = plant.e0.shape
    r_forces, q_sensors = b_d.shape[1], len(sensors)
    lowpass = LowPass.for_dlpf(dlpf_cfg, 1.0 / dt) if dlpf_cfg is not None else None
    layout = _layout(s, r_forces, q_sensors, lowpass is not None)
    size = layout.size
    f, g0, g1 = np.zeros((size, size)), np.zeros((size, m)), np.zeros((size, m))
    f[layout.plant, layout.plant] = plant.phi
    f[layout.plant, layout.forces] = gamma_d
    g0[layout.plant] = plant.e0
    g1[layout.plant] = plant.e1
    alpha = math.exp(-dt / noise.force_correlation_s)
    f[layout.forces, layout.forces] = alpha * np.eye(r_forces)
    f[layout.biases, layout.biases] = np.eye(q_sensors)

    # the chip's filter input e_i = a_i + g + n_i, as rows over X and u
    names = [p.name for p in structure.accelerations]
    e_x, e_u = np.zeros((q_sensors, size)), np.zeros((q_sensors, m))
    for i, sensor in enumerate(sensors):
        row = names.index(sensor.point)
        e_x[i, layout.plant] = plant.c[row]
        e_x[i, layout.forces] = d_d[row]
        e_x[i, layout.noise.start + i] = 1.0
        e_u[i] = plant.d[row]
        e_u[i, GRAVITY_INPUT] += 1.0  # the gravity input is g itself: specific force = a + g
    h, j = np.zeros((q_sensors, size)), np.zeros((q_sensors, m))
    if lowpass is not None:
        bq = lowpass.state_space()
        for i in range(q_sensors):
            z = slice(layout.filters.start + 2 * i, layout.filters.start + 2 * i + 2)
            f[z, z] = bq.f
            f[z] += np.outer(bq.g, e_x[i])
            g0[z] += np.outer(bq.g, e_u[i])
            h[i, z] = bq.h
            h[i] += bq.j * e_x[i]
            j[i] = bq.j * e_u[i]
    else:
        h, j = e_x.copy(), e_u.copy()
    h[:, layout.biases] = np.eye(q_sensors)

    q = np.zeros((size, size))
    force_sigma = np.array([noise.contact_force_n] * len(GRIPPERS) + [noise.line_force_n] * len(GRIPPERS))
    q[layout.forces, layout.forces] = np.diag(force_sigma ** 2 * (1.0 - alpha ** 2))
    q[layout.noise, layout.noise] = noise.accel_sigma_mps2(dt) ** 2 * np.eye(q_sensors)
    q[layout.biases, layout.biases] = noise.bias_walk_mps2_rts ** 2 * dt * np.eye(q_sensors)
    r = noise.quantisation_sigma_mps2 ** 2 * np.eye(q_sensors)

    force_rows = [structure.output_names.index(f"contact_{g}") for g in GRIPPERS]
    outputs = np.zeros((len(force_rows) + len(names), size))
    output_inputs = np.zeros((outputs.shape[0], m))
    outputs[:len(force_rows), layout.plant] = plant.c[force_rows]
    output_inputs[:len(force_rows)] = plant.d[force_rows]  # a contact's rest force (statespace.REST_INPUTS)
    for i, g in enumerate(GRIPPERS):
        if contact_switch(g) in engaged:  # an open contact carries no force, modelled or not
            outputs[i, layout.forces.start + DISTURBANCES.index(f"contact_{g}")] = 1.0
    for k in range(len(names)):
        outputs[len(force_rows) + k, layout.plant] = plant.c[k]
        outputs[len(force_rows) + k, layout.forces] = d_d[k]
        output_inputs[len(force_rows) + k] = plant.d[k]
    output_names = tuple(f"contact_{g}" for g in GRIPPERS) + tuple(names)
    return AugmentedSystem(frozenset(engaged), dt, layout, f, g0, g1, h, j, q, r, output_names, outputs,
                           output_inputs, e_x, e_u, lowpass)
