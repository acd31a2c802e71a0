"""The planner process: a trained agent flies through the pipeline, its state advanced by the
one world model (`world.dynamics.step`), its detections the vision process's.

`PipelineEnv` is the survey environment (`env.survey.SurveyEnv`) whose moves are flown: before
`step` hands a move to the world model, the move's frame poses
(`world.perception.MovePerception.poses`) go to the flight process and the detections the
vision process returns are what the move detects (`LivePerception.move`). Everything else —
costs, battery, label matching, rewards, endings — is `step`'s, unchanged. `fly_agent` is
`agents.evaluate.evaluate` with this env: the same `rollout` and `greedy_policy`, so on the
`grid` backend the flight is `evaluate`'s rollout, bit for bit.

The found-set state of an agent trained with `state=found` reads `WorldTables.found_bits`
(the goals the world model says each flown move finds); labels, rewards and endings come from
the live detections.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from windscout.config import ScenarioConfig
from windscout.env.survey import SurveyEnv
from windscout.flight.log import FlightRecorder
from windscout.flight.pipeline import FlightPipeline, MoveResult
from windscout.world.perception import MovePerception
from windscout.world.rollout import Rollout


class LivePerception:
    """What a move detects, from the pipeline: `move(cell, action)` returns the detections
    the vision process sent for that move (set by `expect` just before `step`); poses, balls
    and the table (for `found_bits`) are the world model's (`base`)."""

    def __init__(self, base: MovePerception) -> None:
        self.base = base
        self.balls = base.balls
        self.grid = base.grid
        self.frames_per_move = base.frames_per_move
        self._pending: tuple[int, int, np.ndarray] | None = None

    def poses(self, cell: int, action: int) -> np.ndarray:
        return self.base.poses(cell, action)

    def table(self) -> tuple[np.ndarray, np.ndarray]:
        return self.base.table()

    def expect(self, cell: int, action: int, positions_m: np.ndarray) -> None:
        """The detections (m, 2) of move (cell, action), flown now."""
        self._pending = (cell, action, positions_m)

    def move(self, cell: int, action: int) -> np.ndarray:
        pending, self._pending = self._pending, None
        if pending is None or pending[:2] != (cell, action):
            raise RuntimeError(f"no detections came back for move ({cell}, {action}); the "
                               "pipeline flew another move")
        return pending[2]


class PipelineEnv(SurveyEnv):
    """`SurveyEnv` whose moves are flown by `pipeline` (see the module docstring); every step
    goes into `recorder`'s flight log."""

    def __init__(self, cfg: ScenarioConfig, pipeline: FlightPipeline,
                 recorder: FlightRecorder) -> None:
        super().__init__(config=cfg, perception_cache=True)
        self.pipeline = pipeline
        self.recorder = recorder
        self.live: LivePerception | None = None

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        obs, info = super().reset(seed=seed, options=options)
        self.live = LivePerception(self.tables.perception)
        self.tables = dataclasses.replace(self.tables, perception=self.live)
        wind = self.tables.wind
        # The grid backend flies the episode's own field (a gust field is drawn at reset).
        extra = {"wind": wind} if self.pipeline.backend == "grid" and not wind.steady else {}
        start_m = self.model.grid.centres_m[self.state.cell]
        telemetry = self.pipeline.begin(self.tables.wind_level, self.tables.layout, start_m,
                                        extra)
        self.recorder.begin(self.tables, telemetry)
        return obs, info

    def step(self, action):
        started = time.perf_counter()
        state, tables = self.state, self.tables
        cell, a = state.cell, int(action)
        flown: MoveResult | None = None
        if (0 <= a < self.n_actions and state.mask[cell, a]
                and tables.next_cell[cell, a] >= 0):
            flown = self.pipeline.fly_move(self.live.poses(cell, a), tables.ground_speed_mps)
            self.live.expect(cell, a, flown.positions_m)
        out = super().step(action)
        self.recorder.add(self, cell, a, out[1], out[4], flown, time.perf_counter() - started)
        return out


def fly_agent(agent, cfg: ScenarioConfig, wind_level: float, layout: int,
              pipeline: FlightPipeline, recorder: FlightRecorder) -> Rollout:
    """`evaluate(agent, cfg, wind_level, layout)` flown through `pipeline`: the greedy rollout
    of the agent, each move flown by the backend and seen by the vision process."""
    from windscout.agents.evaluate import check_agent_fits, greedy_policy, rollout

    check_agent_fits(agent, cfg)
    env = PipelineEnv(cfg, pipeline, recorder)
    flight = rollout(env, greedy_policy(agent, env), wind_level, layout, policy="rl")
    recorder.finish(flight)
    return flight
