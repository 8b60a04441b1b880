"""Rendering of a reach task with MuJoCo: the robot's ``scene.xml``, goal marker and a trail."""

from __future__ import annotations

import copy
import os
from collections.abc import Sequence

import mujoco
import numpy as np

from ...models import InvalidInputError, Robot

__all__ = ["ReachRenderer", "has_display"]

#: Trail points kept (user scene geoms are capped by the scene's ``maxgeom``).
MAX_TRAIL = 200

#: Configurations sampled (fixed seed) to find the reachable workspace the camera frames.
FRAME_SAMPLES = 4000

#: Margin around the framed workspace (1 = the workspace touches the frame's edges).
FRAME_MARGIN = 1.08

#: The workspace box of each (scene file, site), measured once per process (4000 kinematics
#: calls, ~0.2 s: every renderer of a robot frames the same box).
_WORKSPACES: dict[tuple[str, int], tuple[np.ndarray, np.ndarray]] = {}


def has_display() -> bool:
    """True when an X11 or Wayland display is available for the MuJoCo viewer."""
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def scene_model(robot: Robot) -> mujoco.MjModel:
    """The robot's ``scene.xml``; for an arm loaded from a file (no scene of its own), the scene
    made when it was loaded (``spec.scene``: its model with a light and the goal marker, see
    :func:`jacobian_ik.models.mjcf.scene_model`), else that scene built from its file."""
    if robot.spec.package:
        return mujoco.MjModel.from_xml_path(str(robot.spec.xml_path(scene=True)))
    if robot.spec.scene is not None:  # built when the arm was loaded: the file is not read again
        return copy.copy(robot.spec.scene)  # a copy: the renderer sets its offscreen size
    from ...models.mjcf import scene_model as arm_scene

    reach = robot.spec.reach.workspace / 1.2 if robot.spec.reach is not None else 1.0
    return arm_scene(mujoco.MjSpec.from_file(str(robot.spec.xml_path())), reach)


