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

"""One landing bag as a least-squares problem: weighted time-domain residuals of a model config.

The measurement is put through replay's own chain once (pairing, the bag's mountings,
the still-interval bias, the landing window, the low-pass); each evaluation runs the
model of a config over the bag's commands (``replay.run.predict``) and compares it on
the measured stamps, with the lag replay found for the nominal model held fixed, so that
the residual is a smooth function of the parameters.

Each sensor's gain and bias can be nuisance parameters: for a given prediction they are
solved in closed form (variable projection, Golub and Pereyra), so the optimiser only
sees the model's parameters and their covariance is the one marginal over the nuisances.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hvtir_vibration.arrays import BoolArray, FloatArray
from hvtir_vibration.compare import PairMetrics, Series, interpolate, low_pass, predicted_vibration
from hvtir_vibration.compare.series import sample_spacing_s, window_mask
from hvtir_vibration.dlpf import dlpf_setting
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model import ModelConfig, ModelSamples
from hvtir_vibration.mpu6050.ranges import STANDARD_GRAVITY_MPS2
from hvtir_vibration.mpu6050.sensor_model import SensorModel
from hvtir_vibration.replay.errors import ReplayError
from hvtir_vibration.replay.run import Landing, compare_landing, predict
from hvtir_vibration.replay.settings import ReplaySettings

#: The nuisance parameters each sensor may have, in the order of the design matrix's columns.
NUISANCES = ("gain", "bias")

#: Equivalent noise bandwidth of the DLPF stand-in (second-order Butterworth) over its -3 dB bandwidth: π / (2√2).
BUTTERWORTH2_NOISE_BANDWIDTH = math.pi / (2.0 * math.sqrt(2.0))


def accel_noise_mps2(dlpf_cfg: int | None, sample_rate_hz: float,
                     density_g_rthz: float = SensorModel().accel_noise_density_g_rthz) -> float:
    """1 σ of an MPU6050's accelerometer noise per sample: the datasheet density over the DLPF's noise bandwidth.

    This is the residual's unit: a model that explains a landing down to the sensor's noise
    leaves residuals of RMS 1.  (The spread in the still interval is no measure of it: the
    hovering rotors shake the robot there.)
    """
    bandwidth = (sample_rate_hz / 2.0 if dlpf_cfg is None
                 else BUTTERWORTH2_NOISE_BANDWIDTH * dlpf_setting(dlpf_cfg).accel_bandwidth_hz)
    return density_g_rthz * STANDARD_GRAVITY_MPS2 * math.sqrt(bandwidth)


@dataclass(frozen=True)
class PairData:
    """One sensor's measurement on its compared samples, as replay compares it."""

    sensor: str
    point: str
    stamp_s: FloatArray  # (K,) s after the first command, the whole record (the low-pass runs over it)
    measured: FloatArray  # (K,) m/s², vertical vibration, still bias removed, low-passed as replay does
    in_window: BoolArray  # (K,) bool: the compared samples
    lag_s: float  # held at the nominal comparison's
    noise_mps2: float  # the residual's unit (accel_noise_mps2)


@dataclass(frozen=True)
class BagProblem:
    """A landing, its measured pairs, and how they are compared."""

    landing: Landing
    pairs: tuple[PairData, ...]
    settings: ReplaySettings
    gravity_mps2: float
    nuisances: tuple[str, ...]
    nominal_metrics: dict[str, PairMetrics]  # sensor -> replay's metrics with the nominal config

    @property
    def name(self) -> str:
        return self.landing.bag.name


def bag_problem(landing: Landing, nominal: ModelConfig, settings: ReplaySettings,
                nuisances: tuple[str, ...] = NUISANCES) -> BagProblem:
    """The landing's pairs as replay compares them with ``nominal`` (whose lags are then held)."""
    unknown = set(nuisances) - set(NUISANCES)
    if unknown:
        raise ConfigError(f"unknown nuisance parameters {sorted(unknown)}: choose from {list(NUISANCES)}")
    compared = compare_landing(landing, predict(landing, nominal, settings).samples, nominal, settings)
    if compared.failures:  # fitted on the others, the fit and its reports would leave it out unsaid
        raise ReplayError(f"identify: {landing.bag}: " + "; ".join(f.reason for f in compared.failures)
                          + ": leave the sensor out of the replay settings' pairs (--settings), or the bag out")
    pairs = []
    for result in compared.pairs:
        t, measured = result.measured.stamp_s, result.measured.values
        if settings.lowpass_hz is not None:
            measured = low_pass(t, measured, settings.lowpass_hz)
        noise = accel_noise_mps2(settings.dlpf_cfg, 1.0 / sample_spacing_s(t))
        pairs.append(PairData(result.pair.sensor, result.pair.point, t, measured,
                              window_mask(t, compared.windows.window_s), result.metrics.lag_s, noise))
    return BagProblem(landing, tuple(pairs), settings, nominal.gravity, tuple(n for n in NUISANCES if n in nuisances),
                      {result.pair.sensor: result.metrics for result in compared.pairs})


@dataclass(frozen=True)
class PairFit:
    """One sensor's residual under one config: nuisances solved, in units of the sensor's noise."""

    sensor: str
    stamp_s: FloatArray  # (M,) the compared samples' times
    measured: FloatArray  # (M,) m/s²
    predicted: FloatArray  # (M,) m/s², gain * prediction + bias
    gain: float
    bias_mps2: float
    noise_mps2: float  # the residual's unit

    @property
    def residual(self) -> FloatArray:
        """(M,) (measured - predicted) / noise."""
        return (self.measured - self.predicted) / self.noise_mps2

    @property
    def rms(self) -> float:
        return float(np.sqrt(np.mean(self.residual ** 2))) if self.residual.size else math.nan


@dataclass(frozen=True)
class BagFit:
    """A bag's residuals under one config."""

    bag: str
    pairs: tuple[PairFit, ...]

    @property
    def residual(self) -> FloatArray:
        return np.concatenate([p.residual for p in self.pairs])


def pair_fit(pair: PairData, prediction: ModelSamples, problem: BagProblem) -> PairFit:
    """The pair's residual against ``prediction``, as replay aligns it (held lag, low-pass, window)."""
    predicted = Series(prediction.time_s, predicted_vibration(prediction.specific_force(pair.point),
                                                              problem.gravity_mps2))
    p = interpolate(predicted.stamp_s + pair.lag_s, predicted.values, pair.stamp_s)
    if problem.settings.lowpass_hz is not None:
        p = low_pass(pair.stamp_s, p, problem.settings.lowpass_hz)
    keep = pair.in_window & np.isfinite(p) & np.isfinite(pair.measured)
    p, m = p[keep], pair.measured[keep]
    columns = {"gain": p, "bias": np.ones_like(p)}
    gain, bias = 1.0, 0.0
    if problem.nuisances:
        design = np.column_stack([columns[n] for n in problem.nuisances])
        solved = dict(zip(problem.nuisances, np.linalg.lstsq(design, m, rcond=None)[0]))
        gain, bias = float(solved.get("gain", 1.0)), float(solved.get("bias", 0.0))
    return PairFit(pair.sensor, pair.stamp_s[keep], m, gain * p + bias, gain, bias, pair.noise_mps2)


def bag_fit(problem: BagProblem, config: ModelConfig) -> BagFit:
    """Every pair's residual under ``config`` (one model run over the bag)."""
    prediction = predict(problem.landing, config, problem.settings).samples
    return BagFit(problem.name, tuple(pair_fit(pair, prediction, problem) for pair in problem.pairs))
