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

"""A Kalman filter on the augmented system: contact force, vibration and sensor bias from the IMUs.

One filter per contact state (``system.augmented_system``), sharing one state and
covariance: when a gripper engages or opens, X and P carry over and the new state's
matrices take over.  Three ways of stepping:
- **steady state**: with every sensor present and P at its steady-state value (a
  discrete Riccati solution), the gain is constant and the filter is a linear
  time-invariant system of the inputs and measurements; it is run in blocks, as the model
  is (``BlockPropagator``), at a few µs per sample;
- **time-varying**: at a contact switch or a change in which sensors are present, for
  ``TEXTBOOK_STEPS`` samples, and at a start, whose covariance is wide (``_start_covariance``),
  until the gain is within ``START_GAIN_CONVERGED`` of the steady one (267 samples on the lab
  config), the textbook predict/update: X, P and V sample by sample
  over a run with the same sensors present, the rest for the run at once (0.16 ms per
  sample on the lab config, 2.5 ms on the field one); with no sensor present it is the
  time update, which the gain of none below is exactly, from the first sample;
- **a constant gain, P carried**: after those, a constant gain in blocks as in steady state,
  with P carried exactly for that gain, P+[k] = A P+[k-1] Aᵀ + W (A the filter's posterior
  transition, W its Joseph-form noise), in blocks, so the 1σ and the NIS stay honest.  Every
  sensor present, it is the steady-state gain while P recovers, until P is within
  ``CONVERGED`` of P_ss.  With sensors out it is the steady-state gain of those left, but
  on the missing biases (the time update alone with none left), and P never settles: a
  missing bias walks.  The
  textbook filter would take the optimal gain instead; stepping it sample by sample over
  the slow tail after an 11 ms gap kept a loaded node from ever catching up, and with a
  sensor out it kept the field config's observer 2.5 times slower than real time
  (``bench_observer.py``'s "with a sensor out": 11-16 µs a sample on the lab config, 0.16-0.21
  ms on the field one, against 0.19-0.28 and 2.9-4.4 ms for the textbook filter throughout, in
  the same runs).  Each set of
  sensors present solves its own Riccati equation when its gain is first needed
  (``observe.riccati``: 0.01 s on the lab config, 0.5 s on the field one, letting the other
  threads run).

The rotors' unbalance error (a, b) is a second stage on that filter (``observe.unbalance``):
the filter above does not see it, its sensitivity to it is stepped beside it (in blocks in
steady state), and the estimates are corrected by it.  For a constant (a, b) that is the
filter augmented with (a, b) exactly, without losing the steady-state gain to the
unbalance's time-varying regressor.
"""
from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.errors import HvtirError
from hvtir_vibration.model import ModelSamples, VibrationModel
from hvtir_vibration.model.discrete import BlockPropagator, DiscreteSystem
from hvtir_vibration.model.inputs import unbalance_regressor
from hvtir_vibration.model.statespace import REST_INPUTS, RESTING_SWITCHES, ROTOR_INPUTS, rest_force
from hvtir_vibration.observe.riccati import stein, steady_prior
from hvtir_vibration.observe.system import AugmentedSystem, ObservedSensor, ObserverNoise, augmented_system
from hvtir_vibration.observe.unbalance import (
    UNBALANCE_ERROR, UnbalanceBelief, UnbalanceRegression, added_variance, hover_sensitivity, run_sensitivity,
    sensitivity_system, times_beta,
)

#: P is back at its steady state when ‖P - P_ss‖ ≤ CONVERGED ‖P_ss‖ (Frobenius).  After an outage
#: the disturbance block takes seconds to settle; at 1 % the estimate differs from the textbook
#: filter's by 0.03 N, at 0.1 % by none.  The norm is mostly the line forces' variances, and it
#: does not see the sensors' own states: one gripper sample missing left P 0.6 % off while the
#: gripper's innovation variance was 8.6 times its steady one, so it never cuts the TEXTBOOK_STEPS
#: after a change short (a review's script, 2026-12-25).  Asked of every state's variance instead,
#: it held the filter off its steady gain for 11 s after a start, not 5, at 4 times the cost.
CONVERGED = 1e-2
#: Textbook steps after a start, a contact switch or a change in the sensors present, before
#: the constant gain of the sensors present takes over: the large early corrections (the
#: biases at a start: P 12 % off its steady state converges in 4 steps) are the textbook
#: filter's; after them what is left decays at the constant-gain filter's own rate.
TEXTBOOK_STEPS = 50
#: A start's textbook steps go on until the gain is within this share of the steady one
#: (Frobenius norms): from the start's covariance (``_start_covariance``) P takes seconds to
#: settle, and handed over at TEXTBOOK_STEPS the constant gain's estimate left the textbook
#: filter's by up to 1.2 of its 1σ (the lab config, a hover); at 10 % (267 steps there, 420 on
#: the field config) by 0.07 of it.
START_GAIN_CONVERGED = 0.1


#: The block a filter is stepped in (samples) where its batches are long: a replay's, a slow tick's.
LONG_BATCH_BLOCK = 32


