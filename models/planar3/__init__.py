"""3-link planar arm ("3D planar pendulum" of the paper): MJCF and analytic kinematics."""

from .kinematics import SPEC

__all__ = ["SPEC"]
