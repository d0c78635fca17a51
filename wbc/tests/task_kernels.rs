//! Every task kernel of both levels against finite differences, through the one interface
//! the wrapper reads: the error `e` ([`Task::error`]) and the Jacobian `A` of each kernel.
//!
//! - Tracking kernels (`e = s_ref − s`): along a motion `δ`, `ė = −A δ`, by central
//!   differences of `e` (at zero orientation error where the error has an orientation part).
//! - Gradient kernels (`e = ∓∇f` on the joints): `e` against central differences of `f`, and
//!   `A δ` the rate of the joint positions.
//! - Angular-momentum kernels (`e = 0`): `A v` is the model's centroidal angular momentum at
//!   `(q, v)` (the model tests check that against finite differences of the bodies' motion).

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::velocity::*;
use support::{data_at, data_at_rest, integrate};
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{centroidal_momentum, Data, Model};
use wbc::tasks::{acceleration, velocity, Task, TaskKernel, TaskRef};
use wbc::variables::AffineHelper;

const H: f64 = 1e-6;

/// A kernel's value `f` at a state.
type Value = Box<dyn Fn(&Model, &mut Data) -> f64>;

/// What the finite differences check of a kernel.
enum Oracle {
    /// `ė = −A δ`.
    Tracking,
    /// `e = sign ∇f` with `f` the kernel's value at a state.
    Gradient { sign: f64, value: Value },
    /// `e = 0`, `A v = L` (centroidal angular momentum).
    Momentum,
}

struct Case {
    name: String,
    model: Model,
    q: DVector<f64>,
    task: TaskRef,
    oracle: Oracle,
}

fn leaf(model: &Model, kernel: impl TaskKernel) -> TaskRef {
    let variable = AffineHelper::identity(model.nv());
    TaskRef::new(Task::new("kernel", Box::new(kernel), variable).expect("task"))
}

/// The error and the Jacobian (`A` on `x = y`) of `task` at `q`, zero velocity.
fn error_and_jacobian(
    task: &TaskRef,
    model: &Model,
    q: &DVector<f64>,
) -> (DVector<f64>, DMatrix<f64>) {
    let mut data = data_at_rest(model, q);
    task.update(model, &mut data).expect("update");
    let e = task.with_leaf(|t| t.error().clone()).unwrap();
    (e, task.output().a)
}

/// The kernels of both levels, on fixed and floating bases, at random states (each task
/// built at its state, so that it holds the current orientation).
fn cases() -> Vec<Case> {
    let mut rng = Rng::new(21);
    let mut out = Vec::new();
    for floating in [false, true] {
        let model = spatial(floating);
        let base = if floating { "floating" } else { "fixed" };
        let q = rng.configuration(&model);
        let data = data_at_rest(&model, &q);
        let mut push = |name: &str, task: TaskRef, oracle: Oracle| {
            out.push(Case {
                name: format!("{name} ({base} base)"),
                model: spatial(floating),
                q: q.clone(),
                task,
                oracle,
            })
        };
        for (distal, frame) in [("tool", "world"), ("tool", "l2")] {
            let mut k = velocity::Cartesian::new(&model, &data, distal, frame).unwrap();
            let mut pose = *k.reference();
            pose.translation.vector += Vector3::new(0.1, -0.2, 0.05);
            k.set_reference(&pose).unwrap();
            push(
                &format!("velocity Cartesian {distal}/{frame}"),
                leaf(&model, k),
                Oracle::Tracking,
            );
            let k = acceleration::Cartesian::new(&model, &data, distal, frame).unwrap();
            push(
                &format!("acceleration Cartesian {distal}/{frame}"),
                leaf(&model, k),
                Oracle::Tracking,
            );
        }
        let mut k = velocity::CoM::new(&model, &data);
        k.set_reference(&Vector3::new(0.2, 0.1, -0.3)).unwrap();
        push("velocity CoM", leaf(&model, k), Oracle::Tracking);
        let k = acceleration::CoM::new(&model, &data).unwrap();
        push("acceleration CoM", leaf(&model, k), Oracle::Tracking);
        let mut k = velocity::Postural::new(&model, &data);
        k.set_reference(rng.vector(7, -1.0, 1.0).as_slice())
            .unwrap();
        push("velocity Postural", leaf(&model, k), Oracle::Tracking);
        let mut k = acceleration::Postural::new(&model, &data).unwrap();
        k.set_position_reference(rng.vector(7, -1.0, 1.0).as_slice())
            .unwrap();
        push("acceleration Postural", leaf(&model, k), Oracle::Tracking);
        let mut k =
            velocity::Gaze::new(&model, &data, "tool", &Vector3::new(1.0, 0.2, -0.3)).unwrap();
        k.set_target(&rng.vec3(-1.0, 1.0)).unwrap();
        push("velocity Gaze", leaf(&model, k), Oracle::Tracking);
        for kind in [ContactKind::Point, ContactKind::Surface] {
            let point =
                ContactPoint::new(&model, "l4", Vector3::new(0.01, -0.02, 0.03), kind).unwrap();
            let k = acceleration::Contact::new(&model, &data, point).unwrap();
            push(
                &format!("acceleration Contact {kind:?}"),
                leaf(&model, k),
                Oracle::Tracking,
            );
        }
        let probe = velocity::MinimumEffort::new(&model).unwrap();
        let value = Box::new(move |m: &Model, d: &mut Data| probe.effort(m, d));
        push(
            "velocity MinimumEffort",
            leaf(&model, velocity::MinimumEffort::new(&model).unwrap()),
            Oracle::Gradient { sign: -1.0, value },
        );
        let probe = std::cell::RefCell::new(velocity::Manipulability::new(&model, "tool").unwrap());
        let value =
            Box::new(move |m: &Model, d: &mut Data| probe.borrow_mut().manipulability(m, d));
        push(
            "velocity Manipulability",
            leaf(
                &model,
                velocity::Manipulability::new(&model, "tool").unwrap(),
            ),
            Oracle::Gradient { sign: 1.0, value },
        );
        push(
            "velocity AngularMomentum",
            leaf(&model, velocity::AngularMomentum::new(&model)),
            Oracle::Momentum,
        );
        push(
            "acceleration AngularMomentum",
            leaf(&model, acceleration::AngularMomentum::new(&model).unwrap()),
            Oracle::Momentum,
        );
    }
    out
}

