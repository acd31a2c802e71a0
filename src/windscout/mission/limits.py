"""What a mission's inputs may be, as plain values: `plan`, `score` and `fly` state them in
their `--help` without loading the planner (the standard library only, on purpose).
"""

MAX_WIND_MPS = 40.0  # the strongest forecast wind, margin included, that a mission takes (m/s)
PLANNERS = ("best-sweep", "agent")  # plan --planner
LANE_MODES = ("auto", "single")  # plan --lanes: cells at their own headings, or one heading
