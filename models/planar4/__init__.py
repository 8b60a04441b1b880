"""4-link planar arm ("4D planar pendulum" of the paper): MJCF and analytic kinematics."""

from .kinematics import SPEC

__all__ = ["SPEC"]
