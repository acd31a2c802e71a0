"""Wall time of `windscout reproduce` on this machine: quick and full, local and Ray backends.

    .venv/bin/python benchmarks/bench_reproduce.py [--quick-only] [--backends local,ray]
                                                   [--memory] [--json]

Each run starts from an empty results folder (nothing to resume), so the figure is the whole
pipeline: every cell trained and evaluated, every figure drawn, the report written. It then
runs again over the finished folder ("rerun"): no cell trained or flown, the report drawn
from what the cells saved. Beside each time: the 1-minute load average at its end (the
machine is shared; a time measured at load 4 on 2 cores is not the quiet figure).

With --memory it also runs the full reproduction once as a child process (`windscout
reproduce --out EMPTY`, the local backend and its worker pool) and samples the memory of it
and every descendant every 50 ms (`memory.run_sampled`): the process tree's peak total PSS
(shared library pages divided among the processes that map them: the RAM the run holds;
issue 26's bound is 1 GB) and each process's peak RSS.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from memory import run_sampled
from windscout.experiments.reproduce import reproduce

PSS_BOUND_MB = 1024.0  # issue 26: the full reproduction's process tree holds at most 1 GB


def _time(quick: bool, backend: str) -> list[tuple[float, str, float]]:
    """(wall s, note, load average) of a fresh run and of a rerun over its results."""
    folder = Path(tempfile.mkdtemp(prefix="windscout-bench-"))
    out = []
    try:
        for _ in ("fresh", "rerun"):
            start = time.perf_counter()
            md, _, reports, _ = reproduce(folder, quick=quick, backend=backend)
            wall = time.perf_counter() - start
            failed = sum(len(r.failed) for r in reports.values())
            ran = sum(len(r.ran) for r in reports.values())
            text = md.read_text()
            tally = next(ln for ln in text.splitlines() if " claims of the paper: " in ln)
            rows = next(ln for ln in text.splitlines() if " rows: " in ln)
            load = os.getloadavg()[0]
            out.append((wall, f"{tally.split(':')[0]}, {rows.split(':')[0]}, {ran} cells run, "
                              f"{failed} failed, load average {load:.1f}", load))
        return out
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def full_memory() -> dict:
    """The full reproduction run once in a child process from an empty folder: wall, exit
    code, the tree's peak total PSS and the biggest processes' peak RSS (`memory.TreeMemory`)."""
    folder = Path(tempfile.mkdtemp(prefix="windscout-bench-mem-"))
    try:
        tree = run_sampled([sys.executable, "-m", "windscout", "reproduce", "--out",
                            str(folder / "r")], stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE)
        if tree.returncode != 0:
            raise SystemExit(f"windscout reproduce failed (exit {tree.returncode})")
        return tree.as_dict() | {"load": os.getloadavg()[0]}
    finally:
        shutil.rmtree(folder, ignore_errors=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick-only", action="store_true", help="skip the full reproduction")
    parser.add_argument("--backends", default="local,ray", help="comma-separated backends")
    parser.add_argument("--memory", action="store_true",
                        help="also run the full reproduction once with its memory sampled")
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    results = {}
    for backend in args.backends.split(","):
        for quick in (True,) if args.quick_only else (True, False):
            for run, (wall, note, load) in zip(("", "_rerun"), _time(quick, backend)):
                results[f"{'quick' if quick else 'full'}_{backend}{run}_s"] = wall
                results[f"{'quick' if quick else 'full'}_{backend}{run}_load"] = load
                print(f"reproduce {'--quick' if quick else '(full)':8} backend {backend:5}"
                      f"{' rerun' if run else '      '}: {wall:7.1f} s  ({note})")
    if args.memory:
        mem = full_memory()
        results["full_memory"] = mem
        print(f"reproduce (full), memory sampled: {mem['wall_s']:7.1f} s, "
              f"{mem['processes']} processes, tree peak PSS {mem['peak_tree_pss_mb']:.0f} MB "
              f"(bound {PSS_BOUND_MB:.0f} MB: "
              f"{'met' if mem['peak_tree_pss_mb'] <= PSS_BOUND_MB else 'NOT met'}), "
              f"load average {mem['load']:.1f}")
        for b in mem["biggest"]:
            print(f"  peak RSS {b['peak_rss_mb']:6.0f} MB  {b['command']}")
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
