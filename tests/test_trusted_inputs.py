"""Files the package loads are checked or rebuilt, never trusted: model.zip's pickled entries are
not unpickled, the reach normaliser is JSON, distilled.json is validated against its format and
tied to its model, and malformed configs are usage errors before any work."""

from __future__ import annotations

import base64
import contextlib
import json
import pickle
import shutil
import zipfile
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from jacobian_ik.envs import ENV_IDS, MethodSelectEnv
from jacobian_ik.models import InvalidInputError
from jacobian_ik.train import distill as D
from jacobian_ik.train import reach_training as R
from jacobian_ik.train.cli import main
from jacobian_ik.train.rollout import REBUILT_ENTRIES, load_model, pickled_entries
from jacobian_ik.train.selector import shipped_model

MODELS = Path(__file__).resolve().parents[1] / "train" / "agents"


class _Payload:
    """Unpickling this object creates the file ``marker`` (what a crafted model.zip would run)."""

    def __init__(self, marker: Path) -> None:
        self.marker = str(marker)

    def __reduce__(self) -> tuple[Any, ...]:
        return (open, (self.marker, "w"))


def _copy_run(src: Path, dst: Path) -> Path:
    """A shipped run's files (model.zip, config.json, the rest) in ``dst``; its model path."""
    shutil.copytree(src, dst)
    return dst / "model.zip"


def _plant(model: Path, key: str, marker: Path) -> None:
    """Replace (or add) the entry ``key`` of the zip's ``data`` by a pickle that creates
    ``marker`` when unpickled."""
    with zipfile.ZipFile(model) as z:
        members = {name: z.read(name) for name in z.namelist()}
    data = json.loads(members["data"])
    data[key] = {
        ":type:": "<class 'builtins.object'>",
        ":serialized:": base64.b64encode(pickle.dumps(_Payload(marker))).decode(),
    }
    members["data"] = json.dumps(data).encode()
    with zipfile.ZipFile(model, "w") as z:
        for name, content in members.items():
            z.writestr(name, content)


CASES = [
    ("planar3", "lr_schedule"),
    ("planar3", "observation_space"),
    ("planar3", "policy_class"),
    ("scara", "clip_range"),
    ("reach-planar3", "train_freq"),
    ("reach-scara", "action_space"),
]


@pytest.mark.parametrize(("run", "key"), CASES)
def test_a_pickled_entry_of_a_model_zip_is_not_unpickled(tmp_path: Path, run: str, key: str):
    """A model.zip whose pickled entry runs code when unpickled (it does: SB3's own load
    creates the marker) loads without running it, and acts as the untouched model."""
    from jacobian_ik.train.algos import algo_class

    model = _copy_run(MODELS / run, tmp_path / run)
    marker = tmp_path / "ran"
    _plant(model, key, marker)
    config = json.loads(model.with_name("config.json").read_text())
    with contextlib.suppress(Exception):  # the payload is live: SB3's load runs it
        algo_class(config["algo"]).load(str(model), device="cpu")
    assert marker.is_file()
    marker.unlink()
    if run.startswith("reach-"):
        agent = R.load_reach_agent(model)[0]
        reference = R.load_reach_agent(MODELS / run / "model.zip")[0]
        env = R.reach_env(config, "config")
    else:
        agent, reference = load_model(model)[0], load_model(MODELS / run / "model.zip")[0]
        env = MethodSelectEnv(robot=run)
    assert not marker.exists()
    obs = np.stack([env.reset(seed=s)[0] for s in range(20)])
    same = agent.predict(obs, deterministic=True)[0], reference.predict(obs, deterministic=True)[0]
    np.testing.assert_array_equal(*same)


def test_an_unknown_pickled_entry_is_refused(tmp_path: Path):
    """A pickled entry that SB3's own files do not have is refused by name, not unpickled."""
    model = _copy_run(MODELS / "planar3", tmp_path / "run")
    _plant(model, "evil", tmp_path / "ran")
    with pytest.raises(InvalidInputError, match="evil"):
        load_model(model)
    assert not (tmp_path / "ran").exists()


