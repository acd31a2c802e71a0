"""The grid world's learning and planning commands: train, evaluate, coverage, compare and
optimum (registered by `windscout.cli.root`).

    windscout train planar-5x5 --algo q --episodes 5000 --out runs/q      two-phase, all winds
    windscout train planar-5x5 --algo sarsa --wind 1 --out runs/s1        one wind level
    windscout train planar-5x5 --out runs/q --resume                      continue a stopped run
    windscout evaluate runs/q                                             greedy flights, each wind
    windscout coverage planar-5x5 --wind 1                                the sweep, best axis
    windscout coverage planar-5x5 --planner greedy                        the greedy baseline
    windscout compare planar-5x5 --wind -1 --json cmp.json                RL against the sweep
    windscout optimum planar-5x5                         the exact optimum at the five winds
    windscout optimum planar-5x5 --wind 1 --json f.json  one wind, the flight as JSON
    windscout optimum exploration-630 --ceiling          most goals on one battery (CP-SAT)

`optimum` is here because it is the clairvoyant reference every other table of this group
prints beside its flights (the "gap %" column), and it writes the same rollout document.
Above the exact search's state cap the optimum is CP-SAT's (solver "cp-sat", not proven,
with a lower bound of the grid problem; `planners.cpsat`). `--ceiling` reports the most
goals one battery can find (a clairvoyant flight) with its bound; its `--json` records carry
`planners.cpsat.CEILING_KEYS` instead.

`--json` writes `rollouts_document` (`world.rollout`) from every command; optimum's records
also carry the optimum's `proven`, `lower_bound`, `solver` and `seconds`
(`planners.optimum.EXTRA_KEYS`: pop them before `Rollout.from_dict`). Bad input raises
`WindscoutError`, which the CLI's main prints as one line (exit code 2).
"""

import json
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import typer
from rich.table import Table

from windscout.agents.fields import ALGORITHMS, CHOICES, TIES, default_of, option_help
from windscout.cli.common import (
    JsonOption,
    ScenarioArg,
    SetOption,
    WindOption,
    agent_file,
    check_wind,
    choices,
    console,
    optima_at,
    progress_bar,
    rollout_table,
    run_identity,
    scenario_from_cli,
)
from windscout.errors import ConfigError
from windscout.planners.names import AXIS_CHOICES
from windscout.planners.names import PLANNERS as BASELINES

if TYPE_CHECKING:
    from windscout.config import ScenarioConfig

# compare's own default, on purpose not `train`'s: its agent flies one wind and one layout
# and should have converged there
COMPARE_EPISODES = 3000

PlannerOption = Annotated[str | None, typer.Option(
    metavar=choices(BASELINES),
    help="Baseline: sweep (every cell centre of a layer), lawnmower (lines spaced by the "
    "camera footprint and --overlap) or greedy (the cheapest unseen cell next). Default: "
    "sweep, or lawnmower when --overlap is given.")]
AxisOption = Annotated[str, typer.Option(
    metavar=choices(AXIS_CHOICES),
    help="Sweep/lawnmower lines along x, y, or best: the axis the energy model says is "
    "cheaper for this wind.")]
LayerOption = Annotated[int, typer.Option(help="Altitude layer of the sweep/lawnmower.")]
OverlapOption = Annotated[float | None, typer.Option(
    help="Lawnmower: side overlap in [0, 1) (the paper's 0.4-0.8) sets the line spacing "
    "from the camera footprint (default 0.6 with --planner lawnmower).")]


_SETTING_CHOICES = {"algo": ALGORITHMS, **CHOICES}


def _setting(name: str) -> Any:
    """A `train` option whose help is the `TrainSettings` field's description and default
    (the option itself defaults to None: not given); options with a set of values list
    them."""
    metavar = choices(_SETTING_CHOICES[name]) if name in _SETTING_CHOICES else None
    return typer.Option(help=option_help(name), metavar=metavar)


def _check_outputs(json_: Path | None, png: Path | None) -> None:
    """Refuse, before any work, a --json or --png path that could not be written at the
    end (a folder, a file where its folder would go: `files.check_output`)."""
    from windscout.files import check_output

    for option, path in (("--json", json_), ("--png", png)):
        if path is not None:
            check_output(path, option)


