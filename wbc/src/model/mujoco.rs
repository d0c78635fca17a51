//! A compiled MuJoCo model → [`Model`]: MuJoCo's per-element arrays (bodies, joints, sites,
//! actuators) laid out as the tree of [`assemble`], in MuJoCo's order, with MuJoCo's
//! coordinates.
//!
//! MuJoCo composes a body's joints in order: a hinge turns the body about its axis through the
//! anchor `jnt_pos`, a slide translates it along its axis. Each joint here is a body of the
//! tree whose frame is the MuJoCo body frame moved to the joint's anchor; the MuJoCo body (its
//! inertia, its frame, its sites) hangs off the last one, shifted back from the anchor. Bodies
//! without joints are welded to their parent (their inertia merged, their frame kept).

use nalgebra::{Isometry3, Matrix3, Quaternion, Translation3, UnitQuaternion, Vector3};

use super::assembly::{assemble, transform_inertia, Actuator, Limits, Parts, Passive};
use super::error::ModelError;
use super::model::{Body, Frame, JointKind, Model};
use super::spatial::Inertia;

/// MuJoCo's joint types (`mjtJoint`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MujocoJointType {
    /// `mjJNT_FREE`: position and quaternion in `q`, world linear and body angular velocity in `v`.
    Free,
    /// `mjJNT_BALL`: a quaternion in `q`, the body angular velocity in `v` (refused for now).
    Ball,
    /// `mjJNT_SLIDE`: translation along an axis.
    Slide,
    /// `mjJNT_HINGE`: rotation about an axis through the anchor.
    Hinge,
}

impl MujocoJointType {
    /// The type of MuJoCo's integer code (`jnt_type`), None for an unknown code.
    pub fn from_code(code: i64) -> Option<MujocoJointType> {
        match code {
            0 => Some(MujocoJointType::Free),
            1 => Some(MujocoJointType::Ball),
            2 => Some(MujocoJointType::Slide),
            3 => Some(MujocoJointType::Hinge),
            _ => None,
        }
    }
}

/// One MuJoCo body (`body_*` arrays, all in the parent body's frame or the body's own frame).
#[derive(Clone, Debug, PartialEq)]
pub struct MujocoBody {
    /// `body(i).name` (empty names are replaced by the caller).
    pub name: String,
    /// `body_parentid` (the world, body 0, is its own parent).
    pub parent: usize,
    /// `body_pos`: the body frame's origin in the parent body frame.
    pub pos: [f64; 3],
    /// `body_quat` (w, x, y, z): the body frame's orientation in the parent body frame.
    pub quat: [f64; 4],
    /// `body_mass`.
    pub mass: f64,
    /// `body_ipos`: the centre of mass in the body frame.
    pub ipos: [f64; 3],
    /// `body_iquat` (w, x, y, z): the principal axes of inertia in the body frame.
    pub iquat: [f64; 4],
    /// `body_inertia`: the principal moments of inertia.
    pub inertia: [f64; 3],
    /// `body_gravcomp` (gravity compensation is refused when non-zero).
    pub gravcomp: f64,
}

/// One MuJoCo joint (`jnt_*` arrays, with its dof's `dof_*` entries for one-dof joints).
#[derive(Clone, Debug, PartialEq)]
pub struct MujocoJoint {
    /// `joint(i).name`.
    pub name: String,
    /// `jnt_type`.
    pub kind: MujocoJointType,
    /// `jnt_bodyid`.
    pub body: usize,
    /// `jnt_qposadr`.
    pub qpos_address: usize,
    /// `jnt_dofadr`.
    pub dof_address: usize,
    /// `jnt_pos`: the anchor in the body frame (ignored by MuJoCo for free joints).
    pub pos: [f64; 3],
    /// `jnt_axis`: the axis in the body frame (hinge, slide).
    pub axis: [f64; 3],
    /// `qpos0` of a hinge or slide (its `ref`): the position at which the body is at its
    /// `body_pos`/`body_quat` (MuJoCo turns or moves the body by `q - ref`).
    pub reference: f64,
    /// `jnt_limited`.
    pub limited: bool,
    /// `jnt_range`.
    pub range: [f64; 2],
    /// `jnt_stiffness`.
    pub stiffness: f64,
    /// `jnt_actfrclimited`.
    pub actuator_force_limited: bool,
    /// `jnt_actfrcrange`.
    pub actuator_force_range: [f64; 2],
}

