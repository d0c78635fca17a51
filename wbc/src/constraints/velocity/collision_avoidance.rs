//! Collision avoidance: link capsules kept apart from each other and from environment shapes
//! by the velocity damper of Faverjon and Tournassoud.

use std::any::Any;

use nalgebra::{DMatrix, Isometry3, Point3, Vector3};

use super::distance::{capsule_box, capsule_capsule, Capsule, Closest};
use crate::constraints::{ConstraintKernel, ConstraintRows};
use crate::error::WbcError;
use crate::model::{frame_jacobian_at, Data, FrameId, Model};
use crate::variables::check_finite;

/// The geometry of an environment object, in its own frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shape {
    /// A sphere centred at the object's origin.
    Sphere {
        /// Radius (`≥ 0`).
        radius: f64,
    },
    /// A capsule (its segment in the object's frame).
    Capsule(Capsule),
    /// A solid box centred at the object's origin, along its axes.
    Box {
        /// Half the box's size along each axis (`≥ 0`).
        half_extents: Vector3<f64>,
    },
}

/// An environment object: a shape at a pose (world). Obstacles do not move during a control
/// step (their velocity is taken as zero); move them between steps with
/// [`CollisionAvoidance::set_obstacle_pose`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Obstacle {
    /// Pose of the object's frame in the world.
    pub pose: Isometry3<f64>,
    /// Its geometry in that frame.
    pub shape: Shape,
}

impl Obstacle {
    /// A sphere at `center` (world).
    pub fn sphere(center: Vector3<f64>, radius: f64) -> Self {
        Self {
            pose: Isometry3::translation(center.x, center.y, center.z),
            shape: Shape::Sphere { radius },
        }
    }

    /// A capsule between `p0` and `p1` (world).
    pub fn capsule(p0: Vector3<f64>, p1: Vector3<f64>, radius: f64) -> Self {
        Self {
            pose: Isometry3::identity(),
            shape: Shape::Capsule(Capsule { p0, p1, radius }),
        }
    }

    /// A box of half extents `half_extents` at `pose`.
    pub fn cuboid(pose: Isometry3<f64>, half_extents: Vector3<f64>) -> Self {
        Self {
            pose,
            shape: Shape::Box { half_extents },
        }
    }

    fn check(&self, name: &str) -> Result<(), WbcError> {
        let what = format!("obstacle '{name}'");
        check_finite(&what, self.pose.translation.vector.as_slice())?;
        check_finite(&what, self.pose.rotation.coords.as_slice())?;
        let sizes: Vec<f64> = match self.shape {
            Shape::Sphere { radius } => vec![radius],
            Shape::Capsule(c) => {
                check_finite(&what, c.p0.as_slice())?;
                check_finite(&what, c.p1.as_slice())?;
                vec![c.radius]
            }
            Shape::Box { half_extents } => half_extents.iter().copied().collect(),
        };
        check_sizes(&what, &sizes)
    }
}

/// Error unless every size is finite and `≥ 0`.
fn check_sizes(what: &str, sizes: &[f64]) -> Result<(), WbcError> {
    check_finite(what, sizes)?;
    if sizes.iter().any(|&s| s < 0.0) {
        return Err(WbcError::InvalidArgument(format!(
            "{what}: radii and half extents must be >= 0, got {sizes:?}"
        )));
    }
    Ok(())
}

/// The velocity damper `ḋ ≥ −gain (d − d_s) / (d_i − d_s)` active when `d < d_i`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamperParameters {
    /// Influence distance `d_i` (m): pairs farther apart are not constrained.
    pub influence_distance: f64,
    /// Safety distance `d_s` (m, `< d_i`): the distance the pair converges to at worst.
    pub safety_distance: f64,
    /// Gain `ξ` (m/s, `> 0`): the approach speed allowed at `d = d_i`.
    pub gain: f64,
}

