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

"""Fitting model parameters to landing bags: least squares, intervals, identifiability, validation.

Each fitted parameter is a scale factor on a numeric key of the model config (the keys
of ``model/offsets.py``: ``contact.stiffness``, ``rotors.unbalance_amplitude`` ...),
shared by every bag; the sensors' gains and biases are per bag and solved in closed form
(``identify.problem``).  ``scipy.optimize.least_squares`` (trust region reflective, the
factors bounded to [``LOWER``, ``UPPER``]) minimises the residuals in units of each
sensor's noise; its Jacobian is taken by forward differences, one model run per bag and
parameter, handed to ``mapper`` so that a fleet can run them in parallel.

The 95 % intervals come from the Jacobian at the optimum, ``s² (JᵀJ)⁻¹``, widened for the
residuals' correlation in time: samples at 1 kHz behind a 44 Hz filter are far from
independent, and treating them so would give intervals many times too narrow.  The
widening is the AR(1) variance factor (1 + ρ) / (1 − ρ) of the residuals' lag-one
autocorrelation ρ, an approximation that the report states.
"""
from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Protocol, TypeVar

import numpy as np
from scipy.optimize import least_squares
from scipy.stats import qmc

from hvtir_vibration.arrays import FloatArray, Floats
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.identify.problem import BagFit, BagProblem, bag_fit
from hvtir_vibration.model import ModelConfig
from hvtir_vibration.model.simulator import takes_grid_step
from hvtir_vibration.model.offsets import ModelOffset, apply_offsets

#: Bounds of every scale factor: a fit that wants more is told so by an estimate at the bound.
LOWER, UPPER = 0.1, 10.0
#: Relative step of the forward differences: small, since the model is deterministic to round-off and a
#: stiffness changed by 0.1 % shifts a 30 Hz mode by 11° over a 2 s window (the residual is sharply curved).
DIFF_STEP = 1e-6
#: Normal quantile of a two-sided 95 % interval.
Z95 = 1.959963984540054
#: |correlation| above which two estimates cannot be told apart.
MAX_CORRELATION = 0.95
#: Multi-start: scored start points span factors 1/SPREAD..SPREAD; the best LOCAL_STARTS are refined.
SPREAD = 2.0
MIN_STARTS = 8
LOCAL_STARTS = 3
#: Halvings of a factor bound the model narrows (of its log): 2^-30 of a decade, far below DIFF_STEP.
BOUND_BISECTIONS = 30

#: A mapped run's arguments (each one a part a cluster may send ahead), and what it returns.
Item = TypeVar("Item", bound=tuple[object, ...])
Result = TypeVar("Result")


class Mapper(Protocol):
    """``mapper(fn, items)``: ``[fn(item) for item in items]``, in order, possibly in parallel."""

    def __call__(self, fn: Callable[[Item], Result], items: Sequence[Item], /) -> list[Result]: ...


def sequential(fn: Callable[[Item], Result], items: Sequence[Item]) -> list[Result]:
    return [fn(item) for item in items]


def scaled(base: ModelConfig, keys: Sequence[str], factors: Floats) -> ModelConfig:
    """``base`` with each key multiplied by its factor, validated like a loaded config."""
    return apply_offsets(base, [ModelOffset(tuple(k.split(".")), True, float(f)) for k, f in zip(keys, factors)])


