//! The one path from a described tree to a [`Model`]: both readers (URDF, MuJoCo) lay out
//! bodies, frames and joints in MuJoCo's order, then [`assemble`] checks the inertias, derives
//! the dof tree and fills the model.

use nalgebra::{DVector, Isometry3, Matrix3, Vector3};

use super::error::ModelError;
use super::model::{Body, Frame, Model};
use super::spatial::Inertia;

/// Position, velocity and effort limits of one movable joint.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Limits {
    /// Lower position limit (`-inf` if none).
    pub lower: f64,
    /// Upper position limit (`inf` if none).
    pub upper: f64,
    /// Velocity limit (`inf` if none).
    pub velocity: f64,
    /// Effort limit (`inf` if none, 0 for an unactuated joint of a MuJoCo model).
    pub effort: f64,
}

/// Joint-space passive forces that MuJoCo puts in `qfrc_passive`: `-d v` (per dof) and the
/// springs `-k (q - q_spring)` of the movable joints.
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Passive {
    /// Viscous damping per dof (`dof_damping`).
    pub damping: Vec<f64>,
    /// Spring stiffness per movable joint (`jnt_stiffness`).
    pub stiffness: Vec<f64>,
    /// Spring rest position per movable joint (`qpos_spring`).
    pub spring_reference: Vec<f64>,
}

/// An actuator that drives one movable joint: `tau_joint = gear * force`.
#[derive(Clone, Debug, PartialEq)]
pub struct Actuator {
    /// The actuator's name.
    pub name: String,
    /// Its index in MuJoCo's `ctrl`.
    pub index: usize,
    /// Index of the joint in [`Model::joint_names`].
    pub joint: usize,
    /// The transmission gear (first component of MuJoCo's `actuator_gear`).
    pub gear: f64,
}

/// Everything a reader lays out; [`assemble`] turns it into a [`Model`].
pub(crate) struct Parts {
    /// Bodies in MuJoCo's order with their joints, placements and dof/q addresses (the
    /// inertial fields are filled by [`assemble`] from `body_inertia`).
    pub bodies: Vec<Body>,
    /// Inertia of each body about its frame origin, in body axes.
    pub body_inertia: Vec<Inertia>,
    /// For error messages: the link (or MuJoCo body) each body stands for.
    pub body_names: Vec<String>,
    /// Index in `joint_names` of each body's joint (None for welded and free joints).
    pub body_joint: Vec<Option<usize>>,
    /// Every frame, in the order of `frame_names`.
    pub frames: Vec<Frame>,
    /// The frames' names (unique).
    pub frame_names: Vec<String>,
    /// The movable joints, in `q` order.
    pub joint_names: Vec<String>,
    /// Limits per movable joint.
    pub limits: Vec<Limits>,
    /// Armature per movable joint (empty: zero).
    pub armature: Vec<f64>,
    /// Damping and springs (empty vectors: none).
    pub passive: Passive,
    /// The actuators that drive movable joints.
    pub actuators: Vec<Actuator>,
    /// Index of each `q` and `v` entry in the source's `qpos`/`qvel` (empty: the same).
    pub qpos_indices: Vec<usize>,
    /// See `qpos_indices`.
    pub dof_indices: Vec<usize>,
    /// Whether the first joint is a free joint (`q` starts with its 7 coordinates).
    pub floating_base: bool,
    /// Gravity acceleration in world axes.
    pub gravity: Vector3<f64>,
}

