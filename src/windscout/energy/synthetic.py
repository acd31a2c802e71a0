"""A synthetic calibration flight, flown with a vehicle profile's own energy model: the flight
the calibration recipe (docs/vehicles-and-energy.md) asks for, with every term known, so a
fit can be compared with the values the flight was made with.

`fly_recipe(profile, recipe, wind_mps)` flies, at `BASE_HZ`, a sequence of segments whose
kinematics and power are the model's (`physics.vehicle`):

- **ground** (motors off) at `avionics_w`, `Recipe.ground_s` before and after;
- **take-off**: the motors spool up on the ground, then the vehicle rises `TAKEOFF_M` at the
  climb speed, `takeoff_s` in all (`Recipe.motors_s[0]` of spool-up where the profile has no
  `takeoff_s`); the power is set so that the segment costs `takeoff_wh` (motors on to
  `TAKEOFF_M` up);
- **climb** / **descent** at `climb_speed_mps` / `descent_speed_mps` and their powers (the
  model has no vertical acceleration: the vertical speed steps); the last descent ends with the
  final approach, the slower descent from `Recipe.approach_from_m` that adds `approach_s`;
- **stop**: `dwell_s` at hover power, then the yaw into the next leg at `yaw_s_per_90deg`;
- **leg**: the rest-to-rest speed profile of `rest_to_rest` (acceleration `accel_mps2`, jerk
  `jerk_mps3`); the power follows the airspeed, P(|v(t) − w|), and the acceleration and braking
  (where the speed is under `RAMP_SHARE` of its peak) carry the rest of the model's leg energy,
  P(|V·u − w|)·t + `stop_wh_per_mps`·V, in proportion to |acceleration|;
- **landing**: the last `TAKEOFF_M` at the approach speed, then on the ground with the motors
  running, `landing_s` in all (`Recipe.motors_s[1]` of idle where the profile has no
  `landing_s`); the power is set so that it costs `landing_wh`.

Rotor powers scale with the payload as the model says (`VehicleProfile.rotor_power_w`).

`SyntheticFlight.stream(...)` samples it as a flight controller logs it, at a stream's rate and
phase, with the noise of `NOISE` (white, Gaussian): position 0.05 m, velocity 0.02 m/s, each
battery's current 0.2 A and voltage 0.01 V, the wind estimate 0.1 m/s, the airspeed 0.1 m/s.
Power is split over two battery packs (`PACK_SHARE`) whose voltage sags with the energy drawn
and the current (`PACK_FULL_V`, `PACK_EMPTY_V`, `PACK_R_OHM`).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from windscout.physics.frames import compass_deg, unit_from_compass
from windscout.physics.vehicle import TAKEOFF_M, VehicleProfile, rest_to_rest

BASE_HZ = 200.0
RAMP_SHARE = 0.9
NOISE = {"position_m": 0.05, "velocity_mps": 0.02, "current_a": 0.2, "voltage_v": 0.01,
         "wind_mps": 0.1, "airspeed_mps": 0.1}
PACK_SHARE = (0.55, 0.45)
PACK_FULL_V, PACK_EMPTY_V, PACK_R_OHM = 25.2, 21.0, 0.02
# the calibration set's legs: every 30°, so the stops yaw by many different angles
HEADINGS_12 = (0.0, 90.0, 180.0, 270.0, 30.0, 210.0, 120.0, 300.0, 60.0, 240.0, 150.0, 330.0)
LEG_S_PER_SPEED = 20.0  # calibration legs: this many seconds at their speed (m per m/s)
# PX4 SITL's home (Zurich): where the synthetic flights take off
ORIGIN = (47.397742, 8.545594, 488.0)


@dataclass(frozen=True)
class Recipe:
    """A calibration flight (docs/vehicles-and-energy.md, "Calibrate windscout to your drone"): take
    off, climb to `altitude_m`, fly `leg_m` legs along `headings_deg` at `speed_mps` with a stop
    (and yaw) between legs, climb `step_m` and descend it again after `step_after` legs, descend and
    land. Times in s."""

    speed_mps: float = 8.0
    altitude_m: float = 30.0
    headings_deg: tuple[float, ...] = (0.0, 90.0, 180.0, 270.0, 45.0, 225.0, 135.0, 315.0)
    leg_m: float = 120.0
    step_m: float = 10.0
    step_after: int = 4
    payload_g: float = 0.0
    ground_s: float = 20.04  # off the streams' sample grid, as a real log's motors start
    # spool-up before lifting, idle after landing, where the profile has no takeoff_s/landing_s
    motors_s: tuple[float, float] = (4.0, 2.0)
    approach_from_m: float = 5.0
    boot_s: float = 12.0  # the flight controller's clock at the record's first sample

    def route_m(self) -> np.ndarray:
        """(k, 3) the stop points (m, east north up above the take-off ground), ground to
        ground."""
        pts = [np.zeros(3), np.array([0.0, 0.0, self.altitude_m])]
        for i, heading in enumerate(self.headings_deg):
            if i == self.step_after and self.step_m:
                pts.append(pts[-1] + [0.0, 0.0, self.step_m])
            xy = pts[-1][:2] + self.leg_m * unit_from_compass(heading)
            pts.append(np.array([*xy, pts[-1][2]]))
            if i == self.step_after and self.step_m:
                pts.append(pts[-1] - [0.0, 0.0, self.step_m])
        pts.append(np.array([*pts[-1][:2], 0.0]))
        return np.array(pts)


@dataclass
class _Track:
    """The flight being built at BASE_HZ: its segments (velocity (n, 3), power (n,), yaw (n,),
    armed (n,)) and the phases flown, (kind, t0 s, t1 s)."""

    dt: float
    heading: float = 0.0
    segments: list = field(default_factory=list)
    phases: list = field(default_factory=list)

    @property
    def t(self) -> float:
        return sum(len(seg[1]) for seg in self.segments) * self.dt

    def add(self, kind: str, v: np.ndarray, p: np.ndarray, yaw: np.ndarray | None = None,
            armed: bool = True) -> None:
        t0 = self.t
        n = len(p)
        self.segments.append((np.asarray(v, float).reshape(n, 3), np.asarray(p, float),
                              np.full(n, self.heading) if yaw is None else
                              np.asarray(yaw, float), np.full(n, armed)))
        if self.phases and self.phases[-1][0] == kind:
            self.phases[-1] = (kind, self.phases[-1][1], self.t)
        else:
            self.phases.append((kind, t0, self.t))

    def column(self, k: int) -> np.ndarray:
        """Segment field k (0 velocity, 1 power, 2 yaw, 3 armed) over the whole flight."""
        return np.concatenate([seg[k] for seg in self.segments])


def _n(seconds: float, dt: float) -> int:
    return max(1, int(round(seconds / dt)))


def _speed_change(v_peak: float, a: float, j: float, dt: float) -> np.ndarray:
    """Speeds (m/s) at BASE_HZ, at the middle of each step, of a jerk-limited change from
    rest to v_peak: jerk up for a/j, constant acceleration, jerk down for a/j
    (`rest_to_rest`'s V/a + a/j in all), the exact profile at those times."""
    tau = a / j if j > 0 else 0.0
    total = v_peak / a + tau
    t = (np.arange(_n(total, dt)) + 0.5) * dt
    if tau <= 0 or v_peak / a < tau:  # too slow for the full acceleration: plain ramp
        return np.minimum(a * t, v_peak)
    built = a * tau / 2.0
    return np.where(t < tau, j * t * t / 2.0,
                    np.where(t > total - tau, v_peak - j * (total - t) ** 2 / 2.0,
                             built + a * (t - tau)))


def fly_recipe(profile: VehicleProfile, recipe: Recipe, wind_mps) -> SyntheticFlight:
    """One calibration flight flown with `profile`'s model in a constant wind (m/s toward east,
    north; see the module text), noise-free: noise is added where it is sampled
    (`SyntheticFlight.stream`)."""
    dt = 1.0 / BASE_HZ
    w = np.asarray(wind_mps, float)
    pay = recipe.payload_g / 1000.0
    pa = profile.avionics_w
    hover = profile.hover_w(pay)
    climb_p = profile.rotor_power_w(profile.climb_power_w, pay)
    descent_p = profile.rotor_power_w(profile.descent_power_w, pay)
    scale = profile.hover_scale(pay)
    route = recipe.route_m()
    moves = np.diff(route, axis=0)
    first_h = next(compass_deg(m[:2]) for m in moves if np.hypot(*m[:2]) > 0)
    tr = _Track(dt, heading=first_h)

    n = _n(recipe.ground_s, dt)
    tr.add("ground", np.zeros((n, 3)), np.full(n, pa), armed=False)
    # take-off: spool, then rise TAKEOFF_M at the climb speed; costs takeoff_wh in all
    vc, vd = profile.climb_speed_mps, profile.descent_speed_mps
    spool_s = (profile.takeoff_s - TAKEOFF_M / vc if profile.takeoff_s > 0
               else recipe.motors_s[0])
    if spool_s <= 0:
        raise ValueError("takeoff_s too short for the first metre at the climb speed")
    n_rise, n_spool = _n(TAKEOFF_M / vc, dt), _n(spool_s, dt)
    rise_j = climb_p * n_rise * dt
    spool_w = (profile.takeoff_wh * scale * 3600.0 - rise_j) / (n_spool * dt)
    if spool_w <= pa:
        raise ValueError("takeoff_wh too small for the spool-up and the first metre")
    tr.add("takeoff", np.zeros((n_spool, 3)), np.full(n_spool, spool_w))
    tr.add("takeoff", np.tile([0.0, 0.0, TAKEOFF_M / (n_rise * dt)], (n_rise, 1)),
           np.full(n_rise, climb_p))
    z = TAKEOFF_M
    last_heading: float | None = None
    m = 0  # the idle samples after touching down
    for i, move in enumerate(moves):
        dist = float(np.hypot(*move[:2]))
        landing = route[i + 1, 2] <= 0
        if dist > 0:  # a level rest-to-rest leg
            u = move[:2] / dist
            heading = compass_deg(u)
            legs = profile.level_legs(u[None], np.array([dist]), w[None], recipe.speed_mps,
                                      pay)
            v_peak = float(legs.ground_speed_mps[0])
            t_leg = float(rest_to_rest(np.array([dist]), np.array([v_peak]),
                                       profile.accel_mps2, profile.jerk_mps3)[1][0])
            ramp = _speed_change(v_peak, profile.accel_mps2, profile.jerk_mps3, dt)
            n_leg = _n(t_leg, dt)
            cruise = n_leg - 2 * len(ramp)
            speed = np.concatenate([ramp, np.full(cruise, v_peak), ramp[::-1]])
            speed *= dist / (speed.sum() * dt)  # the leg covers its distance exactly
            vel = np.column_stack([speed * u[0], speed * u[1], np.zeros(len(speed))])
            power = profile.power_w(np.hypot(*(vel[:, :2] - w).T), pay)
            want_j = float(legs.energy_wh[0]) * 3600.0
            acc = np.abs(np.gradient(speed, dt)) * (speed < RAMP_SHARE * v_peak)
            power = power + (want_j - power.sum() * dt) * acc / (acc.sum() * dt)
            tr.add("leg", vel, power)
            last_heading = heading
        else:  # vertical
            h = abs(float(move[2]))
            if move[2] > 0:
                h -= TAKEOFF_M if i == 0 else 0.0
                k = _n(h / vc, dt)
                tr.add("climb", np.tile([0.0, 0.0, h / (k * dt)], (k, 1)), np.full(k, climb_p))
            elif not landing:
                k = _n(h / vd, dt)
                tr.add("descent", np.tile([0.0, 0.0, -h / (k * dt)], (k, 1)),
                       np.full(k, descent_p))
            else:  # down to the approach height, the approach, then the landing's metre
                top = z - recipe.approach_from_m
                k = _n(top / vd, dt)
                tr.add("descent", np.tile([0.0, 0.0, -top / (k * dt)], (k, 1)),
                       np.full(k, descent_p))
                slow_h = recipe.approach_from_m - TAKEOFF_M
                t_slow = slow_h / vd + profile.approach_s
                k = _n(t_slow, dt)
                v_app = slow_h / (k * dt)
                tr.add("descent", np.tile([0.0, 0.0, -v_app], (k, 1)), np.full(k, descent_p))
                k = _n(TAKEOFF_M / v_app, dt)
                idle_s = (profile.landing_s - k * dt if profile.landing_s > 0
                          else recipe.motors_s[1])
                if idle_s <= 0:
                    raise ValueError("landing_s too short for the last metre at the approach "
                                     "speed")
                m = _n(idle_s, dt)
                land_w = profile.landing_wh * scale * 3600.0 / ((k + m) * dt)
                vel = np.vstack([np.tile([0.0, 0.0, -TAKEOFF_M / (k * dt)], (k, 1)),
                                 np.zeros((m, 3))])
                tr.add("landing", vel, np.full(k + m, land_w))
        z = float(route[i + 1, 2])
        if landing:
            break
        # the stop at the end: dwell, then the yaw into the next leg
        nxt = moves[i + 1]
        k = _n(profile.dwell_s, dt) if profile.dwell_s > 0 else 0
        if k:
            tr.add("stop", np.zeros((k, 3)), np.full(k, hover))
        if np.hypot(*nxt[:2]) > 0 and last_heading is not None:
            new = compass_deg(nxt[:2])
            turn = (new - last_heading + 180.0) % 360.0 - 180.0
            t_yaw = profile.yaw_s_per_90deg * abs(turn) / 90.0
            k = _n(t_yaw, dt) if t_yaw > 0 else 0
            if k:
                yaw = last_heading + turn * (np.arange(1, k + 1) / k)
                tr.add("stop", np.zeros((k, 3)), np.full(k, hover), yaw % 360.0)
            tr.heading = new
            last_heading = new
    n = _n(recipe.ground_s, dt)
    tr.add("ground", np.zeros((n, 3)), np.full(n, pa), armed=False)
    vel, power = tr.column(0), tr.column(1)
    t = np.arange(len(power)) * dt
    pos = np.vstack([np.zeros(3), np.cumsum(vel, axis=0)[:-1] * dt])
    pos[:, 2] = np.maximum(pos[:, 2], 0.0)
    return SyntheticFlight(profile=profile, recipe=recipe, wind_mps=w, time_s=t,
                           position_m=pos, velocity_mps=vel, power_w=power,
                           yaw_deg=tr.column(2) % 360.0, armed=tr.column(3),
                           phases=tr.phases, motors_s=(n_spool * dt, m * dt))


@dataclass(frozen=True)
class Stream:
    """One logged stream: times (s on the flight controller's clock) and named (n, ...)
    values."""

    time_s: np.ndarray
    values: dict[str, np.ndarray]

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


@dataclass(frozen=True)
class SyntheticFlight:
    """A flown recipe at BASE_HZ, noise-free: time (s from the record's start), position
    (east, north, up m from the take-off point), ground velocity, total electrical power (W),
    heading, motors armed; `phases` the segments flown (kind, t0 s, t1 s); `motors_s` the
    spool-up before lifting and the idle after touching down (s)."""

    profile: VehicleProfile
    recipe: Recipe
    wind_mps: np.ndarray
    time_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    power_w: np.ndarray
    yaw_deg: np.ndarray
    armed: np.ndarray
    phases: list[tuple[str, float, float]]
    motors_s: tuple[float, float] = (0.0, 0.0)  # spooled before lifting, idle after landing
    origin: tuple[float, float, float] = ORIGIN

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1])

    @property
    def energy_wh(self) -> float:
        """∫ power dt over the motors-on time (Wh)."""
        dt = 1.0 / BASE_HZ
        return float(self.power_w[self.armed].sum() * dt / 3600.0)

    def times(self, rate_hz: float, offset_s: float = 0.0) -> np.ndarray:
        """Sample times (s from the record's start) of a stream at `rate_hz`."""
        return np.arange(offset_s, self.duration_s, 1.0 / rate_hz)

    def _at(self, values: np.ndarray, t: np.ndarray) -> np.ndarray:
        values = np.asarray(values, float)
        if values.ndim == 1:
            return np.interp(t, self.time_s, values)
        return np.column_stack([np.interp(t, self.time_s, c) for c in values.T])

    def _battery(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(n, 2) voltage, current and the energy drawn (Wh) of each pack at BASE_HZ."""
        dt = 1.0 / BASE_HZ
        share = np.array(PACK_SHARE)
        p_pack = self.power_w[:, None] * share[None]
        drawn_wh = np.cumsum(p_pack, axis=0) * dt / 3600.0
        capacity_wh = self.profile.battery_wh * share
        e_v = PACK_FULL_V - (PACK_FULL_V - PACK_EMPTY_V) * drawn_wh / capacity_wh[None]
        # P = (E − R·I)·I  ->  the smaller root
        current = (e_v - np.sqrt(e_v**2 - 4.0 * PACK_R_OHM * p_pack)) / (2.0 * PACK_R_OHM)
        return e_v - PACK_R_OHM * current, current, drawn_wh

    def stream(self, kind: str, rate_hz: float, rng: np.random.Generator,
               offset_s: float = 0.0, noise: bool = True) -> Stream:
        """The `kind` stream ("position", "battery", "wind", "status", "airspeed") sampled
        at `rate_hz` from `offset_s`, with NOISE (see the module text); times are the flight
        controller's clock (`Recipe.boot_s` at the record's start)."""
        t = self.times(rate_hz, offset_s)
        k = 1.0 if noise else 0.0
        clock = t + self.recipe.boot_s
        if kind == "position":
            pos = self._at(self.position_m, t)
            vel = self._at(self.velocity_mps, t)
            pos = pos + k * rng.normal(0.0, NOISE["position_m"], pos.shape)
            vel = vel + k * rng.normal(0.0, NOISE["velocity_mps"], vel.shape)
            yaw = np.interp(t, self.time_s, np.unwrap(np.radians(self.yaw_deg)))
            return Stream(clock, {"position_m": pos, "velocity_mps": vel,
                                  "yaw_deg": np.degrees(yaw) % 360.0})
        if kind == "battery":
            volt, cur, drawn = self._battery()
            volt, cur = self._at(volt, t), self._at(cur, t)
            drawn = self._at(drawn, t)
            charge = np.cumsum(self._battery()[1], axis=0) / BASE_HZ / 3.6  # mAh
            charge = self._at(charge, t)
            volt = volt + k * rng.normal(0.0, NOISE["voltage_v"], volt.shape)
            cur = cur + k * rng.normal(0.0, NOISE["current_a"], cur.shape)
            return Stream(clock, {"voltage_v": volt, "current_a": cur,
                                  "discharged_mah": charge, "energy_wh": drawn})
        if kind == "wind":
            w = np.tile(self.wind_mps, (len(t), 1))
            return Stream(clock, {"wind_mps": w + k * rng.normal(0.0, NOISE["wind_mps"],
                                                                 w.shape)})
        if kind == "airspeed":
            vel = self._at(self.velocity_mps, t)[:, :2]
            air = np.hypot(*(vel - self.wind_mps).T)
            return Stream(clock, {"airspeed_mps": air + k * rng.normal(
                0.0, NOISE["airspeed_mps"], air.shape)})
        if kind == "status":
            armed = self._at(self.armed.astype(float), t) > 0.5
            z = self._at(self.position_m[:, 2], t)
            return Stream(clock, {"armed": armed, "landed": z <= 0.05})
        raise ValueError(f"unknown stream {kind!r}")

    def arm_times_s(self) -> tuple[float, float]:
        """(armed, disarmed) on the flight controller's clock."""
        on = np.flatnonzero(self.armed)
        return (float(self.time_s[on[0]]) + self.recipe.boot_s,
                float(self.time_s[on[-1]] + 1.0 / BASE_HZ) + self.recipe.boot_s)


def calibration_recipes(altitudes_m=(20.0, 30.0, 40.0, 50.0, 60.0),
                        speeds_mps=(4.0, 7.0, 10.0, 13.0, 16.0), payload_g: float = 0.0
                        ) -> list[Recipe]:
    """The calibration set of docs/vehicles-and-energy.md: one flight per speed, each at its own
    altitude (so the descents to the ground start at several heights and the final approach is
    pinned), legs of `LEG_S_PER_SPEED` seconds' worth at their speed, at least 120 m (a fast leg
    spends V/a + a/j accelerating and as long braking: 7 s at 13 m/s for an M100; the power curve is
    fitted on the steady cruise between)."""
    return [Recipe(speed_mps=s, altitude_m=a, payload_g=payload_g,
                   leg_m=max(120.0, LEG_S_PER_SPEED * s), headings_deg=HEADINGS_12)
            for s, a in zip(speeds_mps, altitudes_m, strict=True)]
