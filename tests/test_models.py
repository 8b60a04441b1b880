"""Robots: analytic kinematics vs MuJoCo vs finite differences, MJCF sanity, bad input."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from support import rx, rz, tr

from jacobian_ik.models import BACKENDS, ROBOTS, InvalidInputError, JacobianIKError, load

N_CONFIGS = 1000


def _central_differences(robot, q: np.ndarray, h: float = 1e-6) -> np.ndarray:
    """(N, m, n) Jacobian by central differences of robot.fk."""
    eye = np.eye(robot.n) * h
    cols = [(robot.fk(q + eye[j]) - robot.fk(q - eye[j])) / (2 * h) for j in range(robot.n)]
    return np.stack(cols, axis=-1)


CASES = [("planar3", None), ("planar4", None), ("scara", None), ("scara", "xyphi"), ("puma", None)]


@pytest.mark.parametrize(("robot_name", "task"), CASES)
def test_analytic_matches_mujoco_site(robot_name: str, task, rng) -> None:
    """Analytic k(q) and J(q) equal MuJoCo's site position and mj_jacSite to 1e-9."""
    analytic = load(robot_name, task=task)
    mj = load(robot_name, backend="mujoco", task=task)
    q = analytic.random_q(rng, N_CONFIGS)
    xa, ja = analytic.fk_jacobian(q)
    xm, jm = mj.fk_jacobian(q)
    assert xa.shape == (N_CONFIGS, analytic.m) and ja.shape == (N_CONFIGS, analytic.m, analytic.n)
    assert np.max(np.abs(xa - xm)) < 1e-9
    assert np.max(np.abs(ja - jm)) < 1e-9


def test_jacobian_matches_finite_differences(robot_name: str, rng) -> None:
    """Both backends' Jacobians equal central finite differences of fk to 1e-6."""
    for backend in BACKENDS:
        robot = load(robot_name, backend=backend)
        q = robot.random_q(rng, N_CONFIGS)
        # keep the prismatic SCARA joint h away from its limits is not needed: fk is smooth
        assert np.max(np.abs(robot.jacobian(q) - _central_differences(robot, q))) < 1e-6


def _dh_puma(q: np.ndarray) -> np.ndarray:
    """PUMA positional kinematics written out from the standard DH table (independent of eq 20
    as coded in the package): alpha = (-90, 0, 90, -90, 90) deg, a2 = .432, d2 = .0745,
    d4 = .432, tool d6 = .056 along the last z."""

    alpha = np.deg2rad([-90, 0, 90, -90, 90])
    d = [0, 0.0745, 0, 0.432, 0]
    a = [0, 0.432, 0, 0, 0]
    t = np.eye(4)
    for i in range(5):
        t = t @ rz(q[i]) @ tr(a[i], 0, d[i]) @ rx(alpha[i])
    return (t @ tr(0, 0, 0.056))[:3, 3]


def _eq20(q: np.ndarray) -> np.ndarray:
    """Eq 20 typed in from the paper."""
    a2, d2, d4, d6 = 0.432, 0.0745, 0.432, 0.056
    c, s = np.cos, np.sin
    q1, q2, q3, q4, q5 = q
    big_a = a2 * c(q2) + d4 * s(q2 + q3) + d6 * (c(q4) * s(q5) * c(q2 + q3) + c(q5) * s(q2 + q3))
    return np.array(
        [
            c(q1) * big_a - s(q1) * (d2 + d6 * s(q4) * s(q5)),
            s(q1) * big_a + c(q1) * (d2 + d6 * s(q4) * s(q5)),
            -a2 * s(q2) + d4 * c(q2 + q3) + d6 * (c(q5) * c(q2 + q3) - c(q4) * s(q5) * s(q2 + q3)),
        ]
    )


def test_puma_equals_eq20_and_dh_chain(rng) -> None:
    """The PUMA's fk (both backends) equals eq 20 and a PUMA 560 DH chain with a3 = 0."""
    q = load("puma").random_q(rng, 200)
    ref = np.array([_eq20(qi) for qi in q])
    dh = np.array([_dh_puma(qi) for qi in q])
    assert np.max(np.abs(ref - dh)) < 1e-12
    for backend in BACKENDS:
        assert np.max(np.abs(load("puma", backend=backend).fk(q) - ref)) < 1e-12


def test_planar_and_scara_closed_forms(rng) -> None:
    """Planar and SCARA fk equal eqs 18-19 typed in from the paper."""
    q = rng.uniform(-np.pi, np.pi, (100, 4))
    c, s = np.cos, np.sin
    l1, l2, l3, l4 = 1, 2, 3, 3
    q1, q2, q3, q4 = q.T
    p4 = np.stack(
        [
            l1 * c(q1) + l2 * c(q1 + q2) + l3 * c(q1 + q2 + q3) + l4 * c(q1 + q2 + q3 + q4),
            l1 * s(q1) + l2 * s(q1 + q2) + l3 * s(q1 + q2 + q3) + l4 * s(q1 + q2 + q3 + q4),
            q1 + q2 + q3 + q4,
        ],
        -1,
    )
    p3 = np.stack(
        [
            l1 * c(q1) + l2 * c(q1 + q2) + l3 * c(q1 + q2 + q3),
            l1 * s(q1) + l2 * s(q1 + q2) + l3 * s(q1 + q2 + q3),
        ],
        -1,
    )
    qs = q.copy()
    qs[:, 2] = rng.uniform(0, 0.8, 100)
    sc = np.stack(
        [
            0.445 * c(qs[:, 0]) + 0.355 * c(qs[:, 0] + qs[:, 1]),
            0.8 + qs[:, 2],
            qs[:, 0] + qs[:, 1] + qs[:, 3],
        ],
        -1,
    )
    for backend in BACKENDS:
        assert np.max(np.abs(load("planar4", backend).fk(q) - p4)) < 1e-12
        assert np.max(np.abs(load("planar3", backend).fk(q[:, :3]) - p3)) < 1e-12
        assert np.max(np.abs(load("scara", backend).fk(qs) - sc)) < 1e-12