def block_for_batches(samples: int) -> int:
    """The block to step a filter in that is fed batches of about ``samples`` grid samples (a live tick).

    Two blocks a batch: the rest of a batch past its whole blocks is stepped sample by sample,
    and a block's matrices grow with its square.  A 40-sample tick cost the lab observer 1.25 ms
    in blocks of 32, 0.98 in blocks of 20 and 1.08 in one of 40, the field one 2.16, 1.44 and
    1.69 ms (2026-12-18's VM).  Longer batches keep LONG_BATCH_BLOCK: a 1 Hz tick's 500-sample
    blocks needed 745 MB for one contact state's filters on the lab config.
    """
    return min(LONG_BATCH_BLOCK, max(8, round(samples / 2)))


@dataclass(frozen=True)
class ObserverSamples:
    """Estimates at grid samples (K,); innovation and NIS are NaN where a sensor had no sample."""

    time_s: FloatArray  # (K,)
    output_names: tuple[str, ...]  # contact_e, contact_f, then the model points
    outputs: FloatArray = field(repr=False)  # (K, o): contact forces N, vertical vibration m/s² (no gravity)
    output_sigma: FloatArray = field(repr=False)  # (K, o) 1σ of each
    sensor_names: tuple[str, ...]
    innovation_mps2: FloatArray = field(repr=False)  # (K, q)
    nis: FloatArray = field(repr=False)  # (K, q): innovation² / its predicted variance
    innovation_sigma_mps2: FloatArray = field(repr=False)  # (K, q): that variance's square root
    bias_mps2: FloatArray = field(repr=False)  # (K, q)
    #: (K, 2) the rotors' unbalance error (a, b) (UNBALANCE_ERROR order, relative to the model's
    #: unbalance: in phase, in quadrature) and its 1σ; with the rotors stopped nothing tells it,
    #: and it returns to its prior (0 ± ObserverNoise.unbalance_error) over its memory
    unbalance_error: FloatArray = field(repr=False)
    unbalance_sigma: FloatArray = field(repr=False)

    def __len__(self) -> int:
        return len(self.time_s)

    def output(self, name: str) -> FloatArray:
        return self.outputs[:, self.output_names.index(name)]

    def sigma(self, name: str) -> FloatArray:
        return self.output_sigma[:, self.output_names.index(name)]


def _output_variance(outputs: FloatArray, p: FloatArray) -> FloatArray:
    """Variance of each output row's estimate, from the state covariance ``p``.

    A product and a row sum: with the three-operand einsum a textbook step took 0.86 ms
    on the lab config, with this 0.59 ms (medians of 9 interleaved runs on a 2-core VM).
    """
    variance: FloatArray = np.sum((outputs @ p) * outputs, axis=1)
    return variance


#: What the observer estimates at a run of grid samples, each (K, ...): outputs, their sigma, the
#: innovation, its NIS and sigma, and the sensor biases (ObserverSamples' columns, in its order).
_Rows = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


class _Filters(dict[frozenset[str], "_ContactFilter"]):
    """contact state -> its :class:`_ContactFilter`, made on first use."""

    def __init__(self, make: Callable[[frozenset[str]], _ContactFilter]):
        super().__init__()
        self._make = make

    def __missing__(self, state: frozenset[str]) -> _ContactFilter:
        self[state] = made = self._make(state)
        return made


class _ContactFilter:
    """One contact state's filter: its system and, per set of sensors present, its constant-gain
    filter (:class:`_ConstantGain`), made on first use.

    A state with no steady state (both grippers open: the robot flies free, and its height
    is not observable from accelerometers) is stepped time-varying throughout, an outage of
    every sensor excepted (its gain is none, whatever the state).
    """

    def __init__(self, system: AugmentedSystem, block: int, initial_bias_mps2: float):
        self.system = system
        self._block = block
        self._by_presence: dict[bytes, _ConstantGain | None] = {}
        self.unsolved: dict[bytes, str] = {}  # why a set of sensors present has no constant gain
        self.steady = self.for_presence(np.ones(len(system.h), dtype=bool))
        self.start = _start_covariance(system, initial_bias_mps2)
        # every start's warm-up and every outage steps it: made here, not in a live node's first tick
        self.for_presence(np.zeros(len(system.h), dtype=bool))

    @cached_property
    def start_steps(self) -> int:
        """Textbook steps a start in this state takes, every sensor present: a covariance recursion,
        made at the first start here (0.7 s on the field config), not at a contact switch."""
        if self.start is None or self.steady is None:
            return 0
        return _steps_to_steady_gain(self.system, self.start, self.steady.gain)

    def for_presence(self, present: BoolArray) -> _ConstantGain | None:
        """The constant-gain filter with the sensors ``present`` (a Riccati solution, ``observe.riccati``),
        or None where there is no steady state."""
        key = np.asarray(present, dtype=bool).tobytes()
        if key not in self._by_presence:
            try:
                self._by_presence[key] = _ConstantGain(self.system, self._block, np.asarray(present, dtype=bool))
            except (np.linalg.LinAlgError, ValueError) as error:
                self._by_presence[key] = None
                self.unsolved[key] = str(error)
        return self._by_presence[key]

    def why_none(self, present: BoolArray) -> str:
        """Why :meth:`for_presence` of ``present`` is None (after it was asked)."""
        return self.unsolved.get(np.asarray(present, dtype=bool).tobytes(), "")


