//! Closest points between the shapes of collision avoidance: segments (capsule cores),
//! points and oriented boxes.
//!
//! Distances are *signed*: negative when the shapes overlap (the depth of the overlap along
//! the returned normal), so the velocity damper keeps pushing shapes apart that already touch.

use nalgebra::{Isometry3, Vector3};

/// Lengths below this are treated as zero (degenerate segments, coincident points).
const EPS: f64 = 1e-12;

/// A capsule: the points within `radius` of the segment `p0`–`p1` (a sphere when
/// `p0 = p1`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    /// One end of the core segment.
    pub p0: Vector3<f64>,
    /// The other end.
    pub p1: Vector3<f64>,
    /// Radius (`≥ 0`).
    pub radius: f64,
}

impl Capsule {
    /// A sphere of radius `radius` centred at `center`.
    pub fn sphere(center: Vector3<f64>, radius: f64) -> Self {
        Self {
            p0: center,
            p1: center,
            radius,
        }
    }

    /// The capsule moved by `pose` (its points given in the pose's local frame).
    pub fn transformed(&self, pose: &Isometry3<f64>) -> Self {
        Self {
            p0: (pose * nalgebra::Point3::from(self.p0)).coords,
            p1: (pose * nalgebra::Point3::from(self.p1)).coords,
            radius: self.radius,
        }
    }
}

/// The closest points of two shapes `a` and `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// The point of `a`'s core (segment) closest to `b`.
    pub on_a: Vector3<f64>,
    /// The point of `b`'s core (segment or box surface) closest to `a`.
    pub on_b: Vector3<f64>,
    /// Signed distance between the shapes (core distance minus the radii).
    pub distance: f64,
    /// Unit direction from `b` to `a`: the distance grows fastest when `a` moves along it.
    pub normal: Vector3<f64>,
}

/// Parameter `t ∈ [0, 1]` of the point of segment `a`–`b` closest to `p`.
pub fn closest_on_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let d = b - a;
    let len2 = d.norm_squared();
    if len2 < EPS * EPS {
        return 0.0;
    }
    ((p - a).dot(&d) / len2).clamp(0.0, 1.0)
}

