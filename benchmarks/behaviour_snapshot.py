"""A fingerprint of the package's observable behaviour, to compare two versions of the code.

Not a test. A refactoring must leave every number a user sees unchanged; this script records
them so that two checkouts can be compared::

    python benchmarks/behaviour_snapshot.py --out before/      # on the old checkout
    python benchmarks/behaviour_snapshot.py --out after/       # on the new one
    python benchmarks/behaviour_snapshot.py --compare before/ after/

What is recorded (timings are dropped, everything else is compared exactly):

* ``solve``: q, iterations, status and error of every method, both engines, with and without
  restarts, on the four paper robots and on file arms (position and pose), 64 tasks each;
* ``envs``: every registered env id (and the any-robot ids on two file arms): observations,
  rewards, terminations and the numeric ``info`` items of 3 seeded episodes of seeded random
  actions, single env and the native vector env at 4 envs;
* the tables of ``jacobian-ik evaluate`` (scripted policies, and the shipped reach agent),
  ``evaluate-selector`` (the shipped selectors and every baseline) and ``reproduce`` (JSON);
* ``benchmarks/peers.py``: each row's iterations and success.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from jacobian_ik.models.atomic import atomic_write_text

ROOT = Path(__file__).resolve().parents[1]
#: Keys whose values are timings or machine facts (dropped before comparing).
VOLATILE = (
    "seconds",
    "time",
    "us",
    "per_s",
    "rate",
    "load",
    "wall",
    "date",
    "machine",
    "versions",
    "python",
    "commit",
    "host",
    "cpu",
    "elapsed",
    "ms",
    "steps_s",
    "speed",
    "throughput",
)


def _volatile(key: str) -> bool:
    k = key.lower()
    if k.endswith("ratio_to_pinv") and not k.startswith("paper_"):
        return True  # Table 5's measured time ratios (the paper's column is kept)
    return any(k == v or k.endswith("_" + v) or k.startswith(v + "_") for v in VOLATILE) or (
        "second" in k or "/s" in k or "µs" in k or "per s" in k
    )


def _clean(obj: Any) -> Any:
    """``obj`` without its timings, and with the checkout's path written ``<repo>``."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items() if not _volatile(str(k))}
    if isinstance(obj, list):
        return [_clean(v) for v in obj]
    if isinstance(obj, str):
        return obj.replace(str(ROOT), "<repo>")
    return obj


