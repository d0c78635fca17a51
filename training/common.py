"""Code shared by the training scripts: env ids, configs, env factories, run directories.

A *run directory* is what ``train.py`` writes and what ``evaluate.py``, ``compare.py`` and
``sweep.py`` read::

    RUN/config.yaml             the exact, resolved configuration of the run
    RUN/model.zip               the final model (written when training ends)
    RUN/vecnormalize.pkl        the final normaliser statistics (when normalisation is on)
    RUN/checkpoints/            rl_model_<steps>_steps.zip (+ _replay_buffer_, _vecnormalize_)
    RUN/monitor/                Monitor CSVs of the training envs (return, length, cost, success)
    RUN/eval/evaluations.npz    periodic deterministic evaluations (timesteps, results,
                                ep_lengths, successes, costs); eval/best_model.zip
    RUN/tb/                     TensorBoard logs
    RUN/metrics.json, report.md written by evaluate.py
"""

from __future__ import annotations

import dataclasses
import difflib
import importlib
import inspect
import math
import multiprocessing
import re
import signal
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import yaml

CONFIG_DIR = Path(__file__).resolve().parent / "configs"
ALGO_NAMES = ("sac", "ppo", "td3", "ppo_lag")
OFF_POLICY = ("sac", "td3")
CHECKPOINT_PREFIX = "rl_model"
#: The vectorisations of the training envs: SB3's DummyVecEnv (in turn) and SubprocVecEnv
#: (processes), and the native one (threads of this process, :mod:`training.native_vec_env`).
VEC_ENVS = ("dummy", "subproc", "native")
#: Keys of a config entry that are not constructor arguments of the algorithm.
SPECIAL_KEYS = {
    "n_timesteps": "default training budget in environment steps",
    "policy": "policy name (MlpPolicy, MultiInputPolicy); chosen from the observation space if absent",
    "n_envs": "number of parallel training envs",
    "vec_env": "dummy, subproc or native (threads of one process: training/native_vec_env.py)",
    "normalize": "false, true, or VecNormalize keyword arguments",
    "env_kwargs": "keyword arguments of gymnasium.make",
    "eval_freq": "environment steps between evaluations",
    "n_eval_episodes": "episodes per evaluation",
    "checkpoint_freq": "environment steps between checkpoints",
}
#: Constructor arguments that the scripts set themselves.
RESERVED_KWARGS = {
    "env": "the env is built from --env",
    "seed": "use --seed",
    "tensorboard_log": "logs go to RUN/tb",
    "verbose": "set by the script",
    "_init_setup_model": "internal",
}
ACTIVATIONS = ("relu", "tanh", "elu", "leaky_relu", "gelu", "silu")
NOISE_TYPES = ("normal", "ornstein-uhlenbeck")
#: Namespaces of env ids whose registering package is imported on demand.
NAMESPACE_PACKAGES = {"wbc": "wbc_envs"}


class ConfigError(ValueError):
    """Bad input to a training script, reported before any training starts."""


# --------------------------------------------------------------------------- algorithms


def algo_class(algo: str) -> type:
    """The stable-baselines3 class of ``algo`` (``sac``, ``ppo``, ``td3``; ``ppo_lag``:
    :class:`training.lagrangian.PPOLag`)."""
    name = algo.lower()
    if name not in ALGO_NAMES:
        raise ConfigError(f"unknown algorithm {algo!r}; choose one of {', '.join(ALGO_NAMES)}")
    import stable_baselines3 as sb3

    if name == "ppo_lag":
        from training.lagrangian import PPOLag

        return PPOLag
    return {"sac": sb3.SAC, "ppo": sb3.PPO, "td3": sb3.TD3}[name]


# --------------------------------------------------------------------------- env ids


def split_env_id(env_id: str) -> tuple[str | None, str]:
    """Split ``module:id`` into ``(module, id)``; a plain id gives ``(None, id)``."""
    module, sep, name = env_id.rpartition(":")
    return (module if sep else None), name