/// Parameters `(s, t)` of the closest points `a0 + s (a1 − a0)` and `b0 + t (b1 − b0)` of
/// two segments.
///
/// Minimises the convex quadratic `‖P(s) − Q(t)‖²` over the unit square: the unconstrained
/// optimum in `s` for the line of `b`, then `t` optimal for that `s`, and when `t` had to be
/// clamped, `s` optimal again for the clamped `t` (the optimum of a convex quadratic lies on
/// the edge the clamp selects). Parallel segments (`s` free) take `s = 0` first.
pub fn segment_segment(
    a0: &Vector3<f64>,
    a1: &Vector3<f64>,
    b0: &Vector3<f64>,
    b1: &Vector3<f64>,
) -> (f64, f64) {
    let (d1, d2, r) = (a1 - a0, b1 - b0, a0 - b0);
    let (aa, ee, f) = (d1.norm_squared(), d2.norm_squared(), d2.dot(&r));
    if aa < EPS * EPS && ee < EPS * EPS {
        return (0.0, 0.0);
    }
    if aa < EPS * EPS {
        return (0.0, (f / ee).clamp(0.0, 1.0));
    }
    let c = d1.dot(&r);
    if ee < EPS * EPS {
        return ((-c / aa).clamp(0.0, 1.0), 0.0);
    }
    let bb = d1.dot(&d2);
    let denom = aa * ee - bb * bb;
    let mut s = if denom > 1e-12 * aa * ee {
        ((bb * f - c * ee) / denom).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let mut t = (bb * s + f) / ee;
    if t < 0.0 {
        t = 0.0;
        s = (-c / aa).clamp(0.0, 1.0);
    } else if t > 1.0 {
        t = 1.0;
        s = ((bb - c) / aa).clamp(0.0, 1.0);
    }
    (s, t)
}

/// Signed distance from `p` to the solid box of half extents `half` at `pose`, the closest
/// point of the box surface, and the outward unit normal (the gradient of the distance).
///
/// Outside: the distance to the clamped point. Inside (or on the surface): minus the distance
/// to the nearest face, whose normal is returned.
pub fn point_box(
    p: &Vector3<f64>,
    pose: &Isometry3<f64>,
    half: &Vector3<f64>,
) -> (f64, Vector3<f64>, Vector3<f64>) {
    let local = pose
        .inverse_transform_point(&nalgebra::Point3::from(*p))
        .coords;
    let outside = (0..3).any(|i| local[i].abs() > half[i]);
    if outside {
        let clamped = Vector3::from_fn(|i, _| local[i].clamp(-half[i], half[i]));
        let diff = local - clamped;
        let d = diff.norm();
        let world = pose * nalgebra::Point3::from(clamped);
        return (d, world.coords, pose.rotation * (diff / d));
    }
    // The face of largest (|q_i| − h_i) is the nearest one.
    let (mut face, mut depth) = (0, f64::NEG_INFINITY);
    for i in 0..3 {
        let gap = local[i].abs() - half[i];
        if gap > depth {
            (face, depth) = (i, gap);
        }
    }
    let sign = if local[face] < 0.0 { -1.0 } else { 1.0 };
    let mut on_surface = local;
    on_surface[face] = sign * half[face];
    let normal = Vector3::ith(face, sign);
    let world = pose * nalgebra::Point3::from(on_surface);
    (depth, world.coords, pose.rotation * normal)
}

/// Parameter `t` of the point of segment `a0`–`a1` of least signed distance to the box.
///
/// The signed distance `φ(t)` to a convex set is a convex function of the point, hence of
/// `t`, and for a box it is known piece by piece (box axes, `x(t) = a + t d`):
/// - outside, `φ² = Σᵢ max(0, |xᵢ| − hᵢ)²` is quadratic between the *breakpoints* where a
///   coordinate crosses a face plane (`xᵢ = ±hᵢ`): its minimum on a piece is the piece's
///   stationary point, clamped into the piece;
/// - inside, `φ = maxᵢ (±xᵢ − hᵢ)` is the largest of six lines: its minimum is where two of
///   them cross, or where the segment leaves the box (a breakpoint).
///
/// So the minimum of `φ` over `[0, 1]` is at one of these candidates or an end, and the
/// least of them (the first one, `t = 0` before all others, on ties) is exact: about 30
/// evaluations of `φ` in the box's axes.
pub fn segment_box(
    a0: &Vector3<f64>,
    a1: &Vector3<f64>,
    pose: &Isometry3<f64>,
    half: &Vector3<f64>,
) -> f64 {
    let a = pose
        .inverse_transform_point(&nalgebra::Point3::from(*a0))
        .coords;
    let d = pose.inverse_transform_vector(&(a1 - a0));
    if d.norm() < EPS {
        return 0.0;
    }
    let mut candidates = BoxCandidates::default();
    candidates.push(0.0);
    candidates.push(1.0);
    for i in 0..3 {
        if d[i] != 0.0 {
            for plane in [-half[i], 0.0, half[i]] {
                // the face planes (breakpoints) and xᵢ = 0 (where +xᵢ and −xᵢ cross)
                candidates.push((plane - a[i]) / d[i]);
            }
        }
    }
    candidates.push_inside_crossings(&a, &d, half);
    candidates.push_piece_minima(&a, &d, half);
    let phi = |t: f64| signed_box_distance(&(a + d * t), half);
    let mut best = (0.0, phi(0.0));
    for &t in &candidates.t[1..candidates.len] {
        let value = phi(t);
        if value < best.1 {
            best = (t, value);
        }
    }
    best.0
}

/// Signed distance of the point `x` (box axes) to the box `[−half, half]`.
fn signed_box_distance(x: &Vector3<f64>, half: &Vector3<f64>) -> f64 {
    let gap = Vector3::from_fn(|i, _| x[i].abs() - half[i]);
    let outside = Vector3::from_fn(|i, _| gap[i].max(0.0));
    if outside.iter().any(|&g| g > 0.0) {
        outside.norm()
    } else {
        gap.max()
    }
}

/// The candidate parameters of [`segment_box`], those in `[0, 1]` only (fixed storage: the
/// update runs at every control step).
struct BoxCandidates {
    t: [f64; 48],
    len: usize,
}

impl Default for BoxCandidates {
    fn default() -> Self {
        Self {
            t: [0.0; 48],
            len: 0,
        }
    }
}

impl BoxCandidates {
    fn push(&mut self, t: f64) {
        if (0.0..=1.0).contains(&t) && self.len < self.t.len() {
            self.t[self.len] = t;
            self.len += 1;
        }
    }

    /// Where two of the inside lines `σ xᵢ(t) − hᵢ` (σ = ±1, i in 0..3) cross, for i ≠ j.
    fn push_inside_crossings(&mut self, a: &Vector3<f64>, d: &Vector3<f64>, half: &Vector3<f64>) {
        for i in 0..3 {
            for j in (i + 1)..3 {
                for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                    // si (aᵢ + t dᵢ) − hᵢ = sj (aⱼ + t dⱼ) − hⱼ
                    let slope = si * d[i] - sj * d[j];
                    if slope != 0.0 {
                        self.push((sj * a[j] - half[j] - si * a[i] + half[i]) / slope);
                    }
                }
            }
        }
    }

    /// The stationary point of `φ²` on every piece between consecutive breakpoints, clamped
    /// into the piece (the pieces are those of the breakpoints pushed so far).
    fn push_piece_minima(&mut self, a: &Vector3<f64>, d: &Vector3<f64>, half: &Vector3<f64>) {
        let mut cuts = self.t;
        let cuts = &mut cuts[..self.len];
        cuts.sort_by(f64::total_cmp);
        for w in 0..cuts.len().saturating_sub(1) {
            let (lo, hi) = (cuts[w], cuts[w + 1]);
            let mid = a + d * (0.5 * (lo + hi));
            // on this piece each coordinate is below, within or above its slab throughout
            let (mut num, mut den) = (0.0, 0.0);
            for i in 0..3 {
                let face = if mid[i] > half[i] {
                    half[i]
                } else if mid[i] < -half[i] {
                    -half[i]
                } else {
                    continue;
                };
                num -= d[i] * (a[i] - face);
                den += d[i] * d[i];
            }
            if den > 0.0 {
                self.push((num / den).clamp(lo, hi));
            }
        }
    }
}

