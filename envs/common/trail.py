"""``render``/``close``/pickling shared by the envs that draw a task with its end-effector trail.

Kept apart from :mod:`.rendering` so that importing an env does not import MuJoCo's rendering:
the :class:`.rendering.ReachRenderer` is created on the first frame.
"""

from __future__ import annotations

from typing import Any

import gymnasium as gym
import numpy as np

from ...models import Robot

__all__ = ["TRAIL_LENGTH", "TrailRendering"]

#: Configurations kept for the rendered end-effector trail.
TRAIL_LENGTH = 200


class TrailRendering:
    """``render``/``close``/pickling for an env drawn by :class:`.rendering.ReachRenderer`.

    The env provides ``render_mode``, ``width``, ``height``, ``robot``, ``_renderer`` (None until
    the first frame) and :meth:`_render_state`; the renderer is created lazily (it imports
    MuJoCo's GL context) and never pickled.
    """

    render_mode: str | None
    width: int
    height: int
    robot: Robot
    _renderer: Any

    def _render_state(self) -> tuple[np.ndarray, np.ndarray, Any]:
        """The configuration ``(n,)``, goal ``(m,)`` and trail to draw."""
        raise NotImplementedError

    def render(self) -> np.ndarray | None:
        """An RGB frame ``(height, width, 3)`` uint8 (``"rgb_array"``) or a viewer update."""
        if self.render_mode is None:
            gym.logger.warn("render() called with render_mode=None")
            return None
        if self._renderer is None:
            from .rendering import ReachRenderer

            self._renderer = ReachRenderer(self.robot, self.render_mode, self.width, self.height)
        return self._renderer.render(*self._render_state())

    def close(self) -> None:
        """Release the renderer or viewer."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self) -> dict[str, Any]:
        state = self.__dict__.copy()
        state["_renderer"] = None
        return state
