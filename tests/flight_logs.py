"""Test logs written from a synthetic flight (`windscout.energy.synthetic`), each in a flight
controller's own format and by its documented layout, not by windscout's readers:

- `write_ulog`: PX4 ULog as PX4's docs describe it (docs.px4.io, "ULog File Format"): the
  16-byte header ("ULog" 0x01 0x12 0x35, version, start µs), a flag-bits message, the
  definitions (format 'F', info 'I', parameter 'P' messages), then 'A' subscriptions and 'D'
  data messages, each with its uint16 size and uint8 type;
- `write_dataflash`: ArduPilot's binary DataFlash log: 0xA3 0x95 and a type byte before every
  record, FMT records (type 128: Type, Length, Name, Format, Columns) before the messages they
  define, field layouts as ArduPilot's log documentation lists them;
- `write_tlog`: a ground station's telemetry log: each MAVLink 2 packet (packed by pymavlink)
  after its 8-byte big-endian receive time in µs, the vehicle's messages (system 1) and the
  ground station's own heartbeats and uploaded mission (system 255);
- `write_m100`: the M100 data set's columns (as ../shared's Parquet keeps them).

Rates are the streams' (Hz); every writer samples its position stream at the same instants so
the tables the readers make share their times.
"""

from __future__ import annotations

import struct
from pathlib import Path

import numpy as np

from windscout.energy.log import latlon_from_enu
from windscout.energy.synthetic import SyntheticFlight
from windscout.physics.frames import vector_from_met
from windscout.physics.vehicle import TERMS, VehicleProfile, vehicle_from_dict

RATES = {"position": 10.0, "battery": 10.0, "wind": 2.0, "status": 2.0}
# The vehicle the synthetic flights are flown with: an M100-like quad (hover, climb, descent,
# take-off and landing near the M100's fitted values; a curve of Zeng's shape; 5 s of dwell
# and 3 s per 90° of yaw at each stop, so both are measured).
TRUTH_TERMS = {
    "mass_kg": 3.71, "battery_wh": 99.9, "reserve_fraction": 0.2, "cruise_speed_mps": 8.0,
    "max_airspeed_mps": 20.0, "hover_power_w": 466.0, "avionics_w": 15.0, "blade_share": 0.42,
    "tip_speed_mps": 60.0, "induced_velocity_mps": 6.9, "parasite_w_per_mps3": 0.025,
    "accel_mps2": 2.0, "jerk_mps3": 2.5, "stop_wh_per_mps": 0.05, "dwell_s": 5.0,
    "yaw_s_per_90deg": 3.0, "climb_speed_mps": 2.9, "climb_power_w": 551.0,
    "descent_speed_mps": 2.5, "descent_power_w": 456.0, "approach_s": 8.0, "takeoff_wh": 0.6,
    "landing_wh": 0.22, "takeoff_s": 4.35, "landing_s": 4.4, "vertical_accel_mps2": 0.0}
WIND_MPS = vector_from_met(4.0, 250.0)


def truth_profile() -> VehicleProfile:
    return vehicle_from_dict({"name": "synthetic-truth", "power_model": "zeng", "terms": {
        k: {"value": v, "unit": TERMS[k].unit, "source": "tests/flight_logs.py"}
        for k, v in TRUTH_TERMS.items()}})


def _rates(rates: dict | None) -> dict:
    return {**RATES, **(rates or {})}


def _latlonalt(flight: SyntheticFlight, pos: np.ndarray):
    lat0, lon0, alt0 = flight.origin
    lat, lon = latlon_from_enu(pos[:, 0], pos[:, 1], lat0, lon0)
    return lat, lon, alt0 + pos[:, 2]


# -- ULog ----------------------------------------------------------------------------------

_ULOG_TYPES = {"uint64_t": "Q", "uint32_t": "I", "int32_t": "i", "uint16_t": "H",
               "uint8_t": "B", "int8_t": "b", "bool": "?", "float": "f", "double": "d"}

