"""The AirSim commands of the `windscout` CLI (registered by `windscout.cli`).

    windscout airsim-fake planar-5x5                  serve the fake AirSim on 127.0.0.1:41451
    windscout airsim-fake exploration-630 --layout 3 --port 41452
    windscout airsim-fake planar-5x5 --response-s 0.5       a vehicle that lags and drifts
    windscout airsim-settings planar-5x5 --out ~/Documents/AirSim/settings.json

The fake (`flight.airsim_fake`) speaks AirSim's msgpack-rpc, flies first-order kinematics in
sim time and renders the scenario's balls with windscout's renderer, so `windscout fly
--backend airsim` runs from another terminal exactly as against AirSim/Colosseum.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from windscout import cli_options as opts
from windscout.config import check_layout


def airsim_fake_cmd(
    scenario: opts.ScenarioArg,
    layout: Annotated[int, typer.Option(min=0, help="Goal layout index the fake renders.")] = 0,
    port: Annotated[int, typer.Option(
        min=1, max=65535, help="Loopback port to serve on (AirSim's is 41451).")] = 41451,
    response_s: Annotated[float, typer.Option(
        "--response-s", min=0.0, help="The vehicle's velocity time constant in seconds: 0 "
        "flies the commanded lines exactly, 0.5 lags, cuts corners and overshoots a little "
        "(frames off the plan's poses, energy off the grid's).")] = 0.0,
    set_: opts.SetOption = None,
) -> None:
    """Serve a fake AirSim/Colosseum on 127.0.0.1 for `windscout fly --backend airsim`: the
    scenario's balls, rendered by windscout's renderer, under a vehicle that flies the
    commanded paths in sim time (AirSim's clock paused and stepped). Ctrl-C stops it."""
    from windscout.flight.airsim_fake import FakeAirSim

    cfg = opts.scenario_from_cli(scenario, set_)
    check_layout(cfg, layout)
    fake = FakeAirSim(cfg, layout, port=port, response_s=response_s).start()
    opts.console.print(f"fake AirSim for {cfg.name} (layout {layout}) on 127.0.0.1:{fake.port};"
                       " Ctrl-C stops it")
    try:
        fake.serve_forever()
    except KeyboardInterrupt:
        opts.console.print("stopped")


def airsim_settings_cmd(
    scenario: opts.ScenarioArg,
    out: Annotated[Path | None, typer.Option(
        help="Write the settings here (e.g. ~/Documents/AirSim/settings.json); default: "
        "print them.")] = None,
    vehicle_name: Annotated[str, typer.Option(help="The vehicle's name in AirSim.")] = "drone",
    camera_name: Annotated[str, typer.Option(
        help="The downward camera's name (the backend's camera_name).")] = "bottom_center",
    set_: opts.SetOption = None,
) -> None:
    """AirSim's settings.json for `windscout fly --backend airsim` on SCENARIO: a
    SimpleFlight multirotor, the steppable clock the backend steps, and a downward,
    gimbal-stabilised camera whose Scene, DepthPerspective and Segmentation streams have the
    scenario's camera size and field of view (docs/model.md §3)."""
    import json

    from windscout.files import write_text
    from windscout.flight.airsim_backend import airsim_settings

    cfg = opts.scenario_from_cli(scenario, set_)
    text = json.dumps(airsim_settings(cfg, vehicle_name, camera_name), indent=2) + "\n"
    if out is None:
        typer.echo(text, nl=False)
        return
    write_text(out, text)
    opts.console.print(f"wrote {out}")


def register(app: typer.Typer) -> None:
    app.command("airsim-fake")(airsim_fake_cmd)
    app.command("airsim-settings")(airsim_settings_cmd)
