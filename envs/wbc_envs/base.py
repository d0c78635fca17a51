"""The base class of the WBC MuJoCo environments.

:class:`WbcMujocoEnv` follows gymnasium's :class:`~gymnasium.envs.mujoco.MujocoEnv` (and is
one): ``render_mode`` (``"human"``, ``"rgb_array"``, ``"depth_array"``, ``"rgbd_tuple"``),
``width``/``height``, ``camera_id``/``camera_name``, ``default_camera_config``,
``frame_skip``, ``reset_noise_scale``, :class:`~gymnasium.utils.EzPickle` pickling, rendering
by gymnasium's ``MujocoRenderer``. What it adds:

* the MuJoCo model is built with ``MjSpec`` from the robot's URDF (:mod:`wbc_envs.scene`),
  next to the ``wbc.Model`` of the same URDF (:attr:`WbcMujocoEnv.wbc_model`);
* :meth:`WbcMujocoEnv.measure_safety` counts, after every physics step, the safety violations
  found in the simulation itself: joint positions outside the URDF limits, joint speeds above
  the URDF velocity limits, requested or applied joint torques above the effort limits, and
  contacts (penetrations) between the robot and the world or between robot links.

``fullpath`` (gymnasium's path of the model file) is the robot's URDF.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
import numpy.typing as npt
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.envs.mujoco.mujoco_env import DEFAULT_SIZE
from gymnasium.spaces import Space

import wbc
from wbc_envs.robots import RobotSpec
from wbc_envs.scene import build_model, build_spec, compile_scene

FloatArray = npt.NDArray[np.float64]

#: Relative tolerance of the violation counts: a limit ``L`` counts as violated past
#: ``L + 1e-6 * scale`` (scale: the joint's range for positions, the limit itself otherwise).
VIOLATION_TOLERANCE = 1e-6

VIOLATION_KINDS = ("joint_position", "joint_velocity", "torque", "collision")


@dataclass
class SafetyCounts:
    """Violations counted over a policy step (one count per joint or contact and physics step)."""

    joint_position: int = 0
    joint_velocity: int = 0
    torque: int = 0
    collision: int = 0
    #: The deepest penetration seen (m, >= 0).
    max_penetration: float = 0.0
    #: The largest relative excess seen, per limit (``[q_max; -q_min; v_max; effort]`` x joints;
    #: negative when within the limit).
    excess: FloatArray | None = None

    def as_dict(self) -> dict[str, int]:
        """The counts per kind, as ``info["violations"]``."""
        return {kind: int(getattr(self, kind)) for kind in VIOLATION_KINDS}

    def worst(self) -> dict[str, float]:
        """The largest relative excess per limit kind (negative: the margin left)."""
        if self.excess is None:
            return {}
        n = self.excess.size // 4
        parts = {"joint_position": self.excess[: 2 * n], "joint_velocity": self.excess[2 * n : 3 * n]}
        parts["torque"] = self.excess[3 * n :]
        return {kind: float(values.max()) for kind, values in parts.items()}

    @property
    def any(self) -> bool:
        """Whether anything was violated."""
        return any(getattr(self, kind) > 0 for kind in VIOLATION_KINDS)


def _as_slice(index: npt.NDArray[np.int64]) -> slice | npt.NDArray[np.int64]:
    """A contiguous index as a slice (faster to read MuJoCo arrays with)."""
    if index.size and np.array_equal(index, np.arange(index[0], index[0] + index.size)):
        return slice(int(index[0]), int(index[0]) + index.size)
    return index


class WbcMujocoEnv(MujocoEnv):
    """A MuJoCo environment whose scene is built from a robot's URDF and capsules."""

    def __init__(
        self,
        robot: RobotSpec,
        frame_skip: int,
        observation_space: Space | None,
        *,
        n_obstacles: int = 0,
        timestep: float = 0.002,
        reset_noise_scale: float = 0.0,
        render_mode: str | None = None,
        width: int = DEFAULT_SIZE,
        height: int = DEFAULT_SIZE,
        camera_id: int | None = None,
        camera_name: str | None = None,
        default_camera_config: dict[str, float] | None = None,
        max_geom: int = 1000,
        visual_options: dict[int, bool] | None = None,
    ) -> None:
        if frame_skip < 1:
            raise ValueError(f"frame_skip must be >= 1, got {frame_skip}")
        if not timestep > 0.0:
            raise ValueError(f"timestep must be > 0, got {timestep}")
        if reset_noise_scale < 0.0:
            raise ValueError(f"reset_noise_scale must be >= 0, got {reset_noise_scale}")
        self.robot = robot
        self.reset_noise_scale = float(reset_noise_scale)
        self.mj_spec, self.obstacle_slots = build_spec(robot, n_obstacles=n_obstacles, timestep=timestep)
        self.wbc_model: wbc.Model = build_model(robot)
        MujocoEnv.__init__(
            self,
            str(wbc.robots.urdf_path(robot.name)),
            frame_skip,
            observation_space,
            render_mode=render_mode,
            width=width,
            height=height,
            camera_id=camera_id,
            camera_name=camera_name,
            default_camera_config=default_camera_config,
            max_geom=max_geom,
            visual_options=visual_options,
        )
        self._index_robot()

    # -- gymnasium.MujocoEnv hooks ---------------------------------------------------------

    def _initialize_simulation(self) -> tuple[mujoco.MjModel, mujoco.MjData]:
        """Compile the scene built from the URDF (instead of reading an XML file)."""
        return compile_scene(self.mj_spec, self.width, self.height)

    # -- robot bookkeeping -----------------------------------------------------------------

    def _index_robot(self) -> None:
        model = self.model
        names = self.wbc_model.joint_names
        mj_names = [model.joint(j).name for j in range(model.njnt) if model.jnt_type[j] != mujoco.mjtJoint.mjJNT_FREE]
        if names != mj_names:
            raise RuntimeError(f"joint order differs: wbc {names} vs MuJoCo {mj_names}")
        self.joint_names: list[str] = names
        joint_ids = [model.joint(n).id for n in names]
        self.qpos_index = np.array([model.jnt_qposadr[j] for j in joint_ids])
        self.qvel_index = np.array([model.jnt_dofadr[j] for j in joint_ids])
        self.q_min = self.wbc_model.q_min.copy()
        self.q_max = self.wbc_model.q_max.copy()
        self.v_max = self.wbc_model.v_max.copy()
        self.effort_max = self.wbc_model.effort_max.copy()
        ctrl_max = model.actuator_ctrlrange[:, 1]
        if not np.allclose(ctrl_max, self.effort_max):
            raise RuntimeError(f"motor ranges {ctrl_max} differ from the URDF effort limits {self.effort_max}")
        robot_bodies = {model.body(link).id for link in self.robot.links}
        self._robot_geom = np.array([model.geom_bodyid[g] in robot_bodies for g in range(model.ngeom)])
        span = self.q_max - self.q_min
        self._upper = np.concatenate((self.q_max, -self.q_min, self.v_max, self.effort_max))
        self._inv_scale = 1.0 / np.concatenate((span, span, self.v_max, self.effort_max))
        self._qpos_slice = _as_slice(self.qpos_index)
        self._qvel_slice = _as_slice(self.qvel_index)

    @property
    def joint_positions(self) -> FloatArray:
        """The robot's joint positions (a copy)."""
        return self.data.qpos[self._qpos_slice].copy()

    @property
    def joint_velocities(self) -> FloatArray:
        """The robot's joint velocities (a copy)."""
        return self.data.qvel[self._qvel_slice].copy()

    def sync_wbc_model(self) -> None:
        """``wbc_model.set_state(qpos, qvel)`` from the simulation."""
        self.wbc_model.set_state(self.data.qpos, self.data.qvel)

    # -- safety ------------------------------------------------------------------------------

    def measure_safety(self, counts: SafetyCounts, requested_torque: FloatArray) -> None:
        """Add the violations of the current simulation state to ``counts``.

        ``requested_torque`` is what the controller put in ``data.ctrl`` (MuJoCo clamps it to
        ``ctrlrange``, so a request past the effort limit is a violation even though the
        applied force, ``actuator_force``, is within it). Contacts count when their distance
        is negative (a penetration) and one of the geoms is the robot's.
        """
        data = self.data
        q = data.qpos[self._qpos_slice]
        values = np.concatenate(
            (
                q,
                -q,
                np.abs(data.qvel[self._qvel_slice]),
                np.maximum(np.abs(requested_torque), np.abs(data.actuator_force)),
            )
        )
        excess = (values - self._upper) * self._inv_scale
        if counts.excess is None:
            counts.excess = excess
        else:
            np.maximum(counts.excess, excess, out=counts.excess)
        if excess.max() > VIOLATION_TOLERANCE:
            n = q.size
            over = excess > VIOLATION_TOLERANCE
            counts.joint_position += int(np.count_nonzero(over[: 2 * n]))
            counts.joint_velocity += int(np.count_nonzero(over[2 * n : 3 * n]))
            counts.torque += int(np.count_nonzero(over[3 * n :]))
        ncon = data.ncon
        if ncon:  # (iterating over data.contact is slow even when empty: read its columns)
            dist = data.contact.dist[:ncon]
            geoms = data.contact.geom[:ncon]
            hits = (dist < 0.0) & (self._robot_geom[geoms[:, 0]] | self._robot_geom[geoms[:, 1]])
            if hits.any():
                counts.collision += int(np.count_nonzero(hits))
                counts.max_penetration = max(counts.max_penetration, -float(dist[hits].min()))
