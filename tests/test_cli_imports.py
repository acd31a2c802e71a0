"""A command line that answers at once (issue 27, item 6): `windscout --help`, a command's
help and an argument error load none of the heavy libraries, beyond what Typer itself loads
for the same request in a bare app; `import windscout` is cheap and still registers the
Gymnasium ids in either order of the imports. Each case runs in a fresh interpreter."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("numpy", "pandas", "pyarrow", "scipy", "numba", "gymnasium", "pydantic", "yaml",
         "matplotlib", "shapely", "pyproj", "ortools", "cv2")
# Runs ARGV through windscout's entry point (`cli.run`) or through the bare app in FOLDER,
# output captured, and prints its exit code, output and which HEAVY modules it loaded.
PROBE = textwrap.dedent("""
    import contextlib, io, json, sys
    heavy, where, argv = json.loads(sys.argv[1]), sys.argv[2], sys.argv[3:]
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        if where == "windscout":
            import typer
            from windscout.cli import app, run
            typer.main.get_command(app)
            code = run(argv)
        else:
            sys.path.insert(0, where)
            from bare_app import app
            try:
                app(argv, prog_name="windscout")
            except SystemExit as exc:
                code = exc.code
    print(json.dumps({"code": code, "out": out.getvalue(), "err": err.getvalue(),
                      "heavy": [m for m in heavy if m in sys.modules]}))
""")
# A bare Typer app with a command of each kind the cases ask for: Typer's own imports for
# the same request are the floor (Typer 0.29 coerces every option value with pydantic).
BARE_APP = textwrap.dedent("""
    from pathlib import Path
    from typing import Annotated

    import typer

    app = typer.Typer(no_args_is_help=True, add_completion=False)

    @app.callback()
    def root(version: Annotated[bool, typer.Option("--version")] = False) -> None:
        pass

    @app.command("plan")
    def plan(field: Path, wind: Annotated[str, typer.Option()]) -> None:
        pass

    @app.command("train")
    def train(scenario: str, episodes: Annotated[int | None, typer.Option()] = None) -> None:
        pass
""")


def _env() -> dict[str, str]:
    path = os.pathsep.join(p for p in (str(ROOT / "src"), os.environ.get("PYTHONPATH")) if p)
    return {**os.environ, "PYTHONPATH": path}


def _python(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, *args], capture_output=True, text=True,
                          env=_env(), timeout=120, check=False)


def _probe(where: str, *argv: str) -> dict:
    proc = _python("-c", PROBE, json.dumps(HEAVY), where, *argv)
    assert proc.returncode == 0, proc.stderr[-2000:]
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def bare(tmp_path_factory) -> str:
    folder = tmp_path_factory.mktemp("bare")
    (folder / "bare_app.py").write_text(BARE_APP)
    return str(folder)


@pytest.mark.parametrize("argv", [["--help"], ["plan", "--help"], ["train", "--help"]],
                         ids=" ".join)
def test_help_loads_nothing_heavy_beyond_typer(argv, bare):
    ours, floor = _probe("windscout", *argv), _probe(bare, *argv)
    assert ours["code"] == 0 and floor["code"] == 0, ours["err"]
    assert "Usage" in ours["out"] and "--help" in ours["out"]
    assert set(ours["heavy"]) <= set(floor["heavy"]), ours["heavy"]
    assert "eq:" not in ours["out"]  # the settings' equation labels are words (train --help)
    if argv == ["--help"]:
        assert ours["heavy"] == []


@pytest.mark.parametrize("argv", [["plan"], ["plan", "field.geojson"],
                                  ["train", "nosuch", "--episodes", "x"]], ids=" ".join)
def test_an_argument_error_loads_nothing_heavy_beyond_typer(argv, bare):
    ours, floor = _probe("windscout", *argv), _probe(bare, *argv)
    assert ours["code"] == 2 and ours["err"].startswith("error: ") and ours["out"] == ""
    assert ours["err"].count("\n") == 1
    assert set(ours["heavy"]) <= set(floor["heavy"]), ours["heavy"]


def test_import_windscout_loads_nothing_heavy_and_its_names_on_first_use():
    proc = _python("-c", textwrap.dedent(f"""
        import sys
        import windscout, windscout.config
        assert [m for m in {HEAVY!r} if m in sys.modules] == [], "heavy on import"
        assert isinstance(windscout.ConfigError("x"), windscout.WindscoutError)
        for name in windscout.config.__all__:
            getattr(windscout.config, name)
        assert windscout.load_scenario("planar-5x5").name == "planar-5x5"
        assert windscout.ScenarioConfig is windscout.config.ScenarioConfig
        assert "planar-5x5" in windscout.preset_names()
        assert callable(windscout.evaluate_policy)
        assert set(windscout.__all__) <= set(dir(windscout))
        try:
            windscout.nosuch
        except AttributeError as exc:
            assert "nosuch" in str(exc)
        else:
            raise AssertionError("windscout.nosuch resolved")
        print("ok")
    """))
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]


REGISTERED = textwrap.dedent("""
    from gymnasium.envs.registration import registry
    from windscout.config import preset_names
    ids = sorted(k for k in registry if k.startswith("windscout/"))
    expected = sorted(["windscout/Survey-v0", *(f"windscout/{n}-v0" for n in preset_names())])
    assert ids == expected, ids
""")


@pytest.mark.parametrize("imports", [
    "import gymnasium as gym, windscout",  # the README's order
    "import windscout\nimport gymnasium as gym",  # gymnasium after windscout: the hook
    "import windscout\nimport gymnasium.envs.registration\nimport gymnasium as gym",
    "import windscout, importlib\nimportlib.reload(windscout)\nimport gymnasium as gym",
], ids=["gymnasium first", "windscout first", "a gymnasium submodule first", "reloaded"])
def test_the_environments_are_registered_in_either_order_of_the_imports(imports):
    proc = _python("-c", imports + "\n" + REGISTERED + textwrap.dedent("""
        import sys
        env = gym.make("windscout/planar-5x5-v0")
        obs, info = env.reset(seed=0)
        env.close()
        vec = gym.make_vec("windscout/planar-5x5-v0", num_envs=2)
        assert vec.reset(seed=0)[0].shape[0] == 2
        vec.close()
        assert gym.__spec__.loader is gym.__loader__  # gymnasium's own loader, put back
        assert not [f for f in sys.meta_path if type(f).__module__ == "windscout"]
        print("ok")
    """))
    assert proc.returncode == 0 and proc.stdout.strip() == "ok", proc.stderr[-2000:]


def test_python_m_windscout_answers_help():
    proc = _python("-m", "windscout", "--help")
    assert proc.returncode == 0, proc.stderr
    assert "plan" in proc.stdout and "train" in proc.stdout and proc.stderr == ""
