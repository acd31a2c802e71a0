"""The live pipeline's speed (issue #11): moves per second through the three processes on the
`grid` backend, the shared-memory frame ring beside a plain `multiprocessing.Queue` of the
same frames, and the rotorpy backend's real-time factor.

    .venv/bin/python benchmarks/bench_fly.py [--moves N] [--flights N] [--frames N]
                                             [--rounds N] [--profile DIR] [--json]

Rows (each with its reference beside it, measured in the same run, and the ratio):
- pipeline moves/s: `FlightPipeline.fly_move` on planar-5x5, three segmentation frames per
  move through shared memory (the flight process renders them, the vision process detects
  them with the real detector, each frame as soon as it is in the ring), back and forth over
  a ball; beside it the same frames rendered and detected in one
  process (`MovePerception` live with `batch = False`: the renderer and the detector on every
  whole frame, no processes, no copies). Goal: >= 500 moves/s.
- planner flights moves/s: whole random-plan flights through `PipelineEnv` (the world model's
  step, the agent's choice, the pipeline), beside the same flights through `SurveyEnv` live.
- frames/s: segmentation frames (256x144x3) from one process to another through the ring
  (`FrameRing`, a pipe of slot numbers) beside pickled through a `multiprocessing.Queue`.
- rotorpy real-time factor: simulated seconds per wall second of one leg, when
  `windscout.flight.rotorpy_backend` imports ("not available" otherwise).

--profile DIR: the pipeline rows run under cProfile, one stats file per process in DIR
(planner.prof, flight.prof, vision.prof; `python -m pstats DIR/vision.prof`). The figures of
a profiled run are slower than the plain ones.

With --json the last line is a JSON object of the figures.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import sys
import time
from pathlib import Path

import numpy as np

try:
    import windscout  # noqa: F401
except ImportError:  # running from a checkout without an installed package
    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "src"))

from windscout.agents.evaluate import rollout
from windscout.config import load_scenario
from windscout.env.survey import SurveyEnv
from windscout.flight.log import FlightRecorder
from windscout.flight.pipeline import FlightPipeline, FrameRing
from windscout.flight.planner import PipelineEnv
from windscout.world import SurveyModel

SCENARIO = "planar-5x5"


def _moves_over_a_ball(model: SurveyModel) -> tuple[int, list[tuple[int, int]]]:
    """A start cell and a back-and-forth pair of moves whose frames see a ball."""
    grid = model.grid
    ball = model.perception(0).balls.positions_m[0]
    cell = int(np.argmin(np.linalg.norm(grid.centres_m[:, :2] - ball, axis=1)))
    east, west = 0, 4
    if grid.next_cell[cell, east] < 0:
        east, west = west, east
    return cell, [(cell, east), (int(grid.next_cell[cell, east]), west)]


def _cpu_s(pid: int) -> float:
    """CPU seconds (user + system) process `pid` has used (Linux /proc)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def pipeline_moves(cfg, moves: int, rounds: int, profile_dir: str | None = None
                   ) -> dict[str, float]:
    """Best of `rounds` interleaved rounds (a shared machine's load comes and goes)."""
    model = SurveyModel(cfg)
    start, pair = _moves_over_a_ball(model)
    perception = model.perception(0, cache=False)
    perception.batch = False  # every frame rendered and detected whole, as the pipeline does
    poses = [perception.poses(c, a) for c, a in pair]
    speed = cfg.uav.ground_speed_mps
    best, best_ref, seen = 0.0, 0.0, 0
    profile = None
    if profile_dir is not None:
        import cProfile

        Path(profile_dir).mkdir(parents=True, exist_ok=True)
        profile = cProfile.Profile()
    with FlightPipeline(cfg, "grid", profile_dir=profile_dir) as pipe:
        pipe.begin(0.0, 0, model.grid.centres_m[start])
        for n in range(20):  # warm-up: both processes' first frames
            pipe.fly_move(poses[n % 2], speed)
        if profile is not None:
            profile.enable()
        pids = [os.getpid(), *pipe.pids.values()]
        cpu = [0.0, 0.0, 0.0]  # planner, flight, vision: CPU seconds per move, best round
        for _ in range(rounds):
            before = [_cpu_s(p) for p in pids]
            started = time.perf_counter()
            for n in range(moves):
                seen += len(pipe.fly_move(poses[n % 2], speed).positions_m)
            rate = moves / (time.perf_counter() - started)
            if rate > best:
                best = rate
                cpu = [(_cpu_s(p) - b) / moves for p, b in zip(pids, before)]
            started = time.perf_counter()  # the same frames in one process
            for n in range(moves):
                perception.move(*pair[n % 2])
            best_ref = max(best_ref, moves / (time.perf_counter() - started))
        stale = pipe.stale
    if profile is not None:
        profile.disable()
        profile.dump_stats(str(Path(profile_dir) / "planner.prof"))
    assert seen > 0, "the benchmark's moves should see the ball"
    return {"pipeline_moves_per_s": best, "in_process_moves_per_s": best_ref,
            "planner_cpu_ms_per_move": cpu[0] * 1e3, "flight_cpu_ms_per_move": cpu[1] * 1e3,
            "vision_cpu_ms_per_move": cpu[2] * 1e3,
            "frames_per_move": float(cfg.camera.frames_per_move), "stale_replies": stale}


