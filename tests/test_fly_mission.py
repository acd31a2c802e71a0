"""`windscout fly mission` (issue #12 item 7): an exported mission's sorties flown on rotorpy,
the flown energy beside `windscout score`'s prediction, leg by leg; bad input exits 2.

The field is tiny (80 m x 50 m, planned at 10 m: lanes of a few tens of metres) and only the
first legs of the sortie are flown, so the rotorpy flight takes seconds."""

from __future__ import annotations

import json
import math
import sys

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests.cli_run import cli, table_rows
from tests.mission_fields import run_main, small_field
from windscout.cli import main
from windscout.errors import WindscoutError
from windscout.flight.mission_fly import backend_scenario, mission_files, wind_level
from windscout.flight.rotorpy_backend import flight_wind
from windscout.flight.run import MISSION_LOG_FILE, SUMMARY_FILE
from windscout.mission.wind import Wind
from windscout.physics.vehicle import load_vehicle

WIND = "6@270"
MAX_LEGS = 3


@pytest.fixture(scope="module")
def planned(tmp_path_factory):
    root = tmp_path_factory.mktemp("fly-mission")
    field = small_field(root / "field.geojson", 80.0, 50.0, (0.0, -40.0))
    # the paper's camera (no trigger interval): the Zenmuse X3 at 10 m would cap the survey at
    # 1.9 m/s, which rotorpy's quad cannot hold into the 6 m/s wind
    assert run_main("plan", str(field), "--wind", WIND, "--altitude", "10", "--camera",
                    "paper", "--out", str(root / "mission")) == 0
    return root, field, root / "mission"


def _run(monkeypatch, capsys, *args: str) -> tuple[int, str, str]:
    monkeypatch.setattr(sys, "argv", ["windscout", *args])
    code = 0
    try:
        main()
    except SystemExit as exc:
        code = int(exc.code or 0)
    captured = capsys.readouterr()
    return code, captured.out, captured.err


def test_flown_beside_predicted_per_sortie_and_leg(planned, monkeypatch, capsys):
    root, field, mission = planned
    out, doc_file, score_file = root / "fly", root / "fly.json", root / "score.json"
    code, text, _ = _run(monkeypatch, capsys, "fly", "mission", str(mission), "--field",
                         str(field), "--wind", WIND, "--backend", "rotorpy", "--max-legs",
                         str(MAX_LEGS), "--out", str(out), "--json", str(doc_file))
    assert code == 0, text
    assert f"the first {MAX_LEGS} legs of each sortie" in text and "rotorpy-paper-quad" in text
    doc = json.loads(doc_file.read_text())
    assert json.loads((out / SUMMARY_FILE).read_text()) == doc
    assert doc["max_legs"] == MAX_LEGS and doc["vehicle"] == "rotorpy-paper-quad"
    # The prediction is `windscout score`'s, for the same file and vehicle, leg by leg.
    sortie_files = sorted(mission.glob("mission-sortie-*.plan"))
    assert [s["file"] for s in doc["sorties"]] == [p.name for p in sortie_files]
    scored = cli("score", str(sortie_files[0]), "--field", str(field), "--wind", WIND,
                 "--vehicle", "rotorpy-paper-quad", "--json", str(score_file))
    assert scored.returncode == 0, scored.stderr
    score = json.loads(score_file.read_text())
    # Printed per sortie (one here): score's own energy Wh for the file, the prediction and
    # the flight over the legs flown, their ratio, and where the numbers come from.
    [row] = table_rows(text)
    assert row["score Wh"] == table_rows(scored.stdout)[0]["energy Wh"]
    whole = cli("score", str(mission), "--field", str(field), "--wind", WIND, "--vehicle",
                "rotorpy-paper-quad")  # the folder: its mission.plan, the same sorties
    assert whole.returncode == 0 and table_rows(whole.stdout)[0]["energy Wh"] == row["score Wh"]
    assert row["legs flown"] == f"{MAX_LEGS}/{doc['sorties'][0]['legs_total']}"
    assert row["flown/predicted"] == f"{doc['sorties'][0]['flown_over_predicted']:.3f}"
    words = " ".join(text.split())
    assert (f"score Wh: `windscout score {mission} --field {field} --wind {WIND} --vehicle "
            "rotorpy-paper-quad`'s energy Wh for the same sortie") in words
    assert ("flown/predicted: predicted is the rotorpy-paper-quad profile's energy model, "
            "flown what rotorpy measured, rotorpy's electrical energy") in words
    first = doc["sorties"][0]
    assert first["legs_total"] == len([g for g in score["legs"] if g["sortie"] == 1])
    assert first["legs_flown"] == MAX_LEGS == len(first["legs"])
    assert first["sortie_predicted_wh"] == score["sortie_figures"][0]["energy_wh"]  # score's rule
    for flown, scored in zip(first["legs"], score["legs"], strict=False):
        assert flown["predicted_wh"] == pytest.approx(scored["energy_wh"], abs=1e-6)
        assert flown["kind"] == scored["kind"]
        assert flown["flown_wh"] > 0 and flown["end_error_m"] < 1.0  # the leg was flown
    assert first["predicted_wh"] == pytest.approx(
        sum(g["energy_wh"] for g in score["legs"][:MAX_LEGS]), abs=1e-5)
    assert first["flown_wh"] == pytest.approx(sum(g["flown_wh"] for g in first["legs"]),
                                              abs=1e-5)
    # The model's time of a leg (rest to rest: ramps, the dwell at its end) is the time
    # rotorpy took, to a second.
    for leg in first["legs"]:
        assert leg["flown_s"] == pytest.approx(leg["predicted_s"], abs=1.0)
    # The Parquet log holds the same legs.
    log = pd.read_parquet(out / MISSION_LOG_FILE)
    assert len(log) == sum(s["legs_flown"] for s in doc["sorties"])
    np.testing.assert_allclose(log["flown_wh"][:MAX_LEGS], [g["flown_wh"] for g in first["legs"]],
                               atol=1e-6)
    np.testing.assert_allclose(log["flown_wh"] / log["predicted_wh"],
                               log["flown_over_predicted"])


