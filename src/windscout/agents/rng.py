"""One tiny explicit random generator, written twice: in Python and in numba.

The reference trainer (Python, driving the Gymnasium environment) and the compiled trainer
(numba, over tables) must draw the same numbers in the same order, so that one seed gives one
Q-table bit for bit. numpy's `Generator` is not available inside numba with identical
streams, so both paths use SplitMix64 (Steele, Lea & Flood 2014; the seeding generator of
xoshiro): a 64-bit state advanced by a constant, mixed by two multiply-xorshift rounds. A
uniform float in [0, 1) takes the top 53 bits, which is exact in float64 on both paths.

The state is one unsigned 64-bit integer; it is saved with the agent so training resumes
mid-stream.
"""

from __future__ import annotations

import numpy as np
from numba import njit, uint64

MASK64 = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
TWO_POW_M53 = 1.0 / 9007199254740992.0  # 2**-53


def mix64(z: int) -> int:
    """SplitMix64's output function of a 64-bit integer."""
    z = ((z ^ (z >> 30)) * MIX1) & MASK64
    z = ((z ^ (z >> 27)) * MIX2) & MASK64
    return z ^ (z >> 31)


def seed_state(seed: int, stream: int = 0) -> int:
    """The generator state for a user seed and a stream number (0 = the agent's draws)."""
    return mix64((int(seed) * GOLDEN + int(stream) * MIX2 + 1) & MASK64)


def hashed_uniform(seed: int, stream: int, counter: int) -> float:
    """A counter-based uniform in [0, 1): the same for (seed, stream, counter), no state.
    The trainer draws per-episode choices (the wind of episode e) this way, so they do not
    depend on where a run was stopped and resumed."""
    z = mix64((seed_state(seed, stream) + int(counter) * GOLDEN) & MASK64)
    return (z >> 11) * TWO_POW_M53


def hashed_uniforms(seed: int, stream: int, counters: np.ndarray) -> np.ndarray:
    """`hashed_uniform` of every counter at once (float64, one per counter), in numba."""
    base = (seed_state(seed, stream) - GOLDEN) & MASK64  # nb_uniform adds GOLDEN back
    return _hashed_uniforms(np.uint64(base), np.asarray(counters, dtype=np.uint64).ravel())


class SplitMix64:
    """The Python generator. `uniform()` gives floats in [0, 1); `state` is the uint64 state."""

    __slots__ = ("state",)

    def __init__(self, state: int) -> None:
        self.state = int(state) & MASK64

    def next_u64(self) -> int:
        self.state = (self.state + GOLDEN) & MASK64
        return mix64(self.state)

    def uniform(self) -> float:
        return (self.next_u64() >> 11) * TWO_POW_M53

    def index(self, n: int) -> int:
        """An integer in [0, n), from one uniform (the same rule as the compiled path)."""
        k = int(self.uniform() * n)
        return n - 1 if k >= n else k


# -- the numba twin -------------------------------------------------------------------------
# All arithmetic stays in uint64 (numba promotes uint64 with int64 to float64 otherwise).

_GOLDEN = uint64(GOLDEN)
_MIX1 = uint64(MIX1)
_MIX2 = uint64(MIX2)
_S30, _S27, _S31, _S11 = uint64(30), uint64(27), uint64(31), uint64(11)


@njit(cache=True, inline="always", error_model="numpy")
def nb_uniform(state: np.uint64) -> tuple[np.uint64, float]:
    """(new state, uniform in [0, 1)); the compiled twin of `SplitMix64.uniform`."""
    s = state + _GOLDEN
    z = s
    z = (z ^ (z >> _S30)) * _MIX1
    z = (z ^ (z >> _S27)) * _MIX2
    z = z ^ (z >> _S31)
    return s, float(z >> _S11) * TWO_POW_M53


@njit(cache=True, inline="always", error_model="numpy")
def nb_index(state: np.uint64, n: int) -> tuple[np.uint64, int]:
    """(new state, integer in [0, n)); the compiled twin of `SplitMix64.index`."""
    state, u = nb_uniform(state)
    k = int(u * n)
    if k >= n:
        k = n - 1
    return state, k


@njit(cache=True, error_model="numpy")
def _hashed_uniforms(base: np.uint64, counters: np.ndarray) -> np.ndarray:
    out = np.empty(counters.shape[0])
    for i in range(counters.shape[0]):
        _, out[i] = nb_uniform(base + counters[i] * _GOLDEN)
    return out
