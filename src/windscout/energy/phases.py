"""A flight split into phases from its position and velocity: ground, take-off, climb, stops,
legs, descent, landing.

The split (`split_phases`), with the thresholds below:

1. **Motors on** — from the log's `airborne` flag where it has one, else while the power is
   above `ON_SHARE` of the flight's hover-like power (gaps under `ON_GAP_S` bridged). Before
   and after: `ground`. The ground level is the median height over the `GROUND_WINDOW_S`
   before the motors start (after they stop, for the landing): an INS height drifts by
   metres over a record, so the samples nearest the take-off say where the ground is.
2. **Take-off** — motors on until the vehicle is `LIFT_M` above the ground; **landing** — from
   the last time it is `LIFT_M` above the ground to motors off.
3. **Legs** — runs of horizontal ground speed (median over `SMOOTH_S`) above `MOVE_MPS` that
   last `MIN_LEG_S` and cover `MIN_LEG_M`, each widened to rest: back and forward while the
   speed is above `REST_MPS`, then on to the sample nearest to where the speed leaves zero
   (extrapolated from its crossings of `REST_MPS` and half of it as a jerk-limited start,
   speed ∝ time²: threshold crossings are robust to noise and quantisation, the rest itself
   is not) unless the vehicle moves vertically there, but never past the slowest sample
   between two legs (a corner flown without quite stopping is still two legs).
4. **Between legs** (and before the first, after the last): a **climb** or **descent** where the
   height changes by more than `MIN_VERTICAL_M` (from the first to the last sample moving
   vertically faster than `VERTICAL_MPS`; the first climb starts where take-off ends, the
   last descent ends where landing starts), and **stops** (hovering, yawing) in the rest.

Every sample interval from motors on to motors off belongs to exactly one phase (phases share
their boundary samples), so the phases' energies add up to the flight's.

A log that cannot be split says why (`PhaseError`): never airborne (a ground test), cut off
before landing, still in the air at the end, no power.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.ndimage import median_filter

from windscout.energy.log import FlightLog
from windscout.errors import WindscoutError
from windscout.physics.frames import compass_deg
from windscout.physics.vehicle import TAKEOFF_M

ON_SHARE = 0.25  # motors on: power above this share of the flight's hover-like power
ON_GAP_S = 2.0
SMOOTH_S = 1.0
LIFT_M = TAKEOFF_M  # the model's take-off height: take-off and landing end and start there
MOVE_MPS = 1.0
REST_MPS = 0.3
MIN_LEG_S = 1.0
MIN_LEG_M = 2.0
VERTICAL_MPS = 0.5
MIN_VERTICAL_M = 2.0
MIN_AIRBORNE_M = 2.0  # a flight climbs at least this far above the ground
GROUND_WINDOW_S = 3.0
# take-off's and landing's height crossings: a line through the heights this near in time
# and height (a height's noise moves one sample's crossing far in a slow final approach)
LEVEL_WINDOW_S, LEVEL_BAND_M = 1.0, 0.5
KINDS = ("ground", "takeoff", "climb", "stop", "leg", "descent", "landing")


# a phase as the split finds it: kind, first and last sample, start and end time (s; None:
# a stop's, taken from its neighbours)
Bound = tuple[str, int, int, float | None, float | None]


class PhaseError(WindscoutError):
    """A flight that cannot be split into phases; the message is the reason."""


@dataclass(frozen=True)
class Phase:
    """One phase: samples i0..i1 (inclusive, shared with the neighbours), its time and
    energy, where it starts and ends (m, the log's frame; a stop's `start_m` and `end_m`
    are its first and last sample), the horizontal distance and height change, and for
    legs the heading (compass deg) and the median ground speed over its cruise (the
    samples above 80 % of its fastest); for stops the vehicle's yaw change (deg, where the
    log has a heading)."""

    kind: str
    i0: int
    i1: int
    t0_s: float
    t1_s: float
    energy_wh: float
    start_m: np.ndarray
    end_m: np.ndarray
    distance_m: float = 0.0
    height_m: float = 0.0
    heading_deg: float | None = None
    cruise_mps: float | None = None
    yaw_deg: float | None = None

    @property
    def duration_s(self) -> float:
        return self.t1_s - self.t0_s

    @property
    def power_w(self) -> float:
        return self.energy_wh * 3600.0 / self.duration_s if self.duration_s > 0 else math.nan


@dataclass(frozen=True)
class FlightPhases:
    """A flight's phases in order, its ground levels (m, before take-off and after landing)
    and the flight's energy from motors on to motors off (Wh)."""

    log: FlightLog
    phases: list[Phase]
    ground_before_m: float
    ground_after_m: float

    @property
    def flight_wh(self) -> float:
        return float(sum(p.energy_wh for p in self.phases if p.kind != "ground"))

    def of(self, kind: str) -> list[Phase]:
        return [p for p in self.phases if p.kind == kind]

    @property
    def legs(self) -> list[Phase]:
        return self.of("leg")

    @property
    def ends_on_ground(self) -> float:
        """Height (m) of the landing ground over the take-off ground."""
        return self.ground_after_m - self.ground_before_m


