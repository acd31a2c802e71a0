"""The baselines' names and the sweep's axes: `planners.baselines` and `planners.coverage`
check them, the command line lists them in `--help` without loading the planners (the
standard library only, on purpose).
"""

PLANNERS = ("sweep", "lawnmower", "greedy")  # the baselines, `planners.baselines`
AXES = ("x", "y")  # the sweep's lines along x or along y
AXIS_CHOICES = (*AXES, "best")  # best: the axis the energy model says is cheaper
