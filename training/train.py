"""Train a stable-baselines3 agent on any registered Gymnasium env id.

Examples::

    python -m training.train --env wbc/PandaReach-v0 --algo sac --out runs/reach
    python -m training.train --env wbc/PandaReach-v0 --algo ppo --steps 50000 --n-envs 4 \\
        --vec-env subproc --hp learning_rate=1e-3 --env-kwarg action_mode=torque
    python -m training.train --out runs/reach --resume          # continue from the last checkpoint
    python -m training.train --out runs/reach --resume --steps 60000   # ... and train longer

Hyperparameters come from ``training/configs/<algo>.yaml`` (``--config`` for another file):
the entry of the env id, else its ``default`` entry. Every key is checked against the
algorithm's constructor before anything is built. See :mod:`training.common` for the layout
of the run directory. Ctrl-C saves a checkpoint that ``--resume`` continues from.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import platform
import signal
import sys
import time
import warnings
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import numpy as np

from training.common import (
    ALGO_NAMES,
    CHECKPOINT_PREFIX,
    MONITOR_KEYWORDS,
    OFF_POLICY,
    VEC_ENVS,
    ConfigError,
    EnvFactory,
    RunConfig,
    algo_class,
    checkpoint_paths,
    checkpoints,
    default_policy,
    load_run_config,
    model_kwargs,
    parse_overrides,
    resolve_config,
    write_yaml,
)

EVAL_SEED_OFFSET = 10_000
INTERRUPTED_EXIT_CODE = 130


class TrainingInterrupted(RuntimeError):
    """Training was interrupted (SIGINT); a checkpoint was saved first."""

    def __init__(self, run_dir: Path, steps: int, checkpoint: Path) -> None:
        super().__init__(
            f"interrupted at {steps} steps; checkpoint saved to {checkpoint}; "
            f"continue with: python -m training.train --out {run_dir} --resume"
        )
        self.run_dir, self.steps, self.checkpoint = run_dir, steps, checkpoint


@dataclasses.dataclass
class TrainResult:
    """What :func:`train` returns."""

    run_dir: Path
    model_path: Path
    num_timesteps: int
    wall_time_s: float
    config: RunConfig


def _callbacks(cfg: RunConfig, run_dir: Path, eval_env: Any, resumed: bool) -> list[Any]:
    """The EvalCallback (recording success and episodic cost) and the CheckpointCallback."""
    from stable_baselines3.common.callbacks import CheckpointCallback, EvalCallback

    class SafetyEvalCallback(EvalCallback):
        """EvalCallback that also records each evaluation episode's cost (``costs`` in the npz)."""

        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            self.evaluations_costs: list[list[float]] = []
            self._cost_buffer: list[float] = []

        def _log_success_callback(self, locals_: dict[str, Any], globals_: dict[str, Any]) -> None:
            if locals_["done"]:
                info = locals_["info"]
                success = info.get("is_success")
                if success is not None and not (isinstance(success, float) and math.isnan(success)):
                    self._is_success_buffer.append(bool(success))
                self._cost_buffer.append(float(info.get("episode_cost", 0.0)))

        def _on_step(self) -> bool:
            before = len(self.evaluations_timesteps)
            self._cost_buffer = []
            keep_going = super()._on_step()
            if len(self.evaluations_timesteps) > before:
                self.evaluations_costs.append(self._cost_buffer)
                if self._cost_buffer:
                    self.logger.record("eval/mean_cost", float(np.mean(self._cost_buffer)))
                self.save()
            return keep_going

        def save(self) -> None:
            """Write every field (also ``successes`` and ``costs``) to evaluations.npz."""
            assert self.log_path is not None
            extra: dict[str, Any] = {"costs": self.evaluations_costs}
            if len(self.evaluations_successes) == len(self.evaluations_timesteps):
                extra["successes"] = self.evaluations_successes
            np.savez(
                self.log_path,
                timesteps=self.evaluations_timesteps,
                results=self.evaluations_results,
                ep_lengths=self.evaluations_length,
                **extra,
            )

        def restore(self, path: Path) -> None:
            """Continue the evaluation history of a resumed run."""
            if not path.is_file():
                return
            with np.load(path) as data:
                self.evaluations_timesteps = [int(t) for t in data["timesteps"]]
                self.evaluations_results = [list(r) for r in data["results"]]
                self.evaluations_length = [list(r) for r in data["ep_lengths"]]
                if "successes" in data.files:
                    self.evaluations_successes = [list(r) for r in data["successes"]]
                if "costs" in data.files:
                    self.evaluations_costs = [list(r) for r in data["costs"]]
            if self.evaluations_results:
                self.best_mean_reward = max(float(np.mean(r)) for r in self.evaluations_results)

    class PruningCheckpointCallback(CheckpointCallback):
        """CheckpointCallback that keeps only the newest replay buffer (they are large)."""

        def _on_step(self) -> bool:
            saved = self.n_calls % self.save_freq == 0
            result = super()._on_step()
            if saved:
                _prune_replay_buffers(run_dir, keep=self.num_timesteps)
            return result

    # The eval env is always a DummyVecEnv of one env; SB3 warns when training uses subprocesses.
    warnings.filterwarnings("ignore", message="Training and eval env are not of the same type")
    eval_cb = SafetyEvalCallback(
        eval_env,
        n_eval_episodes=cfg.n_eval_episodes,
        eval_freq=max(cfg.eval_freq // cfg.n_envs, 1),
        log_path=str(run_dir / "eval"),
        best_model_save_path=str(run_dir / "eval"),
        deterministic=True,
        verbose=1,
    )
    if resumed:
        eval_cb.restore(run_dir / "eval" / "evaluations.npz")
    ckpt_cb = PruningCheckpointCallback(
        save_freq=max(cfg.checkpoint_freq // cfg.n_envs, 1),
        save_path=str(run_dir / "checkpoints"),
        name_prefix=CHECKPOINT_PREFIX,
        save_replay_buffer=True,
        save_vecnormalize=True,
    )
    return [eval_cb, ckpt_cb]


def _prune_replay_buffers(run_dir: Path, keep: int) -> None:
    for path in (run_dir / "checkpoints").glob(f"{CHECKPOINT_PREFIX}_replay_buffer_*_steps.pkl"):
        if path != checkpoint_paths(run_dir, keep)["replay_buffer"]:
            path.unlink(missing_ok=True)


def make_envs(cfg: RunConfig, run_dir: Path, resumed: bool) -> tuple[Any, Any]:
    """The training VecEnv (monitored, normalised when configured) and the evaluation VecEnv."""
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecEnv, VecNormalize

    factory = EnvFactory(cfg.env_id, cfg.env_kwargs, ignore_sigint=cfg.vec_env == "subproc")
    vec_cls: type[VecEnv]
    if cfg.vec_env == "native":
        from training.native_vec_env import NativeVecEnv

        vec_cls = NativeVecEnv
    else:
        vec_cls = SubprocVecEnv if cfg.vec_env == "subproc" else DummyVecEnv
    monitor_kwargs = {"info_keywords": MONITOR_KEYWORDS, "override_existing": not resumed}
    train_env = make_vec_env(
        factory,
        n_envs=cfg.n_envs,
        seed=cfg.seed,
        monitor_dir=str(run_dir / "monitor"),
        vec_env_cls=vec_cls,
        monitor_kwargs=monitor_kwargs,
    )
    eval_env = make_vec_env(
        factory,
        n_envs=1,
        seed=cfg.seed + EVAL_SEED_OFFSET,
        monitor_kwargs={"info_keywords": MONITOR_KEYWORDS},
    )
    if cfg.normalize is not None:
        train_env = VecNormalize(train_env, **cfg.normalize)
        eval_env = VecNormalize(eval_env, **{**cfg.normalize, "training": False, "norm_reward": False})
    return train_env, eval_env


def _versions() -> dict[str, str]:
    import gymnasium
    import stable_baselines3
    import torch

    return {
        "python": platform.python_version(),
        "stable_baselines3": stable_baselines3.__version__,
        "torch": str(torch.__version__),
        "gymnasium": gymnasium.__version__,
        "numpy": np.__version__,
        "machine": f"{platform.machine()} {platform.system()}",
    }


def _resolved_constructor(cls: type, kwargs: dict[str, Any]) -> dict[str, Any]:
    """Every constructor argument of the algorithm with its value in this run (as text)."""
    import inspect

    out: dict[str, Any] = {}
    for name, p in inspect.signature(cls.__init__).parameters.items():
        if name in ("self", "env", "_init_setup_model") or p.default is inspect.Parameter.empty:
            continue
        value = kwargs.get(name, p.default)
        out[name] = value if isinstance(value, (bool, int, float, str, type(None))) else repr(value)
    return out


def train(
    env_id: str | None = None,
    algo: str | None = None,
    *,
    steps: int | None = None,
    seed: int = 0,
    n_envs: int | None = None,
    vec_env: str | None = None,
    config: str | Path | None = None,
    overrides: dict[str, Any] | None = None,
    env_kwargs: dict[str, Any] | None = None,
    out: str | Path | None = None,
    resume: bool = False,
    progress_bar: bool = True,
    torch_threads: int = 1,
    verbose: int = 0,
) -> TrainResult:
    """Train one run into ``out`` and return where its model is.

    With ``resume=True`` the run in ``out`` continues from its last checkpoint (model, replay
    buffer, normaliser, step counter), using the run's stored config; ``steps`` may raise its
    total budget. Raises :class:`ConfigError` for bad input before anything is trained, and
    :class:`TrainingInterrupted` after saving a checkpoint when interrupted by SIGINT.
    """
    import torch

    if out is None:
        raise ConfigError("an output directory (--out) is required")
    run_dir = Path(out)
    if resume:
        cfg = load_run_config(run_dir)
        for name, given, stored in (("env", env_id, cfg.env_id), ("algo", algo, cfg.algo)):
            if given is not None and given.lower() != stored.lower():
                raise ConfigError(f"--resume: run {run_dir} was trained with {name} {stored!r}, not {given!r}")
        if steps is not None:
            cfg.total_timesteps = int(steps)
        found = checkpoints(run_dir)
        if not found:
            raise ConfigError(f"--resume: run {run_dir} has no checkpoint in {run_dir / 'checkpoints'}")
    else:
        if env_id is None or algo is None:
            raise ConfigError("--env and --algo are required (or --resume with --out of an existing run)")
        cfg = resolve_config(
            env_id,
            algo,
            seed=seed,
            steps=steps,
            n_envs=n_envs,
            vec_env=vec_env,
            config=config,
            overrides=overrides,
        )
        if env_kwargs:
            cfg.env_kwargs = {**cfg.env_kwargs, **env_kwargs}
        if (run_dir / "config.yaml").exists():
            raise ConfigError(f"{run_dir} already holds a run; use --resume, or another --out")
        found = []

    torch.set_num_threads(max(torch_threads, 1))
    cls = algo_class(cfg.algo)
    if not resume and cfg.vec_env == "subproc":
        EnvFactory(cfg.env_id, cfg.env_kwargs)().close()  # bad env_kwargs: error here, not in a worker
    run_dir.mkdir(parents=True, exist_ok=True)
    train_env, eval_env = make_envs(cfg, run_dir, resumed=resume)
    try:
        if resume:
            last_steps, _ = found[-1]
            paths = checkpoint_paths(run_dir, last_steps)
            if cfg.normalize is not None and paths["vecnormalize"].is_file():
                from stable_baselines3.common.vec_env import VecNormalize

                train_env = VecNormalize.load(str(paths["vecnormalize"]), train_env.venv)
            model = cls.load(str(paths["model"]), env=train_env, tensorboard_log=str(run_dir / "tb"))
            if cfg.algo in OFF_POLICY and paths["replay_buffer"].is_file():
                model.load_replay_buffer(str(paths["replay_buffer"]))
            print(f"resuming {run_dir} at {model.num_timesteps} of {cfg.total_timesteps} steps")
        else:
            kwargs = model_kwargs(cfg, train_env.action_space)
            if cfg.policy is None:
                cfg.policy = default_policy(train_env.observation_space)
            write_yaml(
                run_dir / "config.yaml",
                {
                    "run": cfg.to_dict(),
                    "constructor": _resolved_constructor(cls, kwargs),
                    "versions": _versions(),
                    "created": time.strftime("%Y-%m-%d %H:%M:%S %z"),
                },
            )
            try:
                model = cls(
                    cfg.policy,
                    train_env,
                    seed=cfg.seed,
                    tensorboard_log=str(run_dir / "tb"),
                    verbose=verbose,
                    **kwargs,
                )
            except (TypeError, ValueError, AssertionError) as err:
                (run_dir / "config.yaml").unlink()
                raise ConfigError(f"{cls.__name__} rejected the hyperparameters: {err}") from err

        remaining = cfg.total_timesteps - model.num_timesteps
        start = time.perf_counter()
        if remaining > 0:
            callbacks = _callbacks(cfg, run_dir, eval_env, resumed=resume)
            try:
                model.learn(
                    total_timesteps=remaining,
                    callback=callbacks,
                    tb_log_name="run",
                    reset_num_timesteps=not resume,
                    progress_bar=progress_bar,
                )
            except KeyboardInterrupt:
                path = save_checkpoint(model, run_dir)
                raise TrainingInterrupted(run_dir, model.num_timesteps, path) from None
        else:
            print(f"{run_dir} already has {model.num_timesteps} >= {cfg.total_timesteps} steps")
        wall = time.perf_counter() - start
        save_checkpoint(model, run_dir)
        model.save(str(run_dir / "model.zip"))
        vecnorm = model.get_vec_normalize_env()
        if vecnorm is not None:
            vecnorm.save(str(run_dir / "vecnormalize.pkl"))
        _append_timing(run_dir, model.num_timesteps, wall)
        return TrainResult(run_dir, run_dir / "model.zip", model.num_timesteps, wall, cfg)
    finally:
        for env in (train_env, eval_env):
            try:
                env.close()
            except (EOFError, BrokenPipeError, OSError):  # subprocess workers already gone
                pass


def save_checkpoint(model: Any, run_dir: Path) -> Path:
    """Save model, replay buffer and normaliser at the model's step count; return the model path."""
    paths = checkpoint_paths(run_dir, model.num_timesteps)
    paths["model"].parent.mkdir(parents=True, exist_ok=True)
    model.save(str(paths["model"]))
    if getattr(model, "replay_buffer", None) is not None:
        model.save_replay_buffer(str(paths["replay_buffer"]))
        _prune_replay_buffers(run_dir, keep=model.num_timesteps)
    vecnorm = model.get_vec_normalize_env()
    if vecnorm is not None:
        vecnorm.save(str(paths["vecnormalize"]))
    return paths["model"]


def _append_timing(run_dir: Path, steps: int, wall: float) -> None:
    path = run_dir / "train_time.json"
    history = json.loads(path.read_text()) if path.is_file() else []
    history.append({"num_timesteps": steps, "wall_time_s": round(wall, 3)})
    path.write_text(json.dumps(history, indent=1))


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line of train.py."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--env", help="registered env id, or module:id (e.g. wbc/PandaReach-v0)")
    p.add_argument("--algo", choices=ALGO_NAMES, help="algorithm")
    p.add_argument("--steps", type=int, help="total environment steps (default: the config's n_timesteps)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--n-envs", type=int, help="parallel training envs (default: the config's, else 1)")
    p.add_argument(
        "--vec-env",
        choices=VEC_ENVS,
        help="vectorisation: dummy (in turn), subproc (processes), native (threads of this process); default dummy",
    )
    p.add_argument("--config", help="YAML file of hyperparameters (default: training/configs/<algo>.yaml)")
    p.add_argument("--hp", action="append", metavar="KEY=VALUE", help="override a config key (repeatable)")
    p.add_argument("--env-kwarg", action="append", metavar="KEY=VALUE", help="env keyword argument (repeatable)")
    p.add_argument("--out", required=True, help="run directory")
    p.add_argument("--resume", action="store_true", help="continue the run in --out from its last checkpoint")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--torch-threads", type=int, default=1, help="torch intra-op threads (default 1)")
    p.add_argument("--verbose", type=int, default=0, help="SB3 verbosity (0, 1, 2)")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Entry point; returns the exit code (2 bad input, 130 interrupted)."""
    args = parse_args(argv)
    # A shell starts background jobs with SIGINT ignored; an explicit SIGINT should still stop
    # training with a checkpoint.
    signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        result = train(
            args.env,
            args.algo,
            steps=args.steps,
            seed=args.seed,
            n_envs=args.n_envs,
            vec_env=args.vec_env,
            config=args.config,
            overrides=parse_overrides(args.hp),
            env_kwargs=parse_overrides(args.env_kwarg),
            out=args.out,
            resume=args.resume,
            progress_bar=not args.no_progress,
            torch_threads=args.torch_threads,
            verbose=args.verbose,
        )
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except TrainingInterrupted as err:
        print(f"error: {err}", file=sys.stderr)
        return INTERRUPTED_EXIT_CODE
    rate = result.num_timesteps / max(result.wall_time_s, 1e-9)
    print(
        f"trained {result.config.algo.upper()} on {result.config.env_id}: {result.num_timesteps} steps "
        f"in {result.wall_time_s:.1f} s ({rate:.0f} steps/s); model: {result.model_path}"
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
