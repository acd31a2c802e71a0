"""A batch of survey environments stepped in lockstep, in numba (one env per lane;
docs/model.md §4).

`gymnasium.make_vec("windscout/planar-5x5-v0", num_envs=N)` (the default vectorization mode
of every windscout id, or `vectorization_mode="vector_entry_point"`) builds a
`SurveyVectorEnv`: N sub-environments ("lanes") of one scenario behind Gymnasium 1.x's
`VectorEnv` API. Each call to `step` runs one numba loop over the lanes, and each lane calls
`world.compiled.compiled_step` — the compiled statement of `world.dynamics.step`, the same
call the compiled trainer makes — so no rule is written here.

## Spaces
`single_observation_space` and `single_action_space` are the single environment's
(`MultiDiscrete([nx, ny, nz, 101, 5])`, `Discrete(A)`); `observation_space` is
`MultiDiscrete` of shape (N, 5) (int64) and `action_space` `MultiDiscrete([A] * N)`.

## Step
`step(actions)` takes N integer actions and returns (obs (N, 5) int64, rewards (N,) float64,
terminations (N,) bool, truncations (N,) bool, infos). Autoreset is Gymnasium 1.x's default,
`AutoresetMode.NEXT_STEP` (`metadata["autoreset_mode"]`): on the step after a lane's episode
ends, that lane ignores its action and resets, returning the new episode's first observation
with reward 0, terminated and truncated False and the reset's info. An action the lane's
mask forbids (pruned, or outside Discrete(A)) raises `InvalidActionError` naming the lane,
before any lane moves, so the batch is left as it was; actions that are not integers (a
float, bool or string array) are a `TypeError`, and `step` before the first `reset` a
`ResetNeededError`.

## Infos
A dict of arrays with one row per lane, the single env's keys (docs/model.md §4): action_mask (N, A)
int8, battery, energy, new_detections, detected, goals, position_m (N, 3), wind (N, 2),
wind_level, recharged, flight_time_s, layout; and for the single env's `termination` (None or
a name) `termination_code` (int8: 0 while running, else the `Termination` value, whose name is
`windscout.world.dynamics.NAMES[code]`), numbers being cheaper to batch than strings. Every
key holds a row for every lane, so there are no Gymnasium `_key` masks; after
`reset(options={"reset_mask": m})` the lanes outside `m` keep the rows of their last step.
The arrays are new at every call (the env keeps no view of them to write into later).
`action_masks()` gives the masks as bools (sb3-contrib's convention).

## Seeds, and the same episodes as a single env
`reset(seed=s)` seeds lane i with s + i (a list seeds lane by lane, None draws fresh
seeds), as `SyncVectorEnv` does. Lane i is then bit for bit `gymnasium.make(id)` reset with
seed s + i and stepped with the same actions, autoresets included (an autoreset is a reset
without a seed: the lane's episode count and generator go on, so the wind draws and goal
relocations of later episodes are those of the single env). Resets draw as
`SurveyEnv.reset` does, through the same function, `world.episode.draw_episode` (compiled
inside the loop for autoresets): the wind level, when the scenario draws one, is
`integers(len(levels))` from the lane's own `numpy.random.Generator` seeded as Gymnasium
seeds a single env, drawn in blocks of `WIND_DRAWS`; the goal layout is the episode's.
`options` (`wind`, `layout`) apply to that reset only, as on the single env, and
`reset_mask` resets only some lanes. tests/test_vector_env.py compares every lane with a
single env.

## Shared tables
All lanes read one set of tables: the cost table of each wind level and, per goal layout,
one detection table (relocating scenarios such as exploration-630 load each layout's tables
once, when the first lane reaches it, inside that `step`, and drop layouts no lane uses;
`layout_build_s` counts the seconds spent). Per lane there is only the episode state: cell,
battery, flight time, labels, steps and the pruning bits.

## Limits
Winds that change with time (`wind.kind: gusts`) have no cost table, and `compiled_step`
reads one: the vector env refuses them with a `ConfigError` (use `SyncVectorEnv` over
`gymnasium.make`). The vector env always uses the cached perception tables
(`perception_cache` is accepted and ignored: the episodes are the same). No rendering.

## Version History
* v0: initial version.
"""

from __future__ import annotations

import time
from types import SimpleNamespace
from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numba import njit

