"""Forward kinematics and Jacobian of a planar chain of revolute joints (eq 18).

:class:`PlanarChain` is the analytic kinematics of every planar arm: its link lengths are the
spec's ``params`` ``l1 .. ln`` and a third task row (``rot``) appends the orientation Theta.
"""

from __future__ import annotations

import numpy as np

from .robot import Robot
from .robot_spec import RobotSpec

__all__ = ["COMPILED", "PlanarChain", "chain_lengths", "planar_fk_jacobian"]

#: The module of the compiled planar-chain kinematics (``RobotSpec.compiled`` of a planar arm).
COMPILED = f"{__package__}.planar_chain_compiled"


def planar_fk_jacobian(
    q: np.ndarray, lengths: tuple[float, ...], with_angle: bool
) -> tuple[np.ndarray, np.ndarray]:
    """Eq 18: ``x = sum l_k cos(q_1+..+q_k)``, ``y = sum l_k sin(...)``, ``Theta = sum q``.

    Args:
        q: Joint angles [rad], shape ``(..., n)`` with ``n = len(lengths)``.
        lengths: Link lengths ``l_1..l_n`` [m].
        with_angle: Append the orientation ``Theta = q_1 + ... + q_n`` [rad] (unwrapped).

    Returns:
        ``x`` of shape ``(..., 2 or 3)`` and ``J`` of shape ``(..., 2 or 3, n)``.
    """
    l = np.asarray(lengths, dtype=float)
    phi = np.cumsum(q, axis=-1)  # (..., n) absolute link angles
    lc = l * np.cos(phi)
    ls = l * np.sin(phi)
    # d/dq_j of sum_{k>=j} l_k (cos, sin)(phi_k): reverse cumulative sums
    tail_c = np.flip(np.cumsum(np.flip(lc, -1), -1), -1)
    tail_s = np.flip(np.cumsum(np.flip(ls, -1), -1), -1)
    rows_x = [tail_c[..., 0], tail_s[..., 0]]
    rows_j = [-tail_s, tail_c]
    if with_angle:
        rows_x.append(phi[..., -1])
        rows_j.append(np.ones_like(q))
    return np.stack(rows_x, axis=-1), np.stack(rows_j, axis=-2)


def chain_lengths(spec: RobotSpec) -> tuple[float, ...]:
    """The link lengths ``l1 .. ln`` [m] of a planar chain's spec."""
    return tuple(float(spec.params[f"l{j + 1}"]) for j in range(spec.n))


class PlanarChain(Robot):
    """Analytic kinematics of a planar arm (eq 18): task (x, y) or (x, y, Theta)."""

    backend = "analytic"

    def __init__(self, spec: RobotSpec) -> None:
        super().__init__(spec)
        self.lengths = chain_lengths(spec)
        self._with_angle = spec.m == 3

    def _fk_jacobian(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return planar_fk_jacobian(q, self.lengths, with_angle=self._with_angle)
