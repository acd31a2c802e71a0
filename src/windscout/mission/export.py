"""The files a mission is flown and looked at with: QGroundControl .plan, MAVLink "QGC WPL 110"
.waypoints, GeoJSON, KML and a PNG map.

A path (n, 3) from home on the ground to home on the ground, with camera flags per leg,
becomes MAVLink mission items: 22 take-off (to the first altitude), 178 the survey's ground
speed (and another 178 wherever the speed a leg is commanded at changes: the wind caps it on
some headings), 205 gimbal to nadir, 16 waypoints (frame 3: altitude relative to home), 206
camera trigger distance on at the start of each camera leg and 0 at its end, 20 return to
launch (which flies the last waypoint's straight line home, kept clear of no-fly areas by the
path). A null yaw (param 4 of 16 and 22: keep the heading) stays null in the .plan and is NaN
in the .waypoints file, as QGroundControl writes it.

In the .plan, each sortie's stretch from its first camera trigger to its last is a
QGroundControl survey (a `ComplexItem` of type survey, version 5: its `CameraCalc` block with
the camera, altitude, overlaps and trigger distance, its photo count `CameraShots` and the
items themselves in `TransectStyleComplexItem.Items`, which QGC flies as loaded); the rest are
`SimpleItem`s. `cruiseSpeed` and `hoverSpeed` are the survey's speed (QGC times a multirotor's
legs at `hoverSpeed`). The no-fly areas go in the geoFence as exclusion polygons.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from windscout.files import atomic_write, write_text
from windscout.mission.camera import photo_count
from windscout.mission.field import Field, polygons_of

CMD_WAYPOINT = 16
CMD_RTL = 20
CMD_LAND = 21
CMD_TAKEOFF = 22
CMD_SPEED = 178
CMD_MOUNT = 205
CMD_TRIGGER_DISTANCE = 206
FRAME_GLOBAL = 0
FRAME_MISSION = 2
FRAME_RELATIVE = 3
NAV_COMMANDS = (CMD_WAYPOINT, CMD_TAKEOFF, CMD_LAND)
FIRMWARE_PX4 = 12  # MAV_AUTOPILOT_PX4; the items are the common MAVLink set ArduPilot flies too
VEHICLE_QUAD = 2  # MAV_TYPE_QUADROTOR
_SAME_M = 1e-6


def mission_items(field: Field, xyz: np.ndarray, camera: np.ndarray, speed_mps: float,
                  trigger_m: float, leg_speeds_mps: np.ndarray | None = None) -> list[dict]:
    """MAVLink items (command, frame, 7 params with lat/lon/alt in 4..6) flying the path;
    `leg_speeds_mps` (n-1,): the ground speed each leg is commanded at (NaN: unchanged; None:
    `speed_mps` throughout), a 178 item wherever it changes."""
    lonlat = field.to_lonlat(xyz[:, :2])
    home = xyz[0]
    if xyz[0][2] != 0 or len(xyz) < 3 or np.hypot(*(xyz[1, :2] - home[:2])) > _SAME_M:
        raise ValueError("a mission path starts on the ground at home and climbs there first")
    end = len(xyz)
    if np.hypot(*(xyz[-1, :2] - home[:2])) < _SAME_M and xyz[-1, 2] == 0:
        end -= 1  # RTL lands
        if np.hypot(*(xyz[end - 1, :2] - home[:2])) < _SAME_M:
            end -= 1  # and flies home first
    items = [_item(CMD_TAKEOFF, FRAME_RELATIVE, [0, 0, 0, None], lonlat[0], xyz[1, 2]),
             _item(CMD_SPEED, FRAME_MISSION, [1, speed_mps, -1, 0, 0, 0, 0]),
             _item(CMD_MOUNT, FRAME_MISSION, [-90, 0, 0, 0, 0, 0, 2])]
    speed = [float(speed_mps)]

    def set_speed(leg: int) -> None:
        want = float(leg_speeds_mps[leg]) if leg_speeds_mps is not None else speed[0]
        if np.isfinite(want) and abs(want - speed[0]) > 1e-9:
            items.append(_item(CMD_SPEED, FRAME_MISSION, [1, want, -1, 0, 0, 0, 0]))
            speed[0] = want

    set_speed(1)
    on = False
    for j in range(2, end):
        items.append(_item(CMD_WAYPOINT, FRAME_RELATIVE, [0, 0, 0, None], lonlat[j], xyz[j, 2]))
        want = bool(camera[j]) if j < len(camera) else False
        if want != on:
            items.append(_item(CMD_TRIGGER_DISTANCE, FRAME_MISSION,
                               [trigger_m if want else 0, 0, 1, 0, 0, 0, 0]))
            on = want
        if j < len(xyz) - 1:
            set_speed(j)
    if on:
        items.append(_item(CMD_TRIGGER_DISTANCE, FRAME_MISSION, [0, 0, 1, 0, 0, 0, 0]))
    items.append(_item(CMD_RTL, FRAME_MISSION, [0, 0, 0, 0, 0, 0, 0]))
    return items


def _item(command: int, frame: int, params: list, lonlat=None, alt=None) -> dict:
    if lonlat is not None:
        params = list(params) + [round(float(lonlat[1]), 9), round(float(lonlat[0]), 9),
                                 round(float(alt), 4)]
    return {"command": command, "frame": frame, "params": [
        None if p is None else float(p) for p in params]}


def plan_document(field: Field, items: list[dict], cruise_mps: float,
                  survey: dict | None = None) -> dict:
    """The QGroundControl .plan JSON (fileType Plan, version 1, mission version 2). `survey`
    ({"camera_calc": `camera.qgc_camera_calc`'s block, "angle_deg": the lanes' compass
    heading, "trigger_m"}) makes each sortie's camera stretch a QGC survey item (see the
    module text)."""
    lon, lat = field.to_lonlat(field.home_xy)[0]
    simple = []
    for k, it in enumerate(items, start=1):
        item = {"type": "SimpleItem", "doJumpId": k, "autoContinue": True,
                "command": it["command"], "frame": it["frame"], "params": it["params"]}
        if it["command"] in NAV_COMMANDS:  # as QGC writes items with a coordinate
            item.update({"AMSLAltAboveTerrain": None, "Altitude": it["params"][6],
                         "AltitudeMode": 1})
        simple.append(item)
    if survey is not None:
        simple = _surveys(field, simple, survey)
    fence = []
    for nf in field.no_fly:
        ring = field.to_lonlat(np.asarray(nf.exterior.coords)[:-1])
        fence.append({"inclusion": False, "version": 1,
                      "polygon": [[round(float(la), 9), round(float(lo), 9)] for lo, la in ring]})
    return {
        "fileType": "Plan", "version": 1, "groundStation": "windscout",
        "mission": {"version": 2, "firmwareType": FIRMWARE_PX4, "vehicleType": VEHICLE_QUAD,
                    "cruiseSpeed": cruise_mps, "hoverSpeed": cruise_mps,
                    "plannedHomePosition": [round(float(lat), 9), round(float(lon), 9), 0],
                    "items": simple},
        "geoFence": {"circles": [], "polygons": fence, "version": 2},
        "rallyPoints": {"points": [], "version": 2},
    }


def _surveys(field: Field, simple: list[dict], survey: dict) -> list[dict]:
    """The items with each sortie's stretch from the waypoint where the camera starts to the
    item that stops it for the last time wrapped in a QGC survey item."""
    out: list[dict] = []
    k = 0
    while k < len(simple):
        end = next((j for j in range(k, len(simple)) if simple[j]["command"] == CMD_RTL),
                   len(simple) - 1)
        sortie = simple[k:end + 1]
        on = [j for j, it in enumerate(sortie)
              if it["command"] == CMD_TRIGGER_DISTANCE and it["params"][0] > 0]
        if not on:
            out.extend(sortie)
            k = end + 1
            continue
        first = max(j for j in range(on[0]) if sortie[j]["command"] in NAV_COMMANDS)
        last = max(j for j, it in enumerate(sortie) if it["command"] == CMD_TRIGGER_DISTANCE)
        inner = sortie[first:last + 1]
        points, flags, cam = [], [], False
        for it in inner:
            if it["command"] == CMD_TRIGGER_DISTANCE:
                cam = it["params"][0] > 0
                if flags:
                    flags[-1] = cam
            elif it["command"] in NAV_COMMANDS:
                points.append(it["params"][4:6])
                flags.append(cam)
        lat_lon = np.array(points, float)
        xy = field.to_xy(lat_lon[:, 1], lat_lon[:, 0])
        shots = photo_count(np.column_stack([xy, np.zeros(len(xy))]), np.array(flags[:-1]),
                            survey["trigger_m"])
        out.extend(sortie[:first])
        out.append({
            "type": "ComplexItem", "complexItemType": "survey", "version": 5,
            "angle": survey["angle_deg"], "entryLocation": 0, "flyAlternateTransects": False,
            "splitConcavePolygons": False, "polygon": _survey_polygon(field),
            "TransectStyleComplexItem": {
                "version": 1, "CameraCalc": survey["camera_calc"], "CameraShots": shots,
                "CameraTriggerInTurnAround": False, "FollowTerrain": False,
                "HoverAndCapture": False, "Refly90Degrees": False, "TurnAroundDistance": 0,
                "VisualTransectPoints": [[round(float(a), 9), round(float(b), 9)]
                                         for a, b in points],
                "Items": inner}})
        out.extend(sortie[last + 1:])
        k = end + 1
    return out


def _survey_polygon(field: Field) -> list[list[float]]:
    """The survey item's area, [lat, lon] vertices: the outline of the field's largest part."""
    poly = max(polygons_of(field.area), key=lambda p: p.area)
    ring = field.to_lonlat(np.asarray(poly.exterior.coords)[:-1])
    return [[round(float(la), 9), round(float(lo), 9)] for lo, la in ring]


def waypoints_text(field: Field, items: list[dict]) -> str:
    """"QGC WPL 110": tab-separated, home first, 8 decimals for every number, NaN for a
    null parameter (QGroundControl's "keep heading" yaw)."""
    lon, lat = field.to_lonlat(field.home_xy)[0]
    rows = [[0, 1, FRAME_GLOBAL, CMD_WAYPOINT, 0, 0, 0, 0, lat, lon, 0, 1]]
    for k, it in enumerate(items, start=1):
        rows.append([k, 0, it["frame"], it["command"],
                     *[math.nan if p is None else p for p in it["params"]], 1])
    lines = ["QGC WPL 110"]
    for r in rows:
        lines.append("\t".join([str(r[0]), str(r[1]), str(r[2]), str(r[3]),
                                *[f"{float(v):.8f}" for v in r[4:11]], str(r[11])]))
    return "\n".join(lines) + "\n"


def _line_coords(field: Field, xyz: np.ndarray) -> list[list[float]]:
    ll = field.to_lonlat(xyz[:, :2])
    return [[round(float(lo), 9), round(float(la), 9), round(float(z), 3)]
            for (lo, la), z in zip(ll, xyz[:, 2])]


def _ring_coords(field: Field, ring) -> list[list[float]]:
    ll = field.to_lonlat(np.asarray(ring.coords))
    return [[round(float(lo), 9), round(float(la), 9)] for lo, la in ll]


def geojson_document(field: Field, path_xyz: np.ndarray, sorties, report: dict) -> dict:
    """Field, no-fly areas, home, the whole path, each sortie and each leg as features."""
    feats = []
    for poly in polygons_of(field.area):
        feats.append({"type": "Feature", "properties": {"kind": "field"},
                      "geometry": {"type": "Polygon", "coordinates": [
                          _ring_coords(field, poly.exterior)]
                          + [_ring_coords(field, r) for r in poly.interiors]}})
    for k, nf in enumerate(field.no_fly):
        feats.append({"type": "Feature", "properties": {"kind": "no_fly", "no_fly": True,
                                                        "index": k},
                      "geometry": {"type": "Polygon",
                                   "coordinates": [_ring_coords(field, nf.exterior)]}})
    lon, lat = field.to_lonlat(field.home_xy)[0]
    feats.append({"type": "Feature", "properties": {"kind": "home", "home": True},
                  "geometry": {"type": "Point", "coordinates": [lon, lat]}})
    for name, xy in field.pois:
        plon, plat = field.to_lonlat(xy)[0]
        feats.append({"type": "Feature", "properties": {"kind": "poi", "name": name},
                      "geometry": {"type": "Point", "coordinates": [plon, plat]}})
    feats.append({"type": "Feature", "properties": {"kind": "path"},
                  "geometry": {"type": "LineString",
                               "coordinates": _line_coords(field, path_xyz)}})
    for s, fig in zip(sorties, report["sortie_figures"]):
        feats.append({"type": "Feature", "properties": {"kind": "sortie", **fig},
                      "geometry": {"type": "LineString",
                                   "coordinates": _line_coords(field, s.xyz)}})
    for leg in report["legs"]:
        a, b = leg["from"], leg["to"]
        props = {k: v for k, v in leg.items() if k not in ("from", "to", "kind")}
        props["leg_kind"] = leg["kind"]
        props["point_of_no_return"] = json.dumps(leg["point_of_no_return"])
        feats.append({"type": "Feature", "properties": {"kind": "leg", **props},
                      "geometry": {"type": "LineString",
                                   "coordinates": [[a[1], a[0], a[2]], [b[1], b[0], b[2]]]}})
    return {"type": "FeatureCollection", "features": feats}


SORTIE_COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf",
                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22"]


def write_kml(path: Path, field: Field, sorties, report: dict) -> Path:
    """Google Earth / GIS: field, no-fly areas, home and each sortie as a coloured line."""
    import simplekml

    kml = simplekml.Kml(name=f"windscout mission over {field.name}")
    for poly in polygons_of(field.area):
        pol = kml.newpolygon(name="field", outerboundaryis=_ring_coords(field, poly.exterior),
                             innerboundaryis=[_ring_coords(field, r) for r in poly.interiors])
        pol.style.polystyle.color = simplekml.Color.changealphaint(60, simplekml.Color.green)
    for k, nf in enumerate(field.no_fly):
        pol = kml.newpolygon(name=f"no-fly {k}", outerboundaryis=_ring_coords(field, nf.exterior))
        pol.style.polystyle.color = simplekml.Color.changealphaint(120, simplekml.Color.red)
    lon, lat = field.to_lonlat(field.home_xy)[0]
    kml.newpoint(name="home", coords=[(lon, lat)])
    for n, (s, fig) in enumerate(zip(sorties, report["sortie_figures"]), start=1):
        line = kml.newlinestring(
            name=f"sortie {n}: {fig['energy_wh']:.1f} of {fig['usable_wh']:.1f} Wh",
            coords=[tuple(c) for c in _line_coords(field, s.xyz)])
        line.altitudemode = simplekml.AltitudeMode.relativetoground
        hexc = SORTIE_COLOURS[(n - 1) % len(SORTIE_COLOURS)].lstrip("#")
        line.style.linestyle.color = simplekml.Color.rgb(int(hexc[:2], 16), int(hexc[2:4], 16),
                                                         int(hexc[4:], 16))
        line.style.linestyle.width = 3
    return atomic_write(path, lambda tmp: kml.save(str(tmp)))


def write_map(path: Path, field: Field, sorties, report: dict, wind_vector: np.ndarray,
              title: str) -> Path:
    """The PNG map: field, no-fly areas, sorties in colours, wind arrow, energy per sortie."""
    from matplotlib.collections import LineCollection
    from matplotlib.figure import Figure

    from windscout.files import write_figure

    fig = Figure(figsize=(8, 7), dpi=110)  # no pyplot: nothing to show, no backend to pick
    ax = fig.add_subplot()
    for poly in polygons_of(field.area):
        ax.fill(*poly.exterior.xy, color="#cfe8c4", zorder=0)
        ax.plot(*poly.exterior.xy, color="#4d7a3a", lw=1)
        for r in poly.interiors:
            ax.fill(*r.xy, color="white", zorder=0)
    for k, nf in enumerate(field.no_fly):
        ax.fill(*nf.exterior.xy, color="#e06666", alpha=0.55, hatch="//", zorder=1,
                label="no-fly" if k == 0 else None)
    for n, (s, fig_) in enumerate(zip(sorties, report["sortie_figures"]), start=1):
        colour = SORTIE_COLOURS[(n - 1) % len(SORTIE_COLOURS)]
        segs = np.stack([s.xyz[:-1, :2], s.xyz[1:, :2]], axis=1)
        for on, width, style in ((True, 1.6, "solid"), (False, 0.8, "dashed")):
            pick = s.camera == on
            if pick.any():
                ax.add_collection(LineCollection(segs[pick], colors=colour, linewidths=width,
                                                 linestyles=style, zorder=3))
        ax.plot([], [], color=colour, lw=2,
                label=f"sortie {n}: {fig_['energy_wh']:.1f} / {fig_['usable_wh']:.1f} Wh")
    ax.plot(*field.home_xy, marker="^", color="black", ms=10, zorder=5, ls="none",
            label="home")
    for name, xy in field.pois:
        ax.plot(*xy, marker="o", color="#555555", ms=5, zorder=4, ls="none")
        ax.annotate(name, xy, fontsize=7, xytext=(3, 3), textcoords="offset points")
    speed = float(np.hypot(*wind_vector))
    x0, y0, x1, y1 = field.area.bounds
    span = max(x1 - x0, y1 - y0)
    if speed > 0:
        u = wind_vector / speed * span * 0.12
        base = np.array([x1 - span * 0.08, y0 - span * 0.1])
        ax.annotate("", xy=tuple(base + u / 2), xytext=tuple(base - u / 2),
                    arrowprops={"arrowstyle": "-|>", "lw": 2.5, "color": "#1a4f8a"})
        ax.text(base[0], base[1] - span * 0.09, f"wind {report['wind']} (m/s @ from °)",
                ha="center", fontsize=8, color="#1a4f8a")
    else:
        ax.text(x1, y0 - span * 0.1, "calm", ha="right", fontsize=8)
    ax.set_aspect("equal")
    ax.set_xlabel("m east of the field centre")
    ax.set_ylabel("m north of the field centre")
    ax.set_title(title, fontsize=10)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.9, bbox_to_anchor=(1.01, 1.0))
    ax.margins(0.2)
    fig.tight_layout()
    return write_figure(path, fig)


def write_json(path: Path, data: dict) -> Path:
    return write_text(path, json.dumps(data, indent=2, allow_nan=False) + "\n")