from windscout.config import (
    PAPER_WIND_LEVELS,
    ScenarioConfig,
    check_layout,
    check_wind_level,
    load_scenario,
)
from windscout.errors import ConfigError, InvalidActionError, ResetNeededError, WindscoutError
from windscout.physics import ConstantWind
from windscout.world import episode as episodes
from windscout.world.compiled import RUNNING, TERMINAL, TRUNCATED, compiled_step, mask_bits
from windscout.world.dynamics import invalid_action_message
from windscout.world.episode import (  # the compiled loop's: bound when it compiles
    WIND_DRAWS,
    draw_episode,
    layout_of,
    layout_period,
    wind_draws,
)
from windscout.world.model import SurveyModel

TOUCHED = 64  # cells a lane remembers flying from; a longer episode restores all its bits
MAX_NUM_ENVS = 65_536  # lanes of one vector env (a few kB each; checked before allocating)


class SurveyVectorEnv(VectorEnv):
    """N survey environments of one scenario, stepped in lockstep by one compiled loop.

    The contract (spaces, autoreset, infos, seeds, limits) is the module docstring's; the
    rules are `world.dynamics.step`, run through `world.compiled.compiled_step`.

    Arguments: `num_envs` (1 … `MAX_NUM_ENVS` = 65 536), and as `SurveyEnv`: `scenario` (a
    preset name or a YAML path), `overrides` (dotted keys), `config` (a ready
    `ScenarioConfig`)."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 1,
        scenario: str = "planar-5x5",
        overrides: dict[str, Any] | None = None,
        config: ScenarioConfig | None = None,
        render_mode: str | None = None,
        perception_cache: bool | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, int | np.integer) \
                or not 1 <= num_envs <= MAX_NUM_ENVS:
            raise WindscoutError(f"num_envs must be an integer in 1 ... {MAX_NUM_ENVS}, got "
                                 f"{num_envs!r}")
        if render_mode is not None:
            raise WindscoutError(f"render_mode {render_mode!r}: the vector env does not "
                                 "render; use gymnasium.make(id, render_mode='rgb_array')")
        del perception_cache  # the cached tables give the same episodes (SurveyEnv's doc)
        self.cfg = config if config is not None else load_scenario(scenario, overrides)
        self.model = SurveyModel(self.cfg)
        g = self.model.grid
        n = self.num_envs = int(num_envs)
        self.n_actions = g.n_actions
        self.single_action_space = spaces.Discrete(g.n_actions)
        self.single_observation_space = spaces.MultiDiscrete(
            [*g.shape, 101, len(PAPER_WIND_LEVELS)])
        self.action_space = batch_space(self.single_action_space, n)
        self.observation_space = batch_space(self.single_observation_space, n)

        # The scenario's constants, from the tables of its first wind and layout.
        wind = self.cfg.wind
        self._draw = wind.level is None  # each reset draws the wind from the lane's generator
        self._levels: list[float] = []
        self._level_rows: list[tuple] = []
        for level in ([wind.level] if not self._draw else wind.levels):
            self._add_level(check_wind_level(level, "wind.levels"))
        first = self._tables(self._levels[0], 0)
        self._first = first
        self._every = layout_period(self.cfg)
        self._base_bits = mask_bits(first.base_mask)
        self._world = (first.next_cell, first.distance_m, first.charger, first.reward_values,
                       first.match_radius_m * first.match_radius_m, first.unlimited,
                       -1 if first.max_steps is None else first.max_steps,
                       first.ground_speed_mps, first.full_battery_pct, self._base_bits,
                       first.start, np.ascontiguousarray(g.cells, np.int64),
                       np.ascontiguousarray(g.centres_m, np.float64), TERMINAL)

        # Per lane: the generator and its block of wind draws, and the episode state.
        self._rngs: list[np.random.Generator | None] = [None] * n
        self._draws = np.zeros((n, WIND_DRAWS), np.int64)
        self._next_draw = np.full(n, WIND_DRAWS, np.int64)
        self._drawn_out = np.zeros(1, np.bool_)  # set by the compiled loop: _refill is due
        self._episode = np.full(n, -1, np.int64)
        self._level = np.zeros(n, np.int64)
        self._layout = np.zeros(n, np.int64)
        self._slot = np.zeros(n, np.int64)
        self._cell = np.full(n, first.start, np.int64)
        self._battery = np.full(n, first.full_battery_pct)
        self._flight = np.zeros(n)
        self._n_labels = np.zeros(n, np.int64)
        self._steps = np.zeros(n, np.int64)
        self._bits = np.tile(self._base_bits, (n, 1))
        self._touched = np.zeros((n, TOUCHED), np.int64)
        self._pending = np.zeros(n, np.bool_)  # ended last step: resets on the next
        self._labels = np.zeros((n, 1, 2))
        self._layouts = np.zeros(0, np.int64)  # the loaded goal layouts, sorted (slot order)
        self._per_layout: dict[int, tuple] = {}  # layout -> offsets, positions, goals, labels
        self.layout_build_s = 0.0  # seconds spent building goal layouts' tables so far
        self._load_layouts([0])
        self._started = False
        self._out = _Outputs(n, g.n_actions)
        self._out.mask[:] = 0

    # -- the Gymnasium API ---------------------------------------------------------------

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None):
        """Reset every lane (or those of `options["reset_mask"]`); see the module docstring
        for seeds and options. Returns (obs (N, 5), infos)."""
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        unknown = set(options) - {"wind", "layout"}
        if unknown:
            raise WindscoutError(f"reset options {sorted(unknown)}: allowed are 'wind', "
                                 "'layout', 'reset_mask'")
        n = self.num_envs
        if mask is None:
            mask = np.ones(n, np.bool_)
        elif not (isinstance(mask, np.ndarray) and mask.dtype == np.bool_
                  and mask.shape == (n,) and mask.any()):
            raise WindscoutError(f"options['reset_mask'] must be a bool array of shape ({n},) "
                                 f"with at least one True, got {mask!r}")
        seeds = self._seeds(seed)
        if not self._started and not mask.all():
            raise WindscoutError("reset all lanes once (no reset_mask) before a partial reset")
        lanes = np.flatnonzero(mask)
        out = self._out.copy()  # the lanes not reset keep their rows
        if not options and self._started and all(seeds[i] is None for i in lanes):
            # an unseeded partial reset is an autoreset: the compiled path
            self._run(out, np.zeros(n, np.int64), mask.copy(), preset=False,
                      step_others=False)
        else:
            self._reset_lanes(lanes, seeds, options)
            self._run(out, np.zeros(n, np.int64), mask.copy(), preset=True,
                      step_others=False)
        self._started = True
        return out.obs, out.infos()

    def step(self, actions):
        """One step of every lane (lanes that ended last step reset instead)."""
        if not self._started:
            raise ResetNeededError("step() before the first reset(): call reset() first")
        a = np.asarray(actions)
        if a.dtype.kind not in "iu":  # a float, bool or string is never rounded to an action
            raise TypeError(f"actions are integer indices into the action space, got dtype "
                            f"{a.dtype} ({actions!r:.80})")
        if a.shape != (self.num_envs,):
            raise InvalidActionError(
                f"actions must be {self.num_envs} integers (shape ({self.num_envs},)), got "
                f"shape {a.shape} and dtype {a.dtype}")
        out = _Outputs(self.num_envs, self.n_actions)  # fresh arrays: the caller keeps them
        self._run(out, a.astype(np.int64, copy=False), self._pending, preset=False,
                  step_others=True)
        return out.step()

    def action_masks(self) -> np.ndarray:
        """(N, A) bool: the valid actions of every lane now (sb3-contrib's convention)."""
        return self._out.mask.astype(bool)

    # -- resets outside the compiled loop (seeds, options) -----------------------------------

    def _seeds(self, seed) -> list[int | None]:
        n = self.num_envs
        if seed is None:
            return [None] * n
        if isinstance(seed, int | np.integer) and not isinstance(seed, bool):
            return [int(seed) + i for i in range(n)]
        seeds = list(seed)
        if len(seeds) != n:
            raise WindscoutError(f"a list of seeds must have num_envs={n} entries, "
                                 f"got {len(seeds)}")
        return seeds

    def _reset_lanes(self, lanes: np.ndarray, seeds: list, options: dict) -> None:
        """What `SurveyEnv.reset` does before `initial_state`, lane by lane."""
        wind = options.get("wind")
        level_idx = None
        if wind is not None:
            level_idx = self._add_level(check_wind_level(wind, "options['wind']"), reuse=True)
        layout = options.get("layout")
        if layout is not None:
            layout = check_layout(self.cfg, layout, "options['layout']")
        for i in lanes:
            if seeds[i] is not None or self._rngs[i] is None:
                self._rngs[i], _ = seeding.np_random(seeds[i])
                self._refill_lane(i)
                if seeds[i] is not None:
                    self._episode[i] = -1  # a seeded reset starts a new run
            self._episode[i] += 1
            k, drawn_layout, drawn_out = episodes.draw_episode(
                self._draws, self._next_draw, i, int(self._episode[i]), self._every,
                self._draw and level_idx is None)
            self._level[i] = k if level_idx is None else level_idx
            if drawn_out:
                self._refill_lane(i)
            self._layout[i] = int(layout) if layout is not None else drawn_layout
        self._load_layouts(self._layout[lanes].tolist())

    def _refill_lane(self, i: int) -> None:
        if self._draw:
            self._draws[i] = wind_draws(self._rngs[i], len(self.cfg.wind.levels))
        self._next_draw[i] = 0

    def _refill(self) -> None:
        """Every lane keeps at least one wind draw ahead (a step resets a lane at most once)."""
        for i in np.flatnonzero(self._next_draw >= WIND_DRAWS):
            self._refill_lane(int(i))

    # -- shared tables: wind levels and goal layouts -----------------------------------------

    def _tables(self, level: float, layout: int):
        tables = self.model.tables(level, layout)
        if tables.costs is None:
            raise ConfigError(
                f"wind.kind {self.cfg.wind.kind!r} changes with time, so its costs have no "
                "table and the compiled step cannot run it: the vector env supports steady "
                "winds only; use gymnasium.vector.SyncVectorEnv over gymnasium.make")
        return tables

    def _add_level(self, level: float, *, reuse: bool = False) -> int:
        """The index of `level` among the lanes' wind levels: a known one with `reuse`, else
        appended (the scenario's levels keep their order, so a draw k is level k)."""
        if reuse and level in self._levels:
            return self._levels.index(level)
        tables = self._tables(level, 0)
        centres = self.model.grid.centres_m
        if isinstance(tables.wind, ConstantWind):  # as SurveyEnv.wind_here
            here = np.tile(np.asarray(tables.wind.vector_mps, np.float64), (len(centres), 1))
        else:  # a steady field: the wind at each cell centre, one cell at a time as there
            here = np.array([tables.wind.velocity(np.array([c]), 0.0)[0] for c in centres],
                            np.float64)
        self._levels.append(level)
        self._level_rows.append((tables.costs, tables.wind_index, level, here))
        costs, index, value, winds = zip(*self._level_rows)
        self._level_arrays = (np.ascontiguousarray(np.stack(costs), np.float64),
                              np.array(index, np.int64), np.array(value, np.float64),
                              np.ascontiguousarray(np.stack(winds)))
        return len(self._levels) - 1

    def _load_layouts(self, wanted: list[int]) -> None:
        """Hold the detection tables of the layouts the lanes use now, those their next
        episodes will use (episode // relocate_every) and `wanted`, in one array each; and
        where the compiled resets find the layout of episode e (`_slot_of_layout[e // every]`)."""
        needed = set(self._layout.tolist()) | {int(x) for x in wanted}
        if self._every:
            needed |= set(np.unique((self._episode + 1) // self._every).tolist())
        layouts = sorted(needed)
        if not np.array_equal(layouts, self._layouts):
            for lay in layouts:
                if lay not in self._per_layout:
                    start = time.perf_counter()
                    t = self._tables(self._levels[0], lay)
                    off, pos = t.detection_table
                    per_move = int(np.diff(off).max()) if len(off) > 1 else 0
                    self._per_layout[lay] = (off, np.asarray(pos, np.float64).reshape(-1, 2),
                                             t.n_goals, t.n_goals + per_move)
                    self.layout_build_s += time.perf_counter() - start
            self._per_layout = {lay: self._per_layout[lay] for lay in layouts}
            offsets, base = [], 0
            for off, pos, _, _ in self._per_layout.values():
                offsets.append(off + base)
                base += len(pos)
            _, positions, n_goals, most = zip(*self._per_layout.values())
            self._layouts = np.array(layouts, np.int64)
            self._detections = (np.ascontiguousarray(np.stack(offsets), np.int64),
                                np.ascontiguousarray(np.concatenate(positions)),
                                np.array(n_goals, np.int64))
            most = max(most)  # labels an episode can hold: it ends at n_goals labels
            if most > self._labels.shape[1]:
                labels = np.zeros((self.num_envs, most, 2))
                labels[:, :self._labels.shape[1]] = self._labels
                self._labels = labels
        top = (int(self._episode.max()) + 1) // self._every if self._every else 0
        self._slot_of_layout = np.full(top + 1, -1, np.int64)
        for s, lay in enumerate(layouts):
            if lay <= top:
                self._slot_of_layout[lay] = s
        self._slot = np.searchsorted(self._layouts, self._layout).astype(np.int64)

    # -- the compiled loop -------------------------------------------------------------------

    def _run(self, out: _Outputs, actions: np.ndarray, reset: np.ndarray, *, preset: bool,
             step_others: bool) -> None:
        while True:
            bad = self._kernel(out, actions, reset, preset, step_others)
            if bad > -2:
                break
            self._load_layouts([-2 - bad])  # a lane reached a new goal layout (rare)
        if bad >= 0:
            raise InvalidActionError(f"sub-env {bad}: " + self._invalid(bad, int(actions[bad])))
        self._out = out
        if self._drawn_out[0]:  # some lane used its last wind draw: draw the next block
            self._drawn_out[0] = False
            self._refill()

    def _kernel(self, out, actions, reset, preset, step_others) -> int:
        return _batch_step(
            actions, reset, preset, step_others, self._draw, self._every,
            self._level_arrays, self._detections, self._slot_of_layout, self._world,
            self._draws, self._next_draw, self._drawn_out, self._episode, self._level, self._layout,
            self._slot, self._cell, self._battery, self._flight, self._n_labels, self._steps,
            self._bits, self._touched, self._pending, self._labels,
            out.obs, out.mask, out.floats, out.ints, out.flags, out.code, out.position,
            out.wind)

    def _invalid(self, lane: int, action: int) -> str:
        bits = self._bits[lane]
        mask = ((bits[:, None] >> np.arange(self.n_actions)) & 1).astype(np.int8)
        state = SimpleNamespace(cell=int(self._cell[lane]), mask=mask)  # as an EpisodeState
        return invalid_action_message(self._first, state, action)


# Rows of the output blocks (one allocation per dtype and step, rows handed out as arrays).
_REWARD, _BATTERY, _ENERGY, _WIND_LEVEL, _FLIGHT = range(5)  # float64
_NEW, _DETECTED, _GOALS, _LAYOUT = range(4)  # int64
_TERMINATED, _TRUNCATED, _RECHARGED = range(3)  # bool


class _Outputs:
    """The rows one compiled call writes (one per lane), in fresh arrays handed to the caller."""

    __slots__ = ("obs", "mask", "floats", "ints", "flags", "code", "position", "wind")

    def __init__(self, n: int, n_actions: int) -> None:
        e = np.empty
        self.obs = e((n, 5), np.int64)
        self.mask = e((n, n_actions), np.int8)
        self.floats, self.ints, self.flags = e((5, n)), e((4, n), np.int64), e((3, n), np.bool_)
        self.code = e(n, np.int8)
        self.position, self.wind = e((n, 3)), e((n, 2))

    def copy(self) -> _Outputs:
        twin = _Outputs.__new__(_Outputs)
        for name in self.__slots__:
            setattr(twin, name, getattr(self, name).copy())
        return twin

    def step(self) -> tuple:
        """(obs, rewards, terminations, truncations, infos) as `VectorEnv.step` returns them."""
        b = self.flags
        return self.obs, self.floats[_REWARD], b[_TERMINATED], b[_TRUNCATED], self.infos()

    def infos(self) -> dict[str, np.ndarray]:
        f, i, b = self.floats, self.ints, self.flags
        return {"action_mask": self.mask, "battery": f[_BATTERY], "energy": f[_ENERGY],
                "new_detections": i[_NEW], "detected": i[_DETECTED], "goals": i[_GOALS],
                "position_m": self.position, "wind": self.wind,
                "wind_level": f[_WIND_LEVEL], "recharged": b[_RECHARGED],
                "termination_code": self.code, "flight_time_s": f[_FLIGHT],
                "layout": i[_LAYOUT]}


@njit(cache=True, inline="always")
def _battery_pct(battery):
    """SurveyEnv._obs's min(100, max(0, ceil(battery))), without a call to libm's ceil."""
    if not battery > 0.0:
        return 0
    pct = int(battery)  # truncation: the floor of a positive float
    if pct < battery:
        pct += 1
    return min(pct, 100)


@njit(cache=True, nogil=True, error_model="numpy", _nrt=False)
def _batch_step(actions, reset, preset, step_others, draw, every, level_arrays, detections,
                slot_of_layout, world, draws, next_draw, drawn_out, episode, level, layout, slot,
                cell, battery, flight, n_labels, steps, bits, touched, pending, labels,
                o_obs, o_mask, o_f, o_i, o_b, o_code, o_position, o_wind):
    """Reset the lanes of `reset` (drawing wind and layout as `SurveyEnv.reset` unless
    `preset`: then the caller set them) and, with `step_others`, step every other lane with
    its action through `compiled_step`; write each touched lane's outputs. Returns −1; or
    the first lane whose action is not valid, or −2 − L where a reset needs goal layout L
    that is not loaded (then nothing has changed)."""
    costs, wind_index, wind_value, wind_here = level_arrays
    det_offsets, det_positions, n_goals = detections
    (next_cell, distance, charger, rewards, r2, unlimited, max_steps, ground_speed, full,
     base_bits, start, cells, centres, terminal) = world
    n, n_actions = o_mask.shape
    n_touched = touched.shape[1]
    for i in range(n):
        if not reset[i]:
            if step_others:
                a = actions[i]
                if a < 0 or a >= n_actions or not (bits[i, cell[i]] >> a) & 1:
                    return i
        elif not preset:  # layout 0 too: a reset option may have left it unloaded
            lay = layout_of(episode[i] + 1, every)
            if lay >= slot_of_layout.shape[0] or slot_of_layout[lay] < 0:
                return -2 - lay
    for i in range(n):
        if reset[i]:
            k = steps[i]  # restore the pruning bits of the episode that ends
            if k <= n_touched:
                for t in range(k):
                    c = touched[i, t]
                    bits[i, c] = base_bits[c]
            else:
                for c in range(bits.shape[1]):
                    bits[i, c] = base_bits[c]
            if not preset:  # SurveyEnv.reset without a seed: the next episode of the run
                episode[i] += 1
                k, lay, used_up = draw_episode(draws, next_draw, i, episode[i], every, draw)
                level[i] = k
                if used_up:
                    drawn_out[0] = True
                layout[i] = lay
                slot[i] = slot_of_layout[lay]
            cell[i] = start
            battery[i] = full
            flight[i] = 0.0
            n_labels[i] = 0
            steps[i] = 0
            code = RUNNING
            o_f[_REWARD, i] = 0.0
            o_f[_ENERGY, i] = 0.0
            o_i[_NEW, i] = 0
            o_b[_RECHARGED, i] = False
        elif step_others:
            a = actions[i]
            c = cell[i]
            if steps[i] < n_touched:
                touched[i, steps[i]] = c
            s = slot[i]
            before = n_labels[i]
            # -- the environment step: world.dynamics.step --
            dst, b, f, n_l, st, r, code, cost, recharged = compiled_step(
                costs[level[i]], next_cell, distance, det_offsets[s], det_positions, charger,
                n_goals[s], rewards, r2, unlimited, max_steps, ground_speed, full,
                bits[i], labels[i], c, battery[i], flight[i], n_labels[i], steps[i], a)
            cell[i] = dst
            battery[i] = b
            flight[i] = f
            n_labels[i] = n_l
            steps[i] = st
            o_f[_REWARD, i] = r
            o_f[_ENERGY, i] = cost
            o_i[_NEW, i] = n_l - before
            o_b[_RECHARGED, i] = recharged
        else:
            continue
        # -- the lane's observation and info (SurveyEnv._obs, SurveyEnv._info) --
        terminated = terminal[code]  # world.dynamics.Termination's
        truncated = code == TRUNCATED
        o_b[_TERMINATED, i] = terminated
        o_b[_TRUNCATED, i] = truncated
        pending[i] = terminated or truncated
        o_code[i] = code
        here = cell[i]
        lv = level[i]
        o_obs[i, 0] = cells[here, 0]
        o_obs[i, 1] = cells[here, 1]
        o_obs[i, 2] = cells[here, 2]
        o_obs[i, 3] = _battery_pct(battery[i])
        o_obs[i, 4] = wind_index[lv]
        cell_bits = bits[i, here]
        for a in range(n_actions):
            o_mask[i, a] = (cell_bits >> a) & 1
        o_f[_BATTERY, i] = battery[i]
        o_i[_DETECTED, i] = n_labels[i]
        o_i[_GOALS, i] = n_goals[slot[i]]
        o_position[i, 0] = centres[here, 0]
        o_position[i, 1] = centres[here, 1]
        o_position[i, 2] = centres[here, 2]
        o_wind[i, 0] = wind_here[lv, here, 0]
        o_wind[i, 1] = wind_here[lv, here, 1]
        o_f[_WIND_LEVEL, i] = wind_value[lv]
        o_f[_FLIGHT, i] = flight[i]
        o_i[_LAYOUT, i] = layout[i]
    return -1


__all__ = ["SurveyVectorEnv", "WIND_DRAWS"]
