//! URDF → [`Model`]: parse, check that the links form a tree, order the tree as MuJoCo does,
//! and merge the links attached by fixed (or locked) joints into the body that carries them.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};

use super::assembly::{assemble, transform_inertia, Limits, Parts, Passive};
use super::error::{closest_names, ModelError};
use super::model::{Body, Frame, JointKind, Model, ModelOptions};
use super::spatial::Inertia;

/// Standard gravity, as MuJoCo's default.
const GRAVITY: Vector3<f64> = Vector3::new(0.0, 0.0, -9.81);

/// Build a model from URDF text.
pub(crate) fn build(xml: &str, options: &ModelOptions) -> Result<Model, ModelError> {
    let robot = urdf_rs::read_from_string(xml).map_err(|e| ModelError::Parse(e.to_string()))?;
    let tree = Tree::new(&robot)?;
    let locked = locked_joints(&robot, options)?;
    let mut builder = Builder::new(&robot, &tree, options.floating_base);
    for &link in &tree.order[1..] {
        builder.add_link(link, &locked)?;
    }
    builder.finish()
}

/// The links as a tree: the parent joint of every link and a depth-first order.
struct Tree {
    /// Parent joint of each link (None for the root).
    parent_joint: Vec<Option<usize>>,
    /// Parent link of each link (the root is its own parent).
    parent_link: Vec<usize>,
    /// Links in depth-first pre-order from the root, the children of a link in the order their
    /// joints appear in the file: the order in which MuJoCo's URDF importer creates bodies.
    order: Vec<usize>,
}

impl Tree {
    fn new(robot: &urdf_rs::Robot) -> Result<Tree, ModelError> {
        let links = name_index("link", robot.links.iter().map(|l| l.name.as_str()))?;
        name_index("joint", robot.joints.iter().map(|j| j.name.as_str()))?;
        let n = robot.links.len();
        let mut parent_joint: Vec<Option<usize>> = vec![None; n];
        let mut parent_link: Vec<usize> = (0..n).collect();
        let mut children: Vec<Vec<usize>> = vec![Vec::new(); n];
        for (j, joint) in robot.joints.iter().enumerate() {
            let link = |name: &str| {
                links
                    .get(name)
                    .copied()
                    .ok_or_else(|| ModelError::UnknownLink {
                        joint: joint.name.clone(),
                        link: name.to_string(),
                    })
            };
            let (parent, child) = (link(&joint.parent.link)?, link(&joint.child.link)?);
            if let Some(other) = parent_joint[child] {
                return Err(ModelError::NotATree(format!(
                    "link `{}` is the child of two joints (`{}` and `{}`)",
                    joint.child.link, robot.joints[other].name, joint.name
                )));
            }
            parent_joint[child] = Some(j);
            parent_link[child] = parent;
            children[parent].push(child);
        }
        let roots: Vec<usize> = (0..n).filter(|&l| parent_joint[l].is_none()).collect();
        let root = match roots.as_slice() {
            [] => {
                return Err(ModelError::NotATree(
                    "every link has a parent joint, so the joints form a loop".to_string(),
                ))
            }
            [root] => *root,
            _ => {
                return Err(ModelError::MultipleRoots {
                    roots: roots.iter().map(|&l| robot.links[l].name.clone()).collect(),
                })
            }
        };
        let order = depth_first(root, &children);
        if order.len() < n {
            let mut reached = vec![false; n];
            order.iter().for_each(|&l| reached[l] = true);
            let lost: Vec<&str> = (0..n)
                .filter(|&l| !reached[l])
                .map(|l| robot.links[l].name.as_str())
                .collect();
            return Err(ModelError::NotATree(format!(
                "the joints between links {} form a loop (they are not connected to the root link `{}`)",
                lost.join(", "),
                robot.links[root].name
            )));
        }
        Ok(Tree {
            parent_joint,
            parent_link,
            order,
        })
    }
}

