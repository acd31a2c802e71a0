"""§4.4, exploring the 630 m field (experiment `exploration`, exploration.yaml): the RL
planner against the complete-coverage sweep with an unlimited battery (time to find every
object) and within one battery (objects found).

Claims filled (`claims.CLAIMS`): 4.4:two-fold and abstract:four-fold (objects in one battery
at w/Wmax 0.5 and 1, beside the clairvoyant ceiling), 4.4:sweep-depletion,
4.4:rapid-no-wind (the 10th learning episode's own flight), 4.4:longer-in-wind,
4.4:spread-grows, 4.4:shorter-flight (after 1000 episodes, and the gap to the optimum),
4.4:sweep-takes-battery and 4.4:state-action-space. Context columns: the sweeps along y and
along the cheaper axis, and the departures from the paper's setup
(`EXPLORATION_DEPARTURES`).

Figures: exploration_time_and_objects (time to find all and objects in one battery per wind
and planner), exploration_paths (one battery's flights, a map each). Tables: the figure's
values with their intervals; the optimality gap of the plans learned in 1000 episodes.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.config import ScenarioConfig
from windscout.experiments.analyses.estimates import (
    ctx,
    estimate,
    optima_per_layout,
    paired,
    per_unit,
    with_gap,
)
from windscout.experiments.analyses.publish import error_bar, md_table, publish, publish_paths
from windscout.experiments.analyses.rows import (
    ALGO_NAMES,
    flights_of,
    found_all,
    scenario_of,
    sweeps_flown,
    values_of,
    winds_of,
)
from windscout.experiments.claims import BY_ID, WINDSCOUT, row
from windscout.experiments.figures import pyplot
from windscout.experiments.report import Section
from windscout.experiments.stats import (
    Interval,
    le,
    ratio_of_means,
    spread_difference,
)
from windscout.experiments.store import ResultStore
from windscout.world.dynamics import Termination

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

EXPLORATION_DEPARTURES = {"battery_20min": "battery-20min",
                          "no_battery_state": "no-battery-state"}  # context name: variant


def _time_all(f: pd.DataFrame) -> pd.Series:
    """Flight time of the flights that found every goal (NaN for the others)."""
    return f["flight_time_s"].where(found_all(f) == 1)


def _tenth(table: pd.DataFrame) -> pd.DataFrame:
    """Each cell's last training episode as a flight row: "after 10 learning episodes" read
    as the paper measured it, the 10th learning episode's own flight."""
    ep = table[(table["record"] == "episode").to_numpy()]
    last = ep[ep["episode"] == ep.groupby("cell_id")["episode"].transform("max")]
    return last.assign(wind_level=last["wind"])


