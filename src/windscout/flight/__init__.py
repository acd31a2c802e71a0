"""Fly the plan: the paper's three-process pipeline (planner, flight, vision) over swappable
flight backends (grid simulator, rotorpy 6-DoF quadrotor, AirSim/Colosseum)."""