def test_every_pickled_entry_of_the_shipped_models_is_rebuilt():
    """Each shipped model.zip's pickled entries are all among those rebuilt (so loading one
    unpickles nothing), and each rebuilt space equals the one SB3 would unpickle."""
    from jacobian_ik.train.algos import algo_class

    runs = sorted(p.parent for p in MODELS.glob("*/model.zip"))
    assert len(runs) == 9  # four selectors, four reach agents, the universal gate
    for run in runs:
        assert set(pickled_entries(run / "model.zip")) <= set(REBUILT_ENTRIES), run
        config = json.loads((run / "config.json").read_text())
        ours = (
            R.load_reach_agent(run / "model.zip")[0].model
            if "control" in config
            else load_model(run / "model.zip")[0]
        )
        theirs = algo_class(config["algo"]).load(str(run / "model.zip"), device="cpu")
        assert ours.observation_space == theirs.observation_space, run
        assert ours.action_space == theirs.action_space, run
        assert ours.lr_schedule(0.5) == theirs.lr_schedule(0.5), run
        if hasattr(theirs, "clip_range"):
            assert ours.clip_range(0.5) == theirs.clip_range(0.5), run
        if hasattr(theirs, "train_freq"):
            assert ours.train_freq == theirs.train_freq, run


def test_no_pickle_is_shipped_and_the_json_normaliser_round_trips(tmp_path: Path):
    """No .pkl is shipped; every reach agent has its vecnormalize.json; a VecNormalize with
    gathered statistics written as JSON (or pickled by SB3 and read with the opt-in) normalises
    observations bit for bit as the original."""
    import gymnasium as gym
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import VecNormalize

    assert not list(MODELS.rglob("*.pkl"))
    assert all((p.parent / R.NORMALIZER_FILE).is_file() for p in MODELS.glob("reach-*/model.zip"))
    vec = VecNormalize(make_vec_env(ENV_IDS["planar3"], n_envs=2, seed=0), gamma=0.8)
    vec.reset()
    rng = np.random.default_rng(0)
    for _ in range(30):
        vec.step(rng.uniform(-1, 1, (2, vec.action_space.shape[0])).astype(np.float32))
    assert not np.allclose(vec.obs_rms.mean, 0)
    env = gym.make(ENV_IDS["planar3"])
    obs = np.stack([env.reset(seed=s)[0] for s in range(50)]) * 20
    loaded = R.load_normalizer(R.save_normalizer(vec, tmp_path / "v.json"), env)
    vec.save(str(tmp_path / "v.pkl"))
    pickled = R.load_pickled_normalizer(tmp_path / "v.pkl", env)
    for other in (loaded, pickled):
        np.testing.assert_array_equal(other.normalize_obs(obs), vec.normalize_obs(obs))
        assert other.normalize_obs(obs).dtype == vec.normalize_obs(obs).dtype


def test_a_pickled_normaliser_is_read_only_when_allowed(tmp_path: Path):
    """Beside a model with only the old vecnormalize.pkl, load_reach_agent refuses (naming the
    pickle) without unpickling it; with allow_pickle=True it reads it; convert_normalizer
    writes the JSON that then loads by default, acting alike."""
    model = _copy_run(MODELS / "reach-scara", tmp_path / "run")
    shipped = R.load_reach_agent(model)[0]
    (tmp_path / "run" / R.NORMALIZER_FILE).unlink()
    with (tmp_path / "run" / "vecnormalize.pkl").open("wb") as f:
        pickle.dump(_Payload(tmp_path / "ran"), f)
    with pytest.raises(InvalidInputError, match=r"pickle vecnormalize\.pkl.*convert_normalizer"):
        R.load_reach_agent(model)
    assert not (tmp_path / "ran").exists()
    shipped.normalizer.save(str(tmp_path / "run" / "vecnormalize.pkl"))  # a genuine one
    allowed = R.load_reach_agent(model, allow_pickle=True)[0]
    R.convert_normalizer(model)
    converted = R.load_reach_agent(model)[0]
    config = json.loads(model.with_name("config.json").read_text())
    obs = np.stack([R.reach_env(config, "c").reset(seed=s)[0] for s in range(20)])
    for agent in (allowed, converted):
        np.testing.assert_array_equal(agent.predict(obs)[0], shipped.predict(obs)[0])


