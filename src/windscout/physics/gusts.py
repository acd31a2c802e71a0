"""Dryden-like turbulence for the flight backends: seeded first-order filtered noise.

The Dryden model's longitudinal gust is white noise through H(s) = σ √(2τ) / (1 + τ s),
τ = L / V: a vehicle flying at airspeed V through frozen turbulence of length scale L sees
gusts correlated over L / V seconds. Sampled every `dt_s`, that filter is exactly the AR(1)
process g[k+1] = a g[k] + σ √(1 − a²) n[k], a = exp(−dt/τ), n ~ N(0, 1), started from its
stationary law g[0] ~ N(0, σ²) — so every sample has standard deviation σ, from the first.
Each axis is filtered independently (the lateral Dryden filter is second order; one order
is enough for energy checks and keeps σ exact).

`DrydenGusts` has rotorpy's wind interface, `update(t, position) -> (3,) m/s`, and the
`WindField` one of `windscout.physics.wind`, `velocity(positions_m, t_s) -> (n, 2)`. Its gusts
depend on time only (the vehicle's own path through the field is what L / V encodes). Axes'
standard deviations: horizontal `sigma_mps` = amplitude / √2 each, so the horizontal gust
vector's RMS magnitude equals the configured amplitude, as for `wind.GustWind`; vertical
`vertical_sigma_mps` (0 by default). rotorpy's own Dryden module imports torch and, with its
defaults, gives gusts near zero; this one is numpy and gives what is configured.

Samples are drawn in blocks from `np.random.default_rng(seed)` as time advances, so the same
seed gives the same gusts bit for bit whatever times are asked for. Between samples the gust
holds (a zero-order hold on the `dt_s` grid).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.signal import lfilter

_BLOCK = 4096  # samples drawn at a time


class DrydenGusts:
    """Seeded Dryden-like gusts around a mean wind (see the module text).

    mean_mps: (3,) mean wind, m/s (x east, y north, z up). amplitude_mps: RMS magnitude of the
    horizontal gust vector (each horizontal axis has σ = amplitude / √2). length_m: turbulence
    length scale L; airspeed_mps: the vehicle's airspeed V (τ = L / V, s). dt_s: sample period.
    """

    steady = False

    def __init__(self, mean_mps: np.ndarray, amplitude_mps: float, length_m: float,
                 airspeed_mps: float, seed: int = 0, dt_s: float = 0.01,
                 vertical_sigma_mps: float = 0.0) -> None:
        if not (amplitude_mps >= 0 and vertical_sigma_mps >= 0):
            raise ValueError("gust amplitudes must be >= 0 m/s")
        if not (length_m > 0 and airspeed_mps > 0 and dt_s > 0):
            raise ValueError("length_m, airspeed_mps and dt_s must be positive")
        self.mean_mps = np.asarray(mean_mps, float).reshape(3)
        self.sigma_mps = np.array([amplitude_mps / math.sqrt(2.0)] * 2 + [vertical_sigma_mps])
        self.time_constant_s = length_m / airspeed_mps
        self.dt_s = float(dt_s)
        self._a = math.exp(-self.dt_s / self.time_constant_s)
        self._rng = np.random.default_rng(seed)
        self._samples = np.empty((0, 3))
        self._state = self._rng.standard_normal(3)  # unit-variance stationary start

    def _extend(self, n: int) -> None:
        while len(self._samples) < n:
            noise = self._rng.standard_normal((_BLOCK, 3)) * math.sqrt(1.0 - self._a**2)
            # nxt[k] = g[k + 1] = a g[k] + noise[k], from g[0] = the carried state.
            nxt, _ = lfilter([1.0], [1.0, -self._a], noise, axis=0,
                             zi=(self._a * self._state)[None, :])
            block = np.vstack([self._state[None, :], nxt[:-1]])
            self._state = nxt[-1]
            self._samples = np.concatenate([self._samples, block])

    def gust(self, t_s: float) -> np.ndarray:
        """(3,) gust (m/s) at time `t_s` >= 0, without the mean."""
        k = max(int(round(t_s / self.dt_s)), 0)
        self._extend(k + 1)
        return self._samples[k] * self.sigma_mps

    def update(self, t: float, position: np.ndarray) -> np.ndarray:
        """rotorpy's interface: (3,) wind (m/s) at time t (s), any position."""
        return self.mean_mps + self.gust(t)

    def velocity(self, positions_m: np.ndarray, t_s: float = 0.0) -> np.ndarray:
        """windscout's interface: (n, 2) horizontal wind (m/s) at (n, 3) positions."""
        n = np.asarray(positions_m).reshape(-1, 3).shape[0]
        return np.broadcast_to(self.update(t_s, np.zeros(3))[:2], (n, 2)).copy()
