"""Flight backends: what flies the vehicle and films the field, behind one small base class.

Like rotorpy's winds (one class, one method), a backend is swapped by name, through one
factory:

    backend = make_backend("rotorpy", cfg, wind_level=1.0, layout=0)
    tel = backend.take_off(start_m)
    captures = backend.fly_leg(points_m, speed_mps, STREAMS[:1], timeout_s=30.0)

The contract is `FlightBackend`: `take_off`, `fly_leg` and `close` a backend must have;
`iter_leg`, `camera_rotation` and `telemetry` it may have, each with a documented default
in the base class, so callers call them and never ask whether a backend has them.
`fly_leg` flies through `points_m` (k, 3) in order without stopping at the intermediate ones
and returns one `Capture` per point: the telemetry when the vehicle passed it (closest
approach) and the camera frames taken there, from the vehicle's *true* pose. The pipeline
passes the poses where a move takes its frames (`world.perception.MovePoses`), so the vision
process sees what a drifting vehicle sees. `iter_leg` (the same arguments and
`frame_buffers=None`) yields the same captures one at a time as they are taken; the
pipeline flies every leg through it, handing each frame to the vision process while the
next one is filmed, and passes `frame_buffers`, a callable giving the arrays (a
shared-memory slot) to film the next capture into (a capture whose frames are those arrays
is not copied). Its default flies `fly_leg` and yields its list; the grid backend streams.

Your own backend: subclass `FlightBackend` (`flight/backend_template.py` is a working one to
copy) and fly it as `--backend mypackage.drones:MyBackend`. The constructor is called as the
registered ones are, `cls(cfg, wind_level=..., layout=..., **options)`; its keyword options
are declared by a class attribute `OPTIONS` (name -> `BackendOption`), else read from its
constructor's keywords, and checked before anything flies (`check_backend`). A class with
the three methods that does not derive from `FlightBackend` is flown as one that does (the
factory adds the base class after it, so it gets the defaults).

Frames: `segmentation` (H, W, 3) uint8 RGB class colours, `depth` (H, W) float32 metres,
`scene` (H, W, 3) uint8 RGB. Coordinates: the world frame of docs/model.md §1 (x, y metres on the
field, z metres up). Energy: `energy_j` is the electrical energy the backend measured since
take-off, `energy_pct` the same as percent of the scenario's battery (the grid backend's is
the world model's cost, exactly; `world.dynamics.pct_to_joules` converts one to the other).
"""

from __future__ import annotations

import importlib
import inspect
import math
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any, ClassVar

import numpy as np

from windscout.config import SEED_LIMIT
from windscout.errors import ConfigError

STREAMS = ("segmentation", "depth", "scene")

# name -> "module:factory"; imported on first use so `grid` needs neither rotorpy nor AirSim.
BACKENDS = {
    "grid": "windscout.flight.grid:GridBackend",
    "rotorpy": "windscout.flight.rotorpy_backend:RotorpyBackend",
    "airsim": "windscout.flight.airsim_backend:AirSimBackend",
}
# The registered backends that fly through a server (`check_reachable` imports only these).
SERVED = ("airsim",)
# What a backend must have (the abstract methods of `FlightBackend`).
BACKEND_METHODS = ("take_off", "fly_leg", "close")
_A_BACKEND = (f"a backend is a class with the methods {', '.join(BACKEND_METHODS)} "
              "(flight.backend.FlightBackend; flight/backend_template.py is one to copy)")


@dataclass(frozen=True)
class BackendOption:
    """One keyword option of a backend's constructor (`fly --option NAME=VALUE`, the value
    read as YAML): `rule` says what it takes ("> 0"), `ok` tests a value against it."""

    rule: str
    ok: Callable[[Any], bool]


def _real(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool) and math.isfinite(v)


def _number(low: float, high: float = math.inf, above: bool = True, null: bool = False,
            rule: str | None = None) -> BackendOption:
    """A finite number > low (>= low with above=False) and <= high; None too with null."""
    text = rule or (f"{'>' if above else '>='} {low:g}" if high == math.inf else
                    f"a number in {'(' if above else '['}{low:g}, {high:g}]")
    return BackendOption(text + (" (or null)" if null else ""), lambda v: (null and v is None)
                         or (_real(v) and (v > low if above else v >= low) and v <= high))


