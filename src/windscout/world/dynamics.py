"""The rules of a survey flight, stated once (docs/model.md §4): frozen tables, an episode
state, `step`.

As in gymnax (`EnvParams`, `EnvState`, one pure `step_env`) and Gymnasium toy-text (`P[s][a]`):
`WorldTables` holds everything fixed for an episode — one scenario, one wind, one goal
layout — as arrays a planner can read; `EpisodeState` holds everything that changes; `step`
is the transition. The Gymnasium environment (env/survey.py), the compiled trainer
(agents/compiled.py, through the numba twin `world.compiled.compiled_step`), the baselines and
every planner call these and write no rule again.

One step, `step(tables, state, action)`, in this order:

    #  rule (docs/model.md §4)                                          reward           ends with
    0  the action is not an integer: TypeError; the episode has ended:
       ResetNeededError
    1  the action is out of range or pruned: InvalidActionError
    2  prune (cell, action) for the rest of the episode;
       steps += 1
    3  the move leaves the grid: the drone stays, flies and     left_domain      left_domain
       pays nothing
    4  otherwise fly: pay the move's cost (battery %), add      −cost
       its flight time, move to the next cell, credit the       + detection·new
       move's detections (one farther than match_radius
       from every label is a new label)
    5  battery at or below 0 (never with battery.unlimited):    + battery_empty  battery_empty
       the move drew only what was left: the energy it
       reports is the battery before it, and the battery is 0
       (its reward keeps the move's full cost)
    6  else every goal labelled                                 + all_found      all_found
    7  else entering the charger refills to FULL_BATTERY_PCT    + recharge
    8  then no valid action left in the new cell                + no_valid_actions
                                                                                 no_valid_actions
    9  not ended, and world.max_steps steps taken                                truncated

Rule 5 is the battery rule: the energy a flight reports always agrees with its battery
(with no recharge, energy = FULL_BATTERY_PCT − battery at the end), so no flight reports more
than a battery's worth on one battery. The reward of that move still charges its full cost:
like the paper's r_movement it stays a function of the move and the wind alone, not of a
battery level the Q-table (without battery bins) cannot see.

Winds that change with time (gusts) have no cost table (`tables.costs` is None): the cost of
a move is computed when it is flown, at the midpoint of the move at the flight time so far.

Energy, stated once (docs/model.md §2): `straight_costs` is what flying a straight piece
costs in the power model's units (its horizontal part by `PowerModel.lateral_cost` along its
heading in its wind, plus `climb_cost` per layer climbed and `climb_cost · descend_factor`
per layer descended); `battery_pct` turns those units into battery percent of a battery
holding `capacity` units. `SurveyModel.move_costs` builds the cost table of the grid's moves
with them, and the airsim backend costs the track it flew with them. `pct_to_joules` and
`joules_to_pct` convert battery percent of a `battery_wh` battery to joules and back (every
backend's `Telemetry` carries both).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from enum import IntEnum
from functools import cached_property
from typing import NamedTuple

import numpy as np

from windscout.config import FULL_BATTERY_PCT, RewardConfig
from windscout.errors import InvalidActionError, ResetNeededError
from windscout.physics import PowerModel, WindField
from windscout.world.grid import ACTION_NAMES, Grid
from windscout.world.labels import LabelSet
from windscout.world.perception import MovePerception

JOULES_PER_WH = 3600.0


def straight_costs(power: PowerModel, offsets_m: np.ndarray,
                   winds_of: Callable[[np.ndarray], np.ndarray], layers: np.ndarray,
                   climb_cost: float, descend_factor: float) -> np.ndarray:
    """(n,) cost, in the power model's units, of flying each straight piece `offsets_m`
    (n, 3) m: the lateral cost of its horizontal part along its heading (a piece with none
    costs nothing across), plus `climb_cost` per layer it climbs and `climb_cost ·
    descend_factor` per layer it descends. `layers` (n,) are the layers each climbs (> 0) or
    descends (< 0): ±1 for a grid move up or down, a flown piece's dz over the layer height.
    `winds_of(moving)` gives the (k, 2) m/s wind of the k pieces of the mask `moving` that
    move across (read only where it matters: a grid move's wind at its midpoint)."""
    dist = np.hypot(offsets_m[:, 0], offsets_m[:, 1])
    lateral = dist > 0
    cost = np.zeros(len(dist))
    if lateral.any():
        heading = offsets_m[lateral, :2] / dist[lateral, None]
        cost[lateral] = power.lateral_cost(heading, dist[lateral], winds_of(lateral))
    up, down = layers > 0, layers < 0
    cost[up] += climb_cost * layers[up]
    cost[down] -= climb_cost * descend_factor * layers[down]
    return cost


def battery_pct(cost: np.ndarray | float, capacity: float) -> np.ndarray | float:
    """Costs in the power model's units as battery percent of a battery of `capacity`
    units (`SurveyModel.capacity`)."""
    return cost * (FULL_BATTERY_PCT / capacity)


def pct_to_joules(energy_pct: float, battery_wh: float) -> float:
    """Battery percent of a `battery_wh` battery in joules."""
    return energy_pct / FULL_BATTERY_PCT * (battery_wh * JOULES_PER_WH)


def joules_to_pct(energy_j: float, battery_wh: float) -> float:
    """Joules as battery percent of a `battery_wh` battery (`pct_to_joules` reversed)."""
    return FULL_BATTERY_PCT * energy_j / (battery_wh * JOULES_PER_WH)


class Termination(IntEnum):
    """How an episode ended; the names are the strings users see in info, records and files.

    `running` is the code of an episode that has not ended (never written to a file);
    `truncated` is the end by `world.max_steps` (Gymnasium's truncation, not a termination);
    `plan_done` ends a flight whose planner had no more moves (a sweep at its last cell)."""

    running = 0
    all_found = 1
    battery_empty = 2
    left_domain = 3
    no_valid_actions = 4
    truncated = 5
    plan_done = 6

    @property
    def terminal(self) -> bool:
        """An end of the MDP (Gymnasium `terminated`): bootstraps nothing."""
        return self in _TERMINAL

    def reward(self, rewards: RewardConfig) -> float:
        """The reward this ending adds on its step (0 for an ending that is not terminal):
        the `reward` field of the same name."""
        return float(getattr(rewards, self.name)) if self.terminal else 0.0


_TERMINAL = frozenset({Termination.all_found, Termination.battery_empty,
                       Termination.left_domain, Termination.no_valid_actions})
# The hot path reads plain module constants, not enum class attributes.
_RUNNING, _ALL_FOUND, _BATTERY_EMPTY, _LEFT_DOMAIN, _NO_VALID, _TRUNCATED = (
    Termination.running, Termination.all_found, Termination.battery_empty,
    Termination.left_domain, Termination.no_valid_actions, Termination.truncated)
NAMES = tuple(t.name for t in Termination)  # NAMES[code]: the string users see
IS_TERMINAL = tuple(t.terminal for t in Termination)  # IS_TERMINAL[code]


@dataclass(frozen=True, eq=False)
class WorldTables:
    """One scenario, one wind, one goal layout, as frozen tables (built by
    `SurveyModel.tables`, the one builder).

    Shapes: n = grid.n_cells, A = grid.n_actions. `costs` (n, A) battery percent per move
    (0 where the move leaves the grid), or None when the wind changes with time; `next_cell`
    (n, A) the cell each move reaches, −1 where it leaves; `distance_m` (n, A); `base_mask`
    (n, A) int8, the valid actions at the start of an episode; `perception` what every move
    detects (`perception.move(cell, action)`, (m, 2) ground positions in metres, and
    `detection_table` for all moves at once)."""

    grid: Grid
    wind_level: float
    wind_index: int
    wind: WindField
    layout: int
    costs: np.ndarray | None
    next_cell: np.ndarray
    distance_m: np.ndarray
    base_mask: np.ndarray
    start: int
    charger: int  # −1: no charger
    rewards: RewardConfig
    match_radius_m: float
    unlimited: bool
    max_steps: int | None
    ground_speed_mps: float
    perception: MovePerception
    cost_at: Callable[[int, int, float], float] | None = field(default=None, repr=False)
    full_battery_pct: float = FULL_BATTERY_PCT

    @cached_property
    def n_goals(self) -> int:
        return len(self.perception.balls)

    @cached_property
    def n_actions(self) -> int:
        return self.next_cell.shape[1]

    @property
    def detection_table(self) -> tuple[np.ndarray, np.ndarray]:
        """Every move's detections at once: `offsets` (n·A + 1,) into `positions` (m, 2);
        move (c, a) owns positions[offsets[c·A + a] : offsets[c·A + a + 1]]."""
        return self.perception.table()

    @cached_property
    def found_bits(self) -> np.ndarray:
        """(n, A) int64: bit g set where the move detects something within `match_radius_m`
        of goal g. The one definition of "goal g is found": once a move flown so far has
        such a detection (the found-set state of the learners, agents/tabular.py)."""
        offsets, positions = self.detection_table
        balls = self.perception.balls.positions_m
        bits = np.zeros(len(offsets) - 1, np.int64)
        if len(positions) and len(balls):
            dx = positions[:, None, 0] - balls[None, :, 0]
            dy = positions[:, None, 1] - balls[None, :, 1]
            near = dx * dx + dy * dy <= self.match_radius_m * self.match_radius_m
            weights = np.left_shift(np.int64(1), np.arange(len(balls), dtype=np.int64))
            move_of = np.repeat(np.arange(len(bits)), np.diff(offsets))
            np.bitwise_or.at(bits, move_of, (near * weights).sum(axis=1).astype(np.int64))
        return bits.reshape(self.next_cell.shape)

    @cached_property
    def reward_values(self) -> np.ndarray:
        """The rewards as one array, in the order the compiled step reads them."""
        r = self.rewards
        return np.array([r.detection, r.all_found, r.battery_empty, r.left_domain,
                         r.no_valid_actions, r.recharge], np.float64)

    def move_cost(self, cell: int, action: int, flight_time_s: float) -> float:
        """Battery percent of one move flown at `flight_time_s`: from `costs`, or for a wind
        that changes with time from `cost_at(cell, action, t)`, the wind at that moment."""
        if self.costs is not None:
            return float(self.costs[cell, action])
        return float(self.cost_at(cell, action, flight_time_s))

    @cached_property
    def lists(self) -> tuple[list, list | None, list, bytes]:
        """`next_cell`, `costs` (None when they change with time) and `distance_m` as
        Python lists, and a row of the mask with no valid action as bytes (rule 8 compares
        with it): the hot path of `step` and the CP-SAT model index lists, several times
        faster than numpy scalars."""
        costs = None if self.costs is None else self.costs.tolist()
        return (self.next_cell.tolist(), costs, self.distance_m.tolist(),
                bytes(self.next_cell.shape[1]))


@dataclass(slots=True, eq=False)
class EpisodeState:
    """Everything that changes in an episode. `path` lists the cells flown, start first;
    `battery_trace` the battery at each of them (on arrival); `detections` the new labels of
    each step (a step that leaves the grid adds to `detections`, not to `path`);
    `mask` (n, A) int8 C-contiguous, the valid actions (pruned pairs are 0), changed in place
    by `step` (through a flat view of its bytes: do not rebind it, `copy` the state)."""

    cell: int
    battery: float
    labels: LabelSet
    mask: np.ndarray
    path: list[int]
    battery_trace: list[float]
    detections: list[int] = field(default_factory=list)
    steps: int = 0
    flight_time_s: float = 0.0
    energy: float = 0.0
    recharges: int = 0
    termination: Termination = Termination.running
    # mask's bytes, flat: a Python index of one byte is several times faster than mask[c, a]
    flat_mask: memoryview = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.flat_mask = memoryview(self.mask).cast("B")  # raises unless C-contiguous

    def copy(self) -> EpisodeState:
        """An independent copy (a planner branching from this state)."""
        labels = LabelSet(self.labels.radius_m)
        labels.positions = list(self.labels.positions)
        return EpisodeState(self.cell, self.battery, labels, self.mask.copy(),
                            list(self.path), list(self.battery_trace),
                            list(self.detections), self.steps, self.flight_time_s,
                            self.energy, self.recharges, self.termination)

    @property
    def valid_actions(self) -> np.ndarray:
        """int8 (A,): the actions valid now."""
        return self.mask[self.cell]

    @property
    def remaining(self) -> list[int]:
        """Per cell, the number of valid actions left."""
        return np.count_nonzero(self.mask, axis=1).tolist()


class Transition(NamedTuple):
    """What one `step` did: its reward, how it ended the episode (or `running`), the
    battery percent it drew (the energy it reports), the new labels it found and whether
    it recharged."""

    reward: float
    termination: Termination
    cost: float
    new_detections: int
    recharged: bool


def _transition(fields: tuple, _new=tuple.__new__) -> Transition:
    # What `Transition(*fields)` builds, without its Python-level __new__ (the hot path).
    return _new(Transition, fields)


def initial_state(tables: WorldTables) -> EpisodeState:
    """The start of an episode: the start cell, a full battery, nothing found or pruned."""
    start = tables.start
    return EpisodeState(start, tables.full_battery_pct, LabelSet(tables.match_radius_m),
                        tables.base_mask.copy(), [start], [tables.full_battery_pct])


def step(tables: WorldTables, state: EpisodeState, action: int) -> Transition:
    """Fly `action` from `state` under the rules of the module docstring's table.

    Updates `state` in place (copy it first to branch) and returns the `Transition`.
    `action` is an int, a numpy integer or a 0-d integer array (what `Discrete.sample`
    gives); a bool, float or string is a TypeError, never rounded."""
    a = action if type(action) is int else action_index(action)
    if state.termination is not _RUNNING:
        raise ResetNeededError(f"the episode ended ({state.termination.name}); call reset() "
                               "before the next step")
    cell = state.cell
    next_cell, costs, distance, no_action = tables.lists
    n_actions = len(no_action)
    flat = state.flat_mask
    k = cell * n_actions + a
    if not 0 <= a < n_actions or not flat[k]:
        raise InvalidActionError(invalid_action_message(tables, state, a))
    flat[k] = 0  # rule 2
    state.steps += 1
    r = tables.rewards
    dst = next_cell[cell][a]
    termination = _RUNNING
    cost = 0.0
    new = 0
    recharged = False
    if dst < 0:  # rule 3: the drone stays, nothing is flown
        reward = r.left_domain
        termination = _LEFT_DOMAIN
    else:  # rule 4
        cost = costs[cell][a] if costs is not None else tables.move_cost(cell, a,
                                                                          state.flight_time_s)
        state.flight_time_s += distance[cell][a] / tables.ground_speed_mps
        before = state.battery
        state.battery -= cost
        found = tables.perception.move(cell, a)
        labels = state.labels
        new = labels.add(found) if len(found) else 0
        state.cell = dst
        state.path.append(dst)
        if state.battery <= 0.0 and not tables.unlimited:  # rule 5
            reward = -cost + r.detection * new + r.battery_empty
            cost = before
            state.battery = 0.0
            termination = _BATTERY_EMPTY
        else:
            reward = -cost + r.detection * new
            if len(labels.positions) >= tables.n_goals:  # rule 6
                reward += r.all_found
                termination = _ALL_FOUND
            else:
                if dst == tables.charger:  # rule 7
                    state.battery = tables.full_battery_pct
                    reward += r.recharge
                    recharged = True
                    state.recharges += 1
                start = dst * n_actions
                if flat[start:start + n_actions] == no_action:  # rule 8
                    reward += r.no_valid_actions
                    termination = _NO_VALID
    if (termination is _RUNNING and tables.max_steps is not None
            and state.steps >= tables.max_steps):  # rule 9
        termination = _TRUNCATED
    state.energy += cost
    if dst >= 0:
        state.battery_trace.append(state.battery)
    state.detections.append(new)
    state.termination = termination
    return _transition((float(reward), termination, cost, new, recharged))


def action_index(action) -> int:
    """`action` as a Python int: a numpy integer or a 0-d integer array is taken as its
    value; anything else (bool, float, string, a longer array) is a TypeError saying so."""
    if isinstance(action, np.ndarray) and action.shape == ():
        action = action[()]
    if isinstance(action, int | np.integer) and not isinstance(action, bool):
        return int(action)
    raise TypeError(f"an action is an integer index into the action space, got {action!r} "
                    f"({type(action).__name__})")


def invalid_action_message(tables: WorldTables, state: EpisodeState, a: int) -> str:
    """What to tell a caller whose action is not valid now, with the valid ones."""
    valid = [f"{i} ({ACTION_NAMES[i]})" for i in np.flatnonzero(state.mask[state.cell])]
    n = tables.n_actions
    if not 0 <= a < n:
        return f"action {a} is outside Discrete({n}); valid now: {valid}"
    return (f"action {a} ({ACTION_NAMES[a]}) was already taken from cell "
            f"{tables.grid.cell(state.cell)} this episode (pruned); valid now: {valid}")


__all__ = ["JOULES_PER_WH", "EpisodeState", "Termination", "Transition", "WorldTables",
           "action_index", "battery_pct", "initial_state", "invalid_action_message",
           "joules_to_pct", "pct_to_joules", "step", "straight_costs"]
