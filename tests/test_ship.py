"""``jacobian-ik ship``: a sweep's chosen agents, copied portably into ``--out`` (never by default
into the package)."""

from __future__ import annotations

import json
import zipfile
from dataclasses import asdict
from pathlib import Path

from jacobian_ik.train.cli import main
from jacobian_ik.train.configs import ReachTrainConfig, TrainConfig
from jacobian_ik.train.reach_grid import GridRecord
from jacobian_ik.train.splits import VALIDATION


def _model(path: Path, tag: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr("data", json.dumps({"tensorboard_log": f"/machine/{tag}/tb", "tag": tag}))
        z.writestr("policy.pth", tag.encode())


def _sweep(root: Path, distilled: bool = True) -> Path:
    """A fake two-seed planar3 sweep; seed 1 is the better one on validation."""
    records = []
    for seed, success in ((0, 0.90), (1, 0.95)):
        run = root / "planar3" / f"seed{seed}"
        _model(run / "model.zip", f"s{seed}")
        config = TrainConfig(robot="planar3", seed=seed, timesteps=2048, command=f"/abs/{seed}")
        (run / "config.json").write_text(json.dumps(asdict(config)))
        if distilled:
            (run / "distilled.json").write_text(json.dumps({"seed": seed}))
        record = {"robot": "planar3", "seed": seed, "status": "done"}
        record |= {"validation_success": success, "validation_mean_iterations": 20.0 + seed}
        records.append(record)
    (root / "sweep.json").write_text(json.dumps(records))
    return root


def _data(path: Path) -> dict:
    with zipfile.ZipFile(path) as z:
        return json.loads(z.read("data"))


def test_ship_copies_the_best_validated_seed_portably(tmp_path: Path, capsys) -> None:
    """The seed with the best validation success is copied with no machine path, its command
    rewritten as ``--out DIR/<robot>/seed<k>``, a selection record and its distilled gate."""
    sweep = _sweep(tmp_path / "sweep")
    out = tmp_path / "agents"
    assert main(["ship", str(sweep), "--out", str(out)]) == 0
    assert "planar3: seed 1 (95.0 %, 21.0 it on validation)" in capsys.readouterr().out
    dest = out / "planar3"
    assert _data(dest / "model.zip") == {"tensorboard_log": None, "tag": "s1"}
    config = json.loads((dest / "config.json").read_text())
    assert config["command"] == TrainConfig(robot="planar3", seed=1, timesteps=2048).command_line(
        "DIR/planar3/seed1"
    )
    selection = config["selection"]
    assert selection["chosen_seed"] == 1 and selection["validation_seed"] == VALIDATION.start
    assert [s["seed"] for s in selection["seeds"]] == [0, 1]
    assert json.loads((dest / "distilled.json").read_text()) == {"seed": 1}


def test_ship_removes_a_stale_gate_and_a_dry_run_writes_nothing(tmp_path: Path, capsys) -> None:
    """Without a distilled gate in the sweep, the old one beside the shipped model is removed;
    ``--dry-run`` prints the choice and writes nothing."""
    sweep = _sweep(tmp_path / "sweep", distilled=False)
    out = tmp_path / "agents"
    (out / "planar3").mkdir(parents=True)
    (out / "planar3" / "distilled.json").write_text("{}")
    assert main(["ship", str(sweep), "--out", str(out), "--dry-run"]) == 0
    assert (out / "planar3" / "distilled.json").is_file()
    assert not (out / "planar3" / "model.zip").exists()
    assert main(["ship", str(sweep), "--out", str(out)]) == 0
    assert not (out / "planar3" / "distilled.json").exists()
    assert "the old one was removed" in capsys.readouterr().out


def test_ship_refuses_a_directory_that_is_no_sweep(tmp_path: Path, capsys) -> None:
    """A directory with neither sweep.json nor grid.json, or no ``--out`` without ``--dry-run``,
    is a usage error (exit 2); nothing is written but the (empty) output directory."""
    assert main(["ship", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert "neither a sweep.json" in capsys.readouterr().err
    assert main(["ship", str(_sweep(tmp_path / "sweep"))]) == 2  # no --out, no --dry-run
    assert "argument --out: required" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out", "sweep"]


def test_ship_of_a_reach_grid_copies_the_best_task_rl_seed(tmp_path: Path) -> None:
    """From a reach grid, the task-rl run with the best validation success goes to
    ``reach-<robot>/`` with its normaliser and a ``shipped`` record."""
    grid = tmp_path / "grid"
    records = []
    for seed, success in ((0, 0.8), (1, 0.9)):
        run = grid / "planar3" / f"task-rl-s{seed}"
        _model(run / "model.zip", f"r{seed}")
        (run / "vecnormalize.json").write_text(json.dumps({"seed": seed}))
        config = ReachTrainConfig(robot="planar3", seed=seed, timesteps=1000)
        (run / "config.json").write_text(json.dumps(asdict(config)))
        records.append(asdict(GridRecord(
            robot="planar3", run=run.name, control="task", controller="levenberg",
            tolerance="rl", seed=seed, timesteps=1000, seconds=1.0, status="done",
            path=str(run), validation_success=success, test_success=0.5,
        )))  # fmt: skip
    (grid / "grid.json").write_text(json.dumps(records))
    out = tmp_path / "agents"
    assert main(["ship", str(grid), "--out", str(out)]) == 0
    dest = out / "reach-planar3"
    assert _data(dest / "model.zip")["tag"] == "r1"
    assert json.loads((dest / "vecnormalize.json").read_text()) == {"seed": 1}
    config = json.loads((dest / "config.json").read_text())
    assert config["command"].endswith(" --out DIR/planar3/task-rl-s1")
    assert config["shipped"]["validation_success"] == 0.9
