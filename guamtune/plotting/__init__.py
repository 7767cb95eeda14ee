"""Figures (matplotlib, headless): trim schedules, eigenvalues, closed-loop histories, Pareto fronts."""