def _baselines(cfg: "ScenarioConfig", winds: list[float], layout: int, planner: str | None,
               axis: str, layer: int, overlap: float | None, live: bool = True) -> list:
    """The baseline `planner` flown at each wind (`planners.baselines.Baseline`: the flight,
    its choices and their label). Without a planner: the sweep, or the lawnmower when an
    overlap is given."""
    from windscout.planners.baselines import fly_baseline
    from windscout.world.model import SurveyModel

    planner = planner if planner is not None else ("sweep" if overlap is None else "lawnmower")
    model = SurveyModel(cfg)
    return [fly_baseline(model.tables(w, layout, live=live), planner, axis, layer, overlap)
            for w in winds]


def _write_rollouts(path: Path, rollouts: list, cfg: "ScenarioConfig", wind: float | None,
                    layout: int, agent: Path | None = None, baselines: list | None = None,
                    optima: dict[float, Any] | None = None, with_optima: bool = True) -> None:
    """The flights as `rollouts_document`: the same keys from every command (null where a
    command has no agent; `wind` null: each record's own wind_level). `baselines` lists the
    choices of each baseline flight and `optimum` each optimum's proof (`rollout`: its index
    in `rollouts`; none without `with_optima`, the optima only giving the gaps); `gap_pct`
    has one entry per flight: energy above the optimum at its wind (null: no optimum, or not
    every goal found)."""
    from windscout.files import json_safe, write_text
    from windscout.planners.optimum import gap_pct
    from windscout.world.rollout import rollouts_document

    optima = optima or {}
    solved = [o for o in optima.values() if o is not None] if with_optima else []
    flights = list(rollouts) + [b.rollout for b in baselines or []] + [o.rollout for o in solved]
    choices = [{"rollout": len(rollouts) + n, **b.choices} for n, b in enumerate(baselines or [])]
    first = len(flights) - len(solved)
    proofs = [{"rollout": first + n, "proven": o.proven, "lower_bound": o.lower_bound,
               "solver": o.solver, "seconds": o.seconds} for n, o in enumerate(solved)]
    gaps = [gap_pct(r, optima.get(float(r.wind_level))) for r in flights]
    doc = rollouts_document(flights, scenario=cfg.name, wind=wind, layout=layout,
                            agent=None if agent is None else str(agent), baselines=choices,
                            optimum=proofs, gap_pct=gaps)
    write_text(path, json.dumps(json_safe(doc), indent=2) + "\n")
    console.print(f"wrote {path}")


def _beside(rl: list, baselines: list, rl_label: str,
            optima: dict[float, Any] | None = None) -> list[tuple[Any, str]]:
    """Table rows wind by wind: each RL flight, the baseline flown at its wind, and the
    optimum there (with its proof)."""
    rows: list[tuple[Any, str]] = []
    for n, r in enumerate(rl):
        rows.append((r, rl_label))
        if n < len(baselines):
            rows.append((baselines[n].rollout, baselines[n].label))
        opt = (optima or {}).get(float(r.wind_level))
        if opt is not None:
            proof = "proven" if opt.proven else f"not proven, bound {opt.lower_bound:.1f} %"
            rows.append((opt.rollout, f"{opt.solver}, {proof}, {opt.seconds:.2f} s"))
    return rows


def _train_settings(out: Path, resume: bool, given: dict[str, Any]):
    """TrainSettings from the options given, the checkpoint in `out` (on --resume) for the
    ones not given, and the defaults for the rest."""
    from windscout.agents.io import load_agent
    from windscout.agents.settings import TrainSettings
    from windscout.agents.training import AGENT_FILE

    base: dict[str, Any] = {}
    if resume and (out / AGENT_FILE).exists():
        base.update(TrainSettings.from_dict(load_agent(out / AGENT_FILE).settings).result_keys())
    base.update({k: v for k, v in given.items() if v is not None})
    return TrainSettings(**base)


