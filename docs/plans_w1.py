"""Draw docs/plans_w1.png: four plans on planar-5x5 at w/Wmax = +1, side by side.

    .venv/bin/python docs/plans_w1.py

The exact optimum, the sweep along the cheaper axis, the paper's planner (Q-learning on the
paper's state, 3000 episodes at this wind, seed 0) and Q-learning on the found-set state
(its defaults, seed 0); each panel's title gives its energy and gap to the optimum.
"""

from pathlib import Path

from windscout.agents.evaluate import evaluate
from windscout.agents.settings import TrainSettings
from windscout.agents.training import train
from windscout.config import load_scenario
from windscout.planners.baselines import fly_baseline
from windscout.planners.optimum import gap_pct, solve_optimum
from windscout.viz import write_paths_figure
from windscout.world.model import SurveyModel

WIND = 1.0
cfg = load_scenario("planar-5x5")
model = SurveyModel(cfg)
opt = solve_optimum(model, WIND)
sweep = fly_baseline(model.tables(WIND, 0), "sweep", "best").rollout
paper = evaluate(train(cfg, TrainSettings(episodes=3000, wind=WIND, seed=0)).agent, cfg, WIND)
found = evaluate(train(cfg, TrainSettings(state="found", wind=WIND, seed=0)).agent, cfg, WIND)
flights = []
for name, ro in (("optimum", opt.rollout), ("best sweep", sweep),
                 ("Q paper state", paper), ("Q found state", found)):
    gap = gap_pct(ro, opt)
    ro.policy = name + ("" if gap is None or name == "optimum" else f" (gap {gap:+.0f} %)")
    flights.append(ro)
out = write_paths_figure(Path(__file__).with_name("plans_w1.png"), cfg, flights,
                         "planar-5x5 at w/Wmax = +1: the same four balls, four plans")
print(out)
