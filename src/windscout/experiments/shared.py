"""What several cells and analyses share, computed once per (scenario, wind, layout) and
cached on disk beside the experiments' results: the clairvoyant optimum (known goals,
`planners.optimum.solve_optimum`) and the planned full sweep; and (cheap, not cached) the
share of goals each altitude layer can see.

The cache lives in `<results>/_shared/<kind>-<key>.json`; the key is a hash of the resolved
scenario (`config.scenario_to_yaml`), the wind, the layout and the windscout version, so an
edited scenario never reuses a stale entry. Files are written atomically; a damaged entry is
computed again.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Callable
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from windscout.config import ScenarioConfig, scenario_to_yaml
from windscout.files import write_text

SHARED = "_shared"


def _key(kind: str, cfg: ScenarioConfig, **extra: Any) -> str:
    from windscout import __version__

    try:
        scenario = _scenario_text(cfg)
    except TypeError:  # a config that does not hash (a list field): dumped each time
        scenario = scenario_to_yaml(cfg)
    text = json.dumps({"kind": kind, "scenario": scenario, **extra,
                       "version": __version__}, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@lru_cache(maxsize=1024)
def _scenario_text(cfg: ScenarioConfig) -> str:
    """`scenario_to_yaml(cfg)`, once per scenario: an analysis looks up hundreds of optima
    of a few scenarios, and each YAML dump costs milliseconds (the models are frozen, so
    equal configs hash alike)."""
    return scenario_to_yaml(cfg)


def cached(folder: Path, kind: str, cfg: ScenarioConfig, compute: Callable[[], dict],
           **extra: Any) -> dict:
    """`compute()` (a JSON-able dict), read from the cache `folder` if computed before."""
    path = _entry(folder, kind, cfg, **extra)
    value = _read(path)
    if value is not None:
        return value
    value = compute()
    write_text(path, json.dumps(value, allow_nan=True))
    return value


def _entry(folder: Path | str, kind: str, cfg: ScenarioConfig, **extra: Any) -> Path:
    """The cache file of (kind, cfg, extra)."""
    return Path(folder) / f"{kind}-{_key(kind, cfg, **extra)}.json"


def _read(path: Path) -> dict | None:
    """A cache entry, or None if there is none (or it is damaged: computed again)."""
    if path.is_file():
        try:
            return json.loads(path.read_text())
        except (OSError, ValueError):
            pass
    return None


def shared_folder(store) -> Path:
    """The cache folder of the results folder that holds `store` (a `ResultStore`)."""
    return Path(store.folder).parent / SHARED


# A process pool `reproduce` lends while it runs (its cells' pool, idle by the time the last
# analyses ask for optima): `optima` solves the missing optima of a large field there, two at
# a time, instead of one after the other in the analysing process.
POOL: dict[str, Any] = {"pool": None}
LARGE_FIELD = 1000  # cells: an optimum on a larger field costs about a second or more


def optimum(store, cfg: ScenarioConfig, wind_level: float, layout: int, *,
            unlimited: bool = False, time_limit_s: float = 20.0) -> dict:
    """The optimum of (cfg, wind, layout) — with `unlimited`, of the same field with an
    unlimited battery (its objects found within one battery are the clairvoyant ceiling of a
    one-battery flight) — as {opt_energy, opt_steps, opt_one_battery, opt_proven, opt_why};
    NaN values and the reason where there is none."""
    return optimum_in(str(shared_folder(store)), cfg, wind_level, layout, unlimited=unlimited,
                      time_limit_s=time_limit_s)


def optima(store, jobs: list[tuple[ScenarioConfig, float, int]], *, unlimited: bool = False,
           time_limit_s: float = 20.0) -> list[dict]:
    """`optimum` of each (cfg, wind, layout) of `jobs`, in order; on a large field the ones
    not cached yet are solved in the lent pool (`POOL`), if any."""
    folder = str(shared_folder(store))
    pool = POOL["pool"]
    if pool is None or not jobs or np.prod(jobs[0][0].world.shape) <= LARGE_FIELD:
        return [optimum_in(folder, cfg, float(w), int(n), unlimited=unlimited,
                           time_limit_s=time_limit_s) for cfg, w, n in jobs]
    found = [_read(_entry(folder, "optimum", _battery(cfg, unlimited),
                          **_extra(w, n, time_limit_s)))
             for cfg, w, n in jobs]  # the cached ones: no worker started for them
    futures = {i: pool.submit(optimum_in, folder, cfg, float(w), int(n), unlimited=unlimited,
                              time_limit_s=time_limit_s)
               for i, (cfg, w, n) in enumerate(jobs) if found[i] is None}
    return [futures[i].result() if i in futures else v for i, v in enumerate(found)]


def _battery(cfg: ScenarioConfig, unlimited: bool) -> ScenarioConfig:
    """`cfg`, with an unlimited battery if `unlimited`."""
    if not unlimited:
        return cfg
    return cfg.model_copy(update={"battery": cfg.battery.model_copy(
        update={"unlimited": True})})


def _extra(wind_level: float, layout: int, time_limit_s: float) -> dict[str, Any]:
    """The key fields of an optimum besides its scenario."""
    return {"wind": float(wind_level), "layout": int(layout), "limit": time_limit_s}


def optimum_in(folder: str, cfg: ScenarioConfig, wind_level: float, layout: int, *,
               unlimited: bool = False, time_limit_s: float = 20.0) -> dict:
    """`optimum`, cached in `folder` (a module-level function: it runs in pool workers)."""
    cfg = _battery(cfg, unlimited)

    def compute() -> dict:  # its imports here: a cached optimum needs no solver (0.2 s)
        from windscout.planners.optimum import optimum_or_reason
        from windscout.world.model import SurveyModel

        opt, why = optimum_or_reason(SurveyModel(cfg), wind_level, layout,
                                     time_limit_s=time_limit_s)
        if opt is None:
            return {"opt_energy": math.nan, "opt_steps": math.nan,
                    "opt_one_battery": math.nan, "opt_proven": False, "opt_why": why}
        r = opt.rollout
        return {"opt_energy": float(r.energy), "opt_steps": int(r.steps),
                "opt_one_battery": int(r.detected_one_battery), "opt_proven": bool(opt.proven),
                "opt_why": opt.note}

    return cached(Path(folder), "optimum", cfg, compute,
                  **_extra(wind_level, layout, time_limit_s))


# The sweep every claim compares with, stated before the numbers (the paper's figure of it is
# not in its text): lines along the field's long side, the fewest turns; x where the sides
# are equal (the grid's first axis, along the paper's wind).
STATED_SWEEP = ("lines along the field's long side (the fewest turns), along x where the "
                "sides are equal")


def stated_axis(cfg: ScenarioConfig) -> str:
    """The axis of the stated sweep (`STATED_SWEEP`) on the field of `cfg`: "x" or "y"."""
    nx, ny = cfg.world.size_cells
    cx, cy = cfg.world.cell_m
    return "y" if ny * cy > nx * cx else "x"


def sweep_moves(store, cfg: ScenarioConfig, axis: str = "x") -> dict:
    """The planned full sweep of the lowest layer (calm air, layout 0): its moves and cells."""

    def compute() -> dict:
        from windscout.planners.coverage import coverage_plan
        from windscout.world.model import SurveyModel

        tables = SurveyModel(cfg).tables(0.0, 0, live=False)
        plan = coverage_plan(tables, axis)
        return {"moves": len(plan.actions), "cells": int(np.prod(cfg.world.shape[:2]))}

    return cached(shared_folder(store), "sweep", cfg, compute, axis=axis)


def planned_sweep_share(store, cfg: ScenarioConfig) -> float:
    """The planned cost of the calm complete sweep of the lowest layer along the stated axis
    (`stated_axis`) over the battery: the sum of its moves' costs (`coverage.planned_energy`,
    nothing flown) ÷ 100 %."""

    def compute() -> dict:
        from windscout.planners.coverage import coverage_plan, planned_energy
        from windscout.world.model import SurveyModel

        tables = SurveyModel(cfg).tables(0.0, 0, live=True)
        plan = coverage_plan(tables, stated_axis(cfg))
        return {"share": planned_energy(tables, plan.actions) / 100.0}

    return float(cached(shared_folder(store), "planned-sweep", cfg, compute,
                        axis=stated_axis(cfg))["share"])


def visible_share(cfg: ScenarioConfig) -> dict:
    """Per altitude layer, the share of the scenario's goals large enough for the detector
    there: a ball of radius r centred under the nadir camera at height h covers
    π r² / gsd² pixels (gsd = h / f, f the focal length in pixels), and the detector drops
    components under `detector.min_area_px`. Random radii are uniform over `goals.radius_m`,
    so the share is exact for the distribution; fixed radii are counted. Returns
    {"altitudes_m": [...], "share": [...], "min_radius_m": [...]}."""
    from windscout.vision import PinholeCamera

    cam = PinholeCamera(cfg.camera.width_px, cfg.camera.height_px, cfg.camera.hfov_deg)
    g, min_area = cfg.goals, cfg.detector.min_area_px
    out = {"altitudes_m": [], "share": [], "min_radius_m": []}
    for h in cfg.world.altitudes_m:
        r_min = math.sqrt(min_area / math.pi) * h / cam.fx  # radius covering min_area px
        if g.layout == "fixed" and g.radii_m is not None:
            share = float(np.mean([r >= r_min for r in g.radii_m]))
        else:
            lo, hi = g.radius_m
            share = 1.0 if r_min <= lo else 0.0 if r_min > hi else (
                (hi - r_min) / (hi - lo) if hi > lo else 1.0)
        out["altitudes_m"].append(float(h))
        out["share"].append(share)
        out["min_radius_m"].append(r_min)
    return out
