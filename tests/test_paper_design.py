"""The paper's design, not ours (issue 24): the experiment files default to the paper's
setup, each departure from it is a named variant, the paper's claims are a table of data
the rows fill, and the greedy evaluation can break ties as the paper would."""

from __future__ import annotations

import os
import re
from pathlib import Path

import numpy as np
import pytest

from windscout.experiments.claims import (
    BY_ID,
    CLAIMS,
    NOT_MEASURED,
    THRESHOLD_FROM,
    check_rows,
    row,
    tally,
)
from windscout.experiments.spec import cell_scenario, load_experiment
from windscout.experiments.stats import HOLDS, Interval, gt, spread_difference

PRESET_PLANAR_CELLS = ((2, 1), (1, 3), (3, 4), (0, 4))  # scenarios/planar-5x5.yaml


def _scenario(exp, variant: str, seed: int = 0):
    cell = next(c for c in exp.cells() if c.variant == variant and c.seed == seed)
    return cell_scenario(cell.as_dict()), cell


def _default_options(exp, variant: str) -> dict:
    return {**exp.options, **exp.resolved_variants()[variant].options}


def test_the_exploration_default_is_the_papers_battery_and_20_minutes_a_variant():
    from windscout.world.model import SurveyModel

    exp = load_experiment("exploration")
    cfg, _ = _scenario(exp, "one-battery")
    model = SurveyModel(cfg)
    # one calm complete sweep takes the whole battery (the paper's "sweep the entire domain")
    assert model.capacity == pytest.approx(model.calm_sweep_cost(), rel=1e-5)
    twenty, _ = _scenario(exp, "battery-20min")
    other = SurveyModel(twenty)
    pct_per_cell = other.power.straight_calm_cost() * 100.0 / other.capacity
    metres = 100.0 / pct_per_cell * twenty.world.cell_m[0]
    assert metres / twenty.uav.ground_speed_mps == pytest.approx(20 * 60, rel=1e-4)
    assert other.capacity == pytest.approx(2 * model.capacity, rel=1e-3)  # two sweeps
    assert _default_options(exp, "no-battery-state")["battery_bins"] == 1


@pytest.mark.parametrize("name", ["planar", "sparse", "altitude-paths", "altitude",
                                  "exploration"])
def test_every_experiment_holds_the_battery_in_its_state_and_breaks_ties_at_random(name):
    exp = load_experiment(name)
    bins = exp.options["battery_bins"]
    assert 1 < bins <= 10
    assert exp.options["eval_ties"] == "random"
    # the departure: the state without the battery, a variant named for it
    named = [v for v in exp.resolved_variants() if v.endswith("no-battery-state")]
    if name != "sparse":  # sparse's preset already trained with battery bins: no departure
        assert named and all(_default_options(exp, v)["battery_bins"] == 1 for v in named)


def test_the_planar_default_is_four_random_goals_per_layout_over_at_least_five_layouts():
    exp = load_experiment("planar")
    layouts = set()
    for seed in exp.seed_list():
        cfg, cell = _scenario(exp, "two-phase", seed)
        assert cfg.goals.layout == "random" and cfg.goals.count == 4
        assert cfg.goals.on_cell_centres and cfg.goals.relocate_every is None
        assert cell.options["layout_seed_from_seed"]
        from windscout.world.goals import goal_layout

        layouts.add(tuple(map(tuple, goal_layout(cfg, 0).positions_m.round(3))))
    assert len(exp.seed_list()) >= 5 and len(layouts) == len(exp.seed_list())
    assert len(exp.seed_list(quick=True)) == 3
    preset, _ = _scenario(exp, "preset-layout")
    assert preset.goals.layout == "fixed" and preset.goals.cells == PRESET_PLANAR_CELLS