def _window(t: np.ndarray, seconds: float) -> int:
    rate = 1.0 / float(np.median(np.diff(t))) if len(t) > 1 else 1.0
    n = max(1, int(round(seconds * rate)))
    return n if n % 2 else n + 1


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """(start, end) of the runs of True (end exclusive)."""
    d = np.diff(np.r_[0, mask.astype(np.int8), 0])
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def motors_on(log: FlightLog) -> np.ndarray:
    """(n,) bool: the motors run (see the module text)."""
    if log.airborne is not None:
        return np.asarray(log.airborne, bool)
    p = np.nan_to_num(np.asarray(log.power_w, float), nan=0.0)
    if not np.any(p > 0):
        raise PhaseError("no power in the log (no battery voltage and current)")
    high = p[p >= 0.5 * np.percentile(p, 95)]
    on = p > ON_SHARE * float(np.median(high))
    # bridge short dips (a landing's bounce, a sensor glitch)
    runs = _runs(~on)
    t = log.time_s
    for a, b in runs:
        if 0 < a and b < len(on) and t[b] - t[a - 1] <= ON_GAP_S:
            on[a:b] = True
    return on


def split_phases(log: FlightLog) -> FlightPhases:
    """The phases of one flight (see the module text); PhaseError when it cannot be split."""
    t = log.time_s
    n = log.n
    if n < 10:
        raise PhaseError(f"only {n} samples")
    on = motors_on(log)
    on_runs = [(a, b) for a, b in _runs(on) if t[b - 1] - t[a] > 1.0]
    if not on_runs:
        raise PhaseError("never airborne: the motors never ran")
    s_on, s_off = on_runs[0][0], on_runs[-1][1] - 1
    z = log.position_m[:, 2]
    w = _window(t, SMOOTH_S)
    zs = median_filter(z, w, mode="nearest")
    ground0 = _ground(z, t, s_on, before=True)
    if float(np.max(zs[s_on:s_off + 1])) - ground0 < MIN_AIRBORNE_M:
        raise PhaseError(f"never airborne: the vehicle never rose {MIN_AIRBORNE_M:g} m above "
                         "its take-off ground (a ground test)")
    if s_off >= n - 1 or log.airborne is not None and log.airborne[-1]:
        raise PhaseError("cut off before landing: the motors still run at the end of the "
                         "record")
    ground1 = _ground(z, t, s_off, before=False)
    idx = np.arange(n)
    lifted = np.flatnonzero((zs > ground0 + LIFT_M) & (idx >= s_on) & (idx <= s_off))
    landed = np.flatnonzero((zs > ground1 + LIFT_M) & (idx >= s_on) & (idx <= s_off))
    if not len(lifted) or not len(landed):
        raise PhaseError("never airborne: no sample 1 m above the ground with the motors on")
    # the samples nearest to where the height crosses LIFT_M (not the first above it: that
    # would be half a sample late on average, and take-off's energy half a sample long)
    up_i, down_i = int(lifted[0]), int(landed[-1])
    if up_i > s_on and zs[up_i] - (ground0 + LIFT_M) > (ground0 + LIFT_M) - zs[up_i - 1]:
        up_i -= 1
    if down_i < s_off and zs[down_i] - (ground1 + LIFT_M) > (ground1 + LIFT_M) - zs[down_i + 1]:
        down_i += 1
    if down_i <= up_i:
        raise PhaseError("airborne for less than one sample")
    up_t = _level_s(t, z, up_i, ground0 + LIFT_M)
    down_t = _level_s(t, z, down_i, ground1 + LIFT_M)
    v = log.velocity_mps
    vh = median_filter(np.hypot(v[:, 0], v[:, 1]), w, mode="nearest")
    vz = median_filter(v[:, 2], w, mode="nearest")
    legs = _legs(log, vh, vz, up_i, down_i)
    # the motors start and stop somewhere between the last sample off and the first on:
    # half-way is where they do on average
    on_t = 0.5 * float(t[s_on - 1] + t[s_on]) if s_on > 0 else float(t[s_on])
    off_t = 0.5 * float(t[s_off] + t[s_off + 1])
    bounds: list[Bound] = [("takeoff", s_on, up_i, on_t, up_t)]
    gaps = [(prev_end, start) for prev_end, start in
            zip([up_i] + [leg[1] for leg in legs], [leg[0] for leg in legs] + [down_i])]
    for k, (a, b) in enumerate(gaps):
        first, last = k == 0, k == len(gaps) - 1
        bounds.extend(_gap(t, zs, vz, a, b, first, last))
        if k < len(legs):
            bounds.append(("leg", *legs[k]))
    bounds.append(("landing", down_i, s_off, down_t, off_t))
    if s_on > 0:
        bounds.insert(0, ("ground", 0, s_on, float(t[0]), on_t))
    if s_off < n - 1:
        bounds.append(("ground", s_off, n - 1, off_t, float(t[n - 1])))
    kept = [b for b in bounds if b[2] > b[1] or b[0] in ("stop", "takeoff", "landing")]
    phases = [_phase(log, kind, a, b, ta, tb, vh) for kind, a, b, ta, tb in _times(kept)]
    return FlightPhases(log, _merge_empty(phases), ground0, ground1)


