"""Command-line start-up: how fast `windscout --help`, `windscout plan --help` and an argument
error answer, each beside a bare Typer app with the same commands, timed in the same run.

    .venv/bin/python benchmarks/bench_cli.py [--runs 5] [--json]

The bare app is written into a temporary folder from windscout's own command tree
(`typer.main.get_command(windscout.cli.app)`), so it stays the same as the CLI changes: the
same groups and commands under the same names, each with its help text, doing nothing (no
options, nothing imported but typer). Each figure is the median wall time of `--runs` fresh
processes (`python -c` calling the entry point, as the `windscout` console script does),
taken in turn round by round so that a burst of load on the machine hits every figure, after
one untimed run of each that caches the bytecode (in the temporary folder, as an install
does). The CPU time (user + system) of the same processes is shown beside: it moves less with
the load than the wall time. `python -c "import gymnasium"` is timed too, for scale.

| figure | reference beside it | target (issue 27) |
|---|---|---|
| `windscout --help` | the bare app's `--help` | within 0.1 s |
| `windscout plan --help` | the bare app's `plan --help` | within 0.1 s |
| `windscout plan` (no FIELD: exit 2) | the bare app's answer to `plan`: its help | within 0.1 s |
| `windscout train nosuch --episodes x` | the bare app's `train --help` | within 0.1 s |
| `import gymnasium` | - | reported |

With --json the last line is one JSON object: {"runs": N, "rows": [...]}, each row's times
in seconds.
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

TARGET_S = 0.1  # each windscout figure at most this much above its bare reference
ENTRY = "import sys; from {module} import main; sys.exit(main())"
# (figure, windscout's arguments, exit code, the bare app's arguments for its reference)
CASES = (
    ("windscout --help", ["--help"], 0, ["--help"]),
    ("windscout plan --help", ["plan", "--help"], 0, ["plan", "--help"]),
    ("windscout plan (no FIELD: usage error)", ["plan"], 2, ["plan", "--help"]),
    ("windscout train nosuch --episodes x", ["train", "nosuch", "--episodes", "x"], 2,
     ["train", "--help"]),
)


def bare_app_source() -> str:
    """The source of a Typer app with windscout's command tree and help texts, no work."""
    import typer

    from windscout.cli import app

    lines = ["import typer", "", "", "def nothing() -> None:", "    pass", ""]

    def group(command, var: str) -> None:
        lines.append(f"{var} = typer.Typer(help={command.help!r}, no_args_is_help=True, "
                     "add_completion=False, pretty_exceptions_enable=False)")
        for name, sub in command.commands.items():
            if hasattr(sub, "commands"):
                child = f"{var}_{len(lines)}"
                group(sub, child)
                lines.append(f"{var}.add_typer({child}, name={name!r})")
            else:
                lines.append(f"{var}.command({name!r}, help={sub.help!r}, "
                             f"hidden={sub.hidden!r})(nothing)")

    group(typer.main.get_command(app), "app")
    lines += ["", "", "def main() -> None:", "    app(prog_name='windscout')", ""]
    return "\n".join(lines)


def _cpu_s() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def _times(argv: list[str], env: dict[str, str], code: int) -> tuple[float, float]:
    """(wall, CPU) seconds of one process running `argv`, which must exit with `code`."""
    cpu, start = _cpu_s(), time.perf_counter()
    proc = subprocess.run(argv, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                          check=False)
    wall, cpu = time.perf_counter() - start, _cpu_s() - cpu
    if proc.returncode != code:
        raise SystemExit(f"{' '.join(argv)}: exit {proc.returncode}, expected {code}: "
                         f"{proc.stderr.decode()[-500:]}")
    return wall, cpu