def _integer(low: int, high: int) -> BackendOption:
    return BackendOption(f"an integer in {low}..{high}", lambda v: isinstance(v, int)
                         and not isinstance(v, bool) and low <= v <= high)


def _text(choices: Sequence[str] = (), null: bool = False) -> BackendOption:
    rule = f"one of {', '.join(choices)}" if choices else "a text"
    return BackendOption(rule + (" (or null)" if null else ""), lambda v: (null and v is None)
                         or (isinstance(v, str) and (not choices or v in choices)))


ROTORPY_CAMERAS = ("nadir", "body")
# The options of the registered backends (their constructors' keywords), checked by
# `check_backend` before anything flies and by the constructors themselves. A backend of your
# own may declare its own, as a class attribute `OPTIONS` of the same form.
BACKEND_OPTIONS: dict[str, dict[str, BackendOption]] = {
    "grid": {"wind": BackendOption(
        "a physics.wind.WindField (from Python; none from the command line) or null",
        lambda v: v is None or callable(getattr(v, "velocity", None)))},
    "rotorpy": {
        "seed": _integer(0, SEED_LIMIT - 1),
        "camera": _text(ROTORPY_CAMERAS),
        "accel_mps2": _number(0.0, 50.0),
        "vertical_accel_mps2": _number(0.0, 50.0),
        "dt_s": _number(0.0, 0.1),
        "motor_efficiency": _number(0.0, 1.0),
        "mass_kg": _number(0.0, 100.0),
        "params": BackendOption("a mapping of rotorpy quad_params (or null)",
                                lambda v: v is None or isinstance(v, dict)),
        "tolerance_m": _number(0.0, 100.0),
        "settle_s": _number(0.0, 600.0, above=False),
    },
    "airsim": {
        "host": _text(),
        "port": _integer(1, 65535),
        "timeout_s": BackendOption(
            "a whole number of seconds >= 2 and <= 3600 (the RPC client's timer ticks once a "
            "second)", lambda v: _real(v) and v == int(v) and 2 <= v <= 3600),
        "vehicle_name": _text(),
        "camera_name": _text(),
        "step_s": _number(0.0, rule="> 0"),
        "origin_m": BackendOption("three numbers [x, y, z] (m) or null", lambda v: v is None or (
            isinstance(v, list | tuple) and len(v) == 3 and all(_real(x) for x in v))),
        "climb_speed_mps": _number(0.0, rule="> 0"),
        "capture_radius_m": _number(0.0, null=True),
        "ball_mesh": _text(null=True),
        "ball_segmentation_id": _integer(0, 255),
        "fake": BackendOption("true or false", lambda v: isinstance(v, bool)),
        "fake_response_s": _number(0.0, 60.0, above=False),
    },
}


@dataclass(frozen=True)
class Telemetry:
    """The vehicle's state as the backend measured it."""

    time_s: float  # since take-off
    position_m: np.ndarray  # (3,) x, y, z
    velocity_mps: np.ndarray  # (3,)
    attitude_quat: np.ndarray  # (4,) x, y, z, w (body to world)
    wind_mps: np.ndarray  # (3,) the wind at the vehicle
    energy_j: float  # electrical energy since take-off
    energy_pct: float  # the same, percent of the scenario's battery


@dataclass(frozen=True)
class Capture:
    """The telemetry at one frame point of a leg and the frames taken there."""

    telemetry: Telemetry
    frames: dict[str, np.ndarray] = field(default_factory=dict)


