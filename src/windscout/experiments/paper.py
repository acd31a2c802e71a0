"""The paper's section 4, one analysis per experiment: from the tidy results table and what
its cells saved (agents, flights: `store.ResultStore`) to its figures, its table of numbers
and its claims (paper's number, ours with a 95 % CI, verdict). Analyses never train or fly:
a path is drawn from the cell's saved rollout, a policy from its saved agent.

`ANALYSES` at the end is the one registry of analyses by name; experiment files name one
(`ExperimentConfig.analysis`, validated against it). This module does not import the specs,
so the spec can read the registry without an import cycle.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig
from windscout.experiments.figures import (
    EXTRAS,
    curve,
    figure_files,
    policy_heatmaps,
    reusable,
    save,
)
from windscout.experiments.figures import paths as paths_figure
from windscout.experiments.report import Claim, Section
from windscout.experiments.stats import (
    DESIGN,
    Interval,
    approx,
    bootstrap_mean,
    censored_summary,
    ge,
    gt,
    le,
    lt,
    paired_difference,
    ratio_of_means,
)
from windscout.experiments.store import ResultStore
from windscout.viz import flight_gif
from windscout.viz._pyplot import pyplot
from windscout.world.dynamics import Termination

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

plt = pyplot()  # matplotlib's pyplot on Agg

ALGO_NAMES = {"q": "Q-learning", "sarsa": "SARSA", "expected-sarsa": "Expected SARSA",
              "double-q": "Double Q-learning"}


def _episodes(table: pd.DataFrame | Rows, **where) -> pd.DataFrame:
    return _flights(table, "episode", **where)


def _flights(table: pd.DataFrame | Rows, record: str, **where) -> pd.DataFrame:
    """The rows of one record kind ("episode", "eval", "coverage") matching `where`."""
    rows = table if isinstance(table, Rows) else Rows(table)
    return rows.where(record=record, **where).frame()


def _values(table: pd.DataFrame | Rows, column: str) -> set:
    """The distinct values of a column (`set(table[column])`, without walking a million
    Arrow-backed strings one Python object at a time)."""
    return set(table[column].unique())


def _winds(table: pd.DataFrame | Rows) -> list[float]:
    """The cells' training winds (w/Wmax; cells trained on all winds have none), ascending."""
    return sorted({float(w) for w in table["wind"].dropna().unique()})


def _trained(table: pd.DataFrame | Rows, **where) -> int:
    """Training episodes of the longest run among the rows matching `where` (its last
    episode's number + 1), without copying its rows."""
    rows = table if isinstance(table, Rows) else Rows(table)
    return int(rows.where(record="episode", **where)["episode"].max()) + 1


def _mask(table: pd.DataFrame, column: str, value) -> np.ndarray:
    """Which rows of `table` have `column` equal to `value` (a float: within np.isclose)."""
    return (np.isclose(table[column].to_numpy(float), value) if isinstance(value, float)
            else (table[column] == value).to_numpy())


class Rows:
    """Rows of a results table chosen by column tests, not copied. An analysis selects from
    a table of millions of episode rows dozens of times; copying every column of a large
    selection (`table[table["variant"] == v]`) and testing the copy again cost seconds.
    Here each test (`_mask`) runs once over the whole table and is shared by the selections
    made from it (`where`); `_flights` and `_episodes` copy only the rows they return.
    `rows[column]`, `len(rows)` as a DataFrame's."""

    def __init__(self, table: pd.DataFrame, chosen: np.ndarray | None = None,
                 masks: dict | None = None) -> None:
        self.table = table
        self.chosen = np.ones(len(table), bool) if chosen is None else chosen
        self._masks = {} if masks is None else masks

    def where(self, **where) -> Rows:
        """These rows, those matching every (column, value) of `where`."""
        chosen = self.chosen
        for column, value in where.items():  # the type too: 1 and 1.0 test differently
            key = (column, type(value), value)
            if key not in self._masks:
                self._masks[key] = _mask(self.table, column, value)
            chosen = chosen & self._masks[key]
        return Rows(self.table, chosen, self._masks)

    def frame(self) -> pd.DataFrame:
        return self.table[self.chosen]

    def __getitem__(self, column: str) -> pd.Series:
        return self.table[column][self.chosen]

    def __len__(self) -> int:
        return int(self.chosen.sum())


def estimate(values, bounds: tuple[float, float] | None = None,
             cluster=None) -> Interval:
    """The table cells' statistic: `stats.bootstrap_mean` (a mean with its 95 % bootstrap
    interval, none below 3 units)."""
    return bootstrap_mean(list(values), bounds=bounds,
                          cluster=None if cluster is None else list(cluster))


def per_unit(rows: pd.DataFrame, values: pd.Series, unit=("seed",)) -> pd.Series:
    """`values` (aligned with `rows`) averaged per unit (default the seed, which is also
    its layout): the independent units the bootstrap resamples."""
    return values.groupby([rows[u] for u in unit]).mean()


def paired(a_rows: pd.DataFrame, a: pd.Series, b_rows: pd.DataFrame, b: pd.Series,
           unit=("seed",)) -> tuple[np.ndarray, np.ndarray]:
    """Per-unit means of a and b over the units both have, aligned (for paired statistics)."""
    ma, mb = per_unit(a_rows, a, unit), per_unit(b_rows, b, unit)
    common = ma.index.intersection(mb.index)
    return ma.loc[common].to_numpy(float), mb.loc[common].to_numpy(float)


def _scenario(store: ResultStore, rows: pd.DataFrame) -> ScenarioConfig:
    """The resolved scenario of the first cell among `rows` (`ResultStore.scenario`)."""
    return store.scenario(str(rows["cell_id"].iloc[0]))



def _publish(sec: Section, fig, out: Path, name: str, caption: str) -> None:
    """Save `fig` as out/name (.png and .svg) into the section, with its caption: what the
    paper shows, what ours shows."""
    sec.figures += save(fig, out / name)
    sec.captions[name] = caption

def _publish_paths(sec: Section, panels: list[dict], out: Path, name: str, title: str,
                   caption: str) -> None:
    """The map figure of `panels` (`viz.paths_figure`) saved as out/name into the section,
    with its caption."""
    sec.figures += paths_figure(panels, out / name, title)
    sec.captions[name] = caption


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def first_all_found(episodes: pd.DataFrame) -> pd.DataFrame:
    """Per (algo, seed): the first training episode (1-based) that found every goal, and
    whether the run never did (`censored`, at the run's length)."""
    out = []
    for (algo, seed), g in episodes.groupby(["algo", "seed"]):
        gs = g.sort_values("episode")
        hit = np.flatnonzero((gs["detected"] >= gs["goals"]).to_numpy())
        out.append({"algo": algo, "seed": seed, "censored": not len(hit),
                    "episodes": float(hit[0] + 1) if len(hit) else float(len(gs))})
    return pd.DataFrame(out, columns=["algo", "seed", "censored", "episodes"])


CONVERGED = ("converged: the first episode from which at least {share:.0%} of the next "
             "{window} training episodes find every goal; a run that never gets there is "
             "censored at its length")


def converged_at(episodes: pd.DataFrame, window: int = 50, share: float = 0.5,
                 limit: int | None = None) -> pd.DataFrame:
    """Per (algo, seed): the episodes to converge by the criterion `CONVERGED` (first
    `limit` episodes only, if given), and whether the run is censored (never converged)."""
    out = []
    for (algo, seed), g in episodes.groupby(["algo", "seed"]):
        gs = g.sort_values("episode")
        ok = (gs["detected"] >= gs["goals"]).to_numpy().astype(float)[:limit]
        hit = np.array([], int)
        if len(ok) >= window:
            rate = np.convolve(ok, np.ones(window) / window, mode="valid")
            hit = np.flatnonzero(rate >= share - 1e-12)
        out.append({"algo": algo, "seed": seed, "censored": not len(hit),
                    "episodes": float(hit[0] + 1) if len(hit) else float(len(ok))})
    return pd.DataFrame(out, columns=["algo", "seed", "censored", "episodes"])