/// One MuJoCo site (`site_*` arrays).
#[derive(Clone, Debug, PartialEq)]
pub struct MujocoSite {
    /// `site(i).name`.
    pub name: String,
    /// `site_bodyid`.
    pub body: usize,
    /// `site_pos` in the body frame.
    pub pos: [f64; 3],
    /// `site_quat` (w, x, y, z) in the body frame.
    pub quat: [f64; 4],
}

/// One MuJoCo actuator (`actuator_*` arrays).
#[derive(Clone, Debug, PartialEq)]
pub struct MujocoActuator {
    /// `actuator(i).name`.
    pub name: String,
    /// The joint it drives (`actuator_trnid[0]` for the joint and joint-in-parent
    /// transmissions); None for any other transmission, which is refused.
    pub joint: Option<usize>,
    /// The transmission, for messages (`"joint"`, `"tendon"`, `"site"`, ...).
    pub transmission: String,
    /// `actuator_gear[0]`.
    pub gear: f64,
    /// `Some(gainprm[0])` when the force is `gain * ctrl` (fixed gain, no bias, no
    /// activation dynamics: a motor), so that `ctrlrange` bounds it.
    pub motor_gain: Option<f64>,
    /// `actuator_ctrllimited`.
    pub ctrl_limited: bool,
    /// `actuator_ctrlrange`.
    pub ctrl_range: [f64; 2],
    /// `actuator_forcelimited`.
    pub force_limited: bool,
    /// `actuator_forcerange`.
    pub force_range: [f64; 2],
}

/// One MuJoCo tendon's force-producing properties (tendons that have none are ignored: they
/// do not enter the dynamics).
#[derive(Clone, Debug, PartialEq)]
pub struct MujocoTendon {
    /// `tendon(i).name`.
    pub name: String,
    /// `tendon_limited`.
    pub limited: bool,
    /// `tendon_stiffness`.
    pub stiffness: f64,
    /// `tendon_damping`.
    pub damping: f64,
    /// `tendon_frictionloss`.
    pub frictionloss: f64,
}

/// What [`Model::from_mujoco`] reads from a compiled `mjModel`.
///
/// Supported: the body tree; hinge and slide joints (several per body, at their anchors, with
/// their axes, ranges, armature, damping and springs); one free joint, MuJoCo's first joint,
/// on a child of the world; bodies and sites as frames; actuators on hinge and slide joints
/// (their gear; the effort limit of a joint is the sum over its actuators of `|gear|` times
/// the bound of the actuator force from `ctrlrange` (motors) and `forcerange`, capped by
/// `jnt_actfrcrange`; joints without actuators get 0); gravity.
///
/// Refused with [`ModelError::UnsupportedMujoco`] naming the element: ball joints, free joints
/// elsewhere, equality constraints, tendons with limits, stiffness, damping or friction loss,
/// non-joint transmissions, actuators on free joints, friction loss of dofs, gravity
/// compensation, fluid forces (density or viscosity), armature or stiffness on a free joint.
/// Ignored (they do not change the dynamics): tendons without forces, geoms, contacts and
/// joint margins; velocity limits do not exist in MuJoCo and are inf.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MujocoModel {
    /// Every body, the world first.
    pub bodies: Vec<MujocoBody>,
    /// Every joint, in MuJoCo's order.
    pub joints: Vec<MujocoJoint>,
    /// Every site.
    pub sites: Vec<MujocoSite>,
    /// Every actuator.
    pub actuators: Vec<MujocoActuator>,
    /// Every tendon.
    pub tendons: Vec<MujocoTendon>,
    /// Names of the equality constraints (any is refused).
    pub equalities: Vec<String>,
    /// `dof_armature` (nv).
    pub dof_armature: Vec<f64>,
    /// `dof_damping` (nv).
    pub dof_damping: Vec<f64>,
    /// `dof_frictionloss` (nv).
    pub dof_frictionloss: Vec<f64>,
    /// `qpos_spring` (nq).
    pub qpos_spring: Vec<f64>,
    /// `opt.gravity` (zero if the model disables gravity).
    pub gravity: [f64; 3],
    /// `opt.density`.
    pub density: f64,
    /// `opt.viscosity`.
    pub viscosity: f64,
    /// Index in the full `mjModel`'s `qpos` of each `qpos` entry here (empty: the same).
    pub qpos_indices: Vec<usize>,
    /// Index in the full `mjModel`'s `qvel` of each dof here (empty: the same).
    pub dof_indices: Vec<usize>,
    /// Index in the full `mjModel`'s `ctrl` of each actuator here (empty: the same).
    pub actuator_indices: Vec<usize>,
}

