"""§4.3, 3-D motion against planar (experiment `altitude`, altitude.yaml): the learning
curves of each 3-D variant beside its planar pair (`ALTITUDE_PAIRS`), and convergence
measured on fixed layouts (`ALTITUDE_FIXED_PAIRS`).

Claims filled (`claims.CLAIMS`): 4.3:higher-reward, 4.3:more-objects,
4.3:slower-convergence (the reward's rise per pair, and episodes to converge on a fixed
layout: `slower_fixed_row`), 4.3:battery-terminations and 4:upper-altitude-blind (the share
of goals the top layer can see). The pairs' "no battery state" variants are the rows'
context columns.

Figure: altitude_rewards (collected reward per 10 episodes, 3-D against planar). Tables: the
convergence of every variant's runs (`convergence_table`), the share of goals visible from
each layer.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pandas as pd

from windscout.experiments.analyses.convergence import (
    CONVERGED,
    SETTLED,
    converged_at,
    rise_time,
    settled_at,
)
from windscout.experiments.analyses.estimates import ctx, estimate, paired
from windscout.experiments.analyses.publish import md_table, publish
from windscout.experiments.analyses.rows import (
    Rows,
    episodes_of,
    found_all,
    scenario_of,
    values_of,
    winds_of,
)
from windscout.experiments.claims import BY_ID, row
from windscout.experiments.figures import curve, pyplot
from windscout.experiments.report import Claim, Section
from windscout.experiments.stats import Interval, censored_summary, paired_difference
from windscout.experiments.store import ResultStore
from windscout.world.dynamics import Termination

if TYPE_CHECKING:
    from windscout.experiments.spec import ExperimentConfig

ALTITUDE_PAIRS = (("3d", "planar"), ("3d-visible", "planar-visible"))
# The same pairs on fixed layouts (altitude.yaml's decision): goals that never relocate, where
# "converged" by `CONVERGED` is defined; their rows measure "3-D converges slower" by it.
ALTITUDE_FIXED_PAIRS = (("3d-fixed", "planar-fixed"),
                        ("3d-visible-fixed", "planar-visible-fixed"))
ALTITUDE_CONVERGED = {"window": 50, "share": 0.5}  # item 6's criterion, as §4.2's
ALTITUDE_SETTLED = {"window": 100, "tolerance": 0.1}  # one block of relocated goals a window


def altitude(exp: ExperimentConfig, table: pd.DataFrame, store: ResultStore,
             out: Path) -> Section:
    from windscout.experiments.shared import visible_share

    sec = Section(exp.title, exp.claim)
    table = Rows(table)  # selections by variant copy only what they return
    present = values_of(table, "variant")
    variants = [v for v in exp.resolved_variants() if v in present]
    plt = pyplot()  # matplotlib, loaded when a figure is drawn
    fig, axes = plt.subplots(1, 2 if any(p[0] in variants for p in ALTITUDE_PAIRS[1:]) else 1,
                             figsize=(13, 3.8), constrained_layout=True, squeeze=False)
    vis_rows = []
    for n, (v3, vp) in enumerate(ALTITUDE_PAIRS):
        if v3 not in variants or vp not in variants:
            continue
        ax = axes[0][min(n, axes.shape[1] - 1)]
        for variant in (v3, vp):
            curve(ax, episodes_of(table, variant=variant), "return", variant, window=10)
        cfg = scenario_of(store, table.where(variant=v3))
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
            context=ctx(c.test, **{k: paired_difference(*_late_pair(table, *p, "return"))
                                   for k, p in alt.items()}),
            note="last 20 % of training episodes, paired by seed (= layout)"))
        a, b = _late_pair(table, v3, vp, "detected")
        c = BY_ID["4.3:more-objects"]
        sec.claims.append(row(
            c.id, f"4.3-objects-{v3}", "3-D motion detects more objects per battery life than "
            f"planar{suffix}", paired_difference(a, b), unit="objects (3-D − planar)",
            detail=f"3-D {np.mean(a):.2f}, planar {np.mean(b):.2f}" if len(a) else "",
            context=ctx(c.test, 2, **{k: paired_difference(*_late_pair(table, *p, "detected"))
                                      for k, p in alt.items()})))
        c = BY_ID["4.3:slower-convergence"]
        r3, rp, slower = _rise_pair(table, v3, vp)
        sec.claims.append(row(
            c.id, f"4.3-slower-{v3}", f"…but 3-D converges slower{suffix}", slower,
            unit="episodes (3-D − planar)",
            detail=f"3-D {r3.mean():.0f}, planar {rp.mean():.0f} episodes",
            context=ctx(c.test, 0, **{k: _rise_pair(table, *p)[2] for k, p in alt.items()}),
            note="episodes until the 10-episode mean reward first reaches 80 % of the way to "
                 "its final level; paired by seed"))
        c = BY_ID["4.3:battery-terminations"]
        sec.claims.append(row(
            c.id, f"4.3-battery-ends-{v3}", "more 3-D training episodes end on an empty "
            f"battery than planar ones{suffix}", _battery_ends(table, v3, vp),
            unit="share of episodes (3-D − planar)", digits=3,
            context=ctx(c.test, 3, **{k: _battery_ends(table, *p) for k, p in alt.items()}),
            note="every training episode, paired by seed (= layouts)"))
        sec.claims.append(row(
            "4:upper-altitude-blind", f"4.3-upper-blind-{v3}", "the upper altitude is high "
            f"enough that the detector misses some objects{suffix}",
            Interval.point(vis["share"][-1]), unit="share visible at the top layer",
            digits=2, detail=f"at {vis['altitudes_m'][-1]:g} m (radius ≥ "
                             f"{vis['min_radius_m'][-1]:.2f} m needed)",
            note="a ball centred under the camera covers π r²/gsd² px; the detector drops "
                 f"components under {cfg.detector.min_area_px} px"))
    publish(sec, fig, out, "altitude_rewards", (
        "Paper (3DnPlanar): collected reward per 10 episodes, 3-D above planar but slower to "
        "converge, over 5 object distributions. Ours: the same, mean over seeds (= layouts); "
        "right, with goals the upper layers can see (the variant 3d-visible)."))
    for v3, vp in ALTITUDE_FIXED_PAIRS:
        if v3 in variants and vp in variants:
            sec.claims.append(slower_fixed_row(table, store, v3, vp))
    convergence_table(sec, table, variants)
    if vis_rows:
        alts = visible_share(scenario_of(store, table.where(variant=vis_rows[0][0]))
                             )["altitudes_m"]
        sec.tables.append("Share of goals the detector can see from each layer (ball centred "
                          "under the camera):\n\n" + md_table(
                              ["variant", *[f"{a:g} m" for a in alts]], vis_rows))
    return sec


def _late_pair(table: pd.DataFrame | Rows, v3: str, vp: str, column: str
               ) -> tuple[np.ndarray, np.ndarray]:
    """Per seed, the mean of `column` over the last 20 % of the training episodes of the 3-D
    variant `v3` and of the planar `vp`, aligned (paired by seed = layouts)."""
    late = {}
    for v in (v3, vp):
        ep = episodes_of(table, variant=v)
        late[v] = ep[ep["episode"] >= ep["episode"].max() * 0.8]
    l3, lp = late[v3], late[vp]
    return paired(l3, l3[column].astype(float), lp, lp[column].astype(float))


def _rise_pair(table: pd.DataFrame | Rows, v3: str, vp: str
               ) -> tuple[pd.Series, pd.Series, Interval]:
    """`rise_time` per seed of both variants and their paired difference (3-D − planar)."""
    r3 = rise_time(episodes_of(table, variant=v3))
    rp = rise_time(episodes_of(table, variant=vp))
    common = r3.index.intersection(rp.index)
    return r3, rp, paired_difference(r3.loc[common], rp.loc[common])


def _battery_ends(table: pd.DataFrame | Rows, v3: str, vp: str) -> Interval:
    """The share of training episodes that end on an empty battery, 3-D − planar, paired by
    seed."""
    e3, ep = (episodes_of(table, variant=v) for v in (v3, vp))
    empty = Termination.battery_empty.name
    return paired_difference(*paired(e3, (e3["termination"] == empty).astype(float),
                                     ep, (ep["termination"] == empty).astype(float)))


def slower_fixed_row(table: pd.DataFrame | Rows, store: ResultStore, v3: str, vp: str
                     ) -> Claim:
    """The claim row "3-D converges slower" of a fixed-layout pair: episodes to converge by
    `CONVERGED` (`ALTITUDE_CONVERGED`), 3-D − planar paired by seed. A seed where either run
    is censored makes the row inconclusive and is reported as censored, never turned into a
    difference (issue 10, item 6)."""
    rows = {v: episodes_of(table, variant=v) for v in (v3, vp)}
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
    winds = winds_of(rows[v3])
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


def convergence_table(sec: Section, table: pd.DataFrame | Rows, variants: list[str]) -> None:
    """Per variant of the 3-D table: how many seeds converged by `CONVERGED` (censored runs
    as censored) within the episodes trained, a table beside the reward's rise time (the
    convergence the paper-design "slower" rows measure). It says whether the runs trained
    long enough; the fixed-layout pairs' claim rows (`slower_fixed_row`) read the same
    criterion."""
    rows = []
    for variant in variants:
        ep = episodes_of(table, variant=variant)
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
            "so it compares 3-D with planar under the same plan.\n\n" + md_table(
                ["variant", "episodes trained", "seeds converged", "episodes to converge",
                 "share of episodes finding all", "seeds settled", "episodes to settle",
                 "reward rise, episodes"], rows))
