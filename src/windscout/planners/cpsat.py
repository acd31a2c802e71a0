"""CP-SAT on the sighting graph: an optimum for instances the exact search cannot take, and
the best objects-per-battery ceiling (the issue "How good is a plan", items 1 and 2).

The exact search (`planners.optimum`) plans over (cell, goals found): 2^goals states per
cell. Here the grid is summarised by a small complete graph instead, and OR-Tools CP-SAT
solves that graph (as in OR-Tools' examples, in named steps):

1. The sighting graph. A goal is found from any move whose detections find it
   (`goal_sets(tables).found`), so each goal is a SET of nodes, one per (goal, sighting
   move). The arc u → v costs the grid's shortest-path energy from the cell u's move ends
   in to the cell v's move starts from, plus v's move (Dijkstra on `tables.costs` and
   `next_cell`); 0 where u and v are the same move (it finds both goals). The start is the
   depot; a flight ends anywhere (the arc back to the depot costs 0).
2. The plan model: `AddCircuit` over optional nodes, exactly one node per goal (the
   optimum) or at most one (the ceiling: most goals), the battery as a constraint on the
   total (no charger: the whole flight runs on one battery, so total < FULL_BATTERY_PCT;
   the charger, a resource along the tour, is NOT modelled: `solve_cpsat` refuses it).
   Large instances keep only `NODE_BUDGET` nodes (the sighting moves best placed between
   the other goals); the goal order CP-SAT returns is then re-optimised over EVERY
   sighting move of each goal by dynamic programming (`_refine`).
3. Replay: the tour is expanded into grid moves (each leg a shortest path that avoids the
   (cell, action) pairs already flown, the pruning rule; a goal already found on the way
   is skipped) and flown with `world.rollout.fly`. What replays is what is reported.

Bounds. The graph ignores goals found incidentally on the way, so a plan is an upper
bound. The bound reported is one of the GRID problem: any flight that finds every goal,
taken at the first move that sees each goal, is a path through the goal CLUSTERS whose arc
g → g' costs at least the least arc between any node of g and any node of g' (0 where one
move sees both), with the battery dropped. CP-SAT solves that clustered graph (goals + 1
nodes, costs rounded down) and its best bound, or its optimum, is a lower bound on the
energy (`Optimum.lower_bound`) and, for the ceiling, an upper bound on the goals one
battery can find (`Ceiling.upper_bound`); it is never lower than the exact search's A*
sighting bound from the start (`sighting_bounds`). `proven` is true only where the plan
meets that bound. As in `planners.optimum`, a bound over goal sets is one over labels only
where `GoalSets.exact`.
"""

from __future__ import annotations

import heapq
import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from ortools.sat.python import cp_model
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from windscout.errors import WindscoutError
from windscout.planners.goal_sets import GoalSets
from windscout.planners.instance import (
    POLICY,
    Optimum,
    prepare,
    sighting_bounds,
)
from windscout.world import Rollout, SurveyModel, Termination, WorldTables, fly

SOLVER = "cp-sat"
CEILING_POLICY = "ceiling"
# Integer units per battery percent in the CP-SAT models (costs are 0.1-10 %).
SCALE = 100_000
# The most sighting nodes the plan model keeps; more than this are reduced per goal.
NODE_BUDGET = 160
# The record keys `Ceiling.record` adds to `Rollout.as_dict()`.
CEILING_KEYS = ("found", "upper_bound", "proven", "solver", "seconds")


# -- 1. the sighting graph --------------------------------------------------------------------

@dataclass(frozen=True)
class SightingGraph:
    """One node per (goal, sighting move): `goal`, `cell`, `action`, `end` (the cell the
    move reaches), `cost` (battery %), `move` (cell·A + action) per node; `dist` (S, n) the
    least energy from each source cell (`row[cell]`: the start and every end) to every
    cell; `h` (goals, n) `sighting_bounds`."""

    goal: np.ndarray
    cell: np.ndarray
    action: np.ndarray
    end: np.ndarray
    cost: np.ndarray
    move: np.ndarray
    dist: np.ndarray
    row: dict[int, int]
    h: np.ndarray
    start: int
    n_goals: int

    def nodes_of(self, g: int) -> np.ndarray:
        return np.flatnonzero(self.goal == g)

    def from_start(self, v: np.ndarray) -> np.ndarray:
        """Energy of the start → v legs (the leg and v's move)."""
        return self.dist[self.row[self.start], self.cell[v]] + self.cost[v]

    def arcs(self, u: np.ndarray, v: np.ndarray) -> np.ndarray:
        """(len(u), len(v)) energy of the u → v legs; 0 where u and v are one move."""
        rows = np.array([self.row[int(e)] for e in self.end[u]], np.int64)
        out = self.dist[rows][:, self.cell[v]] + self.cost[v][None, :]
        out[self.move[u][:, None] == self.move[v][None, :]] = 0.0
        return out


