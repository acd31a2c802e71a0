"""The `rotorpy` flight backend: a 6-DoF quadrotor (rotorpy 3) with its SE3 controller, flying
each leg at the scenario's ground speed in the scenario's wind, filmed by windscout's camera.

    backend = RotorpyBackend(cfg, wind_level=1.0)          # or make_backend("rotorpy", ...)
    backend.take_off(np.array([31.0, 31.0, 30.0]))
    captures = backend.fly_leg(points_m, 22.0, ("segmentation",), timeout_s=60.0)

Vehicle: `flight.quadrotor.paper_quad_params` (1.5 kg, the paper's drone class; its numbers
and their sources are stated there), `rotorpy.vehicles.multirotor.Multirotor` with aero on,
stepped at `dt_s` = 0.01 s (100 Hz) with scipy's RK23 (first and largest step dt: one
Bogacki-Shampine step per tick unless its error test fails; it agrees with RK45 to 1e-6 in
energy at half the cost), driven by `SE3Control`.

Trajectory (`LegReference`): the leg is the polyline from where the last leg was commanded to
end through `points_m`, flown at constant speed with smooth (smoothstep) speed ramps whose
peak acceleration is `accel_mps2` — rotorpy's MinSnap overshoots its v_max. A leg starts and
ends at rest, as the protocol says (it does not stop at the intermediate points: a move's
frame points are on one line, and a corner inside a leg is turned at speed); a leg too short
for the full speed flies a lower peak. After the ramp the vehicle holds the end point
until it is within `tolerance_m` and 0.3 m/s of it with its body turning slower than 0.2
rad/s (at most `settle_s`).

Wind: the scenario's (`physics.wind.make_wind`: steady, sheared or gridded) through rotorpy's
`update(t, position)` interface; `gusts` winds use `physics.gusts.DrydenGusts` around the mean
(seeded by `seed`, length scale gust_length_m at the ground speed). Energy: electrical power
Σ k_m·ω³ / `motor_efficiency` from the rotor speeds (`flight.quadrotor.electrical_power_w`),
integrated by the trapezoid rule per step; `energy_pct` is percent of `power.battery_wh`.

Camera: frames of `windscout.vision.render.NumpyRenderer` at the vehicle's true position at
each point's closest approach — `camera="nadir"` (default) a gimbal-stabilised nadir camera
as in docs/model.md §3; `camera="body"` a camera fixed to the body looking along −z_body,
which tilts
with the attitude (`PinholeCamera.pixel_to_ground(..., rotation=R)` geolocates its pixels;
R from `Telemetry.attitude_quat`). `take_off` places the vehicle hovering at the position,
rotors at hover speed (the climb from the ground is not flown).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from rotorpy.controllers.quadrotor_control import SE3Control
from rotorpy.vehicles.multirotor import Multirotor
from scipy.spatial.transform import Rotation

from windscout.config import ScenarioConfig, WindConfig
from windscout.errors import ConfigError, WindscoutError
from windscout.flight.backend import STREAMS, BackendTimeout, Capture, FlightBackend, Telemetry
from windscout.flight.quadrotor import (
    MOTOR_EFFICIENCY,
    electrical_power_w,
    hover_rotor_speed,
    paper_quad_params,
)
from windscout.physics.gusts import DrydenGusts
from windscout.physics.wind import WindField, make_wind, wind_vector
from windscout.vision import NumpyRenderer, Palette, PinholeCamera
from windscout.world.dynamics import joules_to_pct
from windscout.world.goals import goal_layout

_SETTLE_SPEED_MPS = 0.3
# ... and its attitude steady: a leg begun while the braking's pitch still swings at 1.5 rad/s
# can saturate the motors and flip the vehicle (seen in a 10 m/s crosswind).
_SETTLE_RATE_RADPS = 0.2
_MAX_TRACKING_ERROR_M = 50.0


class RotorpyWind:
    """A windscout `WindField` behind rotorpy's `update(t, position) -> (3,)` interface
    (horizontal wind, no vertical component)."""

    def __init__(self, field: WindField) -> None:
        self.field = field

    def update(self, t: float, position: np.ndarray) -> np.ndarray:
        w = self.field.velocity(np.asarray(position, float).reshape(1, 3), t)[0]
        return np.array([w[0], w[1], 0.0])


def flight_wind(cfg: WindConfig, level: float, airspeed_mps: float, seed: int = 0,
                dt_s: float = 0.01) -> RotorpyWind | DrydenGusts:
    """The scenario's wind at a normalised `level` with rotorpy's interface; `gusts` winds are
    Dryden-like gusts (amplitude `gust_mps`, length `gust_length_m` at `airspeed_mps`)."""
    if cfg.kind == "gusts":
        mean = np.array([*wind_vector(cfg, level), 0.0])
        return DrydenGusts(mean, cfg.gust_mps, cfg.gust_length_m, airspeed_mps, seed, dt_s)
    return RotorpyWind(make_wind(cfg, level))


@dataclass(frozen=True)
class LegReference:
    """Constant-speed flight along a polyline with smoothstep speed ramps.

    vertices_m (m, 3) the polyline (repeated points dropped), speed_mps the cruise speed,
    accel_mps2 the ramps' peak acceleration. Derived: `length_m`, `peak_mps` (lower than
    speed_mps on a short leg), `ramp_s` (each ramp), `cruise_s`, `duration_s`.
    """

    vertices_m: np.ndarray
    speed_mps: float
    accel_mps2: float

    def __post_init__(self) -> None:
        v = np.asarray(self.vertices_m, float).reshape(-1, 3)
        keep = np.ones(len(v), bool)
        keep[1:] = np.linalg.norm(np.diff(v, axis=0), axis=1) > 1e-9
        v = v[keep]
        seg = np.diff(v, axis=0)
        lengths = np.linalg.norm(seg, axis=1)
        object.__setattr__(self, "vertices_m", v)
        object.__setattr__(self, "_units", seg / np.maximum(lengths, 1e-12)[:, None])
        object.__setattr__(self, "_cum", np.concatenate([[0.0], np.cumsum(lengths)]))
        total = float(lengths.sum())
        # A ramp to peak speed p lasts 1.5 p / a (smoothstep: peak acceleration 1.5 p / T)
        # and covers p T / 2, so both ramps cover 1.5 p² / a.
        peak = min(self.speed_mps, np.sqrt(total * self.accel_mps2 / 1.5)) if total > 0 else 0.0
        ramp = 1.5 * peak / self.accel_mps2
        cruise = (total - peak * ramp) / peak if peak > 0 else 0.0
        object.__setattr__(self, "length_m", total)
        object.__setattr__(self, "peak_mps", float(peak))
        object.__setattr__(self, "ramp_s", float(ramp))
        object.__setattr__(self, "cruise_s", float(max(cruise, 0.0)))
        object.__setattr__(self, "duration_s", float(2 * ramp + max(cruise, 0.0)))

    def _arc(self, t: float) -> tuple[float, float, float]:
        """(s m, ds/dt m/s, d²s/dt² m/s²) at time t s."""
        p, ramp, total = self.peak_mps, self.ramp_s, self.length_m
        if t <= 0.0 or p == 0.0:
            return 0.0, 0.0, 0.0
        if t >= self.duration_s:
            return total, 0.0, 0.0
        if t < ramp:
            x = t / ramp
            return (p * ramp * (x**3 - x**4 / 2), p * (3 * x**2 - 2 * x**3),
                    p / ramp * 6 * x * (1 - x))
        if t <= ramp + self.cruise_s:
            return p * ramp / 2 + p * (t - ramp), p, 0.0
        x = (self.duration_s - t) / ramp
        return (total - p * ramp * (x**3 - x**4 / 2), p * (3 * x**2 - 2 * x**3),
                -p / ramp * 6 * x * (1 - x))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Reference position (3,) m, velocity (3,) m/s, acceleration (3,) m/s² at t s."""
        s, ds, dds = self._arc(t)
        if len(self.vertices_m) == 1:
            return self.vertices_m[0].copy(), np.zeros(3), np.zeros(3)
        i = int(np.clip(np.searchsorted(self._cum, s, side="right") - 1, 0, len(self._units) - 1))
        u = self._units[i]  # type: ignore[attr-defined]
        return self.vertices_m[i] + u * (s - self._cum[i]), u * ds, u * dds  # type: ignore


