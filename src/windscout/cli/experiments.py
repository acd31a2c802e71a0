"""The experiment commands of the `windscout` CLI: experiment and reproduce (registered by
`windscout.cli.root`).

    windscout experiment planar --quick                    one experiment's cells, resuming
    windscout experiment mine.yaml --backend ray           your own file, on a local Ray
    windscout reproduce --quick --json claims.json         every claim of the paper's section 4
    windscout reproduce --backend ray --address HOST:PORT  the full run on a Ray cluster

Both resume: finished cells are skipped, and the analyses read what they saved. Exit code 1
when a cell failed (the others are kept); bad input (a backend, a Ray address that does not
answer) is refused before any work, in one line with exit code 2.
"""

from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from windscout.cli.common import (
    AddressOption,
    BackendOption,
    check_ray_address,
    console,
    run_identity,
)
from windscout.errors import WindscoutError


def experiment_cmd(
    file: Annotated[str, typer.Argument(help="A shipped experiment name or a YAML file.")],
    out: Annotated[Path, typer.Option(help="Results folder.")] = Path("runs/experiments"),
    quick: Annotated[bool, typer.Option(help="Fewer seeds and episodes.")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Parallel cells.")] = None,
) -> None:
    """Run one experiment's cells into OUT/NAME, resuming: finished cells are skipped.

    FILE is a shipped experiment (planar, sparse, altitude-paths, altitude, exploration) or
    your own YAML; see "Experiment files" in docs/reproduction.md for the keys and an
    example. Writes each cell's rows, agent and flights, results.parquet and the analysis'
    figures; prints its claims (or a summary). Exit code 1 when a cell failed (the others are kept).

    \b
    Example:
        windscout experiment planar --quick
    """
    from windscout.experiments.analyses.sections import analyse
    from windscout.experiments.runner import run_experiment
    from windscout.experiments.spec import load_experiment
    from windscout.experiments.store import ResultStore
    from windscout.files import out_lock

    exp = load_experiment(file)
    check_backend(backend, address, workers)
    store = ResultStore.of(exp, out)
    with out_lock(store.folder, f"experiment {file}", run_identity(exp.name, quick)):
        with _cell_progress() as progress:
            table, report = run_experiment(exp, out, quick=quick, backend=backend,
                                           address=address, workers=workers,
                                           progress=progress)
        section = analyse(exp, table, store, store.folder / "figures")
    _print_run(exp.name, report)
    for claim in section.claims:
        console.print(f"  {claim.statement}: paper {claim.paper}; ours {claim.ours}")
    results = out / exp.name / "results.parquet"
    if len(table) and not section.claims:
        _print_summary(table)
    if results.exists():
        console.print(f"results: {results}")
    if report.failed:
        raise typer.Exit(1)


def reproduce_cmd(
    out: Annotated[Path, typer.Option(help="Report folder.")] = Path("runs/reproduce"),
    quick: Annotated[bool, typer.Option(help="Same pipeline, fewer seeds and episodes "
                                        "(under a minute).")] = False,
    backend: BackendOption = "local",
    address: AddressOption = None,
    workers: Annotated[int | None, typer.Option(min=1, help="Parallel cells.")] = None,
    json_file: Annotated[Path | None, typer.Option(
        "--json", help="Also write the claim table as JSON to this file (id, section, claim, "
        "paper, ours, ci_low, ci_high, unit, verdict, note per row).")] = None,
    readme: Annotated[Path | None, typer.Option(
        help="Also write the README's results section (the claims tallied in words, with a "
        "link to docs/results.md beside this file, which holds the claim table) to this "
        "file.")] = None,
) -> None:
    """Reproduce every result of the paper's section 4 and write report.md and report.html.

    For each claim the paper's number, ours with a 95 % bootstrap CI over seeds, the test
    the paper's words make, and the verdict computed from them. Rerunning resumes: finished
    cells are not recomputed, and the report is drawn from what they saved (agents,
    flights). Exit code 1 when a cell failed.

    \b
    Example:
        windscout reproduce --quick --out runs/reproduce-quick
    """
    from windscout.experiments.reproduce import reproduce as run
    from windscout.files import check_output, out_lock

    check_backend(backend, address, workers)
    for option, path in (("--json", json_file), ("--readme", readme)):
        if path is not None:  # written at the end: refused now, not after the run
            check_output(path, option)
    with out_lock(out, "reproduce", run_identity("reproduce", quick)), \
            _cell_progress() as progress:
        md, html, reports, wall = run(out, quick=quick, backend=backend, workers=workers,
                                      address=address, progress=progress,
                                      json_path=json_file, readme_block=readme)
    for name, report in reports.items():
        _print_run(name, report)
    console.print(f"report: {md} (and {html}), {wall:.0f} s")
    if json_file is not None:
        console.print(f"claims: {json_file}")
    if any(r.failed for r in reports.values()):
        raise typer.Exit(1)


def check_backend(backend: str, address: str | None, workers: int | None) -> None:
    """Refuse a backend or Ray address that cannot run, before any work; announce a local
    Ray instance."""
    from windscout.experiments.runner import default_workers

    if backend not in ("local", "ray"):
        raise WindscoutError(f"--backend {backend!r}: allowed are local and ray")
    if address is not None and backend != "ray":
        raise WindscoutError("--address has no effect with --backend local; add --backend ray "
                             "or leave --address out")
    if backend == "ray":
        if address is not None:
            check_ray_address(address)
        else:
            from windscout.text import counted

            console.print(f"starting a local Ray instance ("
                          f"{counted(workers or default_workers(), 'worker')}); pass --address "
                          "HOST:PORT to use a cluster")


def _print_summary(table) -> None:
    """The finished cells' flights, per variant, algorithm and record kind: for experiments
    whose analysis prints no claims (`analysis: none`)."""
    flights = table[table["record"] != "episode"]
    if not len(flights):
        return
    summary = flights.groupby(["variant", "algo", "record"], sort=False).agg(
        flights=("return", "size"), mean_return=("return", "mean"),
        mean_found=("detected", "mean"), mean_energy=("energy", "mean"))
    out = Table(title="mean over seeds and winds of each variant's flights")
    for col in ("variant", "algo", "flight", "flights", "return", "found", "energy %"):
        out.add_column(col, justify="left" if col in ("variant", "algo", "flight") else "right")
    for (variant, algo, record), row in summary.iterrows():
        out.add_row(str(variant), str(algo), str(record), str(int(row["flights"])),
                    f"{row['mean_return']:+.1f}", f"{row['mean_found']:.2f}",
                    f"{row['mean_energy']:.1f}")
    console.print(out)


def _print_run(name: str, report) -> None:
    from windscout.text import counted

    console.print(f"{name}: {counted(len(report.ran), 'cell')} run, "
                  f"{len(report.skipped)} already done"
                  + (f", [red]{len(report.failed)} failed[/]" if report.failed else ""))
    for label, why in report.rerun.items():
        console.print(f"  run again {label}: {why}")
    for label, error in report.failed.items():
        console.print(f"  [red]failed[/] {label}: {error}")


def _cell_progress():
    from contextlib import contextmanager

    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    @contextmanager
    def manager():
        bars: dict[str, int] = {}
        with Progress("[progress.description]{task.description}", BarColumn(),
                      MofNCompleteColumn(), TimeElapsedColumn(), console=console) as bar:
            def update(name: str, done: int, total: int) -> None:
                if name not in bars:
                    bars[name] = bar.add_task(f"cells of {name}", total=total)
                bar.update(bars[name], completed=done, total=total)

            yield update

    return manager()


COMMANDS = {"experiment": experiment_cmd, "reproduce": reproduce_cmd}


def register(app: typer.Typer) -> None:
    """Add this module's COMMANDS to the `windscout` app."""
    for name, command in COMMANDS.items():
        app.command(name)(command)
