"""Issue 22: `energy fit` and `energy check` read PX4 ULog, ArduPilot DataFlash and MAVLink
telemetry logs. Every log here is written by the tests (tests/flight_logs.py) from a synthetic
flight flown with a known profile's model (windscout.energy.synthetic); none reads ../shared.

Noise (synthetic.NOISE): position 0.05 m, velocity 0.02 m/s, current 0.2 A and voltage
0.01 V per battery pack, wind estimate 0.1 m/s; streams at 10 Hz (battery, position), 2 Hz
(wind, status), HEARTBEAT at 1 Hz.
"""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from tests import flight_logs as fl
from tests.cli_run import cli
from windscout.energy.check import NO_CURRENT, prepare
from windscout.energy.fit import fit_profile
from windscout.energy.log import FlightLog, latlon_from_enu, local_enu
from windscout.energy.mavlink import UINT16_MAX, battery_status_volts
from windscout.energy.phases import _times
from windscout.energy.readers import read_logs
from windscout.energy.streams import MIN_BATTERY_HZ, PHASE_TERMS
from windscout.energy.synthetic import BASE_HZ, Recipe, calibration_recipes, fly_recipe

WRITERS = {"m100": (fl.write_m100, ".parquet"), "tlog": (fl.write_tlog, ".tlog"),
           "dataflash": (fl.write_dataflash, ".bin"), "ulog": (fl.write_ulog, ".ulg")}
GIVEN = ("mass_kg", "battery_wh", "reserve_fraction", "cruise_speed_mps", "max_airspeed_mps",
         "tip_speed_mps")
MASS_KG, BATTERY_WH = fl.TRUTH_TERMS["mass_kg"], fl.TRUTH_TERMS["battery_wh"]
TIP_MPS = fl.TRUTH_TERMS["tip_speed_mps"]  # given, as a user gives their rotor's (Ω·R)


@pytest.fixture(scope="module")
def truth():
    return fl.truth_profile()


@pytest.fixture(scope="module")
def flight(truth):
    return fly_recipe(truth, Recipe(), fl.WIND_MPS)


@pytest.fixture(scope="module")
def written(flight, tmp_path_factory):
    folder = tmp_path_factory.mktemp("logs")
    return {name: write(flight, folder / f"flight{ext}", np.random.default_rng(7))
            for name, (write, ext) in WRITERS.items()}


@pytest.fixture(scope="module")
def tables(written):
    out = {}
    for name, path in written.items():
        logs, infos = read_logs([path])
        assert len(logs) == 1 and infos[0].name == name
        out[name] = logs[0]
    return out


def _fit(logs, tip_speed_mps: float | None = TIP_MPS):
    planned, skipped = prepare(logs, need_power=True)
    assert not skipped
    return planned, fit_profile(planned, "fitted", MASS_KG, BATTERY_WH,
                                tip_speed_mps=tip_speed_mps)


def _curve_error(fitted, truth, planned) -> float:
    """Largest relative error of the fitted level-flight power over the airspeeds flown."""
    air = [float(np.hypot(*(f.fp.log.velocity_mps[p.i0:p.i1 + 1, :2].mean(axis=0)
                           - f.wind.vector_mps))) for f in planned for p in f.fp.legs]
    v = np.linspace(min(air), max(air), 50)
    return float(np.max(np.abs(fitted.power_w(v) / truth.power_w(v) - 1.0)))


# -- one table out of every format -----------------------------------------------------------

def test_every_format_gives_one_table_of_the_flight(tables, flight):
    n = {name: log.n for name, log in tables.items()}
    assert len(set(n.values())) == 1, n  # the same position instants in every format
    for name, log in tables.items():
        assert log.format == name and log.meta.vehicle_type == "multirotor"
        assert log.meta.commanded_speed_mps == pytest.approx(flight.recipe.speed_mps)
        truth_w = np.interp(log.time_s, flight.time_s, flight.power_w)
        assert np.median(np.abs(log.power_w - truth_w)) < 6.0, name  # W; noise σ ≈ 6 W
        assert log.energy_wh() == pytest.approx(flight.energy_wh + _ground_wh(flight), rel=2e-3)
        truth_xy = np.column_stack([np.interp(log.time_s, flight.time_s, c)
                                    for c in flight.position_m.T])
        assert np.max(np.abs(log.position_m - truth_xy)) < 0.3, name
        if name == "m100":
            assert log.wind_mps is None and log.airspeed_mps is not None
        else:
            assert np.allclose(log.wind_mps.mean(axis=0), fl.WIND_MPS, atol=0.05), name
            counter = [x for x in log.meta.notes if "energy counter" in x]
            assert counter and log.meta.energy_counter_wh == pytest.approx(
                log.energy_wh(), rel=5e-3), (name, log.meta.notes)
        assert not [x for x in log.meta.notes if "battery messages at" in x], name
    assert tables["ulog"].airborne is not None and tables["dataflash"].airborne is not None
    assert tables["tlog"].airborne is None  # HEARTBEAT at 1 Hz: motors on from the power
    assert any("motors on from the power" in x for x in tables["tlog"].meta.notes)


