"""The training settings as plain data: each setting's type, default and description, and
the values of the settings that are a choice (and of evaluation's tie-breaks), stated once.

`TrainSettings` (`agents/settings.py`) is built from `SETTINGS` and adds the rules; the CLI
reads the same table for `windscout train --help` (`option_help`) and the option defaults
(`default_of`) without loading pydantic, numpy or numba. The standard library only.

    >>> default_of("alpha"), CHOICES["engine"]
    (0.5, ('compiled', 'reference'))
"""

from __future__ import annotations

from typing import Any, NamedTuple

ALGORITHMS = ("q", "sarsa", "expected-sarsa", "double-q")
SCHEDULES = ("two-phase", "episodic", "constant")
STATES = ("paper", "found")
ENGINES = ("compiled", "reference")
# How a greedy choice breaks ties between equal action values (evaluate's --ties): the lowest
# index (the default, `TabularAgent.greedy_action`) or one of them at random
# (`agents.evaluate.greedy_choice`).
TIES = ("first", "random")
# The settings that are one of a set of values (algo: `agents.tabular.check_algorithm`).
CHOICES = {"schedule": SCHEDULES, "engine": ENGINES, "state": STATES}
# The found-set state's own defaults for the settings not given (measured: see its field).
FOUND_DEFAULTS = {"episodes": 200_000, "alpha": 1.0, "schedule": "episodic", "epsilon_init": 0.5,
                  "q_init": 300.0, "restarts": 8}


class Setting(NamedTuple):
    type: Any  # the Python type (a union with None: "none" is allowed)
    default: Any
    description: str


def _shown(value: Any) -> str:
    return "none" if value is None else f"{value:g}" if isinstance(value, float) else str(value)


SETTINGS = {  # name: Setting(type, default, description)
    "algo": Setting(str, "q", "the TD learner: q (Q-learning, the paper's off-policy update), "
                    "sarsa (SARSA, the paper's on-policy update), expected-sarsa or double-q"),
    "episodes": Setting(int, 1000, "episodes to train"),
    "wind": Setting(float | None, None, "train at this one normalised wind level w/Wmax; none: "
                    "all of the scenario's levels"),
    "layout": Setting(int | None, None, "train on this goal layout only; none: the scenario's "
                      "relocation"),
    "seed": Setting(int, 0, "seed of the run (exploration, wind draws, env resets)"),
    "alpha": Setting(float, 0.5, "learning rate α, in (0, 1]"),
    "gamma": Setting(float, 1.0, "discount γ, in [0, 1]"),
    "schedule": Setting(str, "two-phase", "the ε schedule: two-phase (the paper: constant ε "
                        "per wind level, then all winds with the episodic ε), episodic or "
                        "constant"),
    "epsilon": Setting(float, 0.1, "constant ε, in [0, 1]: the constant schedule, and phase 1 "
                       "of two-phase"),
    "epsilon_init": Setting(
        float, 0.1, "ε_init of the episodic ε, in (0, 1): ε_e = ε_init^((e/E)/(1−e/E)) over "
        "the E episodes it covers (the paper's episodic schedule), so ε is ε_init⁰ = 1 at "
        "e = 0, ε_init at e = E/2 and 0 at e = E; with two-phase, phase 2 starts at ε = 1, not "
        "at ε_init"),
    "phase1_share": Setting(float, 0.5, "share of the episodes in phase 1 of two-phase, in "
                            "[0, 1]"),
    "battery_bins": Setting(int, 1, "battery bins in the Q-table's state"),
    "q_init": Setting(float, 0.0, "initial value of every action that stays in the grid (above "
                      "any return: optimistic, exploring what it has not tried)"),
    "state": Setting(str, "paper", "the Q-table's state: paper (cell x, y, z and wind, the "
                     "paper's) or found (also the set of goals found so far, a bitmask of "
                     "2^n_goals entries; one goal layout of at most 8 goals). found brings "
                     "its own defaults for the settings not given: "
                     + ", ".join(f"{k} {_shown(v)}" for k, v in FOUND_DEFAULTS.items())),
    "restarts": Setting(int, 1, "independent runs of the learner, restart k >= 1 from a seed "
                        "drawn from seed and k; the run keeps the one whose greedy flight earns "
                        "the highest return at the training winds (the env's own reward, "
                        "nothing from the optimum)"),
    "engine": Setting(str, "compiled", "compiled (numba over the world's tables) or reference "
                      "(drives the Gymnasium env; the same Q-table, slower)"),
    "checkpoint_every": Setting(int | None, None, "checkpoint agent.npz every this many "
                                "episodes instead of by time"),
    "checkpoint_s": Setting(float, 30.0, "checkpoint agent.npz after this many seconds of work "
                            "since the last (a kill loses at most about this much; a "
                            "checkpoint costs about 70 ms on exploration-630)"),
}


def default_of(name: str) -> Any:
    """The default of the setting `name`."""
    return SETTINGS[name].default


def option_help(name: str) -> str:
    """The setting's description and default, as a CLI option's help."""
    text = SETTINGS[name].description
    text = text[:1].upper() + text[1:] if text[:1].isascii() else text  # not "Ε_init"
    return f"{text}. (default: {_shown(default_of(name))})"
