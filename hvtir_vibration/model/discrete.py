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

"""Exact discretisation of a continuous system and fast multi-step propagation.

The input is taken as linear between grid samples (first-order hold), which makes the
step exact for the piecewise-linear input the grid carries:

    x[k+1] = Phi x[k] + E0 u[k] + E1 u[k+1],   y[k] = C x[k] + D u[k]

``BlockPropagator`` advances N samples at a time with precomputed block matrices, so a
long run costs a few large matrix products instead of one small product per sample.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.linalg import expm

from hvtir_vibration.arrays import FloatArray
from hvtir_vibration.errors import ConfigError
from hvtir_vibration.model.statespace import ContinuousSystem


@dataclass(frozen=True)
class DiscreteSystem:
    dt: float  # s
    phi: FloatArray = field(repr=False)  # (s, s)
    e0: FloatArray = field(repr=False)  # (s, m)
    e1: FloatArray = field(repr=False)  # (s, m)
    c: FloatArray = field(repr=False)  # (p, s)
    d: FloatArray = field(repr=False)  # (p, m)

    def step(self, x: FloatArray, u_now: FloatArray, u_next: FloatArray) -> FloatArray:
        return self.phi @ x + self.e0 @ u_now + self.e1 @ u_next

    def output(self, x: FloatArray, u: FloatArray) -> FloatArray:
        return self.c @ x + self.d @ u


def discretise(system: ContinuousSystem, dt: float) -> DiscreteSystem:
    """First-order-hold discretisation by one matrix exponential (Van Loan's block form)."""
    if not dt > 0:
        raise ValueError(f"dt must be positive, got {dt}")
    s, m = system.b.shape
    block = np.zeros((s + 2 * m, s + 2 * m))
    block[:s, :s] = system.a * dt
    block[:s, s:s + m] = system.b * dt
    block[s:s + m, s + m:] = np.eye(m)
    with np.errstate(all="ignore"):  # judged below, once
        exp = expm(block)
    if not np.all(np.isfinite(exp)):
        # else the model's samples were NaN, and the comparison blamed the signals
        # ("a constant or all-nan signal") for a config out of any physical range
        rate = float(np.max(np.abs(system.a)))
        raise ConfigError(f"the model cannot be stepped at dt = {dt:g} s: its matrix exponential is not finite "
                          f"(rates up to {rate:.3g} 1/s): a mass near 0, or a stiffness or damping near infinity, "
                          "in the config?")
    phi = exp[:s, :s]
    gamma0 = exp[:s, s:s + m]  # response to a held input
    gamma1 = exp[:s, s + m:]  # response to an input ramping by one unit over the step
    return DiscreteSystem(dt, phi, gamma0 - gamma1, gamma1, system.c, system.d)


class BlockPropagator:
    """Advance a ``DiscreteSystem`` over many samples, ``block`` samples per product.

    For one block from x[0] with inputs u[0..N]:
    x[N] = Phi^N x[0] + S u_blk and y[1..N] = O x[0] + T u_blk, with u_blk the N+1 stacked
    inputs; blocks are chained through x and their outputs computed all at once.
    """

    def __init__(self, system: DiscreteSystem, block: int = 64):
        if block < 1:
            raise ValueError("block length must be at least 1")
        self.system = system
        self.block = block
        s, m = system.e0.shape
        p = system.c.shape[0]
        n = block
        powers = [np.eye(s)]
        for _ in range(n):
            powers.append(system.phi @ powers[-1])
        h = [pw @ system.e0 for pw in powers]  # Phi^i E0
        f = [pw @ system.e1 for pw in powers]  # Phi^i E1
        self.phi_block = powers[n]
        self.state_gain = np.hstack([self._input_gain(h, f, n, j) for j in range(n + 1)])
        self.observe = np.vstack([system.c @ powers[k] for k in range(1, n + 1)])
        toeplitz = np.zeros((n * p, (n + 1) * m))
        for k in range(1, n + 1):
            for j in range(k + 1):
                gain = system.c @ self._input_gain(h, f, k, j)
                if j == k:
                    gain = gain + system.d
                toeplitz[(k - 1) * p:k * p, j * m:(j + 1) * m] = gain
        self.toeplitz = toeplitz

    @staticmethod
    def _input_gain(h: list[FloatArray], f: list[FloatArray], k: int, j: int) -> FloatArray:
        """d x[k] / d u[j]: E0 from step j (if j < k) and E1 from step j - 1 (if j >= 1)."""
        gain = np.zeros_like(h[0])
        if j <= k - 1:
            gain = gain + h[k - 1 - j]
        if 1 <= j <= k:
            gain = gain + f[k - j]
        return gain

    def run(self, x0: FloatArray, inputs: FloatArray) -> tuple[FloatArray, FloatArray]:
        """Outputs y[1..K] (K, p) and x[K] from x[0] and inputs u[0..K] of shape (K+1, m)."""
        sys = self.system
        total = inputs.shape[0] - 1
        blocks, rest = divmod(total, self.block)
        outputs = np.empty((total, sys.c.shape[0]))
        x = x0
        if blocks:
            n = self.block
            starts = np.arange(blocks) * n
            stacked = inputs[starts[:, None] + np.arange(n + 1)[None, :]].reshape(blocks, -1)
            driven = stacked @ self.state_gain.T  # (blocks, s)
            x_starts = np.empty((blocks, x0.shape[0]))
            for b in range(blocks):
                x_starts[b] = x
                x = self.phi_block @ x + driven[b]
            y = x_starts @ self.observe.T + stacked @ self.toeplitz.T
            outputs[: blocks * n] = y.reshape(blocks * n, -1)
        done = blocks * self.block
        if done < total:  # the rest, step by step; their outputs in one product
            driven = inputs[done:total] @ sys.e0.T + inputs[done + 1:total + 1] @ sys.e1.T
            states = np.empty((total - done, x0.shape[0]))
            for k, drive in enumerate(driven):
                x = sys.phi @ x + drive
                states[k] = x
            outputs[done:] = states @ sys.c.T + inputs[done + 1:total + 1] @ sys.d.T
        return outputs, x
