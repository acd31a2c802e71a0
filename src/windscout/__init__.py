"""windscout: energy-aware visual exploration with drones.

A UAV with a downward camera must find objects in a large field on one battery, in wind.
windscout simulates the world of Niaraki, Roghair & Jannesari, "Visual Exploration and
Energy-aware Path Planning via Reinforcement Learning" (drag-based energy, a camera and a
colour-segmentation detector), exposes it as Gymnasium environments, learns flight plans with
tabular RL and compares them with complete-coverage sweeps.

>>> import gymnasium as gym, windscout
>>> env = gym.make("windscout/planar-5x5-v0")

`import windscout` is cheap (the command line's `--help` answers at once): the errors load
with it, `ScenarioConfig`, `load_scenario`, `preset_names` and `evaluate_policy` on first use
(PEP 562 `__getattr__`). The Gymnasium ids (`register_envs`) are registered in either order
of the imports: at once when gymnasium is already imported, otherwise by a one-time import
hook (`_RegisterOnImport`, a `sys.meta_path` finder) that lets gymnasium load as usual,
calls `register_envs()` right after gymnasium's module has run, and removes itself.
"""

from __future__ import annotations

import importlib
import sys
from typing import Any

from windscout.errors import ConfigError, DataFileError, InvalidActionError, WindscoutError

__version__ = "0.1.0"

__all__ = [
    "ConfigError", "DataFileError", "InvalidActionError", "ScenarioConfig", "WindscoutError",
    "evaluate_policy", "load_scenario", "preset_names", "register_envs",
]

# The names loaded on first use, and the module each comes from.
_LAZY = {"ScenarioConfig": "windscout.config", "load_scenario": "windscout.config",
         "preset_names": "windscout.config", "evaluate_policy": "windscout.agents.evaluate"}


def __getattr__(name: str) -> Any:
    if name not in _LAZY:
        raise AttributeError(f"module 'windscout' has no attribute {name!r}")
    value = getattr(importlib.import_module(_LAZY[name]), name)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})


def register_envs() -> None:
    """Register `windscout/Survey-v0` and one id per preset (`windscout/<preset>-v0`), each
    with its vector env (`gymnasium.make_vec(id, num_envs=N)`, env/vector.py)."""
    import gymnasium as gym

    from windscout.config.presets import preset_names

    entry = "windscout.env.survey:make_survey_env"
    vector = "windscout.env.vector:SurveyVectorEnv"
    if "windscout/Survey-v0" not in gym.registry:
        gym.register("windscout/Survey-v0", entry_point=entry, vector_entry_point=vector)
    for name in preset_names():
        env_id = f"windscout/{name}-v0"
        if env_id not in gym.registry:
            gym.register(env_id, entry_point=entry, vector_entry_point=vector,
                         kwargs={"scenario": name})


class _RegisterOnImport:
    """Finds nothing itself: on the first import of gymnasium it removes itself, takes
    gymnasium's own spec from the other finders and runs `register_envs()` right after
    gymnasium's loader has executed the module (then puts that loader back on the module,
    so gymnasium looks imported as usual)."""

    def find_spec(self, fullname: str, path: Any = None, target: Any = None) -> Any:
        if fullname != "gymnasium":
            return None
        import importlib.util

        if self in sys.meta_path:
            sys.meta_path.remove(self)
        spec = importlib.util.find_spec(fullname)
        if spec is not None and spec.loader is not None:
            spec.loader = _RegisteringLoader(spec.loader)
        return spec


class _RegisteringLoader:
    """gymnasium's own loader, and `register_envs()` once it has run."""

    def __init__(self, loader: Any) -> None:
        self.loader = loader

    def create_module(self, spec: Any) -> Any:
        return self.loader.create_module(spec)

    def exec_module(self, module: Any) -> None:
        module.__spec__.loader = module.__loader__ = self.loader
        self.loader.exec_module(module)
        register_envs()


if "gymnasium" in sys.modules:
    register_envs()
elif not any(type(finder).__module__ == __name__ for finder in sys.meta_path):  # reloaded
    sys.meta_path.insert(0, _RegisterOnImport())