def _times(bounds: list[Bound]) -> list[tuple[str, int, int, float, float]]:
    """Every phase's start and end time: its own where it has them (motions, take-off,
    landing, ground), a stop's from its neighbours; where a stop's neighbours overlap (a
    motion's rest extrapolated past the next one's) both meet half-way and the stop is
    empty. Consecutive phases share their boundary time, as they share its sample."""
    out = [list(b) for b in bounds]
    for k, b in enumerate(out):  # the stop right after take-off or right before landing:
        # empty in time too where it is in samples (`_merge_empty` drops it), the motion
        # beside it starting where take-off ends or ending where landing starts
        if b[0] == "stop" and b[1] == b[2] and 0 < k < len(out) - 1:
            if out[k - 1][0] == "takeoff":
                out[k + 1][3] = None
            elif out[k + 1][0] == "landing":
                out[k - 1][4] = None
    for k, b in enumerate(out):
        if b[3] is None:  # a stop, or the first climb that starts where take-off ends
            b[3] = out[k - 1][4]
        if b[4] is None:  # a stop (empty before a motion that starts where it does), or
            # the last descent, which ends where landing starts
            later = [c[3] for c in out[k + 1:] if c[3] is not None]
            b[4] = (out[k + 1][3] if out[k + 1][3] is not None else b[3]) \
                if b[0] == "stop" else later[0]
    for k, b in enumerate(out):
        if b[0] == "stop" and b[3] is not None and b[4] is not None and b[3] > b[4]:
            mid = 0.5 * (b[3] + b[4])
            b[3] = b[4] = mid
            if k > 0:
                out[k - 1][4] = mid
            if k + 1 < len(out):
                out[k + 1][3] = mid
    for k in range(1, len(out)):  # a motion's time never before the one before it ends
        out[k][3] = max(out[k][3], out[k - 1][3])
        out[k - 1][4] = out[k][3]
    return [(b[0], b[1], b[2], float(b[3]), float(max(b[4], b[3]))) for b in out]


