"""``jacobian-ik sweep`` on a local Ray, and ``evaluate-selector`` over a sweep's seeds."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("ray")
pytest.importorskip("stable_baselines3")

from jacobian_ik.train.configs import TrainConfig
from jacobian_ik.train.rollout import bootstrap_interval as _interval
from jacobian_ik.train.selector import _oracle
from jacobian_ik.train.sweep import run_sweep

TINY = ["--timesteps", "2048", "--n-envs", "4", "--eval-freq", "1024", "--eval-episodes", "4"]
TINY += ["--validation-episodes", "10"]


def _cli(*argv: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "jacobian_ik.train.cli", *argv],
        capture_output=True,
        text=True,
        timeout=900,
    )


@pytest.mark.slow
def test_sweep_end_to_end_resumes_and_feeds_evaluate_selector(tmp_path) -> None:
    """Two seeds on a local Ray write both runs as ``train`` does and ``sweep.json``; the same
    command again skips them; ``evaluate-selector`` over the robot's directory prints and writes
    the pooled agent row with intervals and the oracle row."""
    out = tmp_path / "sweep"
    done = _cli("sweep", "--robot", "planar3", "--seeds", "2", *TINY, "--out", str(out))
    assert done.returncode == 0, done.stderr
    records = json.loads((out / "sweep.json").read_text())
    assert [(r["robot"], r["seed"], r["status"]) for r in records] == [
        ("planar3", 0, "done"),
        ("planar3", 1, "done"),
    ]
    for r in records:  # every seed scored on the same validation tasks
        assert 0.0 <= r["validation_success"] <= 1.0
        assert 0 < r["validation_mean_iterations"] <= 200
    for seed in (0, 1):
        run = out / "planar3" / f"seed{seed}"
        config = json.loads((run / "config.json").read_text())
        assert (run / "model.zip").is_file() and config["seed"] == seed
        assert config["timesteps"] == 2048 and config["command"].startswith("jacobian-ik train")
    again = _cli("sweep", "--robot", "planar3", "--seeds", "2", *TINY, "--out", str(out))
    assert again.returncode == 0, again.stderr
    resumed = json.loads((out / "sweep.json").read_text())
    assert [r["status"] for r in resumed] == ["skipped"] * 2
    assert [r["validation_success"] for r in resumed] == [r["validation_success"] for r in records]
    report = tmp_path / "eval.json"
    argv = ["evaluate-selector", "--robot", "planar3", "--model", str(out / "planar3")]
    shown = _cli(*argv, "--episodes", "30", "--json", str(report))
    assert shown.returncode == 0, shown.stderr
    assert "agent (2 seeds)" in shown.stdout and "oracle" in shown.stdout
    rows = {row["policy"]: row for row in json.loads(report.read_text())["rows"]}
    agent = rows["agent"]
    assert agent["seeds"] == 2 and agent["iqm_iterations"] is not None
    low, high = agent["success_ci"]
    assert low <= agent["success"] <= high
    low, high = agent["mean_iterations_ci"]
    assert low <= agent["mean_iterations"] <= high
    assert agent["agent_only"] is not None and agent["compared_with"] in rows
    assert rows["oracle"]["success"] >= max(rows["transpose"]["success"], rows["mlm"]["success"])


@pytest.mark.slow
def test_a_failed_trial_is_recorded_with_its_error(tmp_path) -> None:
    """A trial that raises is a record with status "error" and the error, not a gap."""
    import ray

    template = TrainConfig(robot="planar3", timesteps=512, n_envs=2, eval_freq=512)
    template.algo_kwargs = {"no_such_option": 1}
    try:
        records = run_sweep(template, ["planar3"], 1, tmp_path, cpus_per_trial=1)
    finally:
        ray.shutdown()
    assert [(r.seed, r.status) for r in records] == [(0, "error")]
    assert "no_such_option" in records[0].error
    saved = json.loads((tmp_path / "sweep.json").read_text())
    assert saved[0]["status"] == "error" and "no_such_option" in saved[0]["error"]


def test_oracle_takes_the_better_method_per_task() -> None:
    """Solved beats unsolved; between equals, fewer iterations; ties keep the first."""
    a = {"success": np.array([1, 0, 1, 1], bool), "iterations": np.array([10, 200, 30, 7])}
    b = {"success": np.array([0, 1, 1, 1], bool), "iterations": np.array([5, 50, 20, 7])}
    best = _oracle(a, b)
    np.testing.assert_array_equal(best["success"], [1, 1, 1, 1])
    np.testing.assert_array_equal(best["iterations"], [10, 50, 20, 7])


def test_interval_reflects_seed_and_task_spread() -> None:
    """A constant matrix has a zero-width interval; seeds that disagree widen it far beyond
    what the tasks alone give (rows 0 and 1: the interval spans most of [0, 1])."""
    assert _interval(np.full((3, 50), 0.7)) == pytest.approx((0.7, 0.7))
    split = np.vstack([np.zeros(200), np.ones(200)])
    low, high = _interval(split)
    assert low <= 0.05 and high >= 0.95
    rng = np.random.default_rng(0)
    tasks_only = (rng.random((5, 400)) < 0.5).astype(float)
    low, high = _interval(tasks_only)
    assert 0.42 < low < 0.5 < high < 0.58
