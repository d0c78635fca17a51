//! Fixtures of the force-constraint tests: a surface contact on the floating spatial chain at
//! a random state, wrenches of point forces, and the rows of a wrench constraint.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use wbc::constraints::{Constraint, ConstraintKernel};
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{set_state, Data, Model};
use wbc::variables::AffineHelper;

use super::velocity::{spatial, Rng};

/// The floating chain, a surface contact on `l4` (with an offset) and a workspace at a random
/// configuration (so the contact frame is tilted).
pub fn tilted_surface(seed: u64) -> (Model, Data, ContactPoint) {
    let model = spatial(true);
    let mut rng = Rng::new(seed);
    let q = rng.configuration(&model);
    let mut data = Data::new(&model);
    set_state(&model, &mut data, q.as_slice(), &vec![0.0; model.nv()]).unwrap();
    let point = ContactPoint::new(
        &model,
        "l4",
        Vector3::new(0.01, -0.02, 0.03),
        ContactKind::Surface,
    )
    .unwrap();
    (model, data, point)
}

/// Rows `(C, u)` of a kernel on `y = w` (6 entries) at the state of `data` (all `l = −inf`).
pub fn wrench_rows(
    model: &Model,
    data: &mut Data,
    kernel: impl ConstraintKernel,
) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    let n = kernel.variable_size();
    let mut c = Constraint::new("c", Box::new(kernel), AffineHelper::identity(n)).unwrap();
    c.update(model, data).unwrap();
    let o = c.output();
    (o.c.clone(), o.l.clone(), o.u.clone())
}

/// The world wrench `[f; τ]` about the contact point of local point forces `(p_i, f_i)` (contact
/// frame axes) with frame rotation `r`.
pub fn wrench_of(r: &Matrix3<f64>, forces: &[(Vector3<f64>, Vector3<f64>)]) -> DVector<f64> {
    let (mut f, mut tau) = (Vector3::zeros(), Vector3::zeros());
    for (p, fi) in forces {
        f += fi;
        tau += p.cross(fi);
    }
    let (f, tau) = (r * f, r * tau);
    DVector::from_column_slice(&[f.x, f.y, f.z, tau.x, tau.y, tau.z])
}
