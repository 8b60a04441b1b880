"""The robot interface shared by the analytic and the MuJoCo backend."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from .checks import MAX_ABS, real_array, real_values
from .errors import InvalidInputError
from .robot_spec import RobotSpec, TaskRow

__all__ = ["MAX_ABS", "Robot", "RobotSpec", "TaskRow", "rotation_error"]


def rotation_error(q_goal: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Rotation vector ``(..., 3)`` of ``R(q_goal) R(q)^T`` for unit quaternions (w, x, y, z):
    the axis times the angle in [0, pi] (the shorter way round).

    The sign of either quaternion does not change the result, bit for bit: the relative
    quaternion ``(w, v)`` is taken with ``w >= 0``, and at exactly 180 degrees (``w == 0``, where
    both axes ``+v`` and ``-v`` are valid answers) with the first nonzero entry of ``v``
    positive."""
    w1, v1 = q_goal[..., :1], q_goal[..., 1:]
    w2, v2 = q[..., :1], -q[..., 1:]  # the conjugate of q
    w = w1 * w2 - np.sum(v1 * v2, axis=-1, keepdims=True)
    v = w1 * v2 + w2 * v1 + np.cross(v1, v2)
    first = np.take_along_axis(v, np.argmax(v != 0, axis=-1)[..., None], axis=-1)
    v = np.where((w < 0) | ((w == 0) & (first < 0)), -v, v)
    w = np.abs(w)
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, w)
    scale = np.where(s > 1e-12, angle / np.maximum(s, 1e-300), 2.0 / np.maximum(w, 1e-300))
    return scale * v


class Robot(ABC):
    """Forward kinematics k(q) and Jacobian J(q) = dk/dq of one manipulator.

    Every method is batch-first: ``q`` of shape ``(..., n)`` gives ``fk`` of shape ``(..., m)``
    and ``jacobian`` of shape ``(..., m, n)``; a single configuration is the case with no
    leading axes.

    Angular task coordinates (the planar4's Theta and the SCARA's phi) are returned unwrapped,
    as the raw joint sums of eqs 18-19, so task errors ``x_f - k(q)`` are raw differences as in
    the paper; nothing in this package wraps them.
    """

    backend: str = ""

    def __init__(self, spec: RobotSpec) -> None:
        self.spec = spec
        self.name = spec.name
        self.n = spec.n
        self.m = spec.m
        self.task_names: tuple[str, ...] = tuple(row.name for row in spec.task)
        self.joint_types = spec.joint_types
        self.lower = np.array(spec.lower, dtype=float)
        self.upper = np.array(spec.upper, dtype=float)
        self.limited = np.array(spec.limited, dtype=bool)
        self.home = np.array(spec.home, dtype=float)
        self.revolute = np.array([t == "revolute" for t in spec.joint_types])
        self.angular_task = np.array([row.kind == "rot" for row in spec.task])
        #: A full-pose task: ``fk`` and goals are position + unit quaternion (w, x, y, z),
        #: ``goal_dim`` = 7 entries, while the task error and the Jacobian have m = 6 rows.
        self.pose = any(row.kind == "rotvec" for row in spec.task)
        self.goal_dim = self.m + 1 if self.pose else self.m
        for arr in (self.lower, self.upper, self.limited, self.home, self.revolute):
            arr.setflags(write=False)

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.name!r}, n={self.n}, m={self.m})"

    def check_q(self, q: ArrayLike, name: str = "q") -> np.ndarray:
        """``q`` as a float array of shape ``(..., n)``: real, finite, within ``+-MAX_ABS``.

        Raises:
            InvalidInputError: wrong shape, non-real entries (complex, bool, str), NaN/inf, or
                beyond :data:`~.checks.MAX_ABS`.
        """
        arr = real_values(q, name)
        if arr.ndim == 0 or arr.shape[-1] != self.n:
            raise InvalidInputError(
                f"`{name}` must have shape (..., {self.n}) for {self.name!r}, got {arr.shape}"
            )
        return real_array(arr, name)

    def check_x(self, x: ArrayLike, name: str = "goal") -> np.ndarray:
        """``x`` as a float array of shape ``(..., goal_dim)``, checked as :meth:`check_q`; a
        pose goal's quaternion must be of unit length (within 1e-6) and is normalised."""
        arr = real_values(x, name)
        if arr.ndim == 0 or arr.shape[-1] != self.goal_dim:
            what = "x, y, z, qw, qx, qy, qz" if self.pose else ", ".join(self.task_names)
            raise InvalidInputError(
                f"`{name}` must have shape (..., {self.goal_dim}) for {self.name!r} "
                f"(task {what}), got {arr.shape}"
            )
        arr = real_array(arr, name)
        if self.pose:
            norm = np.linalg.norm(arr[..., 3:], axis=-1, keepdims=True)
            if np.any(np.abs(norm - 1.0) > 1e-6):
                raise InvalidInputError(
                    f"`{name}`: the quaternion (w, x, y, z) after the position must have unit "
                    f"length, got lengths within [{norm.min():.6g}, {norm.max():.6g}]"
                )
            arr = np.concatenate([arr[..., :3], arr[..., 3:] / norm], axis=-1)
        return arr

    def task_error(self, x: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """The task error ``e (..., m)`` from the task value ``x`` to ``goal`` (both
        ``(..., goal_dim)``, broadcast): ``goal - x`` (raw differences, as the paper), or for a
        pose the position difference and the rotation vector (log map) of ``R_goal R^T``, the
        world-frame rotation that takes the site's orientation to the goal's."""
        if not self.pose:
            return goal - x
        return np.concatenate(
            [goal[..., :3] - x[..., :3], rotation_error(goal[..., 3:], x[..., 3:])], axis=-1
        )

    def within_limits(self, q: ArrayLike, atol: float = 0.0) -> np.ndarray:
        """True where every limited joint of ``q`` lies in ``[lower, upper]`` (shape ``(...)``)."""
        q = self.check_q(q)
        inside = (q >= self.lower - atol) & (q <= self.upper + atol)
        return np.all(inside | ~self.limited, axis=-1)

    def clip(self, q: np.ndarray) -> np.ndarray:
        """Clip the limited joints of ``q`` into their range (unlimited joints untouched)."""
        return np.where(self.limited, np.clip(q, self.lower, self.upper), q)

    def random_q(self, rng: np.random.Generator, size: int | tuple[int, ...] = ()) -> np.ndarray:
        """Configurations drawn uniformly in ``[lower, upper]``, shape ``(*size, n)``."""
        shape = (size,) if isinstance(size, int) else tuple(size)
        return rng.uniform(self.lower, self.upper, size=(*shape, self.n))

    def fk(self, q: ArrayLike) -> np.ndarray:
        """Forward kinematics k(q), shape ``(..., goal_dim)`` [m, rad] (``goal_dim`` = m, or 7
        for a pose: position and unit quaternion (w, x, y, z))."""
        return self._fk(self.check_q(q))

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Jacobian dk/dq (eq 2), shape ``(..., m, n)``."""
        return self._fk_jacobian(self.check_q(q))[1]

    def fk_jacobian(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Both k(q) ``(..., goal_dim)`` and J(q) ``(..., m, n)`` from one evaluation."""
        return self._fk_jacobian(self.check_q(q))

    def _fk(self, q: np.ndarray) -> np.ndarray:
        return self._fk_jacobian(q)[0]

    @abstractmethod
    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """k(q) and J(q) for a validated float array ``q`` of shape ``(..., n)``."""