class FlightBackend(ABC):
    """Takes off, flies legs through frame points, films, lands. Calls may time out
    (`BackendTimeout`); a backend never blocks forever.

    Must have: `take_off(position_m) -> Telemetry` (the vehicle at `position_m` (3,) m, time
    and energy 0 there), `fly_leg(points_m, speed_mps, streams, timeout_s) -> [Capture]`
    (one per point, frames of `streams`), `close()` (release the simulator; called once).

    May have, defaults here:
    - `iter_leg(..., frame_buffers=None)`: `fly_leg`'s captures one at a time; the default
      flies `fly_leg` and yields its list. A class that redefines `fly_leg` but not
      `iter_leg` gets this default back, so its `fly_leg` is what flies (a subclass of the
      grid backend that slows its legs is flown through them).
    - `camera_rotation(telemetry)`: the camera's (3, 3) rotation, nadir camera frame to
      world (`vision.camera.as_rotation`), when the camera is body-fixed; the default None
      is a gimbal-stabilised nadir camera.
    - `telemetry()`: the vehicle's state now (after a leg has settled); the default None
      says the backend reports its state only with its captures.
    - `check_reachable(options)` (a classmethod): refuse, before anything flies, a server
      the backend flies through that does not answer; the default has none to reach.
    `name` names the backend in messages; `OPTIONS` declares its keyword options (a
    constructor may check them itself, `check_own_options(locals())`); `energy_source` says
    what its `energy_j` is (fly prints it under its table, beside the world model's
    prediction)."""

    name: ClassVar[str] = "custom"
    OPTIONS: ClassVar[dict[str, BackendOption] | None] = None
    energy_source: ClassVar[str] = "the energy the backend reported (its telemetry's energy_j)"

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "fly_leg" in vars(cls) and "iter_leg" not in vars(cls):
            cls.iter_leg = FlightBackend.iter_leg  # type: ignore[method-assign]

    @abstractmethod
    def take_off(self, position_m: np.ndarray) -> Telemetry: ...

    @abstractmethod
    def fly_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                timeout_s: float) -> list[Capture]: ...

    @abstractmethod
    def close(self) -> None: ...

    def iter_leg(self, points_m: np.ndarray, speed_mps: float, streams: Sequence[str],
                 timeout_s: float,
                 frame_buffers: Callable[[], dict[str, np.ndarray]] | None = None
                 ) -> Iterator[Capture]:
        """`fly_leg`'s captures one by one (the default: the whole leg flown first;
        `frame_buffers` is not used)."""
        yield from self.fly_leg(points_m, speed_mps, streams, timeout_s)

    def camera_rotation(self, telemetry: Telemetry) -> np.ndarray | None:
        """The camera's rotation at `telemetry` for a body-fixed camera; None (the default)
        for a gimbal-stabilised nadir camera."""
        return None

    def telemetry(self) -> Telemetry | None:
        """The vehicle's state now; None (the default) when only captures carry it."""
        return None

    @classmethod
    def check_reachable(cls, options: dict[str, Any]) -> None:
        """Raise `WindscoutError` (one line naming what to start) when the server this
        backend would fly through with `options` does not answer; the default: no server."""
        return None

    def check_own_options(self, arguments: dict[str, Any]) -> None:
        """A constructor checks its own keyword `arguments` (its `locals()` on entry)
        against the backend's declared options, the one statement of their rules: `OPTIONS`,
        or for a registered backend without, `BACKEND_OPTIONS[name]`."""
        schema = self.OPTIONS if self.OPTIONS is not None else BACKEND_OPTIONS.get(self.name)
        if schema is not None:
            check_options(self.name, {k: arguments[k] for k in schema if k in arguments},
                          schema)


class BackendTimeout(TimeoutError):
    """A backend call took longer than its timeout."""


def make_backend(name: str, cfg: Any, wind_level: float, layout: int = 0,
                 **options: Any) -> FlightBackend:
    """The one factory: the backend `name` — registered (`BACKENDS`), or `module:Factory`
    (your own `FlightBackend` class, called as the registered ones are) — for scenario
    `cfg` at `wind_level` over goal layout `layout`, its options checked first
    (`check_backend`)."""
    check_backend(name, options)
    return backend_class(name)(cfg, wind_level=wind_level, layout=layout, **options)


def check_backend(spec: str, options: dict[str, Any] | None = None) -> None:
    """Refuse (ConfigError, one line) before anything flies a backend `spec` that is not a
    registered name nor an importable `module:Factory` class with the `FlightBackend`
    methods, or an option it does not take or of the wrong type or range (`BACKEND_OPTIONS`,
    a class's own `OPTIONS`, else its constructor's keywords). A registered backend's module
    is not imported (rotorpy takes seconds)."""
    if spec in BACKENDS:
        check_options(spec, options or {}, BACKEND_OPTIONS[spec])
        return
    cls = backend_class(spec)
    check_options(spec, options or {}, vars(cls).get("OPTIONS"), cls)