def test_bad_input_exits_2_with_one_line(planned, monkeypatch, capsys):
    root, field, mission = planned
    common = ("--field", str(field), "--out", str(root / "never"))
    cases = {  # the mission, then its options
        "no such file": (str(root / "nothing.plan"), "--wind", WIND, *common),
        "not a QGroundControl plan": (str(field), "--wind", WIND, *common),
        "speed 45 m/s outside": (str(mission), "--wind", "45@270", *common),
        "direction 400 outside 0-360": (str(mission), "--wind", "6@400", *common),
        "unknown flight backend 'warp'": (str(mission), "--wind", WIND, "--backend", "warp",
                                          *common),
        "flies on rotorpy only": (str(mission), "--wind", WIND, "--backend", "grid", *common),
        "Missing option '--field'": (str(mission), "--wind", WIND, "--backend", "rotorpy",
                                     "--out", str(root / "never")),
    }
    for message, (path, *args) in cases.items():
        code, out, err = _run(monkeypatch, capsys, "fly", "mission", path, "--backend",
                              "rotorpy", *args)
        assert code == 2, (message, out, err)
        lines = [line for line in err.splitlines() if line.strip()]
        assert len(lines) == 1 and lines[0].startswith("error: "), (message, err)
        assert message in lines[0], (message, lines[0])
    # the old spelling still runs, after one line of warning: its own refusal of a missing field
    code, out, err = _run(monkeypatch, capsys, "fly", "--backend", "rotorpy", "--mission",
                          str(mission), "--wind", WIND, "--out", str(root / "never"))
    warning, error = err.splitlines()
    assert code == 2 and warning.startswith("warning: `windscout fly --mission DIR` is "
                                            "deprecated"), err
    assert "use `windscout fly mission DIR`" in warning
    assert error.startswith("error: --mission needs --field"), err
    assert not (root / "never").exists()


def test_the_mission_files_of_a_folder_are_its_sorties_in_order(tmp_path):
    for n in (10, 2, 1):
        (tmp_path / f"mission-sortie-{n}.plan").write_text("{}")
        (tmp_path / f"mission-sortie-{n}.waypoints").write_text("")
    (tmp_path / "mission.plan").write_text("{}")
    assert [p.name for p in mission_files(tmp_path)] == [
        "mission-sortie-1.plan", "mission-sortie-2.plan", "mission-sortie-10.plan"]
    assert mission_files(tmp_path / "mission.plan") == [tmp_path / "mission.plan"]
    only = tmp_path / "only"
    only.mkdir()
    (only / "mission.plan").write_text("{}")
    assert mission_files(only) == [only / "mission.plan"]
    with pytest.raises(WindscoutError, match="no mission-sortie-N.plan"):
        empty = tmp_path / "empty"
        empty.mkdir()
        mission_files(empty)
    with pytest.raises(WindscoutError, match="no such file"):
        mission_files(tmp_path / "missing")


@settings(max_examples=30, deadline=None)
@given(speed=st.floats(0.0, 20.0), from_deg=st.floats(0.0, 360.0),
       height=st.none() | st.floats(2.0, 50.0), z=st.floats(1.0, 120.0))
def test_the_backend_flies_in_the_forecast_wind(speed, from_deg, height, z):
    """The forecast S@D(/H) mapped to the backend's scenario blows, at every height, the
    vector the mission model plans with."""
    wind = Wind(speed, from_deg, height)
    cfg = backend_scenario(load_vehicle("rotorpy-paper-quad"), wind)
    field = flight_wind(cfg.wind, wind_level(wind), cfg.uav.ground_speed_mps)
    blown = field.update(0.0, np.array([3.0, -7.0, z]))
    np.testing.assert_allclose(blown[:2], wind.at_height(np.array([z]))[0], atol=1e-9)
    assert blown[2] == 0.0
    assert math.isclose(cfg.uav.ground_speed_mps, 22.0)
