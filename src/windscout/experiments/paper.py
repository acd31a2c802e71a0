"""The paper's section 4, one analysis per experiment: from the tidy results table and what
its cells saved (agents, flights: `store.ResultStore`) to its figures, its table of numbers
and its claims (paper's number, ours with a 95 % CI, verdict). Analyses never train or fly:
a path is drawn from the cell's saved rollout, a policy from its saved agent.

`ANALYSES` at the end is the one registry of analyses by name; experiment files name one
(`ExperimentConfig.analysis`, validated against it). This module does not import the specs,
so the spec can read the registry without an import cycle.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd

from windscout.config import PAPER_WIND_LEVELS, ScenarioConfig
from windscout.experiments.figures import curve, policy_heatmaps, save
from windscout.experiments.report import Claim, Estimate, Section
from windscout.experiments.store import ResultStore
from windscout.viz import flight_gif, paths_figure
from windscout.world.dynamics import Termination

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

ALGO_NAMES = {"q": "Q-learning", "sarsa": "SARSA", "expected-sarsa": "Expected SARSA",
              "double-q": "Double Q-learning"}


def _episodes(table: pd.DataFrame, **where) -> pd.DataFrame:
    return _flights(table, "episode", **where)


def _flights(table: pd.DataFrame, record: str, **where) -> pd.DataFrame:
    """The rows of one record kind ("episode", "eval", "coverage") matching `where`."""
    rows = table[table["record"] == record]
    for k, v in where.items():
        rows = rows[np.isclose(rows[k], v)] if isinstance(v, float) else rows[rows[k] == v]
    return rows


def _scenario(store: ResultStore, rows: pd.DataFrame) -> ScenarioConfig:
    """The resolved scenario of the first cell among `rows`, as its saved agent holds it."""
    return store.agent(str(rows["cell_id"].iloc[0])).cfg


def _md_table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def first_all_found(episodes: pd.DataFrame) -> list[float]:
    """Per seed: the first training episode (1-based) that found every goal."""
    out = []
    for _, g in episodes.groupby(["algo", "seed"]):
        hit = g.index[g["detected"] >= g["goals"]]
        out.append(float(g.loc[hit[0], "episode"] + 1) if len(hit) else np.nan)
    return out


def converged_at(episodes: pd.DataFrame, window: int = 50, share: float = 0.5) -> list[float]:
    """Per seed: the first episode from which `share` of the next `window` episodes find every
    goal (censored at the run's length when never)."""
    out = []
    for _, g in episodes.groupby(["algo", "seed"]):
        gs = g.sort_values("episode")
        ok = (gs["detected"] >= gs["goals"]).to_numpy().astype(float)
        if len(ok) < window:
            out.append(float(len(ok)))
            continue
        rate = np.convolve(ok, np.ones(window) / window, mode="valid")
        hit = np.flatnonzero(rate >= share)
        out.append(float(hit[0] + 1) if len(hit) else float(len(ok)))
    return out


def rise_time(episodes: pd.DataFrame, window: int = 10, fraction: float = 0.8) -> list[float]:
    """Per seed: the first episode whose `window`-episode mean reward has risen `fraction` of
    the way from the first window to the final level (mean of the last 10 % of windows)."""
    out = []
    for _, g in episodes.groupby(["algo", "seed"]):
        r = g.sort_values("episode")["return"].to_numpy()
        n = len(r) // window
        if n < 2:
            out.append(np.nan)
            continue
        means = r[: n * window].reshape(n, window).mean(axis=1)
        final = means[-max(1, n // 10):].mean()
        target = means[0] + fraction * (final - means[0])
        hit = np.flatnonzero(means >= target) if final >= means[0] else np.flatnonzero(
            means <= target)
        out.append(float((hit[0] + 1) * window) if len(hit) else float(n * window))
    return out


# -- §4.1 -----------------------------------------------------------------------------------


def _variant(table: pd.DataFrame, name: str) -> pd.DataFrame:
    """The rows of one variant, or all rows if the experiment has no such variant."""
    rows = table[table["variant"] == name]
    return rows if len(rows) else table


def planar(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
           out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    learning, converged = _variant(table, "constant"), _variant(table, "episodic")
    winds = sorted({float(w) for w in table["wind"].dropna()}, reverse=True)
    high = max(winds)
    fig, axes = plt.subplots(1, len(winds), figsize=(6 * len(winds), 3.6),
                             constrained_layout=True, squeeze=False)
    for ax, w in zip(axes[0], winds):
        curve(ax, _episodes(learning, wind=w), "return", "RL planner (ε-greedy training)")
        cov = _flights(learning, "coverage", wind=w)
        ax.axhline(cov["return"].mean(), color="tab:red", ls="--",
                   label=f"complete coverage ({cov['return'].mean():.0f})")
        ax.set_xlabel("episode")
        ax.set_ylabel("return")
        ax.set_title(f"w/Wmax = {w:+g}")
        ax.legend(fontsize=8)
    fig.suptitle("Reward per episode, RL against complete coverage (planar-5x5)")
    sec.figures += save(fig, out / "planar_rewards")

    cov = _flights(learning, "coverage", wind=high)
    rewards = _scenario(store, cov).reward
    # the paper's reward without step costs: C_r per detection plus the ending's reward
    cov_reward = Estimate.of(cov["detected"] * rewards.detection + cov["termination"].map(
        lambda end: Termination[end].reward(rewards)))
    sec.claims.append(Claim(
        "4.1", "in high wind the sweep runs out just after the first ball: reward "
        "(detections + terminal) about −50", "−50",
        f"{cov_reward.text(1)}; balls found {Estimate.of(cov['detected']).text(1)}",
        bool(abs(cov_reward.mean + 50) < 1e-6
             and (cov["termination"] == Termination.battery_empty.name).all()),
        "ours counts the step costs in the return too; this row is C_r·detections + the "
        "ending's reward"))
    first = Estimate.of(first_all_found(_episodes(learning, wind=high)))
    sec.claims.append(Claim(
        "4.1", "the RL planner finds all balls within about 10 episodes", "≈ 10",
        f"first episode finding all: {first.text(1)}", bool(first.mean <= 20)))
    ev = _flights(converged, "eval")
    ok = (ev["detected"] >= ev["goals"]).mean()
    sec.claims.append(Claim("4.1", "the learned greedy path finds all 4 balls at every wind",
                            "all", f"{ok:.0%} of greedy flights", bool(ok == 1.0)))

    cfg = _scenario(store, converged)
    panels = []
    for w in winds:
        rl = _flights(converged, "eval", wind=w).iloc[0]
        sweep = _flights(converged, "coverage", wind=w).iloc[0]
        panels.append({"cfg": cfg, "wind": w, "layout": int(rl["layout"]),
                       "title": f"w/Wmax {w:+g}: RL {rl['steps']} moves, {rl['energy']:.0f} %\n"
                                f"sweep {sweep['steps']} moves, {sweep['energy']:.0f} %",
                       "paths": [("RL greedy", store.flight(rl), "-"),
                                 ("coverage sweep", store.flight(sweep), "--")]})
    sec.figures += paths_figure(panels, out / "planar_paths",
                               "The RL planner's path against the complete-coverage sweep")
    rows = []
    for w in winds:
        for rec in ("eval", "coverage"):
            f = _flights(converged, rec, wind=w)
            rows.append([f"{w:+g}", "RL" if rec == "eval" else "coverage",
                         Estimate.of(f["detected"]).text(1), Estimate.of(f["energy"]).text(1),
                         Estimate.of(f["steps"]).text(1), Estimate.of(f["flight_time_s"]).text(0)])
    sec.tables.append(_md_table(["w/Wmax", "planner", "balls found", "energy %", "moves",
                                 "flight time s"], rows))
    sec.figures += _heatmaps(exp, converged, store, out, "planar")
    sec.figures += _camera_and_gif(exp, converged, store, out, high)
    return sec


def _camera_and_gif(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                    out: Path, wind: float) -> list[Path]:
    """The camera's three streams with the detector's boxes above a ball, and a GIF of the
    greedy flight (map + camera inset) of the first seed's cell at `wind`, as in the paper's
    simulation figure and demo."""
    from windscout.env import SurveyEnv
    from windscout.viz import camera_figure

    rows = _flights(table, "eval", wind=wind, algo=exp.algorithms[0])
    row = rows.sort_values("seed", kind="stable").iloc[0]
    cfg = store.agent(str(row["cell_id"])).cfg
    env = SurveyEnv(config=cfg)
    env.reset(seed=0, options={"wind": wind})
    x, y = env.perception.balls.positions_m[0]
    cell = (int(x // cfg.world.cell_m[0]), int(y // cfg.world.cell_m[1]), 0)
    figures = save(camera_figure(env, cell), out / "planar_camera")
    figures.append(flight_gif(cfg, store.flight(row), out / "planar_flight.gif"))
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
    default = table[table["variant"] == "default"]
    winds = sorted({float(w) for w in default["wind"].dropna()})
    algos = [a for a in exp.algorithms if a in set(default["algo"])]
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.8), constrained_layout=True)
    width = 0.8 / max(1, len(algos))
    rows = []
    for n, algo in enumerate(algos):
        means, errs, emeans, eerrs = [], [], [], []
        for w in winds:
            ep = _episodes(default, algo=algo, wind=w)
            last = ep[ep["episode"] >= ep["episode"].max() * 0.9]
            r = Estimate.of(last.groupby("seed")["return"].mean())
            e = Estimate.of(last.groupby("seed")["energy"].mean())
            means.append(r.mean)
            errs.append(r.high - r.mean)
            emeans.append(e.mean)
            eerrs.append(e.high - e.mean)
            ev = _flights(default, "eval", algo=algo, wind=w)
            rows.append([ALGO_NAMES[algo], f"{w:+g}", r.text(1), e.text(1),
                         f"{(ev['detected'] >= ev['goals']).mean():.0%}",
                         f"{ev['visited_charger'].mean():.0%}"])
        x = np.arange(len(winds)) + (n - (len(algos) - 1) / 2) * width
        axes[0].bar(x, means, width, yerr=errs, label=ALGO_NAMES[algo], capsize=3)
        axes[1].bar(x, emeans, width, yerr=eerrs, label=ALGO_NAMES[algo], capsize=3)
    for ax, label in zip(axes, ("A) average reward, last 10 % of episodes",
                                "B) average energy (battery %), last 10 %")):
        ax.set_xticks(np.arange(len(winds)), [f"{w:+g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=10)
        ax.legend(fontsize=8)
    sec.figures += save(fig, out / "sparse_rewards_energy")
    sec.tables.append(_md_table(["algorithm", "w/Wmax", "reward (last 10 %)", "energy %",
                                 "greedy finds both", "greedy visits charger"], rows))

    wmax = max(winds)
    ev = _flights(default, "eval", wind=wmax)
    done = ev[ev["detected"] >= ev["goals"]]
    holds = bool(len(done) and done["visited_charger"].all())
    sec.claims.append(Claim(
        "4.2", "at Wmax every path that finishes visits the charger", "all",
        f"{len(done)}/{len(ev)} greedy flights finish; {done['visited_charger'].mean():.0%} of "
        "them through the charger" if len(done) else f"0/{len(ev)} greedy flights finish",
        holds if len(done) else False,
        "" if len(done) else "no greedy flight finished at Wmax: more episodes needed"))
    half = [w for w in winds if np.isclose(w, 0.5)]
    if half and {"q", "sarsa"} <= set(algos):
        q = _flights(default, "eval", algo="q", wind=0.5)["visited_charger"]
        s = _flights(default, "eval", algo="sarsa", wind=0.5)["visited_charger"]
        sec.claims.append(Claim(
            "4.2", "at Wmax/2 SARSA visits the charger, Q-learning does not",
            "SARSA yes, Q no", f"SARSA {s.mean():.0%}, Q-learning {q.mean():.0%} of seeds",
            bool(s.mean() >= 0.5 > q.mean()),
            "" if s.mean() >= 0.5 > q.mean() else
            "in our layout the charger lies beside goal 1, near the cheapest route, so both "
            "learners mostly pass through it; SARSA does so more often"))
    moved = table[table["variant"] == "charger-moved"]
    for algo in algos if len(moved) else ():
        base = Estimate.of(converged_at(_episodes(default, wind=wmax, algo=algo)))
        far = Estimate.of(converged_at(_episodes(moved, wind=wmax, algo=algo)))
        ratio = far.mean / base.mean if base.mean > 0 else np.nan
        censored = int(_episodes(moved, algo=algo)["episode"].max()) + 1
        sec.claims.append(Claim(
            "4.2", f"{ALGO_NAMES[algo]}: moving the charger multiplies the episodes to converge "
            "at Wmax by ~10", "≈ 10×", f"{base.text(0)} → {far.text(0)} episodes "
            f"({ratio:.1f}×)", bool(ratio >= 3),
            f"converged: half of the next 50 ε-greedy episodes find both balls; a run that "
            f"never converges counts as {censored}, so the ratio is a lower bound"))
        fig, ax = plt.subplots(figsize=(6.5, 3.6), constrained_layout=True)
        for name, frame in (("charger as in the preset", default), ("charger moved", moved)):
            ep = _episodes(frame, wind=wmax).copy()
            ep["found_all"] = (ep["detected"] >= ep["goals"]).astype(float)
            curve(ax, ep[ep["algo"] == algos[0]], "found_all", name, window=50)
        ax.set_xlabel("episode")
        ax.set_ylabel("episodes finding both balls (per 50)")
        ax.set_title(f"w/Wmax {wmax:+g}, {ALGO_NAMES[algos[0]]}", fontsize=10)
        ax.legend(fontsize=8)
        sec.figures += save(fig, out / "sparse_charger_moved")
    cfg = _scenario(store, default)
    panels = []
    for algo in algos:
        fl = _flights(default, "eval", algo=algo, wind=0.5 if half else wmax)
        if len(fl):
            r = fl.iloc[0]
            panels.append({"cfg": cfg, "wind": float(r["wind"]), "layout": int(r["layout"]),
                           "title": f"{ALGO_NAMES[algo]}, seed {int(r['seed'])}",
                           "paths": [(f"{ALGO_NAMES[algo]} greedy", store.flight(r), "-")]})
    if panels:
        sec.figures += paths_figure(panels, out / "sparse_paths",
                                   "Greedy paths at w/Wmax = +0.5 (charger: blue square)")
    return sec


# -- §4.3 -----------------------------------------------------------------------------------


def altitude(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
             out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    fig, ax = plt.subplots(figsize=(7, 3.8), constrained_layout=True)
    late = {}
    for variant in exp.resolved_variants():
        ep = _episodes(table[table["variant"] == variant])
        if not len(ep):
            continue
        curve(ax, ep, "return", variant, window=10)
        last = ep[ep["episode"] >= ep["episode"].max() * 0.8]
        late[variant] = (Estimate.of(last.groupby("seed")["return"].mean()),
                         Estimate.of(last.groupby("seed")["detected"].mean()))
    ax.set_xlabel("episode")
    ax.set_ylabel("collected reward per 10 episodes")
    ax.set_title("3-D against planar on exploration-630 (objects relocated every 100 "
                 "episodes)", fontsize=9)
    ax.legend(fontsize=8)
    sec.figures += save(fig, out / "altitude_rewards")
    if {"3d", "planar"} <= set(late):
        (r3, d3), (rp, dp) = late["3d"], late["planar"]
        sec.claims.append(Claim(
            "4.3", "3-D motion collects higher rewards (more objects per battery) than planar",
            "3-D > planar", f"last 20 % of episodes: reward 3-D {r3.text(1)} vs planar "
            f"{rp.text(1)}; objects {d3.text(2)} vs {dp.text(2)}", bool(r3.mean > rp.mean)))
        c3 = Estimate.of(rise_time(_episodes(table[table["variant"] == "3d"])))
        cp = Estimate.of(rise_time(_episodes(table[table["variant"] == "planar"])))
        sec.claims.append(Claim(
            "4.3", "…but converges slower", "3-D slower",
            f"episodes until the 10-episode reward first reaches 80 % of its final level: "
            f"3-D {c3.text(0)}, planar {cp.text(0)}", bool(c3.mean > cp.mean)))
    return sec


def altitude_paths(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                   out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    ev = _flights(table, "eval")
    steps = {}
    for variant in ("3d", "planar"):
        f = ev[(ev["variant"] == variant) & (ev["detected"] >= ev["goals"])]
        steps[variant] = Estimate.of(f["steps"])
    sec.claims.append(Claim(
        "4.3", "3-D movement detects all objects in 5 steps, planar motion in 7", "5 vs 7",
        f"greedy moves to find all: 3-D {steps['3d'].text(1)}, planar "
        f"{steps['planar'].text(1)}",
        bool(steps["3d"].mean < steps["planar"].mean),
        "fewest possible (breadth-first search over the detector's output): 5 and 7"))
    panels = []
    for variant in ("3d", "planar"):
        f = ev[ev["variant"] == variant]
        if not len(f):
            continue
        r = f.iloc[0]
        panels.append({"cfg": _scenario(store, f), "wind": float(r["wind"]),
                       "layout": int(r["layout"]),
                       "title": f"{variant}: {int(r['steps'])} moves, {int(r['detected'])}/"
                                f"{int(r['goals'])} found (z1, z2: upper layers)",
                       "paths": [(f"{variant} greedy", store.flight(r), "-")]})
    sec.figures += paths_figure(panels, out / "altitude_paths",
                               "Greedy paths with and without altitude changes (altitude-3d)")
    sec.figures += _heatmaps(exp, table, store, out, "altitude3d")
    return sec


# -- §4.4 -----------------------------------------------------------------------------------


def exploration(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
                out: Path) -> Section:
    sec = Section(exp.title, exp.claim)
    winds = sorted({float(w) for w in table["wind"].dropna()})
    algos = [a for a in exp.algorithms if a in set(table["algo"])]
    planners = [("eval", a, ALGO_NAMES[a]) for a in algos] + [("coverage", algos[0], "coverage")]
    panels = (("unlimited", "time_all", "A) time to detect all, unlimited battery, "
               "10 learning episodes (s)"),
              ("unlimited-1000", "time_all", "A') the same after 1000 learning episodes (s)"),
              ("one-battery", "detected_one_battery", "B) objects detected in one battery"))
    panels = [p for p in panels if p[0] in set(table["variant"])]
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
                values = (f["flight_time_s"].where(f["detected"] >= f["goals"])
                          if metric == "time_all" else f[metric])
                est = Estimate.of(values)
                means.append(est.mean)
                errs.append(0.0 if np.isnan(est.high) else est.high - est.mean)
                rows.append([variant, name, f"{w:+g}", est.text(1),
                             f"{(f['detected'] >= f['goals']).mean():.0%}"])
            x = np.arange(len(winds)) + (n - (len(planners) - 1) / 2) * width
            ax.bar(x, means, width, yerr=errs, capsize=3, label=name)
        ax.set_xticks(np.arange(len(winds)), [f"{w:g}" for w in winds])
        ax.set_xlabel("w/Wmax")
        ax.set_title(label, fontsize=9)
        ax.legend(fontsize=8)
        if metric == "time_all":
            ax.set_yscale("log")
    sec.figures += save(fig, out / "exploration_time_and_objects")
    sec.tables.append(_md_table(["battery", "planner", "w/Wmax", "value (95 % CI over "
                                 "layouts)", "found all"], rows))
    one = table[table["variant"] == "one-battery"]
    for algo in algos:
        for w, paper_ratio, threshold in ((0.5, "> 2×", 2.0), (1.0, "≈ 4×", 3.0)):
            rl = _flights(one, "eval", wind=w, algo=algo).sort_values("seed")
            cov = _flights(one, "coverage", wind=w, algo=algo).sort_values("seed")
            if not len(rl) or not len(cov):
                continue
            ratios = (rl["detected_one_battery"].to_numpy()
                      / np.maximum(cov["detected_one_battery"].to_numpy(), 1))
            est = Estimate.of(ratios)
            cap = 10 / max(cov["detected_one_battery"].mean(), 1)
            sec.claims.append(Claim(
                "4.4", f"{ALGO_NAMES[algo]}: within one battery at w/Wmax = {w:g} RL detects "
                f"{paper_ratio} the sweep's objects", paper_ratio,
                f"{est.text(2)}× (RL {rl['detected_one_battery'].mean():.1f} vs sweep "
                f"{cov['detected_one_battery'].mean():.1f} of 10)", bool(est.mean >= threshold),
                "" if est.mean >= threshold else
                f"our sweep finds more in wind than the paper's (battery = one calm sweep, "
                f"docs/model.md §6), so at most {cap:.1f}× is possible with 10 objects"))
    for variant, when in (("unlimited", "10"), ("unlimited-1000", "1000")):
        unl = table[table["variant"] == variant]
        for algo in algos:
            rl0 = _flights(unl, "eval", wind=0.0, algo=algo)
            cov0 = _flights(unl, "coverage", wind=0.0, algo=algo)
            if not len(rl0) or not len(cov0):
                continue
            a = Estimate.of(rl0["flight_time_s"].where(rl0["detected"] >= rl0["goals"]))
            b = Estimate.of(cov0["flight_time_s"].where(cov0["detected"] >= cov0["goals"]))
            ok_rl = float((rl0["detected"] >= rl0["goals"]).mean())
            ok_cov = float((cov0["detected"] >= cov0["goals"]).mean())
            holds = bool(a.mean < b.mean and ok_rl >= ok_cov)
            sec.claims.append(Claim(
                "4.4", f"{ALGO_NAMES[algo]}, no wind, unlimited battery: after {when} learning "
                "episodes RL finds all objects faster than the sweep", "RL faster",
                f"RL {a.text(0)} s ({ok_rl:.0%} of flights find all) vs sweep {b.text(0)} s "
                f"({ok_cov:.0%})", holds,
                "" if holds or when != "10" else "10 episodes do not teach a tabular agent "
                "where 10 random objects lie; its greedy flight still explores"))
    if len(one):
        w = winds[-1]
        rl = _flights(one, "eval", wind=w, algo=algos[-1]).iloc[0]
        cov = _flights(one, "coverage", wind=w, seed=rl["seed"]).iloc[0]
        panel = {"cfg": store.agent(str(rl["cell_id"])).cfg, "wind": w,
                 "layout": int(rl["layout"]),
                 "title": f"w/Wmax {w:g}, layout {int(rl['seed'])}: {ALGO_NAMES[algos[-1]]} "
                          f"finds {int(rl['detected_one_battery'])}, sweep "
                          f"{int(cov['detected_one_battery'])} in one battery",
                 "paths": [("RL greedy", store.flight(rl), "-"),
                           ("coverage sweep", store.flight(cov), "--")]}
        sec.figures += paths_figure([panel], out / "exploration_paths",
                                   "One battery on the 630 m field")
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
