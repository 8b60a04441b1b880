"""benchmarks/real_arms.py, benchmarks/peer_chain.py and benchmarks/adapters/: the peer models
built from a compiled MjModel (roboticstoolbox ETS, pinocchio, built joint by joint and by
pinocchio's MJCF import) reproduce MuJoCo's own kinematics on every example arm and on a chain
with off-axis, reversed, sliding and offset joints; the independent success check; a tiny run of
the whole benchmark."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))
import peer_chain as pc  # noqa: E402
import real_arms as ra  # noqa: E402
from adapters import pinocchio, rtb  # noqa: E402

EXAMPLE_FILES = sorted(ra.EXAMPLES.glob("*.xml"))
FK_TOL = 1e-10

#: A chain exercising every case of the conversion: an off-axis hinge, a reversed hinge, a slide
#: joint off axis, two joints in one body (one with an anchor away from the body's origin and a
#: nonzero reference), a body without a joint and a rotated site.
GENERAL = """
<mujoco model="general">
  <compiler angle="radian"/>
  <worldbody>
    <body name="a" pos="0.1 0.2 0.3" quat="0.9 0.1 -0.3 0.2">
      <joint name="j1" type="hinge" axis="0.3 -0.5 0.8" range="-2 2"/>
      <geom size="0.05"/>
      <body name="b" pos="0 0.4 0" euler="0.3 0.2 -0.1">
        <joint name="j2" type="hinge" axis="0 0 -1"/>
        <joint name="j3" type="hinge" axis="1 0 0" pos="0.05 -0.02 0.1" ref="0.7" range="-1 1"/>
        <geom size="0.05"/>
        <body name="c" pos="0.2 0 0.1">
          <geom size="0.05"/>
          <body name="d" pos="0 0 0.3" quat="0.5 0.5 0.5 0.5">
            <joint name="j4" type="slide" axis="1 1 0" range="-0.2 0.3" ref="0.05"/>
            <joint name="j5" type="hinge" axis="0 1 0" range="-1.5 1.5"/>
            <geom size="0.05"/>
            <site name="tool" pos="0.01 0.02 0.15" quat="0.3 -0.2 0.9 0.1"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def _configurations(chain: pc.SerialChain, count: int, seed: int) -> np.ndarray:
    lo = np.where(np.isfinite(chain.lower), chain.lower, -np.pi)
    hi = np.where(np.isfinite(chain.upper), chain.upper, np.pi)
    return np.random.default_rng(seed).uniform(lo, hi, size=(count, len(chain.joints)))


def _pin_fk(model, frame: int, idx: np.ndarray, q: np.ndarray) -> np.ndarray:
    import pinocchio as pin

    data = model.createData()
    full = pin.neutral(model)
    full[idx] = q
    pin.framesForwardKinematics(model, data, full)
    return data.oMf[frame].homogeneous


def _assert_peer_models_match(path: Path, site: str) -> None:
    model = mujoco.MjModel.from_xml_path(str(path))
    chain = pc.serial_chain(model, site)
    checker = pc.MujocoChecker(path, site, chain.names)
    qs = _configurations(chain, 40, 7)
    ref = checker.pose_matrix(qs)  # MuJoCo's mj_kinematics, site_xpos / site_xmat
    ets = rtb.ets(chain)
    pin_model, frame = pinocchio.chain_model(chain)
    idx = np.arange(len(chain.joints))
    for q, t in zip(qs, ref):
        assert np.abs(chain.fk(q) - t).max() <= FK_TOL
        assert np.abs(np.asarray(ets.eval(q)) - t).max() <= FK_TOL
        assert np.abs(_pin_fk(pin_model, frame, idx, q) - t).max() <= FK_TOL


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_peer_models_of_every_example_arm_equal_mujoco_fk(path: Path) -> None:
    """The rtb ETS and the pinocchio model built from the compiled MjModel give the site's
    world pose MuJoCo computes, to 1e-10, at 40 random configurations of every example arm."""
    model = mujoco.MjModel.from_xml_path(str(path))
    _assert_peer_models_match(path, ra.end_effector(model, path.stem))


@pytest.mark.parametrize("path", EXAMPLE_FILES, ids=lambda p: p.stem)
def test_pinocchio_mjcf_import_equals_mujoco_fk(path: Path) -> None:
    """pinocchio's own MJCF import of every example arm reproduces MuJoCo's site pose (1e-10)."""
    model = mujoco.MjModel.from_xml_path(str(path))
    chain = pc.serial_chain(model, ra.end_effector(model, path.stem))
    pin_model, frame, idx = pinocchio.mjcf_model(path, chain)
    checker = pc.MujocoChecker(path, chain.site, chain.names)
    qs = _configurations(chain, 40, 8)
    for q, t in zip(qs, checker.pose_matrix(qs)):
        assert np.abs(_pin_fk(pin_model, frame, idx, q) - t).max() <= FK_TOL


def test_peer_models_of_a_general_chain_equal_mujoco_fk(tmp_path: Path) -> None:
    """Off-axis, reversed and sliding joints, anchors, references (qpos0), a jointless body and
    a rotated site: chain, rtb and pinocchio equal MuJoCo's FK (1e-10)."""
    path = tmp_path / "general.xml"
    path.write_text(GENERAL)
    chain = pc.serial_chain(mujoco.MjModel.from_xml_path(str(path)), "tool")
    assert chain.names == ("j1", "j2", "j3", "j4", "j5")
    assert [j.qpos0 for j in chain.joints] == [0.0, 0.0, 0.7, 0.05, 0.0]
    _assert_peer_models_match(path, "tool")


