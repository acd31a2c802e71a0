"""The checkout after `make test`: `.ci/check_clean` passes on a repo holding only the venv and
the tools' caches beyond what git tracks, and fails listing anything else (untracked or
git-ignored); `.ci/run` runs it after the tests. The Makefile says each setup step and job
before it starts, and skips the setup once the venv is installed."""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
CHECK = ROOT / ".ci" / "check_clean"
ALLOWED = [".venv/bin/python", ".venv/.installed", "src/pkg/__pycache__/m.cpython-311.pyc",
           "tests/__pycache__/t.pyc", ".pytest_cache/v/cache/lastfailed",
           ".hypothesis/examples/ab", ".ruff_cache/0.1/x", "src/pkg.egg-info/PKG-INFO"]

needs_git = pytest.mark.skipif(shutil.which("git") is None, reason="needs git")


def _repo(path: Path) -> Path:
    """A committed repo with windscout's .gitignore and the paths `make test` leaves."""
    path.mkdir()
    git = ["git", "-C", str(path), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "init", "-q"], check=True)
    shutil.copy(ROOT / ".gitignore", path / ".gitignore")
    for rel in ("src/pkg/m.py", "tests/test_m.py"):
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        (path / rel).write_text("x = 1\n")
    subprocess.run([*git, "add", "-A"], check=True)
    subprocess.run([*git, "commit", "-qm", "init"], check=True)
    for rel in ALLOWED:
        (path / rel).parent.mkdir(parents=True, exist_ok=True)
        (path / rel).write_text("")
    return path


def _check(repo: Path) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", str(CHECK), str(repo)], capture_output=True, text=True,
                          timeout=60)


@needs_git
def test_only_the_venv_and_the_caches_pass(tmp_path):
    result = _check(_repo(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    assert "checkout clean" in result.stdout


@needs_git
@pytest.mark.parametrize("left, listed", [
    ("runs/compare/agent.npz", "runs/"),  # git-ignored: plain `git status` would not show it
    ("fly.journal.jsonl", "fly.journal.jsonl"),  # untracked
    ("src/pkg/figure.png", "src/pkg/figure.png"),
    ("tests/.hypothesis/x", "tests/.hypothesis/"),  # a cache in the wrong place
    ("src/pkg/m.py", "src/pkg/m.py"),  # a tracked file changed
])
def test_anything_else_fails_and_is_listed(tmp_path, left, listed):
    repo = _repo(tmp_path / "r")
    (repo / left).parent.mkdir(parents=True, exist_ok=True)
    (repo / left).write_text("left behind\n")
    result = _check(repo)
    assert result.returncode == 1
    assert result.stderr.startswith("error: the tests left the checkout changed")
    assert [line[2:] for line in result.stderr.splitlines() if line.startswith("  ")] == [
        listed]  # that path alone: none of the allowed ones


@needs_git
def test_ci_run_fails_when_the_tests_leave_a_file(tmp_path):
    """`.ci/run` is `make test` then the check: with a `make` that leaves a run behind, it
    fails; with one that leaves nothing, it passes."""
    repo = _repo(tmp_path / "r")
    (repo / ".ci").mkdir()
    for name in ("run", "check_clean"):
        shutil.copy(ROOT / ".ci" / name, repo / ".ci" / name)
    git = ["git", "-C", str(repo), "-c", "user.name=t", "-c", "user.email=t@t"]
    subprocess.run([*git, "add", ".ci"], check=True)
    subprocess.run([*git, "commit", "-qm", "ci"], check=True)
    bin_ = tmp_path / "bin"
    bin_.mkdir()
    make = bin_ / "make"
    env = {**os.environ, "PATH": f"{bin_}{os.pathsep}{os.environ['PATH']}"}
    make.write_text("#!/bin/sh\n[ -z \"$LEAVE\" ] || { mkdir -p runs; touch runs/x; }\n")
    make.chmod(0o755)
    run = ["bash", str(repo / ".ci" / "run")]
    assert subprocess.run(run, env=env, capture_output=True, timeout=60).returncode == 0
    left = subprocess.run(run, env={**env, "LEAVE": "1"}, capture_output=True, text=True,
                          timeout=60)
    assert left.returncode == 1 and "  runs/\n" in left.stderr


needs_make = pytest.mark.skipif(shutil.which("make") is None, reason="needs make")

# Stands in for python3 (`-m venv DIR` makes a venv of stubs) and for the venv's python, pip,
# ruff, pytest and windscout: every command succeeds at once.
STUB = """#!/bin/sh
if [ "$1" = "-m" ] && [ "$2" = "venv" ]; then
    mkdir -p "$3/bin"
    for tool in python ruff windscout; do cp "$0" "$3/bin/$tool"; done
fi
exit 0
"""


def _make(folder: Path, target: str) -> list[str]:
    """The lines `make TARGET` prints, with the stub python in a copy of the Makefile (as
    from a shell: not as a sub-make of the `make test` that may be running this test)."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MAKELEVEL", "MFLAGS")}
    out = subprocess.run(["make", target, f"PYTHON={folder / 'python3'}", "WORKERS=3"],
                         cwd=folder, env=env, capture_output=True, text=True, timeout=60,
                         check=True)
    return out.stdout.splitlines()


@needs_make
def test_make_says_each_setup_step_then_its_job_and_skips_the_setup_once_done(tmp_path):
    for name in ("Makefile", "pyproject.toml"):
        shutil.copy(ROOT / name, tmp_path / name)
    (tmp_path / "python3").write_text(STUB)
    (tmp_path / "python3").chmod(0o755)
    setup = ["creating the virtual environment .venv", "upgrading pip in .venv",
             "installing windscout and its test extra", "installing the mavsdk extra"]
    jobs = ["running the linter", "running the tests on 3 workers"]
    first = _make(tmp_path, "test")
    assert len(first) == len(setup + jobs), first
    assert all(line.startswith(f"make: {step}") for line, step in zip(first, setup + jobs))
    again = _make(tmp_path, "test")  # installed: straight to the jobs, nothing else said
    assert len(again) == len(jobs) and all(line.startswith(f"make: {step}")
                                           for line, step in zip(again, jobs)), again
    assert _make(tmp_path, "run") == ["make: running reproduce --quick → runs/reproduce-quick"]
