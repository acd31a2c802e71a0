"""The compiled training path: whole episodes in numba over the world's tables.

The rules of a step are `world.dynamics.step`; this module runs them through their numba twin
`world.compiled.compiled_step`, over the arrays of `SurveyModel.tables` (the cost of each
(cell, action) at each wind level of the chunk, the next cell, and what the camera pipeline
detects along every move of a goal layout), together with the TD learners of
`agents/tabular.py`. The same seed gives the same Q-table bit for bit as the reference path
(tests/test_agents_compiled): the same float operations in the same order, and the same
SplitMix64 draws in the same order.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from windscout.agents.rng import nb_index, nb_uniform
from windscout.agents.tabular import ALGO_CODE, TabularAgent, battery_bin
from windscout.errors import ConfigError
from windscout.world import SurveyModel, compiled_step, mask_bits, step_arrays
from windscout.world.compiled import NO_VALID_ACTIONS, RUNNING, TRUNCATED  # numba's int codes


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


def check_compilable(model: SurveyModel, levels) -> None:
    """The compiled engine tabulates costs: refuse winds that change with time."""
    for level in levels:
        if not model.wind_field(float(level)).steady:
            raise ConfigError(
                f"wind.kind {model.cfg.wind.kind!r} changes with time, so the compiled engine "
                "cannot tabulate its costs; train with `windscout train --engine reference`")


def run_compiled(agent: TabularAgent, model: SurveyModel, layout: int, epsilon: np.ndarray,
                 wind_level: np.ndarray, rng_state: int) -> tuple[int, EpisodeArrays]:
    """Train `agent` in place on len(epsilon) episodes of goal layout `layout`; return the
    new generator state and the records. `wind_level` holds each episode's normalised
    level."""
    if agent.tables.dtype != np.float64 or not agent.tables.flags.c_contiguous:
        raise ValueError("the kernel updates the Q-tables in place: they must be a "
                         "C-contiguous float64 array")
    n = len(epsilon)
    out = EpisodeArrays.empty(n)
    wind_level = np.asarray(wind_level, dtype=np.float64).reshape(n)
    distinct = np.unique(wind_level).tolist() or [0.0]
    check_compilable(model, distinct)
    per_level = [model.tables(level, layout) for level in distinct]
    costs = np.stack([t.costs for t in per_level])
    wind_q = np.zeros(n, np.int64)
    cost_idx = np.zeros(n, np.int64)
    for i, (level, tables) in enumerate(zip(distinct, per_level)):
        here = wind_level == level
        wind_q[here] = tables.wind_index
        cost_idx[here] = i
    first = per_level[0]
    n_cells, n_actions = first.next_cell.shape
    world = step_arrays(first)
    work = (np.zeros(n_cells, np.int64), np.zeros(n_cells * n_actions + 1, np.int64),
            np.zeros((max(1, len(world[3])), 2)))  # pruning bits, cells touched, labels
    flat = agent.tables.reshape(len(agent.tables), -1)  # views: the tables are C-contiguous
    n_found = agent.n_found
    found_bits = (first.found_bits if n_found > 1 else first.base_mask[:0]).astype(
        np.int64).reshape(-1)  # the paper's state reads none
    state = _KERNELS[ALGO_CODE[agent.algo]](
        agent.tables, flat[0], flat[-1], n_found, found_bits, n_found > 1, agent.alpha,
        agent.gamma,
        np.ascontiguousarray(epsilon, dtype=np.float64), wind_q, cost_idx, costs,
        mask_bits(first.base_mask), first.start, world, work,
        np.uint64(rng_state), out.returns, out.steps, out.energy, out.detected,
        out.termination, out.battery_end, out.recharges, out.flight_time_s)
    return int(state), out


# -- kernels ----------------------------------------------------------------------------------
# The valid actions of a cell are the bits of one integer (bit a = action a is valid), and the
# Q-tables are read through flat views: q[row + a] with row = (((c·5 + w)·bins + b)·F + f)·A,
# F the found sets (1 and f = 0 for the paper's state). Pruned
# cells are restored from the base mask at the end of each episode, so a reset costs O(steps).
# One pass over the valid actions of the next state (_scan) serves both the ε-greedy choice
# and the bootstrap of every learner.


@njit(cache=True, inline="always", error_model="numpy")
def _scan(q0, q1, double, row, bits, n_actions):
    """Over the valid actions, in index order: the best policy value (QA + QB for Double Q),
    its first action and how many tie with it, the sum and count of the values, and the first
    argmax of each table alone (Double Q's bootstrap)."""
    # Row views: indexed by the loop variable, the loads need no negative-index fix-up.
    # Two passes with no branch on the values (in random order, a branch on "v > best"
    # mispredicts about ln(n) times a scan): the maximum, then the first action equal to it
    # and the count of ties. The caller never scans a state with no valid action.
    r0 = q0[row:row + n_actions]
    r1 = q1[row:row + n_actions]
    best = -np.inf
    total = 0.0
    n_valid = 0
    best0 = -np.inf
    best1 = -np.inf
    for a in range(n_actions):
        if (bits >> a) & 1:
            x0 = r0[a]
            v = x0
            if double:
                x1 = r1[a]
                v = x0 + x1
                best0 = max(best0, x0)
                best1 = max(best1, x1)
            best = max(best, v)
            total += v
            n_valid += 1
    first = n_actions
    n_ties = 0
    arg0 = n_actions
    arg1 = n_actions
    for a in range(n_actions - 1, -1, -1):
        ok = (bits >> a) & 1
        x0 = r0[a]
        v = x0
        if double:
            x1 = r1[a]
            v = x0 + x1
            e0 = ok & np.int64(x0 == best0)
            arg0 = a if e0 else arg0
            e1 = ok & np.int64(x1 == best1)
            arg1 = a if e1 else arg1
        eq = ok & np.int64(v == best)
        n_ties += eq
        first = a if eq else first
    best = r0[first] + r1[first] if double else r0[first]  # the first maximum's own value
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
    r0 = q0[row:row + n_actions]
    r1 = q1[row:row + n_actions]
    for a in range(first, n_actions):
        if (bits >> a) & 1 and (r0[a] + r1[a] if double else r0[a]) == best:
            if k == 0:
                return state, a
            k -= 1
    return state, first  # not reached


@njit(cache=True, inline="always", error_model="numpy")
def _train_impl(tables, q0, q1, n_found, found_bits, algo, found, alpha, gamma, epsilon,
                wind_q, cost_idx, costs, base_bits, start, world, work, state, out_return,
                out_steps, out_energy, out_detected, out_term, out_battery, out_recharges,
                out_flight):
    (next_cell, distance, det_offsets, det_positions, charger, n_goals, rewards, r2, unlimited,
     max_steps, ground_speed, full) = world
    n_cells, n_actions = next_cell.shape
    n_winds = tables.shape[2]
    bins = tables.shape[3]
    double = algo == 3
    bits, touched, labels = work  # the kernel allocates nothing (it runs without NRT)
    for c in range(n_cells):
        bits[c] = base_bits[c]
    for e in range(epsilon.shape[0]):
        eps = epsilon[e]
        w = wind_q[e]
        cost_table = costs[cost_idx[e]]
        n_labels = 0
        f = 0  # the found set (the found-set state; stays 0 for the paper's)
        cell = start
        battery = full
        flight = 0.0
        total = 0.0
        energy = 0.0
        steps = 0
        recharges = 0
        term = RUNNING
        if bits[cell] == 0:
            term = NO_VALID_ACTIONS
        else:
            b = battery_bin(battery, bins)
            row = (((cell * n_winds + w) * bins + b) * n_found + f) * n_actions
            best, first, n_ties, _, n_valid, _, _ = _scan(q0, q1, double, row, bits[cell],
                                                          n_actions)
            state, a = _select(q0, q1, double, row, bits[cell], n_actions, eps, state, best,
                               first, n_ties, n_valid)
            while True:
                touched[steps] = cell
                # -- the environment step: world.dynamics.step --
                dst, battery, flight, n_labels, steps, r, term, cost, recharged = compiled_step(
                    cost_table, next_cell, distance, det_offsets, det_positions, charger,
                    n_goals, rewards, r2, unlimited, max_steps, ground_speed, full,
                    bits, labels, cell, battery, flight, n_labels, steps, a)
                recharges += recharged
                if found:  # the found-set state (one predictable branch a step)
                    f |= found_bits[cell * n_actions + a]
                done = term != RUNNING and term != TRUNCATED
                total += r
                energy += cost
                # -- the learner (TabularAgent.select, then TabularAgent.update) --
                b2 = 0 if bins == 1 else battery_bin(battery, bins)  # one bin: no division
                row2 = (((dst * n_winds + w) * bins + b2) * n_found + f) * n_actions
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
                if term != RUNNING:  # ended, or truncated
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


# One kernel per algorithm: `_train_impl` is inlined with a constant `algo`, so each loop is
# compiled without the other learners' branches (and only when first used). The state kind
# (`found`) is an argument: a compile-time `found` doubled the kernels and the cold compile
# (about 10 s each) for one branch the CPU predicts every step.


def _kernel(algo: int):
    # _nrt=False: no reference counting in the hot loop. With it, every array handed to the
    # inlined compiled_step costs an incref/decref pair per step (about 28 % of the speed).
    @njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
    def kernel(tables, q0, q1, n_found, found_bits, found, alpha, gamma, epsilon, wind_q,
               cost_idx, costs, base_bits, start, world, work, state, out_return, out_steps,
               out_energy, out_detected, out_term, out_battery, out_recharges, out_flight):
        return _train_impl(tables, q0, q1, n_found, found_bits, algo, found, alpha, gamma,
                           epsilon, wind_q, cost_idx, costs,
                           base_bits, start, world, work, state, out_return, out_steps,
                           out_energy, out_detected, out_term, out_battery, out_recharges,
                           out_flight)

    return kernel


_KERNELS = {code: _kernel(code) for code in range(len(ALGO_CODE))}