/// Build the model (see [`MujocoModel`]).
pub(crate) fn build(mj: &MujocoModel) -> Result<Model, ModelError> {
    refuse_unsupported(mj)?;
    check_arrays(mj)?;
    let mut tree = Tree::new(mj);
    for b in 1..mj.bodies.len() {
        tree.add_body(mj, b)?;
    }
    tree.finish(mj)
}

fn unsupported(element: String, reason: &str) -> ModelError {
    ModelError::UnsupportedMujoco {
        element,
        reason: reason.to_string(),
    }
}

/// Reject what the model cannot represent.
fn refuse_unsupported(mj: &MujocoModel) -> Result<(), ModelError> {
    if let Some(name) = mj.equalities.first() {
        return Err(unsupported(
            format!("equality constraint `{name}`"),
            "equality constraints are not part of the model",
        ));
    }
    if let Some(t) = mj
        .tendons
        .iter()
        .find(|t| t.limited || t.stiffness != 0.0 || t.damping != 0.0 || t.frictionloss != 0.0)
    {
        return Err(unsupported(
            format!("tendon `{}`", t.name),
            "tendons with limits, stiffness, damping or friction loss are not part of the dynamics",
        ));
    }
    if let Some(a) = mj.actuators.iter().find(|a| a.joint.is_none()) {
        return Err(unsupported(
            format!(
                "actuator `{}` with a {} transmission",
                a.name, a.transmission
            ),
            "only actuators on joints are supported",
        ));
    }
    if let Some(b) = mj.bodies.iter().find(|b| b.gravcomp != 0.0) {
        return Err(unsupported(
            format!("gravity compensation on body `{}`", b.name),
            "body_gravcomp must be 0",
        ));
    }
    if mj.density != 0.0 || mj.viscosity != 0.0 {
        return Err(unsupported(
            "fluid forces (opt.density or opt.viscosity)".to_string(),
            "they must be 0",
        ));
    }
    if let Some(d) = mj.dof_frictionloss.iter().position(|&f| f != 0.0) {
        let joint = mj
            .joints
            .iter()
            .rev()
            .find(|j| j.dof_address <= d)
            .map_or("?", |j| j.name.as_str());
        return Err(unsupported(
            format!("friction loss on joint `{joint}`"),
            "dry friction is a constraint force in MuJoCo; set dof_frictionloss to 0",
        ));
    }
    for (i, joint) in mj.joints.iter().enumerate() {
        let refuse = |reason: &str| Err(unsupported(format!("joint `{}`", joint.name), reason));
        match joint.kind {
            MujocoJointType::Ball => return refuse("ball joints are not supported yet"),
            MujocoJointType::Free => {
                let body = mj.bodies.get(joint.body);
                let alone = mj.joints.iter().filter(|j| j.body == joint.body).count() == 1;
                if i != 0 || body.is_none_or(|b| b.parent != 0) || !alone {
                    return refuse(
                        "a free joint must be the first joint, alone on a child of the world",
                    );
                }
                if joint.stiffness != 0.0 {
                    return refuse("a free joint cannot have a stiffness");
                }
                if mj.dof_armature.iter().take(6).any(|&a| a != 0.0) {
                    return refuse("a free joint cannot have an armature");
                }
            }
            MujocoJointType::Hinge | MujocoJointType::Slide => {}
        }
    }
    if let Some(a) = mj.actuators.iter().find(|a| {
        a.joint
            .and_then(|j| mj.joints.get(j))
            .is_some_and(|j| j.kind == MujocoJointType::Free)
    }) {
        return Err(unsupported(
            format!("actuator `{}` on a free joint", a.name),
            "only actuators on hinge and slide joints are supported",
        ));
    }
    Ok(())
}

