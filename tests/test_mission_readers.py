"""Every mission file `windscout plan` writes, through the readers real tools fly them with:
MAVSDK's MissionRaw importers (its QGroundControl importer for .plan, its Mission Planner
importer for .waypoints) and pymavlink's waypoint loader, to the same items.

MissionRaw needs a connected autopilot: a pymavlink heartbeat (a PX4 quadrotor, as the files
say) goes to MAVSDK over loopback UDP for as long as the module's tests run. The `mavsdk`
extra is installed by `make mavsdk`, which `make test` runs; nothing here is skipped."""

from __future__ import annotations

import json
import math
import socket
import threading

import numpy as np
import pytest
from mavsdk import ComponentType, Configuration, Mavsdk
from mavsdk.plugins.mission_raw.mission_raw import MissionRaw
from pymavlink import mavutil, mavwp

from tests.mission_fields import EXAMPLE, l_field, plan_items, run_main

FRAME_MISSION = 2  # MAV_FRAME_MISSION: params 5-7 are not coordinates


@pytest.fixture(scope="module")
def mission_raw():
    """MAVSDK's MissionRaw plugin on a 'vehicle' that is a pymavlink heartbeat over UDP."""
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    sdk = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    assert int(sdk.add_any_connection(f"udpin://127.0.0.1:{port}")) == 0
    stop = threading.Event()
    link = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=1,
                                      source_component=1)

    def beat():
        while not stop.is_set():
            link.mav.heartbeat_send(mavutil.mavlink.MAV_TYPE_QUADROTOR,
                                    mavutil.mavlink.MAV_AUTOPILOT_PX4, 0, 0, 0)
            stop.wait(0.2)

    thread = threading.Thread(target=beat, daemon=True)
    thread.start()
    try:
        system = sdk.first_autopilot(10.0)
        assert system is not None, "MAVSDK saw no autopilot on the loopback heartbeat"
        yield MissionRaw(system)
    finally:
        stop.set()
        thread.join(timeout=5)
        link.close()
        sdk.destroy()


@pytest.fixture(scope="module")
def missions(tmp_path_factory):
    """Mission folders of both kinds of file content: the example field on the M100 and its
    Zenmuse X3 in wind (thirteen sorties, surveys, no-fly areas); an L field with a farmstead
    flown fast into the wind with the paper's camera (legs the wind caps, their own speed
    items, QGC's manual camera)."""
    root = tmp_path_factory.mktemp("readers")
    out = []
    for name, field, args in (
            ("example", EXAMPLE, ["--wind", "8@250"]),
            ("l-field", l_field(root / "l.geojson"), ["--wind", "9@90", "--camera", "paper",
                                                      "--speed", "14"])):
        folder = root / name
        assert run_main("plan", str(field), *args, "--out", str(folder)) == 0
        out.append(folder)
    return out


def _plans(missions):
    return [p for m in missions for p in sorted(m.glob("*.plan"))]


def _waypoint_files(missions):
    return [p for m in missions for p in sorted(m.glob("*.waypoints"))]


def _same_float(a: float, b: float | None) -> bool:
    """A float32 of the reader against the file's number (None/NaN: "not set")."""
    if b is None or (isinstance(b, float) and math.isnan(b)):
        return math.isnan(a)
    return np.float32(a) == np.float32(b)


def _c_round(x: float) -> int:
    """C's round(), half away from zero, as MAVSDK's importer rounds degrees x 1e7 (Python's
    round() goes to even: 519852418.5 -> ...418 where MAVSDK reads ...419)."""
    return int(math.copysign(math.floor(abs(x) + 0.5), x))


def _check_items(got, items, coordinate_tol: int):
    """MAVSDK's items against the file's: command, frame, params 1-4, x/y (1e7 degrees,
    or the raw number in MAV_FRAME_MISSION) and z."""
    assert [g.command for g in got] == [it["command"] for it in items]
    for k, (g, it) in enumerate(zip(got, items)):
        p = it["params"]
        assert g.seq == k and g.frame == it["frame"] and g.autocontinue == 1
        assert all(_same_float(v, w) for v, w in zip((g.param1, g.param2, g.param3,
                                                      g.param4), p[:4])), (k, g, p)
        if it["frame"] == FRAME_MISSION:
            assert (g.x, g.y) == (int(p[4]), int(p[5]))
        else:
            assert abs(g.x - _c_round(p[4] * 1e7)) <= coordinate_tol
            assert abs(g.y - _c_round(p[5] * 1e7)) <= coordinate_tol
        assert _same_float(g.z, p[6])


def test_every_written_file_reads_back_to_its_items(missions, mission_raw):
    """One test (the missions are planned once): MAVSDK's two importers, then pymavlink."""
    _mavsdk_imports_every_plan(missions, mission_raw)
    _mavsdk_imports_every_waypoints_file(missions, mission_raw)
    _pymavlink_loads_every_waypoints_file(missions)


def _mavsdk_imports_every_plan(missions, mission_raw):
    plans = _plans(missions)
    assert len(plans) >= 6
    surveys = 0
    for path in plans:
        doc = json.loads(path.read_text())
        surveys += sum(it["type"] == "ComplexItem" for it in doc["mission"]["items"])
        imported = mission_raw.import_qgroundcontrol_mission(str(path))
        _check_items(imported.mission_items, plan_items(doc), coordinate_tol=0)
        fence = imported.geofence_items  # the no-fly areas, vertex by vertex
        polygons = doc["geoFence"]["polygons"]
        assert len(fence) == sum(len(p["polygon"]) for p in polygons)
        assert all(f.command == mavutil.mavlink.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_EXCLUSION
                   for f in fence)
    assert surveys >= len(plans) // 2  # the survey ComplexItems were read, not skipped


def _mavsdk_imports_every_waypoints_file(missions, mission_raw):
    files = _waypoint_files(missions)
    assert len(files) >= 4
    for wpl in files:
        imported = mission_raw.import_mission_planner_mission(str(wpl)).mission_items
        plan = json.loads(wpl.with_suffix(".plan").read_text())
        lat, lon, _ = plan["mission"]["plannedHomePosition"]
        home = imported[0]  # QGC WPL's row 0 is home
        assert (home.command, home.frame) == (16, 0)
        assert abs(home.x - lat * 1e7) <= 1 and abs(home.y - lon * 1e7) <= 1
        items = plan_items(plan)
        for g in imported[1:]:
            g.seq -= 1
        # the .waypoints file has 8 decimals of a degree, the .plan 9: one unit of 1e-7
        _check_items(imported[1:], items, coordinate_tol=1)


def _pymavlink_loads_every_waypoints_file(missions):
    for wpl in _waypoint_files(missions):
        loader = mavwp.MAVWPLoader()
        loader.load(str(wpl))
        items = plan_items(json.loads(wpl.with_suffix(".plan").read_text()))
        loaded = [loader.wp(i) for i in range(1, loader.count())]
        assert [w.command for w in loaded] == [it["command"] for it in items]
        for w, it in zip(loaded, items):
            p = it["params"]
            assert w.frame == it["frame"]
            got = (w.param1, w.param2, w.param3, w.param4, w.x, w.y, w.z)
            for a, b in zip(got, p):
                assert (math.isnan(a) if b is None else a == pytest.approx(b, abs=1e-8))
