"""The exact optimum with known goals: the least battery energy that finds every goal under
the environment's own rules (the clairvoyant reference of the issue "How good is a plan").

The planner reads `SurveyModel.tables(wind, layout)` — move costs, next cells, the camera's
detections per move (as goal sets, `planners.goal_sets`), the charger and the battery — and
restates no rule: every plan it returns is its action list flown through
`world.rollout.fly` (`world.dynamics.step`), and the flight's energy is the one reported.

The method, in three named steps (as in OR-Tools' examples):

1. Label setting over states (cell, goals found): a label is one partial flight with its
   energy used (the objective) and battery left (the resource: rule 5 of `step` ends a
   flight whose battery reaches 0 before rule 6 can count the last goal, so every move must
   leave the battery > 0; entering the charger refills it, rule 7). Labels are popped by
   energy plus an admissible, consistent bound on the energy still needed (A*: the farthest
   missing goal's cheapest sighting); a label is dropped when a popped label of its state
   has at most its energy and at least its battery (Pareto). The first popped label with
   every goal found is optimal. Without a charger the battery only falls, one label per
   state suffices, and a numba A* does the same search for large grids, with the same
   bound (`_astar_compiled`, tested equal to the reference on random grids).
2. The pruning rule (rule 1–2: no (cell, action) twice in a flight) is not part of those
   states. Where the optimum reuses a pair (its replay would be refused), the search runs
   again with each label's used pairs as a third resource (a label also dominates only where
   its pairs are a subset) and with rule 8 (a cell whose actions are all used ends the
   flight): the optimum under the paper's pruning rule, reported beside the optimum without
   it (`relaxed_energy`).
3. Replay: `fly(tables, actions, policy="optimum")`, which must end `all_found` with the
   reported energy.

`proven` is true where the search finished and goal sets summarise labels exactly
(`GoalSets.exact`); `lower_bound` is the least energy any flight can need.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass

import numpy as np
from numba import njit

from windscout.errors import WindscoutError
from windscout.planners.cpsat import cpsat_optimum
from windscout.planners.goal_sets import GoalSets
from windscout.planners.instance import (
    EXTRA_KEYS,
    POLICY,
    Optimum,
    gap_pct,
    prepare,
    sighting_bounds,
)
from windscout.world import SurveyModel, Termination, WorldTables, fly

# Above this many (cell, goal set) states, a flight without a charger is searched by the
# numba Dijkstra; the reference label setting stays the description and the small-grid path.
COMPILED_STATES = 20_000
# The most (cell, goal set) states the exact search takes on (~30 B each in the compiled
# search, ~240 MB here; exploration-630 has 2205 x 2^10 = 2.3 million). The compiled search
# is not interrupted by the time limit: within this size it ends in seconds.
MAX_STATES = 8_000_000


@dataclass
class _Search:
    """What one search returns: the plan (None: none exists, or none found in time),
    its energy, a lower bound, and whether the search finished."""

    actions: list[int] | None
    energy: float
    lower_bound: float
    complete: bool


def optimum_or_reason(model: SurveyModel, wind_level: float, layout: int = 0, *,
                      time_limit_s: float = 20.0) -> tuple[Optimum | None, str]:
    """`solve_optimum`, or None and the one-line reason it has no answer (for tables that
    show the optimum where one is computable)."""
    try:
        return solve_optimum(model, wind_level, layout, time_limit_s=time_limit_s), ""
    except WindscoutError as exc:
        return None, str(exc)


def solve_optimum(model: SurveyModel, wind_level: float, layout: int = 0, *,
                  time_limit_s: float = 60.0) -> Optimum:
    """The least-energy flight that finds every goal of `layout` at `wind_level`.

    Raises `WindscoutError` for a layout index < 0, a wind that changes with time (no cost
    table), a goal no camera move detects, a goal set no flight can find on the battery
    (naming the goal and why), an instance too large for the exact search, or a search that
    found no plan within `time_limit_s`."""
    t0 = time.perf_counter()
    tables, gs = prepare(model, wind_level, layout, "the optimum")
    deadline = t0 + time_limit_s
    n_states = tables.grid.n_cells << gs.n_goals
    if n_states > MAX_STATES:
        # too large for the exact search: CP-SAT on the sighting graph (planners.cpsat)
        return cpsat_optimum(tables, gs, t0=t0, time_limit_s=time_limit_s)
    h = sighting_bounds(tables, gs)
    if tables.charger < 0 and n_states > COMPILED_STATES:
        found, solver = _search_compiled(tables, gs, h), "A* (numba)"
    else:
        found, solver = label_setting(tables, gs, h, deadline=deadline), "label setting"
    if found.actions is None:
        _no_plan(tables, gs, h, found, deadline, time_limit_s)
    relaxed = None
    plan = found
    if _reuses_a_pair(tables, found.actions) or not _replays(tables, found.actions):
        relaxed = found.energy
        plan = label_setting(tables, gs, h, prune=True, deadline=deadline,
                             lower=found.energy)
        solver += ", pruning rule"
        if plan.actions is None:
            _no_plan(tables, gs, h, plan, deadline, time_limit_s)
    rollout = fly(tables, plan.actions, policy=POLICY)
    if rollout.termination != Termination.all_found.name or rollout.energy != plan.energy:
        raise AssertionError(f"the optimum's plan replays to {rollout.termination} with "
                             f"{rollout.energy!r} %, not all_found with {plan.energy!r} %")
    proven = plan.complete and found.complete and gs.exact
    return Optimum(rollout=rollout, proven=proven,
                   lower_bound=plan.energy if proven else min(plan.lower_bound, rollout.energy),
                   solver=solver, seconds=time.perf_counter() - t0, actions=plan.actions,
                   relaxed_energy=relaxed, labels_exact=gs.exact, note=gs.why_not)


# -- 1. label setting (the reference) ---------------------------------------------------------

def label_setting(tables: WorldTables, gs: GoalSets, h: np.ndarray | None = None, *,
                  prune: bool = False, deadline: float = math.inf,
                  lower: float = 0.0) -> _Search:
    """A* label setting over (cell, goals found) with Pareto labels (energy, battery)
    and, with `prune`, the used (cell, action) pairs (see the module docstring).

    `h` (n_goals, n_cells) the cheapest energy from each cell to a move that sees each goal
    (`sighting_bounds`; None: zero). Stops at `deadline` (time.perf_counter) with no plan
    and the bound reached so far."""
    if h is None:
        h = np.zeros((gs.n_goals, tables.grid.n_cells))
    nxt = tables.next_cell.tolist()
    costs = tables.costs.tolist()
    found = gs.found.tolist()
    valid = (tables.base_mask.astype(bool) & (tables.next_cell >= 0)).tolist()
    n_valid = tables.base_mask.sum(axis=1).tolist()
    full, charger, unlimited = gs.full, tables.charger, tables.unlimited
    full_battery = tables.full_battery_pct
    hcol = h.T.tolist()  # hcol[cell][goal]

    def bound(cell: int, have: int) -> float:
        row = hcol[cell]
        return max((row[g] for g in range(gs.n_goals) if not have >> g & 1), default=0.0)

    # label i: parents[i], actions[i]; heap entries (f, energy, -battery, i, cell, set, used)
    parents: list[int] = [-1]
    actions: list[int] = [-1]
    start = tables.start
    heap = [(bound(start, 0), 0.0, -full_battery, 0, start, 0, frozenset())]
    popped: dict[tuple[int, int], list] = {}
    f_reached = max(lower, heap[0][0])
    pops = 0
    while heap:
        f, energy, neg_battery, i, cell, have, used = heapq.heappop(heap)
        f_reached = max(f_reached, f)
        pops += 1
        if pops % 4096 == 0 and time.perf_counter() > deadline:
            return _Search(None, math.inf, f_reached, False)
        battery = -neg_battery
        if have == full:
            return _Search(_backtrack(parents, actions, i), energy, energy, True)
        before = popped.setdefault((cell, have), [])
        if any(b >= battery and u <= used for b, u in before):
            continue  # dominated by a popped label of no more energy
        before.append((battery, used))
        for a in range(len(costs[cell])):
            if not valid[cell][a] or (prune and (cell, a) in used):
                continue
            cost = costs[cell][a]
            e2, b2, dst = energy + cost, battery - cost, nxt[cell][a]
            if b2 <= 0.0 and not unlimited:
                continue  # rule 5 ends the flight before rule 6 can count a goal
            s2 = have | found[cell][a]
            u2 = used | {(cell, a)} if prune else used
            if s2 != full:
                if dst == charger:
                    b2 = full_battery  # rule 7
                if prune and sum(c == dst for c, _ in u2) >= n_valid[dst]:
                    continue  # rule 8: no action left in dst
            if unlimited:
                b2 = full_battery  # the battery never binds: labels differ by energy only
            parents.append(i)
            actions.append(a)
            heapq.heappush(heap, (e2 + bound(dst, s2), e2, -b2, len(parents) - 1, dst, s2,
                                  u2))
    return _Search(None, math.inf, math.inf, True)


def _backtrack(parents: list[int], actions: list[int], i: int) -> list[int]:
    out = []
    while parents[i] >= 0:
        out.append(actions[i])
        i = parents[i]
    return out[::-1]


def _replays(tables: WorldTables, actions: list[int]) -> bool:
    ro = fly(tables, actions, policy=POLICY)
    return ro.termination == Termination.all_found.name and ro.steps == len(actions)


def _reuses_a_pair(tables: WorldTables, actions: list[int]) -> bool:
    cell, seen = tables.start, set()
    for a in actions:
        if (cell, a) in seen:
            return True
        seen.add((cell, a))
        cell = int(tables.next_cell[cell, a])
    return False


# -- the compiled fast path (no charger) -------------------------------------------------------

def _search_compiled(tables: WorldTables, gs: GoalSets, h: np.ndarray | None = None
                     ) -> _Search:
    """The search of `label_setting` without a charger, compiled (one label per state);
    `h` as there (`sighting_bounds`; None: computed here)."""
    valid = (tables.base_mask.astype(bool) & (tables.next_cell >= 0))
    nxt = np.where(valid, tables.next_cell, -1).astype(np.int64)
    h = sighting_bounds(tables, gs) if h is None else h
    energy, end, parent, action = _astar_compiled(
        nxt, np.ascontiguousarray(tables.costs, np.float64), gs.found, tables.start,
        gs.n_goals, tables.full_battery_pct, tables.unlimited,
        np.ascontiguousarray(np.asarray(h, np.float64).T))
    if end < 0:
        return _Search(None, math.inf, math.inf, True)
    out = []
    s = end
    while parent[s] >= 0:
        out.append(int(action[s]))
        s = parent[s]
    return _Search(out[::-1], float(energy), float(energy), True)


@njit(cache=True)
def _bound(hcol, cell, have, n_goals):
    """The energy still needed from `cell` with goal set `have`: the farthest missing goal's
    cheapest sighting (`label_setting`'s bound)."""
    b = 0.0
    for g in range(n_goals):
        if not (have >> g) & 1 and hcol[cell, g] > b:
            b = hcol[cell, g]
    return b


@njit(cache=True)
def _astar_compiled(nxt, costs, found, start, n_goals, full_battery, unlimited, hcol):
    """A* over states cell·2^G + set (lazy binary heap keyed by energy + `_bound`; `hcol`
    (n_cells, n_goals) the sighting bounds): the label setting without a charger, where one
    label per state suffices. The bound is consistent, so a state's first pop is final.
    Returns (energy, end state or −1, parent state (−1 at the start), action into each
    state)."""
    n, n_actions = nxt.shape
    n_sets = 1 << n_goals
    full = n_sets - 1
    n_states = n * n_sets
    dist = np.full(n_states, np.inf)
    battery = np.zeros(n_states)
    parent = np.full(n_states, -1, np.int32)
    action = np.full(n_states, -1, np.int8)
    done = np.zeros(n_states, np.bool_)
    cap = 1024
    heap_f = np.empty(cap)
    heap_s = np.empty(cap, np.int64)
    size = 0
    s0 = start * n_sets
    dist[s0] = 0.0
    battery[s0] = full_battery
    heap_f[0], heap_s[0], size = _bound(hcol, start, 0, n_goals), s0, 1
    while size > 0:
        s = heap_s[0]
        size -= 1  # pop: move the last entry to the root and sift it down
        lf, ls = heap_f[size], heap_s[size]
        i = 0
        while True:
            c = 2 * i + 1
            if c >= size:
                break
            if c + 1 < size and heap_f[c + 1] < heap_f[c]:
                c += 1
            if heap_f[c] >= lf:
                break
            heap_f[i], heap_s[i] = heap_f[c], heap_s[c]
            i = c
        if size > 0:
            heap_f[i], heap_s[i] = lf, ls
        if done[s]:
            continue  # an older entry of a state popped before
        done[s] = True
        e = dist[s]
        have = s % n_sets
        if have == full:
            return e, s, parent, action
        cell = s // n_sets
        for a in range(n_actions):
            dst = nxt[cell, a]
            if dst < 0:
                continue
            e2 = e + costs[cell, a]
            b2 = battery[s] - costs[cell, a]
            if b2 <= 0.0 and not unlimited:
                continue
            have2 = have | found[cell, a]
            s2 = dst * n_sets + have2
            if done[s2] or e2 >= dist[s2]:
                continue
            dist[s2], battery[s2] = e2, b2
            parent[s2], action[s2] = s, a
            f2 = e2 + _bound(hcol, dst, have2, n_goals)
            if size == cap:  # grow the heap
                cap *= 2
                grown_f, grown_s = np.empty(cap), np.empty(cap, np.int64)
                grown_f[:size], grown_s[:size] = heap_f[:size], heap_s[:size]
                heap_f, heap_s = grown_f, grown_s
            i = size  # push: sift up
            size += 1
            while i > 0:
                p = (i - 1) // 2
                if heap_f[p] <= f2:
                    break
                heap_f[i], heap_s[i] = heap_f[p], heap_s[p]
                i = p
            heap_f[i], heap_s[i] = f2, s2
    return np.inf, -1, parent, action


# -- what to tell a user whose goals cannot all be found ------------------------------------

def _no_plan(tables: WorldTables, gs: GoalSets, h: np.ndarray, found: _Search,
             deadline: float, time_limit_s: float) -> None:
    if not found.complete:
        raise WindscoutError(
            f"the exact optimum found no plan within --time-limit {time_limit_s:g} s "
            f"(lower bound {found.lower_bound:.2f} %); allow more time")
    reach = h[:, tables.start]
    battery = "an unlimited battery" if tables.unlimited else (
        f"one battery ({tables.full_battery_pct:g} %)" if tables.charger < 0 else
        f"a battery of {tables.full_battery_pct:g} % recharged at the charger")
    for g in range(gs.n_goals):
        alone = GoalSets(np.where(gs.seen_by(g), 1, 0).astype(np.int64), 1, gs.exact)
        if label_setting(tables, alone, h[g:g + 1], deadline=deadline).actions is None:
            raise WindscoutError(
                f"goal {g} cannot be reached on {battery}: its cheapest sighting from the "
                f"start costs {reach[g]:.1f} % and every flight empties the battery first")
    raise WindscoutError(f"each goal can be reached alone, but no flight finds all "
                         f"{gs.n_goals} goals on {battery}")


__all__ = ["EXTRA_KEYS", "POLICY", "Optimum", "gap_pct", "label_setting", "optimum_or_reason",
           "sighting_bounds", "solve_optimum"]