impl Default for DamperParameters {
    /// `d_i = 0.1 m`, `d_s = 0.01 m`, `ξ = 1 m/s`.
    fn default() -> Self {
        Self {
            influence_distance: 0.1,
            safety_distance: 0.01,
            gain: 1.0,
        }
    }
}

impl DamperParameters {
    fn check(&self) -> Result<(), WbcError> {
        let ok = self.influence_distance.is_finite()
            && self.safety_distance.is_finite()
            && self.safety_distance < self.influence_distance
            && self.gain.is_finite()
            && self.gain > 0.0;
        if ok {
            Ok(())
        } else {
            Err(WbcError::InvalidArgument(format!(
                "CollisionAvoidance: need finite safety distance < influence distance and \
                 gain > 0, got {self:?}"
            )))
        }
    }
}

/// A capsule fixed in a frame of the robot.
struct LinkCapsule {
    name: String,
    frame: FrameId,
    capsule: Capsule,
}

/// What the link capsule of a pair is kept away from.
#[derive(Clone, Copy)]
enum Partner {
    Link(usize),
    Obstacle(usize),
}

/// One constrained pair: a link capsule and a partner.
#[derive(Clone, Copy)]
struct Pair {
    link: usize,
    partner: Partner,
}

/// One row `n̂ᵀ (J_a − J_b) qdot ≥ −ξ (d − d_s) / (d_i − d_s)` per pair, with `d` the signed
/// distance of the pair, `n̂` the unit direction between its closest points (from `b` to `a`)
/// and `J_a`, `J_b` the linear Jacobians of those points (zero for obstacles, which are
/// static during a step): `n̂ᵀ (J_a − J_b) qdot` is `ḋ`.
///
/// The damper (Faverjon and Tournassoud 1987) lets a pair approach at most at speed `ξ` at the
/// influence distance, slower and slower down to zero at the safety distance, and pushes it
/// apart below. A pair at `d ≥ d_i` has an inactive row (zero, bounds `±inf`): the number of
/// rows is always the number of pairs, so the QP keeps its size.
///
/// Build it with [`CollisionAvoidance::new`], then `add_link_capsule`, `add_obstacle` and
/// `add_pair` (link capsules and obstacles share one namespace), then wrap it in a
/// [`Constraint`](crate::constraints::Constraint). After that, obstacles can be moved or
/// replaced, but pairs cannot be added (the constraint's size is fixed).
pub struct CollisionAvoidance {
    nv: usize,
    params: DamperParameters,
    links: Vec<LinkCapsule>,
    obstacles: Vec<(String, Obstacle)>,
    pairs: Vec<Pair>,
    distances: Vec<f64>,
    j_a: DMatrix<f64>,
    j_b: DMatrix<f64>,
}

impl CollisionAvoidance {
    /// An empty set of pairs with damper `params`.
    pub fn new(model: &Model, params: DamperParameters) -> Result<Self, WbcError> {
        params.check()?;
        Ok(Self {
            nv: model.nv(),
            params,
            links: Vec::new(),
            obstacles: Vec::new(),
            pairs: Vec::new(),
            distances: Vec::new(),
            j_a: DMatrix::zeros(6, model.nv()),
            j_b: DMatrix::zeros(6, model.nv()),
        })
    }

    /// Attach the capsule `capsule` (its points in the axes of `frame`) to `frame` under the
    /// name `name`.
    pub fn add_link_capsule(
        &mut self,
        model: &Model,
        name: &str,
        frame: &str,
        capsule: Capsule,
    ) -> Result<(), WbcError> {
        self.check_new_name(name)?;
        let frame = model.frame_id(frame)?;
        let what = format!("link capsule '{name}'");
        check_finite(&what, capsule.p0.as_slice())?;
        check_finite(&what, capsule.p1.as_slice())?;
        check_sizes(&what, &[capsule.radius])?;
        self.links.push(LinkCapsule {
            name: name.into(),
            frame,
            capsule,
        });
        Ok(())
    }