def train_cmd(
    scenario: ScenarioArg,
    algo: Annotated[str | None, _setting("algo")] = None,
    episodes: Annotated[int | None, _setting("episodes")] = None,
    wind: Annotated[float | None, _setting("wind")] = None,
    seed: Annotated[int | None, _setting("seed")] = None,
    layout: Annotated[int | None, _setting("layout")] = None,
    out: Annotated[Path, typer.Option(help="Folder for episodes.parquet, agent.npz and "
                                      "learning_curve.png.")] = Path("runs/train"),
    engine: Annotated[str | None, _setting("engine")] = None,
    checkpoint_s: Annotated[float | None, _setting("checkpoint_s")] = None,
    resume: Annotated[bool, typer.Option(help="Continue the run stopped in --out (its "
                                        "settings, unless given again).")] = False,
    schedule: Annotated[str | None, _setting("schedule")] = None,
    epsilon: Annotated[float | None, _setting("epsilon")] = None,
    epsilon_init: Annotated[float | None, _setting("epsilon_init")] = None,
    phase1_share: Annotated[float | None, _setting("phase1_share")] = None,
    alpha: Annotated[float | None, _setting("alpha")] = None,
    gamma: Annotated[float | None, _setting("gamma")] = None,
    battery_bins: Annotated[int | None, _setting("battery_bins")] = None,
    q_init: Annotated[float | None, _setting("q_init")] = None,
    state: Annotated[str | None, _setting("state")] = None,
    restarts: Annotated[int | None, _setting("restarts")] = None,
    checkpoint_every: Annotated[int | None, _setting("checkpoint_every")] = None,
    set_: SetOption = None,
) -> None:
    """Train a tabular planner (Q-learning, SARSA, Expected SARSA, Double Q).

    Without --wind, the paper's two-phase training: constant epsilon per wind level, then all
    winds with the episodic epsilon, which starts at 1 (see --epsilon-init). Shows a progress
    bar; writes episodes.parquet (one row per episode), agent.npz (the Q-table, which
    evaluate, fly and plan read) and learning_curve.png into --out, checkpointing as it goes:
    --resume continues a stopped run.

    \b
    Example:
        windscout train planar-5x5 --episodes 2000 --out runs/q
    """
    from windscout.agents.training import check_trainable
    from windscout.config import check_layout

    check_wind(wind)
    cfg = scenario_from_cli(scenario, set_)
    settings = _train_settings(out, resume, {
        "algo": algo, "episodes": episodes, "wind": wind, "seed": seed, "layout": layout,
        "engine": engine,
        "schedule": schedule, "epsilon": epsilon, "epsilon_init": epsilon_init,
        "phase1_share": phase1_share, "alpha": alpha, "gamma": gamma,
        "battery_bins": battery_bins, "q_init": q_init, "state": state, "restarts": restarts,
        "checkpoint_every": checkpoint_every, "checkpoint_s": checkpoint_s})
    check_trainable(cfg, settings)  # before any output
    if settings.layout is not None:
        check_layout(cfg, settings.layout)
    with _train_lock(out, scenario, cfg, settings, resume):
        _train_with_bar(cfg, settings, out, resume)


def _train_lock(out: Path, scenario: str, cfg: "ScenarioConfig", settings, resume: bool):
    """The lock of the run folder `out`, checked before any work: refuse a second run into
    it, a run over a finished or other run without --resume, and a --resume of a folder
    that another run (another scenario or settings) wrote last."""
    from windscout.agents.training import AGENT_FILE, check_resume
    from windscout.config import scenario_to_yaml
    from windscout.files import out_lock

    identity = run_identity("train", scenario_to_yaml(cfg), settings.result_keys())

    def check(previous: dict | None) -> None:
        check_resume(out, resume, AGENT_FILE, f"restart-0/{AGENT_FILE}")
        if (resume and previous and previous.get("run") not in (None, identity)
                and _holds(out / AGENT_FILE, identity)):
            # the checkpoint is this run's but another run wrote here last: a mixed folder
            # (a checkpoint of another run is refused by train itself, saying what differs)
            raise ConfigError(f"{out} was last written by `{previous.get('command')}`, "
                              "another run (its scenario, --set options or settings differ), "
                              "so its files may be mixed; start again in a new --out")

    return out_lock(out, f"train {scenario}", identity, check=check)


def _holds(path: Path, identity: str) -> bool:
    """Whether the checkpoint `path` (if any) is of the run `identity`."""
    from windscout.agents.io import load_agent
    from windscout.agents.settings import TrainSettings
    from windscout.config import scenario_to_yaml

    if not path.is_file():
        return False
    saved = load_agent(path)
    return identity == run_identity("train", scenario_to_yaml(saved.cfg),
                                    TrainSettings.from_dict(saved.settings).result_keys())


