"""The energy model against real flights: two-fold cross-validation on the M100 data set.

    python benchmarks/bench_energy.py [--log PATH ...] [--base PROFILE] [--json]

PATH is the M100 data (default ../shared/data/m100/flights-even.parquet beside the checkout;
any of its forms, several paths read together).
The flights are split in two folds by number — A: flight ≡ 0 (mod 4), B: ≡ 2 (mod 4) — the
vehicle model is fitted on every usable flight of one fold (`windscout.energy.fit`, the code
`windscout energy fit` runs) and checked on the complete R1 flights of the other
(`windscout.energy.check`, `windscout energy check`'s code), and the other way round. A
complete R1 flight is route R1, airborne, and ends on the ground with the motors stopped
(`energy.check.complete_r1`; the data set's INS heights drift by up to 12 m over a record, so
the height at the end says little: the split's landing says it landed). Printed: per fold
and pooled, the bias (mean of (predicted − measured) / measured), its RMS, the share within
±5 %, and per phase the bias of the sums, the RMS error (Wh) and R²; beside them the shipped
dji-m100 profile (fitted on both folds) checked on the same flights, and the issue's targets
(|bias| ≤ 2 %, ≥ 88 % within ±5 %). With --json the last line is the same as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))

from windscout.energy.check import (  # noqa: E402
    check_flight,
    complete_r1,
    phase_table,
    prepare,
    summary,
)
from windscout.energy.fit import fit_profile  # noqa: E402
from windscout.energy.m100 import BATTERY_WH, MASS_KG  # noqa: E402
from windscout.energy.readers import read_logs  # noqa: E402
from windscout.physics.vehicle import load_vehicle  # noqa: E402

DEFAULT_LOG = Path(__file__).resolve().parents[2] / "shared" / "data" / "m100" / \
    "flights-even.parquet"
TARGET_BIAS = 0.02
TARGET_WITHIN = 0.88


def fold(flight: str) -> str:
    return "A" if int(flight) % 4 == 0 else "B"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--log", type=Path, nargs="+", default=[DEFAULT_LOG])
    parser.add_argument("--base", default=None,
                        help="a profile whose terms a fold's flights cannot pin are kept "
                             "(none by default: the whole data set pins every term)")
    parser.add_argument("--tip-speed", type=float, default=None,
                        help="the rotor tip speed in hover (m/s) the folds are fitted at "
                             "(default: --base's, else the shipped dji-m100's)")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    for path in args.log:
        if not path.exists():
            sys.exit(f"error: {path}: no such file; give --log PATH of the M100 data")
    base = load_vehicle(args.base) if args.base else None
    tip = args.tip_speed if args.tip_speed is not None else \
        (base or load_vehicle("dji-m100")).tip_speed_mps
    t0 = time.perf_counter()
    logs, _ = read_logs(args.log)
    planned, skipped = prepare(logs)
    read_s = time.perf_counter() - t0
    folds = {k: [f for f in planned if fold(f.fp.log.flight) == k] for k in "AB"}
    rows, checked_all = [], []
    t1 = time.perf_counter()
    for train, test in (("A", "B"), ("B", "A")):
        profile = fit_profile(folds[train], f"fold-{train}", MASS_KG, BATTERY_WH, base=base,
                              cruise_speed_mps=12.0, tip_speed_mps=tip).profile
        checked = [c for c in (check_flight(profile, f) for f in folds[test]) if complete_r1(c)]
        checked_all.extend(checked)
        rows.append({"fit_on": train, "checked_on": test, **summary(checked),
                     "phases": phase_table(checked)})
    fit_s = time.perf_counter() - t1
    pooled = {"fit_on": "A|B", "checked_on": "B|A", **summary(checked_all),
              "phases": phase_table(checked_all)}
    shipped = load_vehicle("dji-m100")
    in_sample = [c for c in (check_flight(shipped, f) for f in planned) if complete_r1(c)]
    ship = {"fit_on": "A+B (shipped dji-m100)", "checked_on": "A+B", **summary(in_sample),
            "phases": phase_table(in_sample)}
    print(f"M100 flights: {len(logs)} read, {len(planned)} split, {len(skipped)} skipped; "
          f"complete R1 flights A {sum(1 for f in folds['A'] if f.fp.log.meta.route == 'R1')}"
          f", B {sum(1 for f in folds['B'] if f.fp.log.meta.route == 'R1')}; read {read_s:.1f} "
          f"s, two fits and checks {fit_s:.1f} s")
    print(f"{'fit on':24s} {'checked on':10s} {'n':>4s} {'bias %':>8s} {'RMS %':>7s} "
          f"{'within 5 %':>10s}")
    for r in [*rows, pooled, ship]:
        print(f"{r['fit_on']:24s} {r['checked_on']:10s} {r['n']:4d} {100 * r['bias']:+8.2f} "
              f"{100 * r['rms']:7.2f} {100 * r['within_5pct']:9.1f}%")
    met = abs(pooled["bias"]) <= TARGET_BIAS and pooled["within_5pct"] >= TARGET_WITHIN
    print(f"target (pooled): |bias| <= {100 * TARGET_BIAS:.0f} %, >= {100 * TARGET_WITHIN:.0f} %"
          f" within ±5 % -> {'met' if met else 'NOT met'}")
    print("\nper phase, pooled cross-validation:")
    print(f"{'phase':8s} {'n':>5s} {'measured Wh':>12s} {'predicted Wh':>13s} {'bias %':>8s} "
          f"{'RMS Wh':>8s} {'R²':>7s}")
    for p in pooled["phases"]:
        r2 = "—" if p["r2"] is None else f"{p['r2']:.3f}"
        print(f"{p['phase']:8s} {p['n']:5d} {p['measured_wh']:12.1f} {p['predicted_wh']:13.1f} "
              f"{100 * p['bias']:+8.2f} {p['rms_wh']:8.3f} {r2:>7s}")
    if args.json:
        print(json.dumps({"folds": rows, "pooled": pooled, "shipped": ship,
                          "targets": {"bias": TARGET_BIAS, "within_5pct": TARGET_WITHIN},
                          "read_s": read_s, "fit_check_s": fit_s}))


if __name__ == "__main__":
    main()
