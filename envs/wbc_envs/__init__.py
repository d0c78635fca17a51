"""wbc_envs: Gymnasium MuJoCo environments whose action space is a whole-body controller.

Importing the package registers the environments (Gymnasium 1.x has no plugin
auto-loading)::

    import gymnasium
    import wbc_envs

    gymnasium.register_envs(wbc_envs)  # a no-op that tells linters the import is used
    env = gymnasium.make("wbc/PandaReach-v0")

Without the import, ``gymnasium.make("wbc_envs:wbc/PandaReach-v0")`` imports it first: the form
that subprocess workers (e.g. stable-baselines3's ``make_vec_env``) can use.

Every id also has a native vector env (:mod:`wbc_envs.core.vector`: N envs stepped by a pool of
threads of one process)::

    envs = gymnasium.make_vec("wbc/PandaReach-v0", num_envs=4, vectorization_mode="vector_entry_point")

Layout: :mod:`wbc_envs.core` (base env, scene builder, safety accounting), :mod:`wbc_envs.robots`
(one ``RobotSpec`` per robot), :mod:`wbc_envs.controllers` (the whole-body controllers),
:mod:`wbc_envs.tasks` (the environments).
"""

from gymnasium.envs.registration import register, registry

__all__ = ["ENV_IDS"]

ENV_IDS = ("wbc/PandaReach-v0", "wbc/G1Stand-v0", "wbc/Go2Walk-v0")

#: Per id: the env's entry point, its vector entry point (``gymnasium.make_vec``) and its
#: episode length.
_ENTRY_POINTS = {
    "wbc/PandaReach-v0": ("wbc_envs.tasks.panda_reach:PandaReachEnv", "make_panda_reach", 100),
    "wbc/G1Stand-v0": ("wbc_envs.tasks.g1_stand:G1StandEnv", "make_g1_stand", 500),
    "wbc/Go2Walk-v0": ("wbc_envs.tasks.go2_walk:Go2WalkEnv", "make_go2_walk", 1000),
}
for _id, (_entry_point, _vector_entry_point, _steps) in _ENTRY_POINTS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point=_entry_point,
            vector_entry_point=f"wbc_envs.core.vector:{_vector_entry_point}",
            max_episode_steps=_steps,
        )
