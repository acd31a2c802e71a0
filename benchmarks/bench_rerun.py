"""Wall time of `windscout reproduce` through the CLI over a results folder whose cells are
all finished (a re-run: nothing trains or flies, the figures are reused), full or quick.

    .venv/bin/python benchmarks/bench_rerun.py --out DIR [--quick] [--repeats 3] [--json]

DIR is kept between runs: building a finished full folder takes minutes (`reproduce --out
DIR` from nothing, timed here as "build" when DIR has no report yet), so it is built once and
re-used. Each timed run is a fresh `python -m windscout reproduce --out DIR` process (its
imports included, as a user waits for them); the first re-run after a change of the analyses'
code redraws the figures (their stamp, `experiments.figures.figures_stamp`) and is reported
apart as the warm-up. Beside the re-runs, in the same session: the reference, the start-up
of the same CLI (`python -m windscout --help`, its imports), and the 1-minute load average
(the machine is shared; a time measured at load 4 on 2 cores is not the quiet figure).
Target (issue 10, item 8): a full re-run in at most 5 s on a 2-core machine.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TARGET_S = 5.0


def _cli(*args: str) -> tuple[float, str]:
    """(wall s, stdout) of one `python -m windscout ...` process."""
    env = os.environ | {"PYTHONPATH": str(ROOT / "src")}
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "windscout", *args], capture_output=True,
                          text=True, env=env, check=False)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.stderr.write(proc.stderr[-2000:])
        raise SystemExit(f"windscout {' '.join(args)} failed (exit {proc.returncode})")
    return wall, proc.stdout


def _ran(stdout: str) -> int:
    """Cells the run trained ("planar: 0 cells run, 160 already done")."""
    return sum(int(n) for n in re.findall(r"(\d+) cells? run", stdout))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True,
                        help="results folder, built once if it has no report and kept")
    parser.add_argument("--quick", action="store_true", help="the quick reproduction")
    parser.add_argument("--repeats", type=int, default=3, help="timed re-runs")
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    args = parser.parse_args()
    run = ["reproduce", "--out", str(args.out), *(["--quick"] if args.quick else [])]
    kind = "quick" if args.quick else "full"
    results: dict[str, object] = {"kind": kind}
    if not (args.out / "report.md").is_file():
        wall, out = _cli(*run)
        results["build_s"] = wall
        print(f"build ({kind}, from nothing): {wall:7.1f} s  ({_ran(out)} cells run)")
    wall, out = _cli(*run)
    results["warmup_s"] = wall
    print(f"warm-up re-run               : {wall:7.1f} s  ({_ran(out)} cells run; redraws "
          "the figures after a code change)")
    reruns, starts, loads = [], [], []
    for _ in range(args.repeats):
        start, _ = _cli("--help")
        wall, out = _cli(*run)
        if _ran(out):
            raise SystemExit(f"a re-run trained {_ran(out)} cells: {args.out} is not finished")
        reruns.append(wall)
        starts.append(start)
        loads.append(os.getloadavg()[0])
        print(f"re-run ({kind})               : {wall:7.2f} s   reference, CLI start-up "
              f"(--help): {start:5.2f} s   ratio {wall / start:4.1f}   load average "
              f"{loads[-1]:.1f}")
    best = min(reruns)
    print(f"best re-run {best:.2f} s (target ≤ {TARGET_S:g} s: "
          f"{'met' if best <= TARGET_S else 'not met'}), median "
          f"{sorted(reruns)[len(reruns) // 2]:.2f} s; CLI start-up best {min(starts):.2f} s")
    results.update(rerun_s=reruns, startup_s=starts, load=loads, best_rerun_s=best,
                   target_s=TARGET_S)
    if args.json:
        print(json.dumps(results))


if __name__ == "__main__":
    main()
