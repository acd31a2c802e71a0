"""Fit a vehicle profile's energy terms to flights: `windscout energy fit`.

Each flight is split into phases (`energy.phases`) and read as a planner would have known it
(`energy.route.planned_flight`): the same view `energy check` predicts from, so every term is
fitted on the quantities its prediction uses. In order:

1. `avionics_w` — the mean power of the ground phases with the motors off (`GROUND_EDGE_S`
   from each edge left out).
2. `hover_power_w` — the duration-weighted mean power of the stops of at least `MIN_STOP_S`,
   each brought to `mass_kg` by the payload rule of `physics.vehicle` ((m/m0)^1.5).
3. The level-flight power curve (`blade_share`, `induced_velocity_mps`,
   `parasite_w_per_mps3`) — Zeng's eq. 12 anchored on that hover power, fitted by bounded
   least squares of the relative error to each leg's mean power over its cruise (the samples
   within `CRUISE_BAND` of its cruise speed) against the airspeed there (ground velocity minus
   the flight's wind), each at its payload. The rotor's tip speed `tip_speed_mps` (Ω·R in
   hover) is given, not fitted (`tip_speed_mps=`, else the base profile's, else Zeng's Table
   I): electrical power over airspeed cannot tell it from the blade-profile share (fitted
   together, 0.1 % noise on power moves them 40 % and 12 % while the curve stays put); at a
   given tip speed the other three are pinned.
4. `accel_mps2`, `jerk_mps3` — t = d/V + V/a + a/j over the legs (`rest_to_rest`: lower
   where a leg is too short to reach V), V the commanded speed, then refined on the times
   between each leg's rise and fall through `CROSSING_MPS` (the model's time less twice its
   time from rest to that speed: no extrapolation to rest, which noise moves most); `dwell_s`,
   `yaw_s_per_90deg` — t = dwell + yaw·ψ/90 over the stops, ψ the heading change into the
   next leg (bounded least squares).
5. `climb_speed_mps`, `vertical_accel_mps2` — t = h/v + v/a over the climbs (v the logs'
   commanded climb speed where they say it); `descent_speed_mps`, `approach_s` — t = h/v +
   v/a + approach over the descents, the approach only on those to the ground.
6. `climb_power_w`, `descent_power_w`, `stop_wh_per_mps`, `takeoff_wh`, `landing_wh` — so that
   the predicted energies of those phases, at the predicted times, add up to the measured
   ones (least squares; per unit of hover-power scaling for the payload).

A term the flights cannot pin down (no ground phase for the avionics draw, no yaw for the
yaw time, legs at one airspeed for the curve) keeps the base profile's value, or the stated
default, and is named in `FitResult.unpinned` with the reason.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import least_squares, lsq_linear

from windscout.energy.phases import crossing_time_s
from windscout.energy.route import PlannedFlight, predict, yaw_into_legs_deg
from windscout.errors import WindscoutError
from windscout.physics.vehicle import (
    TERMS,
    VehicleProfile,
    flown_dz_m,
    rest_to_rest,
    vehicle_from_dict,
)

GROUND_EDGE_S = 1.0
# a hover is a stop of at least this long: a shorter one is the braking into it and the start
# of the next leg (the M100's 1-2 s corner stops draw 548 W against its 448 W hover)
MIN_STOP_S = 2.0
CRUISE_BAND = 0.05
MIN_CURVE_SPAN_MPS = 3.0  # the power curve needs cruise airspeeds spread this wide
# accel and jerk from the legs' speed crossings of these levels (m/s), each at most this
# share of the leg's peak, where at least MIN_CROSSING_ROWS (leg, level) pairs have them
CROSSING_MPS = (0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0)
CROSSING_SHARE = 0.4
MIN_CROSSING_ROWS = 8
# Zeng, Xu & Zhang 2019, Table I: the curve's shape where the flights cannot pin it.
ZENG_SHAPE = {"blade_share": 79.8563 / (79.8563 + 88.6279), "tip_speed_mps": 120.0,
              "induced_velocity_mps": 4.03,
              "parasite_w_per_mps3": 0.5 * 0.6 * 1.225 * 0.05 * 0.503}
CURVE_SE_MAX = 0.01  # a curve term fitted looser than this (one standard error) is named
FITTED_SHAPE = ("blade_share", "induced_velocity_mps", "parasite_w_per_mps3")  # at a tip speed
CURVE_BOUNDS = {"blade_share": (0.01, 0.95), "tip_speed_mps": (30.0, 300.0),
                "induced_velocity_mps": (1.0, 30.0), "parasite_w_per_mps3": (0.0, 1.0)}


@dataclass
class FitResult:
    """The fitted profile, the flights it was fitted on, and the terms they could not pin
    down (term -> why, the value kept and where it came from)."""

    profile: VehicleProfile
    flights: list[PlannedFlight]
    unpinned: dict[str, str] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)


def _scale(payload_kg: float, mass_kg: float) -> float:
    return ((mass_kg + payload_kg) / mass_kg) ** 1.5


def fit_profile(flights: list[PlannedFlight], name: str, mass_kg: float, battery_wh: float,
                base: VehicleProfile | None = None, cruise_speed_mps: float | None = None,
                max_airspeed_mps: float | None = None, reserve_fraction: float | None = None,
                description: str = "", source: str = "",
                given: dict[str, str] | None = None, tip_speed_mps: float | None = None
                ) -> FitResult:
    """Fit every term of the `zeng` model to `flights` (see the module text); `given`: where
    the mass, battery, speeds and tip speed given as arguments come from (term -> source)."""
    given = given or {}
    if not flights:
        raise WindscoutError("no flight to fit: every log was skipped")
    values: dict[str, float] = {}
    sources: dict[str, str] = {}
    unpinned: dict[str, str] = {}
    notes: list[str] = []
    n_flights = len(flights)
    tag = f"energy fit on {n_flights} flight{'s' * (n_flights != 1)}"

    def keep(term: str, why: str, default: float | None = None) -> None:
        """A term the flights do not pin: the base profile's value, else `default`."""
        if base is not None and term in base.terms:
            values[term] = base.terms[term]
            sources[term] = f"{base.sources.get(term, '')} (kept from {base.name})".strip()
            unpinned[term] = f"{why}; kept {base.name}'s {values[term]:g}"
        elif default is not None:
            values[term] = default
            sources[term] = f"not pinned by the logs ({why}); default {default:g}"
            unpinned[term] = f"{why}; default {default:g}"
        else:
            raise WindscoutError(f"energy fit: {term} ({TERMS[term].text}): {why}, and no "
                                 "--base profile to take it from")

    values["mass_kg"] = float(mass_kg)
    sources["mass_kg"] = given.get("mass_kg", "given (take-off mass, no payload)")
    values["battery_wh"], sources["battery_wh"] = float(battery_wh), given.get("battery_wh",
                                                                              "given")
    values["reserve_fraction"] = (reserve_fraction if reserve_fraction is not None else
                                  base.reserve_fraction if base is not None else 0.2)
    sources["reserve_fraction"] = "windscout's default share kept for landing"
    m0 = values["mass_kg"]

    # 1. avionics
    ground_p, ground_t = [], []
    for f in flights:
        log = f.fp.log
        for p in f.fp.of("ground"):
            t = log.time_s[p.i0:p.i1 + 1]
            pick = (t > t[0] + GROUND_EDGE_S) & (t < t[-1] - GROUND_EDGE_S)
            if pick.sum() >= 2:
                ground_p.append(float(np.trapezoid(log.power_w[p.i0:p.i1 + 1][pick], t[pick])))
                ground_t.append(float(t[pick][-1] - t[pick][0]))
    if sum(ground_t) > 0:
        avionics = sum(ground_p) / sum(ground_t)
        if avionics < 0:
            notes.append(f"the current sensor reads {avionics:.2f} W on the ground with the "
                         "motors off; avionics draw taken as 0")
            avionics = 0.0
        values["avionics_w"] = avionics
        sources["avionics_w"] = (f"{tag}: mean power over {sum(ground_t):.0f} s on the "
                                 "ground with the motors off")
    else:
        keep("avionics_w", "no ground phase with the motors off in the logs", 0.0)
    pa = values["avionics_w"]

    # 2. hover
    hover_e = hover_t = 0.0
    n_stops = 0
    for f in flights:
        s = _scale(f.payload_kg, m0)
        for p in f.fp.of("stop"):
            if p.duration_s >= MIN_STOP_S:
                hover_e += (pa + (p.power_w - pa) / s) * p.duration_s
                hover_t += p.duration_s
                n_stops += 1
    hover_from_curve = hover_t == 0  # no hover to measure: the curve's P(0), if it is fitted
    if not hover_from_curve:
        values["hover_power_w"] = hover_e / hover_t
        sources["hover_power_w"] = (f"{tag}: mean power over {n_stops} stops ({hover_t:.0f} s) "
                                    f"at {m0:g} kg")

    # 3. the level-flight curve
    air, power, scale = [], [], []
    for f in flights:
        log, w = f.fp.log, f.wind.vector_mps
        for p in f.fp.legs:
            if not p.cruise_mps:
                continue
            v = log.velocity_mps[p.i0:p.i1 + 1, :2]
            speed = np.hypot(v[:, 0], v[:, 1])
            band = np.abs(speed - p.cruise_mps) <= CRUISE_BAND * p.cruise_mps
            if band.sum() < 3:
                continue
            air.append(float(np.mean(np.hypot(*(v[band] - w).T))))
            power.append(float(np.mean(log.power_w[p.i0:p.i1 + 1][band])))
            scale.append((m0 + f.payload_kg) / m0)
    curve_terms = list(ZENG_SHAPE)
    curve_pinned = len(air) >= 4 and max(air) - min(air) >= MIN_CURVE_SPAN_MPS
    if tip_speed_mps is not None:
        values["tip_speed_mps"] = float(tip_speed_mps)
        sources["tip_speed_mps"] = given.get("tip_speed_mps", "given (the rotor's tip speed "
                                             "in hover, Ω·R)")
    elif curve_pinned:
        keep("tip_speed_mps", "electrical power over airspeed cannot tell the rotor's tip "
             "speed from its blade-profile share (give --tip-speed: Ω·R in hover)",
             ZENG_SHAPE["tip_speed_mps"])
    if curve_pinned:
        start_hover = (values["hover_power_w"] if not hover_from_curve
                       else float(np.min(power)) if base is None else base.hover_power_w)
        fitted, se = _fit_curve(np.array(air), np.array(power), np.array(scale), start_hover,
                                pa, base, values["tip_speed_mps"], fit_hover=hover_from_curve)
        what = ("anchored on hover" if not hover_from_curve else
                f"with hover as P(0) (no stop of {MIN_STOP_S:g} s to measure it on)")
        for k, v in fitted.items():
            values[k] = v
            sources[k] = (f"{tag}: Zeng eq. 12 {what}, least squares over {len(air)} legs' "
                          f"cruise power at {min(air):.1f}-{max(air):.1f} m/s airspeed")
        max_flown = max(air)
        at_bound = [k for k in FITTED_SHAPE if min(abs(values[k] - b) for b in CURVE_BOUNDS[k])
                    <= 1e-6 * max(1.0, abs(values[k]))]
        for k in FITTED_SHAPE:  # fitted, but too loosely to stand for the vehicle on its own
            rel = se[k] / max(abs(values[k]), 1e-12)
            if k in at_bound or rel <= CURVE_SE_MAX:
                continue
            how = (f"too few legs ({len(air)}) to estimate its error" if not math.isfinite(rel)
                   else f"fitted to ±{100 * rel:.0f} % (one standard error)")
            unpinned[k] = (f"{how}: the legs' airspeeds ({min(air):.1f}-{max(air):.1f} m/s) "
                           "do not separate it from the curve's other terms; the curve P(V) "
                           "they make is what these flights pin")
        if at_bound:
            notes.append(f"the power curve's {', '.join(at_bound)} at a bound of its range "
                         f"(at a tip speed of {values['tip_speed_mps']:g} m/s): the curve "
                         "P(V) is what the flights pin")
    else:
        why = (f"{len(air)} legs with a steady cruise, airspeeds "
               f"{(max(air) - min(air)) if air else 0:.1f} m/s apart (need 4 over "
               f"{MIN_CURVE_SPAN_MPS:g} m/s)")
        if hover_from_curve:
            keep("hover_power_w", f"no stop of at least {MIN_STOP_S:g} s, and {why}")
        for k in curve_terms:
            if k not in values:
                keep(k, why, ZENG_SHAPE[k])
        max_flown = max(air) if air else None
    if values["hover_power_w"] <= pa:
        raise WindscoutError(f"energy fit: hover power {values['hover_power_w']:.1f} W is not "
                             f"above the avionics draw {pa:.1f} W; check the current sensor")

    # 4. accel from the legs' times, dwell and yaw from the stops' times
    legs_rows, stop_rows = [], []  # (d, V, t) per leg; (psi, t) per stop
    cross_rows = []  # (d, V, level, t) per leg and level: the time between its crossings
    for f in flights:
        ph, yaw = f.phases, yaw_into_legs_deg(f.route_m)
        # phases: takeoff, motion0, stop1, motion1, stop2, ..., motionK, landing
        for j in range(1, (len(ph) - 3) // 2 + 1):
            after = ph[2 * j + 1]
            stop_rows.append((float(yaw[j]) if after.kind == "leg" else 0.0,
                              ph[2 * j].duration_s))
        for i, motion in enumerate(ph[1:-1:2]):
            if motion.kind == "leg":
                d = float(np.hypot(*(f.route_m[i + 1, :2] - f.route_m[i, :2])))
                legs_rows.append((d, _peak(f, i), motion.duration_s))
                v = _peak(f, i)
                cross_rows.extend((d, v, level, t) for level, t in
                                  _crossings(f.fp.log, motion, v))
    leg_speeds = np.array([r[1] for r in legs_rows])
    if legs_rows and np.ptp(leg_speeds) >= 1.0:
        values["accel_mps2"], values["jerk_mps3"] = _fit_accel(legs_rows)
        sources["accel_mps2"] = sources["jerk_mps3"] = (
            f"{tag}: t = d/V + V/a + a/j over {len(legs_rows)} rest-to-rest legs at "
            f"{leg_speeds.min():g}-{leg_speeds.max():g} m/s")
        if len(cross_rows) >= MIN_CROSSING_ROWS:
            values["accel_mps2"], values["jerk_mps3"] = _fit_crossings(
                cross_rows, values["accel_mps2"], values["jerk_mps3"])
            levels = sorted({r[2] for r in cross_rows})
            sources["accel_mps2"] = sources["jerk_mps3"] = (
                f"{tag}: the times between each leg's crossings of "
                f"{'/'.join(f'{x:g}' for x in levels)} m/s (t = d/V + V/a + a/j less twice "
                f"the time from rest to that speed) over {len(legs_rows)} rest-to-rest "
                f"legs at {leg_speeds.min():g}-{leg_speeds.max():g} m/s")
    elif legs_rows:  # one speed: V/a and a/j are one constant; the acceleration takes it
        d, v, t = (np.array(c, float) for c in zip(*legs_rows))
        values["accel_mps2"] = float(least_squares(
            lambda x: rest_to_rest(d, v, x[0])[1] - t, [max(v.mean(), 1.0)],
            bounds=([1e-3], [np.inf])).x[0])
        sources["accel_mps2"] = (f"{tag}: t = d/V + V/a over {len(legs_rows)} legs, all at "
                                 f"{v.mean():.3g} m/s")
        keep("jerk_mps3", "every leg flies one speed: V/a and a/j cannot be told apart", 0.0)
    else:
        keep("accel_mps2", "no leg in the logs")
        keep("jerk_mps3", "no leg in the logs", 0.0)
    psis = np.array([r[0] for r in stop_rows])
    if len(stop_rows) and np.ptp(psis) >= 30.0:
        sol = lsq_linear(np.column_stack([np.ones(len(psis)), psis / 90.0]),
                         np.array([r[1] for r in stop_rows]), bounds=(0.0, np.inf))
        values["dwell_s"], values["yaw_s_per_90deg"] = (float(x) for x in sol.x)
        sources["dwell_s"] = sources["yaw_s_per_90deg"] = (
            f"{tag}: t = dwell + yaw·ψ/90 over {len(stop_rows)} stops yawing "
            f"{psis.min():.0f}-{psis.max():.0f}°")
    elif stop_rows:
        values["dwell_s"] = float(np.mean([r[1] for r in stop_rows]))
        sources["dwell_s"] = f"{tag}: mean time of {len(stop_rows)} stops"
        keep("yaw_s_per_90deg", "the stops' heading changes do not vary by 30°", 0.0)
    else:
        keep("dwell_s", "no stop in the logs", 0.0)
        keep("yaw_s_per_90deg", "no stop in the logs", 0.0)

    # 5. vertical speeds and acceleration (and the final approach of descents to the ground)
    sample_s = float(np.median(np.concatenate([np.diff(f.fp.log.time_s) for f in flights])))
    climb_set = _commanded(flights, "climb_speed_mps")
    descent_set = _commanded(flights, "descent_speed_mps")
    h, t, _ = _vertical(flights, "climb")
    c = math.inf  # the climbs' time over h/v (v/a), where the logs pin it
    if climb_set is not None and len(h):
        values["climb_speed_mps"] = climb_set
        sources["climb_speed_mps"] = "the logs' commanded climb speed"
        c = max(float(np.mean(t - h / climb_set)), 0.0)
        values["vertical_accel_mps2"] = climb_set / c if c > 1e-6 else 0.0
        sources["vertical_accel_mps2"] = f"{tag}: t = h/v + v/a over {len(h)} climbs"
    elif len(h) >= 2 and np.ptp(h) > 1.0:
        sol = lsq_linear(np.column_stack([h, np.ones_like(h)]), t, bounds=(0.0, np.inf))
        values["climb_speed_mps"] = 1.0 / max(float(sol.x[0]), 1e-3)
        c = float(sol.x[1])
        values["vertical_accel_mps2"] = values["climb_speed_mps"] / c if c > 1e-6 else 0.0
        sources["climb_speed_mps"] = sources["vertical_accel_mps2"] = (
            f"{tag}: t = h/v + v/a over {len(h)} climbs of {h.min():.0f}-{h.max():.0f} m")
    elif len(h):
        values["climb_speed_mps"] = float(np.sum(h * h) / np.sum(h * t))
        sources["climb_speed_mps"] = f"{tag}: t = h / v over {len(h)} climbs"
        keep("vertical_accel_mps2", "the climbs are all of one height", 0.0)
    else:
        keep("climb_speed_mps", "no climb in the logs")
        keep("vertical_accel_mps2", "no climb in the logs", 0.0)
    if c < 2.0 * sample_s:  # v/a within a sample at either end: not measurable
        del values["vertical_accel_mps2"]
        keep("vertical_accel_mps2", f"the climbs take {c:.2f} s over h/v, within a position "
             f"sample ({sample_s:.2f} s) at either end: the logs cannot tell the vertical "
             "acceleration from instant", 0.0)
    h, t, ground = _vertical(flights, "descent")
    if len(h):
        a_v = values["vertical_accel_mps2"]
        v_d, approach = _fit_descent(h, t, ground, a_v, descent_set)
        values["descent_speed_mps"] = v_d
        sources["descent_speed_mps"] = (
            "the logs' commanded descent speed" if descent_set is not None else
            f"{tag}: t = h/v + v/a (+ approach to the ground) over {len(h)} descents")
        if ground.any() and np.ptp(h[ground]) > 1.0:
            values["approach_s"] = approach
            sources["approach_s"] = (f"{tag}: t = h/v + v/a + approach over "
                                     f"{int(ground.sum())} descents to the ground from "
                                     f"{h[ground].min():.0f}-{h[ground].max():.0f} m")
        else:
            keep("approach_s", "the descents to the ground do not vary in height", 0.0)
    else:
        keep("descent_speed_mps", "no descent in the logs")
        keep("approach_s", "no descent in the logs", 0.0)

    # take-off and landing times: their mean durations
    for kind in ("takeoff", "landing"):
        times = [p.duration_s for f in flights for p in f.phases if p.kind == kind]
        if times:
            values[f"{kind}_s"] = float(np.mean(times))
            sources[f"{kind}_s"] = f"{tag}: mean time of {len(times)} {kind}s"
        else:
            keep(f"{kind}_s", f"no {kind} in the logs", 0.0)

    # 6. energies at the predicted times
    draft = _profile(values, sources, name, description, source, cruise_speed_mps,
                     max_airspeed_mps, max_flown, base, flights, given)
    energies = _fit_energies(draft, flights)
    for term, (value, n) in energies.items():
        if n:
            values[term] = value
            sources[term] = f"{tag}: predicted = measured over {n} phases"
        else:
            keep(term, f"no phase of the logs measures {term}", 0.0)
    for term, v in values.items():  # a bound the optimiser met is the bound, not 1e-20
        if abs(v) < 1e-9:
            values[term] = 0.0
    profile = _profile(values, sources, name, description, source, cruise_speed_mps,
                       max_airspeed_mps, max_flown, base, flights, given)
    return FitResult(profile, flights, unpinned, notes)


def _profile(values, sources, name, description, source, cruise, max_air, max_flown, base,
             flights, given) -> VehicleProfile:
    values, sources = dict(values), dict(sources)
    for term, value, fallback, what in (
            ("cruise_speed_mps", cruise, None, "the median commanded speed of the logs"),
            ("max_airspeed_mps", max_air, max_flown,
             "the fastest cruise airspeed in the logs (a lower bound: the model is not "
             "extrapolated beyond it)")):
        if value is not None:
            values[term], sources[term] = float(value), given.get(term, "given")
        elif base is not None:
            values[term] = base.terms[term]
            sources[term] = f"{base.sources.get(term, '')} (kept from {base.name})".strip()
        elif term == "cruise_speed_mps":
            values[term] = float(np.median([f.speed_mps for f in flights]))
            sources[term] = what
        elif fallback is not None:
            values[term], sources[term] = round(float(fallback), 2), what
        else:
            raise WindscoutError(f"energy fit: {term}: no leg with a steady cruise to take it "
                                 "from; give it (--max-airspeed) or a --base profile")
    for term in ("climb_power_w", "descent_power_w", "takeoff_wh", "landing_wh",
                 "stop_wh_per_mps"):  # the draft's, before step 6 fits them
        if term not in values:
            values[term] = values["hover_power_w"] if term.endswith("_w") else 0.0
            sources[term] = "draft"
    if values["max_airspeed_mps"] < values["cruise_speed_mps"]:
        values["max_airspeed_mps"] = values["cruise_speed_mps"]
        sources["max_airspeed_mps"] += "; raised to the cruise speed"
    doc = {"name": name, "description": description, "source": source, "power_model": "zeng",
           "camera": base.camera if base is not None else None,
           "terms": {k: {"value": float(values[k]), "unit": TERMS[k].unit,
                         "source": sources.get(k, "")}
                     for k in TERMS if k in values and "zeng" in (TERMS[k].models or ("zeng",))}}
    return vehicle_from_dict(doc, f"fitted profile {name}")


def _curve(params: np.ndarray, tip: float, air: np.ndarray, scale: np.ndarray, hover: float,
           pa: float) -> np.ndarray:
    beta, v0, c = params
    rotor = hover - pa
    p0, pi = beta * rotor, (1.0 - beta) * rotor
    u2, v02 = tip**2 * scale, v0**2 * scale
    blade = p0 * (1.0 + 3.0 * air**2 / u2)
    induced = pi * np.sqrt(np.sqrt(1.0 + air**4 / (4.0 * v02**2)) - air**2 / (2.0 * v02))
    return pa + scale**1.5 * (blade + induced) + c * air**3


def _fit_curve(air, power, scale, hover, pa, base, tip: float, fit_hover: bool = False
               ) -> dict[str, float]:
    """The curve's shape terms at tip speed `tip` (and, `fit_hover`, its hover power P(0)
    too, from `hover`) by bounded least squares of the relative error, and each one's
    standard error."""
    names = list(FITTED_SHAPE)
    start = [base.terms.get(k, ZENG_SHAPE[k]) if base is not None else ZENG_SHAPE[k]
             for k in names]
    lo = [CURVE_BOUNDS[k][0] for k in names]
    hi = [CURVE_BOUNDS[k][1] for k in names]
    if fit_hover:
        names.append("hover_power_w")
        start.append(max(hover, pa + 1.0))
        lo.append(pa + 1e-6)
        hi.append(np.inf)
    start, lo, hi = np.array(start), np.array(lo), np.array(hi)
    start = np.clip(start, lo + 1e-9, np.where(np.isfinite(hi), hi - 1e-9, np.inf))

    def residual(x: np.ndarray) -> np.ndarray:
        p_hover = x[3] if fit_hover else hover
        return (_curve(x[:3], tip, air, scale, p_hover, pa) - power) / power

    sol = least_squares(residual, start, bounds=(lo, hi),
                        x_scale=np.maximum(np.abs(start), 1e-3))
    out = {k: float(v) for k, v in zip(names, sol.x)}
    # each term's standard error, from the residuals' spread and the Jacobian at the fit
    dof = len(air) - len(names)
    jtj = sol.jac.T @ sol.jac
    if dof > 0 and np.linalg.matrix_rank(jtj) == len(names):
        cov = np.linalg.inv(jtj) * float(np.sum(sol.fun**2)) / dof
        se = {k: float(np.sqrt(max(cov[i, i], 0.0))) for i, k in enumerate(names)}
    else:
        se = {k: math.inf for k in names}
    return out, se


def _fit_accel(rows) -> tuple[float, float]:
    """(a, j) of the legs' times t = d/V + V/a + a/j (`physics.vehicle.rest_to_rest`) over
    (d, V, t) rows, by bounded least squares from the linear solution of t - d/V = V/a + c."""
    d, v, t = (np.array(c, float) for c in zip(*rows))
    lin = lsq_linear(np.column_stack([v, np.ones_like(v)]), t - d / v, bounds=(0.0, np.inf))
    inv_a, c = max(float(lin.x[0]), 1e-3), float(lin.x[1])
    a0 = 1.0 / inv_a
    j0 = a0 / c if c > 1e-6 else a0 * 1e3

    def residual(x: np.ndarray) -> np.ndarray:
        return rest_to_rest(d, v, x[0], x[1])[1] - t

    sol = least_squares(residual, [a0, j0], bounds=([1e-3, 1e-3], [np.inf, np.inf]),
                        x_scale=[a0, j0])
    a, j = float(sol.x[0]), float(sol.x[1])
    if a / j < 1e-3:  # no constant overhead to the legs' times: no jerk limit (0)
        return float(least_squares(lambda x: rest_to_rest(d, v, x[0])[1] - t, [a],
                                   bounds=([1e-3], [np.inf])).x[0]), 0.0
    return a, j


def _crossings(log, leg, peak_mps: float) -> list[tuple[float, float]]:
    """(level, time s) for each of CROSSING_MPS at most CROSSING_SHARE of the leg's peak:
    the time between where its ground speed first rises through the level and last falls
    through it (linear between samples), where it stays above the level in between."""
    speed = np.hypot(log.velocity_mps[:, 0], log.velocity_mps[:, 1])
    t = log.time_s
    lo, hi = leg.i0, leg.i1
    out = []
    for level in CROSSING_MPS:
        if level > CROSSING_SHARE * peak_mps:
            continue
        above = np.flatnonzero(speed[lo:hi + 1] >= level) + lo
        if len(above) < 2 or above[0] == lo or above[-1] == hi \
                or len(above) != above[-1] - above[0] + 1:
            continue
        r, f = int(above[0]), int(above[-1])
        rise = crossing_time_s(t[r - 1:r + 2], speed[r - 1:r + 2], level)
        fall = crossing_time_s(t[f - 1:f + 2], speed[f - 1:f + 2], level)
        out.append((level, float(fall - rise)))
    return out


def _from_rest_s(level: np.ndarray, a: float, j: float) -> np.ndarray:
    """Time from rest to `level` m/s on the model's jerk-limited speed change
    (`physics.vehicle.rest_to_rest`): ∝ √level while the acceleration builds up, linear
    after."""
    c = a / j
    built = a * c / 2.0  # the speed when the acceleration reaches a
    return np.where(level <= built, np.sqrt(2.0 * level / j), c + (level - built) / a)


def _fit_crossings(rows, a0: float, j0: float) -> tuple[float, float]:
    """(a, j) by least squares of the times between the legs' speed crossings (`_crossings`):
    t = d/V + V/a + a/j − 2·(time from rest to the level). No extrapolation to rest: the
    crossings of a steep part of the speed profile are what noise moves least."""
    d, v, level, t = (np.array(c, float) for c in zip(*rows))

    def residual(x: np.ndarray) -> np.ndarray:
        return rest_to_rest(d, v, x[0], x[1])[1] - 2.0 * _from_rest_s(level, x[0], x[1]) - t

    j0 = j0 if j0 > 0 else a0 / 0.1
    sol = least_squares(residual, [a0, j0], bounds=([1e-3, 1e-3], [np.inf, np.inf]),
                        x_scale=[a0, j0])
    return float(sol.x[0]), float(sol.x[1])


def _vertical(flights: list[PlannedFlight], kind: str
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Heights (m), times (s) and whether each ends on the ground, of the climbs or
    descents of the planned flights."""
    h, t, ground = [], [], []
    for f in flights:
        for i, p in enumerate(f.phases[1:-1:2]):
            if p.kind == kind:
                a, b = f.route_m[i, 2], f.route_m[i + 1, 2]
                dz = abs(float(flown_dz_m(a, b)))
                if dz > 0 and p.duration_s > 0:
                    h.append(dz)
                    t.append(p.duration_s)
                    ground.append(bool(b <= 0))
    return np.array(h), np.array(t), np.array(ground, bool)


def _commanded(flights: list[PlannedFlight], field: str) -> float | None:
    """The vertical speed every log says its flight controller was set to, else None."""
    values = {getattr(f.fp.log.meta, field) for f in flights}
    return float(values.pop()) if len(values) == 1 and None not in values else None


def _fit_descent(h: np.ndarray, t: np.ndarray, ground: np.ndarray, accel: float,
                 speed: float | None = None) -> tuple[float, float]:
    """(v, approach s) of t = h/v + v/a + approach·[to the ground] (`rest_to_rest` at the
    vertical acceleration a found on the climbs), bounded least squares; the approach is 0
    where no descent reaches the ground or they all start at one height."""
    fit_approach = bool(ground.any() and np.ptp(h[ground]) > 1.0)
    lin = lsq_linear(np.column_stack([h, ground.astype(float) if fit_approach
                                      else np.zeros_like(h)]), t, bounds=(0.0, np.inf))
    v0 = 1.0 / max(float(lin.x[0]), 1e-3)

    def residual(x: np.ndarray) -> np.ndarray:
        return (rest_to_rest(h, np.full_like(h, x[0]), accel)[1]
                + x[1] * (ground if fit_approach else 0.0) - t)

    if speed is not None:  # the commanded speed is known: only the approach is fitted
        extra = t - rest_to_rest(h, np.full_like(h, speed), accel)[1]
        approach = max(float(np.mean(extra[ground])), 0.0) if fit_approach else 0.0
        return float(speed), approach
    sol = least_squares(residual, [v0, float(lin.x[1])], bounds=([1e-2, 0.0], [np.inf, np.inf]))
    return float(sol.x[0]), float(sol.x[1]) if fit_approach else 0.0


def _fit_energies(draft: VehicleProfile, flights: list[PlannedFlight]
                  ) -> dict[str, tuple[float, int]]:
    """climb/descent power, take-off/landing energy and the stop term, fitted so that the
    predicted phases (at the draft's times) add up to the measured (see the module text)."""
    pa, m0 = draft.avionics_w, draft.mass_kg
    sums: dict[str, list[float]] = {k: [0.0, 0.0, 0] for k in (
        "climb_power_w", "descent_power_w", "takeoff_wh", "landing_wh")}
    k_num = k_den = 0.0
    n_k = 0
    for f in flights:
        pred = predict(draft, f)
        s = _scale(f.payload_kg, m0)
        h_scale = draft.hover_scale(f.payload_kg)
        for meas, p in zip(f.phases, pred, strict=True):
            if meas.kind in ("climb", "descent") and p.time_s > 0:
                term = f"{meas.kind}_power_w"
                # E·3600 = (pa + (P0 - pa)·s)·t  ->  P0 = pa + (E·3600/t - pa)/s
                acc = sums[term]
                acc[0] += (meas.energy_wh * 3600.0 - pa * p.time_s * (1 - s))
                acc[1] += s * p.time_s
                acc[2] += 1
            elif meas.kind in ("takeoff", "landing"):
                acc = sums[f"{meas.kind}_wh"]
                acc[0] += meas.energy_wh
                acc[1] += h_scale
                acc[2] += 1
        # the stop term: each leg's energy beyond level flight over its predicted time
        for j in range(1, len(f.phases) - 1, 2):
            if f.phases[j].kind != "leg":
                continue
            peak = _peak(f, (j - 1) // 2, draft)
            resid = f.phases[j].energy_wh - (pred[j].energy_wh - draft.stop_wh_per_mps * peak)
            k_num += peak * resid
            k_den += peak * peak
            n_k += 1
    out: dict[str, tuple[float, int]] = {}
    for term, (num, den, n) in sums.items():
        out[term] = (num / den if den > 0 else 0.0, n)
    out["stop_wh_per_mps"] = (k_num / k_den if k_den > 0 else 0.0, n_k)
    return out


def _peak(f: PlannedFlight, i: int, profile: VehicleProfile | None = None) -> float:
    """The ground speed of route leg i of a planned flight: the commanded speed, or with a
    profile its peak there (capped by the maximum airspeed, lower on a short leg)."""
    a, b = f.route_m[i], f.route_m[i + 1]
    d = b[:2] - a[:2]
    dist = float(np.hypot(*d))
    if dist <= 0:
        return 0.0
    if profile is None:
        return float(f.leg_speeds_mps[i])
    legs = profile.level_legs(d[None] / dist, np.array([dist]), f.wind.vector_mps[None],
                              float(f.leg_speeds_mps[i]), f.payload_kg)
    return float(legs.ground_speed_mps[0])


def rms(x) -> float:
    x = np.asarray(x, float)
    return float(math.sqrt(np.mean(x**2))) if len(x) else math.nan