def test_the_sparse_world_holds_the_moved_charger_at_20_0_and_the_preset_world_is_a_variant():
    from windscout.config import load_scenario

    exp = load_experiment("sparse")
    cfg, _ = _scenario(exp, "default")
    moved, _ = _scenario(exp, "charger-moved")
    assert moved.world.charger == (20, 0, 0) and moved.world.size_cells[0] >= 21
    assert cfg.world.size_cells == moved.world.size_cells and cfg.world.charger != (20, 0, 0)
    preset, _ = _scenario(exp, "preset-world")
    assert preset.world == load_scenario("sparse-charging").world
    assert preset.goals == load_scenario("sparse-charging").goals


def test_the_paper_charger_moved_is_on_a_feasible_route_and_needs_the_charger_at_wmax():
    """sparse.yaml's derivation: at W_max no flight without a charger finds both goals,
    one through either charger does; goal 1 alone fits one battery at every wind."""
    from windscout.planners.optimum import optimum_or_reason
    from windscout.world.model import SurveyModel

    exp = load_experiment("sparse")
    cfg, _ = _scenario(exp, "default")
    moved, _ = _scenario(exp, "charger-moved")
    none = cfg.model_copy(update={"world": cfg.world.model_copy(update={"charger": None})})
    assert optimum_or_reason(SurveyModel(none), 1.0)[0] is None
    for c in (cfg, moved):
        opt, why = optimum_or_reason(SurveyModel(c), 1.0)
        assert opt is not None and opt.rollout.recharges >= 1, why


def test_the_claims_table_is_the_papers_claims_with_a_headline_each():
    assert len({c.id for c in CLAIMS}) == len(CLAIMS)
    section4 = [c for c in CLAIMS if c.section.split(".")[0] == "4"]
    assert len(section4) >= 24
    for c in CLAIMS:
        assert c.quote and c.threshold_from in THRESHOLD_FROM and c.headline


def _paper_text() -> str | None:
    """The paper's text, if this machine has it (WINDSCOUT_PAPER, or ../shared)."""
    beside = Path(__file__).resolve().parents[2] / "shared/paper/000_0e6df834683169ff.txt"
    for candidate in (os.environ.get("WINDSCOUT_PAPER"), str(beside)):
        if candidate and Path(candidate).is_file():
            return Path(candidate).read_text()
    return None


def test_every_quote_is_verbatim_in_the_paper_and_section_4_quotes_are_in_section_4():
    text = _paper_text()
    if text is None:
        pytest.skip("the paper's text is not on this machine (set WINDSCOUT_PAPER)")

    def norm(s: str) -> str:
        return re.sub(r"\s+", " ", s)

    start = text.index("\\section{Evaluation and Results}")
    section4 = norm(text[start:text.index("\\section{Conclusion}")])
    for c in CLAIMS:
        assert norm(c.quote) in norm(text), c.id
        if c.section.split(".")[0] == "4":
            assert norm(c.quote) in section4, c.id


def test_rows_name_their_claim_and_a_headline_tests_its_claims_words():
    good = row("4.4:two-fold", "4.4-objects-q-w0.5", "x", Interval(3.0, 2.5, 3.5, 20))
    assert good.paper_claim == "4.4:two-fold" and good.threshold_from == "paper"
    assert good.test == BY_ID["4.4:two-fold"].test and good.verdict == HOLDS
    with pytest.raises(ValueError, match="threshold_from"):  # its own test, no source
        row("4.4:two-fold", "sub", "x", Interval(3.0, 2.5, 3.5, 20), test=gt(3))
    bad = row("4.4:two-fold", "4.4-objects-q-w0.5", "x", Interval(3.0, 2.5, 3.5, 20),
              test=gt(3), threshold_from="windscout")
    with pytest.raises(ValueError, match="headline"):
        check_rows([bad])
    stray = row("4.4:two-fold", "z", "x", None)
    stray.paper_claim = "4.9:nowhere"
    with pytest.raises(ValueError, match="not in the claims table"):
        check_rows([stray])
    tallied = {t.claim.id: t for t in tally([good])}
    assert tallied["4.4:two-fold"].verdict == HOLDS
    assert tallied["4.1:sweep-29-steps"].verdict == NOT_MEASURED


