"""`make bench`: every speed figure of issue #9 in one table, each beside its reference from
the same run, with the ratio and the target.

    .venv/bin/python benchmarks/bench_all.py [--json] [--skip NAME ...] [--quiet]

Runs the benchmarks below one after the other, each as its own process with `--json` (their
own tables are printed as they run unless --quiet), then times the whole training command
`windscout train exploration-630 --algo q --episodes 10000` (wall clock and peak memory of
that process; the first run in a fresh numba cache is the cold figure, the best of the next
two the warm one). The summary table reads only what those runs printed.

| figure | from | reference beside it |
|---|---|---|
| `windscout --help`, `plan --help`, errors | bench_cli | a bare Typer app, same commands |
| perception table per layout | bench_perception | the full-frame reference build |
| compiled learner | bench_train | the reference (plain Python) engine |
| train 10k episodes, wall / memory | the CLI itself | the issue's targets |
| step / reset per call | bench_env | FrozenLake-v1 8x8 through gymnasium.make |
| live vision steps/s | bench_env | whole-frame rendering (the reference renderer) |
| vector env agent-steps/s | bench_vector | SyncVectorEnv of single envs |
| quick reproduction | bench_reproduce | the same run with its cells done (re-run) |
| full reproduction memory | bench_reproduce --memory | the 1 GB bound of issue 26 |

With --json the last line is one JSON object: {"rows": [...], "runs": {bench: its JSON}}.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
BENCHES = {  # name -> extra arguments
    "bench_cli": [],
    "bench_perception": [],
    "bench_train": [],
    "bench_env": [],
    "bench_vision": [],
    "bench_vector": [],
    "bench_reproduce": ["--quick-only", "--backends", "local", "--memory"],
}
TRAIN_ARGS = ["train", "exploration-630", "--algo", "q", "--episodes", "10000"]


def run_bench(name: str, extra: list[str], quiet: bool) -> dict:
    """Run benchmarks/<name>.py --json; echo its table; return its last line's JSON."""
    proc = subprocess.run([sys.executable, str(HERE / f"{name}.py"), *extra, "--json"],
                          capture_output=True, text=True, check=False)
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        sys.stderr.write(proc.stderr[-2000:])
        raise SystemExit(f"{name} failed (exit {proc.returncode})")
    if not quiet:
        print(f"\n## {name}")
        print("\n".join(lines[:-1]))
    return json.loads(lines[-1])


def _pss_private_mb(pid: int) -> tuple[float, float] | None:
    """(PSS, private) MB of a running process, from /proc/PID/smaps_rollup (None if gone)."""
    try:
        text = Path(f"/proc/{pid}/smaps_rollup").read_text()
    except OSError:
        return None
    kb = {k: int(v.split()[0]) for k, v in (ln.split(":", 1) for ln in text.splitlines()[1:])}
    return kb["Pss"] / 1024, (kb["Private_Clean"] + kb["Private_Dirty"]) / 1024


