"""Errors of the planners package (kept free of the rest of shapeverify on purpose)."""


class PlannerError(ValueError):
    """A bad instance or a planner failure; the message says what and how to fix it."""