def _level_s(t: np.ndarray, z: np.ndarray, i: int, level: float) -> float:
    """The time (s) the height crosses `level` near sample i (the sample nearest to that
    crossing): where the line fitted to the heights within LEVEL_WINDOW_S of it and
    LEVEL_BAND_M of the level meets the level (a height's noise moves one sample's crossing
    far when the vehicle is slow, as in a final approach), t[i] where that line is flat or
    meets it outside the window."""
    pick = (np.abs(t - t[i]) <= LEVEL_WINDOW_S) & (np.abs(z - level) <= LEVEL_BAND_M)
    if pick.sum() < 3:
        return float(t[i])
    slope, icpt = np.polyfit(t[pick] - t[i], z[pick], 1)
    if abs(slope) < 1e-6:
        return float(t[i])
    at = (level - icpt) / slope
    return float(t[i] + at) if abs(at) <= LEVEL_WINDOW_S else float(t[i])


def _ground(z: np.ndarray, t: np.ndarray, i: int, before: bool) -> float:
    """Median height over the GROUND_WINDOW_S before sample i (after it, `before` False)."""
    if before:
        pick = (t < t[i]) & (t >= t[i] - GROUND_WINDOW_S)
        return float(np.median(z[pick])) if pick.any() else float(z[i])
    pick = (t > t[i]) & (t <= t[i] + GROUND_WINDOW_S)
    return float(np.median(z[pick])) if pick.any() else float(z[i])


def _legs(log: FlightLog, vh: np.ndarray, vz: np.ndarray, lo: int, hi: int
          ) -> list[tuple[int, int, float, float]]:
    """(i0, i1, t0, t1): the sample bounds of the legs in lo..hi and the times they leave
    and reach rest (see the module text)."""
    t, xy = log.time_s, log.position_m[:, :2]
    still = np.abs(vz) <= VERTICAL_MPS
    runs = []
    for a, b in _runs(vh > MOVE_MPS):
        a, b = max(a, lo), min(b - 1, hi)
        if b <= a or t[b] - t[a] < MIN_LEG_S or np.hypot(*(xy[b] - xy[a])) < MIN_LEG_M:
            continue
        runs.append([a, b])
    # widen to rest, never past the slowest sample between two legs
    for k, run in enumerate(runs):
        left = lo if k == 0 else runs[k - 1][1]
        right = hi if k == len(runs) - 1 else runs[k + 1][0]
        floor_l = left if k == 0 else left + int(np.argmin(vh[left:run[0] + 1]))
        floor_r = right if k == len(runs) - 1 else run[1] + int(np.argmin(vh[run[1]:right + 1]))
        a, b = run
        while a > floor_l and vh[a - 1] > REST_MPS:
            a -= 1
        while b < floor_r and vh[b + 1] > REST_MPS:
            b += 1
        # then back to where the speed leaves zero (a jerk-limited start spends ~0.5 s under
        # 0.3 m/s, which would be counted as the stop's), unless it moves vertically there
        a, ta = _rest_edge(t, vh, still, a, floor_l, -1)
        b, tb = _rest_edge(t, vh, still, b, floor_r, +1)
        run[:] = [a, b, ta, tb]
    for k in range(1, len(runs)):  # two legs that meet at the slowest sample share it
        if runs[k][0] <= runs[k - 1][1]:
            runs[k][0] = runs[k - 1][1]
            runs[k][2] = runs[k - 1][3] = float(t[runs[k][0]])
    return [(a, b, ta, tb) for a, b, ta, tb in runs]


def _crossing_s(t: np.ndarray, vh: np.ndarray, i: int, step: int, level: float,
                curved: bool = True) -> float | None:
    """The time (s) the speed crosses `level` going from sample i outward (step -1: back in
    time), or None when it does not within the run: on the parabola through three samples
    (`crossing_time_s`: a jerk-limited start), or `curved` False on the line between two (a
    constant-acceleration ramp)."""
    j = i
    while 0 <= j + step < len(vh) and vh[j] > level:
        j += step
    if vh[j] > level or vh[j - step] <= level:
        return None
    lo, hi = sorted((j, j - step))  # the samples below and above the level, in time order
    k0, k1 = max(lo - (step > 0), 0), min(hi + (step < 0), len(vh) - 1)
    if k1 - k0 != 2 or not curved:  # at the record's edge, or a ramp: between the two
        k0, k1 = lo, hi
    return crossing_time_s(t[k0:k1 + 1], vh[k0:k1 + 1], level)


