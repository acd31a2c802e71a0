"""When a learning run has converged, by the criteria the analyses' rows name in their notes:

- `first_all_found`: the first training episode that found every goal (§4.1's "within about
  10 episodes");
- `converged_at` (`CONVERGED`): the first episode from which a share of the next `window`
  episodes find every goal (§4.2's moved charger, §4.3's fixed layouts);
- `settled_at` (`SETTLED`): the first episode from which the reward's window means stay
  within a tolerance of the last one, for runs whose goals relocate;
- `rise_time`: the first episode whose mean reward has risen most of the way to its final
  level (§4.3's "3-D converges slower").

A run that never gets there is censored at its length (`censored`), never given a number it
did not reach; the rows report it with `stats.censored_summary`.
"""

from __future__ import annotations

import numpy as np
import pandas as pd


def first_all_found(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per (algo, seed): the first training episode (1-based) that found every goal, and
    whether the run never did (`censored`, at the run's length)."""
    out = []
    for (algo, seed), g in episodes.groupby(["algo", "seed"]):
        gs = g.sort_values("episode")
        hit = np.flatnonzero((gs["detected"] >= gs["goals"]).to_numpy())
        out.append({"algo": algo, "seed": seed, "censored": not len(hit),
                    "episodes": float(hit[0] + 1) if len(hit) else float(len(gs))})
    return pd.DataFrame(out, columns=["algo", "seed", "censored", "episodes"])


CONVERGED = ("converged: the first episode from which at least {share:.0%} of the next "
             "{window} training episodes find every goal; a run that never gets there is "
             "censored at its length")


def converged_at(episodes: pd.DataFrame, window: int = 50, share: float = 0.5,
                 limit: int | None = None) -> pd.DataFrame:
    """Per (algo, seed): the episodes to converge by the criterion `CONVERGED` (first
    `limit` episodes only, if given), and whether the run is censored (never converged)."""
    out = []
    for (algo, seed), g in episodes.groupby(["algo", "seed"]):
        gs = g.sort_values("episode")
        ok = (gs["detected"] >= gs["goals"]).to_numpy().astype(float)[:limit]
        hit = np.array([], int)
        if len(ok) >= window:
            rate = np.convolve(ok, np.ones(window) / window, mode="valid")
            hit = np.flatnonzero(rate >= share - 1e-12)
        out.append({"algo": algo, "seed": seed, "censored": not len(hit),
                    "episodes": float(hit[0] + 1) if len(hit) else float(len(ok))})
    return pd.DataFrame(out, columns=["algo", "seed", "censored", "episodes"])


SETTLED = ("settled: the first episode from which every {window}-episode mean reward stays "
           "within {tolerance:.0%} of the curve's range (largest minus smallest "
           "{window}-episode mean) of the last one; a run that settles only in its last two "
           "windows is censored at its length (it may still be changing)")


def settled_at(episodes: pd.DataFrame, window: int = 100, tolerance: float = 0.1
               ) -> pd.DataFrame:
    """Per seed: the episodes until the reward settles by `SETTLED` (a convergence criterion
    that needs no goal to be found, for runs whose goals relocate), and whether the run is
    censored."""
    out = []
    for seed, g in episodes.groupby("seed"):
        r = g.sort_values("episode")["return"].to_numpy()
        n = len(r) // window
        j = n  # the first window of the settled tail
        if n >= 3:
            means = r[len(r) - n * window:].reshape(n, window).mean(axis=1)
            off = np.flatnonzero(np.abs(means - means[-1])
                                 > tolerance * (means.max() - means.min()))
            j = int(off[-1]) + 1 if len(off) else 0
        out.append({"seed": seed, "censored": j >= n - 2,
                    "episodes": float(len(r) if j >= n - 2 else len(r) - (n - j) * window)})
    return pd.DataFrame(out, columns=["seed", "censored", "episodes"])


def rise_time(episodes: pd.DataFrame, window: int = 10, fraction: float = 0.8) -> pd.Series:
    """Per seed: the first episode whose `window`-episode mean reward has risen `fraction` of
    the way from the first window to the final level (mean of the last 10 % of windows)."""
    out = {}
    for seed, g in episodes.groupby("seed"):
        r = g.sort_values("episode")["return"].to_numpy()
        n = len(r) // window
        if n < 2:
            out[seed] = np.nan
            continue
        means = r[: n * window].reshape(n, window).mean(axis=1)
        final = means[-max(1, n // 10):].mean()
        target = means[0] + fraction * (final - means[0])
        hit = np.flatnonzero(means >= target) if final >= means[0] else np.flatnonzero(
            means <= target)
        out[seed] = float((hit[0] + 1) * window) if len(hit) else float(n * window)
    return pd.Series(out, dtype=float)