def _ground_wh(flight) -> float:
    return float(flight.power_w[~flight.armed].sum() / BASE_HZ / 3600.0)


def test_round_trip_same_phases_and_terms_in_every_format(tables, truth):
    """Done when: the same synthetic flight as M100 table, tlog, DataFlash and ULog gives the
    same phase sequence (each boundary within one sample) and fitted terms within 1 %."""
    ref = tables["ulog"]
    fits = {name: _fit([log]) for name, log in tables.items()}
    ref_phases = fits["ulog"][0][0].fp.phases
    for name, (planned, result) in fits.items():
        phases = planned[0].fp.phases
        assert [p.kind for p in phases] == [p.kind for p in ref_phases], name
        for p, q in zip(phases, ref_phases):
            assert abs(p.i0 - q.i0) <= 1 and abs(p.i1 - q.i1) <= 1, (name, p.kind, p.i0, q.i0)
        assert result.unpinned.keys() == fits["ulog"][1].unpinned.keys()
        for term, value in result.profile.terms.items():
            if term in result.unpinned:  # named: one speed's legs do not pin the curve's
                continue                 # terms one by one (the curve is compared below)
            assert value == pytest.approx(fits["ulog"][1].profile.terms[term], rel=0.01,
                                          abs=1e-9), (name, term)
        v = np.linspace(2.0, 12.0, 21)
        assert np.allclose(result.profile.power_w(v),
                           fits["ulog"][1].profile.power_w(v), rtol=0.01), name
    assert ref.n > 0


@pytest.fixture(scope="module")
def calibration(truth, tmp_path_factory):
    """The README's calibration set (five flights, 4-16 m/s, 12 headings each) as ULogs."""
    folder = tmp_path_factory.mktemp("calibration")
    rng = np.random.default_rng(0)
    paths = [fl.write_ulog(fly_recipe(truth, r, fl.WIND_MPS), folder / f"cal{i}.ulg", rng)
             for i, r in enumerate(calibration_recipes())]
    logs, _ = read_logs(paths)
    planned, result = _fit(logs)
    return paths, planned, result


def test_calibration_fit_recovers_every_term(calibration, truth):
    """Done when: every term the profile writes is within 2 % of the values the synthetic
    flights were made with (the rotor's tip speed given, as a user gives it; over 10 noise
    seeds the worst term is 1.8 %, README "What it recovers")."""
    _, planned, result = calibration
    fitted = result.profile
    # the synthetic vertical speed changes in a step: no acceleration to measure, and said
    assert set(result.unpinned) == {"vertical_accel_mps2"}
    assert "cannot tell the vertical acceleration from instant" in \
        result.unpinned["vertical_accel_mps2"]
    rows = {}
    for term, want in fl.TRUTH_TERMS.items():
        if term in GIVEN:
            continue
        rows[term] = fitted.terms[term] / want - 1.0 if want else fitted.terms[term]
    assert set(rows) | set(GIVEN) == set(fitted.terms)  # every term the profile writes
    bad = {k: f"{100 * e:+.2f} %" for k, e in rows.items() if abs(e) > 0.02}
    assert not bad, bad
    assert _curve_error(fitted, truth, planned) < 0.005
    assert fitted.tip_speed_mps == TIP_MPS
    assert fitted.cruise_speed_mps == pytest.approx(np.median([4, 7, 10, 13, 16]))


def test_fit_without_a_tip_speed_names_it(calibration, truth):
    """Electrical power cannot tell the tip speed from the blade share: without one given
    (or a --base), the fit keeps Zeng's and says so; the curve it fits is still the flights'."""
    _, planned, _ = calibration
    result = fit_profile(planned, "fitted", MASS_KG, BATTERY_WH)
    assert set(result.unpinned) == {"tip_speed_mps", "vertical_accel_mps2"}
    assert "--tip-speed" in result.unpinned["tip_speed_mps"]
    assert _curve_error(result.profile, truth, planned) < 0.01


