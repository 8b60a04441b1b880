"""SCARA robot: MJCF and analytic kinematics (eq 19)."""

from .kinematics import SPEC, TASKS, Scara, scara_spec

__all__ = ["SPEC", "TASKS", "Scara", "scara_spec"]
