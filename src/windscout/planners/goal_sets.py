"""Which goals each move finds (docs/model.md §3), as bit sets, from the camera's real detections.

A planner that knows the goals plans over (cell, set of goals found). The environment counts
LABELS, not goals (rule 6 of `world.dynamics`: all found when len(labels) >= n_goals), so the
set of goals is an exact summary of the labels only when detections and balls correspond one
to one: every detection lies within `match_radius_m` of a ball (nearest ball taken), any two
detections of one ball match each other (so its first label absorbs the rest, whichever move
saw it first) and no detection of one ball matches a detection of another. `GoalSets.exact`
says whether that holds; where it does not, a plan found over goal sets is still replayed
through the environment, but no optimum over them is a proof.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from windscout.world import WorldTables


@dataclass(frozen=True)
class GoalSets:
    """`found` (n_cells, n_actions) int64: bit g set where the move detects goal g (0 for
    moves that leave the grid); `exact` whether goal sets summarise the labels exactly (see
    the module docstring), with `why_not` the first reason they do not."""

    found: np.ndarray
    n_goals: int
    exact: bool
    why_not: str = ""

    @property
    def full(self) -> int:
        """The set of every goal."""
        return (1 << self.n_goals) - 1

    def seen_by(self, goal: int) -> np.ndarray:
        """bool (n_cells, n_actions): the moves that find `goal`."""
        return (self.found >> goal) & 1 == 1


def goal_sets(tables: WorldTables) -> GoalSets:
    """Each move's goals from `tables.perception` (its detections matched to the nearest
    ball within the match radius) and whether the summary is exact."""
    offsets, positions = tables.detection_table
    balls = tables.perception.balls.positions_m
    n_goals = len(balls)
    n, n_actions = tables.next_cell.shape
    if n_goals > 62:
        from windscout.errors import ConfigError

        raise ConfigError(f"{n_goals} goals: the optimum plans over sets of at most 62 goals")
    found = np.zeros(n * n_actions, np.int64)
    if not n_goals or not len(positions):
        return GoalSets(found.reshape(n, n_actions), n_goals, True)
    r2 = tables.match_radius_m * tables.match_radius_m
    dx = positions[:, None, 0] - balls[None, :, 0]
    dy = positions[:, None, 1] - balls[None, :, 1]
    d2 = dx * dx + dy * dy
    ball = d2.argmin(axis=1)
    matched = d2[np.arange(len(positions)), ball] <= r2
    move = np.repeat(np.arange(n * n_actions), np.diff(offsets))
    np.bitwise_or.at(found, move[matched], np.left_shift(1, ball[matched]).astype(np.int64))
    why = _why_inexact(positions, ball, matched, r2)
    return GoalSets(found.reshape(n, n_actions), n_goals, not why, why)


def _why_inexact(positions: np.ndarray, ball: np.ndarray, matched: np.ndarray,
                 r2: float) -> str:
    if not matched.all():
        x, y = positions[np.flatnonzero(~matched)[0]]
        return (f"{int((~matched).sum())} detections match no ball (a false detection at "
                f"({x:.1f}, {y:.1f}) m still counts as a label)")
    # many frames place a ball at the same point: the tests below need each point once (its
    # ball is a function of the point)
    positions, first = np.unique(positions, axis=0, return_index=True)
    ball = ball[first]
    for g in np.unique(ball):
        mine = positions[ball == g]
        others = positions[ball != g]
        lo, hi = mine.min(axis=0) - np.sqrt(r2), mine.max(axis=0) + np.sqrt(r2)
        others = others[((others >= lo) & (others <= hi)).all(axis=1)]  # only near ones
        # the same arithmetic as LabelSet.add: a detection is new where d² > r²
        d_mine = _pairwise_d2(mine, mine)
        if (d_mine > r2).any():
            return f"two detections of goal {g} lie farther apart than the match radius"
        if len(others) and (_pairwise_d2(mine, others) <= r2).any():
            return f"a detection of goal {g} matches a detection of another goal"
    return ""


def _pairwise_d2(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    dx = a[:, None, 0] - b[None, :, 0]
    dy = a[:, None, 1] - b[None, :, 1]
    return dx * dx + dy * dy