def _train_bar(cfg: "ScenarioConfig", settings, out: Path, resume: bool):
    """`agents.training.train` into `out` with a progress bar of its episodes."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from windscout.agents.training import train

    with Progress(
        TextColumn("[bold]episode {task.completed:>6.0f}/{task.total:.0f}"), BarColumn(),
        TextColumn("return {task.fields[ret]:>+8.1f}"), TextColumn("ε {task.fields[eps]:.3f}"),
        TextColumn("found {task.fields[found]}"), TimeElapsedColumn(), console=console,
    ) as bar:
        task = bar.add_task("train", total=settings.episodes * settings.restarts, ret=0.0,
                            eps=1.0, found="-")

        def progress(done: int, total: int, last: dict) -> None:
            bar.update(task, completed=done, ret=float(last["return"]),
                       eps=float(last["epsilon"]), found=f"{last['detected']}/{last['goals']}")

        return train(cfg, settings, out, resume=resume, progress=progress)


def _train_with_bar(cfg: "ScenarioConfig", settings, out: Path, resume: bool) -> None:
    from windscout.agents.training import CURVE_FILE
    from windscout.text import counted
    from windscout.viz import write_learning_curve

    winds = "all winds" if settings.wind is None else f"wind {settings.wind:+g}"
    console.print(f"training {settings.algo} on {cfg.name} ({winds}, {settings.schedule}, "
                  f"seed {settings.seed}, {settings.engine} engine) into {out}")
    result = _train_bar(cfg, settings, out, resume)
    write_learning_curve(out / CURVE_FILE, result.records, f"{cfg.name}: {settings.algo}")
    rec = result.records
    tail = rec.tail(max(1, len(rec) // 10))
    if result.steps:
        console.print(f"{counted(result.steps, 'step')} in {result.learn_s:.2f} s "
                      f"({result.steps / max(result.learn_s, 1e-9):,.0f} steps/s); world tables "
                      f"and kernel ready in {result.build_s:.2f} s")
    if len(rec):
        console.print(f"last {counted(len(tail), 'episode')}: mean return "
                      f"{tail['return'].mean():+.1f}, mean found "
                      f"{tail['detected'].mean():.2f}/{int(tail['goals'].max())}")
    for name in ("episodes.parquet", "agent.npz", "learning_curve.png"):
        console.print(f"wrote {out / name}")


def evaluate_cmd(
    run: Annotated[Path, typer.Argument(help="The --out folder of `windscout train` (or its "
                                        "agent.npz).")],
    wind: WindOption = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    live: Annotated[bool, typer.Option(help="Render and detect every frame (no cache).")]
    = True,
    baselines: Annotated[bool, typer.Option(
        help="Also fly the sweep along the cheaper axis and solve the exact optimum at each "
        "wind, as rows beside (with the gap to the optimum).")]
    = True,
    json_: JsonOption = None,
    ties: Annotated[str, typer.Option(
        metavar=choices(TIES),
        help="How equal action values are broken: first (the lowest action index, as plan "
        "and fly choose) or random (one of them at random from --tie-seed, as the "
        "reproduction's experiments evaluate).")] = "first",
    tie_seed: Annotated[int, typer.Option(help="Seed of the random tie-breaks (--ties "
                                          "random).")] = 0,
) -> None:
    """Fly a trained agent greedily, with the live camera and detector.

    At --wind, or at every wind level it was trained on; prints return, objects found (in all
    and on one battery), energy, steps, flight time, geolocation error and termination, and
    beside each wind the sweep along the axis cheaper for it and the exact optimum (the gap
    to it; --no-baselines leaves both out). With --json the agent's flights first, then the
    sweeps ("baselines": their choices) and the optima.

    The agent picks among the actions the mask allows. With world.mask_leaving false (the
    default, the paper's setting) a move that leaves the grid is allowed and ends the flight
    ("left_domain"; at a corner 8 moves are valid, 5 of them leaving); a scenario with
    world.mask_leaving: true (--set at train time) masks those moves.

    \b
    Example:
        windscout evaluate runs/q --wind 1
    """
    from windscout.agents.evaluate import check_ties, evaluate
    from windscout.agents.io import load_agent
    from windscout.agents.schedules import training_levels
    from windscout.config import check_layout, check_seed
    from windscout.text import counted

    check_wind(wind)
    check_ties(ties)
    check_seed(tie_seed, "--tie-seed")
    path = agent_file(run)
    saved = load_agent(path)
    check_layout(saved.cfg, layout)
    levels = [wind] if wind is not None else list(
        training_levels(saved.cfg, saved.settings.get("wind")))
    rollouts = [evaluate(saved.agent, saved.cfg, w, layout, live=live, ties=ties,
                         tie_seed=tie_seed) for w in levels]
    sweeps = _baselines(saved.cfg, levels, layout, "sweep", "best", 0, None, live) if (
        baselines) else []
    best = optima_at(saved.cfg, levels, layout)  # the gap % column, with or without the rows
    done = f"{saved.episodes_done}/{counted(saved.settings.get('episodes'), 'episode')}"
    if ties == "random":
        done += f", greedy ties at random (seed {tie_seed})"
    rows = _beside(rollouts, sweeps, "greedy on Q", best if baselines else None)
    console.print(rollout_table(f"{saved.agent.algo} on {saved.cfg.name}, layout {layout} "
                                f"({done})", rows, best))
    if json_ is not None:
        _write_rollouts(json_, rollouts, saved.cfg, wind, layout, agent=path, baselines=sweeps,
                        optima=best, with_optima=baselines)


def coverage_cmd(
    scenario: ScenarioArg,
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 1.0,
    planner: PlannerOption = None,
    axis: AxisOption = "best",
    layer: LayerOption = 0,
    overlap: OverlapOption = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    json_: JsonOption = None,
    png: Annotated[Path | None, typer.Option(help="Also draw the path as PNG.")] = None,
    set_: SetOption = None,
) -> None:
    """Fly a baseline: the complete-coverage sweep (boustrophedon), the lawnmower or greedy.

    The same rules as the planners (energy, battery, camera, detector; world.dynamics.step);
    it stops when the battery ends or every goal is found. The sweep and the lawnmower fly
    along --axis (default best: the axis of lower planned energy for this wind); the choices
    print beside the result, with the exact optimum, and go into the --json metadata
    ("baselines"); --png draws the path.

    \b
    Example:
        windscout coverage planar-5x5 --wind 1 --png runs/coverage.png
    """
    from windscout.config import check_layout
    from windscout.viz import write_paths_figure

    check_wind(wind)
    _check_outputs(json_, png)
    cfg = scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    [base] = _baselines(cfg, [wind], layout, planner, axis, layer, overlap)
    ro = base.rollout
    best = optima_at(cfg, [wind], layout)
    rows = [(ro, base.label)] + [(o.rollout, o.solver) for o in best.values() if o is not None]
    console.print(rollout_table(f"{ro.policy} on {cfg.name}, wind {wind:+g}, layout {layout}",
                                rows, best))
    if json_ is not None:
        _write_rollouts(json_, [], cfg, wind, layout, baselines=[base], optima=best)
    if png is not None:
        console.print(f"wrote {write_paths_figure(png, cfg, [ro], cfg.name)}")


def compare_cmd(
    scenario: ScenarioArg,
    wind: Annotated[float, typer.Option(help="Normalised wind level w/Wmax.")] = 1.0,
    agent: Annotated[Path | None, typer.Option(
        help="A trained run folder or agent file (.npz); without it, an agent is trained "
        "first at --wind on --layout.")] = None,
    json_: JsonOption = None,
    png: Annotated[Path | None, typer.Option(
        help="PNG of both paths (default: compare_w<W>.png in the agent folder).")] = None,
    out: Annotated[Path | None, typer.Option(
        help="Where to train when no --agent is given, reused if it holds that run. "
        "Default: a folder under runs/compare named by scenario, algo, wind, layout and "
        "seed.")] = None,
    algo: Annotated[str, typer.Option(metavar=choices(ALGORITHMS),
                                      help="Algorithm when training first.")]
    = default_of("algo"),
    episodes: Annotated[int, typer.Option(help="Episodes when training first.")]
    = COMPARE_EPISODES,
    seed: Annotated[int, typer.Option(help="Seed when training first.")]
    = default_of("seed"),
    layout: Annotated[int, typer.Option(help="Goal layout index (both planners).")] = 0,
    planner: PlannerOption = None,
    axis: AxisOption = "best",
    layer: LayerOption = 0,
    overlap: OverlapOption = None,
    set_: SetOption = None,
) -> None:
    """Compare the RL planner with a baseline on one layout and wind.

    The baseline is the sweep along the cheaper axis unless --planner says otherwise. Prints
    a table of objects found within one battery, energy, flight time and steps (the
    baseline's choices and the exact optimum beside them); writes a PNG of both paths over
    the map with the wind arrow, and with --json the flights (RL first) as {"rollouts":
    [...], "scenario", "wind", "layout", "agent", "baselines"}. Without --agent it trains one
    first (see --out).

    \b
    Example:
        windscout compare planar-5x5 --agent runs/q --wind 1
    """
    from windscout.agents.evaluate import evaluate
    from windscout.agents.io import load_agent
    from windscout.agents.settings import TrainSettings
    from windscout.agents.training import AGENT_FILE, check_trainable
    from windscout.config import check_layout, scenario_to_yaml
    from windscout.files import out_lock
    from windscout.text import counted

    check_wind(wind)
    _check_outputs(json_, png)
    cfg = scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    settings = None
    if agent is None:  # the training settings, refused before anything is flown or trained
        settings = TrainSettings(algo=algo, episodes=episodes, wind=wind, seed=seed,
                                 layout=layout)
        check_trainable(cfg, settings)
    # the baseline next: its choices (planner, axis, layer, overlap) are refused before any
    # agent is trained or loaded
    bases = _baselines(cfg, [wind], layout, planner, axis, layer, overlap)
    if settings is None:
        path = agent_file(agent)
        trained = load_agent(path).agent
    else:
        folder = out if out is not None else (
            Path("runs/compare") / f"{cfg.name}_{algo}_w{wind:+g}_layout{layout}_seed{seed}")
        path = folder / AGENT_FILE
        again = path.exists()
        console.print(f"{'loading' if again else 'training'} {algo} on {cfg.name} at wind "
                      f"{wind:+g} ({counted(episodes, 'episode')}) in {folder}")
        with out_lock(folder, f"compare {scenario}",
                      run_identity("train", scenario_to_yaml(cfg), settings.result_keys())):
            trained = _train_bar(cfg, settings, folder, again).agent
    rl = evaluate(trained, cfg, wind, layout)
    cov = bases[0].rollout
    best = optima_at(cfg, [wind], layout)
    console.print(rollout_table(f"RL vs {cov.policy} on {cfg.name}, wind {wind:+g}, layout "
                                f"{layout}", _beside([rl], bases, "greedy on Q", best), best))
    from windscout.viz import write_paths_figure  # matplotlib: not before the checks

    png = png if png is not None else path.parent / f"compare_w{wind:+g}.png"
    console.print(f"wrote {write_paths_figure(png, cfg, [rl, cov], cfg.name)}")
    if json_ is not None:
        _write_rollouts(json_, [rl], cfg, wind, layout, agent=path, baselines=bases,
                        optima=best)


def optimum_cmd(
    scenario: ScenarioArg,
    wind: WindOption = None,
    layout: Annotated[int, typer.Option(help="Goal layout index.")] = 0,
    time_limit: Annotated[float, typer.Option(
        "--time-limit", min=0.0, help="Seconds each wind level's search may take.")] = 60.0,
    json_: JsonOption = None,
    png: Annotated[Path | None, typer.Option(help="Also draw the plans as PNG.")] = None,
    ceiling: Annotated[bool, typer.Option(
        help="The most goals one battery can find instead (CP-SAT).")] = False,
    set_: SetOption = None,
) -> None:
    """The least battery energy that finds every goal, with the goals known.

    The clairvoyant reference the other commands' "gap %" is measured against, under the
    environment's rules, at --wind or at each of the five paper levels; every plan is
    replayed through the environment. Exact where the search fits its state cap, else
    CP-SAT's (not proven, with a lower bound); --ceiling reports the most goals one battery
    can find instead. Prints a table; --json and --png write the plans.

    \b
    Example:
        windscout optimum planar-5x5 --wind 1
    """
    from windscout.config import PAPER_WIND_LEVELS, check_layout, check_wind_level
    from windscout.files import json_safe, write_text
    from windscout.planners.optimum import solve_optimum
    from windscout.world.model import SurveyModel
    from windscout.world.rollout import rollouts_document

    if wind is not None:
        check_wind_level(wind)
    _check_outputs(json_, png)
    cfg = scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    model = SurveyModel(cfg)
    winds = PAPER_WIND_LEVELS if wind is None else (wind,)
    if ceiling:
        _ceiling(model, cfg.name, winds, layout, time_limit, json_)
        return
    found = _each_wind(winds, "optimum with known goals", lambda w: solve_optimum(
        model, w, layout, time_limit_s=time_limit))
    table = Table(title=f"optimum with known goals on {cfg.name}, layout {layout}")
    for col in ("wind", "energy %", "goals", "steps", "recharges", "proven", "bound %",
                "solver", "seconds"):
        table.add_column(col, justify="right")
    for o in found:
        ro = o.rollout
        table.add_row(f"{ro.wind_level:+g}", f"{ro.energy:.3f}", f"{ro.detected}/{ro.goals}",
                      str(ro.steps), str(ro.recharges), "yes" if o.proven else "no",
                      f"{o.lower_bound:.3f}", o.solver, f"{o.seconds:.2f}")
    console.print(table)
    for o in found:
        if o.relaxed_energy is not None:
            console.print(f"w {o.rollout.wind_level:+g}: without the pruning rule the optimum "
                          f"is {o.relaxed_energy:.3f} % (it flies a (cell, action) twice)")
        if o.note:
            console.print(f"w {o.rollout.wind_level:+g}: not proven: {o.note}")
    rollouts = [o.rollout for o in found]
    if json_ is not None:
        doc = rollouts_document(rollouts, scenario=cfg.name, layout=layout)
        doc["rollouts"] = [o.record() for o in found]
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        console.print(f"wrote {json_}")
    if png is not None:
        from windscout.viz import write_paths_figure

        console.print(f"wrote {write_paths_figure(png, cfg, rollouts, cfg.name)}")


def _each_wind(winds, what: str, solve) -> list:
    """`solve(w)` at each wind of `winds` (each a search of seconds) under a progress bar
    (`progress_bar`: what is solved at which wind, how many are done, the time so far), on
    screen before the first search starts."""
    found = []
    with progress_bar() as bar:
        task = bar.add_task(what, total=len(winds))
        for w in winds:
            bar.update(task, description=f"{what}: wind {w:+g}")
            bar.refresh()  # on screen now, not at the next tick
            found.append(solve(w))
            bar.advance(task)
    return found


def _ceiling(model, name: str, winds, layout: int, time_limit: float,
             json_: Path | None) -> None:
    from windscout.files import json_safe, write_text
    from windscout.world.rollout import rollouts_document

    def solve(w: float):
        from windscout.planners.cpsat import solve_ceiling  # OR-Tools: under the bar

        return solve_ceiling(model, w, layout, time_limit_s=time_limit)

    found = _each_wind(winds, "most goals on one battery", solve)
    table = Table(title=f"most goals on one battery on {name}, layout {layout} (goals known)")
    for col in ("wind", "goals found", "energy %", "proven", "bound", "solver", "seconds"):
        table.add_column(col, justify="right")
    for c in found:
        table.add_row(f"{c.rollout.wind_level:+g}", f"{c.found}/{c.goals}", f"{c.energy:.3f}",
                      "yes" if c.proven else "no", str(c.upper_bound), c.solver,
                      f"{c.seconds:.2f}")
    console.print(table)
    if json_ is not None:
        doc = rollouts_document([c.rollout for c in found], scenario=name, layout=layout)
        doc["rollouts"] = [c.record() for c in found]
        write_text(json_, json.dumps(json_safe(doc), indent=2) + "\n")
        console.print(f"wrote {json_}")


COMMANDS = {"train": train_cmd, "evaluate": evaluate_cmd, "coverage": coverage_cmd,
            "compare": compare_cmd, "optimum": optimum_cmd}


def register(app: typer.Typer) -> None:
    """Add this module's COMMANDS to the `windscout` app."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
