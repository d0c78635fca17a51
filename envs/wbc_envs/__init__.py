"""wbc_envs: Gymnasium MuJoCo environments whose action space is a whole-body controller.

Importing the package registers the environments (Gymnasium 1.x has no plugin
auto-loading)::

    import gymnasium
    import wbc_envs

    gymnasium.register_envs(wbc_envs)  # a no-op that tells linters the import is used
    env = gymnasium.make("wbc/PandaReach-v0")

Without the import, ``gymnasium.make("wbc_envs:wbc/PandaReach-v0")`` imports it first: the form
that subprocess workers (e.g. stable-baselines3's ``make_vec_env``) can use.
"""

from gymnasium.envs.registration import register, registry

__all__ = ["ENV_IDS"]

ENV_IDS = ("wbc/PandaReach-v0",)

if "wbc/PandaReach-v0" not in registry:
    register(
        id="wbc/PandaReach-v0",
        entry_point="wbc_envs.panda_reach:PandaReachEnv",
        max_episode_steps=100,
    )