def _spoil_normaliser(data: dict[str, Any], how: str) -> Any:
    bad = json.loads(json.dumps(data))
    if how == "nan":
        bad["obs_rms"]["mean"][0] = float("nan")
    elif how == "shape":
        bad["obs_rms"]["var"] = bad["obs_rms"]["var"][:-1]
    elif how == "negative var":
        bad["obs_rms"]["var"][0] = -1.0
    elif how == "missing":
        del bad["clip_obs"]
    elif how == "type":
        bad["norm_obs"] = "yes"
    elif how == "format":
        bad["format"] = "pickle"
    return bad


@pytest.mark.parametrize(
    "how", ["nan", "shape", "negative var", "missing", "type", "format", "", "{", "[" * 100_000]
)
def test_a_corrupted_normaliser_is_a_usage_error(tmp_path: Path, how: str):
    """A corrupted vecnormalize.json (bad values, wrong shape, missing field, not JSON, empty,
    deeply nested) is an InvalidInputError naming the file, and exit 2 from evaluate."""
    model = _copy_run(MODELS / "reach-planar3", tmp_path / "run")
    path = tmp_path / "run" / R.NORMALIZER_FILE
    if how in ("", "{") or how.startswith("["):
        path.write_text(how)
    else:
        path.write_text(json.dumps(_spoil_normaliser(json.loads(path.read_text()), how)))
    with pytest.raises(InvalidInputError, match=R.NORMALIZER_FILE):
        R.load_reach_agent(model)
    argv = ["evaluate", "--robot", "planar3", "--episodes", "1", "--model", str(model)]
    assert main(argv) == 2


@pytest.mark.parametrize(
    "change",
    [
        "not json",
        "[]",
        {"robot": "pumma"},
        {"control": 5},
        {"max_episode_steps": -1},
        {"controller": "nonsense"},
        {"tolerance": "tight"},
        {"normalize": "yes"},
    ],
)
def test_a_malformed_reach_config_is_a_usage_error(tmp_path: Path, change: Any):
    """A reach config.json that is not JSON, not an object, or names a bad robot, control,
    episode length, controller, tolerance or flag is refused before loading (exit 2)."""
    model = _copy_run(MODELS / "reach-planar3", tmp_path / "run")
    path = model.with_name("config.json")
    if isinstance(change, str):
        path.write_text(change)
    else:
        path.write_text(json.dumps({**json.loads(path.read_text()), **change}))
    with pytest.raises(InvalidInputError, match="config"):
        R.load_reach_agent(model)
    argv = ["evaluate", "--robot", "planar3", "--episodes", "1", "--model", str(model)]
    assert main(argv) == 2


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"env_kwargs": {"stepp": 0.1}}, "unknown option.*stepp"),
        ({"env_kwargs": {"step": "huge"}}, "env_kwargs"),
        ({"env_kwargs": [1]}, "env_kwargs"),
        ({"robot": "pumma"}, "robot"),
        ({"algo": "sac"}, "algo"),
    ],
)
def test_a_malformed_selector_config_is_a_usage_error(
    tmp_path: Path, change: dict[str, Any], match: str
):
    """A selector config.json with an unknown or bad env_kwargs option, robot or algo is an
    InvalidInputError naming it, and exit 2 from evaluate-selector and distill."""
    model = _copy_run(MODELS / "planar3", tmp_path / "run")
    path = model.with_name("config.json")
    path.write_text(json.dumps({**json.loads(path.read_text()), **change}))
    with pytest.raises(InvalidInputError, match=match):
        load_model(model)
    for command in ("evaluate-selector", "distill"):
        assert main([command, "--robot", "planar3", "--model", str(model)]) == 2


