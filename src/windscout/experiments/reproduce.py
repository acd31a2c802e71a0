"""`windscout reproduce`: every experiment of the paper's section 4, then the report."""

from __future__ import annotations

import platform
import time
from collections.abc import Callable
from pathlib import Path

from windscout.experiments.paper import analyse
from windscout.experiments.report import Section, write_report
from windscout.experiments.runner import (
    RunReport,
    default_workers,
    new_pool,
    run_experiment,
    start_ray,
)
from windscout.experiments.spec import load_experiment
from windscout.experiments.store import ResultStore

PAPER_EXPERIMENTS = ("planar", "sparse", "altitude-paths", "altitude", "exploration")


def reproduce(out: str | Path, *, quick: bool = False, backend: str = "local",
              workers: int | None = None, address: str | None = None,
              experiments: tuple[str, ...] = PAPER_EXPERIMENTS,
              progress: Callable[[str, int, int], None] | None = None,
              ) -> tuple[Path, Path, dict[str, RunReport], float]:
    """Run (or resume) the paper's experiments into `out` and write report.md / report.html.
    Over finished cells this trains and flies nothing: the figures read what the cells saved.

    Returns the two report paths, what each experiment ran, and the wall time (s)."""
    out = Path(out)
    specs = [load_experiment(name) for name in experiments]  # all validated before any work
    start = time.perf_counter()
    sections: list[Section] = []
    reports: dict[str, RunReport] = {}
    workers = workers or default_workers()
    started_ray = backend == "ray" and start_ray(workers, address)  # one session for all
    pool = new_pool(workers) if backend == "local" and workers > 1 else None  # shared, warm
    try:
        for exp in specs:
            table, report = run_experiment(exp, out / "results", quick=quick, backend=backend,
                                           workers=workers, address=address,
                                           progress=progress, pool=pool)
            reports[exp.name] = report
            section = analyse(exp, table, ResultStore.of(exp, out / "results"), out / "figures")
            if report.failed:
                section.text += "\n\nFailed cells: " + "; ".join(
                    f"{k}: {v}" for k, v in report.failed.items())
            sections.append(section)
    finally:
        if pool is not None:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the queued cells never start
        if started_ray:
            import ray

            ray.shutdown()
    wall = time.perf_counter() - start
    header = (f"{'Quick' if quick else 'Full'} reproduction of Niaraki, Roghair & Jannesari, "
              f"*Visual Exploration and Energy-aware Path Planning via Reinforcement Learning*, "
              f"section 4. Backend {backend}; {wall:.0f} s on {platform.node() or 'this machine'}"
              f" ({platform.processor() or platform.machine()}). Seeds per cell and episodes "
              f"are in each experiment file (`src/windscout/experiments/*.yaml`); 95 % "
              f"confidence intervals are Student-t over seeds.")
    md, html = write_report(out, sections, header)
    return md, html, reports, wall
