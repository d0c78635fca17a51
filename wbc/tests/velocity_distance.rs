//! The distance routines of collision avoidance against brute-force sampling.

mod support;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use support::velocity::Rng;
use wbc::geometry::distance::{
    capsule_box, capsule_capsule, closest_on_segment, point_box, segment_box, segment_segment,
    Capsule,
};

fn lerp(a: &Vector3<f64>, b: &Vector3<f64>, t: f64) -> Vector3<f64> {
    a + (b - a) * t
}

/// Random segments, some degenerate (a point) and some parallel.
fn random_segment(
    rng: &mut Rng,
    kind: usize,
    other: Option<(Vector3<f64>, Vector3<f64>)>,
) -> (Vector3<f64>, Vector3<f64>) {
    let a = rng.vec3(-1.0, 1.0);
    match (kind % 4, other) {
        (0, _) => (a, a),
        (1, Some((p, q))) => (a, a + (q - p) * rng.uniform(-1.5, 1.5)),
        _ => (a, rng.vec3(-1.0, 1.0)),
    }
}

#[test]
fn segment_segment_matches_brute_force() {
    let mut rng = Rng::new(21);
    let n = 400;
    for case in 0..200 {
        let (a0, a1) = random_segment(&mut rng, case, None);
        let (b0, b1) = random_segment(&mut rng, case / 4, Some((a0, a1)));
        let (s, t) = segment_segment(&a0, &a1, &b0, &b1);
        assert!((0.0..=1.0).contains(&s) && (0.0..=1.0).contains(&t));
        let d = (lerp(&a0, &a1, s) - lerp(&b0, &b1, t)).norm();
        // Sampling gives an upper bound of the true minimum; refine each sample's t exactly.
        let brute = (0..=n)
            .map(|i| {
                let p = lerp(&a0, &a1, i as f64 / n as f64);
                (p - lerp(&b0, &b1, closest_on_segment(&p, &b0, &b1))).norm()
            })
            .fold(f64::INFINITY, f64::min);
        let step = (a1 - a0).norm() / n as f64;
        assert!(d <= brute + 1e-12, "case {case}: {d} > brute {brute}");
        assert!(d >= brute - step, "case {case}: {d} << brute {brute}");
    }
}

#[test]
fn closest_on_segment_is_the_projection() {
    let (a, b) = (Vector3::new(0.0, 0.0, 0.0), Vector3::new(2.0, 0.0, 0.0));
    assert_eq!(
        closest_on_segment(&Vector3::new(0.5, 1.0, 0.0), &a, &b),
        0.25
    );
    assert_eq!(
        closest_on_segment(&Vector3::new(-3.0, 1.0, 0.0), &a, &b),
        0.0
    );
    assert_eq!(
        closest_on_segment(&Vector3::new(9.0, 1.0, 0.0), &a, &b),
        1.0
    );
    assert_eq!(
        closest_on_segment(&Vector3::new(9.0, 1.0, 0.0), &a, &a),
        0.0
    );
}

fn random_box(rng: &mut Rng) -> (Isometry3<f64>, Vector3<f64>) {
    let pose = Isometry3::from_parts(
        Translation3::from(rng.vec3(-0.3, 0.3)),
        UnitQuaternion::from_scaled_axis(rng.vec3(-2.0, 2.0)),
    );
    (pose, rng.vec3(0.05, 0.5))
}

/// Points of the box surface on a grid of `n` per edge, in world coordinates.
fn box_surface(pose: &Isometry3<f64>, half: &Vector3<f64>, n: usize) -> Vec<Vector3<f64>> {
    let mut points = Vec::new();
    let grid = |i: usize, h: f64| -h + 2.0 * h * i as f64 / n as f64;
    for face in 0..3 {
        for sign in [-1.0, 1.0] {
            for i in 0..=n {
                for j in 0..=n {
                    let (u, v) = ((face + 1) % 3, (face + 2) % 3);
                    let mut p = Vector3::zeros();
                    p[face] = sign * half[face];
                    p[u] = grid(i, half[u]);
                    p[v] = grid(j, half[v]);
                    points.push((pose * Point3::from(p)).coords);
                }
            }
        }
    }
    points
}

