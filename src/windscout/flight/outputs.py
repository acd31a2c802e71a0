"""The files a `windscout fly` run writes into its folder, by name: `flight.run` writes them
and `fly --help` names them without loading the flight code (the standard library only).
"""

LOG_FILE = "flight.parquet"  # an agent run: one row per step
SUMMARY_FILE = "fly.json"  # every run: its flights' figures
MISSION_LOG_FILE = "mission-legs.parquet"  # a mission run: one row per leg