def test_rotation_angle_is_accurate_near_zero() -> None:
    """rotation_angle recovers angles from 1e-9 to 3 rad about a random axis (rel. 1e-6)."""
    axis = np.array([0.3, -0.4, 0.5]) / np.linalg.norm([0.3, -0.4, 0.5])
    base = pc.quat_matrix(np.array([0.7, 0.1, 0.5, -0.2]))
    for angle in (1e-9, 1e-7, 1e-5, 0.3, 3.0):
        turned = pc.axis_angle(axis, angle) @ base
        assert pc.rotation_angle(turned, base) == pytest.approx(angle, rel=1e-6)


def test_end_effector_site_rules(tmp_path: Path) -> None:
    """The only site; else a preferred name ("tool"); else a ValueError naming the sites."""

    def model(sites: str) -> mujoco.MjModel:
        body = f'<body><joint type="hinge"/><geom size="0.1"/>{sites}</body>'
        return mujoco.MjModel.from_xml_string(f"<mujoco><worldbody>{body}</worldbody></mujoco>")

    assert ra.end_effector(model('<site name="tip"/>'), "x") == "tip"
    assert ra.end_effector(model('<site name="marker"/><site name="tool"/>'), "x") == "tool"
    with pytest.raises(ValueError, match="marker"):
        ra.end_effector(model('<site name="marker"/><site name="other"/>'), "x")


def test_independent_check_accepts_the_sampled_q_and_rejects_others() -> None:
    """The targets' own q pass the check for both task kinds; a 1e-4 rad change of one joint
    fails it, and a joint past its limit counts as outside and failed."""
    arm = ra.discover(ra.EXAMPLES, ["panda"])[0]
    checker = pc.MujocoChecker(arm.path, arm.site, arm.chain.names)
    tasks = ra.make_tasks(arm, checker, 30, 3)
    assert np.all(arm.chain.lower <= tasks.q) and np.all(tasks.q <= arm.chain.upper)
    for kind in ra.KINDS:
        ok, outside = ra.verdicts(arm, checker, tasks, kind, tasks.q)
        assert ok.all() and not outside.any()
        moved = tasks.q.copy()
        moved[:, 3] += 1e-4
        assert not ra.verdicts(arm, checker, tasks, kind, moved)[0].any()
    past = tasks.q.copy()
    past[:, 0] = arm.chain.upper[0] + 1e-6
    ok, outside = ra.verdicts(arm, checker, tasks, "position", past)
    assert outside.all() and not ok.any()


def test_nominal_is_midway_and_zero_for_unlimited_joints() -> None:
    """Every query's seed: the middle of each range, 0 for the Gen3's continuous joints."""
    gen3 = ra.discover(ra.EXAMPLES, ["gen3"])[0]
    unlimited = ~np.array([j.limited for j in gen3.chain.joints])
    assert unlimited.any()
    assert np.all(gen3.nominal[unlimited] == 0.0)
    lo, hi = gen3.chain.lower[~unlimited], gen3.chain.upper[~unlimited]
    assert np.allclose(gen3.nominal[~unlimited], 0.5 * (lo + hi))


def test_tiny_run_writes_every_row_and_verdict(tmp_path: Path) -> None:
    """A 6-task run on arm6 with every peer and one round: each solver has a row per task kind
    with its counts, rtb's ratio to itself is 1, the verdicts are written, the JSON is valid."""
    out = tmp_path / "real_arms.json"
    argv = "--arms arm6 --tasks 6 --slow-tasks 2 --rounds 1 --calls 1 --mink-iter 20 --pin-iter 20"
    doc = ra.main([*argv.split(), "--json", str(out)])
    written = json.loads(out.read_text())
    assert written["meta"]["arms"] == ["arm6"]
    (result,) = written["results"]
    solvers = {(r["kind"], r["solver"]): r for r in result["rows"]}
    names = ("ours", "ours, restarts=20", "rtb ik_LM", "mink solve_ik", "pinocchio CLIK")
    assert set(solvers) == {(k, s) for k in ra.KINDS for s in names}
    for (kind, solver), row in solvers.items():
        assert row["status"] == "ok", (kind, solver, row["status"])
        assert row["tasks"] == (2 if solver.startswith(("mink", "pin")) else 6)
        assert 0.0 <= row["solved_pct"] <= 100.0 and row["solves_per_s"] > 0
        assert row["false_success"] >= 0 and row["outside_limits"] >= 0
    assert solvers[("pose", "rtb ik_LM")]["ratio_rtb"] == 1.0
    assert set(result["rounds"]) == set(ra.KINDS)
    assert all(len(run["rounds"]) == 1 for run in result["rounds"].values())
    assert {v["verdict"] for v in result["verdicts"]} <= {"met", "NO", "n/a"}
    assert len(result["verdicts"]) == 5  # solve rate, then 2 speed lines per kind
    assert doc["results"][0]["arm"] == "arm6"


def test_the_report_fills_only_its_blocks(tmp_path: Path) -> None:
    """real_arms_report --fill replaces each page's generated blocks with the tables of a run's
    JSON (the kept run here) and leaves the rest of the page as it was."""
    import real_arms_report as rep

    data = json.loads((BENCH.parent / "docs" / "real_arms.json").read_text())
    for name, blocks in rep.PAGES.items():
        page = tmp_path / name
        page.parent.mkdir(parents=True, exist_ok=True)
        stale = "".join(f"<!-- {tag} -->\nold\n<!-- /{tag} -->\ntext {tag}\n" for tag in blocks)
        page.write_text("before\n" + stale)
    rep.fill(data, tmp_path)
    readme = (tmp_path / "README.md").read_text()
    assert "old" not in readme and readme.startswith("before\n")
    assert "text REAL-ARMS-TABLE" in readme
    assert "| panda (7) | pose |" in readme  # a row of the summary table
    assert readme.count("<!-- /REAL-ARMS-TABLE -->") == 1
