"""Cell functions that fail, to test the runner's retry and isolation: module-level
functions, so they pickle by reference into a process pool or a Ray worker."""

from __future__ import annotations

import os
from pathlib import Path

from windscout.experiments.cells import run_cell as real_run_cell

ATTEMPTS_DIR = "WINDSCOUT_TEST_ATTEMPTS"  # environment: where `flaky_cell` counts attempts


def run_cell(spec):
    if spec["algo"] == "sarsa":
        raise RuntimeError("deliberate failure")
    return real_run_cell(spec)


def flaky_cell(spec):
    """Fails the first attempt at every cell, runs the second; each attempt appends a line to
    $WINDSCOUT_TEST_ATTEMPTS/<algo>-<seed> (workers inherit the environment)."""
    log = Path(os.environ[ATTEMPTS_DIR]) / f"{spec['algo']}-{spec['seed']}"
    with open(log, "a") as fh:
        fh.write("attempt\n")
    if len(log.read_text().splitlines()) == 1:
        raise RuntimeError("deliberate first-attempt failure")
    return real_run_cell(spec)
