"""`windscout reproduce`: every experiment of the paper's section 4, then the report."""

from __future__ import annotations

import json
import platform
import time
from collections.abc import Callable
from dataclasses import asdict
from pathlib import Path

from windscout.experiments.claims import report_parts, write_claims_json
from windscout.experiments.figures import EXTRAS, REUSE, figures_stamp
from windscout.experiments.report import QUICK_WARNING, Section, write_report
from windscout.experiments.runner import (
    RunReport,
    default_workers,
    new_pool,
    plan_experiment,
    run_planned,
    save_submitted,
    start_ray,
    submit,
)
from windscout.experiments.shared import POOL
from windscout.experiments.spec import load_experiment
from windscout.files import write_text

PAPER_EXPERIMENTS = ("planar", "sparse", "altitude-paths", "altitude", "exploration")
# Queued (and analysed) after the others: experiments whose analysis is short, so that the
# parent analyses the long ones while the pool trains these last cells instead of alone at
# the end (the report keeps the order asked for). altitude's analysis reads episode rows
# only (~0.7 s), exploration's draws three maps (~3 s).
RUN_LAST = ("altitude",)
# While the pool trains, the analyses of tables up to this many rows run beside it (§4.1,
# the §4.3 paths, every table of a quick run: §4.2's is 0.13 M rows there); larger ones
# (the full run's §4.2, §4.4 and §4.3, 0.9 to 2 million rows, a few hundred megabytes each in
# pandas) wait until every cell is saved and the pool's workers (about 250 MB each) have
# left, so the two never share the machine's memory (issue 26: 1 GB), and only they hand
# their freed pages back (`give_memory_back`: a full collection costs 0.1-0.3 s a call).
PARALLEL_ROWS = 500_000
STAMP_FILE = ".stamp"  # in figures/: the cells and code the figures were drawn from
SECTIONS_FILE = ".sections.json"  # in figures/, beside the stamp: the analyses' sections


def reproduce(out: str | Path, *, quick: bool = False, backend: str = "local",
              workers: int | None = None, address: str | None = None,
              experiments: tuple[str, ...] = PAPER_EXPERIMENTS,
              progress: Callable[[str, int, int], None] | None = None,
              json_path: str | Path | None = None,
              readme_block: str | Path | None = None,
              ) -> tuple[Path, Path, dict[str, RunReport], float]:
    """Run (or resume) the paper's experiments into `out` and write report.md / report.html
    (and with `json_path` the claim table as JSON, with `readme_block` the README's results
    section as Markdown). Over finished cells this trains and flies nothing: the figures
    read what the cells saved.

    Returns the two report paths, what each experiment ran, and the wall time (s)."""
    out = Path(out)
    specs = [load_experiment(name) for name in experiments]  # all validated before any work
    start = time.perf_counter()
    cells = {e.name: e.cells(quick) for e in specs}  # resolved once (scenario YAML per layout)
    reports: dict[str, RunReport] = {}
    workers = workers or default_workers()
    started_ray = backend == "ray" and start_ray(workers, address)  # one session for all
    pool = new_pool(workers) if backend == "local" and workers > 1 else None  # shared, warm
    stamp_file = out / "figures" / STAMP_FILE
    stamp = figures_stamp([c.id for e in specs for c in cells[e.name]])
    EXTRAS["on"] = not quick  # a quick report's figures: PNGs only (`figures.EXTRAS`)
    results = out / "results"
    sections: list[Section] = []
    try:
        order = sorted(range(len(specs)), key=lambda i: specs[i].name in RUN_LAST)  # stable
        run = [specs[i] for i in order]
        known = _known_sections(out, stamp)  # the analyses of these cells by this code
        planned = [plan_experiment(e, results, quick=quick, cells=cells[e.name],
                                   address=address, prefetch=known is None) for e in run]
        # a figure drawn from these very cells by this very code is not drawn again
        REUSE["on"] = (not any(p.todo for p in planned) and stamp_file.is_file()
                       and stamp_file.read_text() == stamp)
        if REUSE["on"] and known is not None:  # nor analysed again: the same sections
            return _finish(out, known, {e.name: p.report for e, p in zip(run, planned)},
                           specs, cells, quick, backend, start, stamp, json_path,
                           readme_block, experiments, from_cache=True)
        # every cell queued at once: the pool trains the next experiments' cells while this
        # process saves and analyses the finished ones
        queued = [submit(p, pool) for p in planned] if pool is not None else None
        POOL["pool"] = pool  # the analyses solve a large field's optima there
        # the analyses (and matplotlib) load now, while the pool starts on the first cells
        from windscout.experiments.analyses import resolve
        from windscout.experiments.analyses.drag import drag_section
        from windscout.experiments.analyses.sections import analyse, unread_dropped
        from windscout.experiments.figures import pyplot

        pyplot()
        for exp in run:
            resolve(exp.analysis)
        done: dict[str, Section] = {}

        def analysed(exp, table, store) -> None:
            large = len(table) > PARALLEL_ROWS
            table = unread_dropped(table, exp.analysis)
            if large:  # what building the table freed, before the analysis adds
                give_memory_back()
            section = analyse(exp, table, store, out / "figures")
            del table  # this process holds one experiment's rows at a time
            if large:  # a small table's pages are not worth a full collection's time
                give_memory_back()
            failed = reports[exp.name].failed
            if failed:
                section.text += "\n\nFailed cells: " + "; ".join(
                    f"{k}: {v}" for k, v in failed.items())
            done[exp.name] = section

        later = []  # large tables, analysed once the pool has closed
        for n, exp in enumerate(run):
            # taken out of the lists: once analysed, an experiment's store (the rows, agents
            # and flights it read) and its cells' results are let go
            p, planned[n] = planned[n], None
            if queued is None:
                table, reports[exp.name] = run_planned(p, backend=backend, workers=workers,
                                                       address=address, progress=progress)
                analysed(exp, table, p.store)
                del table, p
                continue
            futures, queued[n] = queued[n], None
            finished, reports[exp.name] = save_submitted(p, futures, workers, progress)
            del futures
            if any(queued):  # the pool still trains: only a small table is analysed now
                if p.store.rows([c for c in p.cells if c.id in finished]) > PARALLEL_ROWS:
                    later.append((exp, p, finished))
                else:
                    analysed(exp, p.store.table(p.cells, finished), p.store)
                del p
                continue
            POOL["pool"] = None  # every cell saved: the pool's workers leave
            pool.shutdown()
            later.append((exp, p, finished))  # after those waiting for it
            del p
            while later:
                exp, p, finished = later.pop(0)
                analysed(exp, p.store.table(p.cells, finished), p.store)
                del p
        # the report and what ran: in the order asked for
        sections = [done[e.name] for e in specs]
        reports = {e.name: reports[e.name] for e in specs}
        sections.insert(0, drag_section(out / "figures"))
    finally:
        REUSE["on"] = False
        EXTRAS["on"] = True
        POOL["pool"] = None
        if pool is not None:
            pool.shutdown(cancel_futures=True)  # on Ctrl-C: the queued cells never start
        if started_ray:
            import ray

            ray.shutdown()
    return _finish(out, sections, reports, specs, cells, quick, backend, start, stamp,
                   json_path, readme_block, experiments)