/// Check the parts and build the model.
pub(crate) fn assemble(mut parts: Parts) -> Result<Model, ModelError> {
    for (body, inertia) in parts.bodies.iter_mut().zip(&parts.body_inertia) {
        body.mass = inertia.mass;
        body.com = inertia.com();
        body.inertia_com = inertia_about_com(inertia);
    }
    check_moving_masses(&parts)?;
    let mut frame_lookup = std::collections::HashMap::new();
    for (f, name) in parts.frame_names.iter().enumerate() {
        if frame_lookup.insert(name.clone(), f).is_some() {
            return Err(ModelError::DuplicateName {
                kind: "frame",
                name: name.clone(),
            });
        }
    }
    let (dof_body, dof_parent) = dof_tree(&parts.bodies);
    let nv = dof_body.len();
    let n = parts.joint_names.len();
    let base = if parts.floating_base { 7 } else { 0 };
    let column = |f: fn(&Limits) -> f64| DVector::from_iterator(n, parts.limits.iter().map(f));
    let passive = &parts.passive;
    let or_zeros = |x: &[f64], len: usize| {
        if x.is_empty() {
            DVector::zeros(len)
        } else {
            DVector::from_column_slice(x)
        }
    };
    let identity_or = |x: Vec<usize>, len: usize| {
        if x.is_empty() {
            (0..len).collect()
        } else {
            x
        }
    };
    Ok(Model {
        qpos_indices: identity_or(parts.qpos_indices, base + n),
        dof_indices: identity_or(parts.dof_indices, nv),
        q_min: column(|l| l.lower),
        q_max: column(|l| l.upper),
        v_max: column(|l| l.velocity),
        effort_max: column(|l| l.effort),
        armature: or_zeros(&parts.armature, n),
        damping: or_zeros(&passive.damping, nv),
        stiffness: or_zeros(&passive.stiffness, n),
        spring_reference: or_zeros(&passive.spring_reference, n),
        actuators: parts.actuators,
        nq: base + n,
        nv,
        floating_base: parts.floating_base,
        gravity: parts.gravity,
        total_mass: parts.bodies.iter().map(|b| b.mass).sum(),
        bodies: parts.bodies,
        frames: parts.frames,
        frame_names: parts.frame_names,
        frame_lookup,
        joint_names: parts.joint_names,
        dof_body,
        dof_parent,
    })
}

/// A joint that moves nothing with mass (and has no armature) would make the mass matrix
/// singular; so would a model without mass.
fn check_moving_masses(parts: &Parts) -> Result<(), ModelError> {
    let bodies = &parts.bodies;
    let mut subtree: Vec<f64> = bodies.iter().map(|b| b.mass).collect();
    for b in (1..bodies.len()).rev() {
        subtree[bodies[b].parent] += subtree[b];
    }
    let no_mass = || ModelError::InvalidInertia {
        link: parts.body_names[0].clone(),
        reason: "the robot has zero total mass".to_string(),
    };
    // A moving root reports the total first (it is then the first massless "joint").
    if (parts.floating_base || bodies.len() == 1) && subtree[0] <= 0.0 {
        return Err(no_mass());
    }
    let massless = (1..bodies.len()).find(|&b| {
        let armature =
            parts.body_joint[b].map_or(0.0, |j| parts.armature.get(j).copied().unwrap_or(0.0));
        bodies[b].ndof > 0 && subtree[b] <= 0.0 && armature <= 0.0
    });
    match massless {
        None if subtree[0] <= 0.0 => Err(no_mass()),
        None => Ok(()),
        Some(b) => Err(ModelError::InvalidInertia {
            link: parts.body_names[b].clone(),
            reason: format!(
                "joint `{}` moves only massless links (the mass matrix would be singular)",
                parts.body_joint[b].map_or("free", |j| parts.joint_names[j].as_str())
            ),
        }),
    }
}

/// Body of every dof and the next dof towards the world (None at the first dof of the tree).
fn dof_tree(bodies: &[Body]) -> (Vec<usize>, Vec<Option<usize>>) {
    let mut dof_body = Vec::new();
    let mut dof_parent = Vec::new();
    for (b, body) in bodies.iter().enumerate() {
        for k in 0..body.ndof {
            dof_body.push(b);
            let parent = if k > 0 {
                Some(body.first_dof + k - 1)
            } else if b == 0 {
                None
            } else {
                bodies[body.parent].last_support_dof
            };
            dof_parent.push(parent);
        }
    }
    (dof_body, dof_parent)
}

/// Express a body's inertia, given about its frame origin, in the frame `to_body` maps from.
pub(crate) fn transform_inertia(inertia: &Inertia, to_body: &Isometry3<f64>) -> Inertia {
    if inertia.mass == 0.0 {
        return Inertia::default();
    }
    let com = inertia.com();
    let r = to_body.rotation.to_rotation_matrix();
    let inertia_com = inertia_about_com(inertia);
    Inertia::from_com(
        inertia.mass,
        &to_body.transform_point(&com.into()).coords,
        &(r.matrix() * inertia_com * r.matrix().transpose()),
    )
}

/// Rotational inertia about the centre of mass (inverse parallel-axis theorem).
fn inertia_about_com(inertia: &Inertia) -> Matrix3<f64> {
    let c = inertia.com();
    inertia.rot - (Matrix3::identity() * c.norm_squared() - c * c.transpose()) * inertia.mass
}
