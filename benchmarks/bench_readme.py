"""Time every command the README shows, as a newcomer runs it: from a fresh clone, cold and
warm, with the peak memory of each command's whole process tree.

    python benchmarks/bench_readme.py                  # make run/test and the command block
    python benchmarks/bench_readme.py --no-make        # the command block only (~10 min)
    python benchmarks/bench_readme.py --readme README.md   # also write the table into it
    python benchmarks/bench_readme.py --json           # a last line of JSON
    python benchmarks/bench_readme.py --no-make --with earlier.log   # make's rows from a run

What it runs, each in a clone of this repository (`git clone`, so only committed files) in a
temporary folder, with `../shared` beside it pointing at this checkout's `../shared` (the
flight logs the energy commands read):
- `make run` and `make test`, each in its own fresh clone: the first run is cold (no .venv:
  it creates the venv and installs; pip's own download cache is whatever this machine has),
  the second warm (everything installed, numba's cache filled);
- the README's command block (between `<!-- commands:begin -->` and `<!-- commands:end -->`),
  line by line, in the clone `make run` set up, `runs/` removed before each pass (so every
  command writes its outputs anew, `reproduce --quick` included): pass 1 cold (every numba
  cache file under src/ deleted before each command, as in a fresh clone), pass 2 warm (the
  cache kept). A line ending in `&` is a server (`windscout airsim-fake`): it is started,
  waited for until its port answers, and stopped with Ctrl-C (SIGINT) when the pass ends. A
  line whose comment says "not timed here" is skipped (the full reproduction: `make bench`
  times it and samples its memory, `bench_reproduce.py --memory`).

Memory is the process tree's peak total PSS (`memory.run_sampled`: every descendant's
/proc/PID/smaps_rollup every 50 ms), the memory the command holds, shared libraries counted
once. The machine is named from /proc (cores, RAM). `--readme FILE` replaces the table between
`<!-- timings:begin -->` and `<!-- timings:end -->` in FILE.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass
from pathlib import Path

from memory import run_sampled

REPO = Path(__file__).resolve().parents[1]
BLOCK_BEGIN, BLOCK_END = "<!-- commands:begin -->", "<!-- commands:end -->"
TIMINGS_BEGIN, TIMINGS_END = "<!-- timings:begin -->", "<!-- timings:end -->"
NOT_TIMED = "not timed here"
ACTIVATE = "source .venv/bin/activate"
SERVER_PORT = 41451  # airsim-fake's default port
SERVER_WAIT_S = 120.0


@dataclass
class Timed:
    """One command's two runs: wall seconds and the tree's peak PSS (MB), cold and warm;
    `rc` the exit codes; `writes` the README's comment on the line."""

    command: str
    writes: str
    cold_s: float | None = None
    cold_mb: float | None = None
    warm_s: float | None = None
    warm_mb: float | None = None
    rc: tuple[int, ...] = ()


def machine() -> str:
    """This machine in a few words: CPU model, cores, RAM."""
    cpu = "unknown CPU"
    for line in Path("/proc/cpuinfo").read_text().splitlines():
        if line.startswith("model name"):
            cpu = " ".join(line.split(":", 1)[1].split())
            break
    kb = int(Path("/proc/meminfo").read_text().split()[1])
    return f"{os.cpu_count()} cores ({cpu}), {kb / 1024 ** 2:.0f} GiB RAM, Linux"


def block_lines(readme: Path) -> list[tuple[str, str]]:
    """The README's command block as (command, comment) pairs, the activation line and
    blank and comment-only lines left out."""
    text = readme.read_text()
    if BLOCK_BEGIN not in text or BLOCK_END not in text:
        raise SystemExit(f"error: {readme} has no {BLOCK_BEGIN} ... {BLOCK_END} block")
    body = text[text.index(BLOCK_BEGIN) + len(BLOCK_BEGIN):text.index(BLOCK_END)]
    out = []
    for line in body.splitlines():
        line = line.strip()
        if not line or line.startswith(("```", "#")) or line == ACTIVATE:
            continue
        command, _, comment = line.partition(" # ")
        out.append((command.strip(), comment.strip()))
    return out