def test_a_reach_agent_given_as_a_selector_is_a_usage_error(tmp_path: Path, capsys):
    """evaluate-selector and distill given a reach agent say so (exit 2, naming train-reach),
    as evaluate given a selector does; a model whose spaces do not match its config's env is
    refused too."""
    reach = MODELS / "reach-planar3" / "model.zip"
    with pytest.raises(InvalidInputError, match="train-reach agent"):
        load_model(reach)
    for command in ("evaluate-selector", "distill"):
        assert main([command, "--robot", "planar3", "--model", str(reach)]) == 2
        assert "train-reach agent" in capsys.readouterr().err
    assert main(["evaluate", "--robot", "planar3", "--model", str(shipped_model("planar3"))]) == 2
    assert "not a train-reach config" in capsys.readouterr().err
    # a selector's config.json beside a reach agent's zip: the spaces disagree
    model = _copy_run(MODELS / "reach-planar3", tmp_path / "run")
    shutil.copy(shipped_model("planar3").with_name("config.json"), model.with_name("config.json"))
    with pytest.raises(InvalidInputError, match="observation_space has shape"):
        load_model(model)


# --- distilled.json ---------------------------------------------------------------------------

SHIPPED_GATE = json.loads((MODELS / "planar4" / D.FILE_NAME).read_text())


def _gate_file(tmp_path: Path, data: Any) -> Path:
    path = tmp_path / D.FILE_NAME
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def _inner(bad: dict[str, Any], i: int) -> int:
    """The ``i``-th test node (cyclically) of a gate's arrays."""
    inner = [k for k, f in enumerate(bad["feature"]) if f >= 0]
    return inner[i % len(inner)]


def _set(key: str, value: Any) -> Any:
    """A corruption writing ``value(bad, i)`` at the ``i``-th test node of ``bad[key]``."""

    def apply(bad: dict[str, Any], i: int) -> None:
        bad[key][_inner(bad, i)] = value(bad, i)

    return apply


def _orphan(bad: dict[str, Any], i: int) -> None:
    bad["feature"].append(-1)
    for key, value in (("threshold", 0.0), ("left", -1), ("right", -1), ("action", 0)):
        bad[key].append(value)


def _leaf_with_child(bad: dict[str, Any], i: int) -> None:
    bad["left"][bad["feature"].index(-1)] = _inner(bad, i)


FIELDS = ("feature", "threshold", "left", "right", "action", "names", "ops")

#: One corruption of a valid gate file each: ``apply(data, i)`` changes ``data`` in place.
CORRUPTIONS: dict[str, Any] = {
    "cycle": _set("left", lambda bad, i: 0),
    "shared": _set("right", lambda bad, i: bad["left"][_inner(bad, i)]),
    "child out of range": _set("left", lambda bad, i: len(bad["feature"]) + i),
    "nan threshold": _set("threshold", lambda bad, i: float("nan")),
    "huge threshold": _set("threshold", lambda bad, i: 1e300),
    "negative feature": _set("feature", lambda bad, i: -2 - i),
    "feature past names": _set("feature", lambda bad, i: len(bad["names"]) + i),
    "string": _set("left", lambda bad, i: "1"),
    "leaf with a child": _leaf_with_child,
    "unequal lengths": lambda bad, i: bad.__setitem__("right", bad["right"][: -1 - (i % 3)]),
    "ops overflow": lambda bad, i: bad.__setitem__("ops", 10**400),
    "ops float": lambda bad, i: bad.__setitem__("ops", 3.5),
    "bool": lambda bad, i: bad["action"].__setitem__(0, True),
    "missing": lambda bad, i: bad.pop(FIELDS[i % len(FIELDS)]),
    "kind": lambda bad, i: bad.__setitem__("kind", "neural_net"),
    "orphan": _orphan,
}