def test_fit_names_the_terms_a_flight_cannot_pin(truth, tmp_path):
    """One flight with no time on the ground with the motors off, one heading change and one
    descent to the ground: the avionics draw, the yaw time and the final approach are
    named, with what was kept."""
    f = fly_recipe(truth, Recipe(ground_s=1.5, headings_deg=(0.0, 0.0, 0.0, 0.0, 0.0),
                                 step_m=0.0), fl.WIND_MPS)
    path = fl.write_dataflash(f, tmp_path / "short.bin", np.random.default_rng(1))
    logs, _ = read_logs([path])
    _, result = _fit(logs, tip_speed_mps=None)
    assert {"avionics_w", "yaw_s_per_90deg", "approach_s", "tip_speed_mps"} <= \
        set(result.unpinned)
    assert "no ground phase" in result.unpinned["avionics_w"]
    out = cli("energy", "fit", str(path), "--out", str(tmp_path / "p.yaml"), "--mass-kg",
              "3.71", "--battery-wh", "99.9")
    assert out.returncode == 0, out.stderr
    assert "not pinned by these logs: avionics_w" in out.stdout


# -- what cannot be used, and what is not a log ----------------------------------------------

def _never_airborne(flight):
    """The flight's record with everything from lift-off to touchdown cut out: armed, the
    motors spooled, and landed again without rising."""
    spool_end = next(t0 for k, t0, _ in flight.phases if k == "takeoff") + \
        flight.motors_s[0]
    touchdown = flight.phases[-1][1] - flight.motors_s[1]
    keep = (flight.time_s < spool_end) | (flight.time_s >= touchdown)
    n = int(keep.sum())
    return replace(flight, time_s=np.arange(n) / BASE_HZ, position_m=np.zeros((n, 3)),
                   velocity_mps=np.zeros((n, 3)), power_w=flight.power_w[keep],
                   yaw_deg=flight.yaw_deg[keep], armed=flight.armed[keep])


@pytest.mark.parametrize("case, reason", [
    ("ulog-no-current", NO_CURRENT), ("dataflash-no-current", NO_CURRENT),
    ("tlog-no-current", NO_CURRENT), ("ulog-no-battery", "no battery"),
    ("tlog-fixed-wing", "not a multirotor (fixed-wing)"),
    ("ulog-fixed-wing", "not a multirotor (fixed-wing)"),
    ("dataflash-plane", "not a multirotor (fixed-wing)"),
    ("tlog-cut-off", "cut off before landing"), ("ulog-never-airborne", "never airborne")])
def test_unusable_logs_are_skipped_with_their_reason(case, reason, flight, tmp_path):
    rng = np.random.default_rng(3)
    path = {
        "ulog-no-current": lambda: fl.write_ulog(flight, tmp_path / "a.ulg", rng,
                                                 current=False),
        "dataflash-no-current": lambda: fl.write_dataflash(flight, tmp_path / "a.bin", rng,
                                                           current=False),
        "tlog-no-current": lambda: fl.write_tlog(flight, tmp_path / "a.tlog", rng,
                                                 current=False),
        "ulog-no-battery": lambda: fl.write_ulog(flight, tmp_path / "a.ulg", rng,
                                                 battery=False),
        "tlog-fixed-wing": lambda: fl.write_tlog(flight, tmp_path / "a.tlog", rng, mav_type=1),
        "ulog-fixed-wing": lambda: fl.write_ulog(flight, tmp_path / "a.ulg", rng,
                                                 vehicle_type=2),
        "dataflash-plane": lambda: fl.write_dataflash(flight, tmp_path / "a.bin", rng,
                                                      firmware="ArduPlane V4.5.7"),
        "tlog-cut-off": lambda: _truncated(fl.write_tlog(flight, tmp_path / "a.tlog", rng)),
        "ulog-never-airborne": lambda: fl.write_ulog(_never_airborne(flight),
                                                     tmp_path / "a.ulg", rng),
    }[case]()
    out = cli("energy", "fit", str(path), "--out", str(tmp_path / "p.yaml"), "--mass-kg",
              "3.71", "--battery-wh", "99.9", "--json", str(tmp_path / "fit.json"))
    assert out.returncode == 2 and "no flight left" in out.stderr, (out.stdout, out.stderr)
    assert reason in out.stdout
    out = cli("energy", "check", str(path), "--vehicle", str(_profile(tmp_path)), "--json",
              str(tmp_path / "check.json"))
    assert out.returncode == 0, out.stderr
    doc = json.loads((tmp_path / "check.json").read_text())
    if "current" in reason or "battery" in reason:
        # check still predicts a flight it cannot measure
        assert len(doc["flights"]) == 1 and not doc["skipped"]
        rec = doc["flights"][0]
        assert rec["measured_wh"] is None and rec["error"] is None
        assert rec["predicted_wh"] > 0 and doc["summary"]["n"] == 0
    else:
        assert not doc["flights"] and reason in doc["skipped"][0]["reason"]