def factor_bounds(base: ModelConfig, keys: Sequence[str], dt_s: float) -> tuple[FloatArray, FloatArray]:
    """Each key's factor bounds: [LOWER, UPPER], narrowed, the other keys nominal, to where the
    model takes the grid step (``VibrationModel``: the unbalance turns at most
    MAX_UNBALANCE_TURN_RAD a step at hover).  A rotor key's start points reached a hover the
    model refuses (rotors.diameter down to 0.52: 655 rad/s), and the fit stopped there (a
    review's finding).  The hover speed is monotonic in each key, so the edge is bisected."""
    def accepts(key: str, factor: float) -> bool:
        try:
            return takes_grid_step(scaled(base, [key], [factor]), dt_s)
        except ConfigError:
            return False

    lower, upper = np.full(len(keys), LOWER), np.full(len(keys), UPPER)
    for j, key in enumerate(keys):
        for bounds, edge in ((lower, LOWER), (upper, UPPER)):
            if accepts(key, edge):
                continue
            inside, outside = 0.0, math.log(edge)  # in log factor: the nominal (1) is accepted
            for _ in range(BOUND_BISECTIONS):
                middle = 0.5 * (inside + outside)
                inside, outside = (middle, outside) if accepts(key, math.exp(middle)) else (inside, middle)
            # clear of the edge by more than a forward difference's step: at 1e-9 of it the Jacobian
            # stepped past it and the model refused the fit mid-way (a review's finding)
            clearance = 1.0 + 10.0 * DIFF_STEP * max(1.0, math.exp(-inside))
            bounds[j] = math.exp(inside) / clearance if edge > 1.0 else math.exp(inside) * clearance
    return lower, upper


def start_candidates(base: ModelConfig, keys: Sequence[str], bounds: tuple[FloatArray, FloatArray],
                     dt_s: float) -> list[FloatArray]:
    """:func:`start_points` within ``bounds``, less those the model refuses (the nominal first, kept).

    Each key's bounds hold with the others nominal: where two keys move the hover together
    (rotors.diameter and lift_coefficient), a corner of the box is still one the model refuses.
    """
    clipped = np.clip(start_points(len(keys)), *bounds)
    return [c for c in clipped if takes_grid_step(scaled(base, keys, c), dt_s)]


def checked_keys(base: ModelConfig, keys: Sequence[str]) -> tuple[str, ...]:
    """The keys, each a positive number of ``base`` (ConfigError naming the first that is not)."""
    if not keys:
        raise ConfigError("nothing to fit: name at least one model key, e.g. --fit contact.stiffness")
    if len(set(keys)) != len(keys):
        raise ConfigError(f"a key is named twice in {list(keys)}")
    for key in keys:
        value = _value(base, key)
        if isinstance(value, int):
            raise ConfigError(f"cannot fit {key}: it is a count ({value}), not a physical parameter")
        if not value > 0.0:
            raise ConfigError(f"cannot fit {key}: its nominal value is {value:g}; a scale factor needs one > 0")
    return tuple(keys)


def _value(config: object, key: str) -> float | int:
    scaled(config, [key], [1.0])  # type: ignore[arg-type]  # names the key if it is not a number of the config
    node = config
    for part in key.split("."):
        node = getattr(node, part)
    return node  # type: ignore[return-value]  # a float, or an int for a count


def _bag_fit(task: tuple[BagProblem, ModelConfig]) -> BagFit:
    return bag_fit(*task)


class _Residuals:
    """The stacked residuals of every bag as a function of the factors, each evaluation a batch of bag runs."""

    def __init__(self, problems: Sequence[BagProblem], base: ModelConfig, keys: Sequence[str], mapper: Mapper):
        self.problems, self.base, self.keys, self.mapper = list(problems), base, tuple(keys), mapper
        self.runs = 0
        self._last: tuple[FloatArray, list[BagFit]] | None = None

    def fits(self, factors_list: Sequence[FloatArray]) -> list[list[BagFit]]:
        """Every bag's fit under each factor vector: one mapped batch of len(factors_list) × bags runs."""
        configs = [scaled(self.base, self.keys, f) for f in factors_list]
        tasks = [(problem, config) for config in configs for problem in self.problems]
        self.runs += len(tasks)
        done = self.mapper(_bag_fit, tasks)
        n = len(self.problems)
        return [done[i * n:(i + 1) * n] for i in range(len(configs))]

    def __call__(self, factors: FloatArray) -> FloatArray:
        fits = self.fits([np.asarray(factors, dtype=float)])[0]
        self._last = (np.array(factors, dtype=float), fits)
        return _stacked(fits)

    def jacobian(self, factors: FloatArray) -> FloatArray:
        x = np.asarray(factors, dtype=float)
        steps = DIFF_STEP * np.maximum(np.abs(x), 1.0)
        base = self(x) if self._last is None or not np.array_equal(self._last[0], x) else _stacked(self._last[1])
        shifted = [x + np.eye(x.size)[j] * steps[j] for j in range(x.size)]
        columns = [(_stacked(fits) - base) / steps[j] for j, fits in enumerate(self.fits(shifted))]
        return np.column_stack(columns)