ULOG_FORMATS = {
    "vehicle_local_position": [("uint64_t", "timestamp"), ("float", "x"), ("float", "y"),
                               ("float", "z"), ("float", "vx"), ("float", "vy"),
                               ("float", "vz"), ("float", "heading"), ("double", "ref_lat"),
                               ("double", "ref_lon"), ("float", "ref_alt"),
                               ("bool", "xy_valid"), ("bool", "z_valid")],
    "battery_status": [("uint64_t", "timestamp"), ("float", "voltage_v"),
                       ("float", "current_a"), ("float", "discharged_mah"),
                       ("float", "remaining"), ("bool", "connected"), ("uint8_t", "id")],
    "wind": [("uint64_t", "timestamp"), ("float", "windspeed_north"),
             ("float", "windspeed_east"), ("float", "variance_north"),
             ("float", "variance_east")],
    "vehicle_status": [("uint64_t", "timestamp"), ("uint8_t", "nav_state"),
                       ("uint8_t", "arming_state"), ("uint8_t", "vehicle_type"),
                       ("bool", "is_vtol")],
    "vehicle_land_detected": [("uint64_t", "timestamp"), ("bool", "landed")],
    "position_setpoint": [("uint64_t", "timestamp"), ("float", "cruising_speed"),
                          ("double", "lat"), ("double", "lon"), ("float", "alt")],
    "position_setpoint_triplet": [("uint64_t", "timestamp"),
                                  ("position_setpoint", "previous"),
                                  ("position_setpoint", "current"),
                                  ("position_setpoint", "next")],
}


def _umsg(kind: str, payload: bytes) -> bytes:
    return struct.pack("<HB", len(payload), ord(kind)) + payload


def _ufields(name: str) -> str:
    out = ""
    for typ, _name in ULOG_FORMATS[name]:
        if typ in _ULOG_TYPES:
            out += _ULOG_TYPES[typ]
        else:
            out += _ufields(typ)
    return out


def write_ulog(flight: SyntheticFlight, path: Path, rng: np.random.Generator,
               rates: dict | None = None, current: bool = True, battery: bool = True,
               vehicle_type: int = 1, batteries: int = 2) -> Path:
    """The flight as a PX4 ULog (see the module text); `current` False logs -1 A ("unknown"),
    `battery` False no battery_status, `vehicle_type` vehicle_status's code."""
    r = _rates(rates)
    start_us = int(flight.recipe.boot_s * 1e6) - 1000
    out = bytearray(b"ULog\x01\x12\x35" + bytes([1]) + struct.pack("<Q", start_us))
    out += _umsg("B", bytes(16) + struct.pack("<3Q", 0, 0, 0))
    for name, fields in ULOG_FORMATS.items():
        text = name + ":" + "".join(f"{t} {f};" for t, f in fields)
        out += _umsg("F", text.encode())
    key = b"char[10] sys_name"
    out += _umsg("I", bytes([len(key)]) + key + b"PX4_SITL\x00\x00")
    key = b"float MPC_XY_CRUISE"
    out += _umsg("P", bytes([len(key)]) + key + struct.pack("<f", 5.0))
    subs = [("vehicle_local_position", 0), ("vehicle_status", 0),
            ("vehicle_land_detected", 0), ("wind", 0), ("position_setpoint_triplet", 0)]
    if battery:
        subs += [("battery_status", k) for k in range(batteries)]
    ids = {}
    for msg_id, (name, multi) in enumerate(subs):
        ids[(name, multi)] = msg_id
        out += _umsg("A", struct.pack("<BH", multi, msg_id) + name.encode())
    records: list[tuple[int, bytes]] = []

    def data(name: str, multi: int, t_s: float, values: tuple) -> None:
        us = int(round(t_s * 1e6))
        payload = struct.pack("<H", ids[(name, multi)]) + struct.pack(
            "<" + _ufields(name), us, *values)
        records.append((us, _umsg("D", payload)))

    lat0, lon0, alt0 = flight.origin
    pos = flight.stream("position", r["position"], rng)
    for i, t in enumerate(pos.time_s):
        e, n, u = pos["position_m"][i]
        ve, vn, vu = pos["velocity_mps"][i]
        data("vehicle_local_position", 0, t, (n, e, -u, vn, ve, -vu,
                                              np.radians(pos["yaw_deg"][i]), lat0, lon0,
                                              alt0, True, True))
    if battery:
        bat = flight.stream("battery", r["battery"], rng, offset_s=0.013)
        for i, t in enumerate(bat.time_s):
            for k in range(batteries):
                cur = bat["current_a"][i, k] if current else -1.0
                data("battery_status", k, t, (bat["voltage_v"][i, k], cur,
                                              bat["discharged_mah"][i, k], 0.5, True, k))
    wind = flight.stream("wind", r["wind"], rng, offset_s=0.021)
    for i, t in enumerate(wind.time_s):
        we, wn = wind["wind_mps"][i]
        data("wind", 0, t, (wn, we, 0.01, 0.01))
    status = flight.stream("status", r["status"], rng, offset_s=0.007)
    arm_t, disarm_t = flight.arm_times_s()
    # vehicle_status is published on every change and at 2 Hz
    times = np.sort(np.r_[status.time_s, arm_t, disarm_t])
    for t in times:
        armed = arm_t <= t < disarm_t
        data("vehicle_status", 0, t, (3, 2 if armed else 1, vehicle_type, False))
    for i, t in enumerate(status.time_s):
        data("vehicle_land_detected", 0, t, (bool(status["landed"][i]),))
    for t in status.time_s[::2]:
        sp = (int(t * 1e6), flight.recipe.speed_mps, lat0, lon0, 30.0)
        data("position_setpoint_triplet", 0, t, (*sp, *sp, *sp))
    records.sort(key=lambda x: x[0])
    for _, rec in records:
        out += rec
    Path(path).write_bytes(bytes(out))
    return Path(path)


