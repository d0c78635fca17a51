"""Export the project's hyperparameters (``training/configs``) in rl-baselines3-zoo's YAML format.

Example::

    python -m training.export_zoo --out hyperparams
    python -m rl_zoo3.train --algo sac --env wbc/PandaReach-v0 --gym-packages wbc_envs \\
        --conf-file hyperparams/sac.yml --vec-env subproc

Writes ``OUT/<algo>.yml`` for ``sac``, ``ppo`` and ``td3`` (``ppo_lag`` is no rl_zoo3 algorithm),
one entry per env id of ``training/configs/<algo>.yaml`` (``default`` stays ``default``, which
rl_zoo3 also falls back to). The translation:

* kept as they are: constructor arguments, ``n_timesteps``, ``policy``, ``n_envs``, ``env_kwargs``,
  ``learning_rate: lin_<x>`` (the same linear schedule in both);
* ``normalize``: ``true`` here means observations only, so it becomes
  ``{norm_obs: true, norm_reward: false}`` (rl_zoo3's ``true`` normalises rewards too); a
  mapping is kept; ``false`` is dropped;
* ``policy_kwargs`` with ``activation_fn`` becomes the Python string rl_zoo3 evaluates,
  ``"dict(net_arch=[64, 64], activation_fn=nn.Tanh)"``;
* ``action_noise: {type, sigma}`` becomes ``noise_type`` and ``noise_std``;
* ``vec_env``, ``eval_freq``, ``n_eval_episodes``, ``checkpoint_freq`` are rl_zoo3 command-line
  options (``--vec-env``, ``--eval-freq``, ``--eval-episodes``, ``--save-freq``): the file's header
  comment lists them per entry.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

if __package__ in (None, ""):
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import yaml

from training.common import ConfigError, coerce, default_config_path

#: Algorithms rl_zoo3 knows that have a config here.
ZOO_ALGOS = ("sac", "ppo", "td3")
#: Our script keys that are rl_zoo3 command-line options, and those options.
CLI_KEYS = {"vec_env": "--vec-env", "eval_freq": "--eval-freq", "n_eval_episodes": "--eval-episodes"}
#: The ``vec_env`` values rl_zoo3 knows (not ``native``).
ZOO_VEC_ENVS = ("dummy", "subproc")
#: ``checkpoint_freq`` is rl_zoo3's ``--save-freq``.
CLI_KEYS["checkpoint_freq"] = "--save-freq"
ACTIVATION_CLASSES = {
    "relu": "nn.ReLU",
    "tanh": "nn.Tanh",
    "elu": "nn.ELU",
    "leaky_relu": "nn.LeakyReLU",
    "gelu": "nn.GELU",
    "silu": "nn.SiLU",
}


def _python_kwargs(kwargs: dict[str, Any]) -> str:
    """``dict(a=..., activation_fn=nn.Tanh)``: Python source rl_zoo3 ``eval``s (with ``nn`` imported)."""
    parts = []
    for key, value in kwargs.items():
        text = ACTIVATION_CLASSES[value] if key == "activation_fn" else repr(value)
        parts.append(f"{key}={text}")
    return f"dict({', '.join(parts)})"


def zoo_entry(entry: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """One config entry in rl_zoo3's format, and the rl_zoo3 command-line options it implies."""
    out: dict[str, Any] = {}
    options: list[str] = []
    for key, value in coerce(entry).items():
        if key == "vec_env" and value not in ZOO_VEC_ENVS:
            raise ConfigError(f"rl_zoo3's --vec-env is {' or '.join(ZOO_VEC_ENVS)}, not {value!r}")
        if key in CLI_KEYS:
            options.append(f"{CLI_KEYS[key]} {value}")
        elif key == "normalize":
            if value is True:
                out[key] = {"norm_obs": True, "norm_reward": False}
            elif isinstance(value, dict):
                out[key] = dict(value)
            elif value not in (False, None):
                raise ConfigError(f"normalize must be true, false or a mapping, got {value!r}")
        elif key == "policy_kwargs" and isinstance(value, dict) and "activation_fn" in value:
            if value["activation_fn"] not in ACTIVATION_CLASSES:
                choices = sorted(ACTIVATION_CLASSES)
                raise ConfigError(f"activation_fn {value['activation_fn']!r} is not one of {choices}")
            out[key] = _python_kwargs(value)
        elif key == "action_noise":
            out["noise_type"] = value["type"]
            out["noise_std"] = float(value.get("sigma", 0.1))
        else:
            out[key] = value
    return out, options


def export_algo(algo: str, out_dir: Path, config: Path | None = None) -> Path:
    """Write ``out_dir/<algo>.yml`` from ``config`` (default ``training/configs/<algo>.yaml``)."""
    if algo not in ZOO_ALGOS:
        raise ConfigError(f"rl_zoo3 export supports {', '.join(ZOO_ALGOS)}, not {algo!r}")
    path = config or default_config_path(algo)
    data = yaml.safe_load(path.read_text()) or {}
    if not isinstance(data, dict):
        raise ConfigError(f"config file {str(path)!r} must map env ids to hyperparameters")
    entries, header = {}, [f"# rl_zoo3 hyperparameters exported from {path.name} by python -m training.export_zoo."]
    for env_id, entry in data.items():
        entries[env_id], options = zoo_entry(entry or {})
        if options:
            header.append(f"# {env_id}: rl_zoo3 options {' '.join(options)}")
    out_dir.mkdir(parents=True, exist_ok=True)
    target = out_dir / f"{algo}.yml"
    target.write_text("\n".join(header) + "\n" + yaml.safe_dump(entries, sort_keys=False, default_flow_style=None))
    return target


def main(argv: list[str] | None = None) -> int:
    """Entry point; exit code 2 on bad input."""
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", required=True, help="folder for <algo>.yml (rl_zoo3's --conf-file)")
    p.add_argument("--algos", nargs="+", default=list(ZOO_ALGOS), choices=ZOO_ALGOS)
    args = p.parse_args(argv)
    try:
        for algo in args.algos:
            print(f"wrote {export_algo(algo, Path(args.out))}")
    except ConfigError as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