def _start_covariance(a: AugmentedSystem, initial_bias_mps2: float) -> FloatArray | None:
    """P to start from: the biases unknown, each ``initial_bias_mps2`` (1σ) and uncorrelated; the
    rest the stationary covariance of what the unmodelled forces and the noise hold after running
    for ever (X = F X Fᵀ + Q on those states), or None where it has none (a robot flying free).

    The model's state at a start is what the robot would do without them, but they ran before
    the start too: the line's lightly damped modes carry their ringing into it.  Started at the
    steady posterior instead, as if it had followed the robot all along, the filter took that
    ringing for bias and unbalance error, its NIS 3-4 for the first seconds, on a landing with
    the 1 N line forces it assumes (README, "Contact force observer").
    """
    n = a.layout.size
    rest = np.setdiff1d(np.arange(n), np.arange(n)[a.layout.biases])
    p = np.zeros((n, n))
    try:
        p[np.ix_(rest, rest)] = stein(a.f[np.ix_(rest, rest)], a.q[np.ix_(rest, rest)])
    except np.linalg.LinAlgError:
        return None
    p[a.layout.biases, a.layout.biases] = initial_bias_mps2 ** 2 * np.eye(len(a.h))
    return p


def _steps_to_steady_gain(a: AugmentedSystem, p: FloatArray, steady_gain: FloatArray) -> int:
    """Textbook steps from the posterior ``p``, every sensor present, until the gain is within
    START_GAIN_CONVERGED of ``steady_gain``: P's recursion does not depend on the measurements,
    so it is run here, once."""
    limit = START_GAIN_CONVERGED * np.linalg.norm(steady_gain)
    # the recursion tends to the steady state, whose gain that is; the cap only bounds round-off
    cap = round(10.0 / a.dt)
    for step in range(1, cap):
        p = a.f @ p @ a.f.T + a.q
        gain, p = _corrected(p, a.h, a.h @ p @ a.h.T + a.r)
        if np.linalg.norm(gain - steady_gain) <= limit:
            return step
    return cap


def _corrected(prior: FloatArray, h: FloatArray, s: FloatArray) -> tuple[FloatArray, FloatArray]:
    """The Kalman gain P Hᵀ S⁻¹ of ``prior`` P (n, n), rows ``h`` (q, n) and innovation covariance
    ``s`` (q, q), and the posterior covariance it leaves (kept symmetric)."""
    gain: FloatArray = np.linalg.solve(s, h @ prior).T.astype(float, copy=False)
    posterior = prior - gain @ s @ gain.T
    return gain, 0.5 * (posterior + posterior.T)