# -- DataFlash -------------------------------------------------------------------------------

DF_FORMATS = {  # name: (type id, format, columns)
    "PARM": (64, "QNf", "TimeUS,Name,Value"),
    "MSG": (65, "QZ", "TimeUS,Message"),
    "BAT": (66, "QBfffffhf", "TimeUS,Inst,Volt,VoltR,Curr,CurrTot,EnrgTot,Temp,Res"),
    "POS": (67, "QLLfff", "TimeUS,Lat,Lng,Alt,RelHomeAlt,RelOriginAlt"),
    "XKF1": (68, "QBccCfffffffccce",
             "TimeUS,C,Roll,Pitch,Yaw,VN,VE,VD,dPD,PN,PE,PD,GX,GY,GZ,OH"),
    "XKF2": (69, "QBccccchhhhhhfff",
             "TimeUS,C,AX,AY,AZ,VWN,VWE,MN,ME,MD,MX,MY,MZ,IDX,IDY,IS"),
    "ATT": (70, "QccccCCCCB", "TimeUS,DesRoll,Roll,DesPitch,Pitch,DesYaw,Yaw,ErrRP,ErrYaw,AEKF"),
    "ARM": (71, "QBIBB", "TimeUS,ArmState,ArmChecks,Forced,Method"),
    "MODE": (72, "QMBB", "TimeUS,Mode,ModeNum,Rsn"),
    "CMD": (73, "QHHHffffLLfB", "TimeUS,CTot,CNum,CId,Prm1,Prm2,Prm3,Prm4,Lat,Lng,Alt,Frame"),
}
_DF_STRUCT = {"Q": "Q", "B": "B", "f": "f", "h": "h", "L": "i", "c": "h", "C": "H", "e": "i",
              "N": "16s", "Z": "64s", "M": "B", "I": "I", "H": "H", "n": "4s"}
_DF_SCALE = {"L": 1e7, "c": 100.0, "C": 100.0, "e": 100.0}


def _df_record(type_id: int, fmt: str, values: tuple) -> bytes:
    packed = []
    for c, v in zip(fmt, values, strict=True):
        if c in _DF_SCALE:
            v = int(round(v * _DF_SCALE[c]))
        elif c in "NZn":
            v = v.encode() if isinstance(v, str) else v
        elif c in "QBhIHM":
            v = int(v)
        packed.append(v)
    return bytes([0xA3, 0x95, type_id]) + struct.pack(
        "<" + "".join(_DF_STRUCT[c] for c in fmt), *packed)


