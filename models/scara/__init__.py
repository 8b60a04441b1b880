"""SCARA robot: MJCF and analytic kinematics (eq 19)."""

from .kinematics import SPEC, TASKS, Scara

__all__ = ["SPEC", "TASKS", "Scara"]