def clone(into: Path) -> Path:
    """A fresh clone of this repository at `into`/windscout, `../shared` beside it."""
    into.mkdir(parents=True, exist_ok=True)
    subprocess.run(["git", "clone", "-q", str(REPO), str(into / "windscout")], check=True)
    shared = (REPO.parent / "shared").resolve()
    if shared.is_dir():
        (into / "shared").symlink_to(shared)
    return into / "windscout"


def clear_numba_cache(root: Path) -> None:
    for path in (root / "src").rglob("*"):
        if path.suffix in (".nbi", ".nbc"):
            path.unlink()


def timed(line: str, cwd: Path) -> tuple[float, float, int]:
    """(wall s, tree peak PSS MB, exit code) of one shell line, the venv active."""
    with tempfile.TemporaryFile() as err:
        mem = run_sampled(["bash", "-c", f"{ACTIVATE} && {line}"], cwd=cwd,
                          stdout=subprocess.DEVNULL, stderr=err)
        if mem.returncode != 0:
            err.seek(0)
            tail = err.read().decode(errors="replace").strip().splitlines()[-3:]
            print("\n".join(f"    {t}" for t in tail), file=sys.stderr)
    return mem.wall_s, mem.peak_tree_pss_mb, mem.returncode


def wait_for_port(port: int, proc: subprocess.Popen) -> None:
    deadline = time.monotonic() + SERVER_WAIT_S
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            with socket.create_connection(("127.0.0.1", port), timeout=1):
                return
        except OSError:
            time.sleep(0.2)
    raise SystemExit(f"error: the server never answered on port {port}")


def run_block(root: Path, lines: list[tuple[str, str]], rows: dict[str, Timed],
              cold: bool) -> None:
    """One pass over the block (cold: the numba cache deleted before each command)."""
    servers = []
    shutil.rmtree(root / "runs", ignore_errors=True)  # each pass writes every output anew
    try:
        for command, comment in lines:
            row = rows.setdefault(command, Timed(command, comment))
            if NOT_TIMED in comment:
                continue
            if cold:
                clear_numba_cache(root)
            if command.endswith("&"):
                proc = subprocess.Popen(["bash", "-c", f"{ACTIVATE} && exec {command[:-1]}"],
                                        cwd=root, stdout=subprocess.DEVNULL,
                                        stderr=subprocess.DEVNULL, start_new_session=True)
                wait_for_port(SERVER_PORT, proc)
                servers.append(proc)
                continue
            wall, mb, rc = timed(command, root)
            if cold:
                row.cold_s, row.cold_mb = wall, mb
            else:
                row.warm_s, row.warm_mb = wall, mb
            row.rc = (*row.rc, rc)
            print(f"  {'cold' if cold else 'warm'} {wall:7.1f} s {mb:6.0f} MB  rc {rc}  "
                  f"{command}", file=sys.stderr, flush=True)
    finally:
        for proc in servers:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(timeout=30)


def run_make(work: Path, target: str) -> Timed:
    """`make TARGET` twice in a fresh clone of its own: cold, then warm."""
    root = clone(work / f"make-{target}")
    row = Timed(f"make {target}", "")
    for cold in (True, False):
        mem = run_sampled(["make", target], cwd=root, stdout=subprocess.DEVNULL,
                          stderr=subprocess.DEVNULL)
        if cold:
            row.cold_s, row.cold_mb = mem.wall_s, mem.peak_tree_pss_mb
        else:
            row.warm_s, row.warm_mb = mem.wall_s, mem.peak_tree_pss_mb
        row.rc = (*row.rc, mem.returncode)
        print(f"  {'cold' if cold else 'warm'} {mem.wall_s:7.1f} s "
              f"{mem.peak_tree_pss_mb:6.0f} MB  rc {mem.returncode}  make {target}",
              file=sys.stderr, flush=True)
    return row