    /// Add an environment object named `name`.
    pub fn add_obstacle(&mut self, name: &str, obstacle: Obstacle) -> Result<(), WbcError> {
        self.check_new_name(name)?;
        obstacle.check(name)?;
        self.obstacles.push((name.into(), obstacle));
        Ok(())
    }

    /// Constrain the link capsule `a` against `b` (a link capsule or an obstacle).
    pub fn add_pair(&mut self, a: &str, b: &str) -> Result<(), WbcError> {
        let link = self.link_index(a)?;
        let partner = match self.link_index(b) {
            Ok(other) if other == link => {
                return Err(WbcError::InvalidArgument(format!(
                    "CollisionAvoidance: pair '{a}'-'{b}' is a capsule with itself"
                )))
            }
            Ok(other) => Partner::Link(other),
            Err(_) => Partner::Obstacle(self.obstacle_index(b)?),
        };
        self.pairs.push(Pair { link, partner });
        self.distances.push(f64::INFINITY);
        Ok(())
    }

    /// Replace the obstacle `name` (shape and pose).
    pub fn set_obstacle(&mut self, name: &str, obstacle: Obstacle) -> Result<(), WbcError> {
        let i = self.obstacle_index(name)?;
        obstacle.check(name)?;
        self.obstacles[i].1 = obstacle;
        Ok(())
    }

    /// Move the obstacle `name` to `pose` (world).
    pub fn set_obstacle_pose(&mut self, name: &str, pose: &Isometry3<f64>) -> Result<(), WbcError> {
        let i = self.obstacle_index(name)?;
        let moved = Obstacle {
            pose: *pose,
            shape: self.obstacles[i].1.shape,
        };
        self.set_obstacle(name, moved)
    }

    /// The obstacle `name`.
    pub fn obstacle(&self, name: &str) -> Result<&Obstacle, WbcError> {
        Ok(&self.obstacles[self.obstacle_index(name)?].1)
    }

    /// Replace the damper parameters.
    pub fn set_parameters(&mut self, params: DamperParameters) -> Result<(), WbcError> {
        params.check()?;
        self.params = params;
        Ok(())
    }

    /// The damper parameters.
    pub fn parameters(&self) -> &DamperParameters {
        &self.params
    }

    /// The pairs `(a, b)` by name, in row order.
    pub fn pairs(&self) -> Vec<(String, String)> {
        self.pairs
            .iter()
            .map(|p| {
                (
                    self.links[p.link].name.clone(),
                    self.partner_name(p.partner),
                )
            })
            .collect()
    }

