"""Training across a pool of arms: the pool, its vector env, its config, its distilled rule."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from jacobian_ik.envs import MethodSelectEnv
from jacobian_ik.models import DEFAULT_ROBOT, InvalidInputError
from jacobian_ik.solvers.complexity import iteration_ops
from jacobian_ik.train import distill as D
from jacobian_ik.train.cli import main
from jacobian_ik.train.configs import TrainConfig
from jacobian_ik.train.pools import POOLS, UNIVERSAL_POOL, Arm, Pool, pool_of
from jacobian_ik.train.rollout import held_out_tasks, load_model, rollout
from jacobian_ik.train.vec_env import make_pool_vec

ARMS = [arm.env_kwargs() for arm in UNIVERSAL_POOL.train]


def test_the_universal_pool_holds_two_example_arms_out() -> None:
    """Training and held-out arms are disjoint; at least two example arms (files) are held
    out; every arm builds its selector env with one observation size, from a file shipped in
    the package or a registered robot."""
    train = {a.name for a in UNIVERSAL_POOL.train}
    held = {a.name for a in UNIVERSAL_POOL.held_out}
    assert not train & held and len([a for a in UNIVERSAL_POOL.held_out if "/" in a.robot]) >= 2
    assert {"planar3", "planar4", "puma", "scara"} <= train
    sizes = set()
    for arm in UNIVERSAL_POOL.arms:
        kwargs, limit = arm.env_kwargs()
        env = MethodSelectEnv(**kwargs)
        sizes.add(env.observation_space.shape)
        assert limit > 0 and kwargs["observation"] == "agnostic"
        if "/" in arm.robot:
            assert Path(arm.source).is_file()
    assert sizes == {(17,)}
    assert pool_of("universal") is POOLS["universal"] is UNIVERSAL_POOL


def test_a_bad_pool_is_refused_naming_it() -> None:
    with pytest.raises(InvalidInputError, match="unknown pool 'nope'; known: universal"):
        pool_of("nope")
    with pytest.raises(InvalidInputError, match="named twice"):
        Pool("p", (Arm("a", "planar3"), Arm("a", "planar4")))
    with pytest.raises(InvalidInputError, match="no training arm"):
        Pool("p", ())
    with pytest.raises(InvalidInputError, match="has no arm 'x'"):
        UNIVERSAL_POOL.arm("x")


def _replay(env, steps: int, seed: int) -> list[tuple[np.ndarray, ...]]:
    rng = np.random.default_rng(seed)
    env.seed(11)
    out = [(env.reset(),)]
    for _ in range(steps):
        obs, reward, done, infos = env.step(rng.integers(0, 2, size=env.num_envs))
        terminal = [i.get("terminal_observation", np.zeros(1)) for i in infos]
        out.append((obs, reward, done, np.concatenate(terminal)))
    env.close()
    return out


def test_the_pooled_native_env_replays_dummy_vec_env_of_single_envs() -> None:
    """The pool's native vector env (each arm's compiled vector env side by side) gives, step by
    step with autoresets, what SB3's DummyVecEnv of the same single envs gives."""
    arms = [ARMS[0], ARMS[2], ARMS[5]]  # planar3, puma, arm7: three sizes of n and m
    native = _replay(make_pool_vec(arms, 2, 0, native=True), 400, 3)
    dummy = _replay(make_pool_vec(arms, 2, 0, native=False), 400, 3)
    assert sum(int(step[2].sum()) for step in native[1:]) > 6  # episodes ended and restarted
    for a, b in zip(native, dummy, strict=True):
        for x, y in zip(a, b, strict=True):
            np.testing.assert_array_equal(x, y)


def test_pool_and_robot_are_one_or_the_other() -> None:
    config = TrainConfig(robot=None, pool="universal")
    config.settle()
    assert config.env_kwargs == {"observation": "agnostic"} and config.trained_on == "universal"
    with pytest.raises(InvalidInputError, match="--robot puma and --pool universal: give one"):
        TrainConfig(robot="puma", pool="universal").settle()
    bad = TrainConfig(robot=None, pool="universal", env_kwargs={"observation": "robot"})
    with pytest.raises(InvalidInputError, match="--observation robot with --pool"):
        bad.settle()
    alone = TrainConfig(robot=None)
    alone.settle()
    assert alone.robot == DEFAULT_ROBOT


@pytest.mark.parametrize(
    ("argv", "named"),
    [
        (["--pool", "universal", "--robot", "puma"], "give one"),
        (["--pool", "universal", "--observation", "robot"], "--observation robot"),
        (["--pool", "nope"], "--pool"),
        (["--pool", "universal", "--n-envs", "1024", "--seed", "1000"], "`n_envs`: 9216 envs"),
    ],
)
def test_train_refuses_a_bad_pool_before_any_work(tmp_path, capsys, argv, named) -> None:
    out = tmp_path / "run"
    assert main(["train", *argv, "--timesteps", "64", "--out", str(out)]) == 2
    assert named in capsys.readouterr().err and not out.exists()