def ensure_registered(env_id: str) -> str:
    """Import what registers ``env_id`` and return the id for :func:`gymnasium.make`.

    ``module:id`` imports ``module`` first (Gymnasium's own convention); ids in a known
    namespace (``wbc/...``) import their package (``wbc_envs``). Raises :class:`ConfigError`
    with close matches when the id is not registered.
    """
    module, name = split_env_id(env_id)
    if module is None:
        namespace = name.split("/", 1)[0] if "/" in name else None
        module = NAMESPACE_PACKAGES.get(namespace or "")
        if module is not None and name not in gym.registry:
            try:
                importlib.import_module(module)
            except ImportError as err:
                raise ConfigError(
                    f"env id {name!r} needs the package {module!r}, which does not import: {err}"
                ) from err
    elif name not in gym.registry:
        try:
            importlib.import_module(module)
        except ImportError as err:
            raise ConfigError(f"cannot import module {module!r} of env id {env_id!r}: {err}") from err
    if name not in gym.registry:
        close = difflib.get_close_matches(name, list(gym.registry), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise ConfigError(
            f"unknown env id {name!r}{hint} (register it, or pass 'module:id' so that the "
            "module registering it is imported)"
        )
    return name


class EpisodeCost(gym.Wrapper):
    """Adds ``info["episode_cost"]`` (the running sum of ``info["cost"]``) at every step.

    Also guarantees ``info["is_success"]`` (NaN when the env has no notion of success), so
    that :class:`~stable_baselines3.common.monitor.Monitor` can record both per episode.
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self._episode_cost = 0.0

    def reset(self, **kwargs: Any) -> tuple[Any, dict[str, Any]]:
        self._episode_cost = 0.0
        return self.env.reset(**kwargs)

    def step(self, action: Any) -> tuple[Any, float, bool, bool, dict[str, Any]]:
        obs, reward, terminated, truncated, info = self.env.step(action)
        self._episode_cost += float(info.get("cost", 0.0))
        info["episode_cost"] = self._episode_cost
        info.setdefault("is_success", math.nan)
        return obs, reward, terminated, truncated, info


MONITOR_KEYWORDS = ("is_success", "episode_cost")


@dataclasses.dataclass(frozen=True)
class EnvFactory:
    """Picklable ``gymnasium.make`` of one env id with fixed keyword arguments.

    Registration happens inside the call, so that subprocess and Ray workers can build the
    env from a ``module:id`` id without the parent's imports.
    """

    env_id: str
    env_kwargs: dict[str, Any] = dataclasses.field(default_factory=dict)
    #: In a multiprocessing worker (SubprocVecEnv), ignore SIGINT: the parent handles Ctrl-C,
    #: saves a checkpoint and closes the workers itself.
    ignore_sigint: bool = False

    def __call__(self, **overrides: Any) -> gym.Env:
        if self.ignore_sigint and multiprocessing.parent_process() is not None:
            signal.signal(signal.SIGINT, signal.SIG_IGN)
        name = ensure_registered(self.env_id)
        kwargs = {**self.env_kwargs, **overrides}
        try:
            env = gym.make(name, **kwargs)
        except TypeError as err:
            raise ConfigError(f"cannot make {name!r} with env_kwargs {kwargs}: {err}") from err
        return EpisodeCost(env)


# --------------------------------------------------------------------------- configs


@dataclasses.dataclass
class RunConfig:
    """The resolved configuration of one run, as written to ``RUN/config.yaml``."""

    env_id: str
    algo: str
    seed: int
    total_timesteps: int
    n_envs: int
    vec_env: str
    policy: str | None
    hyperparams: dict[str, Any]
    env_kwargs: dict[str, Any]
    normalize: dict[str, Any] | None
    eval_freq: int
    n_eval_episodes: int
    checkpoint_freq: int
    config_file: str
    config_entry: str

    def to_dict(self) -> dict[str, Any]:
        """Plain data for YAML."""
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> RunConfig:
        """Inverse of :meth:`to_dict`; unknown keys are an error."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(data) - names
        if unknown:
            raise ConfigError(f"unknown keys in run config: {sorted(unknown)}")
        return cls(**data)


def coerce(value: Any) -> Any:
    """Turn YAML strings such as ``3e-4`` (a string in YAML 1.1) into numbers, recursively."""
    if isinstance(value, str) and re.fullmatch(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?", value):
        number = float(value)
        return int(number) if number.is_integer() and "." not in value and "e" not in value.lower() else number
    if isinstance(value, dict):
        return {k: coerce(v) for k, v in value.items()}
    if isinstance(value, list):
        return [coerce(v) for v in value]
    return value


def default_config_path(algo: str) -> Path:
    """``training/configs/<algo>.yaml``."""
    return CONFIG_DIR / f"{algo.lower()}.yaml"


def read_config_entry(path: Path, env_id: str) -> tuple[str, dict[str, Any]]:
    """The entry of ``env_id`` in the config file (or its ``default`` entry) and its name."""
    if not path.is_file():
        raise ConfigError(f"config file {str(path)!r} does not exist")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as err:
        raise ConfigError(f"config file {str(path)!r} is not valid YAML: {err}") from err
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(path)!r} must map env ids to hyperparameters")
    _, name = split_env_id(env_id)
    for key in (env_id, name, "default"):
        if key in data:
            entry = data[key] or {}
            if not isinstance(entry, dict):
                raise ConfigError(f"entry {key!r} of {str(path)!r} must be a mapping")
            return key, coerce(entry)
    return "(none)", {}


def parse_overrides(items: list[str] | None) -> dict[str, Any]:
    """``["learning_rate=1e-3", "policy_kwargs={net_arch: [64, 64]}"]`` -> a dict (YAML values)."""
    out: dict[str, Any] = {}
    for item in items or []:
        key, sep, raw = item.partition("=")
        if not sep or not key.strip():
            raise ConfigError(f"override {item!r} must look like key=value")
        try:
            out[key.strip()] = coerce(yaml.safe_load(raw))
        except yaml.YAMLError as err:
            raise ConfigError(f"value of override {item!r} is not valid YAML: {err}") from err
    return out


def constructor_kwargs(cls: type) -> set[str]:
    """Names of the keyword arguments of ``cls.__init__`` (without ``self``)."""
    return {
        name
        for name, p in inspect.signature(cls.__init__).parameters.items()
        if name != "self" and p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)
    }


