//! NormalTorque (Caron et al. 2015): every wrench of four corner forces inside their (square
//! pyramid) friction cones satisfies the eight rows, the extreme yaw moment of such forces
//! reaches the bound, and a larger moment violates it.

mod support;

use nalgebra::Vector3;
use support::force::*;
use support::velocity::Rng;
use wbc::constraints::force::NormalTorque;
use wbc::WbcError;

const X: f64 = 0.1;
const Y: f64 = 0.05;
const MU: f64 = 0.7;

fn corners() -> [Vector3<f64>; 4] {
    [
        Vector3::new(X, Y, 0.0),
        Vector3::new(X, -Y, 0.0),
        Vector3::new(-X, Y, 0.0),
        Vector3::new(-X, -Y, 0.0),
    ]
}

#[test]
fn corner_forces_in_their_cones_satisfy_the_rows() {
    let (model, mut data, point) = tilted_surface(3);
    let (c, _, u) = wrench_rows(
        &model,
        &mut data,
        NormalTorque::kernel(point, X, Y, MU).unwrap(),
    );
    assert_eq!(c.nrows(), 8);
    assert!(u.iter().all(|v| *v == 0.0));
    let r = point.rotation(&data);
    let mut rng = Rng::new(5);
    for _ in 0..2000 {
        let forces: Vec<_> = corners()
            .iter()
            .map(|p| {
                let fz = rng.uniform(0.0, 40.0);
                let f = Vector3::new(
                    MU * fz * rng.uniform(-1.0, 1.0),
                    MU * fz * rng.uniform(-1.0, 1.0),
                    fz,
                );
                (*p, f)
            })
            .collect();
        let w = wrench_of(&r, &forces);
        assert!((&c * &w).max() <= 1e-10, "{}", (&c * &w).max());
    }
    // The largest yaw moment: every corner pushes tangentially at the pyramid's vertex that
    // turns it about +z, τ_z = μ (X + Y) f_z; it is on the bound, and 1 % more violates it.
    let fz = 10.0;
    let spin: Vec<_> = corners()
        .iter()
        .map(|p| {
            let f = Vector3::new(-MU * fz * p.y.signum(), MU * fz * p.x.signum(), fz);
            (*p, f)
        })
        .collect();
    let w = wrench_of(&r, &spin);
    let tau_z = 4.0 * MU * (X + Y) * fz;
    assert!(
        ((&c * &w).max()).abs() < 1e-10,
        "on the bound: {}",
        (&c * &w).max()
    );
    let mut more = w.clone();
    let axis = r.column(2).into_owned();
    for k in 0..3 {
        more[3 + k] += 0.01 * tau_z * axis[k];
    }
    assert!((&c * &more).max() > 1e-3, "beyond the bound");
    let mut less = w.clone();
    for k in 0..3 {
        less[3 + k] -= 2.01 * tau_z * axis[k];
    }
    assert!((&c * &less).max() > 1e-3, "beyond the lower bound");
}

#[test]
fn bad_parameters_are_refused() {
    let (_, _, point) = tilted_surface(1);
    for (x, y, mu) in [
        (0.0, Y, MU),
        (X, -1.0, MU),
        (X, Y, f64::NAN),
        (f64::INFINITY, Y, MU),
    ] {
        let err = NormalTorque::kernel(point, x, y, mu).err().unwrap();
        assert!(matches!(err, WbcError::InvalidParameter { .. }), "{err}");
    }
    let mut k = NormalTorque::kernel(point, X, Y, MU).unwrap();
    assert!(NormalTorque::set_parameters(&mut k, X, Y, 0.0).is_err());
    assert!(NormalTorque::set_parameters(&mut k, 0.2, 0.1, 0.5).is_ok());
}
