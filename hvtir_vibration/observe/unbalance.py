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

"""The rotors' unbalance error (a, b): a second stage on the bias-free filter (Friedland's two-stage filter).

The unbalance is a force at the rotor frequency whose phase the model knows (integrated from
the commanded speed) and whose shape it knows, A (omega / omega_hover)^2: an error in its
amplitude or phase is a rotor force error with a known regressor (``inputs.unbalance_regressor``),

    rotor forces = the model's + R[k] beta,   R[k] (4, 2) = A (omega_i / omega_h)^2 [cos phi_i, sin phi_i],

with beta = (a, b) common to the four rotors: they turn at one commanded speed, in phase by
default, so per-rotor errors show mostly as their sum (two states rather than eight).  A
generic Gauss-Markov force cannot follow a 28 Hz force whose frequency falls through the
landing; this one knows its frequency and shape.

Augmenting X with beta would make the filter time-varying (R[k] is) and lose the
steady-state gain.  Friedland's separation keeps it exact instead: the existing filter,
blind to beta, runs unchanged (its covariance does not depend on beta, so its steady-state
gain K and block stepping stay); its error's sensitivity to beta,

    U[k]   = F V[k-1] + G0r R[k-1] + G1r R[k]          (prior; G0r, G1r the rotor columns of G0, G1)
    S[k]   = H U[k] + Jr R[k]                          (innovation's: innovation = S beta + white)
    V[k]   = U[k] - K S[k] = (I - K H)(F V[k-1] + G0r R[k-1] + G1r R[k]) - K Jr R[k],

is an LTI system of the known input R (each column of V one, stepped in blocks as the
model is); beta is a regression of the first stage's innovations on S (information form,
so a block of samples is a running sum); and the estimate is x = x_bar + V beta, its
covariance P_bar + V M V^T.  For a constant beta this is the full augmented filter exactly.
V starts at the steady response of a robot that has hovered with the error
(``hover_sensitivity``): X and beta start correlated, as they are.

beta is not quite constant: the phase taken from the command slips against the rotor's
whenever the motor lags its command, and a blade's balance can change.  The regression
forgets at lambda = exp(-dt / memory) per step, towards its prior (information
Lambda <- lambda Lambda + (1 - lambda) Lambda_0): about a random walk whose step covariance is
(1/lambda - 1) times the present one (exponential forgetting), the form a running sum can
carry (a fixed random walk would need a 2 x 2 Riccati step per sample), and with no excitation
(rotors stopped) beta returns to its prior rather than its uncertainty growing without bound.
The first stage's sensitivity V is not forgotten: close to the exact filter while beta changes
slowly against the first stage's closed-loop memory.
"""
from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from scipy.signal import lfilter

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.model.config import RotorConfig
from hvtir_vibration.model.discrete import BlockPropagator, DiscreteSystem
from hvtir_vibration.model.inputs import unbalance_amplitude
from hvtir_vibration.model.statespace import ROTOR_INPUTS
from hvtir_vibration.observe.system import AugmentedSystem

#: The unbalance error's components, in beta's order.
UNBALANCE_ERROR: tuple[str, ...] = ("in_phase", "quadrature")
#: A learned unbalance error is a mismatch of the model once a component is this many of its 1 sigma
#: from 0 ...
MISMATCH_SIGMAS = 3.0
#: ... and the robot's unbalance is off the model's by this share in size, or this many radians in phase.
MISMATCH_TOLERANCE = 0.1


def unbalance_mismatch(error: Sequence[float], sigma: Sequence[float]) -> str | None:
    """What the learned unbalance error (a, b) with its 1 sigma (2,) says of the model, where it is
    a mismatch (MISMATCH_SIGMAS and MISMATCH_TOLERANCE); None where the model's unbalance explains
    the robot.

    The observer absorbs a wrong unbalance as its estimate, so its NIS stays in band: the
    estimate is the detector.  On issue #10's mismatched landing (unbalance ×1.3, synthetic) it
    is flagged 26-35 ms into the run over seeds 1-3, and never on the matched landing (a script,
    2026-12-25).
    """
    (a, b), (sa, sb) = (float(x) for x in error), (float(x) for x in sigma)
    if not max(abs(a) / sa, abs(b) / sb) > MISMATCH_SIGMAS:
        return None
    size, lag = math.hypot(1.0 + a, b), math.atan2(b, 1.0 + a)
    if abs(size - 1.0) <= MISMATCH_TOLERANCE and abs(lag) <= MISMATCH_TOLERANCE:
        return None
    return (f"the rotors' unbalance is {size:.2f} times the model's, lagging it by {math.degrees(lag):+.1f} deg "
            "(or the sensors' stamps lag): the model does not explain the robot")


