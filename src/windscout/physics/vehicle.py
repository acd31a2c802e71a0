"""Vehicle profiles: the one flight-energy model of a real drone, in time, read from YAML.

`windscout plan`, `score`, `fly mission`, `calibrate` and `energy fit` / `energy check` all
read this model; nothing else states what a real drone spends.

**The model.** A flight is a sequence of rest-to-rest legs between stops (every waypoint is a
stop, as a survey drone flies a lawnmower's lanes and as the M100 flew its routes):

- *Level flight*: electrical power P(V) against airspeed V — Zeng, Xu & Zhang (IEEE TWC 18(4),
  2019) eq. 12, P(V) = P0(1 + 3V²/U²) + P_i(√(1 + V⁴/4v0⁴) − V²/2v0²)^½ + c·V³, anchored on a
  measured hover power (P0 + P_i = hover power − avionics, P0 = `blade_share` of it), plus
  the avionics draw. A leg of ground distance d at ground speed V_g (the commanded speed, or
  less where the wind would need more than `max_airspeed_mps`: the largest V_g with
  |V_g·u − w| ≤ max airspeed) takes t = d/V_g + V_g/a + a/j with a speed profile of
  acceleration a (`accel_mps2`) and jerk j (`jerk_mps3`; `rest_to_rest`: a leg too short for
  V_g peaks lower; a = 0 means speed changes take no time, the paper's grid),
  and costs P(|V_peak·u − w|) over its time at speed, the mean of that and the power at rest
  P(|w|) over its time speeding up and braking (`ramp_time_s`), plus `stop_wh_per_mps`·V_peak
  for the acceleration itself.
- *Stops*: each stop in the air holds `dwell_s` and yaws at `yaw_s_per_90deg` seconds per 90°
  of heading change into the next leg (0: the vehicle does not yaw), both at hover power.
- *Vertical*: a climb of h metres takes h/v + v/a (v = `climb_speed_mps`, a =
  `vertical_accel_mps2`, `rest_to_rest`) at `climb_power_w`, a descent the same at
  `descent_speed_mps` and `descent_power_w`, one to the ground `approach_s` more (the slow
  final approach near the ground). A leg that moves horizontally and vertically
  at once takes the longer of its two times: level flight for the level time, hover for the
  rest, and the vertical power over hover for the vertical time.
- *Take-off and landing*: fixed energies and times (`takeoff_wh`, `takeoff_s`: motors on to
  `TAKEOFF_M` up; `landing_wh`, `landing_s`: the last `TAKEOFF_M` to motors off), charged to
  the legs that leave and reach the ground; those legs climb or descend the rest of their
  height (`flown_dz_m`), so the first and last metre are not counted twice.
- *Payload*: every rotor power (hover, climb, descent, the induced and blade terms) scales with
  (m/m0)^1.5 at mass m = `mass_kg` + payload (momentum theory at a constant figure of merit:
  the M100's hover power rises 448 / 495 / 542 W at 0 / 250 / 500 g, (3.71 + payload)^1.5 to
  0.3 %), U and v0 with (m/m0)^0.5; the avionics draw and the parasite drag do not scale.

The `paper` power model keeps the paper's CFD drag table as the shape of level-flight energy
against heading and wind, scaled so that calm cruise drains `battery_wh` over `endurance_min`
(docs/model.md §2). It is for comparing with the paper, not physical: its downwind legs cost a
twentieth of its calm ones.

**The file.** Every term is a `{value, unit, source}` mapping under `terms:` (`TERMS` lists
them with their units; a wrong unit is refused), so a profile says where each number comes
from. `load_vehicle` takes a shipped name (`windscout/data/vehicles/`) or a path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from importlib import resources
from pathlib import Path
from typing import Any, Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from windscout.config import format_validation_error
from windscout.errors import ConfigError, WindscoutError
from windscout.physics.drag import DragTable
from windscout.physics.power import PaperPowerModel

DEFAULT_VEHICLE = "dji-m100"
POWER_MODELS = ("zeng", "paper")
GRAVITY_MPS2 = 9.80665
# A vehicle reaches the ground at z <= this (m above home): take-off and landing legs.
GROUND_M = 1e-6
# Take-off is motors on to this height (m); landing the last this many metres to motors off
# (`energy.phases` splits a logged flight at the same height).
TAKEOFF_M = 1.0


@dataclass(frozen=True)
class TermSpec:
    """One term of a profile: its unit, its default (None: required), the power models it
    belongs to (empty: all) and its rule."""

    unit: str
    default: float | None
    text: str
    models: tuple[str, ...] = ()
    rule: str = "positive"  # positive | non-negative | fraction


TERMS: dict[str, TermSpec] = {
    "mass_kg": TermSpec("kg", None, "take-off mass without payload"),
    "battery_wh": TermSpec("Wh", None, "battery energy when full"),
    "reserve_fraction": TermSpec("1", 0.2, "share of the battery kept for landing, never "
                                 "planned on", rule="fraction"),
    "cruise_speed_mps": TermSpec("m/s", None, "survey ground speed unless --speed is given"),
    "max_airspeed_mps": TermSpec("m/s", None, "fastest airspeed the vehicle flies"),
    "hover_power_w": TermSpec("W", None, "electrical power in hover at mass_kg", ("zeng",)),
    "avionics_w": TermSpec("W", 0.0, "electrical power with the motors off", rule="non-negative"),
    "blade_share": TermSpec("1", None, "Zeng P0 / (P0 + P_i): blade-profile share of the "
                            "rotor's hover power", ("zeng",), rule="fraction"),
    "tip_speed_mps": TermSpec("m/s", None, "Zeng U: rotor tip speed in hover", ("zeng",)),
    "induced_velocity_mps": TermSpec("m/s", None, "Zeng v0: mean induced velocity in hover",
                                     ("zeng",)),
    "parasite_w_per_mps3": TermSpec("W/(m/s)^3", None, "Zeng ½·d0·ρ·s·A: fuselage drag power "
                                    "per airspeed cubed", ("zeng",), rule="non-negative"),
    "endurance_min": TermSpec("min", None, "calm-air endurance at cruise speed (the drag "
                              "table gives the shape of power, not watts)", ("paper",)),
    "accel_mps2": TermSpec("m/s^2", None, "horizontal acceleration and braking of a stop (0: "
                           "speed changes take no time, as in the paper's grid)",
                           rule="non-negative"),
    "jerk_mps3": TermSpec("m/s^3", 0.0, "jerk limit of accelerating and braking (0: none, a "
                          "plain trapezoid)", rule="non-negative"),
    "stop_wh_per_mps": TermSpec("Wh/(m/s)", 0.0, "energy of accelerating and braking a leg, "
                                "per m/s of its peak ground speed, beyond level-flight power "
                                "over its time", rule="any"),
    "dwell_s": TermSpec("s", 0.0, "time held at each stop in the air", rule="non-negative"),
    "yaw_s_per_90deg": TermSpec("s/90deg", 0.0, "time to yaw 90° at a stop (0: the vehicle "
                                "keeps its heading)", rule="non-negative"),
    "climb_speed_mps": TermSpec("m/s", None, "vertical speed of a climb"),
    "vertical_accel_mps2": TermSpec("m/s^2", 0.0, "vertical acceleration and braking of climbs "
                                    "and descents (0: instant)", rule="non-negative"),
    "climb_power_w": TermSpec("W", None, "electrical power in a climb at mass_kg"),
    "descent_speed_mps": TermSpec("m/s", None, "vertical speed of a descent"),
    "descent_power_w": TermSpec("W", None, "electrical power in a descent at mass_kg",
                                rule="non-negative"),
    "approach_s": TermSpec("s", 0.0, "extra time of a descent to the ground: the slow final "
                           "approach many flight controllers fly near the ground",
                           rule="non-negative"),
    "takeoff_wh": TermSpec("Wh", 0.0, "motors on to 1 m above the ground, at mass_kg",
                           rule="non-negative"),
    "takeoff_s": TermSpec("s", 0.0, "time from motors on to 1 m above the ground",
                          rule="non-negative"),
    "landing_wh": TermSpec("Wh", 0.0, "the last metre to motors off, at mass_kg",
                           rule="non-negative"),
    "landing_s": TermSpec("s", 0.0, "time of the last metre to motors off", rule="non-negative"),
}


def _check_term(name: str, value: Any) -> float:
    spec = TERMS[name]
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ValueError(f"terms.{name}: value must be a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"terms.{name}: value must be finite, got {value!r}")
    ok = {"positive": v > 0, "non-negative": v >= 0, "fraction": 0 <= v < 1,
          "any": True}[spec.rule]
    if not ok:
        allowed = {"positive": "must be positive", "non-negative": "must be >= 0",
                   "fraction": "must be in [0, 1)"}[spec.rule]
        raise ValueError(f"terms.{name}: {allowed}, got {value!r}")
    return v


class VehicleProfile(BaseModel):
    """A drone as a planner sees it: the terms of the flight-energy model (see the module
    text), read as floats (`profile.hover_power_w`), with `sources[name]` for each."""

    model_config = ConfigDict(extra="forbid", frozen=True)
    name: str = Field(..., min_length=1)
    description: str = ""
    source: str = Field("", description="where the profile as a whole comes from")
    power_model: Literal["zeng", "paper"] = "zeng"
    drag_file: str | None = Field(None, description="paper: drag CSV; null = the paper's")
    camera: str | None = Field(None, description="the camera profile the vehicle carries")
    logs: list[str] = Field(default_factory=list,
                            description="the flights the terms were fitted on (file#flight)")
    terms: dict[str, float]
    sources: dict[str, str]

    @model_validator(mode="before")
    @classmethod
    def _read_terms(cls, data: Any) -> Any:
        """`terms: {name: {value, unit, source}}` -> values and sources; units checked."""
        if not isinstance(data, dict):
            return data
        raw = data.get("terms")
        if raw is None:
            legacy = sorted(set(data) & {"cruise_speed_mps", "power", "endurance_min"})
            if legacy:
                raise ValueError("a profile in the format before the time-based energy model "
                                 f"(top-level {', '.join(legacy)}); refit it with `windscout "
                                 "energy fit` or `windscout calibrate`, or copy a shipped "
                                 "profile (windscout/data/vehicles/)")
            raise ValueError("terms: missing; every term is {value, unit, source}")
        if not isinstance(raw, dict):
            raise ValueError("terms: must be a mapping of name -> {value, unit, source}")
        if "sources" in data:  # already read (model_validate of a dumped profile's dict)
            return data
        model = data.get("power_model", "zeng")
        values: dict[str, float] = {}
        sources: dict[str, str] = {}
        for name, entry in raw.items():
            if name not in TERMS:
                raise ValueError(f"terms.{name}: unknown term; known: {', '.join(TERMS)}")
            spec = TERMS[name]
            if spec.models and model not in spec.models:
                raise ValueError(f"terms.{name}: belongs to power model "
                                 f"{'/'.join(spec.models)}, not {model}")
            if not isinstance(entry, dict) or set(entry) - {"value", "unit", "source"} \
                    or "value" not in entry:
                raise ValueError(f"terms.{name}: expected {{value, unit, source}}, got "
                                 f"{entry!r}")
            if entry.get("unit", spec.unit) != spec.unit:
                raise ValueError(f"terms.{name}: unit {entry['unit']!r}, expected "
                                 f"{spec.unit!r}")
            values[name] = _check_term(name, entry["value"])
            sources[name] = str(entry.get("source", "") or "")
        for name, spec in TERMS.items():
            if name in values or (spec.models and model not in spec.models):
                continue
            if spec.default is None:
                raise ValueError(f"terms.{name}: missing ({spec.text}, {spec.unit})")
            values[name] = spec.default
            sources[name] = "default: not modelled for this vehicle"
        return {**{k: v for k, v in data.items() if k != "terms"}, "terms": values,
                "sources": sources}

    @model_validator(mode="after")
    def _consistent(self) -> VehicleProfile:
        t = self.terms
        if self.power_model == "zeng" and t["hover_power_w"] <= t["avionics_w"]:
            raise ValueError("terms.hover_power_w must exceed avionics_w (the rotors draw "
                             "the difference)")
        if t["max_airspeed_mps"] < t["cruise_speed_mps"]:
            raise ValueError(f"terms.max_airspeed_mps {t['max_airspeed_mps']:g} is below "
                             f"cruise_speed_mps {t['cruise_speed_mps']:g}")
        return self

    def __getattr__(self, name: str) -> Any:
        if name in TERMS:
            terms = self.__dict__.get("terms", {})
            if name in terms:
                return terms[name]
            raise AttributeError(f"{name}: not a term of the {self.__dict__.get('power_model')}"
                                 " power model")
        return super().__getattr__(name)  # type: ignore[misc]

    # -- derived figures -------------------------------------------------------------------

    @property
    def usable_wh(self) -> float:
        """The battery minus the reserve (Wh): what a sortie may plan to spend."""
        return self.battery_wh * (1.0 - self.reserve_fraction)

    def mass_ratio(self, payload_kg: float = 0.0) -> float:
        """(mass + payload) / mass."""
        payload = float(payload_kg)
        if not (math.isfinite(payload) and payload >= 0):
            raise WindscoutError(f"payload {payload_kg!r} kg: must be >= 0")
        return (self.mass_kg + payload) / self.mass_kg

    def rotor_power_w(self, power_w: float, payload_kg: float = 0.0) -> float:
        """A rotor power stated at mass_kg (hover, climb, descent) at this payload: the
        avionics draw plus the rest scaled by (m/m0)^1.5."""
        scale = self.mass_ratio(payload_kg) ** 1.5
        return self.avionics_w + (power_w - self.avionics_w) * scale

    def hover_w(self, payload_kg: float = 0.0) -> float:
        """Electrical power in hover (W)."""
        if self.power_model == "paper":
            return self.calm_cruise_w
        return self.rotor_power_w(self.hover_power_w, payload_kg)

    @property
    def calm_cruise_w(self) -> float:
        """Electrical power of level flight at cruise speed in calm air (W)."""
        if self.power_model == "paper":
            return self.battery_wh * 3600.0 / (self.endurance_min * 60.0)
        return float(self.power_w(np.array([self.cruise_speed_mps]))[0])

    def power_w(self, airspeed_mps: np.ndarray, payload_kg: float = 0.0) -> np.ndarray:
        """(n,) electrical power (W) of level flight at airspeeds (n,) m/s (Zeng's eq. 12,
        anchored; the `zeng` power model only)."""
        if self.power_model != "zeng":
            raise WindscoutError(f"vehicle {self.name}: power against airspeed alone needs the "
                                 "zeng power model (the paper's depends on the heading too)")
        v = np.asarray(airspeed_mps, float)
        s = self.mass_ratio(payload_kg)
        rotor = self.hover_power_w - self.avionics_w
        p0, pi = self.blade_share * rotor, (1.0 - self.blade_share) * rotor
        u2 = self.tip_speed_mps**2 * s
        v02 = self.induced_velocity_mps**2 * s
        blade = p0 * (1.0 + 3.0 * v**2 / u2)
        induced = pi * np.sqrt(np.sqrt(1.0 + v**4 / (4.0 * v02**2)) - v**2 / (2.0 * v02))
        return self.avionics_w + s**1.5 * (blade + induced) + self.parasite_w_per_mps3 * v**3

    @cached_property
    def _paper_models(self) -> dict[float, PaperPowerModel]:
        return {}

    def _paper_power_w(self, unit: np.ndarray, speed: np.ndarray, wind: np.ndarray
                       ) -> np.ndarray:
        """The paper model's level-flight power: calm cruise power times the drag table's
        cost at this heading, ground speed and wind over its calm cost at cruise speed."""
        drag = (DragTable.from_csv(self.drag_file) if self.drag_file else DragTable.paper())
        out = np.empty(len(unit))
        models = self._paper_models
        calm_key = round(self.cruise_speed_mps, 9)
        if calm_key not in models:
            models[calm_key] = PaperPowerModel(drag=drag, ground_speed_mps=self.cruise_speed_mps)
        calm = models[calm_key].lateral_cost(np.array([[1.0, 0.0]]), np.array([1.0]),
                                             np.zeros((1, 2)))[0]
        for v in np.unique(speed):
            key = round(float(v), 9)
            if key not in models:
                models[key] = PaperPowerModel(drag=drag, ground_speed_mps=float(v))
            rows = speed == v
            cost = models[key].lateral_cost(unit[rows], np.ones(int(rows.sum())), wind[rows])
            # energy per metre scales as the cost, power is energy per metre times speed
            out[rows] = self.calm_cruise_w * (cost / calm) * (v / self.cruise_speed_mps)
        return out

    def max_ground_speed_mps(self, heading_unit: np.ndarray, wind_mps: np.ndarray
                             ) -> np.ndarray:
        """(n,) the fastest ground speed along each heading (n, 2) with the airspeed within
        `max_airspeed_mps` in the wind (n, 2): the larger root of |V·u − w| = V_max; 0 where
        even that cannot be held (the wind across the track exceeds the maximum airspeed)."""
        u = np.asarray(heading_unit, float)
        w = np.asarray(wind_mps, float)
        along = np.einsum("ij,ij->i", u, w)
        disc = along**2 - np.einsum("ij,ij->i", w, w) + self.max_airspeed_mps**2
        return np.maximum(0.0, along + np.sqrt(np.maximum(disc, 0.0))) * (disc >= 0)

    def level_legs(self, heading_unit: np.ndarray, distance_m: np.ndarray,
                   wind_mps: np.ndarray, speed_mps: float | np.ndarray | None = None,
                   payload_kg: float = 0.0) -> LevelLegs:
        """Rest-to-rest level legs (n,): ground distance (m) along unit headings (n, 2) in
        winds (n, 2) m/s at the commanded ground speed (default cruise), capped by the
        maximum airspeed. Energy without the stop at the end or the yaw at the start."""
        u = np.atleast_2d(np.asarray(heading_unit, float))
        d = np.atleast_1d(np.asarray(distance_m, float))
        w = np.atleast_2d(np.asarray(wind_mps, float))
        n = len(d)
        want = np.broadcast_to(np.asarray(self.cruise_speed_mps if speed_mps is None
                                          else speed_mps, float), (n,))
        cap = self.max_ground_speed_mps(u, w)
        if np.any((cap <= 0) & (d > 0)):
            worst = float(np.max(np.hypot(w[:, 0], w[:, 1])))
            raise WindscoutError(f"vehicle {self.name}: a {worst:.1f} m/s wind is stronger "
                                 f"than its maximum airspeed {self.max_airspeed_mps:g} m/s "
                                 "allows along some leg; it cannot hold its track")
        speed = np.minimum(want, cap)
        peak, time = rest_to_rest(d, speed, self.accel_mps2, self.jerk_mps3)
        ramps = ramp_time_s(peak, time, self.accel_mps2, self.jerk_mps3)
        air = np.hypot(*(peak[:, None] * u - w).T)
        if self.power_model == "zeng":
            power = self.power_w(air, payload_kg)
            at_rest = self.power_w(np.hypot(w[:, 0], w[:, 1]), payload_kg)
        else:
            power = self._paper_power_w(u, np.round(peak, 9), w)
            at_rest = power  # the paper's model has no speed changes (a = 0: no ramps)
        # at the peak's power for the time at speed, at the mean of rest and peak while
        # speeding up and braking, and the stop term for the acceleration itself
        work = power * (time - ramps) + 0.5 * (power + at_rest) * ramps
        energy = (work / 3600.0 + self.stop_wh_per_mps * peak) * (d > 0)
        return LevelLegs(time_s=time * (d > 0), energy_wh=energy, ground_speed_mps=peak,
                         airspeed_mps=air, capped=want > cap + 1e-9)

    def yaw_s(self, yaw_deg: np.ndarray) -> np.ndarray:
        """(n,) seconds of yawing `yaw_deg` (n,) at a stop into the next leg."""
        return self.yaw_s_per_90deg * np.abs(np.asarray(yaw_deg, float)) / 90.0

    def yaw_wh(self, yaw_deg: np.ndarray, payload_kg: float = 0.0) -> np.ndarray:
        """(n,) energy (Wh) of those yaws, at hover power."""
        return self.hover_w(payload_kg) * self.yaw_s(yaw_deg) / 3600.0

    def vertical(self, dz_m: np.ndarray, payload_kg: float = 0.0,
                 to_ground: np.ndarray | bool = False) -> tuple[np.ndarray, np.ndarray]:
        """(time s, energy Wh) of climbs (dz > 0) and descents (dz < 0), each (n,); a
        descent `to_ground` adds the final approach (`approach_s`)."""
        dz = np.asarray(dz_m, float)
        up = dz > 0
        speed = np.where(up, self.climb_speed_mps, self.descent_speed_mps)
        power = np.where(up, self.rotor_power_w(self.climb_power_w, payload_kg),
                         self.rotor_power_w(self.descent_power_w, payload_kg))
        time = rest_to_rest(np.abs(dz), speed, self.vertical_accel_mps2)[1]
        time = time + np.where((dz < 0) & to_ground, self.approach_s, 0.0)
        return time, power * time / 3600.0

    def hover_scale(self, payload_kg: float = 0.0) -> float:
        """Hover power at this payload over hover power at mass_kg (scales take-off and
        landing)."""
        if self.power_model == "paper":
            return 1.0
        return self.hover_w(payload_kg) / self.hover_power_w

    def legs(self, start_m: np.ndarray, end_m: np.ndarray, wind_mps: np.ndarray,
             yaw_deg: np.ndarray | None = None, speed_mps: float | np.ndarray | None = None,
             payload_kg: float = 0.0) -> Legs:
        """Every term of rest-to-rest legs start (n, 3) -> end (n, 3) m (z above the ground;
        see the module text): the yaw into the leg (`yaw_deg`, default 0), take-off when it
        leaves the ground, level flight, climb or descent, the stop at its end in the air or
        the landing when it reaches the ground. `Legs.energy_wh` sums them."""
        a = np.atleast_2d(np.asarray(start_m, float))
        b = np.atleast_2d(np.asarray(end_m, float))
        n = len(a)
        d = b - a
        dist = np.hypot(d[:, 0], d[:, 1])
        moving = dist > 1e-9
        unit = np.where(moving[:, None], d[:, :2] / np.where(moving, dist, 1.0)[:, None],
                        np.array([1.0, 0.0]))
        yaw = np.zeros(n) if yaw_deg is None else np.abs(np.asarray(yaw_deg, float))
        level = self.level_legs(unit, dist, np.broadcast_to(wind_mps, (n, 2)), speed_mps,
                                payload_kg)
        takeoff = (a[:, 2] <= GROUND_M) & (b[:, 2] > GROUND_M)
        landing = (b[:, 2] <= GROUND_M) & (a[:, 2] > GROUND_M)
        vt, ve = self.vertical(flown_dz_m(a[:, 2], b[:, 2]), payload_kg, landing)
        hover = self.hover_w(payload_kg)
        # a leg moving both ways takes the longer time: level flight for its own time, hover
        # for the rest, and the vertical power over hover for the vertical time (a pure
        # climb or descent is the limit d -> 0 of it)
        time = np.maximum(level.time_s, vt)
        vertical_wh = (time - level.time_s) * hover / 3600.0 + ve - hover * vt / 3600.0
        scale = self.hover_scale(payload_kg)
        moves = moving | (np.abs(d[:, 2]) > 1e-9)
        stop_t = np.where(landing | ~moves, 0.0, self.dwell_s)
        yaw_t = self.yaw_s(yaw)
        ends_s = np.where(takeoff, self.takeoff_s, 0.0) + np.where(landing, self.landing_s, 0.0)
        return Legs(
            time_s=time + stop_t + yaw_t + ends_s, yaw_s=yaw_t, stop_s=stop_t,
            yaw_wh=hover * yaw_t / 3600.0,
            takeoff_wh=np.where(takeoff, self.takeoff_wh * scale, 0.0),
            move_wh=level.energy_wh + vertical_wh,
            stop_wh=hover * stop_t / 3600.0,
            landing_wh=np.where(landing, self.landing_wh * scale, 0.0),
            move_s=time, ground_speed_mps=np.where(moving, level.ground_speed_mps, 0.0),
            capped=level.capped & moving)


def flown_dz_m(start_z_m: np.ndarray, end_z_m: np.ndarray) -> np.ndarray:
    """(n,) the height change (m) a leg climbs or descends beyond take-off and landing: a leg
    leaving the ground climbs from `TAKEOFF_M` (take-off took it there), one reaching the
    ground descends to `TAKEOFF_M` (landing takes the rest); never past zero."""
    a = np.asarray(start_z_m, float)
    b = np.asarray(end_z_m, float)
    lo = np.where(a <= GROUND_M, np.minimum(TAKEOFF_M, b), a)
    hi = np.where(b <= GROUND_M, np.minimum(TAKEOFF_M, a), b)
    return np.where((a <= GROUND_M) | (b <= GROUND_M), hi - lo, b - a)


def rest_to_rest(distance_m: np.ndarray, speed_mps: np.ndarray, accel_mps2: float,
                 jerk_mps3: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """(peak speed m/s, time s) of rest-to-rest legs (n,) at ground speeds (n,): a speed
    profile accelerating at `accel_mps2` (0: instantly) with the changes of acceleration
    limited by `jerk_mps3` (0: none). Each speed change to V takes V/a + a/j and covers
    V·(V/a + a/j)/2, so a leg long enough to reach V takes d/V + V/a + a/j; a shorter one
    peaks at the V_p with V_p·(V_p/a + a/j) = d and takes 2·(V_p/a + a/j)."""
    d = np.maximum(np.asarray(distance_m, float), 0.0)
    v = np.asarray(speed_mps, float)
    if accel_mps2 == 0:
        return v.copy(), d / np.where(v > 0, v, 1.0)
    a = accel_mps2
    c = a / jerk_mps3 if jerk_mps3 > 0 else 0.0  # the time a jerk-limited change adds
    need = v * (v / a + c)  # distance to reach V and stop again
    full = d >= need
    short = a / 2.0 * (-c + np.sqrt(c * c + 4.0 * d / a))
    peak = np.where(full, v, np.minimum(short, v))
    time = np.where(full, d / np.where(v > 0, v, 1.0) + v / a + c, 2.0 * (peak / a + c))
    return peak, np.where(d > 0, time, 0.0)


def ramp_time_s(peak_mps: np.ndarray, time_s: np.ndarray, accel_mps2: float,
                jerk_mps3: float = 0.0) -> np.ndarray:
    """(n,) the time of a rest-to-rest leg spent speeding up and braking: twice V/a + a/j for
    a leg that reaches its peak V and cruises, its whole time for one that does not."""
    if accel_mps2 == 0:
        return np.zeros_like(np.asarray(time_s, float))
    c = accel_mps2 / jerk_mps3 if jerk_mps3 > 0 else 0.0
    return np.minimum(2.0 * (np.asarray(peak_mps, float) / accel_mps2 + c), time_s)


@dataclass(frozen=True)
class LevelLegs:
    """Level rest-to-rest legs: time (s), energy (Wh), peak ground speed and its airspeed
    (m/s), and whether the maximum airspeed lowered the commanded speed."""

    time_s: np.ndarray
    energy_wh: np.ndarray
    ground_speed_mps: np.ndarray
    airspeed_mps: np.ndarray
    capped: np.ndarray


@dataclass(frozen=True)
class Legs:
    """The terms of rest-to-rest legs, each (n,): the yaw at the start, take-off, the move
    (level flight, climb or descent), the stop at the end, landing (Wh); the whole time, the
    yaw's, the stop's and the move's (s), peak ground speed (m/s), capped by the maximum
    airspeed."""

    time_s: np.ndarray
    yaw_s: np.ndarray
    stop_s: np.ndarray
    yaw_wh: np.ndarray
    takeoff_wh: np.ndarray
    move_wh: np.ndarray
    stop_wh: np.ndarray
    landing_wh: np.ndarray
    move_s: np.ndarray
    ground_speed_mps: np.ndarray
    capped: np.ndarray

    @property
    def energy_wh(self) -> np.ndarray:
        return self.yaw_wh + self.takeoff_wh + self.move_wh + self.stop_wh + self.landing_wh


def vehicle_names() -> list[str]:
    """Names of the shipped vehicle profiles."""
    return shipped_names("vehicles")


def shipped_names(folder: str) -> list[str]:
    """Names of the shipped profiles in `windscout/data/<folder>/` (their .yaml stems)."""
    files = resources.files("windscout") / "data" / folder
    return sorted(p.name[: -len(".yaml")] for p in files.iterdir() if p.name.endswith(".yaml"))


def read_profile_yaml(folder: str, name_or_path: str | Path, kind: str) -> dict:
    """The YAML mapping of a shipped profile (`windscout/data/<folder>/<name>.yaml`) or of a
    file, or a one-line ConfigError naming the `kind` ("vehicle", "camera") and what is
    wrong."""
    text_name = str(name_or_path)
    names = shipped_names(folder)
    if text_name in names:
        text = (resources.files("windscout") / "data" / folder / f"{text_name}.yaml"
                ).read_text()
    else:
        path = Path(text_name)
        if not path.is_file():
            raise ConfigError(f"unknown {kind} '{text_name}'; shipped: {', '.join(names)} "
                              "(or give a path to a .yaml file)")
        try:
            text = path.read_text()
        except (OSError, UnicodeDecodeError) as exc:
            raise ConfigError(f"{kind} {text_name}: cannot read it ({exc})") from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError:
        raise ConfigError(f"{kind} {text_name}: not valid YAML") from None
    if not isinstance(data, dict):
        raise ConfigError(f"{kind} {text_name}: the top level must be a mapping")
    return data


def load_vehicle(name_or_path: str | Path | None = None) -> VehicleProfile:
    """A shipped profile by name (None = `DEFAULT_VEHICLE`) or a YAML file's profile."""
    text_name = DEFAULT_VEHICLE if name_or_path is None else str(name_or_path)
    return vehicle_from_dict(read_profile_yaml("vehicles", text_name, "vehicle"),
                             f"vehicle {text_name}")