def write_dataflash(flight: SyntheticFlight, path: Path, rng: np.random.Generator,
                    rates: dict | None = None, firmware: str = "ArduCopter V4.5.7",
                    current: bool = True, params: dict | None = None) -> Path:
    """The flight as an ArduPilot DataFlash log (see the module text); `current` False logs
    0 A (a voltage-only monitor)."""
    r = _rates(rates)
    out = bytearray()
    fmt_fmt = "BBnNZ"
    out += _df_record(128, fmt_fmt, (128, 89, "FMT", fmt_fmt, "Type,Length,Name,Format,Columns"))
    for name, (tid, fmt, cols) in DF_FORMATS.items():
        length = 3 + struct.calcsize("<" + "".join(_DF_STRUCT[c] for c in fmt))
        out += _df_record(128, fmt_fmt, (tid, length, name, fmt, cols))
    records: list[tuple[int, bytes]] = []

    def rec(name: str, t_s: float, *values) -> None:
        tid, fmt, _ = DF_FORMATS[name]
        us = int(round(t_s * 1e6))
        records.append((us, _df_record(tid, fmt, (us, *values))))

    t_first = flight.recipe.boot_s
    rec("MSG", t_first - 0.5, firmware)
    rec("MSG", t_first - 0.5, "Frame: QUAD/X")
    for k, v in (params or {}).items():
        rec("PARM", t_first - 0.4, k, v)
    lat0, lon0, alt0 = flight.origin
    route = flight.recipe.route_m()
    rlat, rlon = latlon_from_enu(route[:, 0], route[:, 1], lat0, lon0)
    rec("CMD", t_first - 0.3, len(route) + 1, 0, 178, 0.0, flight.recipe.speed_mps, -1.0, 0.0,
        0.0, 0.0, 0.0, 0)
    for i in range(1, len(route) - 1):
        rec("CMD", t_first - 0.3, len(route) + 1, i, 16, 0.0, 0.0, 0.0, 0.0, rlat[i], rlon[i],
            route[i, 2], 3)
    pos = flight.stream("position", r["position"], rng)
    lat, lon, alt = _latlonalt(flight, pos["position_m"])
    for i, t in enumerate(pos.time_s):
        ve, vn, vu = pos["velocity_mps"][i]
        e, n, u = pos["position_m"][i]
        rec("POS", t, lat[i], lon[i], alt[i], u, u)
        rec("XKF1", t, 0, 0.0, 0.0, pos["yaw_deg"][i], vn, ve, -vu, 0.0, n, e, -u, 0.0, 0.0,
            0.0, 0.0)
        rec("ATT", t, 0.0, 0.0, 0.0, 0.0, 0.0, pos["yaw_deg"][i], 0.0, 0.0, 0)
    bat = flight.stream("battery", r["battery"], rng, offset_s=0.013)
    for i, t in enumerate(bat.time_s):
        for k in range(bat["voltage_v"].shape[1]):
            cur = bat["current_a"][i, k] if current else 0.0
            rec("BAT", t, k, bat["voltage_v"][i, k], bat["voltage_v"][i, k], cur,
                bat["discharged_mah"][i, k] if current else 0.0,
                bat["energy_wh"][i, k] if current else 0.0, 25, 0.02)
    wind = flight.stream("wind", r["wind"], rng, offset_s=0.021)
    for i, t in enumerate(wind.time_s):
        we, wn = wind["wind_mps"][i]
        rec("XKF2", t, 0, 0.0, 0.0, 0.0, wn, we, 0, 0, 0, 0, 0, 0, 0.0, 0.0, 0.0)
    arm_t, disarm_t = flight.arm_times_s()
    rec("MODE", t_first, 5, 5, 1)
    rec("ARM", arm_t, 1, 0, 0, 0)
    rec("MODE", arm_t + 0.5, 3, 3, 2)
    rec("ARM", disarm_t, 0, 0, 0, 0)
    records.sort(key=lambda x: x[0])
    for _, b in records:
        out += b
    Path(path).write_bytes(bytes(out))
    return Path(path)


# -- tlog ------------------------------------------------------------------------------------