class _ConstantGain:
    """The filter with a constant gain, as an LTI system of the inputs and measurements, and P
    carried exactly for that gain in blocks.

    Every sensor present: the steady-state (Riccati) gain, and P_ss its fixed point.  With
    sensors out, the steady-state gain of those left on every state but the missing sensors'
    biases: a bias no sensor sees walks without bound, which leaves the Riccati equation
    without a solution, and drives nothing else.  They take the time update only (no gain:
    with nothing to couple them to what is seen, their cross-covariance decays, so none is
    what the optimal gain tends to), and as they walk P has no fixed point.  A missing
    sensor's noise and DLPF states, unseen but stable, keep their optimal gain: what the
    sensor will read when it is back stays estimated from the others.  With every sensor
    out the gain is none: the time update, in blocks.
    """

    def __init__(self, a: AugmentedSystem, block: int, present: BoolArray):
        size, q = a.layout.size, len(a.h)
        self.present = present
        self.complete = bool(present.all())
        seen = np.setdiff1d(np.arange(size), a.layout.biases.start + np.flatnonzero(~present))
        gain = np.zeros((size, q))
        s = np.zeros((q, q))
        self.residual_to_innovation = np.zeros((q, q))
        self.innovation_weight = np.zeros((q, q))
        # indices, not the mask: mypy 2.5 types np.ix_ of an int and a bool array as no valid index
        rows, kept = np.ix_(present, present), np.ix_(seen, np.flatnonzero(present))
        if present.any():
            h, r = a.h[np.ix_(present, seen)], a.r[rows]
            prior = steady_prior(a.f[np.ix_(seen, seen)], h, a.q[np.ix_(seen, seen)], r)
            s[rows] = h @ prior @ h.T + r
            gain[kept] = np.linalg.solve(s[rows], h @ prior).T  # P H^T S^-1
            self.residual_to_innovation[rows] = s[rows] @ np.linalg.inv(r)
            self.innovation_weight[rows] = np.linalg.inv(s[rows])
            if self.complete:  # P_ss, and below the 1σ it gives: only a complete set of sensors has them
                self.posterior = prior - gain @ s @ gain.T
        self.innovation_variance = s
        # X+[k] = (I - L H)(F X+[k-1] + G0 u[k-1] + G1 u[k]) + L (m[k] - J u[k]), inputs w = [u, m]
        m = a.g0.shape[1]
        closed = np.eye(size) - gain @ a.h
        e0 = np.hstack([closed @ a.g0, np.zeros((size, q))])
        e1 = np.hstack([closed @ a.g1 - gain @ a.j, gain])
        # outputs: the estimates, then the posterior residual m - H X+ - J u (= R S^-1 times the innovation)
        c = np.vstack([a.outputs, -a.h, np.eye(size)[a.layout.biases]])
        d = np.vstack([np.hstack([a.output_inputs, np.zeros((a.outputs.shape[0], q))]),
                       np.hstack([-a.j, np.eye(q)]),
                       np.zeros((q, m + q))])
        self.gain = gain
        self.propagator = BlockPropagator(DiscreteSystem(a.dt, closed @ a.f, e0, e1, c, d), block)
        if self.complete:
            self.output_sigma = np.sqrt(np.maximum(_output_variance(a.outputs, self.posterior), 0.0))
        #: the estimates' sensitivity to the unbalance error (observe.unbalance), with the same gain
        self.sensitivity = BlockPropagator(sensitivity_system(a, gain, self.residual_to_innovation), block)
        # P+[k] = A P+[k-1] A^T + W under this gain (A the posterior's transition, W the Joseph
        # form's noise): every gain used carries P (the steady one after a start or a switch)
        self._carried = _CarryTables(a, closed @ a.f, closed @ a.q @ closed.T + gain @ a.r @ gain.T, block)

    def holds(self, p: FloatArray) -> bool:
        """Whether ``p`` is within ``CONVERGED`` of this steady-state posterior (Frobenius norms);
        never with sensors out, where P has no steady state."""
        return self.complete and bool(
            np.linalg.norm(p - self.posterior) <= CONVERGED * np.linalg.norm(self.posterior))

    def carry(self, p: FloatArray, count: int) -> tuple[FloatArray, FloatArray, FloatArray]:
        """P+ carried over ``count`` samples of this gain from ``p`` (n, n): each sample's output
        variances (count, o) and innovation variances (count, q), and P+ after."""
        tables = self._carried
        outputs, innovations = [], []
        for start in range(0, count, tables.block):
            k = min(tables.block, count - start)
            outputs.append(np.sum((tables.posterior_rows[:k] @ p) * tables.posterior_rows[:k], axis=2)
                           + tables.posterior_noise[:k])
            innovations.append(np.sum((tables.prior_rows[:k] @ p) * tables.prior_rows[:k], axis=2)
                               + tables.prior_noise[:k])
            p = tables.advance(p, k)
        return np.vstack(outputs), np.vstack(innovations), p


class _CarryTables:
    """What P+[i] = A^i P+[0] A^iᵀ + N_i needs over a block (N_i = sum over j < i of A^j W A^jᵀ):
    each sample's output and innovation rows and noise variances, and (A^i, N_i) for the whole
    block and for the powers of two below it, of which any shorter run is made:
    N_{a+b} = A^b N_a A^bᵀ + N_b.

    Twelve n × n matrices for blocks of 20 or 32: 5.7 MB per contact state and set of sensors
    present on the field config (n = 244), 0.24 MB on the lab one, where every A^i and N_i of
    a block of 32 took 31 and 1.3 MB; made with the gain (a contact state's steady one and the
    gain of none at once), not in a live node's tick.
    """

    def __init__(self, a: AugmentedSystem, transition: FloatArray, noise: FloatArray, block: int):
        self.block = block
        power, total = np.eye(len(transition)), np.zeros_like(transition)
        to_prior = a.h @ a.f
        prior_floor = np.diag(a.h @ a.q @ a.h.T + a.r)
        posterior_rows, posterior_noise, prior_rows, prior_noise = [], [], [], []
        self._steps: dict[int, tuple[FloatArray, FloatArray]] = {}
        for i in range(1, block + 1):
            # sample i of a block: its prior F P+[i-1] Fᵀ + Q, then P+[i]
            prior_rows.append(to_prior @ power)
            prior_noise.append(_output_variance(to_prior, total) + prior_floor)
            power, total = transition @ power, transition @ total @ transition.T + noise
            posterior_rows.append(a.outputs @ power)
            posterior_noise.append(_output_variance(a.outputs, total))
            if i == block or i & (i - 1) == 0:
                self._steps[i] = (power, total)
        self.posterior_rows, self.prior_rows = np.stack(posterior_rows), np.stack(prior_rows)  # (block, o | q, n)
        self.posterior_noise, self.prior_noise = np.stack(posterior_noise), np.stack(prior_noise)

    def advance(self, p: FloatArray, count: int) -> FloatArray:
        """P+ ``count`` (1..block) samples after ``p``: a whole block at once, a shorter run by its binary digits."""
        parts = [count] if count in self._steps else [1 << b for b in range(count.bit_length()) if count >> b & 1]
        for k in parts:
            power, total = self._steps[k]
            p = power @ p @ power.T + total
        return 0.5 * (p + p.T)