    /// The signed distance of every pair at the last update (`inf` before the first).
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }

    /// Closest points of pair `pair` (row index) at the state of `data`.
    pub fn closest_points(&self, data: &Data, pair: usize) -> Result<Closest, WbcError> {
        let p = self.pairs.get(pair).ok_or_else(|| {
            WbcError::InvalidArgument(format!(
                "CollisionAvoidance: pair {pair} does not exist ({} pairs)",
                self.pairs.len()
            ))
        })?;
        Ok(self.pair_geometry(data, p))
    }

    fn pair_geometry(&self, data: &Data, pair: &Pair) -> Closest {
        let a = self.world_capsule(data, pair.link);
        match pair.partner {
            Partner::Link(b) => capsule_capsule(&a, &self.world_capsule(data, b)),
            Partner::Obstacle(o) => {
                let obstacle = &self.obstacles[o].1;
                match obstacle.shape {
                    Shape::Sphere { radius } => capsule_capsule(
                        &a,
                        &Capsule::sphere(obstacle.pose.translation.vector, radius),
                    ),
                    Shape::Capsule(c) => capsule_capsule(&a, &c.transformed(&obstacle.pose)),
                    Shape::Box { half_extents } => capsule_box(&a, &obstacle.pose, &half_extents),
                }
            }
        }
    }

    fn world_capsule(&self, data: &Data, link: usize) -> Capsule {
        let l = &self.links[link];
        l.capsule.transformed(data.frame_pose(l.frame))
    }

    /// The linear Jacobian of the world point `p` moving with `frame`, into `out`.
    fn point_jacobian(
        model: &Model,
        data: &Data,
        frame: FrameId,
        p: &Vector3<f64>,
        out: &mut DMatrix<f64>,
    ) {
        let offset = data
            .frame_pose(frame)
            .inverse_transform_point(&Point3::from(*p))
            .coords;
        frame_jacobian_at(model, data, frame, &offset, out);
    }

    fn check_new_name(&self, name: &str) -> Result<(), WbcError> {
        let taken = self.links.iter().any(|l| l.name == name)
            || self.obstacles.iter().any(|(n, _)| n == name);
        if taken {
            return Err(WbcError::InvalidArgument(format!(
                "CollisionAvoidance: the name '{name}' is already used"
            )));
        }
        Ok(())
    }

    fn link_index(&self, name: &str) -> Result<usize, WbcError> {
        self.links
            .iter()
            .position(|l| l.name == name)
            .ok_or_else(|| WbcError::UnknownName {
                kind: "link capsule",
                name: name.into(),
                known: self
                    .links
                    .iter()
                    .map(|l| l.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn obstacle_index(&self, name: &str) -> Result<usize, WbcError> {
        self.obstacles
            .iter()
            .position(|(n, _)| n == name)
            .ok_or_else(|| WbcError::UnknownName {
                kind: "obstacle",
                name: name.into(),
                known: self
                    .obstacles
                    .iter()
                    .map(|(n, _)| n.as_str())
                    .collect::<Vec<_>>()
                    .join(", "),
            })
    }

    fn partner_name(&self, partner: Partner) -> String {
        match partner {
            Partner::Link(b) => self.links[b].name.clone(),
            Partner::Obstacle(o) => self.obstacles[o].0.clone(),
        }
    }
}

impl ConstraintKernel for CollisionAvoidance {
    fn kind(&self) -> &'static str {
        "CollisionAvoidance"
    }

    fn rows(&self) -> usize {
        self.pairs.len()
    }

    fn variable_size(&self) -> usize {
        self.nv
    }

    fn compute(
        &mut self,
        model: &Model,
        data: &mut Data,
        rows: ConstraintRows<'_>,
    ) -> Result<(), WbcError> {
        if rows.l.len() != self.pairs.len() {
            return Err(WbcError::InvalidArgument(format!(
                "CollisionAvoidance: {} pairs but the constraint was built with {} rows; pairs \
                 cannot be added after the constraint is built",
                self.pairs.len(),
                rows.l.len()
            )));
        }
        let DamperParameters {
            influence_distance: di,
            safety_distance: ds,
            gain,
        } = self.params;
        rows.c.fill(0.0);
        rows.u.fill(f64::INFINITY);
        for i in 0..self.pairs.len() {
            let pair = self.pairs[i];
            let closest = self.pair_geometry(data, &pair);
            self.distances[i] = closest.distance;
            if closest.distance >= di {
                rows.l[i] = f64::NEG_INFINITY;
                continue;
            }
            let frame_a = self.links[pair.link].frame;
            Self::point_jacobian(model, data, frame_a, &closest.on_a, &mut self.j_a);
            match pair.partner {
                Partner::Link(b) => {
                    let frame_b = self.links[b].frame;
                    Self::point_jacobian(model, data, frame_b, &closest.on_b, &mut self.j_b);
                }
                Partner::Obstacle(_) => self.j_b.fill(0.0),
            }
            let n = closest.normal;
            for j in 0..self.nv {
                let rel = self.j_a.fixed_view::<3, 1>(0, j) - self.j_b.fixed_view::<3, 1>(0, j);
                rows.c[(i, j)] = n.dot(&rel);
            }
            rows.l[i] = -gain * (closest.distance - ds) / (di - ds);
        }
        Ok(())
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}
