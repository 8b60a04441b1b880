"""The distilled gate: its tree equals scikit-learn's, its cost count, its file, its row."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from jacobian_ik.envs import SELECT_DEFAULTS, MethodSelectEnv
from jacobian_ik.models import InvalidInputError
from jacobian_ik.solvers.complexity import iteration_ops
from jacobian_ik.train import distill as D
from jacobian_ik.train.cli import main
from jacobian_ik.train.rollout import held_out_tasks, rollout
from jacobian_ik.train.selector import evaluate_selector, shipped_model

pytest.importorskip("sklearn")


def _data(env: MethodSelectEnv, n: int = 3000) -> tuple[np.ndarray, np.ndarray]:
    """Observations inside the space and a label that depends on two of them."""
    rng = np.random.default_rng(7)
    space = env.observation_space
    x = rng.uniform(space.low, space.high, size=(n, space.shape[0])).astype(np.float32)
    y = ((x[:, 0] > 0.2) ^ (x[:, 3] < -0.5)).astype(np.int64)
    return x, y


def test_tree_decides_as_scikit_learn() -> None:
    """The numpy tree (pruned, remapped to observation indices) acts as the fitted
    DecisionTreeClassifier on the same features, also after a JSON round trip."""
    from sklearn.tree import DecisionTreeClassifier

    env = MethodSelectEnv(robot="planar3")
    x, y = _data(env)
    allowed = np.array([0, 2, 3, 9])
    cost = np.zeros(x.shape[1], dtype=int)
    gate = D._fit_tree(x, y, allowed, 4, D.feature_names(env.core.layout, env.methods), cost)
    ref = DecisionTreeClassifier(max_depth=4, random_state=0, min_samples_leaf=20)
    ref.fit(x[:, allowed], y)
    probe = _data(env, 2000)[0][::-1].copy()
    np.testing.assert_array_equal(gate.predict(probe)[0], ref.predict(probe[:, allowed]))
    again = D.DistilledGate.from_json(json.loads(json.dumps(gate.to_json())))
    np.testing.assert_array_equal(again.predict(probe)[0], gate.predict(probe)[0])
    assert int(gate.predict(probe[0])[0]) == int(ref.predict(probe[:1, allowed])[0])
    assert (gate.feature >= 0).sum() < (ref.tree_.feature >= 0).sum() or gate.feature.size == (
        ref.tree_.node_count
    )


def test_pruning_removes_tests_whose_sides_agree() -> None:
    """Two leaves with the same action under one test collapse; the decisions stay."""
    feature = np.array([0, 1, -1, -1, -1])
    threshold = np.array([0.0, 0.5, 0, 0, 0], dtype=np.float32)
    left, right = np.array([1, 2, -1, -1, -1]), np.array([4, 3, -1, -1, -1])
    action = np.array([0, 1, 1, 1, 0])
    f, _, lo, hi, a = D._pruned(feature, threshold, left, right, action)
    assert f.tolist() == [0, -1, -1] and a[lo[0]] == 1 and a[hi[0]] == 0


def test_decision_cost_is_the_worst_path_with_each_feature_once() -> None:
    """Root on feature 0 (extra 2); its right side tests feature 1 (extra 0) and again
    feature 0 below: worst path = (1 + 2) + (1 + 0) + 1 = 5, counted by hand."""
    feature = np.array([0, -1, 1, 0, -1, -1, -1])
    left = np.array([1, -1, 3, 4, -1, -1, -1])
    right = np.array([2, -1, 6, 5, -1, -1, -1])
    assert D._path_ops(feature, left, right, np.array([2, 0])) == 5
    assert D._path_ops(np.array([-1]), np.array([-1]), np.array([-1]), np.array([2])) == 0


def test_feature_costs_follow_the_layout() -> None:
    env = MethodSelectEnv(robot="puma")
    lay, ops = env.core.layout, D.feature_ops(env.core.layout, env.robot.n)
    assert ops[lay.slices["log_error"]].tolist() == [0]
    assert set(ops[lay.slices["cosine"]]) == {2}
    assert set(ops[lay.slices["offdiag"]]) == {2 * env.robot.n + 1}
    assert set(ops[lay.slices["cos"]]) == {-1}  # (a transcendental: not offered)
    names = D.feature_names(lay, env.methods)
    assert len(names) == lay.size and "cosine[mlm]" in names and "log_error" in names


def test_distill_keeps_the_budget_and_its_row() -> None:
    """A distilled gate of the shipped planar3 agent costs at most 10 % of a transpose
    iteration, acts in the action space on every visited state, and gets its row."""
    from jacobian_ik.train.rollout import load_model

    robot = "planar3"
    env = MethodSelectEnv(robot=robot)
    limit = SELECT_DEFAULTS[robot].max_episode_steps
    agent, _ = load_model(shipped_model(robot))
    budget = D.decision_budget(env)
    assert budget == iteration_ops("transpose", env.robot.n, env.robot.m) // 10
    tasks = held_out_tasks(env, 60, D.DISTILL_SEED)
    val = held_out_tasks(env, 30, 500_000)
    gate, records = D.distill(env, agent, tasks, val, limit, budget, depths=(1, 2), rounds=2)
    assert gate.ops <= budget and records and all(r["ops"] <= budget for r in records)
    seen = D.collect(env, gate, val, limit)
    assert set(np.unique(gate.predict(seen)[0])) <= {0, 1}
    out = rollout(env, gate, val, limit, "all")
    assert np.isfinite(out["ops"]).all()
    rows = evaluate_selector(robot, agent, 30, 3_000_000, beam=0, distilled=[gate])
    row = next(r for r in rows if r.policy == "distilled")
    assert row.network_flops_per_step == gate.ops


def test_bad_gate_file_is_refused(tmp_path: Path) -> None:
    path = tmp_path / "distilled.json"
    path.write_text(json.dumps({"feature": [0]}))
    with pytest.raises(InvalidInputError, match="not a distilled gate"):
        D.load_distilled(path)
    with pytest.raises(InvalidInputError, match="no distilled gate"):
        D.load_distilled(tmp_path / "missing.json")


@pytest.mark.slow
def test_cli_distill_then_evaluate(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """``distill`` writes distilled.json beside a model; ``evaluate-selector`` then prints and
    writes a distilled row."""
    src = shipped_model("planar3")
    model = tmp_path / "seed0" / "model.zip"
    model.parent.mkdir()
    shutil.copy(src, model)
    shutil.copy(src.with_name("config.json"), model.with_name("config.json"))
    args = ["--robot", "planar3", "--model", str(model), "--tasks", "40"]
    assert main(["distill", *args, "--validation-episodes", "20", "--rounds", "1"]) == 0
    data = json.loads(model.with_name("distilled.json").read_text())
    assert data["ops"] <= data["max_ops"] and data["rules"]
    out = tmp_path / "rows.json"
    argv = ["evaluate-selector", "--robot", "planar3", "--model", str(model)]
    assert main([*argv, "--episodes", "20", "--beam", "0", "--json", str(out)]) == 0
    rows = {r["policy"]: r for r in json.loads(out.read_text())["rows"]}
    assert rows["distilled"]["network_flops_per_step"] == data["ops"]
    assert "distilled" in capsys.readouterr().out


def test_tests_outside_the_bounds_are_removed() -> None:
    """A threshold at the feature's upper bound always goes left, one below its lower bound
    always right: both tests go, the cost is recounted, the decisions on in-bound inputs stay."""
    feature = np.array([0, 1, -1, -1, -1])
    threshold = np.array([0.0, 1.0, 0, 0, 0], dtype=np.float32)
    left, right = np.array([1, 2, -1, -1, -1]), np.array([4, 3, -1, -1, -1])
    action = np.array([0, 1, 1, 0, 0])
    gate = D.DistilledGate(feature, threshold, left, right, action, ("a", "b"), 9)
    low, high = np.array([-1.0, -1.0], np.float32), np.array([1.0, 1.0], np.float32)
    simple = D._simplified(gate, low, high, np.array([0, 5]))
    assert simple.feature.tolist() == [0, -1, -1] and simple.ops == 1
    x = np.random.default_rng(0).uniform(-1, 1, (500, 2)).astype(np.float32)
    np.testing.assert_array_equal(simple.predict(x)[0], gate.predict(x)[0])


def test_tests_the_path_decides_are_removed() -> None:
    """Below ``x0 <= 0.3``, a test ``x0 <= 0.3`` again (or ``x0 <= 0.5``) always goes left."""
    feature = np.array([0, 0, -1, 0, -1, -1, -1])
    threshold = np.array([0.3, 0.3, 0, 0.5, 0, 0, 0], dtype=np.float32)
    left, right = np.array([1, 2, -1, 4, -1, -1, -1]), np.array([6, 3, -1, 5, -1, -1, -1])
    action = np.array([0, 0, 1, 0, 0, 1, 0])
    f, t, lo, hi, a = D._pruned(feature, threshold, left, right, action)
    assert f.tolist() == [0, -1, -1] and a[lo[0]] == 1 and a[hi[0]] == 0
    gate = D.DistilledGate(feature, threshold, left, right, action, ("x0",), 0)
    simple = D.DistilledGate(f, t, lo, hi, a, ("x0",), 0)
    x = np.random.default_rng(1).uniform(-1, 1, (400, 1)).astype(np.float32)
    np.testing.assert_array_equal(simple.predict(x)[0], gate.predict(x)[0])
