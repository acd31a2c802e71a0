"""The Gymnasium layer: a thin environment over the world model (docs/model.md §4)."""

from windscout.env.survey import TERMINATIONS, SurveyEnv

__all__ = ["SurveyEnv", "TERMINATIONS"]
