"""The AirSim stand-in command of the `windscout` CLI (registered by `windscout.cli`).

    windscout airsim-fake planar-5x5                  serve the fake AirSim on 127.0.0.1:41451
    windscout airsim-fake exploration-630 --layout 3 --port 41452
    windscout airsim-fake planar-5x5 --response-s 0.5       a vehicle that lags and drifts

The fake (`flight.airsim_fake`) speaks AirSim's msgpack-rpc, flies first-order kinematics in
sim time and renders the scenario's balls with windscout's renderer, so `windscout fly
--backend airsim` runs from another terminal exactly as against AirSim/Colosseum.
"""

from __future__ import annotations

from typing import Annotated

import typer

from windscout import cli_options as opts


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
    fake = FakeAirSim(cfg, layout, port=port, response_s=response_s).start()
    opts.console.print(f"fake AirSim for {cfg.name} (layout {layout}) on 127.0.0.1:{fake.port};"
                       " Ctrl-C stops it")
    try:
        fake.serve_forever()
    except KeyboardInterrupt:
        opts.console.print("stopped")


def register(app: typer.Typer) -> None:
    app.command("airsim-fake")(airsim_fake_cmd)