def planner_flights(cfg, flights: int, rounds: int) -> dict[str, float]:
    def policy(seed: int):
        rng = np.random.default_rng(seed)
        return lambda obs, info: int(rng.choice(np.flatnonzero(info["action_mask"])))

    def rate(env) -> tuple[float, int]:
        started = time.perf_counter()
        steps = sum(rollout(env, policy(n), winds[n % 5], 0).steps for n in range(flights))
        return steps / (time.perf_counter() - started), steps

    winds = (-1.0, -0.5, 0.0, 0.5, 1.0)
    best, best_ref = 0.0, 0.0
    reference = SurveyEnv(config=cfg, perception_cache=False)
    with FlightPipeline(cfg, "grid") as pipe:
        env = PipelineEnv(cfg, pipe, FlightRecorder())
        for w in winds:  # warm-up: every wind's tables on both sides
            rollout(env, policy(0), w, 0)
            rollout(reference, policy(0), w, 0)
        for _ in range(rounds):
            this, steps = rate(env)
            ref, ref_steps = rate(reference)
            assert ref_steps == steps  # the same flights
            best, best_ref = max(best, this), max(best_ref, ref)
    return {"planner_moves_per_s": best, "env_live_moves_per_s": best_ref}


def _ring_producer(spec, conn, frame: np.ndarray, count: int) -> None:
    ring = FrameRing(spec)
    for n in range(count):
        while n - int(ring.released[0]) >= spec.n_slots:
            time.sleep(0)
        ring.views[n % spec.n_slots]["segmentation"][...] = frame
        conn.send((n, n % spec.n_slots))
    conn.send(None)
    ring.close()


def _queue_producer(queue, frame: np.ndarray, count: int) -> None:
    for _ in range(count):
        queue.put(frame)
    queue.put(None)


def frame_throughput(cfg, count: int) -> dict[str, float]:
    ctx = mp.get_context("fork")
    frame = SurveyModel(cfg).renderer.segmentation(np.array([31.0, 31.0, 30.0]),
                                                   SurveyModel(cfg).perception(0).balls)
    ring = FrameRing.create(cfg, ("segmentation",), 8)
    try:
        reader, writer = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_ring_producer, args=(ring.spec, writer, frame, count))
        started = time.perf_counter()
        proc.start()
        total = 0
        while (msg := reader.recv()) is not None:
            n, slot = msg
            total += int(ring.views[slot]["segmentation"][0, 0, 0])  # the frame, read in place
            ring.released[0] = n + 1
        shm_s = time.perf_counter() - started
        proc.join()
    finally:
        ring.unlink()
        ring.close()
    queue = ctx.Queue(maxsize=8)
    proc = ctx.Process(target=_queue_producer, args=(queue, frame, count))
    started = time.perf_counter()
    proc.start()
    while (got := queue.get()) is not None:
        total += int(got[0, 0, 0])
    queue_s = time.perf_counter() - started
    proc.join()
    mb = frame.nbytes / 1e6
    return {"shm_frames_per_s": count / shm_s, "queue_frames_per_s": count / queue_s,
            "shm_mb_per_s": count * mb / shm_s, "queue_mb_per_s": count * mb / queue_s}