def give_memory_back() -> None:
    """Hand the memory freed since the last call back to the system: Arrow's allocator and
    glibc's keep freed pages for reuse, so the process's resident memory after an
    experiment's analysis would stay at its peak while the next one stacks on top."""
    import ctypes
    import gc

    import pyarrow as pa

    gc.collect()  # a closed figure is a cycle of objects: its arrays go with the cycle
    pa.default_memory_pool().release_unused()
    try:
        ctypes.CDLL("libc.so.6").malloc_trim(0)
    except (OSError, AttributeError):  # not glibc: its allocator returns pages its own way
        pass


def _known_sections(out: Path, stamp: str) -> list[Section] | None:
    """The report's sections as the last run that drew `out`'s figures analysed them, if it
    analysed exactly these cells with exactly this code (`stamp`, `figures.figures_stamp`):
    analyses are deterministic functions of the cells' files and the code, so a re-run over
    them needs none of their seconds. None when there is no such file or it does not load.
    Plain JSON (no pickle: a results folder may come from someone else); figure paths
    relative to `out` (a moved folder still finds them)."""
    try:
        saved = json.loads((out / "figures" / SECTIONS_FILE).read_text())
        if saved["stamp"] != stamp:
            return None
        return [_section_from(doc, out) for doc in saved["sections"]]
    except Exception:  # missing, damaged or from another version: analysed again
        return None


def _remember_sections(out: Path, sections: list[Section], stamp: str) -> None:
    docs = [asdict(s) | {"figures": [Path(f).relative_to(out).as_posix() for f in s.figures]}
            for s in sections]
    write_text(out / "figures" / SECTIONS_FILE, json.dumps({"stamp": stamp, "sections": docs}))


