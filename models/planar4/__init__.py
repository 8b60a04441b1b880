"""4-link planar arm ("4D planar pendulum" of the paper): MJCF and analytic kinematics."""

from .kinematics import SPEC, Planar4

__all__ = ["SPEC", "Planar4"]