def time_train(runs: int = 3) -> dict:
    """Wall seconds and peak RSS (MB) of the train command, run `runs` times in a row; and
    the peak PSS and private memory, sampled every 20 ms while it runs (RSS counts every
    page of the shared libraries it maps, numba's LLVM alone about 120 MB, which other
    processes share; PSS divides those pages among their users, private counts none)."""
    exe = Path(sys.executable).with_name("windscout")
    walls, peaks, pss, private = [], [], [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(runs):
            start = time.perf_counter()
            proc = subprocess.Popen([str(exe), *TRAIN_ARGS, "--out", f"{tmp}/run{k}"],
                                    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
            top = (0.0, 0.0)
            while True:  # sampling costs the child nothing measurable
                pid, status, usage = os.wait4(proc.pid, os.WNOHANG)
                if pid:
                    break
                now = _pss_private_mb(proc.pid)
                if now is not None:
                    top = (max(top[0], now[0]), max(top[1], now[1]))
                time.sleep(0.02)
            walls.append(time.perf_counter() - start)
            peaks.append(usage.ru_maxrss / 1024)  # kB on Linux
            pss.append(top[0])
            private.append(top[1])
            if os.waitstatus_to_exitcode(status) != 0:
                raise SystemExit(f"windscout {' '.join(TRAIN_ARGS)} failed: "
                                 f"{proc.stderr.read().decode()[-500:]}")
    warm = min(range(1, runs), key=walls.__getitem__)
    return {"first_s": walls[0], "first_mb": peaks[0], "warm_s": walls[warm],
            "warm_mb": peaks[warm], "warm_pss_mb": pss[warm],
            "warm_private_mb": private[warm], "walls_s": walls, "peaks_mb": peaks,
            "pss_mb": pss, "private_mb": private}


def row(figure: str, value: float, unit: str, reference: str = "", ref_value: float | None = None,
        target: str = "", met: bool | None = None, lower_is_better: bool = False) -> dict:
    ratio = None
    if ref_value:
        ratio = ref_value / value if lower_is_better else value / ref_value
    return {"figure": figure, "value": value, "unit": unit, "reference": reference,
            "reference_value": ref_value, "ratio": ratio, "target": target, "met": met}


def summary_rows(runs: dict) -> list[dict]:
    rows = []
    if c := runs.get("bench_cli"):
        for r in c["rows"]:  # median wall times of fresh processes (issue 27)
            if r["reference_s"] is None:
                rows.append(row(r["figure"], r["median_s"], "s", target="reported"))
            else:
                rows.append(row(r["figure"], r["median_s"], "s", r["reference"],
                                r["reference_s"], "<= reference + 0.1 s", r["met"],
                                lower_is_better=True))
    if p := runs.get("bench_perception"):
        ms = p["batch_median_ms"]
        rows.append(row("perception table, one layout (exploration-630)", ms, "ms",
                        "full-frame reference build", p["reference_median_ms"], "<= 25 ms",
                        ms <= 25, lower_is_better=True))
    if t := runs.get("bench_train"):
        for algo, rate in t["compiled_steps_per_s_by_algo"].items():
            rows.append(row(f"compiled learner {algo}", rate / 1e6, "M steps/s",
                            "reference engine", t["reference_steps_per_s"] / 1e6,
                            ">= 30 M steps/s", rate >= 30e6))
        if "floor_steps_per_s" in t:
            rows.append(row("  floor: bare greedy TD step, same grid", t["floor_steps_per_s"]
                            / 1e6, "M steps/s", "compiled Q-learning",
                            t["compiled_steps_per_s"] / 1e6, "reported"))
    if tr := runs.get("train_cli"):
        rows.append(row("train exploration-630 10k episodes, warm", tr["warm_s"], "s",
                        "", None, "<= 5 s", tr["warm_s"] <= 5))
        rows.append(row("  peak memory (RSS), warm", tr["warm_mb"], "MB", "", None,
                        "<= 300 MB", tr["warm_mb"] <= 300))
        if "warm_pss_mb" in tr:
            rows.append(row("  peak PSS (shared library pages divided)", tr["warm_pss_mb"],
                            "MB", "", None, "reported"))
            rows.append(row("  peak private memory", tr["warm_private_mb"], "MB", "", None,
                            "reported"))
        rows.append(row("  first run (cold if the numba cache was empty)", tr["first_s"], "s",
                        "", None, "reported"))
    if e := runs.get("bench_env"):
        per = e["per_call_us"]
        lake = per["FrozenLake-v1 8x8"]
        for name, r in per.items():
            if name.startswith("FrozenLake"):
                continue
            ratio = r["call_us"] / lake["call_us"]
            rows.append(row(f"call (reset + step) from a fresh env, {name}", r["call_us"],
                            "us", "FrozenLake-v1 8x8", lake["call_us"], "<= 1.3x FrozenLake",
                            ratio <= 1.3, lower_is_better=True))
        rows.append(row("live vision, exploration-630", e["live_steps_per_s"] / 1e3, "k steps/s",
                        "whole-frame renderer", e["live_whole_frame_steps_per_s"] / 1e3,
                        ">= 10 k steps/s", e["live_steps_per_s"] >= 1e4))
        rows.append(row("cached perception, exploration-630", e["cached_steps_per_s"] / 1e3,
                        "k steps/s", "FrozenLake-v1 4x4", e["frozenlake_steps_per_s"] / 1e3))
    if v := runs.get("bench_vector"):
        for r in v["rows"]:
            target = r["target"]
            rate = r["best_round_agent_steps_per_s"]
            rows.append(row(f"vector env {r['scenario']} ({r['policy']}), batch {r['batch']}",
                            rate / 1e6, "M agent-steps/s", f"SyncVectorEnv x{r['ref_batch']}",
                            r["ref_agent_steps_per_s"] / 1e6,
                            f">= {target / 1e6:g} M" if target else "",
                            rate >= target if target else None))
    if q := runs.get("bench_reproduce"):
        if "quick_local_s" in q:  # issue #10's targets; no reference run
            rows.append(row("reproduce --quick, local, no finished cells", q["quick_local_s"],
                            "s", target="<= 25 s (issue 24)", met=q["quick_local_s"] <= 25))
            rerun = q["quick_local_rerun_s"]
            rows.append(row("  re-run over its finished cells", rerun, "s",
                            target="<= 5 s (issue #10)", met=rerun <= 5))
        if m := q.get("full_memory"):
            rows.append(row("reproduce (full), local, tree peak PSS", m["peak_tree_pss_mb"],
                            "MB", target="<= 1024 MB (issue 26)",
                            met=m["peak_tree_pss_mb"] <= 1024))
            rows.append(row("  its largest process, peak RSS", m["peak_rss_mb_max"], "MB",
                            target="reported"))
            rows.append(row("  its wall time, memory sampled", m["wall_s"], "s",
                            target="<= 150 s (issue 24)", met=m["wall_s"] <= 150))
    return rows


def print_table(rows: list[dict]) -> None:
    print(f"\n{'figure':<52} {'value':>10} {'unit':<16} {'reference':<28} {'ref':>9} "
          f"{'ratio':>8}  {'target':<26} met")
    for r in rows:
        ref = "" if r["reference_value"] is None else f"{r['reference_value']:9.4g}"
        ratio = "" if r["ratio"] is None else f"{r['ratio']:7.3g}x"
        met = {True: "yes", False: "NO", None: "-"}[r["met"]]
        print(f"{r['figure']:<52} {r['value']:10.4g} {r['unit']:<16} {r['reference']:<28} "
              f"{ref:>9} {ratio:>8}  {r['target']:<26} {met}")
    print("(ratio: how many times better than the reference; load average "
          f"{os.getloadavg()[0]:.1f} at the end, {os.cpu_count()} CPUs)")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--json", action="store_true", help="end with a line of JSON")
    parser.add_argument("--skip", nargs="*", default=[],
                        help=f"benchmarks to leave out: {', '.join(BENCHES)}, train_cli")
    parser.add_argument("--quiet", action="store_true", help="print only the summary table")
    args = parser.parse_args()
    unknown = set(args.skip) - set(BENCHES) - {"train_cli"}
    if unknown:
        parser.error(f"unknown benchmark(s) to skip: {', '.join(sorted(unknown))}")
    runs = {}
    for name, extra in BENCHES.items():
        if name not in args.skip:
            runs[name] = run_bench(name, extra, args.quiet)
    if "train_cli" not in args.skip:
        runs["train_cli"] = time_train()
    rows = summary_rows(runs)
    print_table(rows)
    if args.json:
        print(json.dumps({"rows": rows, "runs": runs}))


if __name__ == "__main__":
    main()
