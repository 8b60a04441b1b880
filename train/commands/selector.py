"""``jacobian-ik evaluate-selector``: a trained selector vs every baseline on held-out tasks, on a
registered robot (``--robot``, its own agent and the universal gate beside it once shipped) or
on any arm of an MJCF file (``--mjcf``: the universal gate, or ``--model``, and the baselines)."""

from __future__ import annotations

import argparse
from dataclasses import asdict
from pathlib import Path
from typing import Any

from ...envs import SELECT_DEFAULTS, MethodSelectEnv
from ...models import DEFAULT_ROBOT, InvalidInputError
from ...models.atomic import atomic_write_json
from ..arguments import before_work
from ..loading import (
    Loaded,
    agreed,
    any_pool_model,
    arm_models,
    distilled_gates,
    load_selector,
    model_paths,
)
from ..selector import (
    COMPARED,
    UNIVERSAL,
    AgentRows,
    SelectorRow,
    arm_description,
    arm_env_kwargs,
    evaluate_selector,
    portable_path,
    universal_model,
)
from ..tables import format_table, save_figure

__all__ = [
    "NO_UNIVERSAL",
    "run",
    "selected_models",
    "selector_table",
]

#: The note of a table on an arm of a file while no universal gate is shipped (no agent rows).
NO_UNIVERSAL = (
    "note: no agent rows: the universal gate is not shipped yet (train/agents/universal/); "
    "--model adds an agent whose observation fits this arm"
)


def _ci(value: tuple[float, float] | None, scale: float, digits: int) -> str:
    return "" if value is None else f"{scale * value[0]:.{digits}f}-{scale * value[1]:.{digits}f}"


def selector_table(rows: list[SelectorRow]) -> str:
    """The rows as the fixed-width table ``evaluate-selector`` prints."""
    intervals = any(r.success_ci is not None for r in rows)
    header = [
        "policy",
        "success %",
        *(["95 % CI"] if intervals else []),
        "mean it",
        *(["95 % CI", "IQM it"] if intervals else []),
        "median it",
        "mean it (solved)",
        "ops/task",
        "ascending %",
        "mLM %",
        "decision ops",
    ]
    cells = [
        [
            r.policy + (f" ({r.seeds} seeds)" if r.seeds > 1 else ""),
            f"{100 * r.success:.1f}",
            *([_ci(r.success_ci, 100, 1)] if intervals else []),
            f"{r.mean_iterations:.1f}",
            *(
                [
                    _ci(r.mean_iterations_ci, 1, 1),
                    "" if r.iqm_iterations is None else f"{r.iqm_iterations:.1f}",
                ]
                if intervals
                else []
            ),
            f"{r.median_iterations:.0f}",
            f"{r.mean_iterations_solved:.1f}",
            f"{r.flops:.0f}",
            f"{100 * r.ascending:.2f}",
            f"{100 * r.mlm_share:.1f}",
            str(r.network_flops_per_step) if r.network_flops_per_step else "",
        ]
        for r in rows
    ]
    return format_table(header, cells)


def _summary(rows: list[SelectorRow], name: str = "agent") -> str:
    """The row ``name`` (the agent) against the best of :data:`COMPARED`."""
    best = [r for r in rows if r.policy in COMPARED]
    agent = next(r for r in rows if r.policy == name)
    best_it = min(r.mean_iterations for r in best)
    best_ok = max(r.success for r in best)
    line = (
        f"{name} vs best of {'/'.join(COMPARED)}: success "
        f"{100 * agent.success:.1f} % vs {100 * best_ok:.1f} %, mean iterations "
        f"{agent.mean_iterations:.1f} vs {best_it:.1f} "
        f"({100 * (agent.mean_iterations / best_it - 1):+.1f} %)"
    )
    if agent.compared_with is not None:
        line += (
            f"\npaired with {agent.compared_with} (seed x task pairs): only the {name} solves "
            f"{agent.agent_only}, only {agent.compared_with} solves {agent.other_only}"
        )
    if agent.success_diff is not None and agent.success_diff_ci is not None:
        low, high = agent.success_diff_ci
        verdict = "better" if low > 0 else ("worse" if high < 0 else "no difference")
        line += (
            f"\nsuccess, {name} minus {agent.compared_with} task by task: "
            f"{100 * agent.success_diff:+.1f} points [95 % CI {100 * low:+.1f}, "
            f"{100 * high:+.1f}]: {verdict}"
        )
    oracle = (agent.paired or {}).get("oracle")
    if oracle is not None and oracle["success_diff_ci"] is not None:
        s_low, s_high = oracle["success_diff_ci"]
        i_low, i_high = oracle["iterations_diff_ci"]
        line += (
            f"\n{name} minus oracle task by task: success {100 * oracle['success_diff']:+.1f} "
            f"points [95 % CI {100 * s_low:+.1f}, {100 * s_high:+.1f}], mean iterations "
            f"{oracle['iterations_diff']:+.1f} [{i_low:+.1f}, {i_high:+.1f}]"
        )
    return line