def test_batch_first_broadcasting(robot_name: str, rng) -> None:
    """Any leading axes broadcast; a single configuration has none."""
    robot = load(robot_name)
    q = robot.random_q(rng, (2, 3))
    x, jac = robot.fk_jacobian(q)
    assert x.shape == (2, 3, robot.m) and jac.shape == (2, 3, robot.m, robot.n)
    assert np.allclose(robot.fk(q[1, 2]), x[1, 2])
    assert np.allclose(robot.jacobian(q[1, 2]), jac[1, 2])
    mj = load(robot_name, backend="mujoco")
    assert np.allclose(mj.fk_jacobian(q)[1], jac, atol=1e-12)


def test_angular_coordinates_are_unwrapped(rng) -> None:
    """Theta and phi are the raw joint sums (no 2 pi wrapping), in both backends."""
    q = np.array([3.0, 3.0, 3.0, 3.0])
    for backend in BACKENDS:
        assert load("planar4", backend).fk(q)[2] == pytest.approx(12.0, abs=1e-12)
        assert load("scara", backend).fk(np.array([3.0, 3.0, 0.4, 3.0]))[2] == pytest.approx(9.0)


def _warnings(data: mujoco.MjData) -> int:
    return int(sum(w.number for w in data.warning))


@pytest.mark.parametrize("scene", [False, True])
def test_models_compile_and_step_without_warnings(robot_name: str, scene: bool) -> None:
    """robot.xml and scene.xml compile, have the home keyframe and the site, and step 500 times
    with no MuJoCo warning."""
    spec = ROBOTS[robot_name]
    model = mujoco.MjModel.from_xml_path(str(spec.xml_path(scene=scene)))
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, "home")
    assert key >= 0
    mujoco.mj_resetDataKeyframe(model, data, key)
    assert np.allclose(data.qpos, spec.home)
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_effector") >= 0
    for _ in range(500):
        mujoco.mj_step(model, data)
    assert _warnings(data) == 0
    assert np.all(np.isfinite(data.qpos))


def test_mjcf_joint_ranges_match_the_paper(robot_name: str) -> None:
    """Limited MJCF joints carry the paper's ranges; free joints are unlimited in the MJCF."""
    robot = load(robot_name, backend="mujoco")
    model = robot.model
    for j in range(robot.n):
        assert bool(model.jnt_limited[j]) == bool(robot.limited[j])
        if robot.limited[j]:
            assert np.allclose(model.jnt_range[j], [robot.lower[j], robot.upper[j]])
    if robot_name == "puma":
        assert np.allclose(np.rad2deg(robot.upper), [160, 45, 225, 100, 266])
        assert np.allclose(np.rad2deg(robot.lower), [-160, -225, -45, -100, -266])


def test_robot_attributes(robot_name: str) -> None:
    """n, m, task names and limits follow the paper's section 3."""
    expected = {
        "planar3": (3, ("x", "y")),
        "planar4": (4, ("x", "y", "theta")),
        "scara": (4, ("x", "z", "phi")),
        "puma": (5, ("x", "y", "z")),
    }
    robot = load(robot_name)
    n, names = expected[robot_name]
    assert (robot.n, robot.m, robot.task_names) == (n, len(names), names)
    assert robot.lower.shape == robot.upper.shape == (n,)
    assert np.all(robot.lower < robot.upper)
    assert np.all(np.where(robot.limited, True, np.isclose(robot.upper, np.pi)))


def test_unknown_robot_lists_the_known_names() -> None:
    """An unknown robot name raises an error that lists every known robot."""
    with pytest.raises(InvalidInputError, match="planar3, planar4, scara, puma"):
        load("pumma")


def test_unknown_backend_lists_the_backends() -> None:
    """An unknown backend raises an error listing 'analytic' and 'mujoco'."""
    with pytest.raises(InvalidInputError, match="analytic, mujoco"):
        load("puma", backend="pybullet")


def test_task_option_only_for_robots_with_variants() -> None:
    """The task option is rejected for a robot with one task, and an unknown task of the
    SCARA lists the known ones."""
    with pytest.raises(InvalidInputError, match="not an option of 'puma'"):
        load("puma", task="xyphi")
    with pytest.raises(InvalidInputError, match="xzphi, xyphi"):
        load("scara", task="xyz")


@pytest.mark.parametrize("backend", BACKENDS)
def test_wrong_shape_names_the_expected_shape(robot_name: str, backend: str) -> None:
    """q of the wrong shape raises ValueError naming the expected (..., n) shape."""
    robot = load(robot_name, backend=backend)
    bad = np.zeros(robot.n + 1)
    with pytest.raises(ValueError, match=rf"\(\.\.\., {robot.n}\) for '{robot_name}'"):
        robot.fk(bad)
    with pytest.raises(ValueError, match=r"got \(\)"):
        robot.jacobian(0.0)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_q_rejected(robot_name: str, value: float) -> None:
    """NaN or inf in q raises ValueError instead of propagating."""
    robot = load(robot_name)
    q = robot.home.copy()
    q[0] = value
    with pytest.raises(ValueError, match="finite"):
        robot.fk_jacobian(q)


def test_errors_share_one_root() -> None:
    """Every package error derives from JacobianIKError and is a ValueError where it is input."""
    assert issubclass(InvalidInputError, JacobianIKError)
    assert issubclass(InvalidInputError, ValueError)