def _section_from(doc: dict, out: Path) -> Section:
    """A `Section` from its `dataclasses.asdict` document (`_remember_sections`)."""
    from windscout.experiments.report import Claim
    from windscout.experiments.stats import Censored, Interval, Test

    def claim(c: dict) -> Claim:
        return Claim(**c | {
            "estimate": None if c["estimate"] is None else Interval(**c["estimate"]),
            "test": Test(**c["test"]),
            "censored": None if c["censored"] is None else Censored(
                **c["censored"] | {"values": tuple(c["censored"]["values"])})})

    return Section(**doc | {"figures": [out / f for f in doc["figures"]],
                            "claims": [claim(c) for c in doc["claims"]]})


def _finish(out: Path, sections: list[Section], reports: dict[str, RunReport], specs, cells,
            quick: bool, backend: str, start: float, stamp: str, json_path, readme_block,
            experiments, from_cache: bool = False):
    """Write the report (and the claims JSON, the README block) from the sections."""
    stamp_file = out / "figures" / STAMP_FILE
    wall = time.perf_counter() - start
    header = (f"{'Quick' if quick else 'Full'} reproduction of Niaraki, Roghair & Jannesari, "
              f"*Visual Exploration and Energy-aware Path Planning via Reinforcement Learning*, "
              f"section 4. Backend {backend}; {wall:.0f} s on {platform.node() or 'this machine'}"
              f" ({platform.processor() or platform.machine()}). Seeds per cell and episodes "
              f"are in each experiment file (`src/windscout/experiments/*.yaml`); "
              + DESIGN_TEXT + " " + STATS_TEXT)
    dependent = seed_dependent(sections, specs) if quick else []
    notes = [SEED_DEPENDENT.format(n=len(dependent)) + (": " + ", ".join(
        f"{c.id} ({c.verdict} → {projected})" for c, projected in dependent) if dependent
        else "."), ""] if quick else []
    claims_part, rows_part = report_parts([c for s in sections for c in s.claims], notes)
    md, html = write_report(out, sections, header, quick=quick, claims_part=claims_part,
                            rows_part=rows_part)
    if not any(r.failed for r in reports.values()) and not from_cache:
        write_text(stamp_file, stamp)
        _remember_sections(out, sections, stamp)
    claims = [c for s in sections for c in s.claims]
    meta = {"quick": quick, "wall_s": round(wall, 1), "experiments": list(experiments),
            "design": {e.name: design(e, quick, cells[e.name]) for e in specs}}
    if quick:
        meta["seed_dependent"] = [c.id for c, _ in dependent]
    if json_path is not None:
        write_claims_json(json_path, claims, meta)
    if readme_block is not None:
        write_results(Path(readme_block), claims, meta["design"], quick)
    return md, html, reports, wall


SEED_DEPENDENT = (
    "**Rows whose verdict depends on the number of seeds ({n})**: their verdicts change "
    "when the quick interval's half-widths are scaled by √(quick seeds / full seeds) around "
    "the same value (the width the full run's seeds would give, were the spread the same), "
    "or the quick run has too few units for an interval (quick verdict → that projection)")


def seed_dependent(sections: list[Section], specs) -> list[tuple]:
    """The rows of a quick run whose verdict depends on the number of seeds: (row, the
    verdict its interval would give at the full run's seeds, `SEED_DEPENDENT`). A section's
    experiment is the spec of its title; rows of sections without one (the drag data) are
    exact."""
    import math

    from windscout.experiments.stats import Interval

    by_title = {e.title: e for e in specs}
    out = []
    for s in sections:
        exp = by_title.get(s.title)
        if exp is None:
            continue
        quick, full = len(exp.seed_list(True)), len(exp.seed_list(False))
        scale = math.sqrt(quick / full)
        for c in s.claims:
            est = c.estimate
            if c.test.kind == "design" or est is None or est.exact or (
                    c.censored is not None and c.censored.k):
                continue
            if not est.shown:
                out.append((c, "an interval"))
                continue
            wider = Interval(est.value, est.value - (est.value - est.low) * scale,
                             est.value + (est.high - est.value) * scale,
                             max(est.n, round(est.n * full / quick)))
            projected = c.with_estimate(wider).verdict
            if projected != c.verdict:
                out.append((c, projected))
    return out


README_BEGIN = ("<!-- results:begin (generated by `windscout reproduce --readme README.md`; "
                "do not edit) -->")
README_END = "<!-- results:end -->"


def write_readme_block(path: Path, block: str) -> Path:
    """Replace the results block between `README_BEGIN`/`README_END` in `path` (a README
    that has the markers), or write the block alone (a new or other file); atomically."""
    text = path.read_text() if path.is_file() else ""
    begin, end = README_BEGIN.split(" (")[0], README_END
    if begin in text and end in text:
        head = text[:text.index(begin)]
        tail = text[text.index(end) + len(end):]
        return write_text(path, head + block + tail)
    return write_text(path, block + "\n")