def _plot(rows: list[SelectorRow], path: str, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    labels = [r.policy for r in rows]
    shades = {"agent": "tab:red", UNIVERSAL: "tab:orange"}
    colors = [shades.get(r.policy, "tab:blue") for r in rows]
    fig, axes = plt.subplots(1, 3, figsize=(13, 3.8))
    axes[0].bar(labels, [100 * r.success for r in rows], color=colors)
    axes[0].set_ylabel("success [%]")
    axes[1].bar(labels, [r.mean_iterations for r in rows], color=colors)
    axes[1].set_ylabel("mean iterations (failures = budget)")
    axes[2].bar(labels, [r.flops for r in rows], color=colors)
    axes[2].set_ylabel("operations per task")
    save_figure(fig, axes, title, path, dpi=110)


def selected_models(args: argparse.Namespace) -> tuple[list[Any], dict[str, Any], list[Path]]:
    """The models of ``--model`` (default: the shipped one), the first one's config, paths."""
    if args.robot not in SELECT_DEFAULTS:
        raise InvalidInputError(
            f"unknown robot {args.robot!r}; known: {', '.join(SELECT_DEFAULTS)}"
        )
    paths = model_paths(args.model, args.robot)
    return agreed([load_selector(path, args.robot) for path in paths], paths)


def _arm(args: argparse.Namespace) -> tuple[str | Path, dict[str, Any]]:
    """The arm of the command line (a robot name, or ``--mjcf`` with its options), checked."""
    arm = {"site": args.site, "task": args.task, "backend": args.backend}
    if args.mjcf is None:
        given = [f"--{k}" for k, v in arm.items() if v is not None]
        if given:
            raise InvalidInputError(f"{', '.join(given)}: only with --mjcf (an arm of a file)")
        args.robot = args.robot or DEFAULT_ROBOT
        if args.robot not in SELECT_DEFAULTS:
            known = ", ".join(SELECT_DEFAULTS)
            raise InvalidInputError(f"unknown robot {args.robot!r}; known: {known}")
        return args.robot, {}
    path = Path(args.mjcf)  # a path, even without a folder (not a robot name)
    if path.suffix.lower() not in (".xml", ".urdf"):  # (MuJoCo reads a file by its suffix)
        raise InvalidInputError(f"--mjcf {args.mjcf}: not an MJCF (.xml) or URDF (.urdf) file")
    try:
        arm_env_kwargs(path, None, **arm)
    except InvalidInputError as exc:  # the library names its parameters: name the options
        text = str(exc).replace("`site`", "--site").replace("`task`", "--task")
        raise InvalidInputError(f"--mjcf {args.mjcf}: {text}") from None
    return path, arm


def _agents(args: argparse.Namespace, robot: str | Path, arm: dict[str, Any]) -> dict[str, Any]:
    """The table's agent (``--model``; on an arm of a file without it the universal gate) and
    the universal gate beside a robot's own: ``own`` and ``beside`` (:data:`Loaded` or None),
    and the distilled gates of each."""
    universal = universal_model()
    own: Loaded | None = None
    beside: Loaded | None = None
    if args.mjcf is None:
        if args.model and any_pool_model(args.model):  # a pool's agent fits the robot too
            own = arm_models(model_paths(args.model, str(robot)), robot, arm)
        else:
            own = selected_models(args)
        if universal is not None:
            beside = arm_models([universal], robot, arm, "the universal gate")
    elif args.model:
        own = arm_models(model_paths(args.model, str(robot)), robot, arm)
    elif universal is not None:
        own = arm_models([universal], robot, arm, "the universal gate")
    return {
        "own": own,
        "beside": beside,
        "own_distilled": None if own is None else distilled_gates(own[2]),
        "beside_distilled": None if beside is None else distilled_gates(beside[2]),
    }


def _model_name(paths: list[Path], portable: bool) -> str | None:
    name = portable_path if portable else str
    if not paths:
        return None
    return (
        name(paths[0])
        if len(paths) == 1
        else f"{len(paths)} models ({name(paths[0].parent.parent)})"
    )


def run(args: argparse.Namespace) -> int:
    """The ``evaluate-selector`` subcommand. Returns 0."""
    with before_work():
        robot, arm = _arm(args)
        agents = _agents(args, robot, arm)
    none: Loaded = ([], {}, [])
    models, config, paths = agents["own"] or none
    env_kwargs = config.get("env_kwargs", {})
    beside = []
    if agents["beside"] is not None:
        u_models, u_config, _ = agents["beside"]
        beside.append(
            AgentRows(
                UNIVERSAL, u_models, u_config.get("env_kwargs", {}), agents["beside_distilled"]
            )
        )
    rows = evaluate_selector(
        robot,
        models or None,
        int(args.episodes),
        int(args.seed),
        env_kwargs,
        beam=int(args.beam),
        distilled=agents["own_distilled"],
        progress=True,
        **arm,
        beside=beside,
    )
    options, limit = arm_env_kwargs(robot, env_kwargs, **arm)
    env = MethodSelectEnv(**options)
    note = NO_UNIVERSAL if args.mjcf is not None and not paths else None
    title = _title(args, env, limit, _model_name(paths, args.mjcf is not None))
    _print(title, rows, note)
    if args.json_path:
        atomic_write_json(args.json_path, _payload(args, robot, env, agents, rows, note))
    if args.plot:
        _plot(rows, args.plot, title)
    return 0


def _title(args: argparse.Namespace, env: MethodSelectEnv, limit: int, model: str | None) -> str:
    """The line above the table: the arm, the tasks, the step rule and the model."""
    name = args.robot if args.mjcf is None else _arm_label(args, env)
    return (
        f"{name}: {args.episodes} held-out tasks from seed {args.seed}, step h = "
        f"{'full' if env.core.h is None else env.core.h} ({env.core.step_space} space), "
        f"tolerance {env.tolerance}, budget {limit}; model {model or 'none'}"
    )


def _arm_label(args: argparse.Namespace, env: MethodSelectEnv) -> str:
    """``ur5e (models/examples/ur5e.xml, site tool, position, chain)``."""
    arm = arm_description(args.mjcf, env)
    return f"{arm['robot']} ({arm['mjcf']}, site {arm['site']}, {arm['task']}, {arm['backend']})"


def _print(title: str, rows: list[SelectorRow], note: str | None) -> None:
    print(title)
    print(selector_table(rows))
    if note is not None:
        print(f"\n{note}")
    for name in ("agent", UNIVERSAL):
        if any(r.policy == name for r in rows):
            print(f"\n{_summary(rows, name)}")


def _payload(
    args: argparse.Namespace,
    robot: str | Path,
    env: MethodSelectEnv,
    agents: dict[str, Any],
    rows: list[SelectorRow],
    note: str | None,
) -> dict[str, Any]:
    """The JSON record: ``--robot`` as before (plus ``universal`` when it is shipped); an arm
    of a file with its description and every path relative to the checkout."""
    _, config, paths = agents["own"] or ([], None, [])
    portable = args.mjcf is not None
    name = portable_path if portable else str
    payload: dict[str, Any] = {"robot": env.robot_name if portable else robot}
    if portable:
        payload["arm"] = arm_description(robot, env)
    payload.update(
        episodes=int(args.episodes),
        seed=int(args.seed),
        model=_model_name(paths, portable),
        models=[name(p) for p in paths],
        config=config,
    )
    if agents["beside"] is not None:
        _, u_config, u_paths = agents["beside"]
        payload[UNIVERSAL] = {"model": portable_path(u_paths[0]), "config": u_config}
    if portable:
        payload["note"] = note
    payload["rows"] = [asdict(r) for r in rows]
    return payload
