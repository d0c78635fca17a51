//! The geometry shared by the collision-avoidance constraints of every level: capsules fixed
//! to robot frames, environment obstacles, the pairs kept apart, their closest points and the
//! rows `n̂ᵀ (J_a − J_b)` of the rate of their distances.
//!
//! [`CollisionPairs`] holds the pairs; the velocity constraint
//! ([`velocity::CollisionAvoidance`](crate::constraints::velocity::CollisionAvoidance)) and the
//! acceleration one
//! ([`acceleration::CollisionAvoidance`](crate::constraints::acceleration::CollisionAvoidance))
//! differ only in the damper they write on these rows
//! ([`DampedCollisionAvoidance`](crate::constraints::collision_avoidance::DampedCollisionAvoidance)).

use nalgebra::{DMatrix, Isometry3, Point3, Vector3};

use crate::checks::check_finite;
use crate::error::WbcError;
use crate::geometry::distance::{capsule_box, capsule_capsule, Capsule, Closest};
use crate::model::{frame_jacobian_at, frame_jdot_v_at, Data, FrameId, Model};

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
/// step (their velocity and acceleration are taken as zero); move them between steps with
/// [`CollisionPairs::set_obstacle_pose`].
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
        let (label, sizes): (&str, Vec<f64>) = match self.shape {
            Shape::Sphere { radius } => ("radius", vec![radius]),
            Shape::Capsule(c) => {
                check_finite(&what, c.p0.as_slice())?;
                check_finite(&what, c.p1.as_slice())?;
                ("radius", vec![c.radius])
            }
            Shape::Box { half_extents } => ("half extent", half_extents.iter().copied().collect()),
        };
        check_sizes(&what, label, &sizes)
    }
}