def sighting_graph(tables: WorldTables, gs: GoalSets) -> SightingGraph:
    """The graph of step 1 (module docstring) from the tables and their goal sets."""
    n, n_actions = tables.next_cell.shape
    valid = tables.base_mask.astype(bool) & (tables.next_cell >= 0)
    goal, cell, action = [], [], []
    for g in range(gs.n_goals):
        c, a = np.nonzero(gs.seen_by(g) & valid)
        goal.append(np.full(len(c), g))
        cell.append(c)
        action.append(a)
    goal, cell, action = (np.concatenate(x).astype(np.int64) for x in (goal, cell, action))
    end = tables.next_cell[cell, action].astype(np.int64)
    src, act = np.nonzero(valid)
    graph = csr_matrix((np.maximum(tables.costs[src, act], 1e-300),
                        (src, tables.next_cell[src, act])), shape=(n, n))
    sources = np.unique(np.concatenate([[tables.start], end]))
    return SightingGraph(goal=goal, cell=cell, action=action, end=end,
                         cost=np.asarray(tables.costs[cell, action], np.float64),
                         move=cell * n_actions + action,
                         dist=dijkstra(graph, indices=sources),
                         row={int(c): i for i, c in enumerate(sources)},
                         h=sighting_bounds(tables, gs), start=tables.start,
                         n_goals=gs.n_goals)


def cluster_arcs(graph: SightingGraph) -> np.ndarray:
    """(goals + 1, goals + 1) the least energy between goal clusters (index 0 the start,
    goal g at g + 1; into the start 0): the relaxation of the bounds (module docstring)."""
    k = graph.n_goals
    out = np.zeros((k + 1, k + 1))
    out[0, 1:] = graph.h[:, graph.start]
    for g in range(k):
        mine = graph.nodes_of(g)
        reach = graph.dist[[graph.row[int(e)] for e in graph.end[mine]]].min(axis=0)
        for g2 in range(k):
            if g2 != g:
                theirs = graph.nodes_of(g2)
                shared = np.intersect1d(graph.move[mine], graph.move[theirs]).size > 0
                out[g + 1, g2 + 1] = 0.0 if shared else float(
                    (reach[graph.cell[theirs]] + graph.cost[theirs]).min())
    return out


