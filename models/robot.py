"""The robot interface shared by the analytic and the MuJoCo backend."""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np
from numpy.typing import ArrayLike

from .checks import MAX_ABS, real_array, real_values
from .errors import InvalidInputError
from .robot_spec import RobotSpec, TaskRow

__all__ = ["MAX_ABS", "Robot", "RobotSpec", "TaskRow"]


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
        """``x`` as a float array of shape ``(..., m)``, checked as :meth:`check_q`."""
        arr = real_values(x, name)
        if arr.ndim == 0 or arr.shape[-1] != self.m:
            raise InvalidInputError(
                f"`{name}` must have shape (..., {self.m}) for {self.name!r} "
                f"(task {', '.join(self.task_names)}), got {arr.shape}"
            )
        return real_array(arr, name)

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
        """Forward kinematics k(q), shape ``(..., m)`` [m, rad]."""
        return self._fk(self.check_q(q))

    def jacobian(self, q: ArrayLike) -> np.ndarray:
        """Jacobian dk/dq (eq 2), shape ``(..., m, n)``."""
        return self._fk_jacobian(self.check_q(q))[1]

    def fk_jacobian(self, q: ArrayLike) -> tuple[np.ndarray, np.ndarray]:
        """Both k(q) ``(..., m)`` and J(q) ``(..., m, n)`` from one evaluation."""
        return self._fk_jacobian(self.check_q(q))

    def _fk(self, q: np.ndarray) -> np.ndarray:
        return self._fk_jacobian(q)[0]

    @abstractmethod
    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """k(q) and J(q) for a validated float array ``q`` of shape ``(..., n)``."""