/// Reject arrays that are not those of a compiled MuJoCo model.
pub(crate) fn check_arrays(mj: &MujocoModel) -> Result<(), ModelError> {
    let invalid = |message: String| Err(ModelError::InvalidMujoco(message));
    if mj.bodies.is_empty() {
        return invalid("the model has no world body".to_string());
    }
    for (b, body) in mj.bodies.iter().enumerate().skip(1) {
        if body.parent >= b {
            return invalid(format!(
                "body `{}` has parent {} (parents come before their children)",
                body.name, body.parent
            ));
        }
    }
    let (mut nq, mut nv, mut last_body) = (0, 0, 0);
    for joint in &mj.joints {
        let (jq, jv) = if joint.kind == MujocoJointType::Free {
            (7, 6)
        } else {
            (1, 1)
        };
        if joint.body < last_body || joint.body == 0 || joint.body >= mj.bodies.len() {
            return invalid(format!(
                "joint `{}` is on body {} (joints come in body order, not on the world)",
                joint.name, joint.body
            ));
        }
        if joint.qpos_address != nq || joint.dof_address != nv {
            return invalid(format!(
                "joint `{}` has qpos address {} and dof address {}, expected {nq} and {nv}",
                joint.name, joint.qpos_address, joint.dof_address
            ));
        }
        (nq, nv, last_body) = (nq + jq, nv + jv, joint.body);
    }
    for (what, len, expected) in [
        ("qpos_indices", mj.qpos_indices.len(), nq),
        ("dof_indices", mj.dof_indices.len(), nv),
        (
            "actuator_indices",
            mj.actuator_indices.len(),
            mj.actuators.len(),
        ),
    ] {
        if len != 0 && len != expected {
            return invalid(format!(
                "{what} has length {len}, expected {expected} (or 0)"
            ));
        }
    }
    for (what, len, expected) in [
        ("dof_armature", mj.dof_armature.len(), nv),
        ("dof_damping", mj.dof_damping.len(), nv),
        ("dof_frictionloss", mj.dof_frictionloss.len(), nv),
        ("qpos_spring", mj.qpos_spring.len(), nq),
    ] {
        if len != expected {
            return invalid(format!("{what} has length {len}, expected {expected}"));
        }
    }
    if let Some(s) = mj.sites.iter().find(|s| s.body >= mj.bodies.len()) {
        return invalid(format!("site `{}` is on body {}", s.name, s.body));
    }
    if let Some(a) = mj
        .actuators
        .iter()
        .find(|a| a.joint.is_some_and(|j| j >= mj.joints.len()))
    {
        return invalid(format!("actuator `{}` drives joint {:?}", a.name, a.joint));
    }
    let numbers = mj.bodies.iter().flat_map(|b| {
        b.pos
            .iter()
            .chain(&b.quat)
            .chain(&b.ipos)
            .chain(&b.iquat)
            .chain(&b.inertia)
            .chain([&b.mass])
    });
    let joint_numbers = mj.joints.iter().flat_map(|j| {
        j.pos
            .iter()
            .chain(&j.axis)
            .chain([&j.stiffness, &j.reference])
    });
    let site_numbers = mj.sites.iter().flat_map(|s| s.pos.iter().chain(&s.quat));
    if !numbers
        .chain(joint_numbers)
        .chain(site_numbers)
        .chain(&mj.dof_armature)
        .chain(&mj.dof_damping)
        .chain(&mj.qpos_spring)
        .chain(&mj.gravity)
        .all(|x| x.is_finite())
    {
        return invalid("a body, joint or site has a non-finite number".to_string());
    }
    Ok(())
}

/// A rigid transform from MuJoCo's position and (w, x, y, z) quaternion.
fn pose(pos: &[f64; 3], quat: &[f64; 4]) -> Isometry3<f64> {
    let [w, x, y, z] = *quat;
    Isometry3::from_parts(
        Translation3::new(pos[0], pos[1], pos[2]),
        UnitQuaternion::from_quaternion(Quaternion::new(w, x, y, z)),
    )
}

