"""The `windscout` command line, thin: each command parses its arguments, calls the service
that does the work (in the package of that work) and prints what it returned.

    python -m windscout --help           or the console script `windscout`
    from windscout.cli import run        run(["plan", "field.geojson", "--wind", "8@250",
                                               "--out", "runs/m"]) -> exit code

One module per command group; the services they call:

| module           | commands                                   | services                      |
|------------------|--------------------------------------------|-------------------------------|
| `root.py`        | the app, `run`/`main`: exit codes, SIGTERM | -                             |
| `help.py`        | how every help renders (`teach`)           | -                             |
| `common.py`      | shared options and helpers (all public)    | config                        |
| `scenarios.py`   | scenarios, show, render, demo              | config, viz, env              |
| `learn.py`       | train, evaluate, coverage, compare, optimum| agents, planners              |
| `experiments.py` | experiment, reproduce                      | experiments                   |
| `mission.py`     | plan, score                                | mission.service               |
| `energy.py`      | energy fit, energy check, calibrate        | energy, flight.calibrate      |
| `flight.py`      | fly agent / mission / recover, airsim-fake,| flight.run, flight.airsim_*   |
|                  | airsim-settings                            |                               |

Where the three that could go elsewhere went, and why: `optimum` is in learn.py, because it
is the clairvoyant reference every table of that group prints beside its flights (the "gap %"
column) and writes the same rollout document; `calibrate` is in energy.py, because its
product is a vehicle profile fitted exactly as `energy fit` fits one, printed with the same
tables (that it flies rotorpy to get its logs is the service's business, `flight.calibrate`);
`airsim-fake` and `airsim-settings` are in flight.py, because they exist to serve
`fly agent --backend airsim`.

Rules: no command module imports another's names (what two share is in `common.py`, public);
a service never imports `cli`; the one SIGTERM handler is `root.sigterm_raises`, around every
command. Exit codes: 0 done, 1 failed cells, 2 bad input (one line "error: ..." on stderr),
3-6 a flight fault (`fly`), 130 Ctrl-C, 141 stdout closed by its reader (`| head`: the rest
is dropped quietly, `root.PIPE_CLOSED`), 143 SIGTERM.

Help: every command's docstring is its `--help`. Its first paragraph is the one line the
command lists show; the next say what it does and what it writes; the last is one example,
a command line that runs as written from the checkout, as click's literal paragraph:

    \\b
    Example:
        windscout train planar-5x5 --episodes 2000 --out runs/q

`help.teach` reflows the paragraphs to the terminal (tests/test_help_render.py renders every
help at 80 and 200 columns and parses every example through the command tree).
"""

from windscout.cli.root import app, main, run

# `windscout --help` and a usage error answer without numpy, pydantic, numba or gymnasium
# (tests/test_cli_imports.py, benchmarks/bench_cli.py): the command modules import services
# inside the commands, take the values their options state from light modules
# (agents/fields.py, config/limits.py, mission/limits.py, planners/names.py,
# flight/outputs.py), and have no `from __future__ import annotations` (Typer reads every
# command's annotations at each start; as strings they would be compiled every time).
__all__ = ["app", "main", "run"]
