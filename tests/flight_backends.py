"""Flight backends that misbehave, to test the pipeline's faults through the real pipeline
(`--backend tests.flight_backends:Slow` etc.): the grid backend, slowed, hung or failing at a
chosen leg. Module-level classes, importable by the forked flight process."""

from __future__ import annotations

import time

from windscout.flight.grid import GridBackend


class Slow(GridBackend):
    """The grid backend, each leg taking `leg_s` seconds of wall time (time to kill a
    process mid-leg)."""

    def __init__(self, cfg, wind_level, layout=0, leg_s: float = 0.3,
                 legs_file: str | None = None, **options):
        super().__init__(cfg, wind_level, layout, **options)
        self.leg_s, self.legs_file = leg_s, legs_file

    def fly_leg(self, points_m, speed_mps, streams, timeout_s):
        time.sleep(self.leg_s)
        captures = super().fly_leg(points_m, speed_mps, streams, timeout_s)
        if self.legs_file:  # a line per leg flown, for a test watching from outside
            with open(self.legs_file, "a") as fh:
                fh.write("leg\n")
        return captures


class Hang(GridBackend):
    """Hangs forever (ignoring its timeout) on leg `hang_at` (1-based)."""

    def __init__(self, cfg, wind_level, layout=0, hang_at: int = 3, **options):
        super().__init__(cfg, wind_level, layout, **options)
        self.hang_at, self.legs = hang_at, 0

    def fly_leg(self, points_m, speed_mps, streams, timeout_s):
        self.legs += 1
        while self.legs >= self.hang_at:
            time.sleep(3600)
        return super().fly_leg(points_m, speed_mps, streams, timeout_s)


class Fail(GridBackend):
    """Raises on leg `fail_at` (1-based), as a backend losing its simulator would."""

    def __init__(self, cfg, wind_level, layout=0, fail_at: int = 2, **options):
        super().__init__(cfg, wind_level, layout, **options)
        self.fail_at, self.legs = fail_at, 0

    def fly_leg(self, points_m, speed_mps, streams, timeout_s):
        self.legs += 1
        if self.legs >= self.fail_at:
            raise ConnectionError("the simulator went away")
        return super().fly_leg(points_m, speed_mps, streams, timeout_s)


class WrongFrames(GridBackend):
    """Films frames of half the camera's size (a misconfigured simulator camera)."""

    def _frame(self, stream, point):
        return super()._frame(stream, point)[::2, ::2].copy()
