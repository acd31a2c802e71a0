"""§2's drag data, the report's first section (no experiment: the shipped table itself):
Table 1 (c_d per heading angle and airspeed) as a Markdown table, DragTheta as a figure
(drag_theta), and the row 2:drag-angles.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from windscout.experiments.analyses.publish import md_table, publish
from windscout.experiments.claims import row
from windscout.experiments.figures import pyplot
from windscout.experiments.report import Section
from windscout.experiments.stats import Interval


def drag_section(out: Path) -> Section:
    """The paper's drag data: Table 1 (c_d per heading angle and airspeed) and DragTheta
    (drag against the angle between flight and wind, one line per airspeed), from
    `physics.drag.DragTable.paper()` — the data every move's cost is computed from."""
    from windscout.physics.drag import DragTable

    table = DragTable.paper()
    sec = Section("§2 The drag data (Table 1 and DragTheta)",
                  "The drag coefficient of the paper's drone per angle between its flight and "
                  "the wind (0° tailwind, 180° headwind) and airspeed: the database of every "
                  "move's energy cost.")
    header = ["θ °", *[f"{v:g} m/s" for v in table.airspeeds_mps]]
    rows = [[f"{a:g}", *[f"{c:.3f}" for c in table.cd[i]]]
            for i, a in enumerate(table.angles_deg)]
    sec.tables.append(md_table(header, rows))
    plt = pyplot()  # matplotlib, loaded when a figure is drawn
    fig, ax = plt.subplots(figsize=(6.5, 3.8), constrained_layout=True)
    angles = np.append(table.angles_deg, 360.0)
    for j, v in enumerate(table.airspeeds_mps):
        ax.plot(angles, np.append(table.cd[:, j], table.cd[0, j]), marker="o", ms=3,
                label=f"{v:g} m/s")
    ax.set_xlabel("θ, angle between flight direction and wind (°)")
    ax.set_ylabel("drag coefficient c_d")
    ax.set_xticks(np.arange(0, 361, 45))
    ax.legend(fontsize=7, title="airspeed", ncol=2)
    publish(sec, fig, out, "drag_theta", (
        "Paper (DragTheta): drag coefficient against heading relative to the wind, one line "
        "per relative velocity. Ours: the same drawn from the shipped table "
        "(src/windscout/data/drag_coefficients.csv)."))
    sec.claims.append(row(
        "2:drag-angles", "2-drag-table", "the drag coefficient is tabulated at 8 heading "
        "angles", Interval.point(len(table.angles_deg)), unit="angles", digits=0,
        detail=f"{len(table.airspeeds_mps)} airspeeds"))
    return sec