def write_tlog(flight: SyntheticFlight, path: Path, rng: np.random.Generator,
               rates: dict | None = None, mav_type: int = 2, current: bool = True,
               battery: str = "BATTERY_STATUS", wind: str = "WIND") -> Path:
    """The flight as a ground station's telemetry log (see the module text): `battery`
    "BATTERY_STATUS" (one per pack), "SYS_STATUS" (the sum) or "none"; `wind` "WIND"
    (ArduPilot) or "WIND_COV" (PX4); `current` False sends -1 ("unknown")."""
    from pymavlink.dialects.v20 import ardupilotmega as mavlink

    r = _rates(rates)
    vehicle = mavlink.MAVLink(None, srcSystem=1, srcComponent=1)
    gcs = mavlink.MAVLink(None, srcSystem=255, srcComponent=190)
    records: list[tuple[float, bytes]] = []
    epoch = 1_700_000_000.0

    def send(mav, t_s: float, msg) -> None:
        records.append((t_s, struct.pack(">Q", int(round((epoch + t_s) * 1e6))) +
                        msg.pack(mav)))

    lat0, lon0, _ = flight.origin
    route = flight.recipe.route_m()
    rlat, rlon = latlon_from_enu(route[:, 0], route[:, 1], lat0, lon0)
    t_first = flight.recipe.boot_s
    items = [(178, 0, 0, 0.0, flight.recipe.speed_mps, 0)]
    items += [(16, int(rlat[i] * 1e7), int(rlon[i] * 1e7), float(route[i, 2]), 0.0, 6)
              for i in range(1, len(route) - 1)]
    for seq, (cmd, x, y, z, p2, frame) in enumerate(items):
        send(gcs, t_first + 0.1 + 0.001 * seq, gcs.mission_item_int_encode(
            1, 1, seq, frame, cmd, 0, 1, 0.0, p2, 0.0, 0.0, x, y, z))
    pos = flight.stream("position", r["position"], rng)
    lat, lon, alt = _latlonalt(flight, pos["position_m"])
    for i, t in enumerate(pos.time_s):
        ve, vn, vu = pos["velocity_mps"][i]
        send(vehicle, t, vehicle.global_position_int_encode(
            int(t * 1000), int(round(lat[i] * 1e7)), int(round(lon[i] * 1e7)),
            int(round(alt[i] * 1000)), int(round(pos["position_m"][i, 2] * 1000)),
            int(round(vn * 100)), int(round(ve * 100)), int(round(-vu * 100)),
            int(round(pos["yaw_deg"][i] * 100)) % 36000))
    if battery != "none":
        bat = flight.stream("battery", r["battery"], rng, offset_s=0.013)
        for i, t in enumerate(bat.time_s):
            volts, amps = bat["voltage_v"][i], bat["current_a"][i]
            if battery == "SYS_STATUS":
                p = float(np.sum(volts * amps))
                v = float(volts.mean())
                send(vehicle, t, vehicle.sys_status_encode(
                    0, 0, 0, 500, int(round(v * 1000)),
                    int(round(p / v * 100)) if current else -1, 50, 0, 0, 0, 0, 0, 0))
                continue
            for k in range(len(volts)):
                mv = int(round(volts[k] * 1000))
                cells = [mv] + [65535] * 9  # the whole pack in cell 0: cells not measured
                send(vehicle, t, vehicle.battery_status_encode(
                    k, 0, 0, 2500, cells, int(round(amps[k] * 100)) if current else -1,
                    int(bat["discharged_mah"][i, k]) if current else -1,
                    int(round(bat["energy_wh"][i, k] * 36.0)) if current else -1, 50))
    wnd = flight.stream("wind", r["wind"], rng, offset_s=0.021)
    for i, t in enumerate(wnd.time_s):
        we, wn = wnd["wind_mps"][i]
        if wind == "WIND":
            speed = float(np.hypot(we, wn))
            frm = float(np.degrees(np.arctan2(-we, -wn)) % 360.0)
            send(vehicle, t, vehicle.wind_encode(frm, speed, 0.0))
        else:
            send(vehicle, t, vehicle.wind_cov_encode(int(t * 1e6), wn, we, 0.0, 0.01, 0.01,
                                                     0.5, 1.0, 1.0))
    arm_t, disarm_t = flight.arm_times_s()
    for t in np.arange(0.0, flight.duration_s, 1.0) + 0.3 + t_first:
        armed = arm_t <= t < disarm_t
        send(vehicle, t, vehicle.heartbeat_encode(mav_type, 3, 128 * armed | 1, 3, 4))
        send(gcs, t + 0.5, gcs.heartbeat_encode(6, 8, 0, 0, 4))
    records.sort(key=lambda x: x[0])
    Path(path).write_bytes(b"".join(b for _, b in records))
    return Path(path)


# -- M100 table ------------------------------------------------------------------------------

def write_m100(flight: SyntheticFlight, path: Path, rng: np.random.Generator,
               rates: dict | None = None, flight_id: int = 1) -> Path:
    """The flight as the M100 data set's Parquet (one battery: V of the first pack, I the
    current that gives the total power), sampled at the position rate."""
    import pandas as pd
    from scipy.spatial.transform import Rotation

    r = _rates(rates)
    pos = flight.stream("position", r["position"], rng)
    t = pos.time_s
    bat = flight.stream("battery", r["position"], rng)
    volts = bat["voltage_v"][:, 0]
    power = np.sum(bat["voltage_v"] * bat["current_a"], axis=1)
    air = flight.stream("airspeed", r["position"], rng)["airspeed_mps"]
    lat, lon, alt = _latlonalt(flight, pos["position_m"])
    yaw_enu = 90.0 - pos["yaw_deg"]
    rot = Rotation.from_euler("z", yaw_enu[:, None], degrees=True)
    body = rot.inv().apply(pos["velocity_mps"])
    q = rot.as_quat()
    table = pd.DataFrame({
        "flight": flight_id, "time": t - t[0], "wind_speed": air,
        "battery_voltage": volts, "battery_current": power / volts,
        "position_x": lon, "position_y": lat, "position_z": alt,
        "orientation_x": q[:, 0], "orientation_y": q[:, 1], "orientation_z": q[:, 2],
        "orientation_w": q[:, 3], "velocity_x": body[:, 0], "velocity_y": body[:, 1],
        "velocity_z": body[:, 2], "commanded_speed_mps": flight.recipe.speed_mps,
        "payload_g": flight.recipe.payload_g, "commanded_altitude_m": flight.recipe.altitude_m,
        "route": "S1"})
    table.to_parquet(path)
    return Path(path)
