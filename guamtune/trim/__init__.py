"""Trim of the over-actuated vehicle, linearisation about a trim, and the LPV model built from both."""

from guamtune.trim.equilibrium import TrimResult, TrimSchedule, trim

__all__ = ["TrimResult", "TrimSchedule", "trim"]