def _corrupt(data: dict[str, Any], how: str, i: int) -> dict[str, Any]:
    """The shipped planar4 gate (17 nodes) with one corruption at test node ``i``."""
    bad = json.loads(json.dumps(data))
    CORRUPTIONS[how](bad, i)
    return bad


@settings(
    max_examples=max(150, settings.default.max_examples),  # (at least; the profile's if more)
    deadline=None,
    suppress_health_check=[HealthCheck.function_scoped_fixture],
)
@given(how=st.sampled_from(sorted(CORRUPTIONS)), i=st.integers(0, 50))
def test_a_corrupted_gate_is_refused(tmp_path: Path, how: str, i: int):
    """Every corruption of a valid gate file (a cycle, a shared or orphan node, a child out of
    range, a non-finite threshold, a bad feature index, unequal arrays, a huge or fractional
    ops, wrong types, a missing field) is an InvalidInputError naming the file."""
    path = _gate_file(tmp_path, _corrupt(SHIPPED_GATE, how, i))
    with pytest.raises(InvalidInputError, match=r"distilled\.json.*not a distilled gate"):
        D.load_distilled(path, check_model=False)


@pytest.mark.parametrize(
    "text",
    ["", "{", "nul", "[" * 100_000, '{"ops": 1e400}', '{"ops": ' + "9" * 5000 + "}", "\xff"],
)
def test_a_malformed_gate_file_is_refused(tmp_path: Path, text: str):
    """An empty, truncated, non-JSON, deeply nested or huge-number gate file is an
    InvalidInputError, not a JSON, recursion or overflow error."""
    with pytest.raises(InvalidInputError, match="not a distilled gate"):
        D.load_distilled(_gate_file(tmp_path, text), check_model=False)


def test_a_long_chain_is_refused_by_its_size(tmp_path: Path):
    """A 100 000-node chain (each test's right child the next test) is refused by the size
    bound before any walk; a chain of 100 nodes by the depth bound."""
    for n in (100_000, 100):
        chain = {
            "kind": "decision_tree",
            "feature": [0] * n + [-1, -1],
            "threshold": [0.0] * (n + 2),
            "left": [n + 1] * n + [-1, -1],
            "right": [*range(1, n), n, -1, -1],
            "action": [0] * (n + 2),
            "names": ["x"],
            "ops": 1,
        }
        chain["left"][-3] = n + 1  # the last test's left leaf is shared: refused anyway
        with pytest.raises(InvalidInputError, match=("4096" if n > 4096 else "deeper|twice")):
            D.load_distilled(_gate_file(tmp_path, chain), check_model=False)


@st.composite
def _trees(draw: Any) -> dict[str, Any]:
    """A random valid tree over 5 features, built top-down (preorder indices)."""
    feature: list[int] = []
    threshold: list[float] = []
    left: list[int] = []
    right: list[int] = []
    action: list[int] = []

    def grow(depth: int) -> int:
        at = len(feature)
        leaf = depth >= 6 or draw(st.booleans())
        feature.append(-1 if leaf else draw(st.integers(0, 4)))
        threshold.append(0.0 if leaf else draw(st.floats(-2, 2, width=32)))
        left.append(-1)
        right.append(-1)
        action.append(draw(st.integers(0, 1)))
        if not leaf:
            left[at] = grow(depth + 1)
            right[at] = grow(depth + 1)
        return at

    grow(0)
    names = [f"f{i}" for i in range(5)]
    return {"kind": "decision_tree", "feature": feature, "threshold": threshold, "left": left,
            "right": right, "action": action, "names": names, "ops": 1}  # fmt: skip


