"""What a mission costs and covers: the figures `windscout plan` prints and `windscout score`
reports, for windscout's paths and for any other planner's.

A mission is a path from home to home with camera flags (`read.Mission`); it is split into the
sorties the battery needs (`sorties.split_sorties`), each leg gets its energy, time and point of
no return (`sorties.leg_reports`), and the coverage is the share of the field (minus no-fly
areas) inside the camera's footprint along the legs it triggers on.
"""

from __future__ import annotations

import numpy as np

from windscout.mission.field import Field
from windscout.mission.sorties import FlightModel, LegReport, Sortie, leg_reports, swath
from windscout.vision.camera import PinholeCamera


def coverage(field: Field, sorties: list[Sortie], camera: PinholeCamera) -> float:
    """Share (0-1) of `field.target` inside the footprint along the camera-on legs; the
    footprint's width across the track is the camera's at each leg's altitude."""
    legs, widths = [], []
    for s in sorties:
        for i in np.flatnonzero(s.camera):
            a, b = s.xyz[i], s.xyz[i + 1]
            z = float(min(a[2], b[2]))
            if z > 0:
                legs.append((a, b))
                widths.append(camera.footprint_m(z)[0])
    if not legs:
        return 0.0
    seen = swath(legs, widths).intersection(field.target)
    return float(min(1.0, seen.area / field.target.area))


def _point(field: Field, xyz: np.ndarray) -> list[float]:
    lon, lat = field.to_lonlat(xyz[:2])[0]
    return [round(float(lat), 8), round(float(lon), 8), round(float(xyz[2]), 3)]


def leg_record(field: Field, leg: LegReport) -> dict:
    """One leg as JSON: ends [lat, lon, alt above home], figures, point of no return."""
    pnr = {"on_leg": leg.pnr_fraction is not None,
           "fraction": None if leg.pnr_fraction is None else round(leg.pnr_fraction, 6),
           "lat": None, "lon": None,
           "margin_at_end_wh": round(leg.margin_at_end_wh, 6),
           "passed_before_leg": leg.passed_before}
    if leg.pnr_xy is not None:
        pnr["lat"], pnr["lon"] = _point(field, leg.pnr_xy)[:2]
    return {"sortie": leg.sortie, "leg": leg.index, "kind": leg.kind, "camera": leg.camera,
            "from": _point(field, leg.start), "to": _point(field, leg.end),
            "distance_m": round(leg.distance_m, 3), "time_s": round(leg.time_s, 3),
            "ground_speed_mps": round(leg.ground_speed_mps, 3), "speed_capped": leg.capped,
            "heading_deg": None if leg.heading_deg is None else round(leg.heading_deg, 3),
            "energy_wh": round(leg.energy_wh, 6), "worst_case_wh": round(leg.worst_wh, 6),
            "point_of_no_return": pnr}


def mission_report(model: FlightModel, sorties: list[Sortie], camera: PinholeCamera) -> dict:
    """The figures of a split mission as JSON-ready data: `energy_wh` (total, forecast wind),
    `flight_time_s`, `distance_m`, `sorties` (count), `coverage` (0-1), `usable_wh`,
    `overrun_wh` (total energy beyond the usable battery, forecast wind; 0 when every sortie
    fits), `sortie_figures` (one object per sortie: its energy, time, worst case over the
    margin's winds, overrun and where the battery runs out) and `legs` (one per leg)."""
    legs_json, per_sortie = [], []
    usable = model.vehicle.usable_wh
    for n, s in enumerate(sorties, start=1):
        legs = leg_reports(model, s, n)
        legs_json.extend(leg_record(model.field, leg) for leg in legs)
        per_sortie.append(sortie_figures(model, s, n, legs))
    return {
        "energy_wh": round(sum(s["energy_wh"] for s in per_sortie), 6),
        "flight_time_s": round(sum(s["flight_time_s"] for s in per_sortie), 3),
        "distance_m": round(sum(s["distance_m"] for s in per_sortie), 3),
        "sorties": len(sorties),
        "coverage": round(coverage(model.field, sorties, camera), 6),
        "usable_wh": round(usable, 6),
        "battery_wh": model.vehicle.battery_wh,
        "overrun_wh": round(sum(s["overrun_wh"] for s in per_sortie), 6),
        "worst_case_overrun_wh": round(sum(s["worst_case_overrun_wh"] for s in per_sortie), 6),
        "vehicle": model.vehicle.name,
        "speed_mps": model.speed_mps,
        "legs_speed_capped": sum(s["legs_speed_capped"] for s in per_sortie),
        "wind": model.winds.wind.label(),
        "wind_margin": model.winds.margin.label(),
        "sortie_figures": per_sortie,
        "legs": legs_json,
    }


def sortie_figures(model: FlightModel, sortie: Sortie, number: int,
                   legs: list[LegReport]) -> dict:
    """One sortie's figures, as `mission_report`'s `sortie_figures` lists them (`legs`: its
    `leg_reports`): `energy_wh` (forecast wind, the sum of its legs'), the worst case over
    the margin's winds, overrun, where the battery runs out, distance, time, waypoints."""
    usable = model.vehicle.usable_wh
    energy = sum(leg.energy_wh for leg in legs)
    worst = model.winds.worst_case(lambda w: model.path_wh_in(sortie.xyz, w))
    return {
        "sortie": number,
        "energy_wh": round(energy, 6),
        "worst_case_wh": round(max(worst.energy_wh, energy), 6),
        "worst_case_wind": worst.wind.label(),
        "usable_wh": round(usable, 6),
        "overrun_wh": round(max(0.0, energy - usable), 6),
        "worst_case_overrun_wh": round(max(0.0, worst.energy_wh - usable), 6),
        "runs_out": _runs_out(model.field, legs, usable, model.vehicle.battery_wh),
        "distance_m": round(sum(leg.distance_m for leg in legs), 3),
        "flight_time_s": round(sum(leg.time_s for leg in legs), 3),
        "legs_speed_capped": sum(1 for leg in legs if leg.capped),
        "waypoints": int(len(sortie.xyz)),
    }


def _runs_out(field: Field, legs: list[LegReport], usable_wh: float, battery_wh: float
              ) -> dict | None:
    """Where a sortie's forecast energy passes the usable battery (the reserve begins) and the
    whole battery (empty), by the share of each leg's energy along it; None: it fits."""
    out: dict = {}
    spent = 0.0
    for leg in legs:
        for key, limit in (("reserve_from", usable_wh), ("empty_at", battery_wh)):
            if key not in out and spent + leg.energy_wh > limit:
                t = (limit - spent) / leg.energy_wh if leg.energy_wh > 0 else 0.0
                lat, lon, alt = _point(field, leg.start + t * (leg.end - leg.start))
                out[key] = {"leg": leg.index, "lat": lat, "lon": lon, "alt_m": alt}
        spent += leg.energy_wh
    if not out:
        return None
    out.setdefault("empty_at", None)
    return out