def test_distilled_across_arms_recovers_a_cosine_rule_within_every_budget() -> None:
    """An agent that takes mLM when ``cosine[mlm] > 0.95`` (else the transpose), distilled
    across two arms of different size: the tree tests that feature near that threshold, costs
    the same on both arms and fits the smaller budget."""
    arms = []
    for kwargs, limit in (ARMS[0], ARMS[7]):  # planar3 (n 3, m 2) and panda (n 7, m 3)
        env = MethodSelectEnv(**kwargs)
        tasks = held_out_tasks(env, 40, D.DISTILL_SEED)
        arms.append(D.DistillArm(env, tasks, held_out_tasks(env, 20, 500_000), limit))
    layout = arms[0].env.core.layout
    cosine = layout.slices["cosine"].start + 1  # the index of cosine[mlm]

    class Agent:
        def predict(self, obs, deterministic=True):
            return (np.asarray(obs)[..., cosine] > 0.95).astype(np.int64), None

    budgets = [D.decision_budget(a.env) for a in arms]
    assert budgets == [
        iteration_ops("transpose", 3, 2) // 10,
        iteration_ops("transpose", 7, 3) // 10,
    ]
    gate, _ = D.distill_arms(arms, Agent(), min(budgets), depths=(1, 2), rounds=1)
    assert gate.ops <= min(budgets)
    assert "cosine[mlm]" in {gate.names[f] for f in gate.feature if f >= 0}
    for arm in arms:
        gate.check_env(arm.env)  # the same cost on both arms
        seen = D.collect(arm.env, Agent(), arm.validation, arm.max_steps)
        agree = np.mean(gate.predict(seen)[0] == Agent().predict(seen)[0])
        assert agree > 0.97
    with pytest.raises(InvalidInputError, match="observes other features"):
        robot_env = MethodSelectEnv(robot="planar3")
        other = D.DistillArm(robot_env, arms[0].tasks, arms[0].validation, 200)
        D.distill_arms([arms[0], other], Agent(), 4, depths=(1,), rounds=1)


def test_the_pools_budget_is_its_smallest_arms() -> None:
    budget = D.pool_budget("universal")
    each = [
        D.decision_budget(MethodSelectEnv(**arm.env_kwargs()[0])) for arm in POOLS["universal"].arms
    ]
    assert budget == min(each) == iteration_ops("transpose", 3, 2) // 10


@pytest.mark.slow
def test_train_distill_and_evaluate_a_pool_agent_on_a_held_out_arm(tmp_path, capsys) -> None:
    """``train --pool`` writes a model that loads from its config alone and acts on every arm;
    ``distill`` of it distils across the pool (its record names the pool and its arms);
    ``evaluate-selector --mjcf`` of a held-out arm with it prints the agent and distilled rows."""
    out = tmp_path / "u"
    argv = ["train", "--pool", "universal", "--timesteps", "600", "--n-envs", "1"]
    argv += ["--eval-freq", "300", "--eval-episodes", "3", "--no-progress", "--out", str(out)]
    assert main(argv) == 0
    assert "on universal" in capsys.readouterr().out
    config = json.loads((out / "config.json").read_text())
    assert config["pool"] == "universal" and config["robot"] is None
    assert config["env_kwargs"] == {"observation": "agnostic"}
    assert config["command"].startswith("jacobian-ik train --pool universal")
    model, _ = load_model(out / "model.zip")
    for kwargs, limit in ARMS:
        env = MethodSelectEnv(**kwargs)
        res = rollout(env, model, held_out_tasks(env, 2, 1_000_000), limit)
        assert np.isfinite(res["iterations"]).all()
    path = str(out / "model.zip")
    assert main(["distill", "--model", path, "--tasks", "4", "--validation-episodes", "3",
                 "--rounds", "1"]) == 0  # fmt: skip
    record = json.loads((out / "distilled.json").read_text())
    assert record["pool"] == "universal" and record["arms"] == [
        a.name for a in UNIVERSAL_POOL.train
    ]
    assert record["ops"] <= record["max_ops"] == D.pool_budget("universal")
    capsys.readouterr()
    youbot = UNIVERSAL_POOL.arm("youbot")
    report = tmp_path / "y.json"
    argv = ["evaluate-selector", "--mjcf", str(youbot.source), "--model", path]
    assert main([*argv, "--episodes", "5", "--beam", "0", "--json", str(report)]) == 0
    rows = [r["policy"] for r in json.loads(report.read_text())["rows"]]
    assert rows[:2] == ["agent", "distilled"]