/// A MuJoCo body's inertia about its frame origin, in body axes.
fn body_inertia(body: &MujocoBody) -> Result<Inertia, ModelError> {
    if body.mass < 0.0 || body.inertia.iter().any(|&i| i < 0.0) {
        return Err(ModelError::InvalidInertia {
            link: body.name.clone(),
            reason: format!(
                "mass {} and principal moments {:?} must be non-negative",
                body.mass, body.inertia
            ),
        });
    }
    if body.mass == 0.0 {
        return Ok(Inertia::default());
    }
    let axes = pose(&body.ipos, &body.iquat).rotation.to_rotation_matrix();
    let inertia_com = axes.matrix()
        * Matrix3::from_diagonal(&Vector3::from(body.inertia))
        * axes.matrix().transpose();
    Ok(Inertia::from_com(
        body.mass,
        &Vector3::from(body.ipos),
        &inertia_com,
    ))
}

/// The tree being laid out.
struct Tree {
    bodies: Vec<Body>,
    body_inertia: Vec<Inertia>,
    body_names: Vec<String>,
    body_joint: Vec<Option<usize>>,
    /// For each MuJoCo body: the tree body that carries it and its frame in that body's frame.
    carrier: Vec<(usize, Isometry3<f64>)>,
    joint_names: Vec<String>,
    /// MuJoCo joint index of each movable joint.
    movable: Vec<usize>,
    /// Movable-joint index of each MuJoCo joint.
    movable_of: Vec<Option<usize>>,
    floating_base: bool,
}

impl Tree {
    fn new(mj: &MujocoModel) -> Tree {
        let world = Body {
            parent: 0,
            placement: Isometry3::identity(),
            joint: JointKind::Welded,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
            first_dof: 0,
            ndof: 0,
            q_index: 0,
            last_support_dof: None,
        };
        Tree {
            bodies: vec![world],
            body_inertia: vec![Inertia::default()],
            body_names: vec![mj.bodies[0].name.clone()],
            body_joint: vec![None],
            carrier: vec![(0, Isometry3::identity())],
            joint_names: Vec::new(),
            movable: Vec::new(),
            movable_of: vec![None; mj.joints.len()],
            floating_base: false,
        }
    }

    /// Lay out MuJoCo body `b` (its parent is laid out).
    fn add_body(&mut self, mj: &MujocoModel, b: usize) -> Result<(), ModelError> {
        let body = &mj.bodies[b];
        let (mut parent, in_parent) = self.carrier[body.parent];
        let mut placement = in_parent * pose(&body.pos, &body.quat);
        let mut anchor = Vector3::zeros();
        for (j, joint) in mj.joints.iter().enumerate().filter(|(_, j)| j.body == b) {
            let mut next = Isometry3::identity();
            let (kind, pos) = match joint.kind {
                MujocoJointType::Free => {
                    // MuJoCo sets the pose from q alone (body_pos and jnt_pos are ignored).
                    self.floating_base = true;
                    placement = Isometry3::identity();
                    (JointKind::Free, Vector3::zeros())
                }
                kind => {
                    let axis = Vector3::from(joint.axis);
                    let norm = axis.norm();
                    if norm.is_nan() || norm < 1e-12 {
                        return Err(ModelError::InvalidAxis {
                            joint: joint.name.clone(),
                            axis: joint.axis,
                        });
                    }
                    let axis = axis / norm;
                    let kind = if kind == MujocoJointType::Hinge {
                        JointKind::Revolute(axis)
                    } else {
                        JointKind::Prismatic(axis)
                    };
                    // The body's pose is at q = ref: what follows the joint is moved back by ref.
                    next = kind.motion(-joint.reference);
                    self.movable_of[j] = Some(self.joint_names.len());
                    self.movable.push(j);
                    self.joint_names.push(joint.name.clone());
                    (kind, Vector3::from(joint.pos))
                }
            };
            let ndof = if kind == JointKind::Free { 6 } else { 1 };
            self.bodies.push(Body {
                parent,
                placement: placement * Translation3::from(pos - anchor),
                joint: kind,
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: Matrix3::zeros(),
                first_dof: joint.dof_address,
                ndof,
                q_index: joint.qpos_address,
                last_support_dof: Some(joint.dof_address + ndof - 1),
            });
            self.body_inertia.push(Inertia::default());
            self.body_names.push(body.name.clone());
            self.body_joint.push(self.movable_of[j]);
            parent = self.bodies.len() - 1;
            placement = next;
            anchor = pos;
        }
        let frame = placement * Translation3::from(-anchor);
        self.carrier.push((parent, frame));
        self.body_inertia[parent] += transform_inertia(&body_inertia(body)?, &frame);
        Ok(())
    }