@dataclass(frozen=True)
class LegLog:
    """Every step of the last leg: time_s (n,), position_m (n, 3), velocity_mps (n, 3),
    wind_mps (n, 3), power_w (n,) electrical, energy_j (n,) since take-off, attitude_quat
    (n, 4) (x, y, z, w); `reference`."""

    reference: LegReference
    time_s: np.ndarray
    position_m: np.ndarray
    velocity_mps: np.ndarray
    wind_mps: np.ndarray
    power_w: np.ndarray
    energy_j: np.ndarray
    attitude_quat: np.ndarray


class RotorpyBackend(FlightBackend):
    """A rotorpy quadrotor flying the scenario `cfg` in wind `wind_level` over goal layout
    `layout` (see the module text). Options: `seed` (gusts), `camera` ("nadir" | "body"),
    `accel_mps2` (8), `vertical_accel_mps2` (3: PX4's MPC_ACC_DOWN_MAX; the cap of a climb's
    or descent's ramps), `dt_s` (0.01), `motor_efficiency` (0.75), `mass_kg` (1.5) or `params`
    (rotorpy quad_params), `tolerance_m` (0.5: SE3Control has no integral term, so a 10 m/s
    wind holds the vehicle ~0.4 m downwind of its point), `settle_s` (3)."""

    name = "rotorpy"
    energy_source = ("rotorpy's electrical energy (Σ k_m·ω³ / motor efficiency over its rotor "
                     "speeds) of its own quadrotor, flying each leg from rest to rest in the "
                     "wind")

    def __init__(self, cfg: ScenarioConfig, wind_level: float, layout: int = 0, *,
                 seed: int = 0, camera: str = "nadir", accel_mps2: float = 8.0,
                 vertical_accel_mps2: float = 3.0,
                 dt_s: float = 0.01, motor_efficiency: float = MOTOR_EFFICIENCY,
                 mass_kg: float = 1.5, params: dict | None = None, tolerance_m: float = 0.5,
                 settle_s: float = 3.0) -> None:
        self.check_own_options(locals())  # before anything else is bound
        self.cfg = cfg
        self.wind_level = float(wind_level)
        self.camera_mode = camera
        self.accel_mps2 = float(accel_mps2)
        self.vertical_accel_mps2 = float(vertical_accel_mps2)
        self.dt_s = float(dt_s)
        self.motor_efficiency = float(motor_efficiency)
        self.tolerance_m = float(tolerance_m)
        self.settle_s = float(settle_s)
        self.params = params if params is not None else paper_quad_params(mass_kg)
        self.hover_rad_s = hover_rotor_speed(self.params)
        self.wind = flight_wind(cfg.wind, wind_level, cfg.uav.ground_speed_mps, seed, self.dt_s)
        self.battery_wh = cfg.power.battery_wh
        cam = cfg.camera
        self.camera = PinholeCamera(cam.width_px, cam.height_px, cam.hfov_deg)
        self.renderer = NumpyRenderer(self.camera, Palette(), cam.texture_seed)
        self.balls = goal_layout(cfg, layout)
        self._controller = SE3Control(self.params)
        self._vehicle: Multirotor | None = None
        self._state: dict[str, np.ndarray] | None = None
        self._t_s = 0.0
        self._energy_j = 0.0
        self._hold_m = np.zeros(3)
        self.last_leg: LegLog | None = None

    # -- protocol ----------------------------------------------------------------------------

    def take_off(self, position_m: np.ndarray) -> Telemetry:
        """Hover at `position_m` (3,) m, rotors at hover speed; time and energy start at 0."""
        p = np.asarray(position_m, float).reshape(3)
        state = {"x": p.copy(), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
                 "w": np.zeros(3), "wind": np.asarray(self.wind.update(0.0, p), float),
                 "rotor_speeds": np.full(self.params["num_rotors"], self.hover_rad_s)}
        self._vehicle = Multirotor(self.params, state, integrator_kwargs={
            "method": "RK23", "first_step": self.dt_s, "max_step": self.dt_s})
        self._state = state
        self._t_s, self._energy_j, self._hold_m = 0.0, 0.0, p.copy()
        return self.telemetry()

    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]:
        """Fly from the last commanded point through `points_m` (k, 3) at `speed_mps`, stop at
        the last; one `Capture` per point (closest approach), frames of `streams`."""
        points = np.asarray(points_m, float).reshape(-1, 3)
        unknown = [s for s in streams if s not in STREAMS]
        if unknown:
            raise ConfigError(f"unknown stream(s) {unknown}; choose from {', '.join(STREAMS)}")
        if not speed_mps > 0:
            raise ConfigError(f"speed_mps must be positive, got {speed_mps}")
        path = np.vstack([self._hold_m, points])
        reference = LegReference(path, float(speed_mps), self.leg_accel_mps2(path))
        best = self._run(reference, points, timeout_s)
        self._hold_m = points[-1].copy()
        return [Capture(tel, self._frames(tel, streams)) for tel in best]

    def leg_accel_mps2(self, path_m: np.ndarray) -> float:
        """The ramps' peak acceleration along a leg's polyline (k, 3): `accel_mps2`, lowered
        so that its vertical part stays within `vertical_accel_mps2` on the steepest
        segment (a climb's or descent's ramp near free fall leaves the motors no authority
        to hold the attitude in wind, as a flight controller's vertical limit prevents)."""
        seg = np.diff(np.asarray(path_m, float).reshape(-1, 3), axis=0)
        length = np.linalg.norm(seg, axis=1)
        slope = np.divide(np.abs(seg[:, 2]), length, out=np.zeros(len(seg)),
                          where=length > 1e-9)
        steep = float(slope.max(initial=0.0))
        if steep <= 0:
            return self.accel_mps2
        return min(self.accel_mps2, self.vertical_accel_mps2 / steep)

    def close(self) -> None:
        self._vehicle, self._state = None, None

    # -- extras ------------------------------------------------------------------------------

    def hover(self, duration_s: float, timeout_s: float = 600.0) -> Telemetry:
        """Hold the last commanded point for `duration_s` s; the telemetry at the end."""
        reference = LegReference(self._hold_m[None, :], 1.0, self.accel_mps2)
        self._run(reference, self._hold_m[None, :], timeout_s, hold_s=duration_s)
        return self.telemetry()

    @property
    def hold_m(self) -> np.ndarray:
        """(3,) where the last leg was commanded to end (where the next one starts)."""
        return self._hold_m.copy()

    def telemetry(self) -> Telemetry:
        """The vehicle's state now."""
        s = self._require()
        return Telemetry(time_s=self._t_s, position_m=s["x"].copy(), velocity_mps=s["v"].copy(),
                         attitude_quat=s["q"].copy(), wind_mps=np.asarray(s["wind"], float).copy(),
                         energy_j=self._energy_j,
                         energy_pct=joules_to_pct(self._energy_j, self.battery_wh))

    def camera_rotation(self, telemetry: Telemetry) -> np.ndarray | None:
        """The camera's rotation (3, 3) body to world for a body-fixed camera, None for nadir."""
        if self.camera_mode == "nadir":
            return None
        return Rotation.from_quat(telemetry.attitude_quat).as_matrix()

    # -- internals ---------------------------------------------------------------------------

    def _require(self) -> dict[str, np.ndarray]:
        if self._state is None:
            raise WindscoutError("the rotorpy backend has not taken off; call take_off first")
        return self._state

    def _frames(self, tel: Telemetry, streams: Sequence[str]) -> dict[str, np.ndarray]:
        rotation = self.camera_rotation(tel)
        out = {}
        for stream in streams:
            out[stream] = getattr(self.renderer, stream)(tel.position_m, self.balls,
                                                         rotation=rotation)
        return out

    def _run(self, reference: LegReference, points: np.ndarray, timeout_s: float,
             hold_s: float | None = None) -> list[Telemetry]:
        """Step until the reference ends and the vehicle has settled (or for `hold_s`);
        returns the telemetry at each point's closest approach; logs the leg."""
        state = self._require()
        vehicle, controller, wind = self._vehicle, self._controller, self.wind
        dt, params, eff = self.dt_s, self.params, self.motor_efficiency
        end = reference.vertices_m[-1]
        start_wall = time.perf_counter()
        t0 = self._t_s
        limit_s = (reference.duration_s + self.settle_s) if hold_s is None else hold_s
        best_d = np.full(len(points), np.inf)
        best: list[Telemetry | None] = [None] * len(points)
        log_t, log_x, log_v, log_w, log_p, log_e, log_q = [], [], [], [], [], [], []
        power = float(electrical_power_w(params, state["rotor_speeds"], eff))
        zero = np.zeros(3)
        flat = {"x_dddot": zero, "x_ddddot": zero, "yaw": 0.0, "yaw_dot": 0.0, "yaw_ddot": 0.0}
        step = 0
        while True:
            self._closest(points, best_d, best)
            log_t.append(self._t_s)
            log_x.append(state["x"])
            log_v.append(state["v"])
            log_w.append(state["wind"])
            log_p.append(power)
            log_e.append(self._energy_j)
            log_q.append(state["q"])
            t_leg = self._t_s - t0
            if t_leg >= limit_s - 1e-9 or (hold_s is None and t_leg >= reference.duration_s
                                           and self._settled(end)):
                break
            flat["x"], flat["x_dot"], flat["x_ddot"] = reference.at(t_leg)
            control = controller.update(self._t_s, state, flat)
            state = vehicle.step(state, control, dt)
            state["wind"] = np.asarray(wind.update(self._t_s + dt, state["x"]), float)
            new_power = float(electrical_power_w(params, state["rotor_speeds"], eff))
            self._energy_j += 0.5 * (power + new_power) * dt
            power = new_power
            step += 1
            self._t_s = t0 + step * dt
            self._state = state
            error = np.linalg.norm(state["x"] - flat["x"])
            if not np.isfinite(error) or error > _MAX_TRACKING_ERROR_M:
                raise WindscoutError(
                    f"the rotorpy vehicle lost its leg ({error:.0f} m off) at "
                    f"{reference.speed_mps:g} m/s in wind level {self.wind_level:g}; lower "
                    "uav.ground_speed_mps or the wind, or give a stronger vehicle")
            if step % 50 == 0 and time.perf_counter() - start_wall > timeout_s:
                raise BackendTimeout(f"rotorpy leg took longer than {timeout_s:g} s")
        self.last_leg = LegLog(reference, np.array(log_t), np.array(log_x), np.array(log_v),
                               np.array(log_w), np.array(log_p), np.array(log_e),
                               np.array(log_q))
        return best  # type: ignore[return-value]

    def _settled(self, end: np.ndarray) -> bool:
        s = self._state
        return (np.linalg.norm(s["x"] - end) <= self.tolerance_m
                and np.linalg.norm(s["v"]) <= _SETTLE_SPEED_MPS
                and np.linalg.norm(s["w"]) <= _SETTLE_RATE_RADPS)

    def _closest(self, points: np.ndarray, best_d: np.ndarray, best: list) -> None:
        d = np.linalg.norm(points - self._state["x"], axis=1)
        closer = np.flatnonzero(d < best_d)
        if len(closer):
            tel = self.telemetry()
            for i in closer:
                best_d[i], best[i] = d[i], tel