class ReachRenderer:
    """Draw a configuration, its goal (the scene's mocap body ``goal``) and the end-effector trail.

    The goal marker sits at the goal's positional task coordinates; coordinates the task does not
    fix (e.g. z of a planar arm's task (x, y)) are taken from the current end-effector site. The
    trail is drawn as small user-scene spheres at the site positions of the configurations the
    episode has visited.

    Args:
        robot: The robot whose ``scene.xml`` is loaded.
        mode: ``"rgb_array"`` (offscreen :class:`mujoco.Renderer`; headless needs
            ``MUJOCO_GL=egl``) or ``"human"`` (passive MuJoCo viewer, needs a display).
        width: Frame width [px].
        height: Frame height [px].
    """

    def __init__(self, robot: Robot, mode: str, width: int = 480, height: int = 480) -> None:
        self.robot = robot
        self.mode = mode
        self.model = scene_model(robot)
        self.qpos_adr = getattr(robot, "qpos_adr", None)  # an arm of a file: its moving joints
        self.model.vis.global_.offwidth = max(self.model.vis.global_.offwidth, width)
        self.model.vis.global_.offheight = max(self.model.vis.global_.offheight, height)
        self.data = mujoco.MjData(self.model)
        self.site = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, robot.spec.site)
        goal_body = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, "goal")
        self.mocap = int(self.model.body_mocapid[goal_body])
        self.pos_rows = [(i, r.axis) for i, r in enumerate(robot.spec.task) if r.kind == "pos"]
        self.radius = 0.25 * float(self.model.geom_size[self.model.body_geomadr[goal_body], 0])
        self.goal_geom = int(self.model.body_geomadr[goal_body])
        self.camera = self._workspace_camera(width / height)
        self.renderer: mujoco.Renderer | None = None
        self.viewer = None
        if mode == "rgb_array":
            self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        elif mode == "human":
            if not has_display():
                raise InvalidInputError(
                    'render_mode="human" needs a display (DISPLAY/WAYLAND_DISPLAY); '
                    'use render_mode="rgb_array" with MUJOCO_GL=egl headless'
                )
            from mujoco import viewer

            self.viewer = viewer.launch_passive(self.model, self.data)
        else:
            raise InvalidInputError(f"unknown render_mode {mode!r}; known: human, rgb_array")

    def _workspace_camera(self, aspect: float) -> mujoco.MjvCamera:
        """A free camera that frames the whole reachable workspace of the end-effector site.

        The workspace is the bounding box of the site over ``FRAME_SAMPLES`` configurations
        uniform within the limits (fixed seed). A planar arm (the box has no height) is seen
        from straight above, its disc filling the frame; any other arm from the scene's
        ``<global azimuth elevation>``, at the distance where the box's bounding sphere fits the
        field of view. Goals are forward kinematics of configurations within the limits, so
        they lie in the framed region.
        """
        lo, hi = self._workspace_box()
        cam = mujoco.MjvCamera()
        mujoco.mjv_defaultFreeCamera(self.model, cam)
        cam.lookat[:] = 0.5 * (lo + hi)
        # the narrower of the vertical field of view and the horizontal one (aspect = w / h)
        tan_half = np.tan(np.deg2rad(0.5 * float(self.model.vis.global_.fovy))) * min(1.0, aspect)
        half_fov = np.arctan(tan_half)
        extent = 0.5 * (hi - lo)
        if extent[2] < 1e-6 * max(float(extent.max()), 1e-12):  # planar: from above
            cam.elevation, cam.azimuth = -90.0, 90.0
            cam.distance = FRAME_MARGIN * float(max(extent[0], extent[1])) / np.tan(half_fov)
        else:
            radius = float(np.linalg.norm(extent))
            cam.distance = FRAME_MARGIN * radius / np.sin(half_fov)
        return cam

    def _workspace_box(self) -> tuple[np.ndarray, np.ndarray]:
        """Low and high corners of the site's positions over ``FRAME_SAMPLES`` configurations
        uniform within the limits (seed 0), cached per scene and site."""
        key = (str(self.robot.spec.xml_path(scene=True)), self.site)
        if key not in _WORKSPACES:
            qs = self.robot.random_q(np.random.default_rng(0), FRAME_SAMPLES)
            pts = np.array([self._site_pos(q) for q in qs])
            _WORKSPACES[key] = (pts.min(axis=0), pts.max(axis=0))
        return _WORKSPACES[key]

    def goal_pixels(self, q: np.ndarray, goal: np.ndarray) -> int:
        """Pixels of the frame that show the goal marker (MuJoCo's segmentation rendering:
        each pixel's object id and type), ``rgb_array`` mode only."""
        if self.renderer is None:
            raise InvalidInputError('goal_pixels needs mode="rgb_array"')
        self._place(q, goal)
        self.renderer.enable_segmentation_rendering()
        try:
            self.renderer.update_scene(self.data, camera=self.camera)
            seg = self.renderer.render()
        finally:
            self.renderer.disable_segmentation_rendering()
        is_geom = seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM)
        return int(np.count_nonzero(is_geom & (seg[..., 0] == self.goal_geom)))

    def _place(self, q: np.ndarray, goal: np.ndarray) -> None:
        """Pose the robot at ``q`` and the goal marker at the goal (the coordinates the task
        does not fix from the end-effector site)."""
        marker = self._site_pos(q)
        for row, axis in self.pos_rows:
            marker[axis] = goal[row]
        self._set_q(q)
        self.data.mocap_pos[self.mocap] = marker
        mujoco.mj_forward(self.model, self.data)

    def _set_q(self, q: np.ndarray) -> None:
        if self.qpos_adr is None:
            self.data.qpos[:] = q
        else:  # the other joints of the file's model at their reference
            self.data.qpos[:] = self.model.qpos0
            self.data.qpos[self.qpos_adr] = q

    def _site_pos(self, q: np.ndarray) -> np.ndarray:
        self._set_q(q)
        mujoco.mj_kinematics(self.model, self.data)
        return self.data.site_xpos[self.site].copy()

    def _add_trail(self, scene: mujoco.MjvScene, points: Sequence[np.ndarray]) -> None:
        for p in points[-MAX_TRAIL:]:
            if scene.ngeom >= scene.maxgeom:
                break
            mujoco.mjv_initGeom(
                scene.geoms[scene.ngeom],
                int(mujoco.mjtGeom.mjGEOM_SPHERE),
                np.array([self.radius, 0.0, 0.0]),
                p,
                np.eye(3).ravel(),
                np.array([1.0, 0.6, 0.1, 0.9], dtype=np.float32),
            )
            scene.ngeom += 1

    def render(
        self, q: np.ndarray, goal: np.ndarray, trail: Sequence[np.ndarray]
    ) -> np.ndarray | None:
        """Frame ``(height, width, 3)`` uint8 for ``rgb_array``; None for ``human``.

        Args:
            q: Joint configuration ``(n,)``.
            goal: Goal task position ``(m,)``.
            trail: Configurations visited ``(n,)`` each (drawn at their end-effector sites).
        """
        points = [self._site_pos(qt) for qt in list(trail)[-MAX_TRAIL:]]
        self._place(q, goal)
        if self.renderer is not None:
            self.renderer.update_scene(self.data, camera=self.camera)
            self._add_trail(self.renderer.scene, points)
            return self.renderer.render()
        assert self.viewer is not None
        with self.viewer.lock():
            self.viewer.user_scn.ngeom = 0
            self._add_trail(self.viewer.user_scn, points)
        self.viewer.sync()
        return None

    def close(self) -> None:
        """Free the OpenGL context or close the viewer."""
        if self.renderer is not None:
            self.renderer.close()
            self.renderer = None
        if self.viewer is not None:
            self.viewer.close()
            self.viewer = None
