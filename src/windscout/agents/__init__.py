"""Planners and baselines (paper §3.1 and §4, docs/model.md §5).

- `tabular`: the TD learners (Q-learning eq:QQQ, SARSA eq:sars, Expected SARSA, Double Q)
  over the table [cell, wind level, battery bin, action], and the reference episode that
  drives the Gymnasium environment step by step.
- `compiled`: the same learners and the environment's dynamics in one numba loop over the
  world's tables; the same seed gives the same Q-table bit for bit.
- `schedules`: constant ε, the paper's episodic ε (eq:episodic) and the two-phase plan.
- `rng`: SplitMix64, written once in Python and once in numba.
- `training`: the driver (checkpoints, resume, records, learning curve).
- `evaluate`: greedy rollouts through the real environment with live perception.
- `io`: the agent file (.npz, no pickle). (Figures of runs and flights are in `viz`.)

    >>> from windscout.config import load_scenario
    >>> from windscout.agents.training import TrainSettings, train
    >>> from windscout.agents.evaluate import evaluate
    >>> cfg = load_scenario("planar-5x5")
    >>> agent = train(cfg, TrainSettings(algo="q", episodes=10_000)).agent
    >>> evaluate(agent, cfg, wind_level=1.0).detected
    4
"""
