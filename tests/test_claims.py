"""The statistics behind every verdict of the reproduction report (issue 10): intervals
from the bootstrap, ratios of means, censoring, and the one verdict function."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from windscout.experiments.stats import (
    BY_DESIGN,
    CONTRADICTED,
    DESIGN,
    HOLDS,
    INCONCLUSIVE,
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


def test_bootstrap_of_a_constant_is_the_constant():
    iv = bootstrap_mean([4.0] * 6)
    assert (iv.value, iv.low, iv.high, iv.n) == (4.0, 4.0, 4.0, 6)


def test_bootstrap_interval_contains_the_mean_and_is_reproducible():
    values = [15, 5, 10, 1, 27]
    a, b = bootstrap_mean(values), bootstrap_mean(values)
    assert a == b  # fixed bootstrap seed
    assert a.value == pytest.approx(11.6)
    assert 1 <= a.low < 11.6 < a.high <= 27  # a percentile interval stays inside the data
    # the example: Student t gave [-0.9, 24.1]; the bootstrap never leaves the data
    assert a.low > 0


def test_intervals_are_clipped_to_the_possible_range():
    share = bootstrap_mean([0.0, 1.0, 1.0, 1.0], bounds=(0.0, 1.0))
    assert 0.0 <= share.low <= share.high <= 1.0
    neg = bootstrap_mean([-5.0, -1.0, 3.0], bounds=(0.0, 10.0))
    assert neg.low == 0.0


def test_no_interval_below_three_seeds():
    iv = bootstrap_mean([10.0, -40.0])
    assert not iv.shown and math.isnan(iv.low)
    assert iv.text(1) == "-15.0 (n=2, too few for an interval)"
    assert gt(-100).verdict(iv) == INCONCLUSIVE


def test_cluster_resamples_whole_units():
    # two values per seed: three units, not six
    iv = bootstrap_mean([1, 1, 2, 2, 3, 3], cluster=[0, 0, 1, 1, 2, 2])
    assert iv.n == 3 and iv.value == pytest.approx(2.0)


def test_paired_difference_of_a_shift_is_exact():
    a = np.array([3.0, 9.0, 1.0, 7.0])
    iv = paired_difference(a + 2.5, a)
    assert (iv.value, iv.low, iv.high) == pytest.approx((2.5, 2.5, 2.5))


def test_ratio_of_means_is_not_the_mean_of_ratios():
    rl = [9.0, 9.0, 4.0]
    sweep = [1.0, 3.0, 4.0]
    iv = ratio_of_means(rl, sweep)
    assert iv.value == pytest.approx(22 / 8)
    assert iv.value != pytest.approx(np.mean(np.divide(rl, sweep)))
    assert iv.low >= 0


def test_ratio_of_means_pairs_the_units():
    # b = 2a exactly: every paired resample has ratio 0.5, an unpaired one would not
    a = np.array([1.0, 5.0, 2.0, 8.0, 3.0])
    iv = ratio_of_means(a, 2 * a)
    assert (iv.low, iv.high) == pytest.approx((0.5, 0.5))


@pytest.mark.parametrize(("test", "iv", "verdict"), [
    (gt(2), Interval(3, 2.5, 3.5, 5), HOLDS),
    (gt(2), Interval(3, 2.0, 3.5, 5), INCONCLUSIVE),  # '>' is strict
    (ge(2), Interval(3, 2.0, 3.5, 5), HOLDS),
    (gt(2), Interval(1, 0.5, 2.0, 5), CONTRADICTED),
    (lt(1), Interval(0.5, 0.2, 0.9, 5), HOLDS),
    (le(1), Interval(2, 1.1, 3.0, 5), CONTRADICTED),
    (approx(10), Interval(11.6, 5.4, 18.8, 5), INCONCLUSIVE),  # the issue's §4.1 example
    (approx(10), Interval(11, 7.0, 14.0, 5), HOLDS),
    (approx(10), Interval(30, 20.0, 40.0, 5), CONTRADICTED),
    (approx(-50), Interval(-50, -50, -50, 3), HOLDS),
    (approx(-50), Interval(-20, -25, -15, 3), CONTRADICTED),
    (DESIGN, Interval(math.nan, math.nan, math.nan, 0), BY_DESIGN),
])
def test_verdicts_with_known_answers(test, iv, verdict):
    assert test.verdict(iv) == verdict


def test_each_test_states_its_tolerance():
    assert approx(10).tolerance() == "≈ 10: within ×/÷ 1.5, [6.7, 15]"
    assert gt(2).tolerance() == "> 2"
    assert approx(4, 1.25).region == pytest.approx((3.2, 5.0))


_tests = st.one_of(
    st.builds(gt, st.floats(-100, 100)), st.builds(lt, st.floats(-100, 100)),
    st.builds(ge, st.floats(-100, 100)), st.builds(le, st.floats(-100, 100)),
    st.builds(approx, st.floats(0.1, 100) | st.floats(-100, -0.1), st.floats(1.01, 4)))


@settings(max_examples=300, deadline=None)
@given(_tests, st.lists(st.floats(-200, 200), min_size=1, max_size=12))
def test_holds_never_while_the_interval_crosses_the_claim(test, values):
    iv = bootstrap_mean(values)
    verdict = test.verdict(iv)
    lo, hi = test.region
    if verdict == HOLDS:
        assert iv.shown
        strict_low = test.kind == "gt"
        strict_high = test.kind == "lt"
        assert (iv.low > lo) if strict_low else (iv.low >= lo)
        assert (iv.high < hi) if strict_high else (iv.high <= hi)
    if verdict == CONTRADICTED:  # the whole interval outside the claim's side
        assert iv.shown and (iv.high <= lo or iv.low >= hi)
    if not iv.shown:
        assert verdict == INCONCLUSIVE


def test_censored_runs_are_reported_as_censored():
    c = censored_summary([120, 2000, 2000, 300], [False, True, True, False], 2000)
    assert (c.k, c.n) == (2, 4)
    assert c.text(0) == "≥ 1105 (mean), 2 of 4 never converged"
    none = censored_summary([2000, 2000, 2000], [True] * 3, 2000)
    assert none.text(0) == "≥ 2000, 3 of 3 never converged"
    full = censored_summary([100, 200, 300], [False] * 3, 2000)
    assert full.text(0).startswith("200 [")


def test_the_readme_block_is_replaced_between_its_markers(tmp_path):
    from windscout.experiments.reproduce import README_BEGIN, README_END, write_readme_block

    readme = tmp_path / "README.md"
    readme.write_text("# x\n\nbefore\n\n<!-- results:begin -->\n<!-- results:end -->\n\nafter\n")
    block = f"{README_BEGIN}\n\n| a | b |\n\n{README_END}"
    write_readme_block(readme, block)
    once = readme.read_text()
    write_readme_block(readme, block)  # again: the same file, nothing doubled
    assert readme.read_text() == once
    assert once.startswith("# x\n\nbefore\n\n") and once.endswith("\n\nafter\n")
    assert once.count("| a | b |") == 1


def test_goals_visible_per_layer_follow_the_detector_area_rule():
    from windscout.config import load_scenario
    from windscout.experiments.shared import visible_share

    preset = visible_share(load_scenario("exploration-630", {}))
    # the audit: 100/81/54/28/1 % of radii 0.3-0.8 m at 30/45/60/75/90 m
    assert preset["share"] == pytest.approx([1.0, 0.81, 0.54, 0.28, 0.01], abs=0.02)
    visible = visible_share(load_scenario("exploration-630", {"goals.radius_m": [0.5, 1.2]}))
    assert visible["share"][:2] == [1.0, 1.0] and 0.5 < visible["share"][-1] < 0.7
    assert all(a >= b for a, b in zip(visible["share"], visible["share"][1:]))  # monotone
    fewer = visible_share(load_scenario("exploration-630", {"detector.min_area_px": 16}))
    assert all(f <= p for f, p in zip(fewer["share"], preset["share"]))


def test_a_plan_that_misses_a_goal_counts_at_a_lower_bound_of_its_gap():
    import pandas as pd

    from windscout.experiments.analyses.planar import gap_bound

    gaps = pd.DataFrame({"energy": [30.0, 100.0, 45.0], "opt_energy": [25.0, 25.0, 30.0],
                         "gap_pct": [20.0, np.nan, np.nan]})  # found all / empty / stopped
    np.testing.assert_allclose(gap_bound(gaps), [20.0, 300.0, 50.0])


def test_the_found_state_variant_flies_the_certified_optimum():
    """planar.yaml's variant found (one agent over all winds, the quick run's episodes): on
    each of the quick run's layouts its greedy plan at w/Wmax -1 is within the report's
    tolerance of planners.optimum; the paper state's (the two-phase arm) is not on every
    one, as bench_quality measures."""
    from windscout.experiments.analyses.planar import GAP_TOLERANCE_PCT
    from windscout.experiments.cells import run_cell
    from windscout.experiments.spec import cell_scenario, load_experiment
    from windscout.planners.optimum import solve_optimum
    from windscout.world.model import SurveyModel

    exp = load_experiment("planar")
    gaps = {"found": [], "two-phase": []}
    for seed in exp.seed_list(quick=True):
        cells = {c.variant: c for c in exp.cells(quick=True) if c.seed == seed}
        opt = solve_optimum(SurveyModel(cell_scenario(cells["found"].as_dict())), -1.0, 0)
        assert opt.proven
        for variant, gap in gaps.items():
            (ro,) = [f for kind, f in run_cell(cells[variant].as_dict()).flights
                     if kind == "eval" and f.wind_level == -1.0]
            gap.append(100 * (ro.energy / opt.rollout.energy - 1)
                       if ro.termination == "all_found" else math.inf)
    assert max(gaps["found"]) <= GAP_TOLERANCE_PCT < max(gaps["two-phase"])


def test_settled_at_known_curves():
    # A reward that rises for three 100-episode windows and then stays flat settles after
    # 300 episodes; one still rising at the end is censored at its length.
    import pandas as pd

    from windscout.experiments.analyses.convergence import settled_at

    flat_after = np.repeat([0.0, 50.0, 80.0] + [100.0] * 7, 100)
    rising = np.repeat(np.linspace(0.0, 100.0, 10), 100)
    rows = pd.DataFrame({"seed": np.repeat([0, 1], 1000), "episode": np.tile(np.arange(1000), 2),
                         "return": np.concatenate([flat_after, rising])})
    out = settled_at(rows, window=100, tolerance=0.1).set_index("seed")
    assert out.loc[0, "episodes"] == 300 and not out.loc[0, "censored"]
    assert out.loc[1, "censored"] and out.loc[1, "episodes"] == 1000


def _fixed_pair_rows(first_all: dict[str, list[int | None]], episodes: int = 400):
    """Training rows of altitude.yaml's fixed pair: per variant, one run per seed that finds
    every goal from episode `first_all[variant][seed]` (0-based) on (None: never); by the
    criterion (half of the next 50 episodes) it converges at episode first_all - 24."""
    import pandas as pd

    frames = []
    for variant, starts in first_all.items():
        for seed, start in enumerate(starts):
            e = np.arange(episodes)
            found = np.where(e >= (episodes if start is None else start), 10, 3)
            frames.append(pd.DataFrame({
                "record": "episode", "variant": variant, "algo": "q", "seed": seed,
                "episode": e, "detected": found, "goals": 10, "wind": 0.0,
                "return": found * 50.0, "cell_id": f"{variant}-{seed}"}))
    return pd.concat(frames, ignore_index=True)


class _Store:
    """The one thing `analyses.altitude.slower_fixed_row` reads from a result store: the
    saved agent's scenario and settings."""

    def agent(self, cell_id):
        from types import SimpleNamespace

        from windscout.config import load_scenario

        return SimpleNamespace(cfg=load_scenario("exploration-630",
                                                 {"goals.relocate_every": None}),
                               settings={"schedule": "two-phase", "gamma": 0.95})


