"""Forward kinematics and Jacobian of a planar chain of revolute joints (eq 18)."""

from __future__ import annotations

import numpy as np

__all__ = ["planar_fk_jacobian"]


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