def exploration(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                out: Path) -> Section:
    from windscout.experiments.shared import STATED_SWEEP

    sec = Section(exp.title, exp.claim)
    unlimited10 = table[(table["variant"] == "unlimited").to_numpy()]
    tenth = _tenth(unlimited10)
    # §4.4 compares flights only: the training episodes' rows (nearly all of the table) are
    # left out once, not copied by every selection below
    table = table[(table["record"] != "episode").to_numpy()]
    winds = winds_of(table)
    algos = [a for a in exp.algorithms if a in values_of(table, "algo")]
    sweeps = sweeps_flown(table)
    stated = sweeps[0][0] if sweeps else "coverage"
    sec.text += (f"The sweep every row compares with is the stated sweep: {STATED_SWEEP} (x "
                 "on this square field); the sweeps along y and along the axis of lower "
                 "planned energy (best) are context columns on the same rows, as are the "
                 "departures from the paper's setup (the 20-minute battery, the state without "
                 "the battery). Greedy flights break ties at random (seed = the cell's seed). "
                 "\"After 10 learning episodes\" is the 10th learning episode's own flight, "
                 "the greedy flight after 10 episodes beside it.")
    planners = [("eval", a, ALGO_NAMES[a]) for a in algos] + [
        (k, algos[0], f"sweep {axis}") for k, axis in sweeps]
    panels = (("unlimited", "time_all", "A) time to detect all, unlimited battery, "
               "the 10th learning episode (s)"),
              ("unlimited-1000", "time_all", "A') the same, greedy after 1000 learning "
               "episodes (s)"),
              ("one-battery", "detected_one_battery", "B) objects detected in one battery"))
    panels = [p for p in panels if p[0] in values_of(table, "variant")]
    plt = pyplot()  # matplotlib, loaded when a figure is drawn
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8),
                             constrained_layout=True, squeeze=False)
    rows = []
    width = 0.8 / len(planners)
    for ax, (variant, metric, label) in zip(axes[0], panels):
        frame = table[table["variant"] == variant]
        for n, (rec, algo, name) in enumerate(planners):
            means, errs = [], []
            for w in winds:
                f = (flights_of(tenth, "episode", wind=w, algo=algo)
                     if variant == "unlimited" and rec == "eval"
                     else flights_of(frame, rec, wind=w, algo=algo))
                values = _time_all(f) if metric == "time_all" else f[metric].astype(float)
                est = estimate(per_unit(f, values), bounds=(0, math.inf))
                means.append(est.mean)
                errs.append(error_bar(est))
                rows.append([variant, name, f"{w:+g}", est.text(1), f"{found_all(f).mean():.0%}"])
            x = np.arange(len(winds)) + (n - (len(planners) - 1) / 2) * width
            ax.bar(x, means, width, yerr=np.array(errs).T, capsize=3, label=name)
        ax.set_xticks(np.arange(len(winds)), [f"{w:g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7)
        if metric == "time_all":
            ax.set_yscale("log")
    publish(sec, fig, out, "exploration_time_and_objects", (
        "Paper (traversed_time): flight time to find all with unlimited battery after 10 "
        "episodes (left) and objects found within one battery (right), RL against the sweep. "
        "Ours: the same for Q-learning and SARSA (left: the 10th learning episode's own "
        "flight) and the stated sweep (x), the sweep across it (y) and along the axis of "
        "lower planned energy (best)."))
    sec.tables.append(md_table(["battery", "planner", "w/Wmax", "value (95 % CI over "
                                "layouts)", "found all"], rows))
    one = table[table["variant"] == "one-battery"]
    others = {k: f for k, f in ((k, table[table["variant"] == v])
                                for k, v in EXPLORATION_DEPARTURES.items()) if len(f)}
    unlimited = table[table["variant"] == "unlimited-1000"]
    ceiling = _ceiling(store, one) if len(one) else pd.DataFrame()

    def objects(frame: pd.DataFrame, algo: str, w: float, kind: str
                ) -> tuple[Interval | None, np.ndarray, np.ndarray]:
        rl = flights_of(frame, "eval", wind=w, algo=algo)
        cov = flights_of(frame, kind, wind=w, algo=algo)
        if not len(rl) or not len(cov):
            return None, np.zeros(0), np.zeros(0)
        a, b = paired(rl, rl["detected_one_battery"].astype(float), cov,
                      cov["detected_one_battery"].astype(float))
        return ratio_of_means(a, b), a, b

    for algo in algos:
        for w, claim_id in ((0.5, "4.4:two-fold"), (1.0, "abstract:four-fold")):
            c = BY_ID[claim_id]
            iv, a, b = objects(one, algo, w, stated)
            if iv is None:
                continue
            cap = ceiling[np.isclose(ceiling["wind_level"], w)] if len(ceiling) else ceiling
            context = ctx(c.test, 2, **{f"sweep_{axis}": objects(one, algo, w, kind)[0]
                                        for kind, axis in sweeps[1:]},
                          **{k: objects(f, algo, w, stated)[0] for k, f in others.items()})
            if len(cap) and cap["opt_one_battery"].notna().any():
                ceil = float(cap["opt_one_battery"].mean())
                context["clairvoyant ceiling"] = (
                    f"{ceil:.1f} objects, {ceil / max(np.mean(b), 1e-9):.2f}× the stated "
                    f"sweep (over {len(cap)} layouts)")
            rl = flights_of(one, "eval", wind=w, algo=algo)
            sec.claims.append(row(
                claim_id, f"4.4-objects-{algo}-w{w:g}", f"{ALGO_NAMES[algo]}: within one "
                f"battery at w/Wmax = {w:g} RL detects {c.paper} the objects of the sweep",
                iv, unit="×", digits=2,
                detail=f"RL {np.mean(a):.1f} vs sweep {np.mean(b):.1f} of "
                       f"{int(rl['goals'].max())}", context=context,
                note="ratio of means, paired by layout; the stated sweep (lines along x)"))

    def depleted(frame: pd.DataFrame, kind: str) -> Interval | None:
        f = flights_of(frame, kind, wind=max(winds), algo=algos[0])
        return estimate(per_unit(f, (f["termination"] == Termination.battery_empty.name
                                     ).astype(float)), bounds=(0, 1)) if len(f) else None

    if len(one):
        c = BY_ID["4.4:sweep-depletion"]
        sec.claims.append(row(
            c.id, "4.4-sweep-depleted", f"at w/Wmax {max(winds):g} the complete coverage sweep "
            "runs out of battery before it covers the field", depleted(one, stated),
            unit="share of sweeps", digits=2,
            context=ctx(c.test, 2, **{f"sweep_{axis}": depleted(one, kind)
                                      for kind, axis in sweeps[1:]},
                        battery_20min=depleted(others["battery_20min"], stated)
                        if "battery_20min" in others else None)))
    unl10 = table[table["variant"] == "unlimited"]

    def time_ratio(rl: pd.DataFrame, cov: pd.DataFrame) -> Interval:
        return ratio_of_means(*paired(rl, _time_all(rl), cov, _time_all(cov)))

    for algo in algos:
        t0 = flights_of(tenth, "episode", wind=0.0, algo=algo)
        g0 = flights_of(unl10, "eval", wind=0.0, algo=algo)
        cov0 = flights_of(unl10, stated, wind=0.0, algo=algo)
        if not len(t0) or not len(cov0):
            continue
        a, b = paired(t0, _time_all(t0), cov0, _time_all(cov0))
        c = BY_ID["4.4:rapid-no-wind"]
        trained = int(t0["episode"].max()) + 1
        sec.claims.append(row(
            c.id, f"4.4-time-10-{algo}", f"{ALGO_NAMES[algo]}, no wind, unlimited battery: "
            f"the {trained}th learning episode finds all objects faster than the sweep",
            ratio_of_means(a, b), unit="× the sweep's time", digits=2,
            detail=(f"RL {np.mean(a):.0f} s vs sweep {np.mean(b):.0f} s; " if len(a) else "")
            + f"{found_all(t0).mean():.0%} of those episodes find all",
            context=ctx(c.test, 2, greedy_after_10=time_ratio(g0, cov0),
                        **{f"sweep_{axis}": time_ratio(t0, flights_of(unl10, kind, wind=0.0,
                                                                       algo=algo))
                           for kind, axis in sweeps[1:]}),
            note="ratio of means over layouts where both find all; the 10th learning "
                 "episode's own flight (ε ≈ 0 by then: the episodic ε over 10 episodes)"))
        top = max(winds)

        def against_calm(stat, f: pd.DataFrame, w: float) -> Interval:
            """`stat` of the flight times at wind `w` and in calm air, paired by layout."""
            hi, lo = f[np.isclose(f["wind_level"], w)], f[np.isclose(f["wind_level"], 0.0)]
            return stat(*paired(hi, _time_all(hi), lo, _time_all(lo)))

        mine = tenth[tenth["algo"] == algo]
        greedy = flights_of(unl10, "eval", algo=algo)
        if not (top > 0 and len(mine[np.isclose(mine["wind_level"], top)])):
            continue
        for claim_id, rid, words, stat, unit_text, digits, note in (
                ("4.4:longer-in-wind", "longer", "the flight to find all takes longer",
                 ratio_of_means, "× the calm flight time", 2, "ratio of means over layouts "
                 "where both find all"),
                ("4.4:spread-grows", "spread", "the flight times spread more across layouts",
                 spread_difference, "s (sd at the wind − sd in calm air)", 0, "standard "
                 "deviation over layouts, layouts where both find all, resampled together")):
            c = BY_ID[claim_id]
            sec.claims.append(row(
                claim_id, f"4.4-{rid}-{algo}", f"{ALGO_NAMES[algo]}, unlimited battery: "
                f"{words} at w/Wmax {top:g} than in calm air", against_calm(stat, mine, top),
                unit=unit_text, digits=digits,
                context=ctx(c.test, digits, greedy_after_10=against_calm(stat, greedy, top),
                            **{f"w/Wmax {w:g}": against_calm(stat, mine, w) for w in winds
                               if 0 < w < top}),
                note=f"the 10th learning episode's own flight; {note}"))
    for algo in algos:
        rl0 = flights_of(unlimited, "eval", wind=0.0, algo=algo)
        cov0 = flights_of(unlimited, stated, wind=0.0, algo=algo)
        if not len(rl0) or not len(cov0):
            continue
        a, b = paired(rl0, _time_all(rl0), cov0, _time_all(cov0))
        trained = int(rl0["episode"].max())  # what the cells trained (quick: fewer)
        nbs = table[table["variant"] == "unlimited-1000-no-battery-state"]
        c = BY_ID["4.4:shorter-flight"]
        sec.claims.append(row(
            "4.4:shorter-flight", f"4.4-time-1000-{algo}", f"{ALGO_NAMES[algo]}, no wind, "
            f"unlimited battery: after {trained} learning episodes (windscout's count; the "
            "paper names none) RL finds all objects faster than the sweep",
            ratio_of_means(a, b), unit="× the sweep's time", digits=2,
            detail=(f"RL {np.mean(a):.0f} s vs sweep {np.mean(b):.0f} s; " if len(a) else "")
            + f"{found_all(rl0).mean():.0%} of RL flights find all",
            context=ctx(c.test, 2, no_battery_state=time_ratio(
                flights_of(nbs, "eval", wind=0.0, algo=algo),
                flights_of(nbs, stated, wind=0.0, algo=algo)) if len(nbs) else None),
            note="greedy flights, ratio of means over layouts where both find all"))
    if len(unlimited):
        ev = _optimum_layouts(store, flights_of(unlimited, "eval"))
        gaps = with_gap(store, ev)
        rows = []
        for w in winds:
            g = gaps[np.isclose(gaps["wind_level"], w)]
            for algo in algos:
                ga = g[g["algo"] == algo]
                rows.append([f"{w:+g}", ALGO_NAMES[algo],
                             estimate(per_unit(ga, ga["energy"])).text(1),
                             estimate(per_unit(ga, ga["opt_energy"])).text(1),
                             estimate(per_unit(ga, ga["gap_pct"]), bounds=(0, math.inf)).text(1)])
        sec.tables.append("Optimality gap of the plans learned in 1000 episodes (unlimited "
                          "battery; energy % of a battery):\n\n" + md_table(
                              ["w/Wmax", "planner", "RL energy", "optimum energy", "gap %"],
                              rows))
        sec.claims.append(row(
            "4.4:shorter-flight", "4.4-gap", "the learned plans are near-optimal (within 5 % "
            "of the clairvoyant optimum's energy)", estimate(
                gaps["gap_pct"], bounds=(0, math.inf), cluster=gaps["seed"]), test=le(5.0),
            threshold_from=WINDSCOUT, paper="energy-aware", unit="% above optimum",
            detail=f"{gaps['gap_pct'].notna().mean():.0%} of greedy flights find all (the gap "
                   "counts those only)", note="the 5 % band is windscout's"))
    if len(one):
        _battery_rows(sec, store, table, one, others.get("battery_20min"))
        w = winds[-1]
        rl = flights_of(one, "eval", wind=w, algo=algos[-1]).iloc[0]
        flown = [(f"{ALGO_NAMES[algos[-1]]} greedy", rl, "-")]
        for kind, axis in sweeps[:2]:
            cover = flights_of(one, kind, wind=w, seed=rl["seed"]).iloc[0]
            flown.append((f"sweep {axis}", cover, "--" if kind == stated else ":"))
        cfg = scenario_of(store, one)
        # one map per flight: three long flights over 441 cells on one map hide each other
        panels = [{"cfg": cfg, "wind": w, "layout": int(r["layout"]),
                   "title": f"{name}: {int(r['detected_one_battery'])}/{int(r['goals'])} "
                            f"found in one battery, {int(r['steps'])} moves",
                   "paths": [(name, store.flight(r), style)]} for name, r, style in flown]
        publish_paths(sec, panels, out, "exploration_paths",
                      f"One battery on the 630 m field, w/Wmax {w:g}, layout "
                      f"{int(rl['layout'])}", (
                          "Ours: the RL greedy flight and the stated sweep (x) and the one "
                          "across it (y) on one battery, one map each (arrows: direction of "
                          "flight; colour: battery left). The paper shows no such figure."))
    return sec


def _battery_rows(sec: Section, store: ResultStore, table: pd.DataFrame, one: pd.DataFrame,
                  twenty: pd.DataFrame | None) -> None:
    """Row 4.4-battery: the share of the battery the calm complete sweep uses, flown through
    the env's own step with nothing to detect (the cells' "battery-sweep" flight), with the
    way it ended (`sweep_end`, which must be plan_done: a sweep that runs out reads 1.00) and
    the planned cost ÷ battery beside it; and row 4.4-state-space, the table's size."""
    from windscout.experiments.shared import planned_sweep_share
    from windscout.world.model import SurveyModel

    def share(frame: pd.DataFrame | None) -> tuple[pd.Series | None, ScenarioConfig | None]:
        if frame is None:
            return None, None
        f = flights_of(frame, "battery-sweep")
        return (f.iloc[0], scenario_of(store, f)) if len(f) else (None, None)

    flown, cfg = share(one)
    c = BY_ID["4.4:sweep-takes-battery"]
    if flown is not None:
        model = SurveyModel(cfg)
        calm = model.power.straight_calm_cost()  # units per calm cell
        minutes = model.capacity / calm * cfg.world.cell_m[0] / cfg.uav.ground_speed_mps / 60
        paper_units = 20 * 60 * cfg.uav.ground_speed_mps / cfg.world.cell_m[0] * calm
        other, other_cfg = share(twenty)
        context = {}
        if other is not None:
            context = ctx(c.test, 2, battery_20min=Interval.point(other["energy"] / 100.0))
            context["battery 20min"] += (f" (sweep end {other['termination']}, capacity "
                                         f"{SurveyModel(other_cfg).capacity:.1f} units)")
        sec.claims.append(row(
            c.id, "4.4-battery", "the calm complete sweep (every lane of the 50 %-overlap "
            "sweep: every cell centre) takes one battery", Interval.point(
                flown["energy"] / 100.0), unit="share", digits=4,
            detail=f"ends {flown['termination']} after {int(flown['steps'])} moves; planned "
                   f"cost ÷ battery {planned_sweep_share(store, cfg):.4f}; this battery "
                   f"{model.capacity:.1f} units = {minutes:.1f} min at "
                   f"{cfg.uav.ground_speed_mps:g} m/s in calm air; the paper's 20 min "
                   f"(≈ 26.4 km) would be {paper_units:.1f} units, the variant battery-20min",
            context=context,
            fields={"sweep_end": str(flown["termination"]),
                    "planned_share": planned_sweep_share(store, cfg)},
            note="flown through the Gymnasium env's own step, the detector blind (so only the "
                 "plan or the battery ends it), the stated sweep in calm air"))
    if cfg is None:
        cfg = scenario_of(store, one)
    from windscout.world.grid import Grid

    grid = Grid.from_config(cfg.world)
    bins = int(store.agent(str(one["cell_id"].iloc[0])).agent.battery_bins)
    size = grid.n_cells * 5 * grid.n_actions
    sec.claims.append(row(
        "4.4:state-action-space", "4.4-state-space", "2205 states, 110250 state-action values "
        "over 5 winds and 10 actions", Interval.point(size), unit="state-action values",
        digits=0, detail=f"{grid.n_cells} cells × 5 winds × {grid.n_actions} actions; with "
                         f"the battery in the state ({bins} bins) the table holds "
                         f"{size * bins:,}",
        note="the paper's count holds no battery, which §3.1 lists in the state"))


def _optimum_layouts(store: ResultStore, flights: pd.DataFrame) -> pd.DataFrame:
    """`flights` whose layouts' optima the analysis reads: all of them (the cells of the
    variant solve them as they run, option `optimum`, so in a quick run too)."""
    return flights


def _ceiling(store: ResultStore, one: pd.DataFrame) -> pd.DataFrame:
    """The clairvoyant ceiling of a one-battery flight per (wind, layout): objects the
    optimum with known goals (unlimited battery, the least energy to find all) finds within
    one battery."""
    ev = _optimum_layouts(store, flights_of(one, "eval"))
    return optima_per_layout(store, ev[ev["wind_level"] > 0], unlimited=True)