/// Map names to indices, rejecting duplicates.
fn name_index<'a>(
    kind: &'static str,
    names: impl Iterator<Item = &'a str>,
) -> Result<HashMap<&'a str, usize>, ModelError> {
    let mut index = HashMap::new();
    for (i, name) in names.enumerate() {
        if index.insert(name, i).is_some() {
            return Err(ModelError::DuplicateName {
                kind,
                name: name.to_string(),
            });
        }
    }
    Ok(index)
}

/// Depth-first pre-order, children visited in the given order.
fn depth_first(root: usize, children: &[Vec<usize>]) -> Vec<usize> {
    let mut order = Vec::with_capacity(children.len());
    let mut stack = vec![root];
    while let Some(link) = stack.pop() {
        order.push(link);
        stack.extend(children[link].iter().rev());
    }
    order
}

/// Validate `options.locked_joints` and index them by joint.
fn locked_joints(
    robot: &urdf_rs::Robot,
    options: &ModelOptions,
) -> Result<HashMap<usize, f64>, ModelError> {
    let movable: Vec<String> = robot
        .joints
        .iter()
        .filter(|j| j.joint_type != urdf_rs::JointType::Fixed)
        .map(|j| j.name.clone())
        .collect();
    let mut locked = HashMap::new();
    for (name, value) in &options.locked_joints {
        let j = robot
            .joints
            .iter()
            .position(|j| &j.name == name)
            .ok_or_else(|| ModelError::UnknownJoint {
                name: name.clone(),
                closest: closest_names(name, &movable, 3),
            })?;
        let reason = if robot.joints[j].joint_type == urdf_rs::JointType::Fixed {
            Some("it is a fixed joint".to_string())
        } else if !value.is_finite() {
            Some(format!("its value {value} is not finite"))
        } else {
            None
        };
        if let Some(reason) = reason {
            return Err(ModelError::InvalidLockedJoint {
                name: name.clone(),
                reason,
            });
        }
        locked.insert(j, *value);
    }
    Ok(locked)
}

/// The limits a URDF joint declares (0 or missing velocity and effort limits read as inf).
fn limits_of(joint: &urdf_rs::Joint) -> Limits {
    let l = &joint.limit;
    // URDF < 1.2 has no way to say "unlimited" but to omit <limit>, which reads as 0..0.
    let unlimited =
        joint.joint_type == urdf_rs::JointType::Continuous || (l.lower == 0.0 && l.upper == 0.0);
    let positive_or_inf = |x: f64| {
        if x > 0.0 && x.is_finite() {
            x
        } else {
            f64::INFINITY
        }
    };
    Limits {
        lower: if unlimited {
            f64::NEG_INFINITY
        } else {
            l.lower
        },
        upper: if unlimited { f64::INFINITY } else { l.upper },
        velocity: positive_or_inf(l.velocity),
        effort: positive_or_inf(l.effort),
    }
}

/// What a URDF joint becomes: a movable joint of a new body, or a rigid attachment.
enum Attachment {
    Movable(JointKind, Limits),
    Rigid(Isometry3<f64>),
}

fn attachment(joint: &urdf_rs::Joint, locked: Option<f64>) -> Result<Attachment, ModelError> {
    use urdf_rs::JointType as T;
    let kind = match joint.joint_type {
        T::Fixed => return Ok(Attachment::Rigid(Isometry3::identity())),
        T::Revolute | T::Continuous => JointKind::Revolute(unit_axis(joint)?),
        T::Prismatic => JointKind::Prismatic(unit_axis(joint)?),
        T::Floating | T::Planar | T::Spherical => {
            return Err(ModelError::UnsupportedJointType {
                joint: joint.name.clone(),
                kind: format!("{:?}", joint.joint_type).to_lowercase(),
            })
        }
    };
    Ok(match locked {
        Some(value) => Attachment::Rigid(kind.motion(value)),
        None => Attachment::Movable(kind, limits_of(joint)),
    })
}