def check_reachable(spec: str, options: dict[str, Any] | None = None) -> None:
    """Refuse (WindscoutError, one line) before anything flies a backend whose server does
    not answer (its class's `check_reachable`; a registered backend without a server is not
    imported). Call it after `check_backend`: the options are checked first."""
    if spec in BACKENDS and spec not in SERVED:
        return
    backend_class(spec).check_reachable(options or {})


def backend_class(spec: str) -> type[FlightBackend]:
    """The class of backend `spec`: a registered name (its module imported now) or
    `module:Factory` (ConfigError when it is not a backend class)."""
    if spec in BACKENDS:
        module, factory = BACKENDS[spec].split(":")
        return getattr(importlib.import_module(module), factory)
    return _own_class(spec)


def check_options(label: str, options: dict[str, Any],
                  schema: dict[str, BackendOption] | None, cls: type | None = None) -> None:
    """Refuse an option `schema` does not name, or whose value breaks its rule; without a
    schema, an option that is not a keyword of `cls`'s constructor (none is refused when it
    takes **kwargs all the way up)."""
    names = set(schema) if schema is not None else _keywords(cls)
    for name, value in options.items():
        if names is not None and name not in names:
            takes = f"it takes {', '.join(sorted(names))}" if names else "it takes none"
            raise ConfigError(f"{label} has no option {name!r}; {takes}")
        if schema is not None and not schema[name].ok(value):
            raise ConfigError(f"{label} option {name} must be {schema[name].rule}, got "
                              f"{value!r}")


def _keywords(cls: type | None) -> set[str] | None:
    """The keyword options a backend class's constructor takes (beyond cfg, wind_level and
    layout), following **kwargs up to the base that takes them; None when unknown."""
    if cls is None:
        return None
    names: set[str] = set()
    for klass in cls.__mro__:
        init = vars(klass).get("__init__")
        if init is None:
            continue
        if klass is object:
            break
        try:
            params = list(inspect.signature(init).parameters.values())
        except (TypeError, ValueError):
            return None
        names |= {p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
        if not any(p.kind == p.VAR_KEYWORD for p in params):
            break
    return names - {"self", "cfg", "wind_level", "layout"}


def _own_class(spec: str) -> type[FlightBackend]:
    """The class of a `module:Factory` backend (ConfigError when it is not one); a class
    that does not derive from `FlightBackend` gets it as a base after its own (its
    `OPTIONS` kept), so it has the defaults."""
    module, sep, factory = spec.partition(":")
    if not sep:
        raise ConfigError(f"unknown flight backend '{spec}'; choose one of "
                          f"{', '.join(BACKENDS)} (or module:Factory)")
    if not all(part.isidentifier() for part in module.split(".")) or \
            not factory.isidentifier():
        raise ConfigError(f"backend {spec!r}: give a registered name ({', '.join(BACKENDS)}) "
                          "or module:Factory, an importable module and a class in it (e.g. "
                          "mypackage.drones:MyBackend)")
    try:
        found = getattr(importlib.import_module(module), factory)
    except (ImportError, AttributeError) as exc:
        raise ConfigError(f"backend {spec!r}: cannot import {factory} from {module} ({exc}); "
                          f"give a registered name ({', '.join(BACKENDS)}) or an importable "
                          "module:Factory") from None
    except (Exception, SystemExit) as exc:  # the module's own code failed while importing
        raise ConfigError(f"backend {spec!r}: importing {module} raised "
                          f"{type(exc).__name__}: {exc}") from None
    if not inspect.isclass(found):
        raise ConfigError(f"backend {spec!r}: {factory} is a {type(found).__name__}, not a "
                          f"class; {_A_BACKEND}")
    cls = found
    if not issubclass(found, FlightBackend):
        try:
            cls = type(found.__name__, (found, FlightBackend),
                       {"OPTIONS": vars(found).get("OPTIONS"), "__module__": found.__module__,
                        "__qualname__": found.__qualname__})
        except TypeError as exc:  # a base that cannot be combined (its metaclass, layout)
            raise ConfigError(f"backend {spec!r}: {factory} cannot take FlightBackend as a "
                              f"base ({exc}); {_A_BACKEND}") from None
    missing = [m for m in BACKEND_METHODS if m in cls.__abstractmethods__]
    if missing:
        raise ConfigError(f"backend {spec!r}: {factory} is a class without "
                          f"{', '.join(missing)}; {_A_BACKEND}")
    return cls