def _stacked(fits: Sequence[BagFit]) -> FloatArray:
    return np.concatenate([f.residual for f in fits])


@dataclass(frozen=True)
class Estimate:
    key: str
    nominal: float  # the key's value in the base config (SI unit of the key)
    factor: float  # fitted / nominal
    factor_stderr: float  # 1 σ of the factor (nan: not determined at all)
    identifiable: bool
    why_not: str = ""  # when not identifiable

    @property
    def value(self) -> float:
        return self.nominal * self.factor

    @property
    def interval95(self) -> tuple[float, float]:
        """95 % interval of the fitted value (SI unit of the key)."""
        half = Z95 * self.factor_stderr
        return self.nominal * (self.factor - half), self.nominal * (self.factor + half)


@dataclass(frozen=True)
class FitResult:
    keys: tuple[str, ...]
    estimates: tuple[Estimate, ...]
    correlation: FloatArray  # (P, P) of the estimates
    nominal: tuple[BagFit, ...]  # every bag's residuals with the base config
    fitted: tuple[BagFit, ...]  # ... and with the fitted one
    config: ModelConfig  # the fitted config
    residual_correlation: float  # ρ, the residuals' lag-one autocorrelation
    variance_factor: float  # (1 + ρ) / (1 − ρ), by which the covariance was widened
    model_runs: int
    converged: bool
    message: str  # the optimiser's
    local_fits: int  # least-squares runs from the best start points

    @property
    def cost_nominal(self) -> float:
        return _rms(self.nominal)

    @property
    def cost_fitted(self) -> float:
        return _rms(self.fitted)


def _rms(fits: Sequence[BagFit]) -> float:
    return float(np.sqrt(np.mean(_stacked(fits) ** 2)))


def start_points(count: int, seed: int = 0) -> FloatArray:
    """The nominal point and a Latin hypercube of factors in [1/``SPREAD``, ``SPREAD``] (log-uniform), seeded."""
    design = qmc.LatinHypercube(d=count, seed=seed).random(max(MIN_STARTS, 4 * count))
    return np.vstack([np.ones(count), SPREAD ** (2.0 * design - 1.0)])


def fit(problems: Sequence[BagProblem], base: ModelConfig, keys: Sequence[str], mapper: Mapper = sequential,
        start: Sequence[float] | None = None, max_iterations: int = 30) -> FitResult:
    """The factors on ``keys`` that best explain every bag jointly.

    The residual is a wavy function of a stiffness (it moves a mode's phase), with local
    minima: from the nominal point alone, a synthetic landing whose line was 20 % softer
    fitted to 9 % softer and 65 % more unbalance.  So, unless ``start`` is given, every
    point of :func:`start_points` is scored (one mapped batch) and the ``LOCAL_STARTS``
    best are each refined; the lowest wins.
    """
    keys = checked_keys(base, keys)
    dt_s = problems[0].settings.dt_s  # the bags share their settings
    lower, upper = factor_bounds(base, keys, dt_s)
    residuals = _Residuals(problems, base, keys, mapper)
    if start is None:
        candidates = start_candidates(base, keys, (lower, upper), dt_s)
        scored = residuals.fits(candidates)
        nominal = scored[0]  # the first start point is the nominal one
        scores = [float(np.sum(_stacked(f) ** 2)) for f in scored]
        starts = [candidates[i] for i in np.argsort(scores)[:LOCAL_STARTS]]
    else:
        nominal = residuals.fits([np.ones(len(keys))])[0]
        starts = [np.clip(np.asarray(start, dtype=float), lower, upper)]
    solutions = [least_squares(residuals, x0, jac=residuals.jacobian, bounds=(lower, upper), method="trf",
                               x_scale="jac", max_nfev=max_iterations) for x0 in starts]
    solution = min(solutions, key=lambda s: s.cost)
    factors = solution.x
    fitted = residuals.fits([factors])[0]
    r = _stacked(fitted)
    rho = _lag_one_correlation(fitted)
    inflation = (1.0 + rho) / (1.0 - rho)
    nuisance_count = sum(len(p.pairs) * len(p.nuisances) for p in problems)
    dof = max(r.size - len(keys) - nuisance_count, 1)
    covariance = float(r @ r) / dof * inflation * np.linalg.pinv(solution.jac.T @ solution.jac)
    stderr = np.sqrt(np.clip(np.diag(covariance), 0.0, None))
    with np.errstate(invalid="ignore", divide="ignore"):
        correlation = covariance / np.outer(stderr, stderr)
    converged = bool(solution.success)
    estimates = tuple(_estimate(key, _value(base, key), factors, stderr, correlation, keys, j, solution.jac, converged,
                                (float(lower[j]), float(upper[j]))) for j, key in enumerate(keys))
    return FitResult(keys, estimates, correlation, tuple(nominal), tuple(fitted), scaled(base, keys, factors),
                     rho, inflation, residuals.runs, converged, str(solution.message), len(starts))