/// The joint's axis, normalised (as MuJoCo does).
fn unit_axis(joint: &urdf_rs::Joint) -> Result<Vector3<f64>, ModelError> {
    let axis = Vector3::from(joint.axis.xyz.0);
    let norm = axis.norm();
    if norm.is_finite() && norm > 1e-12 {
        Ok(axis / norm)
    } else {
        Err(ModelError::InvalidAxis {
            joint: joint.name.clone(),
            axis: joint.axis.xyz.0,
        })
    }
}

/// A URDF `<origin>` as a transform (rpy = fixed-axis roll about x, then pitch about y, then yaw about z).
fn pose(origin: &urdf_rs::Pose) -> Isometry3<f64> {
    let [r, p, y] = origin.rpy.0;
    Isometry3::from_parts(
        Translation3::from(Vector3::from(origin.xyz.0)),
        UnitQuaternion::from_euler_angles(r, p, y),
    )
}

fn is_finite(origin: &urdf_rs::Pose) -> bool {
    origin
        .xyz
        .iter()
        .chain(origin.rpy.iter())
        .all(|x| x.is_finite())
}

/// A link's inertia in its own frame, validated.
fn link_inertia(link: &urdf_rs::Link) -> Result<Inertia, ModelError> {
    let inertial = &link.inertial;
    let mass = inertial.mass.value;
    let i = &inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let invalid = |reason: String| ModelError::InvalidInertia {
        link: link.name.clone(),
        reason,
    };
    if !mass.is_finite() || mass < 0.0 {
        return Err(invalid(format!("mass {mass} is negative or not finite")));
    }
    if tensor.iter().any(|x| !x.is_finite()) {
        return Err(invalid(
            "the inertia tensor has non-finite entries".to_string(),
        ));
    }
    if mass == 0.0 {
        // A massless link (also what a link without <inertial> reads as) is a pure frame.
        if tensor.iter().any(|&x| x != 0.0) {
            return Err(invalid(
                "zero mass with a non-zero inertia tensor".to_string(),
            ));
        }
        return Ok(Inertia::default());
    }
    // A zero tensor is a point mass (sensor frames often carry one); anything else must be
    // positive definite.
    let point_mass = tensor.iter().all(|&x| x == 0.0);
    if !point_mass && tensor.cholesky().is_none() {
        let moments = tensor.symmetric_eigenvalues();
        return Err(invalid(format!(
            "the inertia tensor is neither positive definite nor zero (principal moments {:?})",
            moments.as_slice()
        )));
    }
    let frame = pose(&inertial.origin);
    let rotation = frame.rotation.to_rotation_matrix();
    let inertia_com = rotation.matrix() * tensor * rotation.matrix().transpose();
    Ok(Inertia::from_com(
        mass,
        &frame.translation.vector,
        &inertia_com,
    ))
}

/// Accumulates bodies, frames and joints while the tree is walked in MuJoCo's order.
struct Builder<'a> {
    robot: &'a urdf_rs::Robot,
    tree: &'a Tree,
    floating_base: bool,
    bodies: Vec<Body>,
    /// Inertia of each body about its frame origin, in body axes (sum of its links).
    body_inertia: Vec<Inertia>,
    /// Link carried by each body (the child link of its joint) and the joint's name.
    body_link: Vec<usize>,
    link_body: Vec<usize>,
    link_in_body: Vec<Isometry3<f64>>,
    joint_names: Vec<String>,
    limits: Vec<Limits>,
}