/// `(e(q ⊕ hδ) − e(q ⊖ hδ)) / 2h`.
fn error_rate(case: &Case, dir: &DVector<f64>) -> DVector<f64> {
    let at = |h: f64| {
        error_and_jacobian(
            &case.task,
            &case.model,
            &integrate(&case.model, &case.q, dir, h),
        )
        .0
    };
    (at(H) - at(-H)) / (2.0 * H)
}

#[test]
fn every_task_kernel_matches_finite_differences() {
    let mut rng = Rng::new(22);
    let cases = cases();
    assert_eq!(
        cases.len(),
        2 * 15,
        "every kernel of both levels, both bases"
    );
    for case in &cases {
        let (model, q) = (&case.model, &case.q);
        let (e, a) = error_and_jacobian(&case.task, model, q);
        assert_eq!(e.len(), a.nrows(), "{}: one error entry per row", case.name);
        let dir = rng.vector(model.nv(), -1.0, 1.0);
        match &case.oracle {
            Oracle::Tracking => {
                assert_close(&error_rate(case, &dir), &(-(&a * &dir)), 1e-6, &case.name);
            }
            Oracle::Gradient { sign, value } => {
                let h = 1e-4;
                let mut grad = DVector::zeros(e.len());
                for j in 0..e.len() {
                    let shifted = |s: f64| {
                        let mut qs = q.clone();
                        qs[model.joint_q_index(j)] += s * h;
                        value(model, &mut data_at_rest(model, &qs))
                    };
                    grad[j] = *sign * (shifted(1.0) - shifted(-1.0)) / (2.0 * h);
                }
                assert_close(&e, &grad, 1e-6 * (1.0 + grad.amax()), &case.name);
                let joints = |h: f64| {
                    let qs = integrate(model, q, &dir, h);
                    DVector::from_fn(e.len(), |j, _| qs[model.joint_q_index(j)])
                };
                let rate = (joints(H) - joints(-H)) / (2.0 * H);
                assert_close(&(&a * &dir), &rate, 1e-8, &case.name);
            }
            Oracle::Momentum => {
                assert_eq!(e.amax(), 0.0, "{}: no position error", case.name);
                let mut moving = data_at(model, q, &dir);
                let l = centroidal_momentum(model, &mut moving);
                let expected = DVector::from_column_slice(l.fixed_rows::<3>(3).as_slice());
                assert_close(&(&a * &dir), &expected, 1e-10, &case.name);
            }
        }
    }
}
