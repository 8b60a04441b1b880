"""PUMA 560 positional arm: MJCF and analytic kinematics (eq 20)."""

from .kinematics import SPEC, Puma

__all__ = ["SPEC", "Puma"]
