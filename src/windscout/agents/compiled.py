"""The compiled training path: whole episodes in numba over the world's tables.

`SurveyEnv.step` (env/survey.py) is the behaviour; this module replays it from the tables of
`SurveyModel` — the cost of each (cell, action) at each wind level, the next cell, and what the
camera pipeline detects along every move of a goal layout (`MovePerception.table`, which runs
the real renderer and detector) — together with the TD learners of `agents/tabular.py`. The
same seed gives the same Q-table bit for bit as the reference path (tests/test_agents_compiled):
the same float operations in the same order, and the same SplitMix64 draws in the same order.

Per step, as in `SurveyEnv.step`: prune (cell, action); leaving the grid ends the episode with
`reward.left_domain`, no move and no cost; otherwise pay the cost, match the move's detections
against the labels (a detection farther than match_radius from every label is new, in order),
r = −cost + C_r·new, then in this order: battery ≤ 0 ends (battery_empty; never with
battery.unlimited), all goals labelled ends (all_found), entering the charger refills
(recharge reward), no valid action left in the new cell ends (no_valid_actions); truncation
after world.max_steps.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from windscout.agents.rng import nb_index, nb_uniform
from windscout.agents.tabular import ALGO_CODE, TabularAgent
from windscout.config import ScenarioConfig
from windscout.errors import ConfigError
from windscout.physics import make_wind
from windscout.world.model import SurveyModel, wind_index

# Termination codes of the kernel (index into tabular.TERMINATION_CODES).
T_NONE, T_ALL_FOUND, T_EMPTY, T_LEFT, T_STUCK, T_TRUNCATED = range(6)


@dataclass
class WorldTables:
    """The environment of one goal layout as arrays (the kernel's inputs).

    costs (n_levels, n_cells, A) battery percent per move at each wind level of `levels`;
    next_cell (n_cells, A), −1 where the move leaves; distance_m (n_cells, A); base_mask
    (n_cells, A) int8, the valid actions at the start of an episode; det_offsets
    (n_cells·A + 1,) into det_positions (m, 2): what each move detects, in metres.
    """

    levels: tuple[float, ...]
    costs: np.ndarray
    next_cell: np.ndarray
    distance_m: np.ndarray
    base_mask: np.ndarray
    det_offsets: np.ndarray
    det_positions: np.ndarray
    start: int
    charger: int
    n_goals: int
    rewards: np.ndarray  # detection, all_found, battery_empty, left_domain, no_valid, recharge
    match_r2: float
    unlimited: bool  # battery.unlimited: an empty battery never ends the episode
    max_steps: int  # −1: no truncation
    ground_speed_mps: float
    layout: int

    def level_index(self, level: float) -> int:
        return self.levels.index(float(level))


class TableBuilder:
    """Builds `WorldTables` for a scenario; the cost tables once, detections per layout."""

    def __init__(self, cfg: ScenarioConfig, levels: tuple[float, ...],
                 model: SurveyModel | None = None) -> None:
        self.cfg = cfg
        self.model = model if model is not None else SurveyModel(cfg)
        self.levels = tuple(float(v) for v in levels)
        for level in self.levels:
            if not make_wind(cfg.wind, level).steady:
                raise ConfigError(
                    f"wind.kind {cfg.wind.kind!r} changes with time, so the compiled engine "
                    "cannot tabulate its costs; train with `windscout train --engine reference`")
        g = self.model.grid
        self._costs = np.ascontiguousarray(
            np.stack([self.model.cost_table(level) for level in self.levels]))
        self._next = np.ascontiguousarray(g.next_cell, dtype=np.int64)
        self._distance = np.ascontiguousarray(np.linalg.norm(g.move_vectors_m, axis=2))
        base = np.ones((g.n_cells, g.n_actions), np.int8)
        if cfg.world.mask_leaving:
            base[g.next_cell < 0] = 0
        self._base = base

    def tables(self, layout: int) -> WorldTables:
        cfg, g = self.cfg, self.model.grid
        perception = self.model.perception(layout, cache=True)
        offsets, positions = perception.table()
        r = cfg.reward
        charger = cfg.world.charger
        return WorldTables(
            levels=self.levels, costs=self._costs, next_cell=self._next,
            distance_m=self._distance, base_mask=self._base,
            det_offsets=np.ascontiguousarray(offsets, dtype=np.int64),
            det_positions=np.ascontiguousarray(positions, dtype=np.float64).reshape(-1, 2),
            start=g.index(cfg.world.start), charger=g.index(charger) if charger is not None else -1,
            n_goals=len(perception.balls),
            rewards=np.array([r.detection, r.all_found, r.battery_empty, r.left_domain,
                              r.no_valid_actions, r.recharge], np.float64),
            match_r2=cfg.detector.match_radius_m * cfg.detector.match_radius_m,
            unlimited=bool(cfg.battery.unlimited),
            max_steps=cfg.world.max_steps if cfg.world.max_steps is not None else -1,
            ground_speed_mps=cfg.uav.ground_speed_mps, layout=int(layout),
        )


@dataclass
class EpisodeArrays:
    """Per-episode records of a compiled chunk (one entry per episode)."""

    returns: np.ndarray
    steps: np.ndarray
    energy: np.ndarray
    detected: np.ndarray
    termination: np.ndarray
    battery_end: np.ndarray
    recharges: np.ndarray
    flight_time_s: np.ndarray

    @classmethod
    def empty(cls, n: int) -> EpisodeArrays:
        return cls(np.zeros(n), np.zeros(n, np.int64), np.zeros(n), np.zeros(n, np.int64),
                   np.zeros(n, np.int64), np.zeros(n), np.zeros(n, np.int64), np.zeros(n))


def run_compiled(agent: TabularAgent, world: WorldTables, epsilon: np.ndarray,
                 wind_level: np.ndarray, rng_state: int) -> tuple[int, EpisodeArrays]:
    """Train `agent` in place on len(epsilon) episodes of one layout; return the new
    generator state and the records. `wind_level` holds each episode's normalised level."""
    if agent.tables.dtype != np.float64 or not agent.tables.flags.c_contiguous:
        raise ValueError("the kernel updates the Q-tables in place: they must be a "
                         "C-contiguous float64 array")
    n = len(epsilon)
    out = EpisodeArrays.empty(n)
    wind_level = np.asarray(wind_level, dtype=np.float64).reshape(n)
    distinct = np.unique(wind_level)
    wind_q = np.zeros(n, np.int64)
    cost_idx = np.zeros(n, np.int64)
    for level in distinct.tolist():
        here = wind_level == level
        wind_q[here] = wind_index(level)
        cost_idx[here] = world.level_index(level)
    state = _KERNELS[ALGO_CODE[agent.algo]](
        agent.tables, agent.alpha, agent.gamma,
        np.ascontiguousarray(epsilon, dtype=np.float64), wind_q, cost_idx, world.costs,
        world.next_cell, world.distance_m, world.base_mask, world.det_offsets,
        world.det_positions, world.start, world.charger, world.n_goals,
        world.rewards, world.match_r2, world.unlimited, world.max_steps,
        world.ground_speed_mps,
        np.uint64(rng_state), out.returns, out.steps, out.energy, out.detected,
        out.termination, out.battery_end, out.recharges, out.flight_time_s)
    return int(state), out


# -- kernels ----------------------------------------------------------------------------------
# The valid actions of a cell are the bits of one integer (bit a = action a is valid), and the
# Q-tables are read through flat views: q[row + a] with row = ((c·5 + w)·bins + b)·A. Pruned
# cells are restored from the base mask at the end of each episode, so a reset costs O(steps).
# One pass over the valid actions of the next state (_scan) serves both the ε-greedy choice
# and the bootstrap of every learner.


@njit(cache=True, inline="always", error_model="numpy")
def _scan(q0, q1, double, row, bits, n_actions):
    """Over the valid actions, in index order: the best policy value (QA + QB for Double Q),
    its first action and how many tie with it, the sum and count of the values, and the first
    argmax of each table alone (Double Q's bootstrap)."""
    best = -np.inf
    first = -1
    n_ties = 0
    total = 0.0
    n_valid = 0
    best0 = -np.inf
    arg0 = -1
    best1 = -np.inf
    arg1 = -1
    for a in range(n_actions):
        if (bits >> a) & 1:
            x0 = q0[row + a]
            if double:
                x1 = q1[row + a]
                v = x0 + x1
                if x0 > best0:
                    best0 = x0
                    arg0 = a
                if x1 > best1:
                    best1 = x1
                    arg1 = a
            else:
                v = x0
            total += v
            n_valid += 1
            if v > best:
                best = v
                first = a
                n_ties = 1
            elif v == best:
                n_ties += 1
    return best, first, n_ties, total, n_valid, arg0, arg1


@njit(cache=True, inline="always", error_model="numpy")
def _select(q0, q1, double, row, bits, n_actions, eps, state, best, first, n_ties, n_valid):
    """ε-greedy over the valid actions `bits` given their _scan; the twin of
    TabularAgent.select (one uniform to explore or not, one more for the random action or
    to break a greedy tie)."""
    state, u = nb_uniform(state)
    if u < eps:
        state, k = nb_index(state, n_valid)
        for a in range(n_actions):
            if (bits >> a) & 1:
                if k == 0:
                    return state, a
                k -= 1
    if n_ties == 1:
        return state, first
    state, k = nb_index(state, n_ties)
    for a in range(first, n_actions):
        if (bits >> a) & 1 and _value(q0, q1, double, row + a) == best:
            if k == 0:
                return state, a
            k -= 1
    return state, first  # not reached


@njit(cache=True, inline="always", error_model="numpy")
def match_labels(labels, n_labels, positions, start, stop, r2):
    """LabelSet.add in numba: match positions[start:stop] in order against labels[:n_labels]
    (a detection is new if its squared distance to every label is > r²; new ones join the
    labels at once); returns the new label count."""
    for p in range(start, stop):
        x = positions[p, 0]
        y = positions[p, 1]
        fresh = True
        for m in range(n_labels):
            dx = x - labels[m, 0]
            dy = y - labels[m, 1]
            if not dx * dx + dy * dy > r2:
                fresh = False
                break
        if fresh:
            labels[n_labels, 0] = x
            labels[n_labels, 1] = y
            n_labels += 1
    return n_labels


@njit(cache=True, inline="always", error_model="numpy")
def _value(q0, q1, double, i):
    if double:
        return q0[i] + q1[i]
    return q0[i]


@njit(cache=True, inline="always", error_model="numpy")
def _battery_bin(battery, bins):
    k = int(battery * bins / 100.0)
    if k >= bins:
        return bins - 1
    return 0 if k < 0 else k


@njit(cache=True, inline="always", error_model="numpy")
def _train_impl(tables, algo, alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell,
                distance, base_mask, det_offsets, det_positions, start, charger, n_goals,
                rewards, r2, unlimited, max_steps, ground_speed, state, out_return, out_steps,
                out_energy, out_detected, out_term, out_battery, out_recharges, out_flight):
    n_cells, n_actions = next_cell.shape
    n_winds = tables.shape[2]
    bins = tables.shape[3]
    double = algo == 3
    q0 = tables[0].ravel()  # views: tables is C-contiguous
    q1 = tables[tables.shape[0] - 1].ravel()
    detection, r_all, r_empty, r_left, r_stuck, r_recharge = (
        rewards[0], rewards[1], rewards[2], rewards[3], rewards[4], rewards[5])
    base_bits = np.zeros(n_cells, np.int64)
    for c in range(n_cells):
        for a in range(n_actions):
            if base_mask[c, a]:
                base_bits[c] |= np.int64(1) << a
    bits = base_bits.copy()
    touched = np.empty(n_cells * n_actions + 1, np.int64)
    labels = np.zeros((max(1, det_positions.shape[0]), 2))
    for e in range(epsilon.shape[0]):
        eps = epsilon[e]
        w = wind_q[e]
        cost_table = costs[cost_idx[e]]
        n_labels = 0
        cell = start
        battery = 100.0
        flight = 0.0
        total = 0.0
        energy = 0.0
        steps = 0
        recharges = 0
        term = T_NONE
        if bits[cell] == 0:
            term = T_STUCK
        else:
            b = _battery_bin(battery, bins)
            row = ((cell * n_winds + w) * bins + b) * n_actions
            best, first, n_ties, _, n_valid, _, _ = _scan(q0, q1, double, row, bits[cell],
                                                          n_actions)
            state, a = _select(q0, q1, double, row, bits[cell], n_actions, eps, state, best,
                               first, n_ties, n_valid)
            while True:
                # -- the environment step (SurveyEnv.step) --
                bits[cell] &= ~(np.int64(1) << a)
                touched[steps] = cell
                steps += 1
                dst = next_cell[cell, a]
                cost = 0.0
                done = False
                if dst < 0:
                    r = r_left
                    term = T_LEFT
                    done = True
                    dst = cell
                else:
                    cost = cost_table[cell, a]
                    flight += distance[cell, a] / ground_speed
                    battery -= cost
                    k = cell * n_actions + a
                    n_before = n_labels
                    n_labels = match_labels(labels, n_labels, det_positions, det_offsets[k],
                                            det_offsets[k + 1], r2)
                    r = -cost + detection * (n_labels - n_before)
                    if battery <= 0.0 and not unlimited:
                        battery = 0.0
                        r += r_empty
                        term = T_EMPTY
                        done = True
                    elif n_labels >= n_goals:
                        r += r_all
                        term = T_ALL_FOUND
                        done = True
                    else:
                        if dst == charger:
                            battery = 100.0
                            r += r_recharge
                            recharges += 1
                        if bits[dst] == 0:
                            r += r_stuck
                            term = T_STUCK
                            done = True
                truncated = (not done) and max_steps > 0 and steps >= max_steps
                total += r
                energy += cost
                # -- the learner (TabularAgent.select, then TabularAgent.update) --
                b2 = _battery_bin(battery, bins)
                row2 = ((dst * n_winds + w) * bins + b2) * n_actions
                a2 = -1
                best2 = 0.0
                tot2 = 0.0
                n_valid2 = 0
                arg0 = -1
                arg1 = -1
                if not done:
                    best2, first2, n_ties2, tot2, n_valid2, arg0, arg1 = _scan(
                        q0, q1, double, row2, bits[dst], n_actions)
                    state, a2 = _select(q0, q1, double, row2, bits[dst], n_actions, eps, state,
                                        best2, first2, n_ties2, n_valid2)
                i = row + a
                if algo == 3:  # Double Q-learning
                    state, u = nb_uniform(state)
                    if u < 0.5:
                        target = r if done else r + gamma * q1[row2 + arg0]
                        q0[i] = q0[i] + alpha * (target - q0[i])
                    else:
                        target = r if done else r + gamma * q0[row2 + arg1]
                        q1[i] = q1[i] + alpha * (target - q1[i])
                else:
                    qsa = q0[i]
                    if done:
                        target = r  # terminal transitions bootstrap nothing
                    elif algo == 0:  # eq:QQQ: r + γ max_a Q(s', a)
                        target = r + gamma * best2
                    elif algo == 1:  # eq:sars: r + γ Q(s', a')
                        target = r + gamma * q0[row2 + a2]
                    else:  # Expected SARSA: r + γ E_π Q(s', ·)
                        target = r + gamma * (eps * (tot2 / n_valid2) + (1.0 - eps) * best2)
                    q0[i] = qsa + alpha * (target - qsa)  # Q += α[target − Q]
                if done:
                    break
                if truncated:
                    term = T_TRUNCATED
                    break
                cell = dst
                a = a2
                row = row2
        for t in range(steps):
            bits[touched[t]] = base_bits[touched[t]]
        out_return[e] = total
        out_steps[e] = steps
        out_energy[e] = energy
        out_detected[e] = n_labels
        out_term[e] = term
        out_battery[e] = battery
        out_recharges[e] = recharges
        out_flight[e] = flight
    return state



# One kernel per algorithm: `_train_impl` is inlined with a constant `algo`, so each loop
# is compiled without the other learners' branches (and only when first used).


@njit(cache=True, nogil=True, error_model="numpy")
def _train_q(
    tables, alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
    det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited, max_steps,
    ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term, out_battery,
    out_recharges, out_flight,
):
    return _train_impl(
        tables, 0,
        alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
        det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited,
        max_steps, ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term,
        out_battery, out_recharges, out_flight,
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _train_sarsa(
    tables, alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
    det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited, max_steps,
    ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term, out_battery,
    out_recharges, out_flight,
):
    return _train_impl(
        tables, 1,
        alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
        det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited,
        max_steps, ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term,
        out_battery, out_recharges, out_flight,
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _train_expected_sarsa(
    tables, alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
    det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited, max_steps,
    ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term, out_battery,
    out_recharges, out_flight,
):
    return _train_impl(
        tables, 2,
        alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
        det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited,
        max_steps, ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term,
        out_battery, out_recharges, out_flight,
    )


@njit(cache=True, nogil=True, error_model="numpy")
def _train_double_q(
    tables, alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
    det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited, max_steps,
    ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term, out_battery,
    out_recharges, out_flight,
):
    return _train_impl(
        tables, 3,
        alpha, gamma, epsilon, wind_q, cost_idx, costs, next_cell, distance, base_mask,
        det_offsets, det_positions, start, charger, n_goals, rewards, r2, unlimited,
        max_steps, ground_speed, state, out_return, out_steps, out_energy, out_detected, out_term,
        out_battery, out_recharges, out_flight,
    )


_KERNELS = (_train_q, _train_sarsa, _train_expected_sarsa, _train_double_q)