def _truncated(path):
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.6)])
    return path


def _profile(tmp_path):
    from windscout.physics.vehicle import vehicle_to_yaml

    path = tmp_path / "truth.yaml"
    path.write_text(vehicle_to_yaml(fl.truth_profile()))
    return path


@pytest.mark.parametrize("mav_type", [2, 13, 14])  # quad, hexa, octo
def test_quad_hexa_and_octo_frames_are_multirotors(mav_type, flight, tmp_path):
    path = fl.write_tlog(flight, tmp_path / "f.tlog", np.random.default_rng(2),
                         mav_type=mav_type)
    logs, _ = read_logs([path])
    assert logs[0].meta.vehicle_type == "multirotor"
    assert prepare(logs, need_power=True)[1] == []


@pytest.mark.parametrize("suffix, fmt, content", [
    (".ulg", None, b"not a ulog at all" * 20), (".bin", None, b"\x00" * 400),
    (".tlog", None, b"random bytes, no mavlink" * 40), (".ulg", None, b""),
    (".txt", None, b"hello"), (".log", "dataflash", b"FMT,128,89"),
    (".log", "tlog", b"\xff" * 300)])
def test_a_file_that_is_not_a_log_exits_2_with_one_line(suffix, fmt, content, tmp_path):
    path = tmp_path / f"bad{suffix}"
    path.write_bytes(content)
    args = ["energy", "check", str(path), "--vehicle", str(_profile(tmp_path))]
    out = cli(*args, *(["--format", fmt] if fmt else []))
    assert out.returncode == 2, (out.stdout, out.stderr)
    assert len(out.stderr.strip().splitlines()) == 1 and "Traceback" not in out.stderr
    assert str(path) in out.stderr or "--format" in out.stderr


def test_format_option_reads_a_log_whatever_its_name(written, tmp_path):
    renamed = tmp_path / "flight-2026-12-23.log"
    renamed.write_bytes(written["tlog"].read_bytes())
    out = cli("energy", "check", str(renamed), "--vehicle", str(_profile(tmp_path)))
    assert out.returncode == 2 and "--format" in out.stderr
    out = cli("energy", "check", str(renamed), "--format", "tlog", "--vehicle",
              str(_profile(tmp_path)), "--json", str(tmp_path / "c.json"))
    assert out.returncode == 0, out.stderr
    rec = json.loads((tmp_path / "c.json").read_text())["flights"][0]
    assert rec["format"] == "tlog" and abs(rec["error"]) < 0.05


def test_check_predicts_the_flight_it_was_made_with(written, tmp_path):
    """Every format checked against the profile the flight was flown with: the measured and
    predicted energies agree (the model is what flew it)."""
    out = cli("energy", "check", *[str(p) for p in written.values()], "--vehicle",
              str(_profile(tmp_path)), "--json", str(tmp_path / "c.json"))
    assert out.returncode == 0, out.stderr
    doc = json.loads((tmp_path / "c.json").read_text())
    assert len(doc["flights"]) == 4 and not doc["skipped"]
    for rec in doc["flights"]:
        assert abs(rec["error"]) < 0.01, rec
        assert rec["wind_source"] == ("airspeed" if rec["format"] == "m100" else "log")
    assert doc["summary"]["within_5pct"] == 1.0


# -- battery rate ----------------------------------------------------------------------------

