"""The transition of `world.dynamics.step` in numba, over the same table arrays.

`compiled_step` is the fast twin of `dynamics.step` (the reference, and the description of
the rules): the same rules in the same order with the same float operations, so both give
the same state, reward and termination bit for bit (tests/test_dynamics.py checks it on
random small scenarios). The compiled trainer (agents/compiled.py) calls it inside its
episode loop, and a batched environment can call it per lane.

The valid actions of a cell are the bits of one int64 (bit a = action a is valid); labels
are the rows [0, n_labels) of a (max labels, 2) array. Termination codes are the values of
`dynamics.Termination`; `TERMINAL[code]` says which end the MDP (Gymnasium's `terminated`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from windscout.world.dynamics import Termination, WorldTables

RUNNING = int(Termination.running)
ALL_FOUND = int(Termination.all_found)
BATTERY_EMPTY = int(Termination.battery_empty)
LEFT_DOMAIN = int(Termination.left_domain)
NO_VALID_ACTIONS = int(Termination.no_valid_actions)
TRUNCATED = int(Termination.truncated)
TERMINAL = np.array([t.terminal for t in Termination])  # TERMINAL[code]: an end of the MDP


def step_arrays(tables: WorldTables) -> tuple:
    """The arrays `compiled_step` reads, from `tables` (steady winds only), in its argument
    order after `cost_table`: next_cell, distance_m, det_offsets, det_positions, charger,
    n_goals, rewards, match r², unlimited, max_steps (−1: none), ground speed, full battery."""
    offsets, positions = tables.detection_table
    return (tables.next_cell, tables.distance_m, offsets, positions, tables.charger,
            tables.n_goals, tables.reward_values, tables.match_radius_m * tables.match_radius_m,
            tables.unlimited, -1 if tables.max_steps is None else tables.max_steps,
            tables.ground_speed_mps, tables.full_battery_pct)


def mask_bits(mask: np.ndarray) -> np.ndarray:
    """(n, A) int8 mask → (n,) int64 with bit a set where action a is valid."""
    weights = np.left_shift(np.int64(1), np.arange(mask.shape[1], dtype=np.int64))
    return (mask.astype(np.int64) * weights).sum(axis=1).astype(np.int64)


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
def compiled_step(cost_table, next_cell, distance, det_offsets, det_positions, charger, n_goals,
                  rewards, r2, unlimited, max_steps, ground_speed, full_battery,
                  bits, labels, cell, battery, flight, n_labels, steps, a):
    """One `dynamics.step` of a valid action `a` (the caller checks validity). Updates
    `bits` (pruning) and `labels` in place; returns (cell, battery, flight time, labels
    found, steps, reward, termination, energy drawn, recharged)."""
    n_actions = next_cell.shape[1]
    bits[cell] &= ~(np.int64(1) << a)
    steps += 1
    dst = next_cell[cell, a]
    term = RUNNING
    cost = 0.0
    recharged = False
    if dst < 0:  # rule 3
        reward = rewards[3]
        term = LEFT_DOMAIN
        dst = cell
    else:  # rule 4
        cost = cost_table[cell, a]
        flight += distance[cell, a] / ground_speed
        before = battery
        battery -= cost
        k = cell * n_actions + a
        n_before = n_labels
        n_labels = match_labels(labels, n_labels, det_positions, det_offsets[k],
                                det_offsets[k + 1], r2)
        new = n_labels - n_before
        if battery <= 0.0 and not unlimited:  # rule 5
            reward = -cost + rewards[0] * new + rewards[2]
            cost = before
            battery = 0.0
            term = BATTERY_EMPTY
        else:
            reward = -cost + rewards[0] * new
            if n_labels >= n_goals:  # rule 6
                reward += rewards[1]
                term = ALL_FOUND
            else:
                if dst == charger:  # rule 7
                    battery = full_battery
                    reward += rewards[5]
                    recharged = True
                if bits[dst] == 0:  # rule 8
                    reward += rewards[4]
                    term = NO_VALID_ACTIONS
    if term == RUNNING and max_steps >= 0 and steps >= max_steps:  # rule 9
        term = TRUNCATED
    return dst, battery, flight, n_labels, steps, reward, term, cost, recharged


@njit(cache=True, error_model="numpy")
def step_once(cost_table, next_cell, distance, det_offsets, det_positions, charger, n_goals,
              rewards, r2, unlimited, max_steps, ground_speed, full_battery,
              bits, labels, cell, battery, flight, n_labels, steps, a):
    """`compiled_step` callable from Python (tests, and callers outside numba)."""
    return compiled_step(cost_table, next_cell, distance, det_offsets, det_positions, charger,
                         n_goals, rewards, r2, unlimited, max_steps, ground_speed, full_battery,
                         bits, labels, cell, battery, flight, n_labels, steps, a)