def _fmt(s: float | None, mb: float | None) -> str:
    if s is None:
        return "—"
    return f"{s:.0f} s, {mb:.0f} MB" if s >= 10 else f"{s:.1f} s, {mb:.0f} MB"


def table(rows: list[Timed]) -> list[str]:
    lines = ["| command | cold | warm |", "|---|---:|---:|"]
    for r in rows:
        shown = re.sub(r"\s+", " ", r.command.replace("|", "\\|"))
        if r.cold_s is None:  # a server, or a line the README quotes a figure for
            why = r.writes if NOT_TIMED in r.writes else "a server: stopped after the block"
            lines.append(f"| `{shown}` | {why} | |")
            continue
        lines.append(f"| `{shown}` | {_fmt(r.cold_s, r.cold_mb)} | "
                     f"{_fmt(r.warm_s, r.warm_mb)} |")
    return lines


def write_readme(path: Path, rows: list[Timed], where: str) -> None:
    text = path.read_text()
    if TIMINGS_BEGIN not in text or TIMINGS_END not in text:
        raise SystemExit(f"error: {path} has no {TIMINGS_BEGIN} ... {TIMINGS_END} block")
    body = "\n".join([TIMINGS_BEGIN, "", f"Measured by `python benchmarks/bench_readme.py` on "
                      f"{where}: wall time and the peak memory (PSS) of the command's whole "
                      "process tree; cold is the first run in a fresh clone (numba's cache "
                      "empty), warm the second.", "", *table(rows), "", TIMINGS_END])
    head, rest = text.split(TIMINGS_BEGIN, 1)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(head + body + rest.split(TIMINGS_END, 1)[1])
    tmp.replace(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--no-make", action="store_true", help="skip make run / make test")
    ap.add_argument("--no-block", action="store_true", help="skip the command block")
    ap.add_argument("--readme", type=Path, help="write the table into this README")
    ap.add_argument("--json", action="store_true", help="end with a line of JSON")
    ap.add_argument("--keep", action="store_true", help="keep the clones (prints where)")
    ap.add_argument("--with", dest="earlier", type=Path,
                    help="an earlier run's --json output: the rows this run skips (--no-make, "
                    "--no-block) come from it; both skipped: its table again (--readme)")
    args = ap.parse_args()
    lines = block_lines(REPO / "README.md")
    where = machine()
    rows: list[Timed] = []
    earlier: list[Timed] = []
    if args.earlier is not None:
        last = json.loads(args.earlier.read_text().strip().splitlines()[-1])
        earlier = [Timed(**{**r, "rc": tuple(r["rc"])}) for r in last["rows"]]
    if args.no_make:
        rows += [r for r in earlier if r.command.startswith("make ")]
    work = Path(tempfile.mkdtemp(prefix="bench-readme-"))
    print(f"bench_readme on {where}, clones in {work}", file=sys.stderr, flush=True)
    try:
        if not args.no_make:
            rows += [run_make(work, "run"), run_make(work, "test")]
        if not args.no_block:
            root = work / "make-run" / "windscout"
            if not (root / ".venv").is_dir():
                root = clone(work / "block")
                subprocess.run(["make", "run"], cwd=root, check=True,
                               stdout=subprocess.DEVNULL)
            block: dict[str, Timed] = {}
            for cold in (True, False):
                run_block(root, lines, block, cold)
            rows += list(block.values())
        else:
            rows += [r for r in earlier if not r.command.startswith("make ")]
    finally:
        if args.keep:
            print(f"clones kept in {work}", file=sys.stderr)
        else:
            shutil.rmtree(work, ignore_errors=True)
    print(f"\n{where}\n")
    print("\n".join(table(rows)))
    failed = [r.command for r in rows if any(rc != 0 for rc in r.rc)]
    if failed:
        print(f"\nFAILED (non-zero exit): {', '.join(failed)}")
    if args.readme:
        write_readme(args.readme, rows, where)
    if args.json:
        print(json.dumps({"machine": where, "rows": [asdict(r) for r in rows],
                          "failed": failed}))
    sys.exit(1 if failed else 0)


if __name__ == "__main__":
    main()
