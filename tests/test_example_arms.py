"""The example arms of published robots (``models/examples/``: UR5e, Franka Panda, KUKA iiwa 14,
Kinova Gen3, KUKA youBot) against their published kinematic tables: the site's pose from MuJoCo
equals an independent product of the published DH transforms, the limits are the datasheets',
every model compiles and steps with no MuJoCo warning, and ``load`` reads each one.

The tables below are typed from the published sources (docs/arms.md), not read from the MJCF.
Each MJCF's world frame is the table's base frame and its ``tool`` site is the table's last frame,
so no constant base or tool rotation enters the comparison.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import mujoco
import numpy as np
import pytest
from support import rx, rz, tr

from jacobian_ik.models import load

EXAMPLES = Path(__file__).resolve().parents[1] / "models" / "examples"
PI = np.pi
DEG = PI / 180


@dataclass(frozen=True)
class Published:
    """A published table: rows of (theta offset, d, a, alpha) for standard DH (T = Rz(q + offset)
    Tz(d) Tx(a) Rx(alpha)), or rows of (a_{i-1}, alpha_{i-1}, d_i, offset) for modified DH
    (T = Rx(alpha) Tx(a) Rz(q + offset) Tz(d)); a base and a tool transform; the limits [rad]
    (None: a continuous joint)."""

    file: str
    convention: str
    rows: tuple[tuple[float, float, float, float], ...]
    limits: tuple[tuple[float, float] | None, ...]
    base: np.ndarray = field(default_factory=lambda: np.eye(4))
    tool: np.ndarray = field(default_factory=lambda: np.eye(4))

    def frame(self, q: np.ndarray) -> np.ndarray:
        """The tool frame (4 x 4) at the configuration q."""
        T = self.base.copy()
        for qi, row in zip(q, self.rows):
            if self.convention == "standard":
                offset, d, a, alpha = row
                T = T @ rz(qi + offset) @ tr(0, 0, d) @ tr(a, 0, 0) @ rx(alpha)
            else:
                a, alpha, d, offset = row
                T = T @ rx(alpha) @ tr(a, 0, 0) @ rz(qi + offset) @ tr(0, 0, d)
        return T @ self.tool


def _symmetric(*degrees: float) -> tuple[tuple[float, float], ...]:
    return tuple((-v * DEG, v * DEG) for v in degrees)


# fmt: off
ARMS = {
    # Universal Robots' DH table of the UR5e; datasheet: +-360 deg on every joint.
    "ur5e": Published(
        "ur5e.xml",
        "standard",
        ((0, 0.1625, 0, PI / 2), (0, 0, -0.425, 0), (0, 0, -0.3922, 0),
         (0, 0.1333, 0, PI / 2), (0, 0.0997, 0, -PI / 2), (0, 0.0996, 0, 0)),
        _symmetric(360, 360, 360, 360, 360, 360),
    ),
    # Franka's modified DH table, the flange row d = 0.107, the datasheet's limits [rad].
    "panda": Published(
        "panda.xml",
        "modified",
        ((0, 0, 0.333, 0), (0, -PI / 2, 0, 0), (0, PI / 2, 0.316, 0), (0.0825, PI / 2, 0, 0),
         (-0.0825, -PI / 2, 0.384, 0), (0, PI / 2, 0, 0), (0.088, PI / 2, 0, 0)),
        ((-2.8973, 2.8973), (-1.7628, 1.7628), (-2.8973, 2.8973), (-3.0718, -0.0698),
         (-2.8973, 2.8973), (-0.0175, 3.7525), (-2.8973, 2.8973)),
        tool=tr(0, 0, 0.107),
    ),
    # KUKA LBR iiwa 14 R820: a = 0, the datasheet's limits.
    "iiwa14": Published(
        "iiwa14.xml",
        "standard",
        ((0, 0.36, 0, -PI / 2), (0, 0, 0, PI / 2), (0, 0.42, 0, PI / 2), (0, 0, 0, -PI / 2),
         (0, 0.4, 0, -PI / 2), (0, 0, 0, PI / 2), (0, 0.126, 0, 0)),
        _symmetric(170, 120, 170, 120, 170, 120, 175),
    ),
    # Kinova Gen3 7-DoF user guide's classic DH table (base row alpha = pi); 1, 3, 5, 7 continuous.
    "gen3": Published(
        "gen3.xml",
        "standard",
        ((0, -(0.1564 + 0.1284), 0, PI / 2), (PI, -(0.0054 + 0.0064), 0, PI / 2),
         (PI, -(0.2104 + 0.2104), 0, PI / 2), (PI, -(0.0064 + 0.0064), 0, PI / 2),
         (PI, -(0.2084 + 0.1059), 0, PI / 2), (PI, 0, 0, PI / 2),
         (PI, -(0.1059 + 0.0615), 0, PI)),
        (None, (-128.9 * DEG, 128.9 * DEG), None, (-147.8 * DEG, 147.8 * DEG), None,
         (-120.3 * DEG, 120.3 * DEG), None),
        base=rx(PI),
    ),
    # KUKA youBot arm: the candle pose at q = 0; datasheet limits relative to it.
    "youbot": Published(
        "youbot.xml",
        "standard",
        ((0, 0.147, 0.033, PI / 2), (PI / 2, 0, 0.155, 0), (0, 0, 0.135, 0),
         (-PI / 2, 0, 0, -PI / 2), (0, 0.2175, 0, 0)),
        ((-169 * DEG, 169 * DEG), (-65 * DEG, 90 * DEG), (-151 * DEG, 146 * DEG),
         (-102.5 * DEG, 102.5 * DEG), (-167.5 * DEG, 167.5 * DEG)),
    ),
}
# fmt: on

SITE = "tool"


def _model(name: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(EXAMPLES / ARMS[name].file))


def _random_q(arm: Published, rng: np.random.Generator, count: int) -> np.ndarray:
    """Configurations within the published limits (a continuous joint: within +-2 pi)."""
    lo = np.array([-2 * PI if lim is None else lim[0] for lim in arm.limits])
    hi = np.array([2 * PI if lim is None else lim[1] for lim in arm.limits])
    return rng.uniform(lo, hi, size=(count, len(arm.limits)))


def _site_frame(model: mujoco.MjModel, data: mujoco.MjData, q: np.ndarray) -> np.ndarray:
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    site = model.site(SITE).id
    T = np.eye(4)
    T[:3, :3] = data.site_xmat[site].reshape(3, 3)
    T[:3, 3] = data.site_xpos[site]
    return T


@pytest.mark.parametrize("name", ARMS)
def test_site_pose_equals_the_published_dh_product(name: str, rng: np.random.Generator) -> None:
    """At 60 random configurations within the limits (and at q = 0), the tool site's position and
    rotation from mj_kinematics equal the product of the published transforms to 1e-9."""
    arm, model = ARMS[name], _model(name)
    data = mujoco.MjData(model)
    assert model.nq == len(arm.rows) == len(arm.limits)
    for q in [np.zeros(model.nq), *_random_q(arm, rng, 60)]:
        np.testing.assert_allclose(_site_frame(model, data, q), arm.frame(q), rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ARMS)
def test_limits_are_the_published_ones(name: str) -> None:
    """Every joint is a hinge whose limit is the datasheet's (to 1e-9 rad); a continuous joint
    is an unlimited hinge."""
    arm, model = ARMS[name], _model(name)
    assert model.njnt == len(arm.limits)
    for j, lim in enumerate(arm.limits):
        assert int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_HINGE)
        assert bool(model.jnt_limited[j]) == (lim is not None), f"joint{j + 1}"
        if lim is not None:
            np.testing.assert_allclose(model.jnt_range[j], lim, rtol=0, atol=1e-9)


@pytest.mark.parametrize("name", ARMS)
def test_home_is_within_the_limits_and_the_site_exists(name: str) -> None:
    """The ``home`` keyframe lies within every limited joint's range, and the tool site exists
    on the last body of the chain."""
    model = _model(name)
    home = model.key("home").qpos
    for j in range(model.njnt):
        if model.jnt_limited[j]:
            lo, hi = model.jnt_range[j]
            assert lo <= home[model.jnt_qposadr[j]] <= hi, f"joint{j + 1}"
    site = model.site(SITE)
    assert int(model.site_bodyid[site.id]) == model.nbody - 1


@pytest.mark.parametrize("name", ARMS)
def test_compiles_and_steps_without_a_mujoco_warning(name: str, rng: np.random.Generator) -> None:
    """Each model compiles and steps 200 times from home and from a random configuration with
    no MuJoCo warning and a finite state (menagerie's model test)."""
    model = _model(name)
    assert np.all(model.body_mass[1:] > 0)
    for q in (model.key("home").qpos, _random_q(ARMS[name], rng, 1)[0]):
        data = mujoco.MjData(model)
        data.qpos[:] = q
        data.qvel[:] = rng.normal(0, 0.1, model.nv)
        for _ in range(200):
            mujoco.mj_step(model, data)
        assert all(int(w.number) == 0 for w in data.warning), [int(w.number) for w in data.warning]
        assert np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qacc))


@pytest.mark.parametrize("name", ARMS)
def test_load_reads_each_arm_and_its_package_data(name: str) -> None:
    """``load(path, site="tool", task="pose")`` reads each arm with one moving joint per table
    row, its fk equals the published product at home, and the file ships as package data."""
    arm = ARMS[name]
    robot = load(EXAMPLES / arm.file, site=SITE, task="pose")
    assert robot.n == len(arm.rows) and robot.m == 6
    home = np.asarray(robot.home)
    expected = arm.frame(home)
    np.testing.assert_allclose(robot.fk(home)[:3], expected[:3, 3], atol=1e-9)
    assert (files("jacobian_ik.models") / "examples" / arm.file).is_file()