SETTLED = ("settled: the first episode from which every {window}-episode mean reward stays "
           "within {tolerance:.0%} of the curve's range (largest minus smallest "
           "{window}-episode mean) of the last one; a run that settles only in its last two "
           "windows is censored at its length (it may still be changing)")


def settled_at(episodes: pd.DataFrame, window: int = 100, tolerance: float = 0.1
               ) -> pd.DataFrame:
    """Per seed: the episodes until the reward settles by `SETTLED` (a convergence criterion
    that needs no goal to be found, for runs whose goals relocate), and whether the run is
    censored."""
    out = []
    for seed, g in episodes.groupby("seed"):
        r = g.sort_values("episode")["return"].to_numpy()
        n = len(r) // window
        j = n  # the first window of the settled tail
        if n >= 3:
            means = r[len(r) - n * window:].reshape(n, window).mean(axis=1)
            off = np.flatnonzero(np.abs(means - means[-1])
                                 > tolerance * (means.max() - means.min()))
            j = int(off[-1]) + 1 if len(off) else 0
        out.append({"seed": seed, "censored": j >= n - 2,
                    "episodes": float(len(r) if j >= n - 2 else len(r) - (n - j) * window)})
    return pd.DataFrame(out, columns=["seed", "censored", "episodes"])


def rise_time(episodes: pd.DataFrame, window: int = 10, fraction: float = 0.8) -> pd.Series:
    """Per seed: the first episode whose `window`-episode mean reward has risen `fraction` of
    the way from the first window to the final level (mean of the last 10 % of windows)."""
    out = {}
    for seed, g in episodes.groupby("seed"):
        r = g.sort_values("episode")["return"].to_numpy()
        n = len(r) // window
        if n < 2:
            out[seed] = np.nan
            continue
        means = r[: n * window].reshape(n, window).mean(axis=1)
        final = means[-max(1, n // 10):].mean()
        target = means[0] + fraction * (final - means[0])
        hit = np.flatnonzero(means >= target) if final >= means[0] else np.flatnonzero(
            means <= target)
        out[seed] = float((hit[0] + 1) * window) if len(hit) else float(n * window)
    return pd.Series(out, dtype=float)


def found_all(rows: pd.DataFrame) -> pd.Series:
    return (rows["detected"] >= rows["goals"]).astype(float)


def _optimum_rows(store: ResultStore, flights: pd.DataFrame) -> pd.DataFrame:
    """The clairvoyant optimum (known goals, `planners.optimum`) of each (wind, layout) of
    `flights`, from the store's per-layout cache (`shared.optimum`): energy, moves, objects
    found on one battery, proven; NaN where there is none (with the reason)."""
    return _optima_per_layout(store, flights)


LAYOUT = ["wind_level", "goals_seed", "layout"]  # a goal layout: goals.seed and its index


def _goals_seed(store: ResultStore, flights: pd.DataFrame) -> pd.Series:
    """The `goals.seed` of each row's cell: with `layout_seed_from_seed` every seed has its
    own layouts, so the layout index alone (0 when the goals never move) names none."""
    seeds = {cid: store.scenario(str(cid)).goals.seed for cid in flights["cell_id"].unique()}
    return flights["cell_id"].map(seeds)


def _optima_per_layout(store: ResultStore, flights: pd.DataFrame,
                       unlimited: bool = False) -> pd.DataFrame:
    """`shared.optima` of each (wind, goal layout) of `flights` (columns `LAYOUT` and the
    optimum's), on the scenario of each group's first cell (`_scenario`)."""
    from windscout.experiments.shared import optima

    groups = list(flights.assign(goals_seed=_goals_seed(store, flights)).groupby(LAYOUT))
    jobs = [(_scenario(store, g), float(w), int(n)) for (w, _, n), g in groups]
    found = optima(store, jobs, unlimited=unlimited)
    return pd.DataFrame([{"wind_level": float(w), "goals_seed": gs, "layout": int(n), **opt}
                         for ((w, gs, n), _), opt in zip(groups, found)],
                        columns=[*LAYOUT, "opt_energy", "opt_steps", "opt_one_battery",
                                 "opt_proven", "opt_why"])


def with_gap(store: ResultStore, flights: pd.DataFrame) -> pd.DataFrame:
    """`flights` with the optimum's energy and the optimality gap (% more energy than the
    optimum, `planners.instance.gap_pct`'s rule: only flights that found every goal)."""
    opt = _optimum_rows(store, flights)
    merged = flights.assign(goals_seed=_goals_seed(store, flights)).merge(
        opt, on=LAYOUT, how="left").drop(columns="goals_seed")
    ok = (merged["termination"] == Termination.all_found.name) & (merged["opt_energy"] > 0)
    merged["gap_pct"] = np.where(ok, 100.0 * (merged["energy"] / merged["opt_energy"] - 1.0),
                                 np.nan)
    return merged


# -- §4.1 -----------------------------------------------------------------------------------


def _variant(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """The rows of one variant, or all rows if the experiment has no such variant."""
    rows = table[table["variant"] == name]
    return rows if len(rows) else table


def planar(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
           out: Path) -> Section:
    from windscout.experiments.shared import sweep_moves

    sec = Section(exp.title, exp.claim)
    learning, converged = _variant(table, "constant"), _variant(table, "episodic")
    winds = _winds(table)[::-1]
    high = max(winds)
    shown = [w for w in winds if w in (high, 0.0)] or winds[:1]
    fig, axes = plt.subplots(1, len(shown), figsize=(6 * len(shown), 3.6),
                             constrained_layout=True, squeeze=False)
    for ax, w in zip(axes[0], shown):
        curve(ax, _episodes(learning, wind=w), "return", "RL planner (ε-greedy training)")
        cov = _flights(learning, "coverage", wind=w)
        ax.axhline(cov["return"].mean(), color="tab:red", ls="--",
                   label=f"complete coverage ({cov['return'].mean():.0f})")
        ax.set_xlabel("episode")
        ax.set_ylabel("return")
        ax.set_title(f"w/Wmax = {w:+g}")
        ax.legend(fontsize=8)
    fig.suptitle("Reward per episode, RL against complete coverage (planar-5x5)")
    _publish(sec, fig, out, "planar_rewards", (
        "Paper (rewards_comparison): the sweep's reward is a flat −50 in high wind while RL "
        "rises within about 10 episodes. Ours: the same panels, mean over seeds with a 95 % "
        "band (none below 3 seeds)."))

    cfg = _scenario(store, learning)
    sweep = sweep_moves(store, cfg)
    sec.claims.append(Claim(
        "4.1-sweep-moves", "4.1", "complete coverage of the 5×5 grid takes 29 steps", "29",
        Interval.point(sweep["moves"]), approx(29, 1.1), "moves", digits=0,
        detail=f"the planned sweep through all {sweep['cells']} cell centres",
        note="a count: tolerance ×/÷ 1.1; a sweep of 25 cell centres from a corner needs "
             f"{sweep['cells'] - 1} moves, so 29 must count something else (turns?)"))
    cov = _flights(learning, "coverage", wind=high)
    rewards = cfg.reward
    # the paper's reward without step costs: C_r per detection plus the ending's reward
    paper_reward = cov["detected"] * rewards.detection + cov["termination"].map(
        lambda end: Termination[end].reward(rewards))
    sec.claims.append(Claim(
        "4.1-sweep-reward", "4.1", "in high wind the sweep's reward is about −50",
        "≈ −50", estimate(per_unit(cov, paper_reward)), approx(-50), "",
        detail=f"{(cov['termination'] == Termination.battery_empty.name).mean():.0%} of sweeps "
               "end on an empty battery",
        note="ours counts step costs in the return; this row is C_r·detections + the "
             "ending's reward, as the paper's −50"))
    sec.claims.append(Claim(
        "4.1-sweep-first-ball", "4.1", "in high wind the sweep runs out of battery just "
        "after the first ball", "1 ball", estimate(per_unit(cov, cov["detected"].astype(float)),
                                                   bounds=(0, float(cov["goals"].max()))),
        approx(1), "balls"))
    first = first_all_found(_episodes(learning, wind=high))
    cens = censored_summary(first["episodes"], first["censored"],
                            float(_episodes(learning)["episode"].max() + 1))
    sec.claims.append(Claim(
        "4.1-ten-episodes", "4.1", "the RL planner finds all balls within about 10 episodes "
        f"(w/Wmax {high:+g}, constant ε)", "≈ 10", cens.interval, approx(10), "episodes",
        digits=1, censored=cens, detail="first training episode that finds all"))
    ev = _flights(converged, "eval")
    sec.claims.append(Claim(
        "4.1-all-winds", "4.1", "the learned greedy path finds all 4 balls at every wind",
        "all", estimate(per_unit(ev, found_all(ev)), bounds=(0, 1)), ge(1.0), "share",
        digits=2, detail=f"greedy flights at {len(winds)} winds "
                         f"({', '.join(f'{w:+g}' for w in sorted(winds))})"))

    gaps = with_gap(store, ev)
    sec.claims.append(Claim(
        "4.1-optimal", "4.1", "the RL planner's path converges toward the optimum "
        "(its energy within 5 % of the clairvoyant optimum's)", "optimal",
        estimate(gaps["gap_pct"], bounds=(0, math.inf), cluster=gaps["seed"]), le(5.0),
        "% above optimum",
        detail=f"{gaps['gap_pct'].notna().mean():.0%} of greedy flights find all "
               "(the gap counts those only)",
        note="optimum: planners.optimum.solve_optimum with known goals; gap as "
             "planners.optimum.gap_pct"))
    calm = gaps[np.isclose(gaps["wind_level"], 0.0)]
    if len(calm):
        extra = per_unit(calm, calm["steps"] - calm["opt_steps"])
        sec.claims.append(Claim(
            "4.1-calm-steps", "4.1", "in calm air the step costs do not force the agent to "
            "minimise its steps", "more steps than needed", estimate(extra), gt(0),
            "moves more than the optimum", note="greedy moves − the least-energy plan's moves, "
            "per seed, w/Wmax 0"))
    low_cr = table[table["variant"] == "low-cr"]
    if len(low_cr):
        base = _flights(converged, "eval", wind=0.0)
        low = _flights(low_cr, "eval", wind=0.0)
        a, b = paired(base, base["steps"].astype(float), low, low["steps"].astype(float))
        c_r = _scenario(store, low).reward.detection
        sec.claims.append(Claim(
            "4.1-lower-cr", "4.1", f"reducing C_r (here {rewards.detection:g} → {c_r:g}) "
            "makes the calm-air path shorter", "fewer steps", paired_difference(a, b), gt(0),
            "moves saved", note="paired by seed: greedy moves at C_r as preset − at the "
            "reduced C_r, w/Wmax 0"))
    # the paper's episodic ε against a constant ε: episodes to converge, same length
    n_first = int(min(_episodes(learning)["episode"].max(),
                      _episodes(converged)["episode"].max())) + 1
    crit = {"window": 10, "share": 0.8}
    c_const = converged_at(_episodes(learning, wind=high), limit=n_first, **crit)
    c_epi = converged_at(_episodes(converged, wind=high), limit=n_first, **crit)
    both = c_const.merge(c_epi, on=["algo", "seed"], suffixes=("_c", "_e"))
    any_cens = bool(both["censored_c"].any() or both["censored_e"].any())
    diff = paired_difference(both["episodes_c"], both["episodes_e"])
    sec.claims.append(Claim(
        "4.1-episodic-eps", "4.1", "the episodic ε converges faster than a constant ε "
        f"(w/Wmax {high:+g})", "episodic faster", diff, gt(0), "episodes saved",
        censored=censored_summary(both["episodes_e"], both["censored_e"] | both["censored_c"],
                                  n_first) if any_cens else None,
        note=CONVERGED.format(**crit) + f"; first {n_first} episodes of each arm; "
             "paired by seed: constant − episodic"))

    found = table[table["variant"] == "found"]
    _optimality_per_wind(sec, store, {"paper": gaps, "found": with_gap(
        store, _flights(found, "eval")) if len(found) else None}, winds)

    cfg = _scenario(store, converged)
    panels = []
    for w in shown:
        rl = _flights(converged, "eval", wind=w).iloc[0]
        sw = _flights(converged, "coverage", wind=w).iloc[0]
        panels.append({"cfg": cfg, "wind": w, "layout": int(rl["layout"]),
                       "title": f"w/Wmax {w:+g}: RL {rl['steps']} moves, {rl['energy']:.0f} %\n"
                                f"sweep {sw['steps']} moves, {sw['energy']:.0f} %",
                       "paths": [("RL greedy", store.flight(rl), "-"),
                                 ("coverage sweep", store.flight(sw), "--")]})
    _publish_paths(sec, panels, out, "planar_paths",
                   "The RL planner's path against the complete-coverage sweep", (
                       "Paper (OptimumvsNaive): the RL path against the complete-coverage "
                       "sweep, wind along x (left) and none (right). Ours: the saved greedy "
                       "and sweep flights of the first seed, arrows give the direction of "
                       "flight."))
    rows = []
    for w in sorted(winds):
        for rec in ("eval", "coverage"):
            f = _flights(converged, rec, wind=w)
            rows.append([f"{w:+g}", "RL" if rec == "eval" else "coverage",
                         estimate(per_unit(f, f["detected"].astype(float))).text(1),
                         estimate(per_unit(f, f["energy"])).text(1),
                         estimate(per_unit(f, f["steps"].astype(float))).text(1),
                         estimate(per_unit(f, f["flight_time_s"])).text(0)])
    sec.tables.append(_md_table(["w/Wmax", "planner", "balls found", "energy %", "moves",
                                 "flight time s"], rows))
    sec.figures += _heatmaps(exp, converged, store, out, "planar")
    sec.captions["planar_policy"] = (
        "The paper shows no Q-table. Ours: max Q and the greedy action per cell and wind of "
        "the saved agents of one seed (the episodic arm), one agent per wind it trained at.")
    sec.figures += _camera_and_gif(exp, converged, store, out, high)
    sec.captions["planar_camera"] = (
        "Paper (Simulation): the Unreal Engine view with the detections on the image stream. "
        "Ours: the renderer's segmentation, depth and scene streams above a ball, with the "
        "detector's boxes.")
    sec.captions["planar_flight"] = (
        "Paper (Simulation, its demo video): a flight in the simulator. Ours: the greedy "
        "flight of the first seed at the highest wind, map and camera, one frame a move.")
    return sec


GAP_TOLERANCE_PCT = 5.0  # "optimal": within 5 % of the certified optimum's energy
STATE_WORDS = {"paper": "the paper's state", "found": "found-set state, --state found"}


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
        row = [f"{w:+g}", estimate(per_unit(o, o["opt_energy"])).text(1),
               estimate(per_unit(o, o["opt_steps"].astype(float))).text(0)]
        for state, frame in states.items():
            g = frame[np.isclose(frame["wind_level"], w)]
            if not len(g):
                row += ["n/a"] * 4
                continue
            ok = g["gap_pct"].notna()
            gap = estimate(per_unit(g, gap_bound(g)), bounds=(0, math.inf))
            row += [estimate(per_unit(g, g["energy"])).text(1), gap.text(1),
                    estimate(per_unit(g, g["steps"].astype(float))).text(1),
                    f"{int(ok.sum())}/{len(g)}"]
            proven = bool(g["opt_proven"].astype(bool).all())
            sec.claims.append(Claim(
                f"4.1-optimal-{state}-w{w:g}", "4.1", f"the RL planner's path is optimal at "
                f"w/Wmax {w:+g} ({STATE_WORDS[state]}): its energy within "
                f"{GAP_TOLERANCE_PCT:g} % of the optimum's", "optimal", gap, le(GAP_TOLERANCE_PCT),
                "% above optimum",
                detail=f"{int(ok.sum())} of {len(g)} greedy plans find every goal"
                       + ("" if ok.all() else " (the others count at the energy they spent "
                                              "above the optimum's: a lower bound)")
                       + ("" if proven else "; optimum not proven"),
                note="gap to planners.optimum (known goals) per seed; " + (
                    "Q-table state: cell and wind" if state == "paper" else
                    "planar.yaml's variant found: the state also holds the set of goals "
                    "found, so a greedy plan can pass a cell twice")))
        rows.append(row)
    sec.tables.append("Optimality gap of the learned greedy plans (energy % of a battery; gap "
                      "% above the certified optimum, a lower bound where a plan missed a "
                      "goal), per learner state:\n\n" + _md_table(header, rows))


def _camera_and_gif(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                    out: Path, wind: float) -> list[Path]:
    """The camera's three streams with the detector's boxes above a ball, and (`EXTRAS`) a
    GIF of the greedy flight (map + camera inset) of the first seed's cell at `wind`, as in
    the paper's simulation figure and demo."""
    from windscout.env import SurveyEnv
    from windscout.viz import camera_figure

    gif = [out / "planar_flight.gif"] if EXTRAS["on"] else []
    files = [*figure_files(out / "planar_camera"), *gif]
    if reusable(*files):
        return files
    rows = _flights(table, "eval", wind=wind, algo=exp.algorithms[0])
    row = rows.sort_values("seed", kind="stable").iloc[0]
    cfg = store.scenario(str(row["cell_id"]))
    env = SurveyEnv(config=cfg)
    env.reset(seed=0, options={"wind": wind})
    x, y = env.perception.balls.positions_m[0]
    cell = (int(x // cfg.world.cell_m[0]), int(y // cfg.world.cell_m[1]), 0)
    figures = save(camera_figure(env, cell), out / "planar_camera")
    if gif:
        figures.append(flight_gif(cfg, store.flight(row), gif[0]))
    return figures


def _heatmaps(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore, out: Path,
              name: str) -> list[Path]:
    """Max Q and greedy action of the saved agents of the first variant, algorithm and seed:
    per wind level, the agent of the cell trained at that level (a cell trained on all winds
    fills every level it trained on)."""
    from windscout.agents.tabular import as_grid

    episodes = _episodes(table, algo=exp.algorithms[0])
    episodes = episodes[(episodes["variant"] == episodes["variant"].iloc[0])
                        & (episodes["seed"] == episodes["seed"].min())]
    columns: dict[int, np.ndarray] = {}
    for cell_id, rows in episodes.groupby("cell_id", sort=False):
        saved = store.agent(str(cell_id))
        q = as_grid(saved.agent.q, saved.cfg.world.shape)
        if q.ndim == 6:  # battery bins: take the best bin
            q = q.max(axis=4)
        for w in sorted(set(rows["wind_index"])):
            columns.setdefault(int(w), q[:, :, :, int(w)])
    levels = sorted(columns)
    seed = int(episodes["seed"].iloc[0])
    return policy_heatmaps(np.stack([columns[w] for w in levels], axis=3), saved.cfg,
                           out / f"{name}_policy",
                           f"{saved.cfg.name}: max Q and greedy action per layer and wind "
                           f"(the saved agents of seed {seed}, one per wind it trained at)",
                           [PAPER_WIND_LEVELS[w] for w in levels])


# -- §4.2 -----------------------------------------------------------------------------------


def sparse(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
           out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    view = Rows(table)  # millions of episode rows (the moved charger trains long): not copied
    default, moved = view.where(variant="default"), view.where(variant="charger-moved")
    winds = _winds(default)
    algos = [a for a in exp.algorithms if a in _values(default, "algo")]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    width = 0.8 / max(1, len(algos))
    rows = []
    for n, algo in enumerate(algos):
        means, errs, emeans, eerrs = [], [], [], []
        for w in winds:
            ep = _episodes(default, algo=algo, wind=w)
            last = ep[ep["episode"] >= ep["episode"].max() * 0.9]
            r = estimate(last.groupby("seed")["return"].mean())
            e = estimate(last.groupby("seed")["energy"].mean(), bounds=(0, math.inf))
            means.append(r.mean)
            errs.append(_err(r))
            emeans.append(e.mean)
            eerrs.append(_err(e))
            ev = _flights(default, "eval", algo=algo, wind=w)
            rows.append([ALGO_NAMES[algo], f"{w:+g}", r.text(1), e.text(1),
                         f"{found_all(ev).mean():.0%}", f"{ev['visited_charger'].mean():.0%}",
                         estimate(per_unit(ev, ev["energy"])).text(1)])
        x = np.arange(len(winds)) + (n - (len(algos) - 1) / 2) * width
        axes[0].bar(x, means, width, yerr=np.array(errs).T, label=ALGO_NAMES[algo], capsize=3)
        axes[1].bar(x, emeans, width, yerr=np.array(eerrs).T, label=ALGO_NAMES[algo],
                    capsize=3)
    for ax, label in zip(axes, ("A) average reward, last 10 % of episodes",
                                "B) average energy (battery %), last 10 %")):
        ax.set_xticks(np.arange(len(winds)), [f"{w:+g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=8)
    _publish(sec, fig, out, "sparse_rewards_energy", (
        "Paper (grid_prior): reward and energy of Q-learning and SARSA per wind, last 10 % of "
        "episodes. Ours: the same, 95 % bootstrap intervals over seeds (none below 3)."))
    sec.tables.append(_md_table(["algorithm", "w/Wmax", "reward (last 10 %)", "energy %",
                                 "greedy finds both", "greedy visits charger",
                                 "greedy energy %"], rows))

    wmax = max(winds)
    ev = _flights(default, "eval", wind=wmax)
    done = ev[found_all(ev) == 1]
    unit = ("algo", "seed")
    sec.claims.append(Claim(
        "4.2-wmax-charger", "4.2", "at Wmax every path that finds both goals visits the "
        "charger", "all", estimate(per_unit(done, done["visited_charger"], unit), bounds=(0, 1)),
        ge(1.0), "share", digits=2,
        detail=f"{len(done)} of {len(ev)} greedy flights (both algorithms) find both"))
    all_ev = _flights(default, "eval")
    first = (all_ev["detected_one_battery"] >= 1).astype(float)
    sec.claims.append(Claim(
        "4.2-goal1-one-battery", "4.2", "goal 1 is reached on a single battery by both "
        "algorithms (every wind)", "both", estimate(per_unit(all_ev, first, unit),
                                                     bounds=(0, 1)), ge(1.0), "share", digits=2,
        note="share of greedy flights with a goal found before the first recharge or the "
             "end of the battery"))
    if 0.5 in winds and {"q", "sarsa"} <= set(algos):
        q = _flights(default, "eval", algo="q", wind=0.5)
        sa = _flights(default, "eval", algo="sarsa", wind=0.5)
        sec.claims.append(Claim(
            "4.2-sarsa-charger", "4.2", "at Wmax/2 SARSA's path visits the charger",
            "SARSA yes", estimate(per_unit(sa, sa["visited_charger"]), bounds=(0, 1)), gt(0.5),
            "share of seeds", digits=2))
        sec.claims.append(Claim(
            "4.2-q-no-charger", "4.2", "at Wmax/2 Q-learning's path reaches goal 2 without "
            "recharging", "Q no", estimate(per_unit(q, q["visited_charger"]), bounds=(0, 1)),
            lt(0.5), "share visiting the charger", digits=2))
        a, b = paired(q, q["energy"], sa, sa["energy"])
        sec.claims.append(Claim(
            "4.2-sarsa-cheaper", "4.2", "at Wmax/2 SARSA's path has the lower overall cost",
            "SARSA lower", paired_difference(a, b), gt(0), "% battery (Q − SARSA)",
            detail=f"Q {np.mean(a):.1f} %, SARSA {np.mean(b):.1f} %" if len(a) else "",
            note="greedy flights' energy, paired by seed"))
    if {"q", "sarsa"} <= set(algos):
        q = _flights(default, "eval", algo="q")
        sa = _flights(default, "eval", algo="sarsa")
        a, b = paired(sa, sa["battery_end"], q, q["battery_end"], ("seed", "wind_level"))
        sec.claims.append(Claim(
            "4.2-sarsa-conservative", "4.2", "SARSA's paths are more conservative (more battery "
            "left) than Q-learning's", "SARSA more conservative",
            paired_difference(a, b), gt(0), "% battery left (SARSA − Q)",
            note="paired by seed and wind over all winds; units resampled: (seed, wind)"))
    crit = {"window": 50, "share": 0.5}
    for algo in algos if len(moved) else ():
        base = converged_at(_episodes(default, wind=wmax, algo=algo), **crit)
        far = converged_at(_episodes(moved, wind=wmax, algo=algo), **crit)
        limit = float(_trained(moved, algo=algo))
        both = base.merge(far, on=["algo", "seed"], suffixes=("_b", "_m"))
        cens = censored_summary(both["episodes_m"], both["censored_m"] | both["censored_b"],
                                limit)
        base_c = censored_summary(base["episodes"], base["censored"],
                                  float(_trained(default, algo=algo)))
        ratio = ratio_of_means(both["episodes_m"], both["episodes_b"])
        sec.claims.append(Claim(
            f"4.2-charger-moved-{algo}", "4.2", f"{ALGO_NAMES[algo]}: moving the charger "
            "multiplies the episodes to converge at Wmax by about 10", "≈ 10×", ratio,
            approx(10), "×", censored=cens if cens.k else None,
            detail=f"preset charger {base_c.text(0)}, moved {cens.text(0)} episodes",
            note=CONVERGED.format(**crit) + "; censored runs are never made into a ratio"))
    if len(moved):
        fig, axes = plt.subplots(1, len(algos), figsize=(6 * len(algos), 3.6),
                                 constrained_layout=True, squeeze=False)
        for ax, algo in zip(axes[0], algos):
            for name, frame in (("charger as in the preset", default), ("charger moved", moved)):
                ep = _episodes(frame, wind=wmax, algo=algo).copy()
                ep["found_all"] = found_all(ep)
                curve(ax, ep, "found_all", name, window=50, bounds=(0, 50))
            ax.set_xlabel("episode")
            ax.set_ylabel("episodes finding both balls (per 50)")
            ax.set_title(f"w/Wmax {wmax:+g}, {ALGO_NAMES[algo]}", fontsize=10)
            ax.legend(fontsize=8)
        _publish(sec, fig, out, "sparse_charger_moved", (
            "Paper (§4.2, text): moving the charger multiplies the episodes to a reliable "
            "convergence by about 10. Ours: the share of training episodes that find both "
            "goals, per 50 episodes, for each algorithm."))
    cfg = _scenario(store, default)
    half = 0.5 in winds
    panels = []
    for algo in algos:
        fl = _flights(default, "eval", algo=algo, wind=0.5 if half else wmax)
        if len(fl):
            r = fl.iloc[0]
            panels.append({"cfg": cfg, "wind": float(r["wind"]), "layout": int(r["layout"]),
                           "title": f"{ALGO_NAMES[algo]}, seed {int(r['seed'])}",
                           "paths": [(f"{ALGO_NAMES[algo]} greedy", store.flight(r), "-")]})
    if panels:
        _publish_paths(sec, panels, out, "sparse_paths",
                       "Greedy paths at w/Wmax = +0.5 (charger: blue square)", (
                           "Paper (§4.2, text): at Wmax/2 SARSA's path visits the charger, "
                           "Q-learning's reaches goal 2 without recharging. Ours: the saved "
                           "greedy flight of the first seed of each algorithm (arrows: "
                           "direction of flight; colour: battery left)."))
    return sec


def _err(iv: Interval) -> tuple[float, float]:
    """Error-bar lengths below and above the mean (0 where no interval is shown)."""
    if not iv.shown:
        return (0.0, 0.0)
    return (max(iv.value - iv.low, 0.0), max(iv.high - iv.value, 0.0))


# -- §4.3 -----------------------------------------------------------------------------------


ALTITUDE_PAIRS = (("3d", "planar"), ("3d-visible", "planar-visible"))
# The same pairs on fixed layouts (altitude.yaml's decision): goals that never relocate, where
# "converged" by `CONVERGED` is defined; their rows measure "3-D converges slower" by it.
ALTITUDE_FIXED_PAIRS = (("3d-fixed", "planar-fixed"),
                        ("3d-visible-fixed", "planar-visible-fixed"))


def altitude(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
             out: Path) -> Section:
    from windscout.experiments.shared import visible_share

    sec = Section(exp.title, exp.claim)
    table = Rows(table)  # selections by variant copy only what they return
    present = _values(table, "variant")
    variants = [v for v in exp.resolved_variants() if v in present]
    fig, axes = plt.subplots(1, 2 if any(p[0] in variants for p in ALTITUDE_PAIRS[1:]) else 1,
                             figsize=(13, 3.8), constrained_layout=True, squeeze=False)
    vis_rows = []
    for n, (v3, vp) in enumerate(ALTITUDE_PAIRS):
        if v3 not in variants or vp not in variants:
            continue
        ax = axes[0][min(n, axes.shape[1] - 1)]
        late = {}
        for variant in (v3, vp):
            ep = _episodes(table, variant=variant)
            curve(ax, ep, "return", variant, window=10)
            late[variant] = ep[ep["episode"] >= ep["episode"].max() * 0.8]
        cfg = _scenario(store, table.where(variant=v3))
        vis = visible_share(cfg)
        vis_rows.append([v3, *[f"{x:.0%}" for x in vis["share"]]])
        ax.set_xlabel("episode")
        ax.set_ylabel("collected reward per 10 episodes")
        ax.set_title(f"{v3} against {vp} (goals visible per layer: "
                     + "/".join(f"{x:.0%}" for x in vis["share"]) + ")", fontsize=8)
        ax.legend(fontsize=8)
        suffix = "" if v3 == "3d" else f" ({v3})"
        l3, lp = late[v3], late[vp]
        a, b = paired(l3, l3["return"], lp, lp["return"])
        sec.claims.append(Claim(
            f"4.3-reward-{v3}", "4.3", f"3-D motion collects higher rewards than planar{suffix}",
            "3-D > planar", paired_difference(a, b), gt(0), "reward per episode (3-D − planar)",
            detail=f"3-D {np.mean(a):.1f}, planar {np.mean(b):.1f}" if len(a) else "",
            note="last 20 % of training episodes, paired by seed (= layout)"))
        a, b = paired(l3, l3["detected"].astype(float), lp, lp["detected"].astype(float))
        sec.claims.append(Claim(
            f"4.3-objects-{v3}", "4.3", "3-D motion detects more objects per battery life than "
            f"planar{suffix}", "3-D > planar", paired_difference(a, b), gt(0),
            "objects (3-D − planar)",
            detail=f"3-D {np.mean(a):.2f}, planar {np.mean(b):.2f}" if len(a) else ""))
        r3 = rise_time(_episodes(table, variant=v3))
        rp = rise_time(_episodes(table, variant=vp))
        common = r3.index.intersection(rp.index)
        sec.claims.append(Claim(
            f"4.3-slower-{v3}", "4.3", f"…but 3-D converges slower{suffix}", "3-D slower",
            paired_difference(r3.loc[common], rp.loc[common]), gt(0),
            "episodes (3-D − planar)",
            detail=f"3-D {r3.mean():.0f}, planar {rp.mean():.0f} episodes",
            note="episodes until the 10-episode mean reward first reaches 80 % of the way to "
                 "its final level; paired by seed"))
        sec.claims.append(Claim(
            f"4.3-upper-blind-{v3}", "4.3", "the upper altitude is high enough that the "
            f"detector misses some objects{suffix}", "some missed",
            Interval.point(vis["share"][-1]), lt(1.0), "share visible at the top layer",
            digits=2, detail=f"at {vis['altitudes_m'][-1]:g} m (radius ≥ "
                             f"{vis['min_radius_m'][-1]:.2f} m needed)",
            note="a ball centred under the camera covers π r²/gsd² px; the detector drops "
                 f"components under {cfg.detector.min_area_px} px"))
    _publish(sec, fig, out, "altitude_rewards", (
        "Paper (3DnPlanar): collected reward per 10 episodes, 3-D above planar but slower to "
        "converge, over 5 object distributions. Ours: the same, mean over seeds (= layouts); "
        "right, with goals the upper layers can see (the variant 3d-visible)."))
    for v3, vp in ALTITUDE_FIXED_PAIRS:
        if v3 in variants and vp in variants:
            sec.claims.append(_slower_fixed(table, store, v3, vp))
    _convergence(sec, table, variants)
    if vis_rows:
        alts = visible_share(_scenario(store, table.where(variant=vis_rows[0][0]))
                             )["altitudes_m"]
        sec.tables.append("Share of goals the detector can see from each layer (ball centred "
                          "under the camera):\n\n" + _md_table(
                              ["variant", *[f"{a:g} m" for a in alts]], vis_rows))
    return sec


ALTITUDE_CONVERGED = {"window": 50, "share": 0.5}  # item 6's criterion, as §4.2's
ALTITUDE_SETTLED = {"window": 100, "tolerance": 0.1}  # one block of relocated goals a window


def _slower_fixed(table: pd.DataFrame | Rows, store: ResultStore, v3: str, vp: str
                  ) -> Claim:
    """The claim row "3-D converges slower" of a fixed-layout pair: episodes to converge by
    `CONVERGED` (`ALTITUDE_CONVERGED`), 3-D − planar paired by seed. A seed where either run
    is censored makes the row inconclusive and is reported as censored, never turned into a
    difference (issue 10, item 6)."""
    rows = {v: _episodes(table, variant=v) for v in (v3, vp)}
    conv = {v: converged_at(r, **ALTITUDE_CONVERGED) for v, r in rows.items()}
    both = conv[v3].merge(conv[vp], on=["algo", "seed"], suffixes=("_3", "_p"))
    trained = float(rows[v3]["episode"].max() + 1)
    arms = {v: censored_summary(both[f"episodes{x}"], both[f"censored{x}"], trained)
            for v, x in ((v3, "_3"), (vp, "_p"))}
    # a censored arm is the row's number (its own runs' bound: a seed censored in the other
    # arm only would give no valid bound on this one's mean); the other arm in the detail
    shown = next((v for v in (v3, vp) if arms[v].k), None)
    name = {v3: "3-D", vp: "planar"}
    detail = (f"in {name[shown]}; " if shown else "") + ", ".join(
        f"{name[v]} {arms[v].text(0)}" for v in (v3, vp) if v != shown) + " episodes"
    saved = store.agent(str(rows[v3]["cell_id"].iloc[0]))  # the pair's design, as trained
    every = saved.cfg.goals.relocate_every
    winds = _winds(rows[v3])
    label = "" if v3 == "3d-fixed" else f" ({v3})"
    return Claim(
        f"4.3-slower-{v3}", "4.3", f"…but 3-D converges slower: episodes to converge on a "
        f"fixed layout{label}", "3-D slower",
        paired_difference(both["episodes_3"], both["episodes_p"]), gt(0),
        "episodes (3-D − planar)",
        digits=0, censored=arms[shown] if shown else None, detail=detail,
        note=CONVERGED.format(**ALTITUDE_CONVERGED) + f"; of {trained:.0f} episodes; "
             + ("goals never relocate (seed n: layout n)" if every is None
                else f"goals relocate every {every} episodes")
             + f", w/Wmax {', '.join(f'{w:+g}' for w in winds) or 'all'}, "
             f"{saved.settings['schedule']} ε, γ = {saved.settings['gamma']:g}; paired by "
             "seed; a seed censored in either arm makes the row inconclusive")


def _convergence(sec: Section, table: pd.DataFrame | Rows, variants: list[str]) -> None:
    """Per variant of the 3-D table: how many seeds converged by `CONVERGED` (censored runs
    as censored) within the episodes trained, a table beside the reward's rise time (the
    convergence the paper-design "slower" rows measure). It says whether the runs trained
    long enough; the fixed-layout pairs' claim rows (`_slower_fixed`) read the same
    criterion."""
    rows = []
    for variant in variants:
        ep = _episodes(table, variant=variant)
        if not len(ep):
            continue
        trained = int(ep["episode"].max()) + 1
        conv = converged_at(ep, **ALTITUDE_CONVERGED)
        cens = censored_summary(conv["episodes"], conv["censored"], trained)
        share = found_all(ep).groupby(ep["seed"]).mean()
        rise = rise_time(ep)
        st = settled_at(ep, **ALTITUDE_SETTLED)
        settled = censored_summary(st["episodes"], st["censored"], trained)
        rows.append([variant, f"{trained}", f"{cens.n - cens.k} of {cens.n}", cens.text(0),
                     estimate(share, bounds=(0, 1)).text(3),
                     f"{settled.n - settled.k} of {settled.n}", settled.text(0),
                     estimate(rise, bounds=(0, trained)).text(0)])
    if rows:
        sec.tables.append(
            "Convergence of the 3-D table's runs (" + CONVERGED.format(**ALTITUDE_CONVERGED)
            + "; " + SETTLED.format(**ALTITUDE_SETTLED) + "; the reward's rise: the episodes "
            "until the 10-episode mean reward first reaches 80 % of the way to its final "
            "level). In the paper's design (3d, planar and their visible pair) the goals "
            "relocate every 100 episodes and the paper's state holds none of them, so each "
            "100-episode block is a new problem and \"converged\" is undefined: a run that "
            "neither converges nor settles is the design's, not a matter of training longer "
            "(measured: 5000 episodes of 3d on seeds 0 and 1 neither converge nor settle, and "
            "no episode of 20000 on seed 0 finds every goal). Convergence is therefore "
            "measured on fixed layouts, the *-fixed pairs (the \"converges slower: episodes to "
            "converge on a fixed layout\" rows): the goals never move (seed n flies layout n), "
            "calm air, the paper's two-phase ε, discount γ = 0.95 instead of the paper's 1 "
            "(with γ = 1 a greedy path of the paper's state, which holds no found goal, loops "
            "until the battery is empty: measured, none of 3 3-D or 3 planar runs converges in "
            "20000 episodes; altitude.yaml gives the figures). Under the paper's ε, which "
            "decays over the run's length, the episode of convergence scales with the run, "
            "so it compares 3-D with planar under the same plan.\n\n" + _md_table(
                ["variant", "episodes trained", "seeds converged", "episodes to converge",
                 "share of episodes finding all", "seeds settled", "episodes to settle",
                 "reward rise, episodes"], rows))


def altitude_paths(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                   out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    ev = _flights(table, "eval")
    moves = {}
    for variant, paper_moves in (("3d", 5), ("planar", 7)):
        f = ev[ev["variant"] == variant]
        steps = f["steps"].astype(float).where(found_all(f) == 1)
        moves[variant] = (f, steps)
        sec.claims.append(Claim(
            f"4.3-moves-{variant}", "4.3", f"{'3-D' if variant == '3d' else 'planar'} movement "
            f"detects all objects in {paper_moves} steps", f"{paper_moves}",
            estimate(per_unit(f, steps)), approx(paper_moves), "moves",
            detail=f"{found_all(f).mean():.0%} of greedy flights find all (moves of those)"))
    (f3, s3), (fp, sp) = moves["3d"], moves["planar"]
    a, b = paired(fp, sp, f3, s3)
    sec.claims.append(Claim(
        "4.3-fewer-moves", "4.3", "3-D movement needs fewer steps than planar", "5 < 7",
        paired_difference(a, b), gt(0), "moves (planar − 3-D)", note="paired by seed"))
    panels = []
    for variant in ("3d", "planar"):
        f = ev[ev["variant"] == variant]
        if not len(f):
            continue
        r = f.iloc[0]
        panels.append({"cfg": _scenario(store, f), "wind": float(r["wind"]),
                       "layout": int(r["layout"]),
                       "title": f"{variant}: {int(r['steps'])} moves, {int(r['detected'])}/"
                                f"{int(r['goals'])} found"
                                + (" (labels: the altitude where it changes)"
                                   if variant == "3d" else ""),
                       "paths": [(f"{variant} greedy", store.flight(r), "-")]})
    _publish_paths(sec, panels, out, "altitude_paths",
                   "Greedy paths with and without altitude changes (altitude-3d)", (
                       "Paper (3Dmovement): 5 steps with altitude changes against 7 planar. "
                       "Ours: the saved greedy flights of the first seed, arrows give the "
                       "direction of flight."))
    sec.figures += _heatmaps(exp, table, store, out, "altitude3d")
    sec.captions["altitude3d_policy"] = (
        "The paper shows no Q-table. Ours: max Q and the greedy action per altitude layer "
        "(rows) of the saved 3-D agent of one seed; ↑/↓: climb or descend.")
    return sec


# -- §4.4 -----------------------------------------------------------------------------------


AXIS_NAMES = {"coverage": "x", "coverage:y": "y", "coverage:best": "best"}


def _sweeps(table: pd.DataFrame) -> list[tuple[str, str]]:
    """(record kind, axis) of the sweeps the cells flew: "coverage" is the sweep along x
    (lines along the wind), "coverage:y" across it, "coverage:best" the axis of lower
    planned energy."""
    kinds = _values(table, "record")
    return [(k, a) for k, a in AXIS_NAMES.items() if k in kinds]


def exploration(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    # §4.4 compares flights only: the training episodes' rows (nearly all of the table) are
    # left out once, not copied by every selection below
    table = table[(table["record"] != "episode").to_numpy()]
    winds = _winds(table)
    algos = [a for a in exp.algorithms if a in _values(table, "algo")]
    sweeps = _sweeps(table)
    planners = [("eval", a, ALGO_NAMES[a]) for a in algos] + [
        (k, algos[0], f"sweep {axis}") for k, axis in sweeps]
    panels = (("unlimited", "time_all", "A) time to detect all, unlimited battery, "
               "10 learning episodes (s)"),
              ("unlimited-1000", "time_all", "A') the same after 1000 learning episodes (s)"),
              ("one-battery", "detected_one_battery", "B) objects detected in one battery"))
    panels = [p for p in panels if p[0] in _values(table, "variant")]
    fig, axes = plt.subplots(1, len(panels), figsize=(5.5 * len(panels), 3.8),
                             constrained_layout=True, squeeze=False)
    rows = []
    width = 0.8 / len(planners)
    for ax, (variant, metric, label) in zip(axes[0], panels):
        frame = table[table["variant"] == variant]
        for n, (rec, algo, name) in enumerate(planners):
            means, errs = [], []
            for w in winds:
                f = _flights(frame, rec, wind=w, algo=algo)
                values = (f["flight_time_s"].where(found_all(f) == 1)
                          if metric == "time_all" else f[metric].astype(float))
                est = estimate(per_unit(f, values), bounds=(0, math.inf))
                means.append(est.mean)
                errs.append(_err(est))
                rows.append([variant, name, f"{w:+g}", est.text(1), f"{found_all(f).mean():.0%}"])
            x = np.arange(len(winds)) + (n - (len(planners) - 1) / 2) * width
            ax.bar(x, means, width, yerr=np.array(errs).T, capsize=3, label=name)
        ax.set_xticks(np.arange(len(winds)), [f"{w:g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=7)
        if metric == "time_all":
            ax.set_yscale("log")
    _publish(sec, fig, out, "exploration_time_and_objects", (
        "Paper (traversed_time): flight time to find all with unlimited battery after 10 "
        "episodes (left) and objects found within one battery (right), RL against the sweep. "
        "Ours: the same for Q-learning, SARSA and the sweep along x (with the wind), y "
        "(across it) and the axis of lower planned energy."))
    sec.tables.append(_md_table(["battery", "planner", "w/Wmax", "value (95 % CI over "
                                 "layouts)", "found all"], rows))
    one = table[table["variant"] == "one-battery"]
    unlimited = table[table["variant"] == "unlimited-1000"]
    ceiling = _ceiling(store, one) if len(one) else pd.DataFrame()
    fit: dict[str, list[float]] = {}
    for algo in algos:
        for w, paper_ratio, test in ((0.5, "> 2×", gt(2.0)), (1.0, "≈ 4×", approx(4.0))):
            rl = _flights(one, "eval", wind=w, algo=algo)
            if not len(rl):
                continue
            for kind, axis in sweeps:
                cov = _flights(one, kind, wind=w, algo=algo)
                a, b = paired(rl, rl["detected_one_battery"].astype(float), cov,
                              cov["detected_one_battery"].astype(float))
                iv = ratio_of_means(a, b)
                fit.setdefault(axis, []).append(abs(math.log(max(iv.value, 1e-9)
                                                             / test.value)))
                cap = ceiling[np.isclose(ceiling["wind_level"], w)] if len(ceiling) else ceiling
                cap_text = ""
                if len(cap) and cap["opt_one_battery"].notna().any():
                    c = float(cap["opt_one_battery"].mean())
                    cap_text = (f"; clairvoyant ceiling {c:.1f} objects, "
                                f"{c / max(np.mean(b), 1e-9):.2f}× the sweep "
                                f"(over {len(cap)} layouts)")
                sec.claims.append(Claim(
                    f"4.4-objects-{algo}-w{w:g}-{axis}", "4.4",
                    f"{ALGO_NAMES[algo]}: within one battery at w/Wmax = {w:g} RL detects "
                    f"{paper_ratio} the objects of the sweep (lines along {axis})", paper_ratio,
                    iv, test, "×", digits=2,
                    detail=f"RL {np.mean(a):.1f} vs sweep {np.mean(b):.1f} of "
                           f"{int(rl['goals'].max())}{cap_text}",
                    note="ratio of means, paired by layout"))
    if fit:
        best = min(fit, key=lambda k: float(np.mean(fit[k])))
        per = ", ".join(f"{k}: {np.exp(np.mean(v)):.2f}" for k, v in fit.items())
        sec.text += (f"\n\n**Which sweep did the paper use?** Of the sweeps flown, the one "
                     f"along {best} gives ratios closest to the paper's (> 2× at 0.5, ≈ 4× at "
                     f"1; geometric mean factor off the paper's number per axis — {per}). The "
                     "§4.4 verdicts depend on this choice: a sweep flown with its lines along "
                     "the wind pays the headwind on every other line, one across it does "
                     "not; the paper does not say which it flew.")
    for variant, when in (("unlimited", "10"), ("unlimited-1000", "1000")):
        unl = table[table["variant"] == variant]
        for algo in algos:
            rl0 = _flights(unl, "eval", wind=0.0, algo=algo)
            cov0 = _flights(unl, "coverage", wind=0.0, algo=algo)
            if not len(rl0) or not len(cov0):
                continue
            a, b = paired(rl0, rl0["flight_time_s"].where(found_all(rl0) == 1),
                          cov0, cov0["flight_time_s"].where(found_all(cov0) == 1))
            trained = int(rl0["episode"].max())  # what the cells trained (quick: fewer)
            sec.claims.append(Claim(
                f"4.4-time-{when}-{algo}", "4.4", f"{ALGO_NAMES[algo]}, no wind, unlimited "
                f"battery: after {trained} learning episodes (paper: {when}) RL finds all "
                "objects faster than the sweep", "RL faster", ratio_of_means(a, b), lt(1.0),
                "× the sweep's time",
                digits=2, detail=f"RL {np.mean(a):.0f} s vs sweep {np.mean(b):.0f} s; "
                f"{found_all(rl0).mean():.0%} of RL flights find all" if len(a) else
                f"{found_all(rl0).mean():.0%} of RL flights find all",
                note="ratio of means over layouts where both find all"))
    if len(unlimited):
        ev = _optimum_layouts(store, _flights(unlimited, "eval"))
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
                          "battery; energy % of a battery):\n\n" + _md_table(
                              ["w/Wmax", "planner", "RL energy", "optimum energy", "gap %"],
                              rows))
        sec.claims.append(Claim(
            "4.4-gap", "4.4", "the learned plans are near-optimal (within 5 % of the "
            "clairvoyant optimum's energy)", "energy-aware", estimate(
                gaps["gap_pct"], bounds=(0, math.inf), cluster=gaps["seed"]), le(5.0),
            "% above optimum", detail=f"{gaps['gap_pct'].notna().mean():.0%} of greedy flights "
            "find all (the gap counts those only)"))
    if len(one):
        cfg = _scenario(store, one)
        from windscout.world.model import SurveyModel

        model = SurveyModel(cfg)
        calm = model.power.straight_calm_cost() * 100.0 / model.capacity  # % per calm cell
        km = 100.0 / calm * cfg.world.cell_m[0] / 1000.0
        minutes = km * 1000.0 / cfg.uav.ground_speed_mps / 60.0
        sec.claims.append(Claim(
            "4.4-battery", "4.4", "the battery lasts about 20 min at 22 m/s (≈ 26.4 km)",
            "20 min", Interval.point(minutes), DESIGN, "min in calm air", digits=1,
            detail=f"{km:.1f} km at {cfg.uav.ground_speed_mps:g} m/s; capacity "
                   f"{model.capacity:.1f} units",
            note="the reproduction's setting (experiment override); ours "
                 "(scale_to_sweep) is reported beside it in the variant one-battery-ours"))
        w = winds[-1]
        rl = _flights(one, "eval", wind=w, algo=algos[-1]).iloc[0]
        flown = [(f"{ALGO_NAMES[algos[-1]]} greedy", rl, "-")]
        for kind, axis in sweeps[:2]:
            c = _flights(one, kind, wind=w, seed=rl["seed"]).iloc[0]
            flown.append((f"sweep {axis}", c, "--" if axis == "x" else ":"))
        # one map per flight: three long flights over 441 cells on one map hide each other
        panels = [{"cfg": cfg, "wind": w, "layout": int(r["layout"]),
                   "title": f"{name}: {int(r['detected_one_battery'])}/{int(r['goals'])} "
                            f"found in one battery, {int(r['steps'])} moves",
                   "paths": [(name, store.flight(r), style)]} for name, r, style in flown]
        _publish_paths(sec, panels, out, "exploration_paths",
                       f"One battery on the 630 m field, w/Wmax {w:g}, layout "
                       f"{int(rl['layout'])}", (
                           "Ours: the RL greedy flight and the sweeps along x and y on one "
                           "battery, one map each (arrows: direction of flight; colour: battery "
                           "left). The paper shows no such figure."))
    ours = table[table["variant"] == "one-battery-ours"]
    for algo in algos if len(ours) else ():
        for w in (0.5, 1.0):
            rl = _flights(ours, "eval", wind=w, algo=algo)
            cov = _flights(ours, "coverage", wind=w, algo=algo)
            if not len(rl) or not len(cov):
                continue
            a, b = paired(rl, rl["detected_one_battery"].astype(float), cov,
                          cov["detected_one_battery"].astype(float))
            test = gt(2.0) if w == 0.5 else approx(4.0)
            sec.claims.append(Claim(
                f"4.4-objects-{algo}-w{w:g}-x-ours", "4.4",
                f"{ALGO_NAMES[algo]}: the same at w/Wmax = {w:g}, sweep along x, with our "
                "battery (one calm sweep)", "> 2×" if w == 0.5 else "≈ 4×",
                ratio_of_means(a, b), test, "×", digits=2,
                detail=f"RL {np.mean(a):.1f} vs sweep {np.mean(b):.1f}",
                note="windscout's preset battery (scale_to_sweep), shown where the battery "
                     "changes the verdict"))
    return sec


def _optimum_layouts(store: ResultStore, flights: pd.DataFrame) -> pd.DataFrame:
    """`flights` whose layouts' optima the analysis reads: all of them (the cells of the
    variant solve them as they run, option `optimum`, so in a quick run too)."""
    return flights


def _ceiling(store: ResultStore, one: pd.DataFrame) -> pd.DataFrame:
    """The clairvoyant ceiling of a one-battery flight per (wind, layout): objects the
    optimum with known goals (unlimited battery, the least energy to find all) finds within
    one battery."""
    ev = _optimum_layouts(store, _flights(one, "eval"))
    return _optima_per_layout(store, ev[ev["wind_level"] > 0], unlimited=True)


def drag_section(out: Path) -> Section:
    """The paper's drag data: Table 1 (c_d per heading angle and airspeed) and DragTheta
    (drag against the angle between flight and wind, one line per airspeed), from
    `physics.drag.DragTable.paper()` — the data every move's cost is computed from."""
    from windscout.physics.drag import DragTable

    table = DragTable.paper()
    sec = Section("§2 The drag data (Table 1 and DragTheta)",
                  "The drag coefficient of the paper's drone per angle between its flight and "
                  "the wind (0° tailwind, 180° headwind) and airspeed: the database of every "
                  "move's energy cost.")
    header = ["θ °", *[f"{v:g} m/s" for v in table.airspeeds_mps]]
    rows = [[f"{a:g}", *[f"{c:.3f}" for c in table.cd[i]]]
            for i, a in enumerate(table.angles_deg)]
    sec.tables.append(_md_table(header, rows))
    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    angles = np.append(table.angles_deg, 360.0)
    for j, v in enumerate(table.airspeeds_mps):
        ax.plot(angles, np.append(table.cd[:, j], table.cd[0, j]), marker="o", ms=3,
                label=f"{v:g} m/s")
    ax.set_xlabel("θ, angle between flight direction and wind (°)")
    ax.set_ylabel("drag coefficient c_d")
    ax.set_xticks(np.arange(0, 361, 45))
    ax.legend(fontsize=7, title="airspeed", ncol=2)
    _publish(sec, fig, out, "drag_theta", (
        "Paper (DragTheta): drag coefficient against heading relative to the wind, one line "
        "per relative velocity. Ours: the same drawn from the shipped table "
        "(src/windscout/data/drag_coefficients.csv)."))
    sec.claims.append(Claim(
        "2-drag-table", "2", "the drag coefficient is tabulated at 8 heading angles",
        "8 angles", Interval.point(len(table.angles_deg)), DESIGN, "angles", digits=0,
        detail=f"{len(table.airspeeds_mps)} airspeeds"))
    return sec


Analysis = Callable[["ExperimentConfig", pd.DataFrame, ResultStore, Path], Section]

ANALYSES: dict[str, Analysis | None] = {
    "planar": planar, "sparse": sparse, "altitude": altitude,
    "altitude-paths": altitude_paths, "exploration": exploration,
    "none": None,  # the cells only: no figures, no claims
}


def analyse(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
            out: Path) -> Section:
    """The section of `exp`: its analysis over the results `table` and what the cells saved
    in `store`."""
    fn = ANALYSES[exp.analysis]
    if fn is None or not len(table):
        return Section(exp.title, exp.claim)
    out.mkdir(parents=True, exist_ok=True)
    return fn(exp, table, store, out)
