"""The cost of one experiment cell, per shipped experiment: what a reproduction's budget is
made of.

    python benchmarks/bench_cell.py [--quick] [--json]

After one warm-up cell (the numba kernels load from their disk cache once per process), for
each shipped experiment (experiments/*.yaml) its first cell (first variant, algorithm,
wind and seed; full episodes unless --quick) is run the way the runner runs it
(`experiments.cells.run_cell`): build the world's tables, train (compiled engine), fly the
greedy plan and the sweep with live perception. Columns: the seconds in the table build
(cost tables, each layout's perception table, the kernel load), in the learner, in the rest
(the flights and the records), the total, and the cell count of the experiment, so that
cells × seconds is the experiment's serial budget. The reference beside each figure is the
same cell's learner alone, from `train`'s own clock. With --json the last line is a JSON
object {"rows": [...]}.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

import windscout.agents.training as training  # noqa: E402
from windscout.experiments.cells import run_cell  # noqa: E402
from windscout.experiments.spec import load_experiment, shipped_experiments  # noqa: E402


def cell_cost(name: str, quick: bool) -> dict:
    exp = load_experiment(name)
    cells = exp.cells(quick=quick)
    cell = cells[0]
    results = []
    train = training.train

    def timed_train(*args, **kwargs):  # the learner's and the table build's own clocks
        result = train(*args, **kwargs)
        results.append(result)
        return result

    import windscout.experiments.cells as cells_module

    cells_module.train = timed_train
    try:
        t0 = time.perf_counter()
        run_cell(cell.as_dict())
        total = time.perf_counter() - t0
    finally:
        cells_module.train = train
    r = results[-1]
    return {"experiment": name, "cell": cell.label, "cells": len(cells),
            "episodes": int(cell.episodes), "steps": int(r.steps), "build_s": r.build_s,
            "learn_s": r.learn_s, "rest_s": total - r.build_s - r.learn_s, "total_s": total,
            "budget_s": total * len(cells)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="the quick reproduction's cells")
    parser.add_argument("--json", action="store_true", help="print a JSON last line")
    args = parser.parse_args()
    names = shipped_experiments()
    t0 = time.perf_counter()
    cell_cost(names[0], quick=True)  # loads the numba kernels from their cache, once
    print(f"warm-up (numba kernels loaded, one quick cell): {time.perf_counter() - t0:.1f} s")
    rows = [cell_cost(name, args.quick) for name in names]
    print(f"{'experiment':<16} {'episodes':>8} {'tables s':>8} {'learner s':>9} "
          f"{'rest s':>7} {'cell s':>7} {'cells':>5} {'serial s':>9}  first cell")
    for r in rows:
        print(f"{r['experiment']:<16} {r['episodes']:>8} {r['build_s']:>8.2f} "
              f"{r['learn_s']:>9.2f} {r['rest_s']:>7.2f} {r['total_s']:>7.2f} "
              f"{r['cells']:>5} {r['budget_s']:>9.1f}  {r['cell']}")
    if args.json:
        print(json.dumps({"quick": args.quick, "rows": rows}))


if __name__ == "__main__":
    main()