def measure(runs: int) -> list[dict]:
    """The median wall time of each case and of its bare reference, interleaved."""
    with tempfile.TemporaryDirectory(prefix="bench-cli-") as tmp:
        (Path(tmp) / "bare_cli.py").write_text(bare_app_source())
        # bytecode cached as after an install (pip compiles site-packages, the first run of
        # a checkout writes its __pycache__): into the temporary folder, so nothing is left
        env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
        env["PYTHONPYCACHEPREFIX"] = str(Path(tmp) / "pycache")
        bare_env = {**env, "PYTHONPATH": os.pathsep.join(
            p for p in (tmp, env.get("PYTHONPATH", "")) if p)}
        ours = [sys.executable, "-c", ENTRY.format(module="windscout.cli")]
        bare = [sys.executable, "-c", ENTRY.format(module="bare_cli")]
        jobs = {"import gymnasium": ([sys.executable, "-c", "import gymnasium"], env, 0)}
        for figure, args, code, bare_args in CASES:
            jobs[figure] = (ours + args, env, code)
            jobs.setdefault(f"bare {' '.join(bare_args)}", (bare + bare_args, bare_env, 0))
        for argv, job_env, code in jobs.values():  # once untimed: the bytecode caches
            _times(argv, job_env, code)
        walls: dict[str, list[float]] = {name: [] for name in jobs}
        cpus: dict[str, list[float]] = {name: [] for name in jobs}
        for _ in range(runs):
            for name, (argv, job_env, code) in jobs.items():
                wall, cpu = _times(argv, job_env, code)
                walls[name].append(wall)
                cpus[name].append(cpu)
    median = {name: statistics.median(w) for name, w in walls.items()}
    cpu = {name: statistics.median(c) for name, c in cpus.items()}
    rows = []
    for figure, _, _, bare_args in CASES:
        ref = f"bare {' '.join(bare_args)}"
        over = median[figure] - median[ref]
        rows.append({"figure": figure, "median_s": median[figure], "reference": ref,
                     "reference_s": median[ref], "over_s": over,
                     "ratio": median[figure] / median[ref],
                     "target": f"<= {TARGET_S:g} s over", "met": over <= TARGET_S,
                     "cpu_s": cpu[figure], "reference_cpu_s": cpu[ref],
                     "walls_s": walls[figure]})
    rows.append({"figure": "python -c 'import gymnasium'", "median_s": median["import gymnasium"],
                 "reference": "", "reference_s": None, "over_s": None, "ratio": None,
                 "target": "reported", "met": None, "cpu_s": cpu["import gymnasium"],
                 "reference_cpu_s": None, "walls_s": walls["import gymnasium"]})
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="processes per figure (median)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    rows = measure(max(1, args.runs))
    print(f"{'figure':<40} {'wall s':>6}  {'reference':<17} {'ref s':>6} {'over s':>7} "
          f"{'ratio':>6}  {'target':<14} {'met':<4} {'CPU s':>6} {'ref CPU':>7}")
    for r in rows:
        ref = "" if r["reference_s"] is None else f"{r['reference_s']:6.3f}"
        over = "" if r["over_s"] is None else f"{r['over_s']:+7.3f}"
        ratio = "" if r["ratio"] is None else f"{r['ratio']:5.2f}x"
        met = {True: "yes", False: "NO", None: "-"}[r["met"]]
        ref_cpu = "" if r["reference_cpu_s"] is None else f"{r['reference_cpu_s']:7.3f}"
        print(f"{r['figure']:<40} {r['median_s']:6.3f}  {r['reference']:<17} {ref:>6} "
              f"{over:>7} {ratio:>6}  {r['target']:<14} {met:<4} {r['cpu_s']:6.3f} "
              f"{ref_cpu:>7}")
    print(f"(medians of {max(1, args.runs)} processes each, interleaved; load average "
          f"{os.getloadavg()[0]:.1f}, {os.cpu_count()} CPUs)")
    if args.json:
        print(json.dumps({"runs": max(1, args.runs), "rows": rows}))


if __name__ == "__main__":
    main()
