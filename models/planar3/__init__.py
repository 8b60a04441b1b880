"""3-link planar arm ("3D planar pendulum" of the paper): MJCF and analytic kinematics."""

from .kinematics import SPEC, Planar3

__all__ = ["SPEC", "Planar3"]