#[test]
fn point_box_matches_brute_force_inside_and_outside() {
    let mut rng = Rng::new(22);
    let n = 60;
    for case in 0..100 {
        let (pose, half) = random_box(&mut rng);
        let p = rng.vec3(-0.8, 0.8);
        let (d, on_box, normal) = point_box(&p, &pose, &half);
        let surface = box_surface(&pose, &half, n);
        let brute = surface
            .iter()
            .map(|s| (s - p).norm())
            .fold(f64::INFINITY, f64::min);
        let cell = 2.0 * half.max() / n as f64;
        assert!(
            (d.abs() - brute).abs() <= cell,
            "case {case}: |{d}| vs {brute}"
        );
        assert!(
            ((on_box - p).norm() - d.abs()).abs() < 1e-12,
            "the point is at |d|"
        );
        assert!((normal.norm() - 1.0).abs() < 1e-12);
        // The normal is the gradient of the signed distance.
        let h = 1e-6;
        let dd = (point_box(&(p + normal * h), &pose, &half).0
            - point_box(&(p - normal * h), &pose, &half).0)
            / (2.0 * h);
        assert!(
            (dd - 1.0).abs() < 1e-6,
            "case {case}: directional derivative {dd}"
        );
        let inside = pose.inverse_transform_point(&Point3::from(p)).coords;
        let is_inside = (0..3).all(|i| inside[i].abs() <= half[i]);
        assert_eq!(is_inside, d <= 0.0, "case {case}: sign of {d}");
    }
}

#[test]
fn segment_box_matches_brute_force() {
    let mut rng = Rng::new(23);
    let n = 2000;
    for case in 0..100 {
        let (pose, half) = random_box(&mut rng);
        let (a0, a1) = (rng.vec3(-1.0, 1.0), rng.vec3(-1.0, 1.0));
        let t = segment_box(&a0, &a1, &pose, &half);
        let d = point_box(&lerp(&a0, &a1, t), &pose, &half).0;
        let brute = (0..=n)
            .map(|i| point_box(&lerp(&a0, &a1, i as f64 / n as f64), &pose, &half).0)
            .fold(f64::INFINITY, f64::min);
        assert!(d <= brute + 1e-10, "case {case}: {d} > brute {brute}");
        assert!(
            d >= brute - 2.0 * (a1 - a0).norm() / n as f64,
            "case {case}: {d} << {brute}"
        );
    }
}

#[test]
fn capsule_distances_subtract_the_radii_and_point_from_b_to_a() {
    let a = Capsule {
        p0: Vector3::new(0.0, 0.0, 1.0),
        p1: Vector3::new(1.0, 0.0, 1.0),
        radius: 0.1,
    };
    let b = Capsule {
        p0: Vector3::new(0.5, -1.0, 0.0),
        p1: Vector3::new(0.5, 1.0, 0.0),
        radius: 0.2,
    };
    let c = capsule_capsule(&a, &b);
    assert!((c.distance - 0.7).abs() < 1e-12);
    assert!((c.normal - Vector3::z()).norm() < 1e-12);
    assert!((c.on_a - Vector3::new(0.5, 0.0, 1.0)).norm() < 1e-12);
    // Crossing cores: distance minus the radii, a normal perpendicular to both.
    let crossing = Capsule {
        p0: Vector3::new(0.5, -1.0, 1.0),
        p1: Vector3::new(0.5, 1.0, 1.0),
        radius: 0.2,
    };
    let c = capsule_capsule(&a, &crossing);
    assert!((c.distance + 0.3).abs() < 1e-12);
    assert!(c.normal.dot(&Vector3::x()).abs() < 1e-12 && c.normal.dot(&Vector3::y()).abs() < 1e-12);
    // A capsule above a unit cube.
    let cube = Isometry3::translation(0.0, 0.0, -0.5);
    let c = capsule_box(&a, &cube, &Vector3::new(0.5, 0.5, 0.5));
    assert!((c.distance - 0.9).abs() < 1e-9, "{}", c.distance);
    assert!((c.normal - Vector3::z()).norm() < 1e-9);
}