RESULTS_FILE = Path("docs") / "results.md"  # beside the README: every row, claim by claim


def write_results(readme: Path, claims: list, design_of: dict[str, str], quick: bool
                  ) -> tuple[Path, Path]:
    """The README's results block (the paper's claims tallied, `claims.tally`) and
    `RESULTS_FILE` beside it (each claim with its rows), from the rows alone: nothing in
    either depends on when or where the run was made, so writing them again from the same
    store changes neither file."""
    from windscout.experiments.claims import results_markdown, tally, tally_words

    tallied = tally(claims)
    warn = [QUICK_WARNING, ""] if quick else []
    design_line = "Design: " + "; ".join(f"{k}: {v}" for k, v in design_of.items()) + "."
    link = RESULTS_FILE.as_posix()
    block = "\n".join([
        README_BEGIN, "", *warn, f"{tally_words(tallied)} ({'quick' if quick else 'full'} "
        "run of `windscout reproduce`; each claim's verdict comes from the 95 % confidence "
        "interval of its headline row). Each claim with the paper's words, our measurement "
        f"and its test, then every row beside its context: [{link}]({link}).", "",
        README_END])
    results = write_text(readme.parent / RESULTS_FILE, results_markdown(
        tallied, [*warn, f"{'Quick' if quick else 'Full'} run of `windscout reproduce`. "
                  + design_line, "", STATS_TEXT]))
    return write_readme_block(readme, block), results


DESIGN_TEXT = ("Design: where an experiment says `layout_seed_from_seed` each seed draws its "
               "own goal layouts (§4.1: one random layout of 4 balls per seed; §4.3: the goals "
               "move every 100 training episodes, so each seed trains over several; §4.4: one "
               "per seed); §4.2 and the §4.3 paths figure fly the paper's one world, so there "
               "the seeds are training runs over it; planners that share seeds share their "
               "layouts and are compared paired. Greedy flights break ties at random (seed = "
               "the cell's seed) where the design line says so.")
STATS_TEXT = ("Intervals: 95 % percentile bootstrap over seeds (over layouts where each seed "
              "has its own), paired where two planners share them, fixed bootstrap seed, "
              "clipped to the possible range, none shown below 3 seeds; verdicts from the "
              "interval alone (`experiments/stats.py`): holds = the whole interval on the "
              "claim's side, contradicted = the whole interval on the other side, else "
              "inconclusive; ≈ x = within ×/÷ 1.5 unless the row states otherwise. A claim of "
              "the paper (`experiments/claims.py`) takes the verdict of its headline row.")


def design(exp, quick: bool, cells: list | None = None) -> str:
    """The seeds × layouts × winds design of an experiment, in words (`cells`: its
    `exp.cells(quick)`, if the caller has them). Layouts per seed: the goal layouts a cell
    trains on (a new one every `goals.relocate_every` episodes, else one); they differ
    between seeds where the experiment says `layout_seed_from_seed`."""
    import yaml

    cells = exp.cells(quick) if cells is None else cells
    seeds = len(exp.seed_list(quick))
    counts = set()
    for c in {c.variant: c for c in cells}.values():  # one cell per variant
        goals = yaml.load(c.scenario_yaml, Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader)
                          ).get("goals", {})
        every = goals.get("relocate_every")
        moved = every and goals.get("layout", "random") != "fixed"
        counts.add(-(-int(c.episodes) // int(every)) if moved else 1)
    own = exp.options.get("layout_seed_from_seed")
    lo, hi = min(counts, default=1), max(counts, default=1)

    def span(a: int, b: int) -> str:
        return f"{a}" if a == b else f"{a}–{b}"

    layouts = (f"{span(lo, hi)} layout{'s' if hi != 1 else ''} "
               f"{'each' if own else 'shared by all seeds'}")
    if own or hi > 1:
        total = span(seeds * lo, seeds * hi) if own else span(lo, hi)
        layouts += f" ({total} in all{', moved during training' if hi > 1 else ''})"
    # the cells' winds (a variant may fly its own), in the experiment's order first
    order = list(dict.fromkeys([*exp.winds, *(c.wind for c in cells)]))
    flown = {c.wind for c in cells}
    winds = ", ".join("all (drawn per episode)" if w is None else f"{w:+g}" for w in order
                      if w in flown)
    ties = {c.options.get("eval_ties", "first") for c in cells}
    tie_words = ", greedy ties at random" if ties == {"random"} else (
        ", greedy ties at random in some variants" if "random" in ties else "")
    return f"{seeds} seeds × {layouts}, winds {winds}{tie_words}, {len(cells)} cells"
