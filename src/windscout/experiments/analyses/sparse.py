"""§4.2, the sparse world with a charger (experiment `sparse`, sparse.yaml): Q-learning
against SARSA at each wind, the charger's part, and the charger moved to (20, 0).

Claims filled (`claims.CLAIMS`): 4.2:wmax-needs-charger, 4.2:goal1-one-battery,
4.2:headwind-drain, 4.2:sarsa-charger, 4.2:q-no-charger, 4.2:sarsa-lower-reward,
4.2:sarsa-lower-cost, 4.2:sarsa-conservative and 4.2:charger-moved-10x; the preset's world is
each row's context column "preset world". The paper's averages are the training episodes of
the last 10 % that complete the task (`last_successes`).

Figures: sparse_rewards_energy (reward and energy per wind and algorithm),
sparse_charger_moved (episodes finding both goals, charger as designed and moved),
sparse_paths (the greedy paths at w/Wmax +0.5). Table: reward, energy and the greedy flights
per algorithm and wind.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.experiments.analyses.convergence import CONVERGED, converged_at
from windscout.experiments.analyses.estimates import ctx, estimate, paired, per_unit
from windscout.experiments.analyses.publish import error_bar, md_table, publish, publish_paths
from windscout.experiments.analyses.rows import (
    ALGO_NAMES,
    Rows,
    episodes_of,
    episodes_trained,
    flights_of,
    found_all,
    scenario_of,
    values_of,
    winds_of,
)
from windscout.experiments.claims import BY_ID, row
from windscout.experiments.figures import curve, pyplot
from windscout.experiments.report import Section
from windscout.experiments.stats import (
    Interval,
    censored_summary,
    paired_difference,
    ratio_of_means,
)
from windscout.experiments.store import ResultStore

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig


def last_successes(episodes: pd.DataFrame) -> pd.DataFrame:
    """The paper's §4.2 averages (grid_prior: "after termination by successfully completing
    the task", "for the last 10% of overall episodes"): the training episodes of the last
    10 % of each run that found every goal."""
    late = episodes[episodes["episode"] >= episodes["episode"].max() * 0.9]
    return late[found_all(late) == 1]


def goal_on_first_battery(flight, goal_xy: np.ndarray, radius_m: float) -> bool:
    """Whether `flight` (a `Rollout`) labelled the goal at `goal_xy` on its first battery:
    its labels are in the order found, and the first `detected_one_battery` of them were
    found before the first recharge (or the flight's end)."""
    labels = np.asarray(flight.labels_m, float).reshape(-1, 2)
    near = np.flatnonzero(np.hypot(*(labels - goal_xy).T) <= radius_m)
    return bool(len(near)) and int(near[0]) < flight.detected_one_battery


def sparse(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
           out: Path) -> Section:
    from windscout.world.goals import goal_layout

    sec = Section(exp.title, exp.claim)
    view = Rows(table)  # millions of episode rows (the moved charger trains long): not copied
    default, moved = view.where(variant="default"), view.where(variant="charger-moved")
    preset = view.where(variant="preset-world")
    winds = winds_of(default)
    algos = [a for a in exp.algorithms if a in values_of(default, "algo")]
    cfg = scenario_of(store, default)
    sec.text += (f"The world ({cfg.world.size_cells[0]} × {cfg.world.size_cells[1]} cells, start "
                 f"{list(cfg.world.start[:2])}, goals {[list(c) for c in cfg.goals.cells]}, "
                 f"charger {list(cfg.world.charger[:2])}; moved: (20, 0)) is derived in "
                 "sparse.yaml from what §4.2's text fixes; its figure is not in the text. The "
                 "preset's 10 × 8 world is the context column \"preset world\".")
    plt = pyplot()  # matplotlib, loaded when a figure is drawn
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    width = 0.8 / max(1, len(algos))
    rows = []
    for n, algo in enumerate(algos):
        means, errs, emeans, eerrs = [], [], [], []
        for w in winds:
            done = last_successes(episodes_of(default, algo=algo, wind=w))
            r = estimate(done.groupby("seed")["return"].mean())
            e = estimate(done.groupby("seed")["energy"].mean(), bounds=(0, math.inf))
            means.append(r.mean)
            errs.append(error_bar(r))
            emeans.append(e.mean)
            eerrs.append(error_bar(e))
            ev = flights_of(default, "eval", algo=algo, wind=w)
            rows.append([ALGO_NAMES[algo], f"{w:+g}", r.text(1), e.text(1),
                         f"{found_all(ev).mean():.0%}", f"{ev['visited_charger'].mean():.0%}",
                         estimate(per_unit(ev, ev["energy"])).text(1)])
        x = np.arange(len(winds)) + (n - (len(algos) - 1) / 2) * width
        axes[0].bar(x, means, width, yerr=np.array(errs).T, label=ALGO_NAMES[algo], capsize=3)
        axes[1].bar(x, emeans, width, yerr=np.array(eerrs).T, label=ALGO_NAMES[algo],
                    capsize=3)
    for ax, label in zip(axes, ("A) average reward, last 10 %, task completed",
                                "B) average energy (battery %), last 10 %, task completed")):
        ax.set_xticks(np.arange(len(winds)), [f"{w:+g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=8)
    publish(sec, fig, out, "sparse_rewards_energy", (
        "Paper (grid_prior): reward and energy of Q-learning and SARSA per wind after "
        "completing the task, last 10 % of episodes. Ours: the same (the training episodes of "
        "the last 10 % that find both goals), 95 % bootstrap intervals over seeds (none below "
        "3; a wind where no late episode completes the task has no bar)."))
    sec.tables.append(md_table(["algorithm", "w/Wmax", "reward (last 10 %, completed)",
                                "energy % (last 10 %, completed)", "greedy finds both",
                                "greedy visits charger", "greedy energy %"], rows))

    wmax = max(winds)
    unit = ("algo", "seed")

    def via_charger(frame) -> Interval:
        e = flights_of(frame, "eval", wind=wmax)
        done = e[found_all(e) == 1]
        return estimate(per_unit(done, done["visited_charger"], unit), bounds=(0, 1))

    ev = flights_of(default, "eval", wind=wmax)
    c = BY_ID["4.2:wmax-needs-charger"]
    sec.claims.append(row(
        c.id, "4.2-wmax-charger", "at Wmax every path that finds both goals visits the "
        "charger", via_charger(default), unit="share", digits=2,
        detail=f"{int(found_all(ev).sum())} of {len(ev)} greedy flights (both algorithms) find "
               "both", context=ctx(c.test, 2, preset_world=via_charger(preset)
                                   if len(preset) else None)))

    def goal1(frame) -> Interval:
        e = flights_of(frame, "eval")
        f_cfg = scenario_of(store, e)
        goal = goal_layout(f_cfg, 0).positions_m[0]
        hit = pd.Series([float(goal_on_first_battery(store.flight(r), goal,
                                                     f_cfg.detector.match_radius_m))
                         for _, r in e.iterrows()], index=e.index)
        return estimate(per_unit(e, hit, unit), bounds=(0, 1))

    c = BY_ID["4.2:goal1-one-battery"]
    sec.claims.append(row(
        c.id, "4.2-goal1-one-battery", "goal 1 is reached on a single battery by both "
        "algorithms (every wind)", goal1(default), unit="share", digits=2,
        context=ctx(c.test, 2, preset_world=goal1(preset) if len(preset) else None),
        note="share of greedy flights that label goal 1 (the nearer goal) before their first "
             "recharge or the end of their battery; units: (algorithm, seed), every wind"))

    def drain(frame, algo: str) -> Interval | None:
        ep = episodes_of(frame, algo=algo)
        late = ep[ep["episode"] >= ep["episode"].max() * 0.9]
        per_move = late["energy"] / late["steps"].clip(lower=1)
        head = late["wind"] > 0
        calm = np.isclose(late["wind"], 0.0)
        if not head.any() or not calm.any():
            return None
        a, b = paired(late[head], per_move[head], late[calm], per_move[calm])
        return ratio_of_means(a, b)

    c = BY_ID["4.2:headwind-drain"]
    for algo in algos:
        sec.claims.append(row(
            c.id, "4.2-headwind-drain" + ("" if algo == algos[0] else f"-{algo}"),
            f"{ALGO_NAMES[algo]}: the headwinds (W_max/2, W_max) drain the battery faster per "
            "move than calm air", drain(default, algo), unit="× the calm battery % per move",
            digits=2, context=ctx(c.test, 2, preset_world=drain(preset, algo)
                                  if len(preset) else None),
            note="battery % per move of the training episodes of the last 10 %, at w/Wmax "
                 "+0.5 and +1 (mean of both, per seed) over w/Wmax 0, paired by seed"))
    if 0.5 in winds and {"q", "sarsa"} <= set(algos):
        def at_half(frame, algo: str) -> pd.DataFrame:
            return flights_of(frame, "eval", algo=algo, wind=0.5)

        def share_charger(frame, algo: str) -> Interval:
            f = at_half(frame, algo)
            return estimate(per_unit(f, f["visited_charger"]), bounds=(0, 1))

        c = BY_ID["4.2:sarsa-charger"]
        sec.claims.append(row(
            c.id, "4.2-sarsa-charger", "at Wmax/2 SARSA's path visits the charger",
            share_charger(default, "sarsa"), unit="share of seeds", digits=2,
            context=ctx(c.test, 2, preset_world=share_charger(preset, "sarsa")
                        if len(preset) else None)))
        c = BY_ID["4.2:q-no-charger"]
        sec.claims.append(row(
            c.id, "4.2-q-no-charger", "at Wmax/2 Q-learning's path reaches goal 2 without "
            "recharging", share_charger(default, "q"), unit="share visiting the charger",
            digits=2, context=ctx(c.test, 2, preset_world=share_charger(preset, "q")
                                  if len(preset) else None)))

        def late_diff(frame, column: str) -> tuple[Interval, str]:
            q = last_successes(episodes_of(frame, algo="q", wind=0.5))
            sa = last_successes(episodes_of(frame, algo="sarsa", wind=0.5))
            a, b = paired(q, q[column], sa, sa[column])
            return paired_difference(a, b), (f"Q {np.mean(a):.1f}, SARSA {np.mean(b):.1f}"
                                             if len(a) else "no seed where both complete")

        def greedy_diff(frame, column: str) -> Interval:
            q, sa = at_half(frame, "q"), at_half(frame, "sarsa")
            return paired_difference(*paired(q, q[column], sa, sa[column]))

        for claim_id, rid, column, words, unit_text in (
                ("4.2:sarsa-lower-reward", "4.2-sarsa-lower-reward", "return",
                 "SARSA's reward is the lower", "reward (Q − SARSA)"),
                ("4.2:sarsa-lower-cost", "4.2-sarsa-cheaper", "energy",
                 "SARSA's path has the lower overall cost", "% battery (Q − SARSA)")):
            c = BY_ID[claim_id]
            iv, detail = late_diff(default, column)
            sec.claims.append(row(
                claim_id, rid, f"at Wmax/2 {words}", iv, unit=unit_text, detail=detail,
                context=ctx(c.test, 1, greedy_flights=greedy_diff(default, column),
                            preset_world=late_diff(preset, column)[0] if len(preset)
                            else None),
                note="the training episodes of the last 10 % that find both goals (the "
                     "paper's averages), per seed, paired by seed; greedy flights in the "
                     "context"))
    if {"q", "sarsa"} <= set(algos):
        def conservative(frame) -> Interval:
            q = flights_of(frame, "eval", algo="q")
            sa = flights_of(frame, "eval", algo="sarsa")
            return paired_difference(*paired(sa, sa["battery_end"], q, q["battery_end"],
                                             ("seed", "wind_level")))

        c = BY_ID["4.2:sarsa-conservative"]
        sec.claims.append(row(
            c.id, "4.2-sarsa-conservative", "SARSA's paths are more conservative (more "
            "battery left) than Q-learning's", conservative(default),
            unit="% battery left (SARSA − Q)",
            context=ctx(c.test, preset_world=conservative(preset) if len(preset) else None),
            note="greedy flights, paired by seed and wind over all winds; units resampled: "
                 "(seed, wind)"))
    crit = {"window": 50, "share": 0.5}
    for algo in algos if len(moved) else ():
        base = converged_at(episodes_of(default, wind=wmax, algo=algo), **crit)
        far = converged_at(episodes_of(moved, wind=wmax, algo=algo), **crit)
        limit = float(episodes_trained(moved, algo=algo))
        both = base.merge(far, on=["algo", "seed"], suffixes=("_b", "_m"))
        cens = censored_summary(both["episodes_m"], both["censored_m"] | both["censored_b"],
                                limit)
        base_c = censored_summary(base["episodes"], base["censored"],
                                  float(episodes_trained(default, algo=algo)))
        ratio = ratio_of_means(both["episodes_m"], both["episodes_b"])
        sec.claims.append(row(
            "4.2:charger-moved-10x", f"4.2-charger-moved-{algo}", f"{ALGO_NAMES[algo]}: "
            "moving the charger to (20, 0) multiplies the episodes to converge at Wmax by "
            "about 10", ratio, unit="×", censored=cens if cens.k else None,
            detail=f"charger as designed {base_c.text(0)}, moved {cens.text(0)} episodes",
            note=CONVERGED.format(**crit) + "; censored runs are never made into a ratio"))
    if len(moved):
        fig, axes = plt.subplots(1, len(algos), figsize=(6 * len(algos), 3.6),
                                 constrained_layout=True, squeeze=False)
        for ax, algo in zip(axes[0], algos):
            for name, frame in (("charger as designed", default), ("charger at (20, 0)", moved)):
                ep = episodes_of(frame, wind=wmax, algo=algo)  # its own rows (copy on write)
                ep["found_all"] = found_all(ep)
                curve(ax, ep, "found_all", name, window=50, bounds=(0, 50))
                del ep  # before the next selection, not after it
            ax.set_xlabel("episode")
            ax.set_ylabel("episodes finding both balls (per 50)")
            ax.set_title(f"w/Wmax {wmax:+g}, {ALGO_NAMES[algo]}", fontsize=10)
            ax.legend(fontsize=8)
        publish(sec, fig, out, "sparse_charger_moved", (
            "Paper (§4.2, text): moving the charger to (20, 0) multiplies the episodes to a "
            "reliable convergence by about 10. Ours: the share of training episodes that find "
            "both goals, per 50 episodes, for each algorithm."))
    half = 0.5 in winds
    panels = []
    for algo in algos:
        fl = flights_of(default, "eval", algo=algo, wind=0.5 if half else wmax)
        if len(fl):
            r = fl.iloc[0]
            panels.append({"cfg": cfg, "wind": float(r["wind"]), "layout": int(r["layout"]),
                           "title": f"{ALGO_NAMES[algo]}, seed {int(r['seed'])}",
                           "paths": [(f"{ALGO_NAMES[algo]} greedy", store.flight(r), "-")]})
    if panels:
        publish_paths(sec, panels, out, "sparse_paths",
                      "Greedy paths at w/Wmax = +0.5 (charger: blue square)", (
                          "Paper (§4.2, text): at Wmax/2 SARSA's path visits the charger, "
                          "Q-learning's reaches goal 2 without recharging. Ours: the saved "
                          "greedy flight of the first seed of each algorithm (arrows: "
                          "direction of flight; colour: battery left)."))
    return sec
