"""``evaluate-selector`` on any arm (``--mjcf``) and the universal gate beside a robot's own."""

from __future__ import annotations

import json
import shutil
from dataclasses import asdict
from pathlib import Path

import numpy as np
import pytest

from jacobian_ik.envs import GatePolicy
from jacobian_ik.envs.select.env import make_select
from jacobian_ik.models import InvalidInputError, example_arms
from jacobian_ik.train.cli import main
from jacobian_ik.train.commands import selector as command
from jacobian_ik.train.selector import (
    BASELINES,
    AgentRows,
    arm_env_kwargs,
    evaluate_selector,
    portable_path,
    shipped_model,
)

UR5E = example_arms()["ur5e"]
#: Rows of a table without an agent: the oracle, the search and every baseline.
BASELINE_ROWS = ["oracle", "search", *BASELINES]


def _evaluate(capsys, argv: list[str], out: Path) -> tuple[dict, str]:
    """``main(argv + --json out)``: exit 0; the JSON and what was printed."""
    assert main([*argv, "--json", str(out)]) == 0
    return json.loads(out.read_text()), capsys.readouterr().out


def _round_trip(rows) -> list[dict]:
    return json.loads(json.dumps([asdict(r) for r in rows]))


def _fake_universal(tmp_path: Path, monkeypatch, robot: str = "planar3") -> Path:
    """A universal gate directory made of a shipped per-robot agent (model, config, distilled
    gate: its observation fits that robot), where the command looks for the shipped one."""
    folder = tmp_path / "universal"
    folder.mkdir()
    for name in ("model.zip", "config.json", "distilled.json"):
        shutil.copy(shipped_model(robot).with_name(name), folder / name)
    monkeypatch.setattr(command, "universal_model", lambda: folder / "model.zip")
    return folder


def _tiny_ur5e_agent(folder: Path) -> Path:
    """A PPO trained for 64 steps on the UR5e's selector env, saved with a config.json (what a
    universal gate's directory holds)."""
    import torch
    from stable_baselines3 import PPO

    torch.set_num_threads(1)
    folder.mkdir(parents=True, exist_ok=True)
    env = make_select(UR5E, site="tool")
    model = PPO("MlpPolicy", env, n_steps=32, batch_size=32, n_epochs=1, seed=0, device="cpu")
    model.learn(64)
    model.save(folder / "model.zip")
    config = {"robot": "universal", "algo": "ppo", "env_kwargs": {}, "algo_kwargs": {}}
    (folder / "config.json").write_text(json.dumps(config))
    return folder / "model.zip"


def test_portable_path_is_relative_inside_the_checkout(tmp_path) -> None:
    """A file inside the checkout is named relative to it (``/``-separated), one outside by
    its absolute path."""
    assert portable_path(UR5E) == "models/examples/ur5e.xml"
    assert portable_path(tmp_path / "arm.xml") == str((tmp_path / "arm.xml").resolve())


def test_arm_env_kwargs_of_a_name_and_of_a_file() -> None:
    """A registered name stays a name (no backend chosen); a file arm is its spec on its
    compiled chain with the selector defaults scaled by its reach."""
    kwargs, limit = arm_env_kwargs("planar3", {"cost": "flops"})
    assert kwargs == {"cost": "flops", "robot": "planar3"} and limit == 200
    kwargs, limit = arm_env_kwargs(UR5E, None, site="tool", task="pose")
    assert kwargs["backend"] == "chain" and kwargs["robot"].task_name == "pose"
    assert limit == 300
    assert arm_env_kwargs(UR5E, None, backend="mujoco")[0]["backend"] == "mujoco"


def test_library_beside_rows_pair_like_the_agent() -> None:
    """An agent beside the table's (here the transpose gate as a stand-in) gets its own row on
    the same tasks: the transpose row's success and iterations, and the paired counts."""
    env = make_select("planar3")
    gate = GatePolicy.for_env(env, "transpose")
    rows = evaluate_selector(
        "planar3", None, 12, 5, beam=0, beside=[AgentRows("universal", [gate])]
    )
    assert [r.policy for r in rows] == ["universal", "oracle", *BASELINES]
    universal, transpose = rows[0], rows[2]
    assert universal.success == transpose.success
    assert universal.mean_iterations == transpose.mean_iterations
    assert universal.agent_only == 0 and universal.other_only == 0 and universal.seeds == 1


def test_library_refuses_a_model_that_does_not_fit_the_arm() -> None:
    """A model whose observation has another size than the arm's env is refused, naming
    `model` and both sizes."""

    class Stub:
        observation_space = make_select("puma").observation_space

        def predict(self, obs, deterministic=True):
            return np.zeros(len(obs), dtype=int), None

    with pytest.raises(InvalidInputError, match=r"`model` 0 observes 36 entries.* has 39"):
        evaluate_selector(UR5E, Stub(), 3, 0, beam=0, site="tool")


def test_mismatched_model_on_a_file_arm_is_refused_naming_the_sizes(capsys, tmp_path) -> None:
    """`--mjcf ur5e.xml --model <the PUMA's agent>`: exit 2 before any work, one line naming
    --model, the robot it was trained on and both observation sizes."""
    out = tmp_path / "s.json"
    argv = ["evaluate-selector", "--mjcf", str(UR5E), "--model", str(shipped_model("puma"))]
    assert main([*argv, "--json", str(out)]) == 2
    captured = capsys.readouterr()
    assert captured.out == "" and not out.exists()
    line = captured.err.strip().splitlines()[-1]
    assert "--model" in line and "'puma'" in line and "36" in line and "39" in line


