"""A cell function that fails for SARSA cells, to test the runner's retry and isolation."""

from __future__ import annotations

from windscout.experiments.cells import run_cell as real_run_cell


def run_cell(spec):
    if spec["algo"] == "sarsa":
        raise RuntimeError("deliberate failure")
    return real_run_cell(spec)
