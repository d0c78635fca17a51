"""The base class of the WBC MuJoCo environments.

:class:`WbcMujocoEnv` follows gymnasium's :class:`~gymnasium.envs.mujoco.MujocoEnv` (and is
one): ``render_mode`` (``"human"``, ``"rgb_array"``, ``"depth_array"``, ``"rgbd_tuple"``),
``width``/``height``, ``camera_id``/``camera_name``, ``default_camera_config``,
``frame_skip``, ``reset_noise_scale``, :class:`~gymnasium.utils.EzPickle` pickling, rendering
by gymnasium's ``MujocoRenderer``. What it adds:

* the MuJoCo model is built with ``MjSpec`` from the robot's URDF (:mod:`wbc_envs.core.scene`;
  the task adds its objects with the ``task_objects`` hook), next to the ``wbc.Model`` of the
  same URDF (:attr:`WbcMujocoEnv.wbc_model`);
* :meth:`WbcMujocoEnv.simulate` is the frame-skip loop: a task env gives it a control hook
  (physics step index -> motor torques) and gets the safety counts of the policy step;
  :attr:`WbcMujocoEnv.torque_filter`, when set, replaces each physics step's torque (the hook
  :class:`wbc_envs.wrappers.SafetyFilter` installs);
* :meth:`WbcMujocoEnv.measure_safety` counts, after every physics step, the safety violations
  found in the simulation itself: joint positions outside the URDF limits, joint speeds above
  the URDF velocity limits, requested or applied joint torques above the effort limits, and
  contacts (penetrations) between the robot and the world or between robot links, except the
  *allowed contacts*: a foot's contact spheres (:attr:`RobotSpec.contacts`) on the world.
* ``render_mode="human"`` without a display raises ``RuntimeError`` at construction instead
  of letting GLFW abort the interpreter.

``fullpath`` (gymnasium's path of the model file) is the robot's URDF.
"""

from __future__ import annotations

import os
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
import numpy.typing as npt
from gymnasium.envs.mujoco import MujocoEnv
from gymnasium.envs.mujoco.mujoco_env import DEFAULT_SIZE
from gymnasium.spaces import Box, Space
from gymnasium.utils import EzPickle

import wbc
from wbc_envs.core.scene import build_model, build_spec, compile_scene
from wbc_envs.robots import RobotSpec

FloatArray = npt.NDArray[np.float64]

#: Relative tolerance of the violation counts: a limit ``L`` counts as violated past
#: ``L + 1e-6 * scale`` (scale: the joint's range for positions, the limit itself otherwise).
VIOLATION_TOLERANCE = 1e-6

VIOLATION_KINDS = ("joint_position", "joint_velocity", "torque", "collision")

#: The rendering keywords of gymnasium's ``MujocoEnv`` that a task env takes and passes on.
RENDER_KEYWORDS = ("render_mode", "width", "height", "camera_id", "camera_name", "default_camera_config")