impl<'a> Builder<'a> {
    fn new(robot: &'a urdf_rs::Robot, tree: &'a Tree, floating_base: bool) -> Builder<'a> {
        let n = robot.links.len();
        let root = tree.order[0];
        let (joint, ndof, last) = if floating_base {
            (JointKind::Free, 6, Some(5))
        } else {
            (JointKind::Welded, 0, None)
        };
        let root_body = Body {
            parent: 0,
            placement: Isometry3::identity(),
            joint,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
            first_dof: 0,
            ndof,
            q_index: 0,
            last_support_dof: last,
        };
        Builder {
            robot,
            tree,
            floating_base,
            bodies: vec![root_body],
            body_inertia: vec![Inertia::default()],
            body_link: vec![root],
            link_body: vec![0; n],
            link_in_body: vec![Isometry3::identity(); n],
            joint_names: Vec::new(),
            limits: Vec::new(),
        }
    }

    /// Add a non-root link (its parent link has been added).
    fn add_link(&mut self, link: usize, locked: &HashMap<usize, f64>) -> Result<(), ModelError> {
        let Some(j) = self.tree.parent_joint[link] else {
            return Ok(());
        };
        let joint = &self.robot.joints[j];
        let parent = self.tree.parent_link[link];
        if !is_finite(&joint.origin) {
            return Err(ModelError::Parse(format!(
                "joint `{}` has a non-finite <origin>",
                joint.name
            )));
        }
        let origin = self.link_in_body[parent] * pose(&joint.origin);
        match attachment(joint, locked.get(&j).copied())? {
            Attachment::Rigid(motion) => {
                self.link_body[link] = self.link_body[parent];
                self.link_in_body[link] = origin * motion;
            }
            Attachment::Movable(kind, limits) => self.add_body(link, j, origin, kind, limits),
        }
        let inertia = transform_inertia(
            &link_inertia(&self.robot.links[link])?,
            &self.link_in_body[link],
        );
        self.body_inertia[self.link_body[link]] += inertia;
        Ok(())
    }

    fn add_body(
        &mut self,
        link: usize,
        j: usize,
        placement: Isometry3<f64>,
        kind: JointKind,
        limits: Limits,
    ) {
        let (base_nq, base_nv) = if self.floating_base { (7, 6) } else { (0, 0) };
        let index = self.joint_names.len();
        let parent = self.link_body[self.tree.parent_link[link]];
        self.bodies.push(Body {
            parent,
            placement,
            joint: kind,
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
            first_dof: base_nv + index,
            ndof: 1,
            q_index: base_nq + index,
            last_support_dof: Some(base_nv + index),
        });
        self.body_inertia.push(Inertia::default());
        self.body_link.push(link);
        self.link_body[link] = self.bodies.len() - 1;
        self.link_in_body[link] = Isometry3::identity();
        self.joint_names.push(self.robot.joints[j].name.clone());
        self.limits.push(limits);
    }

    fn finish(mut self) -> Result<Model, ModelError> {
        let root_inertia = link_inertia(&self.robot.links[self.tree.order[0]])?;
        self.body_inertia[0] += root_inertia;
        let frames = self.frames();
        let frame_names = self
            .tree
            .order
            .iter()
            .map(|&l| self.robot.links[l].name.clone())
            .collect();
        let body_names = self
            .body_link
            .iter()
            .map(|&l| self.robot.links[l].name.clone())
            .collect();
        let body_joint = (0..self.bodies.len()).map(|b| b.checked_sub(1)).collect();
        assemble(Parts {
            bodies: self.bodies,
            body_inertia: self.body_inertia,
            body_names,
            body_joint,
            frames,
            frame_names,
            joint_names: self.joint_names,
            limits: self.limits,
            armature: Vec::new(),
            passive: Passive::default(),
            actuators: Vec::new(),
            qpos_indices: Vec::new(),
            dof_indices: Vec::new(),
            floating_base: self.floating_base,
            gravity: GRAVITY,
        })
    }

    fn frames(&self) -> Vec<Frame> {
        let mut frame_of_link = vec![0; self.robot.links.len()];
        self.tree
            .order
            .iter()
            .enumerate()
            .for_each(|(f, &l)| frame_of_link[l] = f);
        self.tree
            .order
            .iter()
            .map(|&l| Frame {
                body: self.link_body[l],
                placement: Some(self.link_in_body[l]).filter(|p| *p != Isometry3::identity()),
                parent: self.tree.parent_joint[l].map(|_| frame_of_link[self.tree.parent_link[l]]),
            })
            .collect()
    }
}
