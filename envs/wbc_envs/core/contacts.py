"""Contact forces as MuJoCo measures them."""

from __future__ import annotations

import mujoco
import numpy as np
import numpy.typing as npt

FloatArray = npt.NDArray[np.float64]


def contact_resultants(model: mujoco.MjModel, data: mujoco.MjData) -> tuple[int, float, FloatArray]:
    """MuJoCo's contact forces at the current constraint solution (read them after
    ``mj_step``/``mj_step2``, when ``data.contact`` and ``efc_force`` belong together).

    Returns the number of active contacts (normal force > 1e-9 N), the largest ``|f_t| / f_n``
    of a single contact, and per body (rows, ``nbody x 3``) the resultant world force its
    contacts exert on it (the body of a contact: its second geom's, or its first's when the
    second is the world's; zero for a body without contacts). A foot on several points is
    statically indeterminate: MuJoCo shares its load among the points its own way, so single
    points can differ from a controller's forces while each foot's resultant (what the
    controller's forces add up to) agrees.
    """
    resultant = np.zeros((model.nbody, 3))
    n = data.ncon
    if n == 0:
        return 0, 0.0, resultant
    forces = np.zeros((n, 6))
    for i in range(n):
        mujoco.mj_contactForce(model, data, i, forces[i])
    active = forces[:, 0] > 1e-9
    if not active.any():
        return 0, 0.0, resultant
    contact = data.contact  # (one struct-of-arrays view: reading its fields per contact is slow)
    frames = contact.frame[:n].reshape(n, 3, 3)[active]  # rows: normal (geom 0 -> geom 1), tangents
    geoms = contact.geom[:n][active]
    f = forces[active, :3]
    worst = float(np.max(np.hypot(f[:, 1], f[:, 2]) / f[:, 0]))  # (np.linalg.norm is slower)
    body = model.geom_bodyid[geoms[:, 1]]
    sign = np.where(body == 0, -1.0, 1.0)
    body = np.where(body == 0, model.geom_bodyid[geoms[:, 0]], body)
    world = np.einsum("nji,nj->ni", frames, f) * sign[:, None]
    np.add.at(resultant, body, world)
    return int(active.sum()), worst, resultant


def count_slipping(feet: FloatArray, mu: float, tolerance: float, min_normal: float) -> int:
    """How many feet slip: rows of ``feet`` (each foot's measured resultant world force, from
    :func:`contact_resultants`) with ``|F_t| > (mu + tolerance) F_n`` and ``F_n > min_normal``
    (a foot touching down, nearly unloaded, is not judged)."""
    normal, tangential = feet[:, 2], np.hypot(feet[:, 0], feet[:, 1])
    return int(np.count_nonzero((normal > min_normal) & (tangential > (mu + tolerance) * normal)))