def vehicle_from_dict(data: dict, source: str = "vehicle") -> VehicleProfile:
    """A profile from the YAML's data, or a one-line ConfigError naming what is wrong."""
    try:
        return VehicleProfile.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(format_validation_error(
            exc, source, unknown="unknown field; see windscout/physics/vehicle.py")) from None


def vehicle_document(profile: VehicleProfile) -> dict:
    """The profile as the YAML's data (terms as {value, unit, source})."""
    doc: dict[str, Any] = {"name": profile.name, "description": profile.description,
                           "source": profile.source, "power_model": profile.power_model}
    if profile.power_model == "paper":
        doc["drag_file"] = profile.drag_file
    if profile.camera is not None:
        doc["camera"] = profile.camera
    if profile.logs:
        doc["logs"] = list(profile.logs)
    doc["terms"] = {name: {"value": value, "unit": TERMS[name].unit,
                           "source": profile.sources.get(name, "")}
                    for name, value in profile.terms.items()}
    return doc


def vehicle_to_yaml(profile: VehicleProfile) -> str:
    """The profile as YAML that `load_vehicle` reads back to an equal profile."""
    return yaml.safe_dump(vehicle_document(profile), sort_keys=False, width=100,
                          allow_unicode=True)


def with_terms(profile: VehicleProfile, values: dict[str, float],
               sources: dict[str, str] | None = None, **fields: Any) -> VehicleProfile:
    """A copy of `profile` with some terms (and their sources) and fields replaced."""
    doc = vehicle_document(profile)
    for name, value in values.items():
        doc["terms"].setdefault(name, {"unit": TERMS[name].unit, "source": ""})
        doc["terms"][name]["value"] = float(value)
        if sources and name in sources:
            doc["terms"][name]["source"] = sources[name]
    doc.update(fields)
    return vehicle_from_dict(doc, f"vehicle {doc['name']}")