    /// The frames: every body but the world, then every site. The parent of a body's frame
    /// is its parent body's frame, that of a site its body's frame (None on the world).
    fn frames(&self, mj: &MujocoModel) -> (Vec<Frame>, Vec<String>) {
        let frame = |carrier: usize, placement: Isometry3<f64>, parent: usize| Frame {
            body: self.carrier[carrier].0,
            placement: Some(placement).filter(|p| *p != Isometry3::identity()),
            parent: parent.checked_sub(1),
        };
        let bodies = mj
            .bodies
            .iter()
            .enumerate()
            .skip(1)
            .map(|(b, body)| (frame(b, self.carrier[b].1, body.parent), body.name.clone()));
        let sites = mj.sites.iter().map(|site| {
            let placement = self.carrier[site.body].1 * pose(&site.pos, &site.quat);
            (frame(site.body, placement, site.body), site.name.clone())
        });
        bodies.chain(sites).unzip()
    }

    fn finish(self, mj: &MujocoModel) -> Result<Model, ModelError> {
        let (frames, frame_names) = self.frames(mj);
        let movable = &self.movable;
        let joint = |j: usize| &mj.joints[movable[j]];
        let mut effort = vec![0.0; movable.len()];
        let mut actuators = Vec::new();
        for (index, a) in mj.actuators.iter().enumerate() {
            let Some(j) = a.joint.and_then(|j| self.movable_of[j]) else {
                continue;
            };
            effort[j] += a.gear.abs() * force_bound(a);
            actuators.push(Actuator {
                name: a.name.clone(),
                index: mj.actuator_indices.get(index).copied().unwrap_or(index),
                joint: j,
                gear: a.gear,
            });
        }
        let limits = (0..movable.len())
            .map(|j| {
                let jt = joint(j);
                let cap = if jt.actuator_force_limited {
                    largest(&jt.actuator_force_range)
                } else {
                    f64::INFINITY
                };
                let (lower, upper) = if jt.limited {
                    (jt.range[0], jt.range[1])
                } else {
                    (f64::NEG_INFINITY, f64::INFINITY)
                };
                Limits {
                    lower,
                    upper,
                    velocity: f64::INFINITY,
                    effort: effort[j].min(cap),
                }
            })
            .collect();
        let dof = |j: usize| joint(j).dof_address;
        assemble(Parts {
            bodies: self.bodies,
            body_inertia: self.body_inertia,
            body_names: self.body_names,
            body_joint: self.body_joint,
            frames,
            frame_names,
            limits,
            armature: (0..movable.len())
                .map(|j| mj.dof_armature[dof(j)])
                .collect(),
            passive: Passive {
                damping: mj.dof_damping.clone(),
                stiffness: (0..movable.len()).map(|j| joint(j).stiffness).collect(),
                spring_reference: (0..movable.len())
                    .map(|j| mj.qpos_spring[joint(j).qpos_address])
                    .collect(),
            },
            joint_names: self.joint_names,
            actuators,
            qpos_indices: mj.qpos_indices.clone(),
            dof_indices: mj.dof_indices.clone(),
            floating_base: self.floating_base,
            gravity: Vector3::from(mj.gravity),
        })
    }
}

/// The largest magnitude in a range.
fn largest(range: &[f64; 2]) -> f64 {
    range[0].abs().max(range[1].abs())
}

/// Bound on the magnitude of an actuator's force (before the gear).
fn force_bound(a: &MujocoActuator) -> f64 {
    let from_ctrl = match a.motor_gain {
        Some(gain) if a.ctrl_limited => gain.abs() * largest(&a.ctrl_range),
        _ => f64::INFINITY,
    };
    let from_force = if a.force_limited {
        largest(&a.force_range)
    } else {
        f64::INFINITY
    };
    from_ctrl.min(from_force)
}