@settings(max_examples=max(100, settings.default.max_examples), deadline=None)
@given(tree=_trees(), x=st.lists(st.floats(-3, 3, width=32), min_size=5, max_size=5))
def test_a_valid_tree_loads_and_decides_as_walked_by_hand(tree: dict[str, Any], x: list[float]):
    """Every valid tree passes the checks, and its decision is the leaf a walk from the root
    by its tests reaches (so the checks do not refuse what the format allows)."""
    gate = D.DistilledGate.from_json(tree)
    node = 0
    while tree["feature"][node] >= 0:
        go_left = np.float32(x[tree["feature"][node]]) <= np.float32(tree["threshold"][node])
        node = tree["left"][node] if go_left else tree["right"][node]
    assert int(gate.predict(np.array(x, dtype=np.float32))[0]) == tree["action"][node]


def test_a_gate_of_another_env_is_refused_before_any_work():
    """evaluate_selector refuses a gate whose features, actions or ops do not fit its env."""
    from jacobian_ik.train.selector import evaluate_selector

    gate = D.load_distilled(MODELS / "planar4" / D.FILE_NAME)
    with pytest.raises(InvalidInputError, match="features"):
        evaluate_selector("planar3", None, 5, 0, beam=0, distilled=[gate])
    from dataclasses import replace

    cheap = replace(gate, ops=gate.ops - 1)
    with pytest.raises(InvalidInputError, match="ops"):
        evaluate_selector("planar4", None, 5, 0, beam=0, distilled=[cheap])


def test_the_shipped_gates_are_tied_to_their_models(tmp_path: Path, capsys):
    """Each shipped distilled.json records its model's weights fingerprint and loads; beside
    a model with other weights (a retrain into the same directory) or without the fingerprint
    it is refused, naming distill; evaluate-selector then exits 2."""
    import torch

    for robot in ("planar3", "planar4", "scara", "puma"):
        path = MODELS / robot / D.FILE_NAME
        data = json.loads(path.read_text())
        assert data[D.FINGERPRINT] == D.model_fingerprint(MODELS / robot / "model.zip")
        D.load_distilled(path)
    run = tmp_path / "run"
    _copy_run(MODELS / "planar3", run)
    old = {k: v for k, v in _planar3_tree().items() if k != D.FINGERPRINT}
    with pytest.raises(InvalidInputError, match="no fingerprint"):
        D.load_distilled(_gate_file(run, old))
    shutil.copy(MODELS / "planar3" / D.FILE_NAME, run / D.FILE_NAME)
    model = load_model(run / "model.zip")[0]
    with torch.no_grad():
        next(model.policy.parameters()).add_(1e-3)
    model.save(str(run / "model.zip"))  # the same robot and spaces, other weights
    with pytest.raises(InvalidInputError, match=r"another model.*jacobian-ik distill"):
        D.load_distilled(run / D.FILE_NAME)
    argv = ["evaluate-selector", "--robot", "planar3", "--episodes", "2", "--beam", "0"]
    assert main([*argv, "--model", str(run / "model.zip")]) == 2
    assert "another model" in capsys.readouterr().err


def _planar3_tree() -> dict[str, Any]:
    return json.loads((MODELS / "planar3" / D.FILE_NAME).read_text())


def test_training_into_a_directory_removes_its_stale_gate(tmp_path: Path):
    """A distilled.json left in --out by an earlier run is gone after a new training run
    there (it described the model the run replaced)."""
    from jacobian_ik.train.configs import TrainConfig
    from jacobian_ik.train.training import train

    out = tmp_path / "run"
    _copy_run(MODELS / "planar3", out)
    assert (out / D.FILE_NAME).is_file()
    config = TrainConfig(robot="planar3", timesteps=128, n_envs=2, eval_freq=128, eval_episodes=2)
    config.algo_kwargs = {"n_steps": 64, "batch_size": 64}
    train(config, out, progress_bar=False)
    assert not (out / D.FILE_NAME).exists()
    assert (out / "model.zip").is_file()