def _lag_one_correlation(fits: Sequence[BagFit]) -> float:
    """Pooled lag-one autocorrelation of every sensor's residual, kept below 1."""
    num = den = 0.0
    for bag in fits:
        for pair in bag.pairs:
            e = pair.residual - pair.residual.mean()
            num += float(e[1:] @ e[:-1])
            den += float(e @ e)
    rho = num / den if den > 0.0 else 0.0
    return float(min(max(rho, 0.0), 0.999))


def _estimate(key: str, nominal: float, factors: FloatArray, stderr: FloatArray, correlation: FloatArray,
              keys: Sequence[str], j: int, jac: FloatArray, converged: bool, bounds: tuple[float, float]) -> Estimate:
    reasons = [] if converged else ["the optimiser did not converge"]
    if not np.any(jac[:, j]):
        reasons.append("the residuals do not depend on it")
    elif 2.0 * Z95 * stderr[j] > abs(factors[j]):
        reasons.append(f"its 95 % interval is wider than its value (factor {factors[j]:.3g} ± {Z95 * stderr[j]:.2g})")
    for k, other in enumerate(keys):
        if k != j and abs(correlation[j, k]) > MAX_CORRELATION:
            reasons.append(f"correlation {correlation[j, k]:+.3f} with {other}")
    if any(math.isclose(factors[j], bound, rel_tol=1e-3) for bound in bounds):
        reasons.append(f"the fit ran to the bound of its factor ({factors[j]:g})")
    stderr_j = float(stderr[j]) if np.any(jac[:, j]) else math.nan
    return Estimate(key, nominal, float(factors[j]), stderr_j, not reasons, "; ".join(reasons))


@dataclass(frozen=True)
class HeldOut:
    """One bag left out of the fit, then scored with the nominal and the others' fitted config."""

    bag: str
    rms_nominal: float  # residual RMS, in units of the sensors' noise
    rms_fitted: float


def leave_one_bag_out(problems: Sequence[BagProblem], base: ModelConfig, keys: Sequence[str],
                      joint: FitResult, mapper: Mapper = sequential, max_iterations: int = 30) -> tuple[HeldOut, ...]:
    """Each bag scored by a fit of the others (started from the joint fit); () with fewer than two bags."""
    if len(problems) < 2:
        return ()
    held = []
    for index, problem in enumerate(problems):
        others = [p for i, p in enumerate(problems) if i != index]
        partial = fit(others, base, keys, mapper, start=[e.factor for e in joint.estimates],
                      max_iterations=max_iterations)
        fitted = _bag_fit((problem, partial.config))
        held.append(HeldOut(problem.name, _rms([joint.nominal[index]]), _rms([fitted])))
    return tuple(held)