def test_battery_rate_floor(truth, tmp_path):
    """The calibration set as tlogs with BATTERY_STATUS at 1 Hz, as a ground station hears it:
    every term of every phase whose floor (MIN_BATTERY_HZ) it meets is still within 2 %, and
    the reader says which phases it is too slow for."""
    rate = 1.0
    rng = np.random.default_rng(0)
    paths = [fl.write_tlog(fly_recipe(truth, r, fl.WIND_MPS), tmp_path / f"c{i}.tlog", rng,
                           rates={"battery": rate})
             for i, r in enumerate(calibration_recipes())]
    logs, _ = read_logs(paths)
    slow = [k for k, need in MIN_BATTERY_HZ.items() if rate < need]
    assert set(slow) == {"takeoff", "landing", "ground", "leg"}
    for log in logs:
        assert log.meta.battery_rate_hz == pytest.approx(rate, rel=0.01)
        notes = [x for x in log.meta.notes if "battery messages at" in x]
        assert bool(notes) == bool(slow) and all(k in notes[0] for k in slow)
    _, result = _fit(logs)
    for phase, terms in PHASE_TERMS.items():
        if rate < MIN_BATTERY_HZ[phase]:
            continue
        for term in terms:
            err = result.profile.terms[term] / fl.TRUTH_TERMS[term] - 1.0
            assert abs(err) <= 0.02, (phase, term, f"{100 * err:+.2f} %")


# -- the rules stated once -------------------------------------------------------------------

@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(1, 65534), min_size=1, max_size=10),
       st.lists(st.integers(1, 65535), max_size=4))
def test_battery_status_voltage_follows_the_cell_rule(cells, ext):
    """MAVLink BATTERY_STATUS: the cells that are not UINT16_MAX (and the extension cells
    that are not 0) add up to the pack's voltage."""
    voltages = cells + [UINT16_MAX] * (10 - len(cells))
    extension = ext + [0] * (4 - len(ext))
    assert battery_status_volts(voltages, extension) == pytest.approx(
        (sum(cells) + sum(ext)) / 1000.0)
    assert np.isnan(battery_status_volts([UINT16_MAX] * 10, [0] * 4))


@settings(max_examples=60, deadline=None)
@given(st.floats(-80, 80), st.floats(-180, 180), st.floats(-3000, 3000),
       st.floats(-3000, 3000))
def test_latlon_from_enu_inverts_local_enu(lat0, lon0, east, north):
    lat, lon = latlon_from_enu(np.array([east]), np.array([north]), lat0, lon0)
    e, n = local_enu(lat, lon, lat0, lon0)
    assert e[0] == pytest.approx(east, abs=1e-6) and n[0] == pytest.approx(north, abs=1e-6)


def test_a_missing_power_sample_spoils_only_the_phases_around_it():
    """Phase energies integrate between sub-sample times; a NaN power sample makes the
    energy of what spans it NaN, as the trapezoid over its samples would, and no other."""
    n = 11
    power = np.full(n, 3600.0)
    power[5] = np.nan
    log = FlightLog(source="x", flight="1", format="m100", time_s=np.arange(n, dtype=float),
                    position_m=np.zeros((n, 3)), velocity_mps=np.zeros((n, 3)), power_w=power)
    assert log.energy_between_wh(0.0, 3.0) == pytest.approx(log.energy_wh(0, 3)) == 3.0
    assert log.energy_between_wh(0.5, 2.5) == pytest.approx(2.0)
    assert log.energy_between_wh(6.0, 10.0) == pytest.approx(4.0)  # after it: measured
    assert np.isnan(log.energy_between_wh(3.0, 7.0))
    assert np.isnan(log.energy_between_wh(4.5, 4.9))  # inside the step it spoils


def test_an_empty_stop_beside_take_off_or_landing_takes_no_time():
    """A leg that starts at take-off's last sample (drifting sideways through the first
    metre): the stop between them is empty in samples and in time, so the phases still add
    up to the flight (the stop is dropped)."""
    bounds = [("ground", 0, 5, 0.0, 9.5), ("takeoff", 5, 10, 9.5, 9.8),
              ("stop", 10, 10, None, None), ("leg", 10, 40, 10.05, 20.0),
              ("stop", 40, 50, None, None), ("leg", 50, 60, 25.0, 28.5),
              ("stop", 60, 60, None, None), ("landing", 60, 70, 29.0, 31.0)]
    times = _times(bounds)
    assert [t[3] for t in times[1:]] == [t[4] for t in times[:-1]]  # each starts where the
    assert times[2][3] == times[2][4] == 9.8 and times[3][3] == 9.8  # last ended
    assert times[6][3] == times[6][4] == 29.0 and times[5][4] == 29.0
