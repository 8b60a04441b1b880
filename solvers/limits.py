"""Joint limits as the solver applies them: which joints block and which wrap.

A limited hinge whose range is wider than one turn (``upper - lower > 2 pi``: a UR5e's +-2 pi)
reaches every angle of its circle at least once inside its range. The
solver treats such a joint modulo 2 pi: a step that would carry it past a bound continues at the
same angle one turn back (``q -/+ 2 pi k``, the fewest turns that land inside the range; the
forward kinematics are the same), so it is never clipped, locked or reported at a limit, and the
returned q is within its limits. Every other limited joint *blocks*: a step past its bound is
clipped onto it and the active set locks it there (:func:`jacobian_ik.solvers.limited_direction`).
Unlimited hinges are not touched (never blocked, returned unwrapped as the paper's free joints).
The rule applies to arms loaded from files (:attr:`~jacobian_ik.models.RobotSpec.wraps`); the
paper's robots keep blocking limits, as the paper (the PUMA's +-266 deg wrist would wrap).
Both engines use these masks and :func:`into_limits`; the kernel repeats its arithmetic.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..models import Robot
from ..models.checks import check_bool

__all__ = ["TWO_PI", "Limits", "blocking", "into_limits", "wrapping"]

#: One turn [rad].
TWO_PI = 2.0 * np.pi


@dataclass(frozen=True)
class Limits:
    """How a solve treats the joint limits, validated when made.

    Attributes:
        enforce: After every update clip the blocking joints into their range (projection onto
            the box), lock a joint at a bound that the direction pushes further out, and wrap
            the hinges wider than a turn (:func:`into_limits`); ``q0`` must then lie within the
            limits. False: the limits are ignored.
    """

    enforce: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "enforce", check_bool("joint_limits", self.enforce))

    def apply(self, robot: Robot) -> bool:
        """True where the limits are enforced on ``robot``: asked for, and it has some."""
        return self.enforce and bool(robot.limited.any())


def wrapping(robot: Robot) -> np.ndarray:
    """``(n,)`` True for the limited hinges whose range is wider than one turn, on a robot whose
    spec says its joints wrap (:attr:`RobotSpec.wraps`: an arm from a file; the paper's robots
    keep the paper's blocking limits)."""
    if not robot.spec.wraps:
        return np.zeros(robot.n, dtype=bool)
    return robot.revolute & robot.limited & (robot.upper - robot.lower > TWO_PI)


def blocking(robot: Robot) -> np.ndarray:
    """``(n,)`` True for the limited joints that block (every limited joint that does not wrap)."""
    return robot.limited & ~wrapping(robot)


def into_limits(robot: Robot, q: np.ndarray) -> np.ndarray:
    """``q (..., n)`` with each blocking joint clipped into its range and each wrapping joint
    outside its range moved by the fewest whole turns that bring it inside."""
    wrap = wrapping(robot)
    out = np.where(blocking(robot), np.clip(q, robot.lower, robot.upper), q)
    if not wrap.any():
        return out
    above = np.ceil((out - robot.upper) / TWO_PI)
    below = np.ceil((robot.lower - out) / TWO_PI)
    turns = np.where(out > robot.upper, -above, np.where(out < robot.lower, below, 0.0))
    wrapped = np.clip(out + turns * TWO_PI, robot.lower, robot.upper)  # (rounding at a bound)
    return np.where(wrap, wrapped, out)
