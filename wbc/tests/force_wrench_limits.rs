//! WrenchLimits: the normal-force row and its limits, the released contact (zero wrench), a QP
//! that respects them, and bad input.

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::acceleration::*;
use support::velocity::*;
use wbc::constraints::force::WrenchLimits;
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::model::Data;
use wbc::stack::AutoStack;
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::AffineHelper;

fn solve(limits: &ConstraintRef, target: &DVector<f64>) -> DVector<f64> {
    let n = target.len();
    let task = TaskRef::new(
        Task::new(
            "w",
            Box::new(GenericTask::new(DMatrix::identity(n, n), target.clone()).unwrap()),
            AffineHelper::identity(n),
        )
        .unwrap(),
    );
    let mut stack = AutoStack::new(task);
    stack.add_constraint(limits).unwrap();
    let model = spatial(false);
    let mut data = Data::new(&model);
    stack.update(&model, &mut data).unwrap();
    ihqp_active_set_eps(stack, 1e-12).solve().unwrap().clone()
}

#[test]
fn normal_force_within_limits_and_zero_when_released() {
    let n = Vector3::new(0.0, 0.6, 0.8);
    for dim in [3, 6] {
        let k = WrenchLimits::new(dim, &n, 5.0, 100.0).unwrap();
        let c = ConstraintRef::new(
            Constraint::new("lim", Box::new(k), AffineHelper::identity(dim)).unwrap(),
        );
        let mut rng = Rng::new(dim as u64);
        for _ in 0..20 {
            let target = rng.vector(dim, -150.0, 150.0);
            let w = solve(&c, &target);
            let fn_ = n.dot(&Vector3::new(w[0], w[1], w[2]));
            assert!(
                (5.0 - 1e-9..=100.0 + 1e-9).contains(&fn_),
                "normal force {fn_}"
            );
            // The projection: only the normal part moves.
            let t_target = n.dot(&Vector3::new(target[0], target[1], target[2]));
            let expected = t_target.clamp(5.0, 100.0);
            assert!((fn_ - expected).abs() < 1e-7);
            for k in 3..dim {
                assert!((w[k] - target[k]).abs() < 1e-7, "moment untouched");
            }
        }
        c.with_leaf(|l| l.kernel_as::<WrenchLimits>().unwrap().set_released(true))
            .unwrap();
        let w = solve(&c, &rng.vector(dim, -150.0, 150.0));
        assert!(w.amax() < 1e-9, "released: zero wrench, got {w}");
    }
}

#[test]
fn bad_limits_are_refused() {
    let z = Vector3::z();
    assert!(WrenchLimits::new(3, &z, 10.0, 5.0).is_err());
    assert!(WrenchLimits::new(3, &z, -1.0, 5.0).is_err());
    assert!(WrenchLimits::new(3, &z, f64::NAN, 5.0).is_err());
    assert!(WrenchLimits::new(3, &Vector3::zeros(), 0.0, 5.0).is_err());
    assert!(WrenchLimits::new(5, &z, 0.0, 5.0).is_err());
    let mut k = WrenchLimits::new(6, &z, 0.0, f64::INFINITY).unwrap();
    assert!(k.set_limits(3.0, 2.0).is_err());
    assert_eq!(k.limits(), (0.0, f64::INFINITY));
    assert!(!k.is_released());
}
