"""Planners over the world's tables: each takes `WorldTables` and returns a `Rollout`."""