def test_fixed_layout_convergence_row_pairs_seeds_and_reports_censoring():
    from windscout.experiments.analyses.altitude import slower_fixed_row

    # every run converges, 3-D 100 episodes later on each seed: a paired difference of 100
    done = _fixed_pair_rows({"3d-fixed": [150, 250, 300], "planar-fixed": [50, 150, 200]})
    claim = slower_fixed_row(done, _Store(), "3d-fixed", "planar-fixed")
    assert claim.censored is None and claim.estimate.value == pytest.approx(100.0)
    assert claim.verdict == HOLDS
    assert "goals never relocate" in claim.note and "γ = 0.95" in claim.note
    # a planar run that never converges: the row is censored, never a difference
    one = _fixed_pair_rows({"3d-fixed": [150, 250, 300], "planar-fixed": [50, None, 200]})
    claim = slower_fixed_row(one, _Store(), "3d-fixed", "planar-fixed")
    assert claim.verdict == INCONCLUSIVE
    assert claim.ours.startswith("≥ 201 (mean), 1 of 3 never converged; in planar; 3-D 209 [")
    # censored 3-D runs: the 3-D arm's own bound (mean of 126, 400, 400)
    three = _fixed_pair_rows({"3d-fixed": [150, None, None], "planar-fixed": [50, 150, 200]})
    claim = slower_fixed_row(three, _Store(), "3d-fixed", "planar-fixed")
    assert claim.verdict == INCONCLUSIVE
    assert claim.ours.startswith("≥ 309 (mean), 2 of 3 never converged; in 3-D; planar 109 [")