def test_the_shipped_universal_gate_acts_on_every_arm_of_its_pool() -> None:
    """``train/agents/universal/`` holds a pool model (its config names the pool and the
    agnostic observation), its distilled gate within the pool's smallest budget, and both load
    on every arm, the held-out ones included; on 100 test tasks of each held-out arm the gate
    and its tree solve at least as many as the transpose less 2 points, in fewer iterations."""
    from jacobian_ik.train.loading import arm_models, distilled_gates
    from jacobian_ik.train.selector import evaluate_selector, universal_model

    path = universal_model()
    assert path is not None
    config = json.loads(path.with_name("config.json").read_text())
    assert config["pool"] == "universal" and config["env_kwargs"] == {"observation": "agnostic"}
    (gate,) = distilled_gates([path]) or [None]
    assert gate is not None and gate.ops <= D.pool_budget("universal")
    for arm in UNIVERSAL_POOL.arms:
        where = {"site": arm.site, "task": arm.task, "backend": None}
        models, _, _ = arm_models([path], arm.source, where)
        gate.check_env(MethodSelectEnv(**arm.env_kwargs()[0]))
        assert len(models) == 1
    for arm in UNIVERSAL_POOL.held_out:
        where = {"site": arm.site, "task": arm.task, "backend": None}
        models, kwargs, _ = arm_models([path], arm.source, where)
        rows = evaluate_selector(
            arm.source, models, 100, 1_000_000, kwargs["env_kwargs"], ("transpose", "mlm"),
            beam=0, distilled=[gate], site=arm.site,
        )  # fmt: skip
        by = {r.policy: r for r in rows}
        for name in ("agent", "distilled"):
            assert by[name].success >= by["transpose"].success - 0.02, (arm.name, name)
            assert by[name].mean_iterations < by["transpose"].mean_iterations, (arm.name, name)


def test_evaluate_selector_on_a_held_out_arm_uses_the_shipped_gate(tmp_path, capsys) -> None:
    """``evaluate-selector --mjcf`` without ``--model``: the shipped universal gate's agent and
    distilled rows (paired with the transpose and the oracle), the model named portably, no
    note."""
    gen3 = UNIVERSAL_POOL.arm("gen3")
    report = tmp_path / "g.json"
    argv = ["evaluate-selector", "--mjcf", str(gen3.source), "--site", "tool"]
    assert main([*argv, "--episodes", "12", "--beam", "0", "--json", str(report)]) == 0
    printed = capsys.readouterr().out
    payload = json.loads(report.read_text())
    names = [r["policy"] for r in payload["rows"]]
    assert names[:3] == ["agent", "distilled", "oracle"] and "pinv" in names
    assert payload["model"] == "train/agents/universal/model.zip" and payload["note"] is None
    agent = payload["rows"][0]
    assert set(agent["paired"]) == {"transpose", "oracle"}
    assert "agent minus oracle task by task" in printed


def test_a_pool_model_on_a_robot_and_its_refusals(tmp_path, capsys) -> None:
    """``evaluate-selector --robot R --model`` takes a pool's model (it fits any arm: the same
    rows as the shipped gate beside the robot's own); ``distill --robot`` with a pool's model
    and a sweep whose pool envs run past the training seeds are refused before any work,
    naming the option; ``--observation robot`` is the default, recorded as such."""
    from jacobian_ik.train.selector import universal_model

    path = universal_model()
    report = tmp_path / "p.json"
    argv = ["evaluate-selector", "--robot", "planar3", "--model", str(path), "--episodes", "8"]
    assert main([*argv, "--beam", "0", "--json", str(report)]) == 0
    rows = {r["policy"]: r for r in json.loads(report.read_text())["rows"]}
    assert {**rows["agent"], "policy": "universal"} == rows["universal"]
    capsys.readouterr()
    before = path.with_name("distilled.json").read_bytes()
    assert main(["distill", "--robot", "puma", "--model", str(path)]) == 2
    assert "--robot puma with a pool's model" in capsys.readouterr().err
    assert path.with_name("distilled.json").read_bytes() == before
    out = tmp_path / "never"
    argv = ["sweep", "--pool", "universal", "--seeds", "800", "--n-envs", "1024"]
    assert main([*argv, "--out", str(out)]) == 2
    assert "(1024 per arm x 9 arms)" in capsys.readouterr().err and not out.exists()
    config = TrainConfig(robot="puma", env_kwargs={"observation": "robot"})
    config.settle()
    assert config.env_kwargs == {}


def test_the_command_line_parser_imports_no_env_nor_training_library() -> None:
    """Building the parser (``--help`` and every usage error) imports neither the envs nor
    gymnasium, numba or torch: the pool table it reads imports them only when an arm is built."""
    import subprocess
    import sys

    code = (
        "import sys; from jacobian_ik.train.cli import build_parser; build_parser(); "
        "print(sorted({m.split('.')[0] if not m.startswith('jacobian_ik.') else "
        "'.'.join(m.split('.')[:2]) for m in sys.modules}))"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    loaded = set(eval(done.stdout))  # a printed list of module names
    assert not loaded & {"jacobian_ik.envs", "gymnasium", "numba", "torch", "stable_baselines3"}
