"""The common end of the flight controllers' readers (ULog, DataFlash, tlog): `assemble`.

Their streams, each at its own rate, become one table on the position stream's times — power
Σ V·I over the battery instances, each instance's V·I interpolated linearly between its own
messages; the wind estimate interpolated; the armed state held from each change to the next.
It says in `FlightMeta.notes` what a planner should know of the record: a battery instance
without current, the battery messages' rate where it is below what a phase needs
(`MIN_BATTERY_HZ`), how far a cumulative energy counter differs from ∫V·I.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from windscout.energy.log import FlightLog, FlightMeta
from windscout.errors import DataFileError

# The lowest battery-message rate (Hz) at which each phase's energy terms are still fitted
# within 2 % of the values the synthetic calibration set was flown with (five flights, battery
# in tlogs at 10, 5, 2, 1, 0.5, 0.2 Hz, worst of 3 noise seeds: benchmarks/
# bench_battery_rate.py; the times come from the position stream and do not depend on it).
# Take-off (takeoff_wh) lasts a few seconds, landing's is a slow metre; the ground phase's
# avionics draw is small against the current noise (2.03 % at 5 Hz); a leg's acceleration
# energy (stop_wh_per_mps) is spent in seconds (its power curve alone holds to 0.5 Hz:
# 1.6 %); stops, climbs and descents are averaged over their length.
# (tests/test_energy_logs.py::test_battery_rate_floor checks the 1 Hz row.)
MIN_BATTERY_HZ = {"takeoff": 10.0, "landing": 2.0, "ground": 10.0, "leg": 2.0, "climb": 0.5,
                  "stop": 0.5, "descent": 0.2}
# the terms each phase's battery floor protects (benchmarks/bench_battery_rate.py measures it)
PHASE_TERMS = {"takeoff": ("takeoff_wh",), "landing": ("landing_wh",), "ground": ("avionics_w",),
               "stop": ("hover_power_w", "dwell_s", "yaw_s_per_90deg"),
               "leg": ("accel_mps2", "stop_wh_per_mps"),
               "climb": ("climb_speed_mps", "climb_power_w"),
               "descent": ("descent_speed_mps", "descent_power_w", "approach_s")}
RATE_SLACK = 0.95  # a stream's median interval jitters: 9.9 Hz is a 10 Hz stream
# PX4 and MAVLink say "current unknown" with -1 (A or cA); a monitor without a current sensor
# may also report exactly 0 throughout.
UNKNOWN_CURRENT = -1.0


@dataclass(frozen=True)
class Battery:
    """One battery instance's messages: times (s), voltage (V), current (A; NaN unknown) and
    the flight controller's cumulative counter of energy drawn (Wh) where it keeps one."""

    instance: str
    time_s: np.ndarray
    voltage_v: np.ndarray
    current_a: np.ndarray | None
    counter_wh: np.ndarray | None = None


def _hold(t: np.ndarray, at: np.ndarray, value: np.ndarray) -> np.ndarray:
    """`value` held from each of its times `at` to the next, at times `t` (the first value
    before the first time)."""
    i = np.clip(np.searchsorted(at, t, side="right") - 1, 0, len(at) - 1)
    return np.asarray(value)[i]


def rate_hz(t: np.ndarray) -> float | None:
    return float(1.0 / np.median(np.diff(t))) if len(t) > 2 else None


