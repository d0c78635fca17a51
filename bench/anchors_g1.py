#!/usr/bin/env python3
"""wbc side by side with TSID and placo on ``g1_tsid_stand`` and ``g1_placo_dyn``, in one run.

The cases are those of ``shared/bench/ANCHORS.md`` (G1 29 joints on a free-floating base, q0 of
the anchors, CoM circle r 2 cm ω π with feed-forward + torso orientation + posture, friction and
torque limits, dt 2 ms). The anchors run through ``shared/bench/anchor_bench.py --job NAME``
(their set-up and timing loop; nothing of it is copied here); the wbc steps run in
``anchor_runner.time_steps`` (the same loop: 500 warm-up steps, 3000 timed, GC disabled, the CoM
error after each step untimed). One wbc step = set_state + CoM reference + stack update + iHQP
solve + computed torque + integration (``v += dv dt``, ``q = q ⊕ (v_old + ½ dv dt) dt``, the
anchors' "apply"); the phase medians are printed too.

- ``wbc-4pt`` (``g1_tsid_stand``): TSID's problem. x = [qddot (35), 4 point forces per foot] =
  59 variables. Contacts: a 6D ``Contact`` task per foot (``surface=True``, Kp 10, Kd 2√Kp,
  reference the initial foot pose), imposed as equalities of the one QP
  (``wbc.constraints.TaskToConstraint``), as TSID imposes them (priority 0); the stack is
  ``com + torso + posture + force regularisation`` with the dynamics, contact equalities,
  cones, normal-force bounds and torque limits as constraints. TSID's cone is the pyramid
  ``|f_x|, |f_y| ≤ μ f_n`` (faces through the cone's edges), which is wbc's inscribed 4-face
  pyramid with ``μ √2``; fMin 1 N / fMax 1000 N bound each foot's total normal force (as TSID's
  Contact6d). TSID's force regularisation (``w_forceRef`` 1e-5 times
  ``|diag(1,1,1e-3,2,2,2) G f|²``, G the 6 x 12 map from the four point forces to the foot
  wrench) is a constant ``GenericTask``.
- ``wbc-4pt-2level``: the same with the contacts a level above the other tasks instead (two
  QPs per step; the formulation before ``TaskToConstraint`` existed).
- ``wbc-4pt-soft``: the same with the contacts soft, weight 10 in the one level of the other
  tasks (the feet may then move a little).
- ``wbc-6d`` (``g1_placo_dyn``): placo's contact model. x = [qddot, a 6D wrench per foot] = 47
  variables; per foot ``Contact(surface=True)`` (placo's "hard" foot task, Kp 10) as equalities
  of the one QP, the friction pyramid on the force (as above), ``CoP`` in the 0.17 x 0.05
  rectangle centred on the ankle-roll frame, ``WrenchLimits`` f_n ≥ 0 (placo's unilateral
  row). Not reproduced: placo's torque cost (1e-3 |τ|², τ depends on the state, wbc has no
  torque task); it is left out.

TSID is not always installed (its source build takes ~20 min on this VM): its rows run only
with ``--anchor-python`` (an interpreter with tsid 1.10, see ANCHORS.md) and are skipped,
saying so, without it. Run (after ``make build``)::

    OMP_NUM_THREADS=1 .venv/bin/python bench/anchors_g1.py --placo-python /work/placo-venv/bin/python \\
        [--anchor-python /path/to/tsid-venv/bin/python]

A benchmark, not a test: nothing is asserted.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from anchor_runner import (
    Job,
    default_anchor_bench,
    interleave,
    print_versions,
    summary,
    time_steps,
)

import wbc
from wbc.constraints import TaskToConstraint
from wbc.constraints.acceleration import TorqueLimits
from wbc.constraints.force import CoP, FrictionCone, WrenchLimits
from wbc.tasks import GenericTask
from wbc.tasks.acceleration import Cartesian, CoM, Contact, DynamicFeasibility, Postural

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "examples"))
from legged_scene import stance  # the examples' stance helper

DT = 0.002
MU = 0.3
#: wbc's 4-face pyramid is inscribed (faces at μ cos(π/4)); TSID's and placo's pass through
#: the cone's edges (|f_x|, |f_y| ≤ μ f_n): the same rows with μ √2.
MU_PYRAMID = MU * math.sqrt(2.0)
FEET = ("left_ankle_roll_link", "right_ankle_roll_link")
#: ANCHORS.md's four contact points per foot (ankle-roll frame).
SOLE = ((-0.05, 0.025, -0.03), (-0.05, -0.025, -0.03), (0.12, 0.03, -0.03), (0.12, -0.03, -0.03))
#: placo's planar contact: 0.17 x 0.05 rectangle centred on the ankle-roll frame.
RECT = (-0.085, 0.085, -0.025, 0.025)
STAND = {
    "hip_pitch_joint": -0.312,
    "knee_joint": 0.669,
    "ankle_pitch_joint": -0.363,
    "elbow_joint": 0.6,
    "left_shoulder_roll_joint": 0.2,
    "right_shoulder_roll_joint": -0.2,
}
RADIUS, OMEGA = 0.02, math.pi
PHASES = ("set_state", "reference", "update", "solve", "torque", "apply")
CASES = ("g1_tsid_stand", "g1_placo_dyn")


def initial_state(model: wbc.Model) -> np.ndarray:
    """ANCHORS.md's q0: the stance, base at identity orientation, soles on z = 0."""
    q = stance(model, STAND)
    model.set_state(q, np.zeros(model.nv))
    position, rotation = model.frame_pose(FEET[0])
    q[2] -= (position + rotation @ np.asarray(SOLE[0]))[2]
    return q


