"""§4.1, the planar 5 × 5 grid (experiment `planar`, planar.yaml): the RL planner against
the complete-coverage sweep, and its path against the clairvoyant optimum.

Claims filled (`claims.CLAIMS`): 4.1:sweep-29-steps, 4.1:sweep-reward-50,
4.1:sweep-first-ball, 4.1:sweep-depletion (the sweep in high wind), 4.1:ten-episodes (the
first episode that finds all, the greedy path at every wind), 4.1:toward-optimality (the gap
to the optimum, per learner state and wind), 4.1:calm-extra-steps, 4.1:lower-cr, and
4.2:episodic-faster (the episodic ε against a constant ε, measured here). Their context
columns: the other sweeps and the departures from the paper's setup (`PLANAR_DEPARTURES`).

Figures: planar_rewards (reward per episode against the sweep), planar_paths (the greedy
path against the sweep), planar_policy (the saved agent's max Q and greedy action),
planar_camera (the camera's streams above a ball) and, in the full report, planar_flight.gif.
Tables: balls, energy, moves and flight time per wind and planner; the optimality gap per
wind and learner state.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.experiments.analyses.convergence import CONVERGED, converged_at, first_all_found
from windscout.experiments.analyses.estimates import ctx, estimate, paired, per_unit, with_gap
from windscout.experiments.analyses.publish import agent_heatmaps, md_table, publish, publish_paths
from windscout.experiments.analyses.rows import (
    AXIS_NAMES,
    episodes_of,
    flights_of,
    found_all,
    scenario_of,
    sweeps_flown,
    winds_of,
)
from windscout.experiments.claims import BY_ID, WINDSCOUT, row
from windscout.experiments.figures import EXTRAS, curve, figure_files, pyplot, reusable, save
from windscout.experiments.report import Section
from windscout.experiments.stats import Interval, censored_summary, ge, paired_difference
from windscout.experiments.store import ResultStore
from windscout.world.dynamics import Termination

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

PLANAR_DEPARTURES = {"per_wind_episodic": "episodic", "preset_layout": "preset-layout",
                     "no_battery_state": "no-battery-state"}  # context name: variant
GAP_TOLERANCE_PCT = BY_ID["4.1:toward-optimality"].test.value  # "optimal": within 5 %
STATE_WORDS = {"paper": "the paper's state", "found": "found-set state, --state found"}


def _variant(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """The rows of one variant, or all rows if the experiment has no such variant."""
    rows = table[table["variant"] == name]
    return rows if len(rows) else table


def planar(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
           out: Path) -> Section:
    from windscout.experiments.shared import STATED_SWEEP, stated_axis, sweep_moves

    sec = Section(exp.title, exp.claim)
    # the learning curve and the first episodes: constant ε at each wind (the paper's first
    # phase); the converged path: the paper's two-phase plan over all winds, flown greedily
    # at each (eval rows carry the wind they flew in `wind_level`)
    learning, converged = _variant(table, "constant"), _variant(table, "two-phase")
    others = {k: f for k, f in ((k, table[table["variant"] == v])
                                for k, v in PLANAR_DEPARTURES.items()) if len(f)}
    winds = winds_of(learning)[::-1]
    high = max(winds)
    shown = [w for w in winds if w in (high, 0.0)] or winds[:1]
    plt = pyplot()  # matplotlib, loaded when a figure is drawn
    fig, axes = plt.subplots(1, len(shown), figsize=(6 * len(shown), 3.6),
                             constrained_layout=True, squeeze=False)
    for ax, w in zip(axes[0], shown):
        curve(ax, episodes_of(learning, wind=w), "return", "RL planner (ε-greedy training)")
        cov = flights_of(learning, "coverage", wind=w)
        ax.axhline(cov["return"].mean(), color="tab:red", ls="--",
                   label=f"complete coverage ({cov['return'].mean():.0f})")
        ax.set_xlabel("episode")
        ax.set_ylabel("return")
        ax.set_title(f"w/Wmax = {w:+g}")
        ax.legend(fontsize=8)
    fig.suptitle("Reward per episode, RL against complete coverage (planar-5x5)")
    publish(sec, fig, out, "planar_rewards", (
        "Paper (rewards_comparison): the sweep's reward is a flat −50 in high wind while RL "
        "rises within about 10 episodes. Ours: the same panels (constant ε at each wind), "
        "mean over the layouts with a 95 % band (none below 3)."))
    sec.text += (f"The sweep every row compares with is the stated sweep: {STATED_SWEEP}; "
                 "the sweeps along x, y and the cheaper axis (best) are in the rows' context "
                 "where they differ. Layouts: seed n flies its own random layout of 4 balls "
                 "on cell centres, so every interval is over layouts.")

    cfg = scenario_of(store, learning)
    sweep = sweep_moves(store, cfg, stated_axis(cfg))
    sec.claims.append(row(
        "4.1:sweep-29-steps", "4.1-sweep-moves", "complete coverage of the 5×5 grid takes 29 "
        "steps", Interval.point(sweep["moves"]), unit="moves", digits=0,
        detail=f"the planned sweep through all {sweep['cells']} cell centres",
        note=f"a count, ×/÷ 1.5 as every count; a sweep of 25 cell centres from a corner needs "
             f"{sweep['cells'] - 1} moves, so 29 must count something else (turns?)"))
    cov = flights_of(learning, "coverage", wind=high)
    rewards = cfg.reward

    def paper_reward(f: pd.DataFrame) -> pd.Series:
        # the paper's reward without step costs: C_r per detection plus the ending's reward
        return f["detected"] * rewards.detection + f["termination"].map(
            lambda end: Termination[end].reward(rewards))

    sweeps = sweeps_flown(learning)
    # the sweep rows' context: the other axes, and the stated sweep on the preset's layout
    axis_ctx = {f"sweep {AXIS_NAMES[kind]}": flights_of(learning, kind, wind=high)
                for kind, _ in sweeps[1:]}
    if "preset_layout" in others:
        axis_ctx["preset layout"] = flights_of(others["preset_layout"], "coverage",
                                               wind_level=high)
    c = BY_ID["4.1:sweep-reward-50"]
    sec.claims.append(row(
        c.id, "4.1-sweep-reward", "in high wind the sweep's reward is about −50",
        estimate(per_unit(cov, paper_reward(cov))),
        detail=f"{(cov['termination'] == Termination.battery_empty.name).mean():.0%} of sweeps "
               "end on an empty battery",
        context=ctx(c.test, **{k: estimate(per_unit(f, paper_reward(f)))
                               for k, f in axis_ctx.items()}),
        note="ours counts step costs in the return; this row is C_r·detections + the "
             "ending's reward, as the paper's −50"))
    c = BY_ID["4.1:sweep-first-ball"]

    def balls(f: pd.DataFrame) -> Interval:
        return estimate(per_unit(f, f["detected"].astype(float)),
                        bounds=(0, float(f["goals"].max())))

    sec.claims.append(row(
        c.id, "4.1-sweep-first-ball", "in high wind the sweep runs out of battery just after "
        "the first ball", balls(cov), unit="balls",
        context=ctx(c.test, **{k: balls(f) for k, f in axis_ctx.items()})))
    c = BY_ID["4.1:sweep-depletion"]

    def empty(f: pd.DataFrame) -> Interval:
        return estimate(per_unit(f, (f["termination"] == Termination.battery_empty.name
                                     ).astype(float)), bounds=(0, 1))

    sec.claims.append(row(
        c.id, "4.1-sweep-depleted", f"at the highest wind (w/Wmax {high:+g}) the complete "
        "coverage sweep empties the battery", empty(cov), unit="share of sweeps", digits=2,
        context=ctx(c.test, 2, **{k: empty(f) for k, f in axis_ctx.items()})))
    first = first_all_found(episodes_of(learning, wind=high))
    cens = censored_summary(first["episodes"], first["censored"],
                            float(episodes_of(learning)["episode"].max() + 1))
    sec.claims.append(row(
        "4.1:ten-episodes", "4.1-ten-episodes", "the RL planner finds all balls within about "
        f"10 episodes (w/Wmax {high:+g}, constant ε)", cens.interval, unit="episodes",
        digits=1, censored=cens, detail="first training episode that finds all"))
    ev = flights_of(converged, "eval")

    def all_winds(f: pd.DataFrame) -> Interval:
        e = flights_of(f, "eval")
        return estimate(per_unit(e, found_all(e)), bounds=(0, 1))

    sec.claims.append(row(
        "4.1:ten-episodes", "4.1-all-winds", "the learned greedy path finds all 4 balls at "
        "every wind", all_winds(converged), test=ge(1.0), threshold_from=WINDSCOUT,
        paper="all", unit="share", digits=2,
        detail=f"greedy flights at {len(winds)} winds "
               f"({', '.join(f'{w:+g}' for w in sorted(winds))})",
        context=ctx(ge(1.0), 2, **{k: all_winds(f) for k, f in others.items()}),
        note="\"at every wind\" is windscout's reading"))

    gaps = with_gap(store, ev)
    other_gaps = {k: with_gap(store, flights_of(f, "eval")) for k, f in others.items()}

    def mean_gap(g: pd.DataFrame) -> Interval:
        return estimate(g["gap_pct"], bounds=(0, math.inf), cluster=g["seed"])

    found_v = table[table["variant"] == "found"]
    found_gaps = with_gap(store, flights_of(found_v, "eval")) if len(found_v) else None
    c = BY_ID["4.1:toward-optimality"]
    sec.claims.append(row(
        c.id, "4.1-optimal", "the RL planner's path converges toward the optimum (its energy "
        "within 5 % of the clairvoyant optimum's)", mean_gap(gaps), unit="% above optimum",
        detail=f"{gaps['gap_pct'].notna().mean():.0%} of greedy flights find all "
               "(the gap counts those only)",
        context=ctx(c.test, **{k: mean_gap(g) for k, g in other_gaps.items()},
                    found_state=None if found_gaps is None else mean_gap(found_gaps)),
        note="optimum: planners.optimum.solve_optimum with known goals; gap as "
             "planners.optimum.gap_pct"))

    def calm_extra(g: pd.DataFrame) -> Interval | None:
        calm = g[np.isclose(g["wind_level"], 0.0)]
        return estimate(per_unit(calm, calm["steps"] - calm["opt_steps"])) if len(calm) else None

    c = BY_ID["4.1:calm-extra-steps"]
    if calm_extra(gaps) is not None:
        sec.claims.append(row(
            c.id, "4.1-calm-steps", "in calm air the step costs do not force the agent to "
            "minimise its steps", calm_extra(gaps), unit="moves more than the optimum",
            context=ctx(c.test, **{k: calm_extra(g) for k, g in other_gaps.items()}),
            note="greedy moves − the least-energy plan's moves, per layout, w/Wmax 0"))
    low_cr = table[table["variant"] == "low-cr"]

    def saved(base_rows: pd.DataFrame, low_rows: pd.DataFrame) -> Interval:
        base = flights_of(base_rows, "eval", wind_level=0.0)
        low = flights_of(low_rows, "eval", wind_level=0.0)
        return paired_difference(*paired(base, base["steps"].astype(float), low,
                                          low["steps"].astype(float)))

    if len(low_cr):
        c_r = scenario_of(store, low_cr).reward.detection
        low_nbs = table[table["variant"] == "low-cr-no-battery-state"]
        c = BY_ID["4.1:lower-cr"]
        sec.claims.append(row(
            c.id, "4.1-lower-cr", f"reducing C_r (here {rewards.detection:g} → {c_r:g}) makes "
            "the calm-air path shorter", saved(converged, low_cr), unit="moves saved",
            context=ctx(c.test, no_battery_state=saved(others["no_battery_state"], low_nbs)
                        if len(low_nbs) and "no_battery_state" in others else None),
            note="paired by layout: greedy moves at C_r as preset − at the reduced C_r, "
                 "w/Wmax 0, both two-phase"))
    # the paper's episodic ε against a constant ε: episodes to converge, at the same wind
    # over the same number of episodes (both arms train as long), each over its whole run
    episodic = table[table["variant"] == "episodic"]
    if len(episodic):
        n_first = int(min(episodes_of(learning)["episode"].max(),
                          episodes_of(episodic)["episode"].max())) + 1
        crit = {"window": 10, "share": 0.8}
        c_const = converged_at(episodes_of(learning, wind=high), limit=n_first, **crit)
        c_epi = converged_at(episodes_of(episodic, wind=high), limit=n_first, **crit)
        both = c_const.merge(c_epi, on=["algo", "seed"], suffixes=("_c", "_e"))
        any_cens = bool(both["censored_c"].any() or both["censored_e"].any())
        sec.claims.append(row(
            "4.2:episodic-faster", "4.1-episodic-eps", "the episodic ε converges faster than "
            f"a constant ε (w/Wmax {high:+g})", paired_difference(both["episodes_c"],
                                                                 both["episodes_e"]),
            section="4.1", unit="episodes saved",
            censored=censored_summary(both["episodes_e"], both["censored_e"]
                                      | both["censored_c"], n_first) if any_cens else None,
            detail=f"constant {c_const['episodes'].mean():.0f}, episodic "
                   f"{c_epi['episodes'].mean():.0f} episodes (mean, censored at {n_first})",
            note=CONVERGED.format(**crit) + f"; both arms {n_first} episodes at this wind, the "
                 "episodic ε decaying over them (eq:episodic); paired by layout: constant − "
                 "episodic"))

    _optimality_per_wind(sec, store, {"paper": gaps, "found": found_gaps}, winds)

    cfg = scenario_of(store, converged)
    panels = []
    for w in shown:
        rl = flights_of(converged, "eval", wind_level=w).iloc[0]
        sw = flights_of(learning, "coverage", wind=w, seed=rl["seed"]).iloc[0]
        panels.append({"cfg": cfg, "wind": w, "layout": int(rl["layout"]),
                       "title": f"w/Wmax {w:+g}: RL {rl['steps']} moves, {rl['energy']:.0f} %\n"
                                f"sweep {sw['steps']} moves, {sw['energy']:.0f} %",
                       "paths": [("RL greedy", store.flight(rl), "-"),
                                 ("coverage sweep", store.flight(sw), "--")]})
    publish_paths(sec, panels, out, "planar_paths",
                  "The RL planner's path against the complete-coverage sweep", (
                      "Paper (OptimumvsNaive): the RL path against the complete-coverage "
                      "sweep, wind along x (left) and none (right). Ours: the saved greedy "
                      "flight (two-phase) and the stated sweep of the first layout, arrows "
                      "give the direction of flight."))
    rows = []
    for w in sorted(winds):
        for rec, f in (("RL", flights_of(converged, "eval", wind_level=w)),
                       ("coverage", flights_of(learning, "coverage", wind=w))):
            rows.append([f"{w:+g}", rec,
                         estimate(per_unit(f, f["detected"].astype(float))).text(1),
                         estimate(per_unit(f, f["energy"])).text(1),
                         estimate(per_unit(f, f["steps"].astype(float))).text(1),
                         estimate(per_unit(f, f["flight_time_s"])).text(0)])
    sec.tables.append(md_table(["w/Wmax", "planner", "balls found", "energy %", "moves",
                                "flight time s"], rows))
    sec.figures += agent_heatmaps(exp, converged, store, out, "planar")
    sec.captions["planar_policy"] = (
        "The paper shows no Q-table. Ours: max Q (over the battery bins) and the greedy action "
        "per cell and wind of the saved agent of the first layout (two-phase, all winds).")
    sec.figures += _camera_and_gif(exp, converged, store, out, high)
    sec.captions["planar_camera"] = (
        "Paper (Simulation): the Unreal Engine view with the detections on the image stream. "
        "Ours: the renderer's segmentation, depth and scene streams above a ball, with the "
        "detector's boxes.")
    sec.captions["planar_flight"] = (
        "Paper (Simulation, its demo video): a flight in the simulator. Ours: the greedy "
        "flight of the first layout at the highest wind, map and camera, one frame a move.")
    return sec


def gap_bound(gaps: pd.DataFrame) -> pd.Series:
    """Per flight of `with_gap(...)`: its gap % where it found every goal, else a lower
    bound of it, the energy it spent above the optimum's (finishing the survey from where it
    stopped costs at least that much; 100 % energy on an empty battery)."""
    spent = 100.0 * (gaps["energy"] / gaps["opt_energy"] - 1.0)
    return gaps["gap_pct"].where(gaps["gap_pct"].notna(), spent)


def _optimality_per_wind(sec: Section, store: ResultStore, gaps: dict[str, pd.DataFrame | None],
                         winds: list[float]) -> None:
    """Claim rows "the RL path is optimal" per learner state and wind (the gap of each seed's
    greedy plan to the certified optimum, 95 % CI over seeds, against GAP_TOLERANCE_PCT), and
    the table of energies, gaps and moves beside the optimum's."""
    header = ["w/Wmax", "optimum energy", "optimum moves"]
    states = {k: g for k, g in gaps.items() if g is not None and len(g)}
    for state in states:
        header += [f"{state} state: energy", "gap %", "moves", "found all"]
    rows = []
    for w in sorted(winds):
        first = next(iter(states.values()))
        o = first[np.isclose(first["wind_level"], w)]
        line = [f"{w:+g}", estimate(per_unit(o, o["opt_energy"])).text(1),
               estimate(per_unit(o, o["opt_steps"].astype(float))).text(0)]
        for state, frame in states.items():
            g = frame[np.isclose(frame["wind_level"], w)]
            if not len(g):
                line += ["n/a"] * 4
                continue
            ok = g["gap_pct"].notna()
            gap = estimate(per_unit(g, gap_bound(g)), bounds=(0, math.inf))
            line += [estimate(per_unit(g, g["energy"])).text(1), gap.text(1),
                    estimate(per_unit(g, g["steps"].astype(float))).text(1),
                    f"{int(ok.sum())}/{len(g)}"]
            proven = bool(g["opt_proven"].astype(bool).all())
            sec.claims.append(row(
                "4.1:toward-optimality", f"4.1-optimal-{state}-w{w:g}", f"the RL planner's path "
                f"is optimal at w/Wmax {w:+g} ({STATE_WORDS[state]}): its energy within "
                f"{GAP_TOLERANCE_PCT:g} % of the optimum's", gap, unit="% above optimum",
                detail=f"{int(ok.sum())} of {len(g)} greedy plans find every goal"
                       + ("" if ok.all() else " (the others count at the energy they spent "
                                              "above the optimum's: a lower bound)")
                       + ("" if proven else "; optimum not proven"),
                note="gap to planners.optimum (known goals) per layout; " + (
                    "Q-table state: cell, wind and battery (two-phase)" if state == "paper" else
                    "planar.yaml's variant found: the state also holds the set of goals "
                    "found, so a greedy plan can pass a cell twice")))
        rows.append(line)
    sec.tables.append("Optimality gap of the learned greedy plans (energy % of a battery; gap "
                      "% above the certified optimum, a lower bound where a plan missed a "
                      "goal), per learner state:\n\n" + md_table(header, rows))


def _camera_and_gif(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                    out: Path, wind: float) -> list[Path]:
    """The camera's three streams with the detector's boxes above a ball, and (`EXTRAS`) a
    GIF of the greedy flight (map + camera inset) of the first seed's cell at `wind`, as in
    the paper's simulation figure and demo."""
    from windscout.env import SurveyEnv
    from windscout.viz import camera_figure, flight_gif

    gif = [out / "planar_flight.gif"] if EXTRAS["on"] else []
    files = [*figure_files(out / "planar_camera"), *gif]
    if reusable(*files):
        return files
    rows = flights_of(table, "eval", wind_level=wind, algo=exp.algorithms[0])
    first = rows.sort_values("seed", kind="stable").iloc[0]
    cfg = store.scenario(str(first["cell_id"]))
    env = SurveyEnv(config=cfg)
    env.reset(seed=0, options={"wind": wind})
    x, y = env.perception.balls.positions_m[0]
    cell = (int(x // cfg.world.cell_m[0]), int(y // cfg.world.cell_m[1]), 0)
    figures = save(camera_figure(env, cell), out / "planar_camera")
    if gif:
        figures.append(flight_gif(cfg, store.flight(first), gif[0]))
    return figures
