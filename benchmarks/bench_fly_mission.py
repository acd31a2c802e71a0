"""Planned against flown: whole missions of `windscout plan` flown on the 6-DoF rotorpy vehicle.

    python benchmarks/bench_fly_mission.py [--winds 5@270,8@0] [--fields example,random-0]
                                           [--vehicle rotorpy-paper-quad] [--out DIR] [--json]

For each field (the shipped example field; bench_mission's random field 0 of seed 0,
`random_fields.py`) and wind: `windscout plan FIELD --wind W --vehicle V --out DIR`, then
`windscout fly mission DIR --field FIELD --wind W --backend rotorpy --vehicle V` flying every
sortie whole (every leg, take-off to landing), both through `windscout.cli.main` in this
process. Printed per sortie: predicted Wh (`score`'s, what the plan split on), flown Wh
(rotorpy's electrical energy), their ratio, and the energy left on landing beside the
reserve; the targets of the energy issue beside them: flown / predicted within 0.95-1.05 for
every sortie, and every sortie landing with at least its reserve minus 2 % of the battery.
Per phase (climb, survey, transit, descend) the ratio over all sorties. The simulation runs at
about 7x real time: a whole run is tens of minutes. With --json the last line is JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "src"))
sys.path.insert(0, os.path.dirname(__file__))

from bench_mission import example_fields, windscout  # noqa: E402
from random_fields import write_random_fields  # noqa: E402

RATIO = (0.95, 1.05)
RESERVE_SLACK = 0.02  # of the battery


def fields(names: list[str], work: Path) -> dict[str, Path]:
    out = {}
    for name in names:
        if name == "example":
            out[name] = example_fields()[0]
        elif name.startswith("random-"):
            i = int(name.split("-")[1])
            out[name] = write_random_fields(work / "fields", i + 1)[i]
        else:
            raise SystemExit(f"error: --fields {name!r}: example or random-N")
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--winds", default="5@270,8@0")
    parser.add_argument("--fields", default="example,random-0")
    parser.add_argument("--vehicle", default="rotorpy-paper-quad")
    parser.add_argument("--out", type=Path, default=None, help="keep the runs here")
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    work = args.out or Path(tempfile.mkdtemp(prefix="bench-fly-mission-"))
    work.mkdir(parents=True, exist_ok=True)
    rows, phases = [], {}
    for name, field in fields(args.fields.split(","), work).items():
        for wind in args.winds.split(","):
            tag = f"{name}-{wind.replace('@', 'at')}"
            plan_dir, fly_dir = work / f"plan-{tag}", work / f"fly-{tag}"
            t0 = time.perf_counter()
            windscout("plan", str(field), "--wind", wind, "--vehicle", args.vehicle,
                      "--out", str(plan_dir))
            windscout("fly", "mission", str(plan_dir), "--field", str(field), "--wind", wind,
                      "--backend", "rotorpy", "--vehicle", args.vehicle, "--out", str(fly_dir))
            wall = time.perf_counter() - t0
            doc = json.loads((fly_dir / "fly.json").read_text())
            battery, reserve = doc["battery_wh"], doc["reserve_wh"]
            for s in doc["sorties"]:
                left = battery - s["flown_wh"]
                rows.append({"field": name, "wind": wind, "sortie": s["sortie"],
                             "legs": s["legs_total"], "predicted_wh": s["predicted_wh"],
                             "flown_wh": s["flown_wh"], "ratio": s["flown_over_predicted"],
                             "left_wh": left, "reserve_wh": reserve,
                             "ratio_ok": RATIO[0] <= s["flown_over_predicted"] <= RATIO[1],
                             "reserve_ok": left >= reserve - RESERVE_SLACK * battery,
                             "wall_s": wall})
                for k in s["phases"]:
                    acc = phases.setdefault(k["kind"], [0.0, 0.0])
                    acc[0] += k["predicted_wh"]
                    acc[1] += k["flown_wh"]
            print(f"{name} {wind}: {len(doc['sorties'])} sorties flown in {wall:.0f} s",
                  flush=True)
    print(f"\n{'field':10s} {'wind':6s} {'sortie':>6s} {'legs':>5s} {'predicted Wh':>13s} "
          f"{'flown Wh':>9s} {'ratio':>6s} {'left Wh':>8s} {'reserve Wh':>10s}  ok")
    for r in rows:
        ok = "yes" if r["ratio_ok"] and r["reserve_ok"] else "NO"
        print(f"{r['field']:10s} {r['wind']:6s} {r['sortie']:6d} {r['legs']:5d} "
              f"{r['predicted_wh']:13.2f} {r['flown_wh']:9.2f} {r['ratio']:6.3f} "
              f"{r['left_wh']:8.2f} {r['reserve_wh']:10.2f}  {ok}")
    print(f"\ntargets: flown/predicted within {RATIO[0]:g}-{RATIO[1]:g} for every sortie: "
          f"{sum(r['ratio_ok'] for r in rows)} of {len(rows)}; landing with at least the "
          f"reserve minus {100 * RESERVE_SLACK:g} % of the battery: "
          f"{sum(r['reserve_ok'] for r in rows)} of {len(rows)}")
    print("per phase (all sorties): " + ", ".join(
        f"{k} {got / pred:.3f} ({pred:.1f} Wh)" for k, (pred, got) in phases.items()))
    if args.json:
        print(json.dumps({"rows": rows, "phases": {k: {"predicted_wh": p, "flown_wh": g}
                                                    for k, (p, g) in phases.items()},
                          "targets": {"ratio": RATIO, "reserve_slack": RESERVE_SLACK}}))


if __name__ == "__main__":
    main()