def sensitivity_system(a: AugmentedSystem, gain: FloatArray, innovation_from_residual: FloatArray) -> DiscreteSystem:
    """One column of V as an LTI system of one column of R (4 rotor forces, first-order hold):
    v[k] = (I - K H)(F v[k-1] + G0r r[k-1] + G1r r[k]) - K Jr r[k], with ``gain`` the first
    stage's steady-state K.

    Its outputs are the sensitivities to beta of: the estimates (``a.outputs`` rows, with
    their feedthrough of the rotor forces), the first stage's innovation, and the biases.
    The innovation's, S[k] = H U[k] + Jr r[k], is not one of v[k]'s but follows from it:
    H v[k] + Jr r[k] = (I - H K) S[k], and in steady state (I - H K)^-1 = S_bar R^-1
    (``innovation_from_residual``), the factor that also turns the posterior residual into
    the innovation.
    """
    closed = np.eye(a.layout.size) - gain @ a.h
    g0, g1, j = (m[:, ROTOR_INPUTS] for m in (a.g0, a.g1, a.j))
    c = np.vstack([a.outputs, innovation_from_residual @ a.h, np.eye(a.layout.size)[a.layout.biases]])
    d = np.vstack([a.output_inputs[:, ROTOR_INPUTS], innovation_from_residual @ j, np.zeros((len(a.h), j.shape[1]))])
    return DiscreteSystem(a.dt, closed @ a.f, closed @ g0, closed @ g1 - gain @ j, c, d)


def hover_sensitivity(a: AugmentedSystem, rotors: RotorConfig, speeds_rads: FloatArray,
                      phases_rad: FloatArray) -> FloatArray:
    """V (size, 2) at the start: X's sensitivity to beta of a robot that has turned its rotors at
    ``speeds_rads`` for long, up to ``phases_rad`` now.

    A robot whose unbalance is not the model's has hovered with it: its vibration differs from
    the model's by the steady response to R beta, and X and beta start correlated.  That
    response is the periodic steady state of the discrete system (F, G0r, G1r) under the
    rotor force error: per rotor, with z = exp(i omega dt) and c = A (omega / omega_h)^2 exp(i phi),
    X = (z I - F)^-1 (G0r + z G1r) c, whose real and imaginary parts are the columns of V
    (cos phi = Re exp(i phi), sin phi = Im exp(i phi)).
    """
    amplitude = unbalance_amplitude(rotors, speeds_rads) * np.exp(1j * np.asarray(phases_rad))
    g0, g1 = a.g0[:, ROTOR_INPUTS], a.g1[:, ROTOR_INPUTS]
    response = np.zeros(a.layout.size, dtype=complex)
    for speed in np.unique(speeds_rads):  # one solve per speed: the rotors usually share one
        turning = np.asarray(speeds_rads) == speed
        if speed <= 0.0:  # a stopped rotor has no unbalance
            continue
        z = np.exp(1j * speed * a.dt)
        drive = (g0[:, turning] + z * g1[:, turning]) @ amplitude[turning]
        response += np.linalg.solve(z * np.eye(a.layout.size) - a.f, drive)
    return np.column_stack([response.real, response.imag])