/// Error unless every size (a radius, or the half extents of a box, named by `label`) is
/// finite and `≥ 0`.
fn check_sizes(what: &str, label: &str, sizes: &[f64]) -> Result<(), WbcError> {
    check_finite(what, sizes)?;
    if let Some(i) = sizes.iter().position(|&s| s < 0.0) {
        // A box has three half extents: name the axis; a radius is alone.
        let what = if sizes.len() == 1 {
            format!("{what} {label}")
        } else {
            format!("{what} {label} {i}")
        };
        return Err(WbcError::InvalidParameter {
            what,
            value: sizes[i],
            requirement: ">= 0",
        });
    }
    Ok(())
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

/// Link capsules, obstacles and the pairs of them kept apart (link capsules and obstacles
/// share one namespace).
///
/// Per pair it gives the signed distance `d`, the unit normal `n̂` from `b` to `a` between the
/// closest points, the row `n̂ᵀ (J_a − J_b)` (so that `ḋ = n̂ᵀ (J_a − J_b) v`, `J_a`, `J_b` the
/// linear Jacobians of the closest points as points fixed in their links; zero for obstacles)
/// and the drift `n̂ᵀ (J̇_a v − J̇_b v)` of the second derivative.
pub struct CollisionPairs {
    nv: usize,
    links: Vec<LinkCapsule>,
    obstacles: Vec<(String, Obstacle)>,
    pairs: Vec<Pair>,
    distances: Vec<f64>,
    j_a: DMatrix<f64>,
    j_b: DMatrix<f64>,
}

impl CollisionPairs {
    /// No capsules, obstacles or pairs, for a robot of `nv` velocities.
    pub fn new(model: &Model) -> Self {
        Self {
            nv: model.nv(),
            links: Vec::new(),
            obstacles: Vec::new(),
            pairs: Vec::new(),
            distances: Vec::new(),
            j_a: DMatrix::zeros(6, model.nv()),
            j_b: DMatrix::zeros(6, model.nv()),
        }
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
        check_sizes(&what, "radius", &[capsule.radius])?;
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

    /// Size of the robot's velocity `v` (columns of the rows).
    pub fn nv(&self) -> usize {
        self.nv
    }

    /// Number of pairs.
    pub fn len(&self) -> usize {
        self.pairs.len()
    }

    /// Whether there is no pair.
    pub fn is_empty(&self) -> bool {
        self.pairs.is_empty()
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

    /// The signed distance of every pair at the last [`CollisionPairs::update_distance`]
    /// (`inf` before the first).
    pub fn distances(&self) -> &[f64] {
        &self.distances
    }

    /// Closest points of pair `pair` (row index) at the state of `data`.
    pub fn closest_points(&self, data: &Data, pair: usize) -> Result<Closest, WbcError> {
        let p = self
            .pairs
            .get(pair)
            .ok_or_else(|| WbcError::IndexOutOfRange {
                what: "pair",
                index: pair,
                of: "CollisionAvoidance".into(),
                count: self.pairs.len(),
            })?;
        Ok(self.pair_geometry(data, p))
    }

    /// Error unless a constraint built with `rows` rows still has one row per pair (pairs
    /// cannot be added once the constraint, hence the QP, has its size).
    pub fn check_rows(&self, rows: usize) -> Result<(), WbcError> {
        if rows == self.pairs.len() {
            return Ok(());
        }
        Err(WbcError::Dimension {
            what: "CollisionAvoidance pair list".into(),
            got: self.pairs.len().to_string(),
            expected: format!(
                "{rows}, the rows the constraint was built with (pairs cannot be added after \
                 the constraint is built)"
            ),
        })
    }

    /// Closest points of pair `i` (`i < len()`) at the state of `data`; the distance is stored
    /// for [`CollisionPairs::distances`].
    pub fn update_distance(&mut self, data: &Data, i: usize) -> Closest {
        let closest = self.pair_geometry(data, &self.pairs[i]);
        self.distances[i] = closest.distance;
        closest
    }

    /// Write the row `n̂ᵀ (J_a − J_b)` of pair `i` (whose closest points are `closest`) into
    /// row `row` of `c` (`nv` columns).
    pub fn write_rate_row(
        &mut self,
        model: &Model,
        data: &Data,
        i: usize,
        closest: &Closest,
        c: &mut DMatrix<f64>,
        row: usize,
    ) {
        let pair = self.pairs[i];
        let frame_a = self.links[pair.link].frame;
        point_jacobian(model, data, frame_a, &closest.on_a, &mut self.j_a);
        match pair.partner {
            Partner::Link(b) => {
                let frame_b = self.links[b].frame;
                point_jacobian(model, data, frame_b, &closest.on_b, &mut self.j_b);
            }
            Partner::Obstacle(_) => self.j_b.fill(0.0),
        }
        let n = closest.normal;
        for j in 0..self.nv {
            let rel = self.j_a.fixed_view::<3, 1>(0, j) - self.j_b.fixed_view::<3, 1>(0, j);
            c[(row, j)] = n.dot(&rel);
        }
    }

    /// `n̂ᵀ (J̇_a v − J̇_b v)` of pair `i`: the relative acceleration of its closest points (as
    /// points fixed in their links) along the normal at zero joint acceleration.
    pub fn normal_drift(&self, model: &Model, data: &Data, i: usize, closest: &Closest) -> f64 {
        let pair = self.pairs[i];
        let frame_a = self.links[pair.link].frame;
        let mut rel = point_jdot_v(model, data, frame_a, &closest.on_a);
        if let Partner::Link(b) = pair.partner {
            rel -= point_jdot_v(model, data, self.links[b].frame, &closest.on_b);
        }
        closest.normal.dot(&rel)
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

    fn check_new_name(&self, name: &str) -> Result<(), WbcError> {
        let taken = self.links.iter().any(|l| l.name == name)
            || self.obstacles.iter().any(|(n, _)| n == name);
        if taken {
            return Err(WbcError::DuplicateName {
                what: "CollisionAvoidance",
                kind: "name",
                name: name.into(),
            });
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

/// The offset (frame axes) of the world point `p` in frame `frame`.
fn local_offset(data: &Data, frame: FrameId, p: &Vector3<f64>) -> Vector3<f64> {
    data.frame_pose(frame)
        .inverse_transform_point(&Point3::from(*p))
        .coords
}

/// The linear Jacobian of the world point `p` moving with `frame`, into `out` (6 x nv).
fn point_jacobian(
    model: &Model,
    data: &Data,
    frame: FrameId,
    p: &Vector3<f64>,
    out: &mut DMatrix<f64>,
) {
    let offset = local_offset(data, frame, p);
    frame_jacobian_at(model, data, frame, &offset, out);
}

/// `J̇ v` (linear part) of the world point `p` moving with `frame`.
fn point_jdot_v(model: &Model, data: &Data, frame: FrameId, p: &Vector3<f64>) -> Vector3<f64> {
    let offset = local_offset(data, frame, p);
    frame_jdot_v_at(model, data, frame, &offset)
        .fixed_rows::<3>(0)
        .into_owned()
}