def _policy_class(cls: type, policy: str) -> type:
    aliases: dict[str, type] = getattr(cls, "policy_aliases", {})
    if policy not in aliases:
        raise ConfigError(f"unknown policy {policy!r} for {cls.__name__}; choose one of {sorted(aliases)}")
    return aliases[policy]


def validate_hyperparams(algo: str, policy: str | None, hyperparams: dict[str, Any]) -> None:
    """Check every key against the algorithm's (and the policy's) constructor signature."""
    cls = algo_class(algo)
    allowed = constructor_kwargs(cls) - {"policy"}
    for key in hyperparams:
        if key in RESERVED_KWARGS:
            raise ConfigError(f"hyperparameter {key!r} cannot be set in a config ({RESERVED_KWARGS[key]})")
        if key not in allowed:
            close = difflib.get_close_matches(key, sorted(allowed) + list(SPECIAL_KEYS), n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise ConfigError(
                f"unknown hyperparameter {key!r} for {algo.upper()}{hint} "
                f"(constructor arguments: {', '.join(sorted(allowed - set(RESERVED_KWARGS)))}; "
                f"script keys: {', '.join(SPECIAL_KEYS)})"
            )
    policy_kwargs = hyperparams.get("policy_kwargs") or {}
    if not isinstance(policy_kwargs, dict):
        raise ConfigError("policy_kwargs must be a mapping")
    if policy is not None:
        pcls = _policy_class(cls, policy)
        p_allowed = constructor_kwargs(pcls) - {"observation_space", "action_space", "lr_schedule"}
        for key in policy_kwargs:
            if key not in p_allowed:
                raise ConfigError(
                    f"unknown policy_kwargs key {key!r} for {policy} of {algo.upper()}; "
                    f"allowed: {', '.join(sorted(p_allowed))}"
                )
    act = policy_kwargs.get("activation_fn")
    if act is not None and act not in ACTIVATIONS:
        raise ConfigError(f"activation_fn {act!r} is not one of {', '.join(ACTIVATIONS)}")
    noise = hyperparams.get("action_noise")
    if noise is not None:
        if not isinstance(noise, dict) or noise.get("type") not in NOISE_TYPES or set(noise) - {"type", "sigma"}:
            raise ConfigError(f"action_noise must be {{type: {' | '.join(NOISE_TYPES)}, sigma: float}}, got {noise!r}")
    lr = hyperparams.get("learning_rate")
    if isinstance(lr, str) and not re.fullmatch(r"lin_[0-9.eE+-]+", lr):
        raise ConfigError(f"learning_rate must be a number or 'lin_<number>', got {lr!r}")


def resolve_config(
    env_id: str,
    algo: str,
    *,
    seed: int = 0,
    steps: int | None = None,
    n_envs: int | None = None,
    vec_env: str | None = None,
    config: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
) -> RunConfig:
    """Merge the config file entry, the overrides and the command line into a RunConfig.

    Everything is validated here (env id registered, algorithm known, every key known, every
    hyperparameter accepted by the algorithm's constructor), so errors come before training.
    """
    algo = algo.lower()
    algo_class(algo)
    ensure_registered(env_id)
    path = Path(config) if config is not None else default_config_path(algo)
    entry_name, entry = read_config_entry(path, env_id)
    entry = {**entry, **(overrides or {})}
    special = {k: entry.pop(k) for k in list(entry) if k in SPECIAL_KEYS}
    policy = special.get("policy")
    validate_hyperparams(algo, policy, entry)

    normalize = special.get("normalize", False)
    if normalize is True:
        normalize = {"norm_obs": True, "norm_reward": False}
    elif normalize is False or normalize is None:
        normalize = None
    elif not isinstance(normalize, dict):
        raise ConfigError(f"normalize must be true, false or a mapping, got {normalize!r}")
    else:
        from stable_baselines3.common.vec_env import VecNormalize

        bad = set(normalize) - (constructor_kwargs(VecNormalize) - {"venv"})
        if bad:
            raise ConfigError(f"unknown VecNormalize arguments in normalize: {sorted(bad)}")

    env_kwargs = special.get("env_kwargs") or {}
    if not isinstance(env_kwargs, dict):
        raise ConfigError(f"env_kwargs must be a mapping, got {env_kwargs!r}")
    total = int(steps if steps is not None else special.get("n_timesteps", 10_000))
    n = int(n_envs if n_envs is not None else special.get("n_envs", 1))
    venv = vec_env if vec_env is not None else special.get("vec_env", "dummy")
    if venv not in VEC_ENVS:
        raise ConfigError(f"vec_env must be one of {', '.join(VEC_ENVS)}, got {venv!r}")
    if total <= 0 or n <= 0:
        raise ConfigError(f"steps and n_envs must be positive, got steps={total}, n_envs={n}")
    eval_freq = int(special.get("eval_freq", max(total // 10, 1)))
    return RunConfig(
        env_id=env_id,
        algo=algo,
        seed=int(seed),
        total_timesteps=total,
        n_envs=n,
        vec_env=venv,
        policy=policy,
        hyperparams=entry,
        env_kwargs=env_kwargs,
        normalize=normalize,
        eval_freq=eval_freq,
        n_eval_episodes=int(special.get("n_eval_episodes", 10)),
        checkpoint_freq=int(special.get("checkpoint_freq", max(total // 5, 1))),
        config_file=str(path),
        config_entry=entry_name,
    )


class LinearSchedule:
    """Learning rate falling linearly from ``start`` to 0 over training (picklable)."""

    def __init__(self, start: float) -> None:
        self.start = start

    def __call__(self, progress_remaining: float) -> float:
        return progress_remaining * self.start

    def __repr__(self) -> str:
        return f"LinearSchedule({self.start})"


def model_kwargs(cfg: RunConfig, action_space: gym.Space) -> dict[str, Any]:
    """Constructor arguments for the algorithm, with YAML values turned into objects."""
    import torch.nn as nn
    from stable_baselines3.common.noise import NormalActionNoise, OrnsteinUhlenbeckActionNoise

    kwargs = dict(cfg.hyperparams)
    lr = kwargs.get("learning_rate")
    if isinstance(lr, str):
        kwargs["learning_rate"] = LinearSchedule(float(lr[4:]))
    if isinstance(kwargs.get("train_freq"), list):
        kwargs["train_freq"] = tuple(kwargs["train_freq"])
    policy_kwargs = dict(kwargs.get("policy_kwargs") or {})
    if "activation_fn" in policy_kwargs:
        policy_kwargs["activation_fn"] = {
            "relu": nn.ReLU,
            "tanh": nn.Tanh,
            "elu": nn.ELU,
            "leaky_relu": nn.LeakyReLU,
            "gelu": nn.GELU,
            "silu": nn.SiLU,
        }[policy_kwargs["activation_fn"]]
    if policy_kwargs:
        kwargs["policy_kwargs"] = policy_kwargs
    noise = kwargs.get("action_noise")
    if noise is not None:
        shape = action_space.shape or (1,)
        mean, sigma = np.zeros(shape), float(noise.get("sigma", 0.1)) * np.ones(shape)
        cls = NormalActionNoise if noise["type"] == "normal" else OrnsteinUhlenbeckActionNoise
        kwargs["action_noise"] = cls(mean=mean, sigma=sigma)
    return kwargs


def default_policy(observation_space: gym.Space) -> str:
    """``MultiInputPolicy`` for dict observations, else ``MlpPolicy``."""
    return "MultiInputPolicy" if isinstance(observation_space, gym.spaces.Dict) else "MlpPolicy"


# --------------------------------------------------------------------------- run directories


def write_yaml(path: Path, data: Any) -> None:
    """Write plain data as YAML (block style, keys in insertion order)."""
    path.write_text(yaml.safe_dump(data, sort_keys=False, default_flow_style=False))


def load_run_config(run_dir: str | Path) -> RunConfig:
    """Read ``RUN/config.yaml``; a clear error when ``run_dir`` is no run directory."""
    path = Path(run_dir) / "config.yaml"
    if not path.is_file():
        raise ConfigError(f"{str(run_dir)!r} is not a run directory (no config.yaml)")
    data = yaml.safe_load(path.read_text())
    return RunConfig.from_dict(data["run"] if "run" in data else data)


_CKPT = re.compile(rf"{CHECKPOINT_PREFIX}_(\d+)_steps\.zip")


def checkpoints(run_dir: str | Path) -> list[tuple[int, Path]]:
    """``(steps, model path)`` of every checkpoint of a run, oldest first."""
    folder = Path(run_dir) / "checkpoints"
    found = [(int(m.group(1)), p) for p in folder.glob("*.zip") if (m := _CKPT.fullmatch(p.name))]
    return sorted(found)


def checkpoint_paths(run_dir: str | Path, steps: int) -> dict[str, Path]:
    """Paths of the model, replay buffer and normaliser of the checkpoint at ``steps``."""
    folder = Path(run_dir) / "checkpoints"
    return {
        "model": folder / f"{CHECKPOINT_PREFIX}_{steps}_steps.zip",
        "replay_buffer": folder / f"{CHECKPOINT_PREFIX}_replay_buffer_{steps}_steps.pkl",
        "vecnormalize": folder / f"{CHECKPOINT_PREFIX}_vecnormalize_{steps}_steps.pkl",
    }


def load_evaluations(run_dir: str | Path) -> dict[str, np.ndarray]:
    """``RUN/eval/evaluations.npz`` as arrays (empty arrays when the run has none yet)."""
    path = Path(run_dir) / "eval" / "evaluations.npz"
    if not path.is_file():
        return {k: np.zeros((0, 0)) for k in ("results", "ep_lengths", "successes", "costs")} | {
            "timesteps": np.zeros(0, dtype=np.int64)
        }
    with np.load(path) as data:
        return {k: data[k] for k in data.files}


# --------------------------------------------------------------------------- plots


CURVE_PANELS: tuple[tuple[str, str], ...] = (
    ("results", "return"),
    ("successes", "success rate"),
    ("costs", "episodic cost"),
)


def plot_curves(groups: dict[str, list[dict[str, np.ndarray]]], path: Path, title: str) -> Path:
    """Plot return, success and cost against env steps: per group, mean over runs and spread.

    ``groups`` maps a label (e.g. ``"wbc"``) to the evaluations of its runs (one per seed).
    The shaded band is the minimum to maximum over seeds (mean +- std when there are more
    than 3 seeds).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(CURVE_PANELS), figsize=(4.2 * len(CURVE_PANELS), 3.4))
    for (key, label), ax in zip(CURVE_PANELS, axes, strict=True):
        for group, runs in groups.items():
            series = [
                (r["timesteps"], np.nanmean(r[key], axis=1))
                for r in runs
                if key in r and len(r["timesteps"]) and r[key].size
            ]
            if not series:
                continue
            n = min(len(t) for t, _ in series)
            steps = series[0][0][:n]
            values = np.stack([v[:n] for _, v in series])
            mean = np.nanmean(values, axis=0)
            if len(series) > 3:
                lo, hi = mean - np.nanstd(values, axis=0), mean + np.nanstd(values, axis=0)
            else:
                lo, hi = np.nanmin(values, axis=0), np.nanmax(values, axis=0)
            (line,) = ax.plot(steps, mean, label=f"{group} (n={len(series)})")
            ax.fill_between(steps, lo, hi, alpha=0.2, color=line.get_color())
        ax.set_xlabel("environment steps")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[0].legend(loc="best", fontsize="small")
    fig.suptitle(title)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def fmt(value: float | None, digits: int = 2) -> str:
    """A number for a markdown table; ``n/a`` for None or NaN."""
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "n/a"
    return f"{value:.{digits}f}"


def markdown_table(headers: list[str], rows: list[list[str]]) -> str:
    """A GitHub markdown table."""
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join("---" for _ in headers) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)