/// Closest points of two capsules.
///
/// When the cores touch (no direction between them) the normal is the common perpendicular
/// of the two segments, or any perpendicular of `a`'s core when they are parallel.
pub fn capsule_capsule(a: &Capsule, b: &Capsule) -> Closest {
    let (s, t) = segment_segment(&a.p0, &a.p1, &b.p0, &b.p1);
    let on_a = a.p0 + (a.p1 - a.p0) * s;
    let on_b = b.p0 + (b.p1 - b.p0) * t;
    let diff = on_a - on_b;
    let core = diff.norm();
    let normal = if core > EPS {
        diff / core
    } else {
        fallback_normal(&(a.p1 - a.p0), &(b.p1 - b.p0))
    };
    Closest {
        on_a,
        on_b,
        distance: core - a.radius - b.radius,
        normal,
    }
}

/// Closest points of a capsule and a solid box (half extents `half` at `pose`).
pub fn capsule_box(a: &Capsule, pose: &Isometry3<f64>, half: &Vector3<f64>) -> Closest {
    let t = segment_box(&a.p0, &a.p1, pose, half);
    let on_a = a.p0 + (a.p1 - a.p0) * t;
    let (d, on_b, normal) = point_box(&on_a, pose, half);
    Closest {
        on_a,
        on_b,
        distance: d - a.radius,
        normal,
    }
}

/// A unit vector perpendicular to `u` and `v` (or to `u` alone when they are parallel).
fn fallback_normal(u: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
    let n = u.cross(v);
    if n.norm() > EPS {
        return n.normalize();
    }
    let i = u.iamin();
    let n = u.cross(&Vector3::ith(i, 1.0));
    if n.norm() > EPS {
        n.normalize()
    } else {
        Vector3::z()
    }
}