def test_the_convergence_table_lists_the_fixed_pair():
    from windscout.experiments.analyses.altitude import convergence_table
    from windscout.experiments.report import Section

    rows = _fixed_pair_rows({"3d-fixed": [150, None, 300], "planar-fixed": [50, 150, 200]})
    sec = Section("t", "c")
    convergence_table(sec, rows, ["3d-fixed", "planar-fixed"])
    (table,) = sec.tables
    lines = {line.split(" | ")[0].strip("| "): line for line in table.splitlines()}
    assert "| 2 of 3 | ≥ 267 (mean), 1 of 3 never converged |" in lines["3d-fixed"]
    assert "| 3 of 3 | 109 [" in lines["planar-fixed"]
    assert "measured on fixed layouts" in table


def test_the_fixed_variants_fly_one_layout_per_seed_shared_by_the_pair():
    from windscout.agents.training import TrainSettings, training_plan
    from windscout.experiments.spec import cell_scenario, load_experiment
    from windscout.world.goals import goal_layout

    exp = load_experiment("altitude")
    cells = {(c.variant, c.seed): c for c in exp.cells()}
    for v3, vp in (("3d-fixed", "planar-fixed"), ("3d-visible-fixed", "planar-visible-fixed")):
        for seed in (0, 1):
            cfg3, cfgp = (cell_scenario(cells[v, seed].as_dict()) for v in (v3, vp))
            plan = training_plan(cfg3, TrainSettings(episodes=cells[v3, seed].episodes))
            assert set(plan.layout) == {0}  # the same layout in every episode
            a, b = goal_layout(cfg3, 0), goal_layout(cfgp, 0)  # paired: the same goals
            np.testing.assert_array_equal(a.positions_m, b.positions_m)
            assert cfgp.world.shape[2] == 1 < cfg3.world.shape[2]
        layouts = [goal_layout(cell_scenario(cells[v3, s].as_dict()), 0).positions_m
                   for s in (0, 1)]
        assert not np.array_equal(*layouts)  # each seed its own layout
    moving = cell_scenario(cells["3d", 0].as_dict())  # the paper's design relocates
    assert len(set(training_plan(moving, TrainSettings(episodes=1000)).layout)) == 10