def _candidates(graph: SightingGraph, budget: int) -> np.ndarray:
    """The nodes the plan model keeps: all within `budget`, else per goal those cheapest
    to pass through on the way between the other goals (and the start)."""
    if len(graph.goal) <= budget:
        return np.arange(len(graph.goal))
    per_goal = max(2, budget // graph.n_goals)
    into = np.stack([graph.dist[[graph.row[int(e)] for e in graph.end[graph.nodes_of(g)]]]
                     .min(axis=0) for g in range(graph.n_goals)])  # (goals, n)
    keep = []
    for g in range(graph.n_goals):
        mine = graph.nodes_of(g)
        others = [o for o in range(graph.n_goals) if o != g]
        # the cheaper of reaching this node from goal o and reaching goal o from it
        via = np.minimum(into[others][:, graph.cell[mine]], graph.h[others][:, graph.end[mine]])
        score = graph.cost[mine] + via.sum(axis=0) + graph.from_start(mine)
        keep.append(mine[np.argsort(score, kind="stable")[:per_goal]])
    return np.concatenate(keep)


# -- 2. the circuit model ---------------------------------------------------------------------

@dataclass
class _Tour:
    """What one circuit solve returns: the nodes in flight order (None: no solution),
    the objective, CP-SAT's bound on it and its status name."""

    order: list[int] | None
    objective: float
    bound: float
    status: str


def _solve_circuit(start_cost: np.ndarray, arcs: np.ndarray, goal: np.ndarray, *,
                   prize: bool, cap: float | None, time_limit_s: float,
                   round_down: bool = False) -> _Tour:
    """CP-SAT over nodes 1..N (depot 0 the start): `start_cost` (N,) depot → node,
    `arcs` (N, N) node → node (arcs within one goal are left out), node i belongs to
    `goal[i]`. Without `prize` every goal gets exactly one node and the energy is
    minimised; with `prize` at most one and the goals are maximised (then the energy).
    `cap`: the total energy must stay strictly below it (None: no battery). Costs are
    rounded up (a plan's battery is never underestimated), or down with `round_down` (a
    relaxation, for the bounds)."""
    rnd = np.floor if round_down else np.ceil
    c0 = rnd(start_cost * SCALE).astype(np.int64)
    c = rnd(np.where(np.isfinite(arcs), arcs, 0.0) * SCALE).astype(np.int64)
    n = len(goal)
    # variables: one literal per arc
    model = cp_model.CpModel()
    circuit, terms = [], []
    skip = [model.NewBoolVar(f"skip{i}") for i in range(n)]
    for i in range(n):
        if not np.isfinite(start_cost[i]):
            model.Add(skip[i] == 1)
            continue
        lit = model.NewBoolVar(f"s>{i}")
        circuit.append((0, i + 1, lit))
        terms.append((int(c0[i]), lit))
        circuit.append((i + 1, 0, model.NewBoolVar(f"{i}>e")))
        circuit.append((i + 1, i + 1, skip[i]))
        for j in range(n):
            if goal[j] != goal[i] and np.isfinite(arcs[i, j]) and np.isfinite(start_cost[j]):
                lit = model.NewBoolVar(f"{i}>{j}")
                circuit.append((i + 1, j + 1, lit))
                terms.append((int(c[i, j]), lit))
    if prize:  # the empty flight; else a circuit could leave the depot out
        stay = model.NewBoolVar("stay")
        circuit.append((0, 0, stay))
        for lit in skip:
            model.AddImplication(stay, lit)
    # constraints: the tour, one node per goal, the battery
    model.AddCircuit(circuit)
    goals = np.unique(goal)
    for g in goals:
        visits = [skip[i].Not() for i in np.flatnonzero(goal == g)]
        if prize:
            model.Add(sum(visits) <= 1)
        else:
            model.AddExactlyOne(visits)
    energy = sum(k * lit for k, lit in terms)
    cap_int = None
    if cap is not None:
        cap_int = math.floor(cap * SCALE) if round_down else math.ceil(cap * SCALE) - 1
        model.Add(energy <= cap_int)
    # objective
    big = sum(k for k, _ in terms) + 1
    found = sum(s.Not() for s in skip)
    if prize:
        model.Maximize(found if round_down else found * big - energy)
    else:
        model.Minimize(energy)
    # a hint: the nearest unvisited goal next, while the battery lasts
    on = _greedy(c0, c, goal, cap_int if cap is not None else None, finite=np.isfinite(arcs))
    for t, h, lit in circuit:
        model.AddHint(lit, (t, h) in on or (t == h and t != 0 and t - 1 not in on.nodes)
                      or (t == h == 0 and not on.nodes))
    # solve
    solver = cp_model.CpSolver()
    solver.parameters.max_time_in_seconds = max(time_limit_s, 0.01)
    # One worker and a fixed seed: the same instance gives the same plan whenever the search
    # ends by itself (status OPTIMAL); a search stopped by the time limit depends on how far
    # this machine got, and says so (proven false, the bound beside it).
    solver.parameters.num_workers = 1
    solver.parameters.random_seed = 0
    status = solver.Solve(model)
    name = solver.StatusName(status)
    bound = solver.BestObjectiveBound()
    if prize and not round_down:
        bound = math.floor(bound / big) if math.isfinite(bound) else bound
    elif not prize:
        bound /= SCALE
    # read the solution
    if status not in (cp_model.OPTIMAL, cp_model.FEASIBLE):
        if status != cp_model.INFEASIBLE and on.nodes and (
                prize or len({goal[i] for i in on.nodes}) == len(goals)):
            # no solution in time: the hint itself, which keeps every constraint
            succ = dict(on)
            order, at = [], succ[0]
            while at != 0:
                order.append(at - 1)
                at = succ[at]
            return _Tour(order, math.nan, bound, f"{name} (greedy tour)")
        return _Tour(None, math.inf, bound, name)
    succ = {t: h for t, h, lit in circuit if t != h and solver.BooleanValue(lit)}
    order, at = [], succ.get(0, 0)
    while at != 0:
        order.append(at - 1)
        at = succ[at]
    objective = solver.ObjectiveValue()
    if prize and not round_down:
        objective = len(order)
    elif not prize:
        objective /= SCALE
    return _Tour(order, objective, bound, name)


class _Arcs(set):
    """The arcs of a hinted tour (depot 0, node i at i + 1) and its nodes."""

    nodes: set


def _greedy(c0: np.ndarray, c: np.ndarray, goal: np.ndarray, cap: int | None, *,
            finite: np.ndarray) -> _Arcs:
    arcs, done, at, spent = _Arcs(), set(), -1, 0
    arcs.nodes = set()
    while True:
        cost = (c0 if at < 0 else c[at]).astype(np.float64)
        ok = np.array([goal[j] not in done for j in range(len(goal))])
        if at >= 0:
            ok &= finite[at] & (goal != goal[at])
        if cap is not None:
            ok &= spent + cost <= cap
        if not ok.any():
            break
        j = int(np.where(ok, cost, np.inf).argmin())
        arcs.add((at + 1, j + 1))
        arcs.nodes.add(j)
        done.add(goal[j])
        spent += int(cost[j])
        at = j
    if at >= 0:
        arcs.add((at + 1, 0))
    return arcs


def _refine(graph: SightingGraph, goals: list[int]) -> tuple[list[int], float]:
    """The best node of EVERY sighting move of each goal for a fixed goal order (dynamic
    programming over the layers): the nodes and their energy in the graph."""
    layers = [graph.nodes_of(g) for g in goals]
    if not layers:
        return [], 0.0
    acc = graph.from_start(layers[0])
    back = []
    for prev, nxt in zip(layers, layers[1:]):
        total = acc[:, None] + graph.arcs(prev, nxt)
        back.append(total.argmin(axis=0))
        acc = total.min(axis=0)
    i = int(acc.argmin())
    best = float(acc[i])
    chosen = [i]
    for b in reversed(back):
        chosen.append(int(b[chosen[-1]]))
    chosen.reverse()
    return [int(layer[k]) for layer, k in zip(layers, chosen)], best


def _improve(graph: SightingGraph, goals: list[int], deadline: float
             ) -> tuple[list[int], float]:
    """Or-opt on the goal order, each order scored by `_refine` (every sighting move):
    move one goal to another place while that lowers the energy and time is left."""
    nodes, best = _refine(graph, goals)
    better = True
    while better and time.perf_counter() < deadline:
        better = False
        for i in range(len(goals)):
            for j in range(len(goals)):
                if i == j or time.perf_counter() > deadline:
                    continue
                trial = goals[:i] + goals[i + 1:]
                trial.insert(j, goals[i])
                n2, e2 = _refine(graph, trial)
                if e2 < best - 1e-9:
                    goals, nodes, best, better = trial, n2, e2, True
    return nodes, best


# -- 3. expansion into grid moves and replay --------------------------------------------------

def _route(tables: WorldTables, src: int, dst: int, used: set) -> list[int] | None:
    """The least-energy actions from `src` to `dst` that fly no pair in `used`."""
    if src == dst:
        return []
    nxt, costs = tables.lists[0], tables.lists[1]
    mask = tables.base_mask
    best = {src: 0.0}
    prev: dict[int, tuple[int, int]] = {}
    heap = [(0.0, src)]
    while heap:
        e, cell = heapq.heappop(heap)
        if cell == dst:
            out = []
            while cell != src:
                cell, a = prev[cell]
                out.append(a)
            return out[::-1]
        if e > best[cell]:
            continue
        for a, to in enumerate(nxt[cell]):
            if to < 0 or not mask[cell, a] or (cell, a) in used:
                continue
            e2 = e + costs[cell][a]
            if e2 < best.get(to, math.inf):
                best[to], prev[to] = e2, (cell, a)
                heapq.heappush(heap, (e2, to))
    return None


def _expand(tables: WorldTables, gs: GoalSets, graph: SightingGraph,
            nodes: list[int]) -> list[int]:
    """The grid actions of a tour: each leg routed around the pairs already flown; a node
    whose goal was found on the way is skipped; the plan stops once its goals are found."""
    found = gs.found
    target = 0
    for v in nodes:
        target |= 1 << int(graph.goal[v])
    cell, have, used, actions = tables.start, 0, set(), []
    for v in nodes:
        if have >> int(graph.goal[v]) & 1:
            continue
        leg = _route(tables, cell, int(graph.cell[v]), used)
        if leg is None:
            raise WindscoutError(f"the CP-SAT tour cannot be flown: no leg to cell "
                                 f"{tables.grid.cell(int(graph.cell[v]))} avoids the "
                                 "(cell, action) pairs already flown")
        for a in [*leg, int(graph.action[v])]:
            if (cell, a) in used:
                break  # only a move that was flown: its goal is found
            used.add((cell, a))
            actions.append(a)
            have |= int(found[cell, a])
            cell = int(tables.next_cell[cell, a])
            if have & target == target:
                return actions
    return actions


# -- the two solvers --------------------------------------------------------------------------

def solve_cpsat(model: SurveyModel, wind_level: float, layout: int = 0, *,
                time_limit_s: float = 60.0) -> Optimum:
    """A least-energy flight that finds every goal, by CP-SAT on the sighting graph (module
    docstring), with a lower bound of the grid problem. Not modelled: the charger (refused
    unless the battery is unlimited). Raises `WindscoutError` as `solve_optimum` does, and
    where CP-SAT finds no tour within `time_limit_s`."""
    t0 = time.perf_counter()
    tables, gs = prepare(model, wind_level, layout, "CP-SAT")
    return cpsat_optimum(tables, gs, t0=t0, time_limit_s=time_limit_s)


def cpsat_optimum(tables: WorldTables, gs: GoalSets, *, t0: float,
                  time_limit_s: float) -> Optimum:
    """`solve_cpsat` on tables already built (the fallback of `solve_optimum`), timed from
    `t0` (time.perf_counter)."""
    if tables.charger >= 0 and not tables.unlimited:
        raise WindscoutError(
            f"the instance is too large for the exact optimum and the CP-SAT optimum does "
            f"not model the charger at {tables.grid.cell(tables.charger)} (recharging along "
            "the tour); use fewer goals or cells, or world.charger=null")
    deadline = t0 + time_limit_s
    graph = sighting_graph(tables, gs)
    cap = None if tables.unlimited else tables.full_battery_pct
    # the lower bound: the clustered relaxation, no battery
    lower = _cluster_bound(graph, prize=False, cap=None, deadline=deadline, share=0.2)
    # the plan
    keep = _candidates(graph, NODE_BUDGET)
    tour = _solve_circuit(graph.from_start(keep), graph.arcs(keep, keep), graph.goal[keep],
                          prize=False, cap=cap,
                          time_limit_s=_left(deadline, 0.6))
    if tour.order is None:
        _no_tour(tour, time_limit_s, len(keep) < len(graph.goal), tables)
    nodes, _ = _improve(graph, [int(graph.goal[keep[i]]) for i in tour.order], deadline)
    actions = _expand(tables, gs, graph, nodes)
    rollout = fly(tables, actions, policy=POLICY)
    if rollout.termination != Termination.all_found.name:
        raise WindscoutError(f"the CP-SAT tour replays to {rollout.termination}, not "
                             "all_found (its legs were re-routed around pairs already flown)")
    lower = min(lower, rollout.energy)
    proven = gs.exact and rollout.energy <= lower + 1e-9
    reduced = len(keep) < len(graph.goal)
    note = (f"cp-sat {tour.status.lower()} on {len(keep)} of {len(graph.goal)} sighting "
            f"nodes{' (reduced), order re-optimised over all' if reduced else ''}; the plan "
            "ignores goals found en route (an upper bound); the bound is the clustered-goal "
            "relaxation of the grid problem")
    if not gs.exact:
        note += f"; goal sets are not exact: {gs.why_not}"
    return Optimum(rollout=rollout, proven=proven, lower_bound=lower, solver=SOLVER,
                   seconds=time.perf_counter() - t0, actions=actions,
                   labels_exact=gs.exact, note=note)


@dataclass
class Ceiling:
    """The most goals one battery can find at one wind (a clairvoyant flight: every goal's
    position known): `rollout` the replayed flight (policy "ceiling"), `found` its goals
    (labels), `goals` the layout's, `upper_bound` the most any one-battery flight can find
    (the clustered relaxation), `proven` found == upper_bound."""

    rollout: Rollout
    found: int
    goals: int
    upper_bound: int
    proven: bool
    solver: str
    seconds: float
    actions: list[int] = field(default_factory=list)
    note: str = ""

    @property
    def energy(self) -> float:
        return self.rollout.energy

    def record(self) -> dict[str, Any]:
        """The rollout record with `CEILING_KEYS` added (what `optimum --ceiling --json`
        writes)."""
        return {**self.rollout.as_dict(), "found": self.found,
                "upper_bound": self.upper_bound, "proven": self.proven,
                "solver": self.solver, "seconds": self.seconds}


_CEILINGS: dict[tuple[str, float, int], tuple[float, Ceiling]] = {}


def solve_ceiling(model: SurveyModel, wind_level: float, layout: int = 0, *,
                  time_limit_s: float = 60.0) -> Ceiling:
    """The most goals a flight finds on one battery (orienteering on the sighting graph:
    at most one node per goal, most goals, then least energy, total < one battery),
    replayed, with the bound. Cached in memory per (scenario, wind, layout); a result that
    is not proven is solved again when more time is allowed."""
    key = (model.cfg.model_dump_json(), float(wind_level), int(layout))
    cached = _CEILINGS.get(key)
    if cached is not None and (cached[1].proven or cached[0] >= time_limit_s):
        return cached[1]
    t0 = time.perf_counter()
    tables, gs = prepare(model, wind_level, layout, "CP-SAT")
    deadline = t0 + time_limit_s
    graph = sighting_graph(tables, gs)
    cap = None if tables.unlimited else tables.full_battery_pct
    upper = gs.n_goals if cap is None else int(_cluster_bound(
        graph, prize=True, cap=cap, deadline=deadline, share=0.2))
    keep = _candidates(graph, NODE_BUDGET)
    tour = _solve_circuit(graph.from_start(keep), graph.arcs(keep, keep), graph.goal[keep],
                          prize=True, cap=cap, time_limit_s=_left(deadline, 0.9))
    if tour.order is None:
        raise WindscoutError(f"CP-SAT found no flight within --time-limit {time_limit_s:g} s "
                             f"({tour.status}); allow more time")
    nodes, _ = _refine(graph, [int(graph.goal[keep[i]]) for i in tour.order])
    actions = _expand(tables, gs, graph, nodes)
    rollout = fly(tables, actions, policy=CEILING_POLICY)
    if rollout.termination not in (Termination.all_found.name,
                                   Termination.plan_done.name):
        raise WindscoutError(f"the ceiling's tour replays to {rollout.termination}")
    found = min(rollout.detected, gs.n_goals)
    upper = max(upper, found)  # labels can exceed goal sets only where they are inexact
    note = (f"cp-sat {tour.status.lower()} on {len(keep)} of {len(graph.goal)} sighting "
            "nodes; the bound is the clustered-goal relaxation on one battery")
    if tables.charger >= 0:
        note += "; the charger is not used (one battery)"
    if not gs.exact:
        note += f"; goal sets are not exact: {gs.why_not}"
    out = Ceiling(rollout=rollout, found=found, goals=gs.n_goals, upper_bound=upper,
                  proven=gs.exact and found >= upper, solver=SOLVER,
                  seconds=time.perf_counter() - t0, actions=actions, note=note)
    if len(_CEILINGS) >= 64:
        _CEILINGS.pop(next(iter(_CEILINGS)))
    _CEILINGS[key] = (time_limit_s, out)
    return out


# -- helpers ----------------------------------------------------------------------------------


def _left(deadline: float, share: float) -> float:
    return max(0.0, (deadline - time.perf_counter()) * share)


def _cluster_bound(graph: SightingGraph, *, prize: bool, cap: float | None,
                   deadline: float, share: float) -> float:
    """The clustered relaxation's bound: least energy (every goal) or most goals (within
    `cap`); the trivial bound where CP-SAT proves nothing in its time."""
    arcs = cluster_arcs(graph)
    tour = _solve_circuit(arcs[0, 1:], arcs[1:, 1:], np.arange(graph.n_goals), prize=prize,
                          cap=cap, time_limit_s=_left(deadline, share), round_down=True)
    if prize:
        return float(min(graph.n_goals, tour.bound)) if math.isfinite(tour.bound) else float(
            graph.n_goals)
    sighting = float(graph.h[:, graph.start].max())
    return max(sighting, tour.bound if math.isfinite(tour.bound) else 0.0)


def _no_tour(tour: _Tour, time_limit_s: float, reduced: bool, tables: WorldTables) -> None:
    if tour.status == "INFEASIBLE":
        where = " among the sighting moves kept" if reduced else ""
        raise WindscoutError(f"CP-SAT: no tour{where} finds every goal on one battery "
                             f"({tables.full_battery_pct:g} %)")
    raise WindscoutError(f"CP-SAT found no tour within --time-limit {time_limit_s:g} s "
                         f"({tour.status}); allow more time")


__all__ = ["CEILING_KEYS", "Ceiling", "SightingGraph", "cluster_arcs", "cpsat_optimum",
           "sighting_graph", "solve_ceiling", "solve_cpsat"]
