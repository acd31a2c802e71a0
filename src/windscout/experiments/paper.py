"""The paper's section 4, one analysis per experiment: from the tidy results table and what
its cells saved (agents, flights: `store.ResultStore`) to its figures, its table of numbers
and its rows: each fills a claim of the paper (`claims.CLAIMS`, made by `claims.row`) with
the paper's number, ours with a 95 % CI, the verdict, and the same statistic beside it under
the other sweeps and the departures from the paper's setup (`context`). Analyses never train
or fly: a path is drawn from the cell's saved rollout, a policy from its saved agent.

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
from windscout.experiments.claims import BY_ID, PAPER, WINDSCOUT, row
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
    Interval,
    Test,
    bootstrap_mean,
    censored_summary,
    ge,
    gt,
    le,
    paired_difference,
    ratio_of_means,
    spread_difference,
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


def _ctx(test: Test, digits: int = 1, unit: str = "", **values: Interval | None
         ) -> dict[str, str]:
    """A row's context columns: the same statistic under each alternative (keyword: its
    name, underscores as spaces), with the verdict the row's test would give it."""
    return {name.replace("_", " "): f"{iv.text(digits, unit)} → {test.verdict(iv)}"
            for name, iv in values.items() if iv is not None and iv.n}


PLANAR_DEPARTURES = {"per_wind_episodic": "episodic", "preset_layout": "preset-layout",
                     "no_battery_state": "no-battery-state"}  # context name: variant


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
    winds = _winds(learning)[::-1]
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
        "rises within about 10 episodes. Ours: the same panels (constant ε at each wind), "
        "mean over the layouts with a 95 % band (none below 3)."))
    sec.text += (f"The sweep every row compares with is the stated sweep: {STATED_SWEEP}; "
                 "the sweeps along x, y and the cheaper axis (best) are in the rows' context "
                 "where they differ. Layouts: seed n flies its own random layout of 4 balls "
                 "on cell centres, so every interval is over layouts.")

    cfg = _scenario(store, learning)
    sweep = sweep_moves(store, cfg, stated_axis(cfg))
    sec.claims.append(row(
        "4.1:sweep-29-steps", "4.1-sweep-moves", "complete coverage of the 5×5 grid takes 29 "
        "steps", Interval.point(sweep["moves"]), unit="moves", digits=0,
        detail=f"the planned sweep through all {sweep['cells']} cell centres",
        note=f"a count, ×/÷ 1.5 as every count; a sweep of 25 cell centres from a corner needs "
             f"{sweep['cells'] - 1} moves, so 29 must count something else (turns?)"))
    cov = _flights(learning, "coverage", wind=high)
    rewards = cfg.reward

    def paper_reward(f: pd.DataFrame) -> pd.Series:
        # the paper's reward without step costs: C_r per detection plus the ending's reward
        return f["detected"] * rewards.detection + f["termination"].map(
            lambda end: Termination[end].reward(rewards))

    sweeps = _sweeps(learning)
    # the sweep rows' context: the other axes, and the stated sweep on the preset's layout
    axis_ctx = {f"sweep {AXIS_NAMES[kind]}": _flights(learning, kind, wind=high)
                for kind, _ in sweeps[1:]}
    if "preset_layout" in others:
        axis_ctx["preset layout"] = _flights(others["preset_layout"], "coverage",
                                             wind_level=high)
    c = BY_ID["4.1:sweep-reward-50"]
    sec.claims.append(row(
        c.id, "4.1-sweep-reward", "in high wind the sweep's reward is about −50",
        estimate(per_unit(cov, paper_reward(cov))),
        detail=f"{(cov['termination'] == Termination.battery_empty.name).mean():.0%} of sweeps "
               "end on an empty battery",
        context=_ctx(c.test, **{k: estimate(per_unit(f, paper_reward(f)))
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
        context=_ctx(c.test, **{k: balls(f) for k, f in axis_ctx.items()})))
    c = BY_ID["4.1:sweep-depletion"]

    def empty(f: pd.DataFrame) -> Interval:
        return estimate(per_unit(f, (f["termination"] == Termination.battery_empty.name
                                     ).astype(float)), bounds=(0, 1))

    sec.claims.append(row(
        c.id, "4.1-sweep-depleted", f"at the highest wind (w/Wmax {high:+g}) the complete "
        "coverage sweep empties the battery", empty(cov), unit="share of sweeps", digits=2,
        context=_ctx(c.test, 2, **{k: empty(f) for k, f in axis_ctx.items()})))
    first = first_all_found(_episodes(learning, wind=high))
    cens = censored_summary(first["episodes"], first["censored"],
                            float(_episodes(learning)["episode"].max() + 1))
    sec.claims.append(row(
        "4.1:ten-episodes", "4.1-ten-episodes", "the RL planner finds all balls within about "
        f"10 episodes (w/Wmax {high:+g}, constant ε)", cens.interval, unit="episodes",
        digits=1, censored=cens, detail="first training episode that finds all"))
    ev = _flights(converged, "eval")

    def all_winds(f: pd.DataFrame) -> Interval:
        e = _flights(f, "eval")
        return estimate(per_unit(e, found_all(e)), bounds=(0, 1))

    sec.claims.append(row(
        "4.1:ten-episodes", "4.1-all-winds", "the learned greedy path finds all 4 balls at "
        "every wind", all_winds(converged), test=ge(1.0), threshold_from=WINDSCOUT,
        paper="all", unit="share", digits=2,
        detail=f"greedy flights at {len(winds)} winds "
               f"({', '.join(f'{w:+g}' for w in sorted(winds))})",
        context=_ctx(ge(1.0), 2, **{k: all_winds(f) for k, f in others.items()}),
        note="\"at every wind\" is windscout's reading"))

    gaps = with_gap(store, ev)
    other_gaps = {k: with_gap(store, _flights(f, "eval")) for k, f in others.items()}

    def mean_gap(g: pd.DataFrame) -> Interval:
        return estimate(g["gap_pct"], bounds=(0, math.inf), cluster=g["seed"])

    found_v = table[table["variant"] == "found"]
    found_gaps = with_gap(store, _flights(found_v, "eval")) if len(found_v) else None
    c = BY_ID["4.1:toward-optimality"]
    sec.claims.append(row(
        c.id, "4.1-optimal", "the RL planner's path converges toward the optimum (its energy "
        "within 5 % of the clairvoyant optimum's)", mean_gap(gaps), unit="% above optimum",
        detail=f"{gaps['gap_pct'].notna().mean():.0%} of greedy flights find all "
               "(the gap counts those only)",
        context=_ctx(c.test, **{k: mean_gap(g) for k, g in other_gaps.items()},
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
            context=_ctx(c.test, **{k: calm_extra(g) for k, g in other_gaps.items()}),
            note="greedy moves − the least-energy plan's moves, per layout, w/Wmax 0"))
    low_cr = table[table["variant"] == "low-cr"]

    def saved(base_rows: pd.DataFrame, low_rows: pd.DataFrame) -> Interval:
        base = _flights(base_rows, "eval", wind_level=0.0)
        low = _flights(low_rows, "eval", wind_level=0.0)
        return paired_difference(*paired(base, base["steps"].astype(float), low,
                                          low["steps"].astype(float)))

    if len(low_cr):
        c_r = _scenario(store, low_cr).reward.detection
        low_nbs = table[table["variant"] == "low-cr-no-battery-state"]
        c = BY_ID["4.1:lower-cr"]
        sec.claims.append(row(
            c.id, "4.1-lower-cr", f"reducing C_r (here {rewards.detection:g} → {c_r:g}) makes "
            "the calm-air path shorter", saved(converged, low_cr), unit="moves saved",
            context=_ctx(c.test, no_battery_state=saved(others["no_battery_state"], low_nbs)
                         if len(low_nbs) and "no_battery_state" in others else None),
            note="paired by layout: greedy moves at C_r as preset − at the reduced C_r, "
                 "w/Wmax 0, both two-phase"))
    # the paper's episodic ε against a constant ε: episodes to converge, at the same wind
    # over the same number of episodes (both arms train as long), each over its whole run
    episodic = table[table["variant"] == "episodic"]
    if len(episodic):
        n_first = int(min(_episodes(learning)["episode"].max(),
                          _episodes(episodic)["episode"].max())) + 1
        crit = {"window": 10, "share": 0.8}
        c_const = converged_at(_episodes(learning, wind=high), limit=n_first, **crit)
        c_epi = converged_at(_episodes(episodic, wind=high), limit=n_first, **crit)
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

    cfg = _scenario(store, converged)
    panels = []
    for w in shown:
        rl = _flights(converged, "eval", wind_level=w).iloc[0]
        sw = _flights(learning, "coverage", wind=w, seed=rl["seed"]).iloc[0]
        panels.append({"cfg": cfg, "wind": w, "layout": int(rl["layout"]),
                       "title": f"w/Wmax {w:+g}: RL {rl['steps']} moves, {rl['energy']:.0f} %\n"
                                f"sweep {sw['steps']} moves, {sw['energy']:.0f} %",
                       "paths": [("RL greedy", store.flight(rl), "-"),
                                 ("coverage sweep", store.flight(sw), "--")]})
    _publish_paths(sec, panels, out, "planar_paths",
                   "The RL planner's path against the complete-coverage sweep", (
                       "Paper (OptimumvsNaive): the RL path against the complete-coverage "
                       "sweep, wind along x (left) and none (right). Ours: the saved greedy "
                       "flight (two-phase) and the stated sweep of the first layout, arrows "
                       "give the direction of flight."))
    rows = []
    for w in sorted(winds):
        for rec, f in (("RL", _flights(converged, "eval", wind_level=w)),
                       ("coverage", _flights(learning, "coverage", wind=w))):
            rows.append([f"{w:+g}", rec,
                         estimate(per_unit(f, f["detected"].astype(float))).text(1),
                         estimate(per_unit(f, f["energy"])).text(1),
                         estimate(per_unit(f, f["steps"].astype(float))).text(1),
                         estimate(per_unit(f, f["flight_time_s"])).text(0)])
    sec.tables.append(_md_table(["w/Wmax", "planner", "balls found", "energy %", "moves",
                                 "flight time s"], rows))
    sec.figures += _heatmaps(exp, converged, store, out, "planar")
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


GAP_TOLERANCE_PCT = BY_ID["4.1:toward-optimality"].test.value  # "optimal": within 5 %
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
    rows = _flights(table, "eval", wind_level=wind, algo=exp.algorithms[0])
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
    winds = _winds(default)
    algos = [a for a in exp.algorithms if a in _values(default, "algo")]
    cfg = _scenario(store, default)
    sec.text += (f"The world ({cfg.world.size_cells[0]} × {cfg.world.size_cells[1]} cells, start "
                 f"{list(cfg.world.start[:2])}, goals {[list(c) for c in cfg.goals.cells]}, "
                 f"charger {list(cfg.world.charger[:2])}; moved: (20, 0)) is derived in "
                 "sparse.yaml from what §4.2's text fixes; its figure is not in the text. The "
                 "preset's 10 × 8 world is the context column \"preset world\".")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    width = 0.8 / max(1, len(algos))
    rows = []
    for n, algo in enumerate(algos):
        means, errs, emeans, eerrs = [], [], [], []
        for w in winds:
            done = last_successes(_episodes(default, algo=algo, wind=w))
            r = estimate(done.groupby("seed")["return"].mean())
            e = estimate(done.groupby("seed")["energy"].mean(), bounds=(0, math.inf))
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
    for ax, label in zip(axes, ("A) average reward, last 10 %, task completed",
                                "B) average energy (battery %), last 10 %, task completed")):
        ax.set_xticks(np.arange(len(winds)), [f"{w:+g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=8)
    _publish(sec, fig, out, "sparse_rewards_energy", (
        "Paper (grid_prior): reward and energy of Q-learning and SARSA per wind after "
        "completing the task, last 10 % of episodes. Ours: the same (the training episodes of "
        "the last 10 % that find both goals), 95 % bootstrap intervals over seeds (none below "
        "3; a wind where no late episode completes the task has no bar)."))
    sec.tables.append(_md_table(["algorithm", "w/Wmax", "reward (last 10 %, completed)",
                                 "energy % (last 10 %, completed)", "greedy finds both",
                                 "greedy visits charger", "greedy energy %"], rows))

    wmax = max(winds)
    unit = ("algo", "seed")

    def via_charger(frame) -> Interval:
        e = _flights(frame, "eval", wind=wmax)
        done = e[found_all(e) == 1]
        return estimate(per_unit(done, done["visited_charger"], unit), bounds=(0, 1))

    ev = _flights(default, "eval", wind=wmax)
    c = BY_ID["4.2:wmax-needs-charger"]
    sec.claims.append(row(
        c.id, "4.2-wmax-charger", "at Wmax every path that finds both goals visits the "
        "charger", via_charger(default), unit="share", digits=2,
        detail=f"{int(found_all(ev).sum())} of {len(ev)} greedy flights (both algorithms) find "
               "both", context=_ctx(c.test, 2, preset_world=via_charger(preset)
                                    if len(preset) else None)))

    def goal1(frame) -> Interval:
        e = _flights(frame, "eval")
        f_cfg = _scenario(store, e)
        goal = goal_layout(f_cfg, 0).positions_m[0]
        hit = pd.Series([float(goal_on_first_battery(store.flight(r), goal,
                                                     f_cfg.detector.match_radius_m))
                         for _, r in e.iterrows()], index=e.index)
        return estimate(per_unit(e, hit, unit), bounds=(0, 1))

    c = BY_ID["4.2:goal1-one-battery"]
    sec.claims.append(row(
        c.id, "4.2-goal1-one-battery", "goal 1 is reached on a single battery by both "
        "algorithms (every wind)", goal1(default), unit="share", digits=2,
        context=_ctx(c.test, 2, preset_world=goal1(preset) if len(preset) else None),
        note="share of greedy flights that label goal 1 (the nearer goal) before their first "
             "recharge or the end of their battery; units: (algorithm, seed), every wind"))

    def drain(frame, algo: str) -> Interval | None:
        ep = _episodes(frame, algo=algo)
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
            digits=2, context=_ctx(c.test, 2, preset_world=drain(preset, algo)
                                   if len(preset) else None),
            note="battery % per move of the training episodes of the last 10 %, at w/Wmax "
                 "+0.5 and +1 (mean of both, per seed) over w/Wmax 0, paired by seed"))
    if 0.5 in winds and {"q", "sarsa"} <= set(algos):
        def at_half(frame, algo: str) -> pd.DataFrame:
            return _flights(frame, "eval", algo=algo, wind=0.5)

        def share_charger(frame, algo: str) -> Interval:
            f = at_half(frame, algo)
            return estimate(per_unit(f, f["visited_charger"]), bounds=(0, 1))

        c = BY_ID["4.2:sarsa-charger"]
        sec.claims.append(row(
            c.id, "4.2-sarsa-charger", "at Wmax/2 SARSA's path visits the charger",
            share_charger(default, "sarsa"), unit="share of seeds", digits=2,
            context=_ctx(c.test, 2, preset_world=share_charger(preset, "sarsa")
                         if len(preset) else None)))
        c = BY_ID["4.2:q-no-charger"]
        sec.claims.append(row(
            c.id, "4.2-q-no-charger", "at Wmax/2 Q-learning's path reaches goal 2 without "
            "recharging", share_charger(default, "q"), unit="share visiting the charger",
            digits=2, context=_ctx(c.test, 2, preset_world=share_charger(preset, "q")
                                   if len(preset) else None)))

        def late_diff(frame, column: str) -> tuple[Interval, str]:
            q = last_successes(_episodes(frame, algo="q", wind=0.5))
            sa = last_successes(_episodes(frame, algo="sarsa", wind=0.5))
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
                context=_ctx(c.test, 1, greedy_flights=greedy_diff(default, column),
                             preset_world=late_diff(preset, column)[0] if len(preset)
                             else None),
                note="the training episodes of the last 10 % that find both goals (the "
                     "paper's averages), per seed, paired by seed; greedy flights in the "
                     "context"))
    if {"q", "sarsa"} <= set(algos):
        def conservative(frame) -> Interval:
            q = _flights(frame, "eval", algo="q")
            sa = _flights(frame, "eval", algo="sarsa")
            return paired_difference(*paired(sa, sa["battery_end"], q, q["battery_end"],
                                             ("seed", "wind_level")))

        c = BY_ID["4.2:sarsa-conservative"]
        sec.claims.append(row(
            c.id, "4.2-sarsa-conservative", "SARSA's paths are more conservative (more "
            "battery left) than Q-learning's", conservative(default),
            unit="% battery left (SARSA − Q)",
            context=_ctx(c.test, preset_world=conservative(preset) if len(preset) else None),
            note="greedy flights, paired by seed and wind over all winds; units resampled: "
                 "(seed, wind)"))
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
                ep = _episodes(frame, wind=wmax, algo=algo)  # its own rows (copy on write)
                ep["found_all"] = found_all(ep)
                curve(ax, ep, "found_all", name, window=50, bounds=(0, 50))
                del ep  # before the next selection, not after it
            ax.set_xlabel("episode")
            ax.set_ylabel("episodes finding both balls (per 50)")
            ax.set_title(f"w/Wmax {wmax:+g}, {ALGO_NAMES[algo]}", fontsize=10)
            ax.legend(fontsize=8)
        _publish(sec, fig, out, "sparse_charger_moved", (
            "Paper (§4.2, text): moving the charger to (20, 0) multiplies the episodes to a "
            "reliable convergence by about 10. Ours: the share of training episodes that find "
            "both goals, per 50 episodes, for each algorithm."))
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
        for variant in (v3, vp):
            curve(ax, _episodes(table, variant=variant), "return", variant, window=10)
        cfg = _scenario(store, table.where(variant=v3))
        vis = visible_share(cfg)
        vis_rows.append([v3, *[f"{x:.0%}" for x in vis["share"]]])
        ax.set_xlabel("episode")
        ax.set_ylabel("collected reward per 10 episodes")
        ax.set_title(f"{v3} against {vp} (goals visible per layer: "
                     + "/".join(f"{x:.0%}" for x in vis["share"]) + ")", fontsize=8)
        ax.legend(fontsize=8)
        suffix = "" if v3 == "3d" else f" ({v3})"
        alt = {"no_battery_state": ("3d-no-battery-state", "planar-no-battery-state")
               } if v3 == "3d" else {}
        alt = {k: p for k, p in alt.items() if p[0] in variants and p[1] in variants}
        a, b = _late_pair(table, v3, vp, "return")
        c = BY_ID["4.3:higher-reward"]
        sec.claims.append(row(
            c.id, f"4.3-reward-{v3}", f"3-D motion collects higher rewards than planar{suffix}",
            paired_difference(a, b), unit="reward per episode (3-D − planar)",
            detail=f"3-D {np.mean(a):.1f}, planar {np.mean(b):.1f}" if len(a) else "",
            context=_ctx(c.test, **{k: paired_difference(*_late_pair(table, *p, "return"))
                                    for k, p in alt.items()}),
            note="last 20 % of training episodes, paired by seed (= layout)"))
        a, b = _late_pair(table, v3, vp, "detected")
        c = BY_ID["4.3:more-objects"]
        sec.claims.append(row(
            c.id, f"4.3-objects-{v3}", "3-D motion detects more objects per battery life than "
            f"planar{suffix}", paired_difference(a, b), unit="objects (3-D − planar)",
            detail=f"3-D {np.mean(a):.2f}, planar {np.mean(b):.2f}" if len(a) else "",
            context=_ctx(c.test, 2, **{k: paired_difference(*_late_pair(table, *p, "detected"))
                                       for k, p in alt.items()})))
        c = BY_ID["4.3:slower-convergence"]
        r3, rp, slower = _rise_pair(table, v3, vp)
        sec.claims.append(row(
            c.id, f"4.3-slower-{v3}", f"…but 3-D converges slower{suffix}", slower,
            unit="episodes (3-D − planar)",
            detail=f"3-D {r3.mean():.0f}, planar {rp.mean():.0f} episodes",
            context=_ctx(c.test, 0, **{k: _rise_pair(table, *p)[2] for k, p in alt.items()}),
            note="episodes until the 10-episode mean reward first reaches 80 % of the way to "
                 "its final level; paired by seed"))
        c = BY_ID["4.3:battery-terminations"]
        sec.claims.append(row(
            c.id, f"4.3-battery-ends-{v3}", "more 3-D training episodes end on an empty "
            f"battery than planar ones{suffix}", _battery_ends(table, v3, vp),
            unit="share of episodes (3-D − planar)", digits=3,
            context=_ctx(c.test, 3, **{k: _battery_ends(table, *p) for k, p in alt.items()}),
            note="every training episode, paired by seed (= layouts)"))
        sec.claims.append(row(
            "4:upper-altitude-blind", f"4.3-upper-blind-{v3}", "the upper altitude is high "
            f"enough that the detector misses some objects{suffix}",
            Interval.point(vis["share"][-1]), unit="share visible at the top layer",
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


def _late_pair(table: pd.DataFrame | Rows, v3: str, vp: str, column: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """Per seed, the mean of `column` over the last 20 % of the training episodes of the 3-D
    variant `v3` and of the planar `vp`, aligned (paired by seed = layouts)."""
    late = {}
    for v in (v3, vp):
        ep = _episodes(table, variant=v)
        late[v] = ep[ep["episode"] >= ep["episode"].max() * 0.8]
    l3, lp = late[v3], late[vp]
    return paired(l3, l3[column].astype(float), lp, lp[column].astype(float))


def _rise_pair(table: pd.DataFrame | Rows, v3: str, vp: str
               ) -> tuple[pd.Series, pd.Series, Interval]:
    """`rise_time` per seed of both variants and their paired difference (3-D − planar)."""
    r3 = rise_time(_episodes(table, variant=v3))
    rp = rise_time(_episodes(table, variant=vp))
    common = r3.index.intersection(rp.index)
    return r3, rp, paired_difference(r3.loc[common], rp.loc[common])


def _battery_ends(table: pd.DataFrame | Rows, v3: str, vp: str) -> Interval:
    """The share of training episodes that end on an empty battery, 3-D − planar, paired by
    seed."""
    e3, ep = (_episodes(table, variant=v) for v in (v3, vp))
    empty = Termination.battery_empty.name
    return paired_difference(*paired(e3, (e3["termination"] == empty).astype(float),
                                     ep, (ep["termination"] == empty).astype(float)))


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
    return row(
        "4.3:slower-convergence", f"4.3-slower-{v3}", "…but 3-D converges slower: episodes "
        f"to converge on a fixed layout{label}",
        paired_difference(both["episodes_3"], both["episodes_p"]),
        unit="episodes (3-D − planar)",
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

    def moves(variant: str) -> tuple[pd.DataFrame, pd.Series]:
        f = ev[ev["variant"] == variant]
        return f, f["steps"].astype(float).where(found_all(f) == 1)

    def fewer(v3: str, vp: str) -> Interval:
        (f3, s3), (fp, sp) = moves(v3), moves(vp)
        return paired_difference(*paired(fp, sp, f3, s3))

    present = _values(ev, "variant")
    for variant, claim_id in (("3d", "4.3:five-steps"), ("planar", "4.3:seven-steps")):
        c = BY_ID[claim_id]
        f, steps = moves(variant)
        other = f"{variant}-no-battery-state"
        sec.claims.append(row(
            claim_id, f"4.3-moves-{variant}", f"{'3-D' if variant == '3d' else 'planar'} "
            f"movement detects all objects in {c.paper} steps", estimate(per_unit(f, steps)),
            unit="moves",
            detail=f"{found_all(f).mean():.0%} of greedy flights find all (moves of those)",
            context=_ctx(c.test, no_battery_state=estimate(per_unit(*moves(other)))
                         if other in present else None)))
    sec.claims.append(row(
        "4.3:five-steps", "4.3-fewer-moves", "3-D movement needs fewer steps than planar",
        fewer("3d", "planar"), test=gt(0), threshold_from=PAPER, paper="5 < 7",
        unit="moves (planar − 3-D)", note="paired by seed",
        context=_ctx(gt(0), no_battery_state=fewer("3d-no-battery-state",
                                                   "planar-no-battery-state")
                     if {"3d-no-battery-state", "planar-no-battery-state"} <= present
                     else None)))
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


# record kind of a sweep: its axis; "coverage" is the stated sweep (`shared.STATED_SWEEP`)
AXIS_NAMES = {"coverage": "stated", "coverage:x": "x", "coverage:y": "y",
              "coverage:best": "best"}


def _sweeps(table: pd.DataFrame) -> list[tuple[str, str]]:
    """(record kind, axis name) of the sweeps the cells flew, the stated sweep first, then
    the context sweeps: along x, across it (y), and the axis of lower planned energy
    (best)."""
    kinds = _values(table, "record")
    return [(k, a) for k, a in AXIS_NAMES.items() if k in kinds]


def _time_all(f: pd.DataFrame) -> pd.Series:
    """Flight time of the flights that found every goal (NaN for the others)."""
    return f["flight_time_s"].where(found_all(f) == 1)


def _tenth(table: pd.DataFrame) -> pd.DataFrame:
    """Each cell's last training episode as a flight row: "after 10 learning episodes" read
    as the paper measured it, the 10th learning episode's own flight."""
    ep = table[(table["record"] == "episode").to_numpy()]
    last = ep[ep["episode"] == ep.groupby("cell_id")["episode"].transform("max")]
    return last.assign(wind_level=last["wind"])


EXPLORATION_DEPARTURES = {"battery_20min": "battery-20min",
                          "no_battery_state": "no-battery-state"}  # context name: variant


def exploration(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                out: Path) -> Section:
    from windscout.experiments.shared import STATED_SWEEP

    sec = Section(exp.title, exp.claim)
    unlimited10 = table[(table["variant"] == "unlimited").to_numpy()]
    tenth = _tenth(unlimited10)
    # §4.4 compares flights only: the training episodes' rows (nearly all of the table) are
    # left out once, not copied by every selection below
    table = table[(table["record"] != "episode").to_numpy()]
    winds = _winds(table)
    algos = [a for a in exp.algorithms if a in _values(table, "algo")]
    sweeps = _sweeps(table)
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
                f = (_flights(tenth, "episode", wind=w, algo=algo)
                     if variant == "unlimited" and rec == "eval"
                     else _flights(frame, rec, wind=w, algo=algo))
                values = _time_all(f) if metric == "time_all" else f[metric].astype(float)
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
        "Ours: the same for Q-learning and SARSA (left: the 10th learning episode's own "
        "flight) and the stated sweep (x), the sweep across it (y) and along the axis of "
        "lower planned energy (best)."))
    sec.tables.append(_md_table(["battery", "planner", "w/Wmax", "value (95 % CI over "
                                 "layouts)", "found all"], rows))
    one = table[table["variant"] == "one-battery"]
    others = {k: f for k, f in ((k, table[table["variant"] == v])
                                for k, v in EXPLORATION_DEPARTURES.items()) if len(f)}
    unlimited = table[table["variant"] == "unlimited-1000"]
    ceiling = _ceiling(store, one) if len(one) else pd.DataFrame()

    def objects(frame: pd.DataFrame, algo: str, w: float, kind: str
                ) -> tuple[Interval | None, np.ndarray, np.ndarray]:
        rl = _flights(frame, "eval", wind=w, algo=algo)
        cov = _flights(frame, kind, wind=w, algo=algo)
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
            context = _ctx(c.test, 2, **{f"sweep_{axis}": objects(one, algo, w, kind)[0]
                                         for kind, axis in sweeps[1:]},
                           **{k: objects(f, algo, w, stated)[0] for k, f in others.items()})
            if len(cap) and cap["opt_one_battery"].notna().any():
                ceil = float(cap["opt_one_battery"].mean())
                context["clairvoyant ceiling"] = (
                    f"{ceil:.1f} objects, {ceil / max(np.mean(b), 1e-9):.2f}× the stated "
                    f"sweep (over {len(cap)} layouts)")
            rl = _flights(one, "eval", wind=w, algo=algo)
            sec.claims.append(row(
                claim_id, f"4.4-objects-{algo}-w{w:g}", f"{ALGO_NAMES[algo]}: within one "
                f"battery at w/Wmax = {w:g} RL detects {c.paper} the objects of the sweep",
                iv, unit="×", digits=2,
                detail=f"RL {np.mean(a):.1f} vs sweep {np.mean(b):.1f} of "
                       f"{int(rl['goals'].max())}", context=context,
                note="ratio of means, paired by layout; the stated sweep (lines along x)"))

    def depleted(frame: pd.DataFrame, kind: str) -> Interval | None:
        f = _flights(frame, kind, wind=max(winds), algo=algos[0])
        return estimate(per_unit(f, (f["termination"] == Termination.battery_empty.name
                                     ).astype(float)), bounds=(0, 1)) if len(f) else None

    if len(one):
        c = BY_ID["4.4:sweep-depletion"]
        sec.claims.append(row(
            c.id, "4.4-sweep-depleted", f"at w/Wmax {max(winds):g} the complete coverage sweep "
            "runs out of battery before it covers the field", depleted(one, stated),
            unit="share of sweeps", digits=2,
            context=_ctx(c.test, 2, **{f"sweep_{axis}": depleted(one, kind)
                                       for kind, axis in sweeps[1:]},
                         battery_20min=depleted(others["battery_20min"], stated)
                         if "battery_20min" in others else None)))
    unl10 = table[table["variant"] == "unlimited"]

    def time_ratio(rl: pd.DataFrame, cov: pd.DataFrame) -> Interval:
        return ratio_of_means(*paired(rl, _time_all(rl), cov, _time_all(cov)))

    for algo in algos:
        t0 = _flights(tenth, "episode", wind=0.0, algo=algo)
        g0 = _flights(unl10, "eval", wind=0.0, algo=algo)
        cov0 = _flights(unl10, stated, wind=0.0, algo=algo)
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
            context=_ctx(c.test, 2, greedy_after_10=time_ratio(g0, cov0),
                         **{f"sweep_{axis}": time_ratio(t0, _flights(unl10, kind, wind=0.0,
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
        greedy = _flights(unl10, "eval", algo=algo)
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
                context=_ctx(c.test, digits, greedy_after_10=against_calm(stat, greedy, top),
                             **{f"w/Wmax {w:g}": against_calm(stat, mine, w) for w in winds
                                if 0 < w < top}),
                note=f"the 10th learning episode's own flight; {note}"))
    for algo in algos:
        rl0 = _flights(unlimited, "eval", wind=0.0, algo=algo)
        cov0 = _flights(unlimited, stated, wind=0.0, algo=algo)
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
            context=_ctx(c.test, 2, no_battery_state=time_ratio(
                _flights(nbs, "eval", wind=0.0, algo=algo),
                _flights(nbs, stated, wind=0.0, algo=algo)) if len(nbs) else None),
            note="greedy flights, ratio of means over layouts where both find all"))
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
        rl = _flights(one, "eval", wind=w, algo=algos[-1]).iloc[0]
        flown = [(f"{ALGO_NAMES[algos[-1]]} greedy", rl, "-")]
        for kind, axis in sweeps[:2]:
            cover = _flights(one, kind, wind=w, seed=rl["seed"]).iloc[0]
            flown.append((f"sweep {axis}", cover, "--" if kind == stated else ":"))
        cfg = _scenario(store, one)
        # one map per flight: three long flights over 441 cells on one map hide each other
        panels = [{"cfg": cfg, "wind": w, "layout": int(r["layout"]),
                   "title": f"{name}: {int(r['detected_one_battery'])}/{int(r['goals'])} "
                            f"found in one battery, {int(r['steps'])} moves",
                   "paths": [(name, store.flight(r), style)]} for name, r, style in flown]
        _publish_paths(sec, panels, out, "exploration_paths",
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
        f = _flights(frame, "battery-sweep")
        return (f.iloc[0], _scenario(store, f)) if len(f) else (None, None)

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
            context = _ctx(c.test, 2, battery_20min=Interval.point(other["energy"] / 100.0))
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
        cfg = _scenario(store, one)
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
    sec.claims.append(row(
        "2:drag-angles", "2-drag-table", "the drag coefficient is tabulated at 8 heading "
        "angles", Interval.point(len(table.angles_deg)), unit="angles", digits=0,
        detail=f"{len(table.airspeeds_mps)} airspeeds"))
    return sec


Analysis = Callable[["ExperimentConfig", pd.DataFrame, ResultStore, Path], Section]

ANALYSES: dict[str, Analysis | None] = {
    "planar": planar, "sparse": sparse, "altitude": altitude,
    "altitude-paths": altitude_paths, "exploration": exploration,
    "none": None,  # the cells only: no figures, no claims
}


# Columns of the results table that no analysis reads (a KeyError, never a silent change, if
# one comes to): `unread_dropped` lets them go before the analyses run, 150 MB of §4.2's
# two million rows.
UNREAD_COLUMNS = ("phase", "epsilon", "recharges", "energy_one_battery",
                  "geolocation_error_m", "path", "experiment")
# and those one analysis does not read either (§4.2's: 80 MB more of its table)
UNREAD_BY = {"sparse": ("termination", "wind_index", "flight_time_s",
                        "detected_one_battery")}


def unread_dropped(table: pd.DataFrame, analysis: str | None = None) -> pd.DataFrame:
    """`table` without `UNREAD_COLUMNS` (and those of `UNREAD_BY[analysis]`); the other
    columns are not copied (pandas' copy on write), and the dropped ones are freed once the
    caller lets `table` go."""
    unread = (*UNREAD_COLUMNS, *UNREAD_BY.get(analysis, ()))
    return table.drop(columns=[c for c in unread if c in table.columns])


def analyse(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
            out: Path) -> Section:
    """The section of `exp`: its analysis over the results `table` and what the cells saved
    in `store`."""
    fn = ANALYSES[exp.analysis]
    if fn is None or not len(table):
        return Section(exp.title, exp.claim)
    out.mkdir(parents=True, exist_ok=True)
    return fn(exp, table, store, out)