def crossing_time_s(t: np.ndarray, v: np.ndarray, level: float) -> float:
    """Where the speed through two or three samples crosses `level`, between the first two
    where they straddle it, else the last two: on the parabola through them (the speed is a
    parabola in time while the acceleration builds up, so a straight line between two
    samples would put the crossing early on the rise and late on the fall), on the line
    where the parabola has no root there."""
    i = 0 if (v[0] - level) * (v[1] - level) <= 0 and v[0] != v[1] else 1
    lin = t[i] + (level - v[i]) / (v[i + 1] - v[i]) * (t[i + 1] - t[i])
    if len(t) < 3:
        return float(lin)
    x = t - t[1]
    c2, c1, c0 = np.polyfit(x, v - level, 2)
    if abs(c2) < 1e-12:
        return float(lin)
    disc = c1 * c1 - 4.0 * c2 * c0
    if disc < 0:
        return float(lin)
    roots = (-c1 + np.array([-1.0, 1.0]) * math.sqrt(disc)) / (2.0 * c2) + t[1]
    inside = roots[(roots >= t[i]) & (roots <= t[i + 1])]
    return float(inside[0]) if len(inside) == 1 else float(lin)


def _rest_edge(t: np.ndarray, vh: np.ndarray, still: np.ndarray, i: int, floor: int,
               step: int) -> tuple[int, float]:
    """(sample, time): where the speed leaves rest, from a leg's last sample above REST_MPS
    (i) outward to `floor` — extrapolated from where it crosses REST_MPS and REST_MPS / 2 as
    a jerk-limited start (speed ∝ time², `physics.vehicle.rest_to_rest`) — and the sample
    nearest to it; not into samples moving vertically (a climb drifting sideways stays a
    climb: there the edge is that sample and its time)."""
    t_hi = _crossing_s(t, vh, i, step, REST_MPS)
    t_lo = _crossing_s(t, vh, i, step, REST_MPS / 2.0)
    if t_hi is None or t_lo is None:
        return i, float(t[i])
    t0 = t_lo - (t_hi - t_lo) / (math.sqrt(2.0) - 1.0)
    j = i
    while j != floor and abs(t[j + step] - t0) < abs(t[j] - t0):
        if not still[j + step]:
            return j, float(t[j])  # a vertical motion there: never past this sample
        j += step
    if j == floor and (t0 - t[j]) * step > 0:  # the rest lies past the slowest sample
        return j, float(t[j])
    half = 0.5 * abs(float(t[j] - t[j - step]))
    return j, float(min(max(t0, t[j] - half), t[j] + half))


