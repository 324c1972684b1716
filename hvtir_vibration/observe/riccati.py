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

"""The Kalman filter's steady-state prior covariance, by doubling, refined by one Newton step.

P = F P Fᵀ − F P Hᵀ (H P Hᵀ + R)⁻¹ H P Fᵀ + Q, the discrete algebraic Riccati equation of
x[k+1] = F x[k] + w, m[k] = H x[k] + v.  The structure-preserving doubling algorithm (Chu,
Fan, Lin and Wang 2004) takes the Riccati recursion 2^k steps at a time,

    W = I + G Hk,  A' = A W⁻¹ A,  G' = G + A W⁻¹ G Aᵀ,  Hk' = Hk + Aᵀ Hk W⁻¹ A,

from A = Fᵀ, G = Hᵀ R⁻¹ H and Hk = Q: Hk tends to P quadratically (the error as the closed
loop's spectral radius to the power 2^k), so the slowest mode, a bias walk of time constant
seconds at 1 kHz, takes some 20 iterations.  One Newton step (Hewer's) then solves
P = Ac P Acᵀ + K R Kᵀ + Q for the closed loop Ac = F − K H of P's gain K, a Stein equation,
by Smith's doubling (X += B X Bᵀ, B = B²): it takes the relative residual from 1e-8 to
1e-10 on the lab config, from 1e-6 to 2e-8 on the field one.

Why not ``scipy.linalg.solve_discrete_are``: its QZ decomposition holds the interpreter for
the whole solve (2.3 s on the field config), so in a node it stopped every other thread, the
bus readers among them, whose FIFOs overflow after 170 ms; every step here is a numpy
product or solve, which lets the other threads run (a busy thread beside a solve went at
most 9-19 ms without the interpreter, against 0.8-1.1 s beside scipy's).  It is faster
as well (0.011 against 0.030 s on the lab config, 0.54 against 2.7 s on the field one;
2026-12-18's VM), and within 2e-10 (lab) and 5e-7 (field) of scipy's solution.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg

from hvtir_vibration.arrays import FloatArray

#: Doubling stops once an iteration moves P by less than this share of it (Frobenius norms) ...
TOLERANCE = 1e-13
#: ... or gives up after 2^40 steps of the recursion (35 years at 1 kHz): no steady state.
MAX_ITERATIONS = 40


def steady_prior(f: FloatArray, h: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """P (n, n) of ``f`` (n, n), ``h`` (p, n), ``q`` (n, n) and ``r`` (p, p), as above: the
    stabilising solution, its closed loop checked.

    Raises ``np.linalg.LinAlgError`` where there is none: a mode that is neither observed nor
    stable (a random walk no measurement sees) has no steady state.  Where doubling does not
    settle in floating point, or settles on a P whose gain does not stabilise (line forces of
    20-100 N, or an unfiltered chip, left its moves wandering at 1e-9 to 1e-2 of P; 1e4 N gave a
    P of 5e273 and a closed loop of spectral radius 1.0018, a review's figures), scipy's solver
    takes over: it holds the interpreter for its solve (0.03 s on the lab config, 2.7 s on the
    field one), but those are noise figures doubling cannot serve.
    """
    with np.errstate(over="ignore", invalid="ignore"):  # an overflow is a P found not finite, below
        try:
            p = _doubled(f, h, q, r)
        except np.linalg.LinAlgError:
            p = None
        if p is not None:
            p = _newton_step(p, f, h, q, r)  # its Stein equation raises where the closed loop is not stable
            if _stabilising(p, f, h, r):
                return p
    unsolved = np.linalg.LinAlgError("no steady state: neither doubling nor scipy's solver finds a stabilising "
                                     "solution of the Riccati equation (none, or too ill-conditioned)")
    if not _detectable(f, h):  # no solution to look for: scipy's solver held the interpreter 1.3 s for none
        raise np.linalg.LinAlgError("no steady state: a mode that is neither stable nor observed (the height of a "
                                    "robot flying free, or the bias of a sensor out)")
    try:
        p = np.asarray(scipy.linalg.solve_discrete_are(f.T, h.T, q, r), dtype=float)
    except (ValueError, np.linalg.LinAlgError):  # its reordering gives up on an ill-conditioned pair
        raise unsolved from None
    if not _stabilising(p, f, h, r):
        raise unsolved
    return p


#: A mode this close to the unit circle or outside it counts as not stable (a time constant of
#: 30 years at 1 kHz; the lab robot's roll pendulum, damped only through its couplings, is at
#: 2e-10), and one whose output is this small a share of its shape as not observed (Hautus' test).
_MARGINAL = 1e-12
_UNSEEN = 1e-9


def _detectable(f: FloatArray, h: FloatArray) -> bool:
    """Whether every mode of ``f`` that is not stable shows in ``h`` (Hautus): without, a
    stabilising Riccati solution cannot exist.  Asked only where doubling found none: LAPACK's
    eigensolver, like scipy's, holds the interpreter while it runs."""
    values, vectors = np.linalg.eig(f)
    scale = np.linalg.norm(h, 2)
    for k in np.flatnonzero(np.abs(values) >= 1.0 - _MARGINAL):
        shape = vectors[:, k]
        if np.linalg.norm(h @ shape) <= _UNSEEN * scale * np.linalg.norm(shape):
            return False
    return True


def _stabilising(p: FloatArray, f: FloatArray, h: FloatArray, r: FloatArray) -> bool:
    """Whether ``p`` is finite and its gain's closed loop F − K H is stable, clear of the unit circle:
    a mode no sensor sees and nothing damps (a robot flying free) stays on it, to round-off either side."""
    if not np.all(np.isfinite(p)):
        return False
    gain = _predictor_gain(p, f, h, r)
    return bool(np.max(np.abs(np.linalg.eigvals(f - gain @ h))) < 1.0 - _MARGINAL)


def _doubled(f: FloatArray, h: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """P by doubling alone; ``np.linalg.LinAlgError`` where it does not settle."""
    eye = np.eye(f.shape[0])
    a, g, p = f.T.copy(), h.T @ np.linalg.solve(r, h), q.copy()
    for _ in range(MAX_ITERATIONS):
        w = eye + g @ p
        wa, wg = np.linalg.solve(w, a), np.linalg.solve(w, g)
        g, moved = g + a @ wg @ a.T, a.T @ p @ wa
        p, a = p + moved, a @ wa
        g, p = 0.5 * (g + g.T), 0.5 * (p + p.T)
        if not np.all(np.isfinite(p)):
            break
        if np.linalg.norm(moved) <= TOLERANCE * np.linalg.norm(p):
            return p
    raise np.linalg.LinAlgError("the Riccati recursion has no steady state (doubling did not settle)")


def _predictor_gain(p: FloatArray, f: FloatArray, h: FloatArray, r: FloatArray) -> FloatArray:
    """F P Hᵀ (H P Hᵀ + R)⁻¹, the gain of the prior ``p`` whose closed loop is F − K H."""
    gain: FloatArray = f @ np.linalg.solve(h @ p @ h.T + r, h @ p).T
    return gain


def _newton_step(p: FloatArray, f: FloatArray, h: FloatArray, q: FloatArray, r: FloatArray) -> FloatArray:
    """P = Ac P Acᵀ + K R Kᵀ + Q for the closed loop of ``p``'s gain."""
    gain = _predictor_gain(p, f, h, r)
    closed = f - gain @ h
    return stein(closed, gain @ r @ gain.T + q)


def stein(transition: FloatArray, noise: FloatArray) -> FloatArray:
    """X = A X Aᵀ + W for a stable A = ``transition`` (n, n) and W = ``noise`` (n, n), by Smith's
    doubling (X += B X Bᵀ, B = B²): the stationary covariance of x[k+1] = A x[k] + w, w ~ W.

    Raises ``np.linalg.LinAlgError`` where it does not settle: A has a mode that is not stable.
    """
    x, power = noise.copy(), transition.copy()
    for _ in range(MAX_ITERATIONS):
        moved = power @ x @ power.T
        x, power = x + moved, power @ power
        if not np.all(np.isfinite(x)):
            break
        if np.linalg.norm(moved) <= TOLERANCE * np.linalg.norm(x):
            return 0.5 * (x + x.T)
    raise np.linalg.LinAlgError("no stationary covariance: a mode is not stable (Smith's doubling did not settle)")