def pass_through(env: EzPickle, arguments: dict[str, Any], default_camera_config: dict[str, Any]) -> dict[str, Any]:
    """The keyword pass-through of a task env's ``__init__``.

    ``arguments`` is the ``locals()`` of that ``__init__`` before it binds any other name
    (``self`` and the parameters). They are all recorded for :class:`~gymnasium.utils.EzPickle`
    (which re-creates a pickled env from them); the rendering keywords are returned for
    :meth:`WbcMujocoEnv.__init__`, the task's ``default_camera_config`` when the call gave None.
    """
    kwargs = {name: value for name, value in arguments.items() if name not in ("self", "__class__")}
    EzPickle.__init__(env, **kwargs)
    render = {name: kwargs[name] for name in RENDER_KEYWORDS}
    if render["default_camera_config"] is None:
        render["default_camera_config"] = default_camera_config
    return render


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

    #: Per-physics-step torque hook: ``torque_filter(torque) -> torque``, called in
    #: :meth:`simulate` after the control hook, with the state of that physics step in
    #: :attr:`data`; what it returns goes to the motors and into the safety counts. ``None``
    #: (the default): the controller's torque goes to the motors. A wrapper cannot do this
    #: around ``step()``, which sees only the first and last of the ``frame_skip`` sub-steps;
    #: :class:`wbc_envs.wrappers.SafetyFilter` sets it (on ``env.unwrapped``).
    torque_filter: Callable[[FloatArray], FloatArray] | None = None

    def __init__(
        self,
        robot: RobotSpec,
        frame_skip: int,
        observation_space: Space | None,
        *,
        task_objects: Callable[[mujoco.MjSpec], None] | None = None,
        timestep: float = 0.002,
        floor_size: float = 2.0,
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
        if render_mode == "human":
            require_display()
        self.robot = robot
        self.reset_noise_scale = float(reset_noise_scale)
        self.mj_spec = build_spec(robot, timestep=timestep, floor_size=floor_size)
        if task_objects is not None:
            task_objects(self.mj_spec)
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

    def _set_action_space(self) -> Box:
        """``Box(-1, 1)`` per motor (normalised torques); a task env may set its own after
        ``__init__`` (e.g. the whole-body controller's references)."""
        self.action_space = Box(-1.0, 1.0, shape=(self.model.nu,), dtype=np.float32)
        return self.action_space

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
        robot_bodies = {model.body(link).id for link in (*self.robot.links, *self.robot.feet)}
        self._robot_geom = np.array([model.geom_bodyid[g] in robot_bodies for g in range(model.ngeom)])
        allowed = {model.geom(f"{c.frame}_contact{i}").id for c in self.robot.contacts for i in range(len(c.points))}
        #: The robot geoms whose contacts with the world are allowed (the feet's spheres).
        self.allowed_contact_geoms = np.array([g in allowed for g in range(model.ngeom)])
        robot, foot = self._robot_geom, self.allowed_contact_geoms
        either = robot[:, None] | robot[None, :]
        allowed_pair = (foot[:, None] & ~robot[None, :]) | (~robot[:, None] & foot[None, :])
        #: Per geom pair: whether a penetration between them counts as a collision (one of them
        #: is the robot's, and it is not an allowed contact): one table lookup per contact.
        self._counted_pair = either & ~allowed_pair
        span = self.q_max - self.q_min
        n = span.size
        self._upper = np.concatenate((self.q_max, -self.q_min, self.v_max, self.effort_max))
        self._inv_scale = 1.0 / np.concatenate((span, span, self.v_max, self.effort_max))
        # [q; -q; |v|; max(|tau requested|, |tau applied|)], written in place at every physics step
        self._values = np.empty(4 * n)
        self._value_parts = (self._values[:n], self._values[n : 2 * n], self._values[2 * n : 3 * n])
        self._torque_part = self._values[3 * n :]
        self._applied = np.empty(n)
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

    # -- stepping ----------------------------------------------------------------------------

    def check_action(self, action: Any) -> FloatArray:
        """The action as float64, clipped to ``[-1, 1]``; ``ValueError`` for a wrong shape or
        non-finite entries (naming them)."""
        a = np.asarray(action, dtype=np.float64)
        if a.shape != self.action_space.shape:
            raise ValueError(f"action of shape {a.shape}, expected {self.action_space.shape}")
        bad = np.flatnonzero(~np.isfinite(a))
        if bad.size:
            raise ValueError(f"action entries {bad.tolist()} are not finite: {a[bad].tolist()}")
        return np.clip(a, -1.0, 1.0)

    def simulate(
        self, control: Callable[[int], FloatArray], measure: Callable[[int], None] | None = None
    ) -> SafetyCounts:
        """Run the ``frame_skip`` physics steps of a policy step; return their safety counts.

        Before physics step ``k`` (kinematics, contacts and velocities current),
        ``control(k)`` returns the motor torques (it may also set ``data.xfrc_applied``);
        :attr:`torque_filter`, if set, replaces them.
        MuJoCo steps as ``mj_step2`` then ``mj_step1``, so that the state the next control
        reads is fully computed. ``measure(k)``, if given, is called in between: there
        ``data.contact`` and the constraint forces (``efc_force``, ``mj_contactForce``) are
        those of the step just solved.
        """
        model, data = self.model, self.data
        counts = SafetyCounts()
        for k in range(self.frame_skip):
            torque = control(k)
            if self.torque_filter is not None:
                torque = self.torque_filter(torque)
            data.ctrl[:] = torque
            mujoco.mj_step2(model, data)
            if measure is not None:
                measure(k)
            mujoco.mj_step1(model, data)
            self.measure_safety(counts, torque)
        return counts

    # -- safety ------------------------------------------------------------------------------

    def measure_safety(self, counts: SafetyCounts, requested_torque: FloatArray) -> None:
        """Add the violations of the current simulation state to ``counts``.

        ``requested_torque`` is what the controller put in ``data.ctrl`` (MuJoCo clamps it to
        ``ctrlrange``, so a request past the effort limit is a violation even though the
        applied force, ``actuator_force``, is within it). Contacts count when their distance
        is negative (a penetration) and one of the geoms is the robot's, unless it is an
        allowed contact (a foot sphere on a world geom).
        """
        data = self.data
        q = data.qpos[self._qpos_slice]
        positions, negated, speeds = self._value_parts
        positions[:] = q
        np.negative(q, out=negated)
        np.abs(data.qvel[self._qvel_slice], out=speeds)
        np.abs(requested_torque, out=self._torque_part)
        np.abs(data.actuator_force, out=self._applied)
        np.maximum(self._torque_part, self._applied, out=self._torque_part)
        excess = (self._values - self._upper) * self._inv_scale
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
            contact = data.contact
            dist = contact.dist[:ncon]
            geoms = contact.geom[:ncon]
            hits = (dist < 0.0) & self._counted_pair[geoms[:, 0], geoms[:, 1]]
            if hits.any():
                counts.collision += int(np.count_nonzero(hits))
                counts.max_penetration = max(counts.max_penetration, -float(dist[hits].min()))


def require_display() -> None:
    """Raise ``RuntimeError`` when no window can open (``render_mode="human"`` would make GLFW
    abort the interpreter): no ``DISPLAY``/``WAYLAND_DISPLAY`` on Linux, or ``MUJOCO_GL`` set
    to an offscreen back-end."""
    backend = os.environ.get("MUJOCO_GL", "").lower()
    if backend in ("egl", "osmesa"):
        raise RuntimeError(
            f'render_mode="human" needs a window, but MUJOCO_GL={backend} renders offscreen only; '
            'use render_mode="rgb_array" or unset MUJOCO_GL on a machine with a display'
        )
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise RuntimeError(
            'render_mode="human" needs a display, and neither DISPLAY nor WAYLAND_DISPLAY is set; '
            'use render_mode="rgb_array" (offscreen, MUJOCO_GL=egl) instead'
        )
