"""§4.3's paths (experiment `altitude-paths`, altitude-paths.yaml): the moves a greedy path
needs to find every object with altitude changes and without.

Claims filled (`claims.CLAIMS`): 4.3:five-steps (3-D, and "3-D needs fewer steps than
planar") and 4.3:seven-steps (planar); the variants without the battery in the state are the
rows' context columns.

Figures: altitude_paths (the greedy flights of the first seed, 3-D and planar),
altitude3d_policy (the saved 3-D agent's max Q and greedy action per layer).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import pandas as pd

from windscout.experiments.analyses.estimates import ctx, estimate, paired, per_unit
from windscout.experiments.analyses.publish import agent_heatmaps, publish_paths
from windscout.experiments.analyses.rows import flights_of, found_all, scenario_of, values_of
from windscout.experiments.claims import BY_ID, PAPER, row
from windscout.experiments.report import Section
from windscout.experiments.stats import Interval, gt, paired_difference
from windscout.experiments.store import ResultStore

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig


def altitude_paths(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                   out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    ev = flights_of(table, "eval")

    def moves(variant: str) -> tuple[pd.DataFrame, pd.Series]:
        f = ev[ev["variant"] == variant]
        return f, f["steps"].astype(float).where(found_all(f) == 1)

    def fewer(v3: str, vp: str) -> Interval:
        (f3, s3), (fp, sp) = moves(v3), moves(vp)
        return paired_difference(*paired(fp, sp, f3, s3))

    present = values_of(ev, "variant")
    for variant, claim_id in (("3d", "4.3:five-steps"), ("planar", "4.3:seven-steps")):
        c = BY_ID[claim_id]
        f, steps = moves(variant)
        other = f"{variant}-no-battery-state"
        sec.claims.append(row(
            claim_id, f"4.3-moves-{variant}", f"{'3-D' if variant == '3d' else 'planar'} "
            f"movement detects all objects in {c.paper} steps", estimate(per_unit(f, steps)),
            unit="moves",
            detail=f"{found_all(f).mean():.0%} of greedy flights find all (moves of those)",
            context=ctx(c.test, no_battery_state=estimate(per_unit(*moves(other)))
                        if other in present else None)))
    sec.claims.append(row(
        "4.3:five-steps", "4.3-fewer-moves", "3-D movement needs fewer steps than planar",
        fewer("3d", "planar"), test=gt(0), threshold_from=PAPER, paper="5 < 7",
        unit="moves (planar − 3-D)", note="paired by seed",
        context=ctx(gt(0), no_battery_state=fewer("3d-no-battery-state",
                                                  "planar-no-battery-state")
                    if {"3d-no-battery-state", "planar-no-battery-state"} <= present
                    else None)))
    panels = []
    for variant in ("3d", "planar"):
        f = ev[ev["variant"] == variant]
        if not len(f):
            continue
        r = f.iloc[0]
        panels.append({"cfg": scenario_of(store, f), "wind": float(r["wind"]),
                       "layout": int(r["layout"]),
                       "title": f"{variant}: {int(r['steps'])} moves, {int(r['detected'])}/"
                                f"{int(r['goals'])} found"
                                + (" (labels: the altitude where it changes)"
                                   if variant == "3d" else ""),
                       "paths": [(f"{variant} greedy", store.flight(r), "-")]})
    publish_paths(sec, panels, out, "altitude_paths",
                  "Greedy paths with and without altitude changes (altitude-3d)", (
                      "Paper (3Dmovement): 5 steps with altitude changes against 7 planar. "
                      "Ours: the saved greedy flights of the first seed, arrows give the "
                      "direction of flight."))
    sec.figures += agent_heatmaps(exp, table, store, out, "altitude3d")
    sec.captions["altitude3d_policy"] = (
        "The paper shows no Q-table. Ours: max Q and the greedy action per altitude layer "
        "(rows) of the saved 3-D agent of one seed; ↑/↓: climb or descend.")
    return sec