def assemble(source: Path, fmt: str, flight: str, time_s: np.ndarray, position_m: np.ndarray,
             velocity_mps: np.ndarray, batteries: list[Battery],
             wind: tuple[np.ndarray, np.ndarray] | None = None,
             armed: tuple[np.ndarray, np.ndarray] | None = None,
             yaw: tuple[np.ndarray, np.ndarray] | None = None,
             notes: tuple[str, ...] = (), **meta) -> FlightLog:
    """One flight's table from a flight controller's streams (see the module text): the
    position stream's times `time_s` (s), its `position_m` (n, 3) east north up from any
    origin and `velocity_mps` (n, 3); `batteries`; `wind` (times, (k, 2) m/s toward east and
    north), `armed` (times, bool) and `yaw` (times, compass deg) where the log has them;
    `meta` the `FlightMeta` fields the reader knows."""
    name = f"{source}: flight {flight}"
    order = np.argsort(time_s, kind="stable")
    t = np.asarray(time_s, float)[order]
    keep = np.r_[True, np.diff(t) > 0]
    if keep.sum() < 10:
        raise DataFileError(f"{name}: only {int(keep.sum())} position samples")
    pick = order[keep]
    t = t[keep]
    pos = np.asarray(position_m, float)[pick]
    vel = np.asarray(velocity_mps, float)[pick]
    if not (np.all(np.isfinite(pos)) and np.all(np.isfinite(vel))):
        good = np.all(np.isfinite(pos), axis=1) & np.all(np.isfinite(vel), axis=1)
        t, pos, vel = t[good], pos[good], vel[good]
    t0 = float(t[0])
    pos = pos - [pos[0, 0], pos[0, 1], pos[0, 2]]
    notes = list(notes)
    power = np.zeros(len(t))
    measured = bool(batteries)
    counter_wh: float | None = 0.0
    integral_wh = 0.0
    rates = []
    if not batteries:
        notes.append("no battery: the log has no battery messages")
        power[:] = math.nan
    for bat in batteries:
        bt = np.asarray(bat.time_s, float)
        if len(bt) < 2:
            notes.append(f"battery {bat.instance}: fewer than two messages")
            measured = False
            continue
        rates.append(rate_hz(bt))
        cur = None if bat.current_a is None else np.asarray(bat.current_a, float)
        if cur is None or not np.any(np.isfinite(cur) & (cur != 0)):
            notes.append(f"battery {bat.instance}: no current: the battery monitor logs "
                         "voltage only")
            measured = False
            continue
        cur = np.where(np.isfinite(cur), cur, np.interp(bt, bt[np.isfinite(cur)],
                                                        cur[np.isfinite(cur)]))
        p = np.asarray(bat.voltage_v, float) * cur
        power += np.interp(t, bt, p)
        integral_wh += float(np.trapezoid(p, bt) / 3600.0)
        if bat.counter_wh is not None and counter_wh is not None:
            c = np.asarray(bat.counter_wh, float)
            c = c[np.isfinite(c)]
            counter_wh = counter_wh + float(c[-1] - c[0]) if len(c) > 1 else None
        else:
            counter_wh = None
    if not measured:
        power[:] = math.nan
        counter_wh = None
    if counter_wh is not None and integral_wh > 0:
        notes.append(f"the flight controller's energy counter: {counter_wh:.3f} Wh over the "
                     f"record, ∫V·I {integral_wh:.3f} Wh "
                     f"({100.0 * (integral_wh - counter_wh) / counter_wh:+.2f} %)"
                     if counter_wh > 0 else "the energy counter did not advance")
    rate = min(r for r in rates if r) if any(rates) else None
    if rate is not None:
        low = [k for k, need in MIN_BATTERY_HZ.items() if rate < RATE_SLACK * need]
        if low:
            notes.append(f"battery messages at {rate:.2g} Hz: below the rate at which "
                         f"{', '.join(low)} can be fitted "
                         f"({', '.join(f'{MIN_BATTERY_HZ[k]:g} Hz' for k in low)}); their "
                         "terms from this log are not trusted")
    wind_mps = None
    if wind is not None and len(wind[0]) >= 1:
        wt = np.asarray(wind[0], float)
        wv = np.asarray(wind[1], float)
        ok = np.all(np.isfinite(wv), axis=1)
        if ok.any():
            wind_mps = np.column_stack([np.interp(t, wt[ok], wv[ok, 0]),
                                        np.interp(t, wt[ok], wv[ok, 1])])
    airborne = None
    if armed is not None and len(armed[0]):
        at = np.asarray(armed[0], float)
        o = np.argsort(at, kind="stable")
        airborne = _hold(t, at[o], np.asarray(armed[1], bool)[o])
    yaw_deg = None
    if yaw is not None and len(yaw[0]) > 1:
        yt = np.asarray(yaw[0], float)
        yr = np.unwrap(np.radians(np.asarray(yaw[1], float)))
        yaw_deg = np.degrees(np.interp(t, yt, yr)) % 360.0
    meta_obj = FlightMeta(current_measured=measured, energy_counter_wh=counter_wh,
                          battery_rate_hz=rate, notes=tuple(notes), **meta)
    return FlightLog(flight=flight, source=str(source), format=fmt, time_s=t - t0,
                     position_m=pos, velocity_mps=vel, power_w=power, wind_mps=wind_mps,
                     yaw_deg=yaw_deg, airborne=airborne, meta=meta_obj)