def _arrays(x: Any) -> Any:
    if isinstance(x, np.ndarray):
        if x.dtype.kind in "fiub":
            return x.tolist()
        return x.astype(str).tolist()
    if isinstance(x, (np.floating, np.integer, np.bool_)):
        return x.item()
    if isinstance(x, dict):
        return {str(k): _arrays(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_arrays(v) for v in x]
    if isinstance(x, (int, float, str, bool)) or x is None:
        return x
    return repr(type(x).__name__)


def snapshot_solve() -> dict[str, Any]:
    from jacobian_ik.models import example_arms, load
    from jacobian_ik.solvers import METHODS, solve

    arms = {
        "planar3": load("planar3"),
        "planar4": load("planar4"),
        "scara": load("scara"),
        "puma": load("puma"),
        "ur5e-pose": load(example_arms()["ur5e"], task="pose"),
        "panda-position": load(example_arms()["panda"]),
        "panda-pose": load(example_arms()["panda"], task="pose"),
        "youbot-pose": load(example_arms()["youbot"], task="pose"),
    }
    out: dict[str, Any] = {}
    for name, robot in arms.items():
        rng = np.random.default_rng(11)
        q0 = robot.random_q(rng, 64)
        goal = robot.fk(robot.random_q(rng, 64))
        for method in METHODS:
            for engine in ("auto", "numpy"):
                for restarts in (0, 4):
                    key = f"{name}/{method}/{engine}/r{restarts}"
                    try:
                        r = solve(robot, q0, goal, method, engine=engine, restarts=restarts, seed=3)
                    except Exception as exc:
                        out[key] = f"{type(exc).__name__}: {exc}"
                        continue
                    out[key] = {
                        "q": r.q,
                        "iterations": r.iterations,
                        "status": r.status,
                        "error": r.error,
                        "test": r.test,
                    }
        r = solve(robot, q0[:8], goal[:8], "mlm", fallback="transpose", record=True, max_iter=60)
        out[f"{name}/mlm-fallback-record"] = {
            "q": r.q,
            "trajectory": r.trajectory,
            "status": r.status,
            "fallbacks": r.fallbacks,
        }
    return _arrays(out)


def _episodes(env: Any, seed: int, vector: bool) -> dict[str, Any]:
    rec: dict[str, list[Any]] = {"obs": [], "reward": [], "terminated": [], "truncated": []}
    rec["info"] = []
    obs, info = env.reset(seed=seed)
    rec["obs"].append(obs)
    env.action_space.seed(seed)
    steps = 0
    episodes = 0
    while steps < 120 and episodes < 3:
        action = env.action_space.sample()
        obs, reward, terminated, truncated, info = env.step(action)
        rec["obs"].append(obs)
        rec["reward"].append(reward)
        rec["terminated"].append(terminated)
        rec["truncated"].append(truncated)
        rec["info"].append(
            {
                k: v
                for k, v in info.items()
                if isinstance(v, (int, float, bool, str, np.ndarray, np.generic))
            }
        )
        steps += 1
        if not vector and (terminated or truncated):
            episodes += 1
            obs, info = env.reset()
            rec["obs"].append(obs)
    return _arrays(rec)


def snapshot_envs() -> dict[str, Any]:
    import gymnasium as gym

    import jacobian_ik.envs  # noqa: F401 - registers the ids
    from jacobian_ik.models import example_arms

    ids = sorted(k for k in gym.registry if k.startswith("jacobian_ik/") and "-v" in k)
    cases: list[tuple[str, str, dict[str, Any]]] = []
    for env_id in ids:
        if env_id.endswith(("Reach-v1", "MethodSelect-v2", "Reach-v0", "MethodSelect-v1")):
            continue
        cases.append((env_id, env_id, {}))
    for arm, task in (("ur5e", "pose"), ("panda", "position")):
        kw = {"robot": str(example_arms()[arm]), "task": task}
        cases.append((f"Reach-v1/{arm}-{task}", "jacobian_ik/Reach-v1", kw))
        cases.append((f"MethodSelect-v2/{arm}-{task}", "jacobian_ik/MethodSelect-v2", kw))
    out: dict[str, Any] = {}
    for key, env_id, kw in cases:
        env = gym.make(env_id, **kw)
        out[key] = _episodes(env, 5, vector=False)
        env.close()
        try:
            venv = gym.make_vec(env_id, 4, vectorization_mode="vector_entry_point", **kw)
        except Exception as exc:
            out[key + "/vector"] = f"{type(exc).__name__}"
            continue
        out[key + "/vector"] = _episodes(venv, 7, vector=True)
        venv.close()
    return out


def _cli(args: list[str], json_path: Path) -> Any:
    env = dict(os.environ, MUJOCO_GL=os.environ.get("MUJOCO_GL", "egl"))
    subprocess.run(
        [sys.executable, "-m", "jacobian_ik", *args, "--json", str(json_path)],
        check=True,
        env=env,
        stdout=subprocess.DEVNULL,
        cwd=str(ROOT),
    )
    return _clean(json.loads(json_path.read_text()))


def snapshot_tables(tmp: Path) -> dict[str, Any]:
    from jacobian_ik.models import example_arms

    out: dict[str, Any] = {}
    for robot in ("planar3", "planar4", "scara", "puma"):
        out[f"evaluate/{robot}"] = _cli(
            ["evaluate", "--robot", robot, "--episodes", "40", "--seed", "9", "--agent"],
            tmp / "e.json",
        )
        out[f"evaluate-selector/{robot}"] = _cli(
            ["evaluate-selector", "--robot", robot, "--episodes", "60", "--seed", "9"],
            tmp / "s.json",
        )
    out["evaluate/ur5e-pose"] = _cli(
        ["evaluate", "--mjcf", str(example_arms()["ur5e"]), "--task", "pose", "--episodes", "40"],
        tmp / "m.json",
    )
    out["reproduce"] = _cli(["reproduce", "--no-figures"], tmp / "r.json")
    return out


def snapshot_peers(tmp: Path) -> dict[str, Any]:
    path = tmp / "p.json"
    subprocess.run(
        [
            sys.executable,
            str(ROOT / "benchmarks" / "peers.py"),
            "--tasks",
            "200",
            "--rounds",
            "0",
            "--no-reproduce",
            "--env-seconds",
            "0.05",
            "--json",
            str(path),
        ],
        check=True,
        stdout=subprocess.DEVNULL,
        cwd=str(ROOT),
    )
    data = json.loads(path.read_text())
    kept: dict[str, Any] = {}
    for row in data["solvers"]:
        fields = ("status", "tasks", "success_pct", "pos_pct", "limit_violations", "max_violation")
        kept[row["solver"]] = {k: row[k] for k in (*fields, "mean_iter", "median_iter")}
    return {"rows": kept}


PARTS = {"solve": snapshot_solve, "envs": snapshot_envs}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, help="write one JSON per part into this directory")
    parser.add_argument("--compare", nargs=2, type=Path, metavar=("A", "B"))
    parser.add_argument("--parts", nargs="+", default=["solve", "envs", "tables", "peers"])
    args = parser.parse_args()
    if args.compare:
        sys.exit(compare(*args.compare))
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        for part in args.parts:
            if part == "tables":
                data = snapshot_tables(tmp)
            elif part == "peers":
                data = snapshot_peers(tmp)
            else:
                data = PARTS[part]()
            text = json.dumps(data, sort_keys=True, default=str)
            atomic_write_text(args.out / f"{part}.json", text)
            print(f"{part}: written", flush=True)


def _diff(a: Any, b: Any, path: str, found: list[str]) -> None:
    if len(found) > 20:
        return
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                found.append(f"{path}/{k}: only in {'B' if k not in a else 'A'}")
            else:
                _diff(a[k], b[k], f"{path}/{k}", found)
    elif isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        for i, (x, y) in enumerate(zip(a, b)):
            _diff(x, y, f"{path}[{i}]", found)
    elif a != b and not (a != a and b != b):  # NaN == NaN here
        found.append(f"{path}: {str(a)[:80]} != {str(b)[:80]}")


def compare(a: Path, b: Path) -> int:
    bad = 0
    for fb in sorted(b.glob("*.json")):  # the parts B holds
        fa = a / fb.name
        if not fa.exists():
            print(f"{fb.name}: missing in {a}")
            bad += 1
            continue
        found: list[str] = []
        _diff(json.loads(fa.read_text()), json.loads(fb.read_text()), fa.stem, found)
        print(f"{fa.name}: {'identical' if not found else f'{len(found)} differences'}")
        for line in found:
            print("   ", line)
        bad += bool(found)
    return 1 if bad else 0


if __name__ == "__main__":
    main()
