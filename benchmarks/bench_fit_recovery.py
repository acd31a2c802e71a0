"""How well `energy fit` recovers a vehicle: every term against the values it was flown with.

    python benchmarks/bench_fit_recovery.py [--seeds 10] [--json]

The README's calibration set (`energy.synthetic.calibration_recipes`: five flights, 4-16 m/s,
flown with the test vehicle of `tests/flight_logs.py`) is written as PX4 ULogs with the
synthetic noise, once per noise seed, and fitted with `energy fit`'s code at the vehicle's tip
speed. Printed: per term the worst relative error over the seeds (absolute where the truth
is 0), the worst term per seed, and whether every term stays within 2 % (issue 22's line;
`tests/test_energy_logs.py` checks seed 0). With --json the last line is the same as JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = os.path.join(os.path.dirname(__file__), "..")
sys.path.insert(0, os.path.join(ROOT, "src"))
sys.path.insert(0, ROOT)

import numpy as np  # noqa: E402
from tests import flight_logs as fl  # noqa: E402

from windscout.energy.check import prepare  # noqa: E402
from windscout.energy.fit import fit_profile  # noqa: E402
from windscout.energy.readers import read_logs  # noqa: E402
from windscout.energy.synthetic import calibration_recipes, fly_recipe  # noqa: E402

TOLERANCE = 0.02
# given to the fit, not fitted (the test's GIVEN)
GIVEN = ("mass_kg", "battery_wh", "reserve_fraction", "cruise_speed_mps", "max_airspeed_mps",
         "tip_speed_mps")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if args.seeds < 1:
        sys.exit("error: --seeds must be at least 1")
    t0 = time.perf_counter()
    truth = fl.truth_profile()
    flights = [fly_recipe(truth, r, fl.WIND_MPS) for r in calibration_recipes()]
    worst: dict[str, float] = {}
    per_seed = []
    with tempfile.TemporaryDirectory() as tmp:
        for seed in range(args.seeds):
            rng = np.random.default_rng(seed)
            paths = [fl.write_ulog(f, Path(tmp) / f"s{seed}-{i}.ulg", rng)
                     for i, f in enumerate(flights)]
            logs, _ = read_logs(paths)
            planned, _ = prepare(logs, need_power=True)
            fitted = fit_profile(planned, "fitted", fl.TRUTH_TERMS["mass_kg"],
                                 fl.TRUTH_TERMS["battery_wh"],
                                 tip_speed_mps=fl.TRUTH_TERMS["tip_speed_mps"]).profile
            errors = {k: abs(fitted.terms[k] / v - 1.0) if v else abs(fitted.terms[k])
                      for k, v in fl.TRUTH_TERMS.items() if k not in GIVEN}
            term = max(errors, key=errors.get)
            per_seed.append({"seed": seed, "worst_term": term, "error": errors[term]})
            for k, e in errors.items():
                worst[k] = max(worst.get(k, 0.0), e)
            print(f"  seed {seed}: worst {term} {100 * errors[term]:.2f} %", file=sys.stderr)
    print(f"{'term':24s} {'worst %':>8s}")
    for k, e in sorted(worst.items(), key=lambda x: -x[1]):
        print(f"{k:24s} {100 * e:8.2f}")
    held = max(worst.values()) <= TOLERANCE
    print(f"every term within {100 * TOLERANCE:g} % on every seed: {'yes' if held else 'no'} "
          f"(worst {100 * max(worst.values()):.2f} %, {args.seeds} seeds, "
          f"{time.perf_counter() - t0:.0f} s)")
    if args.json:
        print(json.dumps({"seeds": args.seeds, "tolerance": TOLERANCE, "worst": worst,
                          "per_seed": per_seed, "held": held,
                          "wall_s": time.perf_counter() - t0}))


if __name__ == "__main__":
    main()
