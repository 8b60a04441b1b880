"""The training configs: each option typed once, with its flag, its check and its help.

:class:`TrainConfig` (``jacobian-ik train``) and :class:`ReachTrainConfig` (``train-reach``) are
the runs' settings, written to ``config.json``. Each lists its command-line options once
(:class:`Option`), and from that list

* :meth:`~TrainConfig.add_arguments` builds the command's argparse arguments (the dataclass
  field's default is the option's default),
* :meth:`~TrainConfig.from_args` makes the config of parsed arguments, and
* :meth:`~TrainConfig.command_line` renders the command that repeats a config, every setting
  spelled out (``config.json``'s ``command``).

This module imports no training library: the command line builds its parser from here.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable, Iterable
from dataclasses import MISSING, asdict, dataclass, field, fields
from pathlib import Path
from typing import Any

from ..models import DEFAULT_ROBOT, ROBOTS, InvalidInputError
from .algos import ALGOS, VEC_ENVS, algo_kwargs
from .arguments import (
    MAX_EVAL_EPISODES,
    MAX_N_ENVS,
    bounded_int,
    method_names,
    positive_float,
    positive_int,
    seed,
    tolerance_arg,
)
from .pools import POOL_OBSERVATION, POOLS
from .splits import OWN_VALIDATION

__all__ = [
    "REACH_ALGOS",
    "SWEEP_SHARED",
    "Option",
    "ReachTrainConfig",
    "TrainConfig",
    "default_reward",
    "episode_steps",
    "reach_env_kwargs",
    "uses_her",
]

#: The options of ``train`` that ``sweep`` takes too (its trials' shared settings).
SWEEP_SHARED = ("algo", "n_envs", "learning_rate", "eval_freq", "eval_episodes")

#: The algorithms of ``train-reach`` (TQC from sb3-contrib).
REACH_ALGOS = ("sac", "td3", "tqc", "ppo")

#: The help of a robot argument (the command line's too).
ROBOT_HELP = f"{', '.join(list(ROBOTS)[:-1])} or {list(ROBOTS)[-1]}"
_VALIDATION = f"seed + {OWN_VALIDATION.start:_} on".replace("_", " ")


@dataclass(frozen=True)
class Option:
    """One command-line option of a config.

    Attributes:
        name: The config field (or, with ``store``, the parsed argument's ``dest``).
        flag: The option, ``--name``.
        kwargs: The rest of ``add_argument`` (type, choices, help, ...). The default is the
            dataclass field's unless given here.
        render: The value to write on the command line for a config, None to leave the option
            out (default: the field's value).
        store: How a parsed value enters a config, ``store(config, value)`` (default: the field
            is set to it).
    """

    name: str
    flag: str
    kwargs: dict[str, Any]
    render: Callable[[Any], Any] | None = None
    store: Callable[[Any, Any], None] | None = None


def _add(parser: argparse.ArgumentParser, cls: Any, options: Iterable[Option]) -> None:
    """Add ``options`` to ``parser``; an option's default is its config field's default."""
    defaults = {f.name: None if f.default is MISSING else f.default for f in fields(cls)}
    for option in options:
        kwargs = {"default": defaults.get(option.name), **option.kwargs, "dest": option.name}
        parser.add_argument(option.flag, **kwargs)


def _from(cls: Any, options: Iterable[Option], args: argparse.Namespace, **given: Any) -> Any:
    config = cls(robot=given.pop("robot", getattr(args, "robot", DEFAULT_ROBOT)), **given)
    for option in options:
        if option.name == "robot" or option.name in given:
            continue
        value = getattr(args, option.name)
        if option.store is not None:
            option.store(config, value)
        else:
            setattr(config, option.name, value)
    return config


def _render(command: str, config: Any, options: Iterable[Option], out: str | Path) -> str:
    parts = [f"jacobian-ik {command}"]
    for option in options:
        value = option.render(config) if option.render else getattr(config, option.name)
        if value is True or value is False:  # a BooleanOptionalAction
            flag = option.flag if value else option.flag.replace("--", "--no-", 1)
            parts.append(flag)
        elif value is not None:
            parts.append(f"{option.flag} {value}")
    parts.append(f"--out {out}")
    return " ".join(parts)


def _robot_option(default: str | None = DEFAULT_ROBOT) -> Option:
    text = ROBOT_HELP if default else f"{ROBOT_HELP} (default {DEFAULT_ROBOT}; not with --pool)"
    return Option("robot", "--robot", {"default": default, "choices": list(ROBOTS), "help": text})


def _seed_option(what: str) -> Option:
    return Option("seed", "--seed", {"type": seed, "help": f"{what}, 0 .. 2**32 - 1"})


def _set_env(key: str, convert: Callable[[Any], Any] = lambda v: v, skip: Any = None) -> Any:
    """A ``store`` that sets ``env_kwargs[key]`` unless the value is ``skip``."""

    def store(config: Any, value: Any) -> None:
        if value is not None and value != skip:
            config.env_kwargs[key] = convert(value)

    return store


def _set_learning_rate(config: Any, value: Any) -> None:
    if value is not None:
        config.algo_kwargs["learning_rate"] = float(value)


def _learning_rate(config: TrainConfig) -> str | None:
    rate = algo_kwargs(config).get("learning_rate")
    return None if rate is None else f"{rate:g}"


def _env_text(key: str, join: bool = False) -> Callable[[Any], Any]:
    def render(config: Any) -> Any:
        value = config.env_kwargs.get(key)
        return ",".join(value) if join and value is not None else value

    return render


def _train_run_options() -> tuple[Option, ...]:
    """``train``'s robot, algorithm, budget, seed, envs and validation."""
    return (
        _robot_option(None),
        Option(
            "pool",
            "--pool",
            {
                "choices": list(POOLS),
                "help": "train across the training arms of a pool instead of one robot, on the "
                "robot-agnostic observation (jacobian_ik.train.pools; --n-envs envs per arm)",
            },
        ),
        Option("algo", "--algo", {"choices": ALGOS, "help": "SB3 algorithm"}),
        Option("timesteps", "--timesteps", {"type": positive_int, "help": "training steps (>= 1)"}),
        _seed_option("seed of the agent and the training tasks"),
        Option(
            "n_envs",
            "--n-envs",
            {
                "type": bounded_int(1, MAX_N_ENVS),
                "help": f"parallel envs, 1 .. {MAX_N_ENVS} (with --pool: per arm)",
            },
        ),
        Option(
            "eval_freq", "--eval-freq", {"type": positive_int, "help": "validate every N steps"}
        ),
        Option(
            "eval_episodes",
            "--eval-episodes",
            {
                "type": bounded_int(1, MAX_EVAL_EPISODES),
                "help": f"validation tasks, 1 .. {MAX_EVAL_EPISODES} ({_VALIDATION}; the "
                "snapshot solving most is kept; with --pool: per arm)",
            },
        ),
    )


def _train_algo_env_options() -> tuple[Option, ...]:
    """``train``'s learning rate and vector env."""
    return (
        Option(
            "learning_rate",
            "--learning-rate",
            {
                "type": positive_float,
                "default": None,
                "help": "the optimiser's step (default: the algorithm's; PPO 1e-4 unless the "
                "robot's SelectDefaults has its own)",
            },
            render=_learning_rate,
            store=_set_learning_rate,
        ),
        Option(
            "vec_env",
            "--vec-env",
            {
                "choices": VEC_ENVS,
                "help": "native: the compiled vector env (default); dummy: SB3's DummyVecEnv, "
                "same episodes",
            },
            render=lambda c: None if c.vec_env == "native" else c.vec_env,
        ),
    )


def _train_env_options() -> tuple[Option, ...]:
    """``train``'s selector env options (``env_kwargs``)."""
    return (
        Option(
            "cost",
            "--cost",
            {
                "default": "iterations",
                "choices": ("iterations", "flops"),
                "help": "the reward's cost per decision",
            },
            render=_env_text("cost"),
            store=_set_env("cost", skip="iterations"),
        ),
        Option(
            "methods",
            "--methods",
            {
                "type": method_names,
                "default": None,
                "help": "action set: distinct method names, e.g. transpose,mlm (default)",
            },
            render=_env_text("methods", join=True),
            store=_set_env("methods", lambda v: list(v.split(","))),
        ),
        Option(
            "observation",
            "--observation",
            {
                "default": None,
                "choices": ("robot", POOL_OBSERVATION),
                "help": "the selector's observation: robot (default; its size depends on the "
                "arm) or agnostic (the same on every arm; always with --pool)",
            },
            render=_env_text("observation"),
            store=_set_env("observation"),
        ),
        Option(
            "step",
            "--step",
            {
                "type": positive_float,
                "default": None,
                "help": "task-space step bound h (default: the robot's SelectDefaults.step)",
            },
            render=_env_text("step"),
            store=_set_env("step"),
        ),
    )


@dataclass
class TrainConfig:
    """A training run (written to ``config.json``)."""

    robot: str | None
    algo: str = "ppo"
    timesteps: int = 300_000
    seed: int = 0
    n_envs: int = 8
    eval_freq: int = 25_000
    eval_episodes: int = 1000
    vec_env: str = "native"
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: str = ""
    seconds: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)
    validation: dict[str, Any] = field(default_factory=dict)
    pool: str | None = None

    @staticmethod
    def options() -> tuple[Option, ...]:
        """The options of ``jacobian-ik train``, in the order its command line spells them."""
        return (*_train_run_options(), *_train_algo_env_options(), *_train_env_options())

    @classmethod
    def add_arguments(
        cls, parser: argparse.ArgumentParser, only: Iterable[str] | None = None
    ) -> None:
        """Add the options (those named in ``only``, if given) to ``parser``."""
        chosen = cls._chosen(only)
        _add(parser, cls, chosen)

    @classmethod
    def _chosen(cls, only: Iterable[str] | None) -> list[Option]:
        names = None if only is None else set(only)
        return [o for o in cls.options() if names is None or o.name in names]

    @classmethod
    def from_args(
        cls, args: argparse.Namespace, only: Iterable[str] | None = None, **given: Any
    ) -> TrainConfig:
        """The config of parsed arguments (of the options in ``only``; ``given`` fields set)."""
        config: TrainConfig = _from(cls, cls._chosen(only), args, **given)
        config.settle()
        return config

    def settle(self) -> None:
        """One robot or one pool: without ``pool`` the robot defaults to ``DEFAULT_ROBOT``;
        a pool trains on the robot-agnostic observation (``env_kwargs["observation"]``).

        Raises:
            InvalidInputError: ``robot`` and ``pool`` both given, an unknown pool, or a pool
                with ``observation="robot"``.
        """
        if self.pool is None:
            if self.robot is None:
                self.robot = DEFAULT_ROBOT
            if self.env_kwargs.get("observation") == "robot":  # the default: as if not given
                del self.env_kwargs["observation"]
            return
        if self.robot is not None:
            raise InvalidInputError(
                f"--robot {self.robot} and --pool {self.pool}: give one (a pool names its arms)"
            )
        if self.pool not in POOLS:
            raise InvalidInputError(f"unknown pool {self.pool!r}; known: {', '.join(POOLS)}")
        observation = self.env_kwargs.get("observation", POOL_OBSERVATION)
        if observation != POOL_OBSERVATION:
            raise InvalidInputError(
                f"--observation {observation} with --pool: a pool's arms share the "
                f"{POOL_OBSERVATION} observation only"
            )
        self.env_kwargs["observation"] = POOL_OBSERVATION

    @property
    def trained_on(self) -> str:
        """The robot's name, or the pool's."""
        return str(self.pool or self.robot)

    def command_line(self, out: str | Path) -> str:
        """The ``jacobian-ik train`` command that repeats this config, every setting spelled out."""
        return _render("train", self, self.options(), out)


def episode_steps(robot: str, value: int | None) -> int:
    """``value``, or the robot's RL episode length (``DEFAULTS[robot].rl_episode_steps``;
    50 where it has none)."""
    from ..envs import DEFAULTS

    if value is not None:
        return int(value)
    preset = DEFAULTS[robot].rl_episode_steps if robot in DEFAULTS else None
    return 50 if preset is None else int(preset)


def uses_her(config: ReachTrainConfig | dict[str, Any]) -> bool:
    """Whether a run (a config or its ``config.json``) trains with HER: its ``her`` where set,
    else on for joint control with an off-policy algorithm (sac, td3, tqc) and off otherwise.

    Chosen on validation goals (docs/environments.md): HER's relabelled goals learn the joint
    policy faster; task control learns its straight line without it, so keeps the flat
    observation.
    """
    c = vars(config) if isinstance(config, ReachTrainConfig) else config  # (no copy)
    if c.get("her") is not None:
        return bool(c["her"])
    return c.get("control") == "joint" and c.get("algo", "sac") != "ppo"


def default_reward(control: str, her: bool) -> str:
    """The reward of a run that names none: ``"log"`` for joint control, else ``"sparse"``
    with HER and ``"dense"`` without.

    Chosen on validation goals (docs/environments.md): the joint policy's failures were episodes
    hovering at one to two tolerances from the goal, which the dense reward hardly distinguishes
    from success; the log reward (every halving of the distance worth the same) does. Task
    control keeps the dense reward its settings were chosen with.
    """
    if control == "joint":
        return "log"
    return "sparse" if her else "dense"


def reach_env_kwargs(config: ReachTrainConfig | dict[str, Any]) -> dict[str, Any]:
    """The ``gym.make`` options of the run's env (from a config or its ``config.json``)."""
    c = asdict(config) if isinstance(config, ReachTrainConfig) else dict(config)
    her = uses_her(c)
    reward = c.get("reward_type") or default_reward(c["control"], her)
    return {
        "control": c["control"],
        "controller": c["controller"],
        "tolerance": c["tolerance"],
        "reward_type": reward,
        "goal_conditioned": her,
        "max_episode_steps": episode_steps(c["robot"], c.get("max_episode_steps")),
    }


def _rl_episode_steps() -> str:
    """The RL episode length of every robot that has one (``ReachDefaults.rl_episode_steps``)."""
    steps = {
        name: spec.reach.rl_episode_steps
        for name, spec in ROBOTS.items()
        if spec.reach is not None and spec.reach.rl_episode_steps is not None
    }
    return ", ".join(f"{name} {value}" for name, value in steps.items())


def _set_episode_steps(config: ReachTrainConfig, value: Any) -> None:
    config.max_episode_steps = episode_steps(config.robot, value)


def _set_field(name: str) -> Callable[[Any, Any], None]:
    def store(config: Any, value: Any) -> None:
        setattr(config, name, value)

    return store


def _reach_control_options() -> tuple[Option, ...]:
    """``train-reach``'s robot, algorithm, HER and control."""
    return (
        _robot_option(),
        Option("algo", "--algo", {"choices": REACH_ALGOS, "help": "SB3 / sb3-contrib"}),
        Option(
            "her",
            "--her",
            {
                "action": argparse.BooleanOptionalAction,
                "help": "goal-conditioned observation with HER's replay buffer (default: on "
                "for --control joint with sac, td3 or tqc; off otherwise)",
            },
            render=uses_her,
        ),
        Option("control", "--control", {"choices": ("task", "joint"), "help": "action space"}),
        Option(
            "controller",
            "--controller",
            {"help": "the Jacobian method of task control (a name of jacobian_ik.solvers.METHODS)"},
        ),
        Option(
            "tolerance",
            "--tolerance",
            {
                "type": tolerance_arg,
                "help": "success threshold: rl (about one action's reach), ik (IK precision) "
                "or a number",
            },
        ),
    )


def _reach_run_options() -> tuple[Option, ...]:
    """``train-reach``'s reward, episode length, budget, seed and validation."""
    return (
        Option(
            "reward",
            "--reward",
            {
                "choices": ("dense", "sparse", "log"),
                "default": None,
                "help": "reward type (default: log with --control joint; else dense, sparse "
                "with --her)",
            },
            render=lambda c: c.reward_type or None,
            store=_set_field("reward_type"),
        ),
        Option(
            "episode_steps",
            "--episode-steps",
            {
                "type": positive_int,
                "default": None,
                "help": f"episode length (default: the robot's RL preset: {_rl_episode_steps()})",
            },
            render=lambda c: episode_steps(c.robot, c.max_episode_steps),
            store=_set_episode_steps,
        ),
        Option("timesteps", "--timesteps", {"type": positive_int, "help": "training steps"}),
        _seed_option("seed of the agent and the training goals"),
        Option(
            "eval_freq", "--eval-freq", {"type": positive_int, "help": "validate every N steps"}
        ),
        Option(
            "eval_episodes",
            "--eval-episodes",
            {"type": positive_int, "help": "validation episodes"},
        ),
    )


@dataclass
class ReachTrainConfig:
    """A ``train-reach`` run (written to ``config.json``).

    Attributes:
        robot: A reach robot of :data:`jacobian_ik.envs.ENV_IDS`.
        algo: One of :data:`REACH_ALGOS`.
        her: Goal-conditioned observations with HER (off-policy algorithms only); None:
            :func:`uses_her` (on for joint control with an off-policy algorithm, else off).
        control: ``"task"`` (default) or ``"joint"``.
        controller: The Jacobian method of task control.
        tolerance: ``"rl"`` (default), ``"ik"`` or a number.
        max_episode_steps: Episode length (TimeLimit); None: the robot's
            ``rl_episode_steps`` (:func:`episode_steps`).
        reward_type: ``"dense"``, ``"sparse"`` or ``"log"``; None: :func:`default_reward` (log
            for joint control, else sparse with HER and dense without).
        timesteps: Environment steps of training.
        seed: Seed of the agent and of the training goals (validation:
            :data:`jacobian_ik.train.splits.OWN_VALIDATION`, ``seed + 10_000`` on).
        eval_freq: Validate every this many steps.
        eval_episodes: Validation episodes.
        normalize: Normalise observations (and the dense reward) with SB3's ``VecNormalize``,
            as rl-zoo3 does for the Fetch and Panda reach tasks; its statistics are saved as
            ``vecnormalize.json`` beside ``model.zip`` (``final_vecnormalize.json`` beside
            ``final_model.zip``) and :func:`~jacobian_ik.train.reach_training.load_reach_agent`
            applies them.
        n_envs: Training envs (None: ``N_ENVS`` of the algorithm).
    """

    robot: str
    algo: str = "sac"
    her: bool | None = None
    control: str = "task"
    controller: str = "levenberg"
    tolerance: str | float = "rl"
    max_episode_steps: int | None = None
    reward_type: str | None = None
    timesteps: int = 50_000
    seed: int = 0
    eval_freq: int = 5_000
    eval_episodes: int = 50
    normalize: bool = True
    n_envs: int | None = None
    algo_kwargs: dict[str, Any] = field(default_factory=dict)
    command: str = ""
    seconds: float = 0.0
    versions: dict[str, str] = field(default_factory=dict)

    @staticmethod
    def options() -> tuple[Option, ...]:
        """The options of ``jacobian-ik train-reach``, in the order its command line spells them."""
        return (*_reach_control_options(), *_reach_run_options())

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        """Add the options to ``parser``."""
        _add(parser, cls, cls.options())

    @classmethod
    def from_args(cls, args: argparse.Namespace) -> ReachTrainConfig:
        """The config of parsed arguments."""
        config: ReachTrainConfig = _from(cls, cls.options(), args)
        return config

    def command_line(self, out: str | Path) -> str:
        """The ``jacobian-ik train-reach`` command that repeats this config, every setting
        spelled out."""
        return _render("train-reach", self, self.options(), out)