def run_sensitivity(propagator: BlockPropagator, v: FloatArray,
                    regressors: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(outputs (K, p, 2), V[K] (n, 2)) of the sensitivity system from V (n, 2) and R[0..K] (K+1, 4, 2)."""
    columns = [propagator.run(v[:, i], regressors[..., i]) for i in range(v.shape[1])]
    return np.stack([y for y, _ in columns], axis=-1), np.column_stack([x for _, x in columns])


# beta has two components, and every 2 x 2 here is symmetric: the products below are written
# out over them, with a symmetric matrix packed as (..., 3) = [00, 01, 11] (einsum of three
# operands, or matmul of a stack of small matrices, costs microseconds per sample here)
def times_beta(sensitivity: FloatArray, beta: FloatArray) -> FloatArray:
    """(K, p) sensitivities (K, p, 2) times beta (K, 2)."""
    return sensitivity[..., 0] * beta[:, None, 0] + sensitivity[..., 1] * beta[:, None, 1]


def added_variance(sensitivity: FloatArray, covariance: FloatArray) -> FloatArray:
    """(K, p) the variance beta's covariance (K, 3 packed) adds through sensitivities (K, p, 2)."""
    s0, s1 = sensitivity[..., 0], sensitivity[..., 1]
    return s0 * s0 * covariance[:, None, 0] + 2.0 * s0 * s1 * covariance[:, None, 1] + s1 * s1 * covariance[:, None, 2]


def _inverse(packed: FloatArray) -> FloatArray:
    """(K, 3) inverses of packed symmetric 2 x 2 matrices (K, 3)."""
    det = packed[:, 0] * packed[:, 2] - packed[:, 1] ** 2
    return np.column_stack([packed[:, 2], -packed[:, 1], packed[:, 0]]) / det[:, None]


def _times(packed: FloatArray, vector: FloatArray) -> FloatArray:
    """(K, 2) packed symmetric matrices (K, 3) times vectors (K, 2)."""
    return np.column_stack([packed[:, 0] * vector[:, 0] + packed[:, 1] * vector[:, 1],
                            packed[:, 1] * vector[:, 0] + packed[:, 2] * vector[:, 1]])


@dataclass(frozen=True)
class UnbalanceBelief:
    """beta at K samples, before each sample's measurement (prior) and after it; covariances
    packed as [00, 01, 11]."""

    prior_mean: FloatArray  # (K, 2)
    prior_covariance: FloatArray  # (K, 3)
    mean: FloatArray  # (K, 2)
    covariance: FloatArray  # (K, 3)

    @property
    def sigma(self) -> FloatArray:
        """(K, 2) 1σ of a and b after each sample."""
        return np.sqrt(self.covariance[:, [0, 2]])


class UnbalanceRegression:
    """beta = (a, b) in information form, Lambda beta = eta, forgetting towards the prior.

    ``prior_sigma`` is the 1σ of a and of b before anything is learned (relative to the
    model's unbalance), ``memory_s`` the forgetting time.  Its state is the running sums
    [Lambda (3 packed), eta (2)].
    """

    def __init__(self, prior_sigma: float, memory_s: float, dt: float):
        self.forget = math.exp(-dt / memory_s)
        #: what forgetting adds back each step, (1 - lambda) [Lambda_0, 0] with Lambda_0 = I / sigma^2
        self._towards_prior = (1.0 - self.forget) * np.array([1.0, 0.0, 1.0, 0.0, 0.0]) / prior_sigma ** 2
        self.reset()

    def reset(self) -> None:
        self._sums = self._towards_prior / (1.0 - self.forget)  # the prior: Lambda_0, eta = 0

    @property
    def mean(self) -> FloatArray:
        mean: FloatArray = _times(_inverse(self._sums[None, :3]), self._sums[None, 3:])[0]
        return mean

    @property
    def covariance(self) -> FloatArray:
        """(2, 2) of beta as learned so far."""
        (a, ab, b), = _inverse(self._sums[None, :3])
        return np.array([[a, ab], [ab, b]])

    def update(self, sensitivity: FloatArray, weight: FloatArray, innovation: FloatArray) -> UnbalanceBelief:
        """Fuse K samples: the first stage's innovations (K, q), their sensitivity S to beta (K, q, 2)
        and their inverse covariance ``weight``, (q, q) or per sample (K, q, q).  q may be 0 (no
        measurement: forgetting only)."""
        lam = self.forget
        # per sample, S^T W S (packed) and S^T W innovation; W is symmetric
        s0, s1 = sensitivity[..., 0], sensitivity[..., 1]
        w0, w1 = (s @ weight if weight.ndim == 2 else np.einsum("ki,kij->kj", s, weight) for s in (s0, s1))
        products = ((s0, w0), (s1, w0), (s1, w1), (w0, innovation), (w1, innovation))
        if len(sensitivity) == 1:  # a run of one sample (a lone missing one): a third of the block path's cost
            step = np.array([float(x[0] @ y[0]) for x, y in products]) + self._towards_prior
            prior = (lam * self._sums + self._towards_prior)[None]
            sums = (lam * self._sums + step)[None]
        else:
            steps = np.column_stack([np.einsum("ki,ki->k", x, y) for x, y in products]) + self._towards_prior
            # sums[k] = lam sums[k-1] + step[k]: a first-order recursion, run over the block at once
            sums = lfilter([1.0], [1.0, -lam], steps, axis=0, zi=lam * self._sums[None])[0]
            prior = lam * np.vstack([self._sums[None], sums[:-1]]) + self._towards_prior
        if len(sums):
            self._sums = sums[-1]
        prior_cov, cov = _inverse(prior[:, :3]), _inverse(sums[:, :3])
        return UnbalanceBelief(_times(prior_cov, prior[:, 3:]), prior_cov, _times(cov, sums[:, 3:]), cov)
