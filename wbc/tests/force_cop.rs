//! CoP: a wrench of forces pressing at points inside the sole rectangle satisfies the rows, a
//! force at a point outside violates the row of the side it crosses, in a tilted contact frame.

mod support;

use nalgebra::Vector3;
use support::force::*;
use support::velocity::Rng;
use wbc::constraints::force::{CoP, Rectangle};
use wbc::contact::ContactPoint;
use wbc::WbcError;

const RECT: Rectangle = Rectangle {
    x_min: -0.05,
    x_max: 0.12,
    y_min: -0.04,
    y_max: 0.03,
};

#[test]
fn pressure_inside_the_rectangle_satisfies_the_rows() {
    let (model, mut data, point) = tilted_surface(2);
    let (c, l, u) = wrench_rows(&model, &mut data, CoP::kernel(point, RECT).unwrap());
    assert_eq!(c.nrows(), 4);
    assert!(l.iter().all(|v| *v == f64::NEG_INFINITY) && u.iter().all(|v| *v == 0.0));
    let r = point.rotation(&data);
    let mut rng = Rng::new(7);
    for _ in 0..200 {
        // A few pressing forces (positive normal, any tangential part) inside the rectangle.
        let forces: Vec<_> = (0..3)
            .map(|_| {
                let p = Vector3::new(
                    rng.uniform(RECT.x_min, RECT.x_max),
                    rng.uniform(RECT.y_min, RECT.y_max),
                    0.0,
                );
                let f = Vector3::new(
                    rng.uniform(-5.0, 5.0),
                    rng.uniform(-5.0, 5.0),
                    rng.uniform(0.0, 50.0),
                );
                (p, f)
            })
            .collect();
        let w = wrench_of(&r, &forces);
        assert!((&c * &w).max() <= 1e-12, "inside: {}", (&c * &w).max());
    }
    // One force at a point beyond each side violates that side's row only.
    let f = Vector3::new(1.0, -2.0, 30.0);
    for (row, p) in [
        (0, Vector3::new(RECT.x_min - 0.01, 0.0, 0.0)),
        (1, Vector3::new(RECT.x_max + 0.01, 0.0, 0.0)),
        (2, Vector3::new(0.0, RECT.y_min - 0.01, 0.0)),
        (3, Vector3::new(0.0, RECT.y_max + 0.01, 0.0)),
    ] {
        let g = &c * wrench_of(&r, &[(p, f)]);
        for k in 0..4 {
            if k == row {
                assert!((g[k] - 0.01 * 30.0).abs() < 1e-12, "row {k}: {}", g[k]);
            } else {
                assert!(g[k] < 0.0, "row {k} holds");
            }
        }
    }
    // A pulling force (negative normal) at the centre violates a row.
    let g = &c * wrench_of(&r, &[(Vector3::zeros(), Vector3::new(0.0, 0.0, -1.0))]);
    assert!(g.max() > 0.0);
}

#[test]
fn bad_rectangles_and_point_contacts_are_refused() {
    let (model, _, point) = tilted_surface(1);
    let bad = Rectangle { x_min: 0.2, ..RECT };
    let err = CoP::kernel(point, bad).err().unwrap();
    assert!(err.to_string().contains("x_min"), "{err}");
    let mut k = CoP::kernel(point, Rectangle::centred(0.1, 0.05)).unwrap();
    let nan = Rectangle {
        y_max: f64::NAN,
        ..RECT
    };
    assert!(CoP::set_rectangle(&mut k, nan).is_err());
    let point_contact = ContactPoint::point(&model, "l4").unwrap();
    let err = CoP::kernel(point_contact, RECT).err().unwrap();
    assert!(
        matches!(err, WbcError::ContactDimension { got: 3, .. }),
        "{err}"
    );
}