def test_file_arm_library_equals_the_command(capsys, tmp_path, monkeypatch) -> None:
    """The library on a file arm gives the rows the command writes, and the JSON names the
    arm portably (the path relative to the checkout, though given absolute); without a
    universal gate (here: hidden) the table has the baselines and says so."""
    monkeypatch.setattr(command, "universal_model", lambda: None)
    argv = ["evaluate-selector", "--mjcf", str(UR5E), "--site", "tool", "--episodes", "8"]
    payload, printed = _evaluate(capsys, [*argv, "--seed", "3", "--beam", "4"], tmp_path / "s.json")
    rows = evaluate_selector(UR5E, None, 8, 3, beam=4, site="tool")
    assert payload["rows"] == _round_trip(rows)
    assert [r["policy"] for r in payload["rows"]] == BASELINE_ROWS
    assert payload["arm"] == {
        "robot": "ur5e",
        "backend": "chain",
        "mjcf": "models/examples/ur5e.xml",
        "site": "tool",
        "task": "position",
    }
    assert payload["model"] is None and payload["note"] == command.NO_UNIVERSAL
    assert command.NO_UNIVERSAL in printed and "/work" not in json.dumps(payload)


@pytest.mark.slow
def test_file_arm_pose_task_writes_every_row(capsys, tmp_path, monkeypatch) -> None:
    """A pose task on a file arm (``--task pose``, MuJoCo's kinematics too): every row,
    finite, and the note (no universal gate: here hidden); the two backends solve the same
    tasks (iterations within half an iteration on average: a threshold may fall otherwise)."""
    monkeypatch.setattr(command, "universal_model", lambda: None)
    argv = ["evaluate-selector", "--mjcf", str(UR5E), "--task", "pose", "--episodes", "6"]
    argv += ["--beam", "4", "--seed", "1000000"]
    payload, printed = _evaluate(capsys, argv, tmp_path / "c.json")
    assert [r["policy"] for r in payload["rows"]] == BASELINE_ROWS
    assert payload["arm"]["task"] == "pose" and payload["note"] == command.NO_UNIVERSAL
    for row in payload["rows"]:
        assert all(np.isfinite(v) for v in row.values() if isinstance(v, float))
    assert "ur5e (models/examples/ur5e.xml, site tool, pose, chain)" in printed
    mujoco, _ = _evaluate(capsys, [*argv, "--backend", "mujoco"], tmp_path / "m.json")
    assert mujoco["arm"]["backend"] == "mujoco"
    for a, b in zip(payload["rows"], mujoco["rows"], strict=True):  # (the same to ~1e-15)
        assert a["success"] == b["success"]
        assert a["mean_iterations"] == pytest.approx(b["mean_iterations"], abs=0.5)


@pytest.mark.slow
def test_file_arm_agent_rows_from_model_and_from_the_universal_gate(
    capsys, tmp_path, monkeypatch
) -> None:
    """An agent whose observation fits the arm: `--model` adds its `agent` row (the library's
    with the same model); the same agent as the shipped universal gate gives the same rows
    without `--model`, and no note."""
    path = _tiny_ur5e_agent(tmp_path / "universal")
    argv = ["evaluate-selector", "--mjcf", str(UR5E), "--episodes", "6", "--beam", "0"]
    given, printed = _evaluate(capsys, [*argv, "--model", str(path)], tmp_path / "g.json")
    assert [r["policy"] for r in given["rows"]] == ["agent", "oracle", *BASELINES]
    assert given["note"] is None and "agent vs best" in printed
    models, _, _ = command.arm_models([path], UR5E, {"site": None, "task": None, "backend": None})
    rows = evaluate_selector(UR5E, models, 6, 1_000_000, beam=0)
    assert given["rows"] == _round_trip(rows)
    monkeypatch.setattr(command, "universal_model", lambda: path)
    shipped, _ = _evaluate(capsys, argv, tmp_path / "u.json")
    assert shipped["rows"] == given["rows"] and shipped["model"] == str(path.resolve())


@pytest.mark.slow
def test_robot_shows_the_universal_gate_beside_its_own(capsys, tmp_path, monkeypatch) -> None:
    """`--robot planar3` with a universal gate shipped (here a copy of the planar3's agent and
    its distilled gate): `universal` and `universal_distilled` rows beside the robot's own,
    equal to them (the same weights on the same tasks), and its summary line."""
    folder = _fake_universal(tmp_path, monkeypatch)
    argv = ["evaluate-selector", "--robot", "planar3", "--episodes", "10", "--beam", "0"]
    payload, printed = _evaluate(capsys, argv, tmp_path / "s.json")
    names = [r["policy"] for r in payload["rows"]]
    assert names == ["agent", "distilled", "universal", "universal_distilled", "oracle", *BASELINES]
    rows = {r["policy"]: r for r in payload["rows"]}
    for own, other in (("agent", "universal"), ("distilled", "universal_distilled")):
        assert {**rows[own], "policy": other} == rows[other]
    assert payload["universal"]["model"] == portable_path(folder / "model.zip")
    assert "universal vs best of" in printed and "agent vs best of" in printed
