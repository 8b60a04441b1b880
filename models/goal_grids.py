"""The paper's goal grids around a configuration (eqs 22-24), for the statistics of Tables 2-4.

Each grid gives goal offsets ``e = x_f - x_0`` of shape ``(G, m)`` on ticks
``-pi, -pi + step, ..., < pi``; a robot's spec names its grid (``RobotSpec.goal_grid``).
"""

from __future__ import annotations

import numpy as np

__all__ = ["circle", "circle_and_angle", "sphere"]


def _ticks(step: float) -> np.ndarray:
    return np.arange(-np.pi, np.pi - 1e-12, step)


def circle(radius: float, step: float, angle_scale: float = 1.0) -> np.ndarray:
    """Eq 22: ``R (cos psi, sin psi)``, psi in [-pi, pi) (36 goals at 10 deg)."""
    ticks = _ticks(step)
    return radius * np.stack([np.cos(ticks), np.sin(ticks)], axis=-1)


def circle_and_angle(radius: float, step: float, angle_scale: float = 1.0) -> np.ndarray:
    """Eq 23: ``(R cos psi, R sin psi, angle_scale * phi)``, psi, phi in [-pi, pi) (1296 goals).

    The angular offset phi spans the full circle, not the ball of radius R; ``angle_scale``
    multiplies it (1 as printed).
    """
    psi, phi = np.meshgrid(_ticks(step), _ticks(step), indexing="ij")
    psi, phi = psi.ravel(), phi.ravel()
    return np.stack([radius * np.cos(psi), radius * np.sin(psi), angle_scale * phi], axis=-1)


def sphere(radius: float, step: float, angle_scale: float = 1.0) -> np.ndarray:
    """Eq 24: ``R (cos phi cos psi, cos phi sin psi, sin phi)``, phi in [-pi, pi), psi in
    [0, 2 pi) (1296 goals; eq 24's phi range covers the sphere twice)."""
    psi, phi = np.meshgrid(_ticks(step), _ticks(step), indexing="ij")
    psi, phi = psi.ravel() + np.pi, phi.ravel()
    return radius * np.stack(
        [np.cos(phi) * np.cos(psi), np.cos(phi) * np.sin(psi), np.sin(phi)], axis=-1
    )