def rotorpy_rtf(cfg) -> dict[str, float] | None:
    try:
        import windscout.flight.rotorpy_backend  # noqa: F401
    except ImportError:
        return None
    from windscout.flight.backend import make_backend

    model = SurveyModel(cfg)
    start = model.grid.centres_m[model.grid.index(tuple(cfg.world.start))]
    dst = int(model.grid.next_cell[model.grid.index(tuple(cfg.world.start)), 0])
    points = model.perception(0).poses(model.grid.index(tuple(cfg.world.start)), 0)
    backend = make_backend("rotorpy", cfg, wind_level=1.0, layout=0)
    try:
        backend.take_off(start)
        started = time.perf_counter()
        captures = backend.fly_leg(points, cfg.uav.ground_speed_mps, ("segmentation",), 600.0)
        wall = time.perf_counter() - started
    finally:
        backend.close()
    sim = captures[-1].telemetry.time_s - 0.0
    assert dst >= 0
    return {"rotorpy_sim_s": sim, "rotorpy_wall_s": wall, "rotorpy_rtf": sim / wall}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--moves", type=int, default=2000, help="moves through the pipeline")
    parser.add_argument("--flights", type=int, default=40, help="random-plan flights")
    parser.add_argument("--frames", type=int, default=3000, help="frames for the ring/queue")
    parser.add_argument("--rounds", type=int, default=3, help="interleaved rounds; best kept")
    parser.add_argument("--profile", metavar="DIR", help="cProfile each process of the "
                        "pipeline rows into DIR (slower figures)")
    parser.add_argument("--json", action="store_true", help="print the figures as JSON last")
    args = parser.parse_args()
    cfg = load_scenario(SCENARIO)
    figures: dict[str, float | str | None] = {"cores": os.cpu_count(),
                                              "load_1min": os.getloadavg()[0]}
    figures.update(pipeline_moves(cfg, args.moves, args.rounds, args.profile))
    figures.update(planner_flights(cfg, args.flights, args.rounds))
    figures.update(frame_throughput(cfg, args.frames))
    rtf = rotorpy_rtf(cfg)
    figures.update(rtf if rtf is not None else {"rotorpy_rtf": None})
    f = figures
    print(f"bench_fly on {SCENARIO} ({f['cores']} cores, load {f['load_1min']:.1f})")
    print(f"{'figure':<44}{'this':>12}{'reference':>14}{'ratio':>9}")
    rows = [
        ("pipeline moves/s (3 seg frames, shm)", f["pipeline_moves_per_s"],
         "one process", f["in_process_moves_per_s"]),
        ("planner flights moves/s (PipelineEnv)", f["planner_moves_per_s"],
         "SurveyEnv live", f["env_live_moves_per_s"]),
        ("frames/s through shared memory", f["shm_frames_per_s"],
         "mp.Queue", f["queue_frames_per_s"]),
    ]
    for name, this, ref_name, ref in rows:
        print(f"{name:<44}{this:>12,.0f}{ref:>14,.0f}{this / ref:>9.2f}   ({ref_name})")
    busiest = max(f["planner_cpu_ms_per_move"], f["flight_cpu_ms_per_move"],
                  f["vision_cpu_ms_per_move"])
    print(f"  CPU per move: planner {f['planner_cpu_ms_per_move']:.2f} ms, flight "
          f"{f['flight_cpu_ms_per_move']:.2f} ms, vision {f['vision_cpu_ms_per_move']:.2f} ms "
          f"(clock ticks of 10 ms: a rough split; the busiest process alone allows "
          f"{1e3 / max(busiest, 1e-9):,.0f} moves/s)")
    met = "met" if f["pipeline_moves_per_s"] >= 500 else "NOT met"
    print(f"  pipeline goal >= 500 moves/s: {met}; shared memory "
          f"{f['shm_mb_per_s']:,.0f} MB/s, queue {f['queue_mb_per_s']:,.0f} MB/s")
    if rtf is None:
        print("rotorpy real-time factor: not available (windscout.flight.rotorpy_backend "
              "does not import)")
    else:
        print(f"rotorpy real-time factor: {rtf['rotorpy_rtf']:.2f} (one leg: "
              f"{rtf['rotorpy_sim_s']:.1f} s simulated in {rtf['rotorpy_wall_s']:.1f} s)")
    if args.json:
        print(json.dumps(figures))


if __name__ == "__main__":
    main()