class ContactForceObserver:
    """Estimates the contact forces from the model's inputs and the sensors' vertical specific force.

    Feed it, per batch of grid samples, the samples of a :class:`VibrationModel` stepped open
    loop on the same commands (their input rows, rotor speeds and phases) and each sensor's
    vertical specific force (m/s², +g at rest; NaN where it has no sample).
    """

    _x: FloatArray  # X+ at time_s
    _p: FloatArray  # its covariance P+

    def __init__(
        self,
        model: VibrationModel,
        sensors: Sequence[ObservedSensor],
        noise: ObserverNoise = ObserverNoise(),
        dlpf_cfg: int | None = None,
        block: int = LONG_BATCH_BLOCK,
    ):
        self.sensors = tuple(sensors)
        self._structure = model.structure
        self.noise = noise
        self.dt = model.dt
        self._rotors = model.config.rotors
        self._unbalance = UnbalanceRegression(noise.unbalance_error, noise.unbalance_memory_s, model.dt)
        # each contact state's filter is made when first needed: a Riccati solution takes 0.01 s
        # on the lab config and 0.5 s on the field one, and most runs stay in one state
        self._filters = _Filters(lambda state: _ContactFilter(
            augmented_system(model, state, self.sensors, noise, dlpf_cfg), block, noise.initial_bias_mps2))
        held = self._filters[frozenset(model.structure.switches)]
        if held.steady is None or held.start is None:
            why = held.why_none(np.ones(len(self.sensors), dtype=bool)) or "no stationary start"
            raise HvtirError(f"observer: the robot held by both grippers has no steady-state filter ({why}): "
                             "are the sensors on the robot, and the noise figures (line_force_n, contact_force_n, "
                             "force_correlation_s) those of a robot?")
        #: P to start from where a state has none of its own (a robot flying free): the all-engaged one's
        self._fallback_start = held.start
        first = self._filters[model.engaged].system
        self.output_names = first.output_names
        self.layout = first.layout
        self.engaged = model.engaged
        self.reset_from(model)
        #: samples stepped as a time update only, per sensor (it had no measurement)
        self.missing = np.zeros(len(self.sensors), dtype=np.int64)

    # -- state ---------------------------------------------------------------------------
    @property
    def belief(self) -> tuple[FloatArray, FloatArray]:
        """(X, P) now: the augmented state's estimate and its covariance (copies; the unbalance error apart)."""
        return self._x.copy(), self._p.copy()

    def reset_from(self, model: VibrationModel, *, keep_biases: bool = False) -> None:
        """Start at the model's present state and time: no unmodelled force known, within what
        they hold in steady state (``_start_covariance``); biases unknown within the datasheet's
        tolerance, or with ``keep_biases`` as learned so far.

        A bias belongs to its chip, not to the clock: after a clock jump the same chips measure
        on, and starting them unknown again would have the filter relearn them for seconds, its
        estimates off by their error meanwhile.
        """
        biases = self.layout.biases
        learned = self._reported_biases() if keep_biases else None
        filt = self._filters[model.engaged]
        self._u = model.input_row
        self._rests = self._u[REST_INPUTS].copy()
        self._switched_from: AugmentedSystem | None = None  # the contact state before a switch, until its step
        model_filters = model.imu_filter_state
        filters = None if model_filters is None or filt.system.lowpass is None else model_filters[
            :, [model.imu_names.index(s.point) for s in self.sensors]]
        self._x = filt.system.initial_state(model.state, self._u, filters)
        # the unbalance error's second stage: no error known yet, but the robot has hovered with it
        speeds, phases = model.rotor_speeds_rads, model.rotor_phases_rad
        self._regressor = unbalance_regressor(self._rotors, speeds, phases)
        self._v = hover_sensitivity(filt.system, self._rotors, speeds, phases)
        self._unbalance.reset()
        self._p = (filt.start if filt.start is not None else self._fallback_start).copy()
        if learned is not None:
            self._x[biases], self._p[biases, biases] = learned
        self._steady = False  # until the biases are learned and P has settled (CONVERGED)
        #: the start's textbook steps not yet taken with sensors present: an outage meanwhile (a live
        #: start's warm-up is one) leaves P as wide as it found it, and must not end them at 50
        self._start_left = filt.start_steps
        self._textbook_left = self._textbook_steps_anew()
        self._presence = np.ones(len(self.sensors), dtype=bool)  # the sensors the textbook steps count for
        self.engaged = model.engaged
        # the grid counted in whole steps from the start, as the model counts it: a float time that
        # adds each batch's length drifted 3.4 samples off the grid in an hour at epoch times
        self._start_s, self._steps = model.time_s, 0

    def _reported_biases(self) -> tuple[FloatArray, FloatArray]:
        """The biases as reported (the first stage's, corrected for the unbalance error learned) and
        their covariance: what a restart keeps, since the unbalance stage starts again.  Keeping the
        first stage's alone moved a bias shown by 1e-3 m/s² at a restart (unbalance x1.3)."""
        biases = self.layout.biases
        to_beta = self._v[biases]  # (q, 2)
        return (self._x[biases] + to_beta @ self._unbalance.mean,
                self._p[biases, biases] + to_beta @ self._unbalance.covariance @ to_beta.T)

    @property
    def time_s(self) -> float:
        """The time (s) of the latest grid sample estimated, on the model's grid."""
        return self._start_s + self._steps * self.dt

    def set_contacts(self, engaged: frozenset[str]) -> None:
        """The contact state from the present sample on: X and P carry over; P converges to the new steady state.

        A contact engaging rests at the extension the estimate has there (its rest force,
        ``statespace.REST_INPUTS``), the observer's own: the model it is fed may step its inputs
        only, with no state to take one from.
        """
        engaged = frozenset(engaged)
        if engaged != self.engaged:
            self._switched_from = self._filters[self.engaged].system
            for switch in engaged - self.engaged:
                self._rests[RESTING_SWITCHES.index(switch)] = rest_force(
                    self._structure, switch, self._x[self.layout.plant])
            self._u = self._u.copy()
            self._u[REST_INPUTS] = self._rests  # the first-order hold starts from the present sample
            self.engaged = engaged
            self._steady = False
            self._textbook_left = self._textbook_steps_anew()

    # -- stepping ------------------------------------------------------------------------
    def update(self, samples: ModelSamples, measured_mps2: FloatArray,
               contact_runs: Sequence[tuple[int, frozenset[str]]] = ()) -> ObserverSamples:
        """Estimates at the next K grid samples from the model's samples there and measurements (K, q).

        ``contact_runs``: (samples, engaged contact switches) of each run in one contact state, in
        order (a live model's batch, ``StepBatch.contact_runs``); none: the present state throughout.
        """
        inputs = np.array(samples.inputs, dtype=float)  # its contacts' rest forces are the observer's own
        inputs[:, REST_INPUTS] = self._rests
        regressors = unbalance_regressor(self._rotors, samples.rotor_speed_rads, samples.rotor_phase_rad)
        measured = np.asarray(measured_mps2, dtype=float).reshape(len(inputs), len(self.sensors))
        present = np.isfinite(measured)
        self.missing += np.count_nonzero(~present, axis=0)
        times = self._start_s + (self._steps + np.arange(1, len(inputs) + 1, dtype=float)) * self.dt  # as the model
        switches: dict[int, frozenset[str]] = {}  # the first sample of each run -> its contact state
        start = 0
        for count, engaged in contact_runs:
            switches[start] = engaged
            start += count
        if contact_runs and start != len(inputs):
            raise HvtirError(f"observer: contact runs of {[c for c, _ in contact_runs]} samples for {len(inputs)}")
        parts, k = [], 0
        while k < len(inputs):
            if k in switches:
                self.set_contacts(switches[k])
                inputs[k:, REST_INPUTS] = self._rests
            limit = min([s for s in switches if s > k], default=len(inputs))
            filt = None
            outage = not present[k].any()
            if outage and self._switched_from is None:
                filt = self._time_update_only(present[k])
            elif (self._steady or self._textbook_left <= 0) and np.array_equal(present[k], self._presence):
                filt = self._filters[self.engaged].for_presence(present[k])
            if filt is not None:
                end = k + _leading_run(present[k:limit])
                parts.append(self._run_constant_gain(filt, inputs[k:end], regressors[k:end], measured[k:end]))
            else:
                # a switch in an outage: its first step by hand, with the chips' filters on the old
                # state's rows (_first_step_after_switch); the time update in blocks from the next on
                stop = k + 1 if outage else limit
                rows, count = self._run_textbook(inputs[k:stop], regressors[k:stop], measured[k:stop])
                parts.append(rows)
                end = k + count
            k = end
        self._steps += len(inputs)
        if not parts:
            q = len(self.sensors)
            empty = np.zeros((0, len(self.output_names)))
            beta = np.zeros((0, len(UNBALANCE_ERROR)))
            return ObserverSamples(times, self.output_names, empty, empty, self._sensor_names, np.zeros((0, q)),
                                   np.zeros((0, q)), np.zeros((0, q)), np.zeros((0, q)), beta, beta)
        outputs, sigma, innovation, nis, innovation_sigma, bias, beta, beta_sigma = (
            np.vstack(x) for x in zip(*parts))
        return ObserverSamples(times, self.output_names, outputs, sigma, self._sensor_names, innovation, nis,
                               innovation_sigma, bias, beta, beta_sigma)

    def _time_update_only(self, nothing: BoolArray) -> _ConstantGain | None:
        """The filter with no sensor present: the gain of none, in blocks.  With nothing to fuse the
        textbook filter is the time update, which that is exactly, so an outage of every sensor
        (a start's warm-up too) takes it from its first sample; the textbook steps start again
        when sensors are back.  Stepped by the textbook filter, a warm-up cost 50 samples at
        0.2 ms each on the lab config in a live node's first tick, while the bus readers waited.
        """
        if not np.array_equal(nothing, self._presence):
            self._steady, self._textbook_left, self._presence = False, self._textbook_steps_anew(), nothing
        return self._filters[self.engaged].for_presence(nothing)

    def _textbook_steps_anew(self) -> int:
        """Textbook steps at a switch or a change in the sensors present: TEXTBOOK_STEPS, or what the start has left."""
        return max(TEXTBOOK_STEPS, self._start_left)

    def _converged(self, steady: _ConstantGain | None) -> bool:
        """Whether P is within CONVERGED of ``steady``'s; if so it is set to it, and the filter is the LTI one."""
        if steady is None or not steady.holds(self._p):
            return False
        self._p = steady.posterior.copy()
        self._start_left = 0
        return True

    @property
    def _sensor_names(self) -> tuple[str, ...]:
        return tuple(s.name for s in self.sensors)

    def _run_constant_gain(self, filt: _ConstantGain, inputs: FloatArray, regressors: FloatArray,
                           measured: FloatArray) -> _Rows:
        """``filt``'s constant gain over a run of samples with its sensors present; P carried unless steady."""
        if self._steady:
            output_variance = filt.output_sigma[None, :] ** 2
            innovation_variance = np.diag(filt.innovation_variance)[None, :]
        else:
            output_variance, innovation_variance, self._p = filt.carry(self._p, len(inputs))
            self._steady = self._converged(filt)
        measured = np.where(filt.present, measured, 0.0)  # a missing sensor has no gain: any number will do
        w = np.hstack([np.vstack([self._u, inputs]), np.vstack([np.zeros(measured.shape[1]), measured])])
        y, self._x = filt.propagator.run(self._x, w)
        dy, self._v = run_sensitivity(filt.sensitivity, self._v, np.concatenate([self._regressor[None], regressors]))
        self._u, self._regressor = inputs[-1], regressors[-1]
        o, q = len(self.output_names), len(self.sensors)
        # first stage's innovations (the posterior residual's times S R^-1), and their sensitivity to beta
        first_innovation = y[:, o:o + q] @ filt.residual_to_innovation.T
        to_beta = dy[:, o:o + q]
        beta = self._unbalance.update(to_beta, filt.innovation_weight, first_innovation)
        innovation = first_innovation - times_beta(to_beta, beta.prior_mean)
        variance = innovation_variance + added_variance(to_beta, beta.prior_covariance)
        innovation[:, ~filt.present] = variance[:, ~filt.present] = np.nan
        sigma = np.sqrt(np.maximum(output_variance + added_variance(dy[:, :o], beta.covariance), 0.0))
        biases = y[:, o + q:] + times_beta(dy[:, o + q:], beta.mean)
        return (y[:, :o] + times_beta(dy[:, :o], beta.mean), sigma, innovation, innovation ** 2 / variance,
                np.sqrt(variance), biases, *_beta_columns(beta))

    def _run_textbook(self, inputs: FloatArray, regressors: FloatArray, measured: FloatArray) -> tuple[_Rows, int]:
        """The textbook predict/update over the leading samples that have the first one's sensors
        present, up to where P has converged or the textbook steps run out (where those sensors
        have a constant gain): their estimates, and how many samples that was.

        Only X, P and V are stepped sample by sample (:meth:`_textbook_steps`); the unbalance
        stage and the estimates follow for the whole run at once.  Everything stepped a sample
        at a time cost 0.59 ms a sample on the lab config, 0.16 ms so.
        """
        a = self._filters[self.engaged].system
        run = self._textbook_steps(inputs, regressors, measured)
        count, present = len(run.states), run.present
        weights = np.linalg.inv(run.covariances).astype(float, copy=False) if present.any() else run.covariances
        beta = self._unbalance.update(run.to_beta, weights, run.innovations)
        innovation = np.full((count, len(self.sensors)), np.nan)
        nis, innovation_sigma = innovation.copy(), innovation.copy()
        if present.any():
            innovation[:, present] = run.innovations - times_beta(run.to_beta, beta.prior_mean)
            variance = (np.diagonal(run.covariances, axis1=1, axis2=2)
                        + added_variance(run.to_beta, beta.prior_covariance))
            nis[:, present] = innovation[:, present] ** 2 / variance
            innovation_sigma[:, present] = np.sqrt(variance)
        # the estimates' sensitivity to beta: through the state and the outputs' feedthrough of rotor forces
        dy = (np.einsum("on,knc->koc", a.outputs, run.sensitivities)
              + np.einsum("or,krc->koc", a.output_inputs[:, ROTOR_INPUTS], regressors[:count]))
        outputs = run.states @ a.outputs.T + inputs[:count] @ a.output_inputs.T + times_beta(dy, beta.mean)
        sigma = np.sqrt(np.maximum(run.output_variance + added_variance(dy, beta.covariance), 0.0))
        biases = run.states[:, a.layout.biases] + times_beta(run.sensitivities[:, a.layout.biases], beta.mean)
        return (outputs, sigma, innovation, nis, innovation_sigma, biases, *_beta_columns(beta)), count

    def _first_step_after_switch(self, a: AugmentedSystem, drive: FloatArray, inputs: FloatArray) -> FloatArray:
        """F of the first step of a run (and its ``drive[0]`` set) where a contact switch precedes it.

        The chips' filters take in, over that step, what their sensors read at the sample before:
        the old contact state's acceleration, not the new one's.  With the new state's DLPF rows
        a noise-free model measuring itself gave innovations of 0.055 m/s² at hover and 3.0 hanging
        on the switch, and the contact force estimate 0.49 and 21 N off; in an outage of every
        sensor, up to 11 N off once they were back (the step is then taken here, alone).
        """
        old, self._switched_from = self._switched_from, None
        if old is None or a.lowpass is None:
            return a.f
        z = a.layout.filters
        f, g0 = a.f.copy(), a.g0.copy()
        f[z], g0[z] = old.f[z], old.g0[z]
        drive[0] = self._u @ g0.T + inputs[0] @ a.g1.T
        return f

    def _textbook_steps(self, inputs: FloatArray, regressors: FloatArray, measured: FloatArray) -> _TextbookRun:
        """X, P and V stepped over the run :meth:`_run_textbook` takes; they, the inputs, the
        steadiness and the textbook steps left are the observer's from the run's end on."""
        filt = self._filters[self.engaged]
        a, steady = filt.system, filt.steady
        present = np.isfinite(measured[0])
        count = _leading_run(np.isfinite(measured))
        everyone = bool(present.all())
        left = self._textbook_left if np.array_equal(present, self._presence) else self._textbook_steps_anew()
        h, j, r = a.h[present], a.j[present], a.r[np.ix_(present, present)]
        drive = np.vstack([self._u, inputs[:count - 1]]) @ a.g0.T + inputs[:count] @ a.g1.T
        # the prior's sensitivity to the unbalance error: beta enters as rotor forces R beta
        r_before = np.concatenate([self._regressor[None], regressors[:count - 1]])
        v_drive = (np.einsum("nr,krc->knc", a.g0[:, ROTOR_INPUTS], r_before)
                   + np.einsum("nr,krc->knc", a.g1[:, ROTOR_INPUTS], regressors[:count]))
        expected = inputs[:count] @ j.T
        to_beta_drive = np.einsum("qr,krc->kqc", j[:, ROTOR_INPUTS], regressors[:count])
        f_first = self._first_step_after_switch(a, drive, inputs)
        x, p, v = self._x, self._p, self._v
        q = int(present.sum())
        out = _TextbookRun(present, np.empty((count, len(x))), np.empty((count, len(x), 2)),
                           np.empty((count, len(self.output_names))), np.empty((count, q)),
                           np.empty((count, q, 2)), np.empty((count, q, q)))
        converged = False
        for i in range(count):
            f = f_first if i == 0 else a.f
            x, p, v = f @ x + drive[i], f @ p @ f.T + a.q, f @ v + v_drive[i]
            s = h @ p @ h.T + r
            out.to_beta[i] = h @ v + to_beta_drive[i]  # the first stage's innovation's sensitivity
            out.innovations[i] = measured[i, present] - h @ x - expected[i]
            out.covariances[i] = s
            if q:
                gain, p = _corrected(p, h, s)
                x, v = x + gain @ out.innovations[i], v - gain @ out.to_beta[i]
            out.states[i], out.sensitivities[i], out.output_variance[i] = x, v, _output_variance(a.outputs, p)
            left -= 1
            converged = left <= 0 and everyone and steady is not None and steady.holds(p)
            # past its textbook steps a set of sensors present takes its constant gain, if it has one
            if converged or (left == 0 and filt.for_presence(present) is not None):
                out = out.first(i + 1)
                break
        self._x, self._p, self._v = x, steady.posterior.copy() if converged and steady is not None else p, v
        count = len(out.states)
        self._u, self._regressor = inputs[count - 1], regressors[count - 1]
        self._steady, self._textbook_left, self._presence = converged, left, present
        if q:
            self._start_left = 0 if converged else max(0, self._start_left - count)
        return out


@dataclass(frozen=True)
class _TextbookRun:
    """The textbook filter over a run of K samples with the sensors ``present`` (q of them)."""

    present: BoolArray  # (sensors,)
    states: FloatArray  # (K, n) X+
    sensitivities: FloatArray  # (K, n, 2) V+
    output_variance: FloatArray  # (K, o) from P+
    innovations: FloatArray  # (K, q) the first stage's
    to_beta: FloatArray  # (K, q, 2) their sensitivity to beta
    covariances: FloatArray  # (K, q, q) their covariance S

    def first(self, count: int) -> _TextbookRun:
        return _TextbookRun(self.present, *(getattr(self, f)[:count] for f in (
            "states", "sensitivities", "output_variance", "innovations", "to_beta", "covariances")))


def _leading_run(present: BoolArray) -> int:
    """How many of the leading rows of ``present`` (K, q) have the first row's sensors present."""
    same = (present == present[0]).all(axis=1)
    return int(np.argmin(same)) if not same.all() else len(same)


def _beta_columns(beta: UnbalanceBelief) -> tuple[FloatArray, FloatArray]:
    """(K, 2) beta's estimate and 1σ after each sample."""
    return beta.mean, beta.sigma