def test_spread_difference_of_a_doubled_spread():
    rng = np.random.default_rng(3)
    a = rng.normal(0, 1, 40)
    iv = spread_difference(2 * a, a)
    assert iv.value == pytest.approx(a.std(ddof=1))
    assert iv.low < iv.value < iv.high and iv.low > 0
    assert spread_difference(a, a).value == 0.0


def test_a_goal_counts_on_the_first_battery_only_if_labelled_before_the_recharge():
    from windscout.experiments.analyses.sparse import goal_on_first_battery
    from windscout.world.rollout import Rollout

    flight = Rollout("rl", 0.0, 0, labels_m=[[10.0, 10.0], [100.0, 0.0]],
                     detected_one_battery=1)
    assert goal_on_first_battery(flight, np.array([11.0, 10.0]), 5.0)
    assert not goal_on_first_battery(flight, np.array([100.0, 0.0]), 5.0)  # after recharge
    assert not goal_on_first_battery(flight, np.array([50.0, 50.0]), 5.0)  # never found


def _untrained(scenario: str):
    from windscout.agents.tabular import TabularAgent
    from windscout.config import load_scenario
    from windscout.world.model import SurveyModel

    cfg = load_scenario(scenario)
    model = SurveyModel(cfg)
    agent = TabularAgent.create(model.next_cell, "q", alpha=0.5, gamma=1.0, battery_bins=1,
                                leaving_q_init=cfg.reward.leaving_q_init)
    return agent, cfg


def test_greedy_ties_break_at_random_from_a_seed_and_to_the_lowest_index_by_default():
    from windscout.agents.evaluate import evaluate
    from windscout.world.grid import ACTION_DELTAS

    agent, cfg = _untrained("planar-5x5")  # every inside action equal: ties everywhere
    first = evaluate(agent, cfg, 0.0, live=False)
    # the lowest index: east until the edge (east leaves: -100), then the next lowest
    assert first.path[:5] == [0, 1, 2, 3, 4]
    again = evaluate(agent, cfg, 0.0, live=False, ties="first")
    assert again.as_dict() == first.as_dict()
    a = evaluate(agent, cfg, 0.0, live=False, ties="random", tie_seed=5)
    b = evaluate(agent, cfg, 0.0, live=False, ties="random", tie_seed=5)
    c = evaluate(agent, cfg, 0.0, live=False, ties="random", tie_seed=6)
    assert a.as_dict() == b.as_dict()  # the same seed, the same flight
    assert a.path != first.path and a.path != c.path
    assert len(ACTION_DELTAS) >= agent.n_actions


def test_evaluate_refuses_an_unknown_tie_rule_in_one_line(tmp_path):
    from tests.cli_run import cli

    result = cli("evaluate", str(tmp_path / "nothing"), "--ties", "sideways")
    assert result.returncode == 2
    assert result.stderr.startswith("error: ties 'sideways': allowed are first, random")
    assert result.stderr.count("\n") == 1


def test_the_claims_file_reads_every_test_and_refuses_a_bad_one():
    from windscout.experiments.claims import load_claims, parse_test
    from windscout.experiments.stats import DESIGN, approx, le

    assert parse_test("design") == DESIGN and parse_test("le 5") == le(5)
    assert parse_test("approx 1 1.05") == approx(1, 1.05) and parse_test("approx 29").factor == 1.5
    with pytest.raises(ValueError, match="give design"):
        parse_test("about 4")
    header = "id,section,paper,test,threshold_from,headline,quote,note\n"
    good = "a,4.1,1,gt 0,paper,r,\"quote, with a comma\",\n"
    assert load_claims(header + good)[0].quote == "quote, with a comma"
    with pytest.raises(ValueError, match="unique"):
        load_claims(header + good + good)
    with pytest.raises(ValueError, match="threshold_from"):
        load_claims(header + good.replace(",paper,", ",ours,"))