def _gap(t: np.ndarray, zs: np.ndarray, vz: np.ndarray, a: int, b: int, first: bool,
         last: bool) -> list[Bound]:
    """The climbs and descents and the stops between two legs (samples a..b): each run of
    vertical speed beyond VERTICAL_MPS one way that changes the height by more than
    MIN_VERTICAL_M (runs of one sign with only a short pause between them are one), stops in
    the rest. The first climb of the flight starts at `a` (where take-off ends), the last
    descent ends at `b` (where landing starts). A climb or descent starts and ends where its
    vertical speed leaves and reaches rest (`_vertical_rest_s`); stops take their times from
    their neighbours."""
    if b <= a:
        return [("stop", a, b, None, None)]
    sign = np.sign(vz[a:b + 1]) * (np.abs(vz[a:b + 1]) > VERTICAL_MPS)
    runs: list[list[int]] = []  # [sign, start, end]
    for s_ in (1.0, -1.0):
        for r0, r1 in _runs(sign == s_):
            runs.append([int(s_), a + r0, a + r1 - 1])
    runs.sort(key=lambda r: r[1])
    merged: list[list[int]] = []
    for r in runs:  # one motion paused briefly (a sample or two under the threshold)
        if merged and merged[-1][0] == r[0] and not any(
                o[1] > merged[-1][2] and o[2] < r[1] for o in runs if o[0] != r[0]):
            merged[-1][2] = r[2]
        else:
            merged.append(list(r))
    moves = [r for r in merged if abs(float(zs[r[2]] - zs[r[1]])) > MIN_VERTICAL_M]
    if not moves:
        return [("stop", a, b, None, None)]
    if first and moves[0][0] > 0:
        moves[0][1] = a
    if last and moves[-1][0] < 0:
        moves[-1][2] = b
    out: list[Bound] = []
    cur = a
    for k, (sgn, v0, v1) in enumerate(moves):
        v0 = max(v0, cur)
        first_climb = first and k == 0 and v0 == a
        last_descent = last and k == len(moves) - 1 and v1 == b
        t0 = None if first_climb else _vertical_rest_s(t, sgn * vz, v0, -1, t[cur])
        t1 = None if last_descent else _vertical_rest_s(t, sgn * vz, v1, +1, t[b])
        out.append(("stop", cur, v0, None, None))
        out.append(("climb" if sgn > 0 else "descent", v0, v1, t0, t1))
        cur = v1
    out.append(("stop", cur, b, None, None))
    return out


def _vertical_rest_s(t: np.ndarray, speed: np.ndarray, i: int, step: int, limit: float
                     ) -> float:
    """Where a climb or descent whose edge sample is i leaves (step -1) or reaches (+1)
    rest: extrapolated from where its vertical speed (`speed`, positive along the motion)
    crosses VERTICAL_MPS and half of it as the model's constant-acceleration ramp
    (`physics.vehicle.rest_to_rest`), never past `limit` (the sample time of the gap's
    edge) nor inside sample i."""
    t_hi = _crossing_s(t, speed, i, step, VERTICAL_MPS, curved=False)
    t_lo = _crossing_s(t, speed, i, step, VERTICAL_MPS / 2.0, curved=False)
    if t_hi is None or t_lo is None:
        return float(t[i])
    rest = 2.0 * t_lo - t_hi
    lo, hi = sorted((float(t[i]), float(limit)))
    return float(min(max(rest, lo), hi))


def _merge_empty(phases: list[Phase]) -> list[Phase]:
    """Drop the zero-length stops right after take-off and right before landing (the first
    climb starts where take-off ends, the last descent ends where landing starts); every
    other stop stays, so motions (legs, climbs, descents) and stops alternate."""
    out = []
    for i, p in enumerate(phases):
        if p.kind == "stop" and p.i1 == p.i0:
            before = phases[i - 1].kind if i > 0 else None
            after = phases[i + 1].kind if i + 1 < len(phases) else None
            if before == "takeoff" or after == "landing":
                continue
        out.append(p)
    return out


def _phase(log: FlightLog, kind: str, a: int, b: int, ta: float, tb: float, vh: np.ndarray
           ) -> Phase:
    p = log.position_m
    start, end = p[a].copy(), p[b].copy()
    d = end[:2] - start[:2]
    dist = float(np.hypot(*d))
    heading = cruise = yaw = None
    if kind == "leg" and dist > 0:
        heading = compass_deg(d / dist)
        speed = np.hypot(log.velocity_mps[a:b + 1, 0], log.velocity_mps[a:b + 1, 1])
        fast = vh[a:b + 1] >= 0.8 * float(vh[a:b + 1].max())
        cruise = float(np.median(speed[fast]))
    if kind == "stop" and log.yaw_deg is not None and b > a:
        yaw = float((log.yaw_deg[b] - log.yaw_deg[a] + 180.0) % 360.0 - 180.0)
    return Phase(kind=kind, i0=a, i1=b, t0_s=ta, t1_s=tb,
                 energy_wh=log.energy_between_wh(ta, tb), start_m=start, end_m=end, distance_m=dist,
                 height_m=float(end[2] - start[2]), heading_deg=heading, cruise_mps=cruise,
                 yaw_deg=yaw)