def circle(t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The CoM offset r [sin ωt, 1 − cos ωt, 0] and its two derivatives."""
    s, c = math.sin(OMEGA * t), math.cos(OMEGA * t)
    w = OMEGA
    return (
        RADIUS * np.array([s, 1.0 - c, 0.0]),
        RADIUS * w * np.array([c, s, 0.0]),
        RADIUS * w * w * np.array([-s, c, 0.0]),
    )


def skew(p: np.ndarray) -> np.ndarray:
    """The cross-product matrix of p."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


@dataclass
class Controller:
    """A stack, its solver and what the step needs."""

    model: wbc.Model
    solver: wbc.iHQP
    com: CoM
    dynamics: DynamicFeasibility
    variables: wbc.OptvarHelper
    com0: np.ndarray
    constraints: list[wbc.Constraint]


def build(surface: bool, contact_weight: float | None = None, contacts_as: str = "equality") -> Controller:
    """The controller of ``g1_tsid_stand`` (``surface=False``: 4 point forces per foot) or of
    ``g1_placo_dyn`` (a 6D wrench per foot), at q0. The contacts are equality constraints of
    the one level (``TaskToConstraint``, ``contacts_as="equality"``), a level above the other
    tasks (``"level"``), or (``contact_weight``) soft in the one level with that weight."""
    model = wbc.Model.from_urdf_string(wbc.robots.urdf_text("g1"), floating_base=True)
    q0 = initial_state(model)
    model.set_state(q0, np.zeros(model.nv))
    if surface:
        names, specs = [f"w_{f}" for f in FEET], list(FEET)
        variables = wbc.OptvarHelper({"qddot": model.nv, **{n: 6 for n in names}})
    else:
        specs = [(f, p) for f in FEET for p in SOLE]
        names = [f"f_{i}" for i in range(len(specs))]
        variables = wbc.OptvarHelper({"qddot": model.nv, **{n: 3 for n in names}})
    qddot = variables.get_variable("qddot")
    forces = [variables.get_variable(n) for n in names]

    contacts = []
    for foot in FEET:
        contact = Contact(f"contact_{foot}", model, foot, qddot, surface=True)
        contact.set_kp(10.0)
        contact.reset_reference()
        contacts.append(contact)
    com = CoM(model, qddot)
    com.set_kp(20.0)
    com0 = model.com()
    com.set_reference(com0)
    torso = Cartesian("torso", model, "torso_link", "world", qddot)
    torso.set_kp(20.0)
    torso.set_reference(model.frame_pose("torso_link"))
    posture = Postural(model, qddot)
    posture.set_kp(10.0)
    posture.set_reference(q0)
    soft = 1.0 * com + 1.0 * (torso % [3, 4, 5]) + 1e-2 * posture
    constraints: list[wbc.Constraint] = [DynamicFeasibility("dynamics", model, qddot, forces, specs)]
    dynamics = constraints[0]
    constraints += [FrictionCone(f"cone_{i}", f, model, MU_PYRAMID) for i, f in enumerate(forces)]
    if surface:
        for foot, w in zip(FEET, forces, strict=True):
            constraints.append(CoP(f"cop_{foot}", w, model, foot, *RECT))
            constraints.append(WrenchLimits(f"unilateral_{foot}", w, model, f_min=0.0))
    else:
        generator = np.hstack([np.vstack([np.eye(3), skew(np.asarray(p))]) for p in SOLE])
        weights = np.diag([1.0, 1.0, 1e-3, 2.0, 2.0, 2.0])
        for k, foot in enumerate(FEET):
            own = forces[4 * k : 4 * k + 4]
            total = own[0] + own[1] + own[2] + own[3]
            constraints.append(WrenchLimits(f"normal_{foot}", total, model, f_min=1.0, f_max=1000.0))
            stacked = own[0].vstack(own[1]).vstack(own[2]).vstack(own[3])
            regularisation = GenericTask(f"force_reg_{foot}", weights @ generator, np.zeros(6), stacked)
            soft = soft + 1e-5 * regularisation
    constraints.append(TorqueLimits(model, qddot, forces=forces, contacts=specs))
    if contact_weight is not None:
        stack = soft + contact_weight * contacts[0] + contact_weight * contacts[1]
    elif contacts_as == "level":
        stack = (contacts[0] + contacts[1]) / soft
    else:
        stack = soft
        constraints += [TaskToConstraint(c) for c in contacts]
    for c in constraints:
        stack = stack << c
    solver = wbc.iHQP(stack, backend="active_set", eps_regularisation=1e-8)
    return Controller(model, solver, com, dynamics, variables, com0, constraints)  # type: ignore[arg-type]


def wbc_job(surface: bool, contact_weight: float | None = None, contacts_as: str = "equality") -> None:
    """Time the wbc step of one case; prints its CSV row and its ``#phases`` line."""
    ctl = build(surface, contact_weight, contacts_as)
    model, now = ctl.model, time.perf_counter_ns
    q, v = model.state()
    state: dict[str, Any] = {"q": q.copy(), "v": v.copy()}
    nv = model.nv

    def step(k: int) -> tuple[int, ...]:
        offset, velocity, acceleration = circle(k * DT)
        model.set_state(state["q"], state["v"])
        t1 = now()
        ctl.com.set_reference(ctl.com0 + offset, velocity, acceleration)
        t2 = now()
        ctl.solver.stack.update()
        t3 = now()
        x = ctl.solver.solve()
        t4 = now()
        tau = ctl.dynamics.computed_torque(x)
        t5 = now()
        dv = x[:nv]
        v_old = state["v"]
        state["solved"] = (state["q"], v_old, x, tau)  # for the untimed check
        state["v"] = v_old + DT * dv
        state["q"] = model.integrate(state["q"], v_old + 0.5 * DT * dv, DT)
        return t1, t2, t3, t4, t5, now()

    feet0 = [model.frame_pose(foot)[0].copy() for foot in FEET]
    tau_max = np.asarray(model.effort_max)
    checks = {"foot_drift_mm": 0.0, "dynamics_residual": 0.0, "torque_ratio": 0.0, "not_optimal": 0.0}

    def check(k: int) -> float:
        """The CoM error after the step (mm; 1e9 if the QP failed), and the other checks."""
        q_old, v_old, x, tau = state["solved"]
        model.set_state(q_old, v_old)  # the residual at the state the QP was solved for
        checks["dynamics_residual"] = max(checks["dynamics_residual"], float(np.abs(ctl.dynamics.residual(x)).max()))
        checks["torque_ratio"] = max(checks["torque_ratio"], float(np.max(np.abs(tau) / tau_max)))
        model.set_state(state["q"], state["v"])
        ok = ctl.solver.status == "optimal"
        drift = max(np.linalg.norm(model.frame_pose(f)[0] - p0) for f, p0 in zip(FEET, feet0, strict=True))
        checks["foot_drift_mm"] = max(checks["foot_drift_mm"], float(drift) * 1e3)
        checks["not_optimal"] += 0.0 if ok else 1.0
        return float(np.linalg.norm(model.com() - ctl.com0 - circle(k * DT)[0]) * 1e3) if ok else 1e9

    median, p90, phases, err = time_steps(step, check, PHASES)
    suffix = "-soft" if contact_weight is not None else ("-2level" if contacts_as == "level" else "")
    library = ("wbc-6d" if surface else "wbc-4pt") + suffix
    case = CASES[1] if surface else CASES[0]
    n_constraints = sum(c.get_C().shape[0] for c in ctl.constraints)  # general rows of the one QP
    print(f"{library},{case},{ctl.variables.size},{n_constraints},{median:.1f},{p90:.1f},,,,{err:.3g}")
    print(f"#phases,{library}," + ",".join(f"{k}={v:.2f}" for k, v in phases.items()), flush=True)
    print(f"#check,{library}," + ",".join(f"{k}={v:.3g}" for k, v in checks.items()), flush=True)


#: wbc job name -> its function.
WBC_JOBS: dict[str, Callable[[], None]] = {
    "wbc-4pt": lambda: wbc_job(False),
    "wbc-6d": lambda: wbc_job(True),
    "wbc-4pt-2level": lambda: wbc_job(False, contacts_as="level"),
    "wbc-4pt-soft": lambda: wbc_job(False, 10.0),
}
#: (ours, anchor, whether the contact model is the same).
PAIRS = (
    ("wbc-4pt", "tsid[HQuadProgFast]", True),
    ("wbc-4pt", "tsid[HQuadProg]", True),
    ("wbc-4pt-2level", "tsid[HQuadProgFast]", True),
    ("wbc-4pt-soft", "tsid[HQuadProgFast]", True),
    ("wbc-6d", "placo_dyn", True),
    ("wbc-4pt", "placo_dyn", False),
)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--anchor-python",
        default=os.environ.get("ANCHOR_PYTHON"),
        help="interpreter with tsid 1.10 (ANCHORS.md); without it the TSID rows are skipped",
    )
    ap.add_argument(
        "--placo-python",
        default=os.environ.get("PLACO_PYTHON", "/work/placo-venv/bin/python"),
        help="interpreter with placo 0.10.2",
    )
    ap.add_argument("--anchor-bench", default=str(default_anchor_bench()))
    ap.add_argument("--rounds", type=int, default=3, help="rounds of every job (default 3)")
    ap.add_argument("--job", choices=list(WBC_JOBS), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.job:
        WBC_JOBS[args.job]()
        return
    me = [sys.executable, os.path.abspath(__file__), "--job"]
    jobs = [Job(name, [*me, name]) for name in WBC_JOBS]
    jobs.append(Job("placo-dyn", [args.placo_python, args.anchor_bench, "--job", "placo-dyn"]))
    pythons = {"placo": args.placo_python}
    if args.anchor_python:
        pythons["tsid"] = args.anchor_python
        for qp in ("SolverHQuadProgFast", "SolverHQuadProg"):
            jobs.append(Job(f"tsid-{qp}", [args.anchor_python, args.anchor_bench, "--job", f"tsid-{qp}"]))
    print_versions(pythons, args.anchor_bench)
    if not args.anchor_python:
        print("# TSID rows skipped: no --anchor-python (an interpreter with tsid 1.10) given")
    results = interleave(jobs, args.rounds, CASES)
    top = summary(results, phases=True)
    print()
    for ours, anchor, same in PAIRS:
        if ours in top and anchor in top:
            ratio = top[ours].median_us / top[anchor].median_us
            label = "" if same else " (different contact model: 4 points vs placo's 6D rectangle)"
            goal = "met" if ratio <= 0.5 else "NOT met"
            print(f"{ours} / {anchor}: {ratio:.2f}x, goal <= 0.5x {goal}{label}")
        elif ours in top and anchor.startswith("tsid") and not args.anchor_python:
            print(f"{ours} / {anchor}: not measured (TSID skipped)")


if __name__ == "__main__":
    main()
