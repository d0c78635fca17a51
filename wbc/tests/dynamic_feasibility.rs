//! DynamicFeasibility and the floating-base computed torque against forward dynamics
//! (`q̈ = M⁻¹ (Sᵀτ + Σ Jᵢᵀ wᵢ − h)` from the model's CRBA, RNEA and Jacobians), the torque-limit
//! rows with contact points, an iHQP inverse-dynamics solve, and bad input. The MuJoCo oracle
//! (`mj_inverse`) is `tests/test_dynamic_feasibility.py`.

mod support;

use nalgebra::{DMatrix, DVector, Vector3};
use support::acceleration::*;
use support::velocity::*;
use wbc::constraints::acceleration::{dynamic_feasibility, DynamicFeasibility, TorqueLimits};
use wbc::constraints::{Constraint, ConstraintRef};
use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::{bias_forces, frame_jacobian_at, mass_matrix, set_state, Data, Model};
use wbc::solvers::backend::QpBackend;
use wbc::solvers::clarabel_backend::ClarabelBackend;
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{Contact, Postural};
use wbc::tasks::{Task, TaskRef};
use wbc::variables::{AffineHelper, OptvarHelper};
use wbc::WbcError;

/// A point contact with an offset and a surface contact on the floating spatial chain.
fn contacts(model: &Model) -> Vec<ContactPoint> {
    vec![
        ContactPoint::new(
            model,
            "l7",
            Vector3::new(0.02, 0.01, 0.03),
            ContactKind::Point,
        )
        .unwrap(),
        ContactPoint::new(
            model,
            "l3",
            Vector3::new(0.0, -0.02, 0.01),
            ContactKind::Surface,
        )
        .unwrap(),
    ]
}

/// `Σ Jᵢᵀ wᵢ` for the contact variables stacked in `w`.
fn contact_forces(model: &Model, data: &Data, points: &[ContactPoint], w: &[f64]) -> DVector<f64> {
    let mut out = DVector::zeros(model.nv());
    let mut j = DMatrix::zeros(6, model.nv());
    let mut at = 0;
    for p in points {
        frame_jacobian_at(model, data, p.frame(), p.offset(), &mut j);
        let wi = DVector::from_column_slice(&w[at..at + p.dim()]);
        out += j.rows(0, p.dim()).transpose() * wi;
        at += p.dim();
    }
    out
}

#[test]
fn forward_dynamics_satisfies_the_base_rows_and_gives_back_the_torques() {
    let model = spatial(true);
    let points = contacts(&model);
    let nj = model.joint_names().len();
    let mut rng = Rng::new(3);
    for _ in 0..5 {
        let q = rng.configuration(&model);
        let v = rng.vector(model.nv(), -1.0, 1.0);
        let mut data = Data::new(&model);
        set_state(&model, &mut data, q.as_slice(), v.as_slice()).unwrap();
        let tau = rng.vector(nj, -5.0, 5.0);
        let w = rng.vector(9, -20.0, 20.0);
        // Forward dynamics: M q̈ = Sᵀτ + Σ Jᵀw − h.
        let m = mass_matrix(&model, &mut data).clone();
        let h = bias_forces(&model, &mut data).clone();
        let mut rhs = contact_forces(&model, &data, &points, w.as_slice()) - h;
        for j in 0..nj {
            rhs[model.joint_v_index(j)] += tau[j];
        }
        let qdd = m.cholesky().unwrap().solve(&rhs);
        let y: Vec<f64> = qdd.iter().chain(w.iter()).copied().collect();
        let y = DVector::from_vec(y);
        let mut kernel = DynamicFeasibility::new(&model, points.clone()).unwrap();
        let residual = kernel.residual(&model, &mut data, y.as_slice()).unwrap();
        assert!(
            residual.amax() < 1e-9,
            "base rows at the forward dynamics: {residual}"
        );
        let back = kernel
            .computed_torque(&model, &mut data, y.as_slice())
            .unwrap();
        assert_close(&back, &tau, 1e-9, "computed torque = applied torque");
        // The constraint rows: C y = l = u.
        let mut c = constraint_on(&model, "dyn", kernel);
        let out = constraint_rows_on(&mut c, &model, &mut data);
        assert_close(&(&out.c * &y), &out.l, 1e-9, "C y = −h_base");
        assert_eq!(out.l, out.u, "equality rows");
        // A perturbed acceleration breaks them.
        let mut y2 = y.clone();
        y2[0] += 1.0;
        assert!((&out.c * &y2 - &out.l).amax() > 1e-3);
        // Torque limits with the same contacts: C y + h_joints = τ.
        let mut kernel = TorqueLimits::with_contact_points(&model, points.clone());
        kernel.set_limits(&vec![1e3; nj]).unwrap();
        let mut limits = constraint_on(&model, "tau", kernel);
        let lo = constraint_rows_on(&mut limits, &model, &mut data);
        let h_joints = lo.u.map(|u| 1e3 - u);
        let tau_rows = &lo.c * &y + h_joints;
        assert_close(&tau_rows, &tau, 1e-9, "torque-limit rows = τ");
    }
}

/// A constraint on `y` itself (any size).
fn constraint_on(
    model: &Model,
    name: &str,
    k: impl wbc::constraints::ConstraintKernel,
) -> Constraint {
    let _ = model;
    let n = k.variable_size();
    Constraint::new(name, Box::new(k), AffineHelper::identity(n)).unwrap()
}

fn constraint_rows_on(
    c: &mut Constraint,
    model: &Model,
    data: &mut Data,
) -> wbc::constraints::ConstraintOutput {
    c.update(model, data).unwrap();
    c.output().clone()
}

#[test]
fn inverse_dynamics_stack_gives_torques_that_reproduce_the_solution() {
    // The chain held by a surface contact at its base and a point contact at its tip.
    let HeldChain {
        model,
        mut data,
        points,
        qddot,
        forces,
    } = HeldChain::new(8);
    let leaf = |name: &str, k: Box<dyn wbc::tasks::TaskKernel>| {
        TaskRef::new(Task::new(name, k, qddot.clone()).unwrap())
    };
    let c_base = leaf(
        "base",
        Box::new(Contact::new(&model, &data, points[0]).unwrap()),
    );
    let c_tool = leaf(
        "tool",
        Box::new(Contact::new(&model, &data, points[1]).unwrap()),
    );
    let posture = leaf("posture", Box::new(Postural::new(&model, &data).unwrap()));
    let dynamics = ConstraintRef::new(
        DynamicFeasibility::constraint("dynamics", &model, &qddot, &forces).unwrap(),
    );
    let limits =
        ConstraintRef::new(TorqueLimits::constraint_at("tau", &model, &qddot, &forces).unwrap());
    let level0 = (&c_base + &c_tool).unwrap();
    let mut stack = AutoStack::new(level0)
        .hard(AutoStack::new(posture))
        .unwrap();
    stack.add_constraint(&dynamics).unwrap();
    stack.add_constraint(&limits).unwrap();
    stack.update(&model, &mut data).unwrap();
    let tight = |n: usize, m: usize| -> Box<dyn QpBackend> {
        Box::new(ClarabelBackend::tight(n, m, 1e-12))
    };
    // Regularisation 1e-12: with 1e-9 the contact rows of level 0 miss by ~1e-7 (ε‖x‖ with
    // contact forces of ~100 N), which is the regularisation, not an error.
    let clarabel = IHqp::new(stack.clone(), 1e-12, &tight).unwrap();
    for mut solver in [ihqp_active_set_eps(stack.clone(), 1e-12), clarabel] {
        let x = solver.solve().unwrap().clone();
        let tau = dynamics
            .with_leaf(|c| dynamic_feasibility::computed_torque(c, &model, &mut data, &x))
            .unwrap()
            .unwrap();
        // Forward dynamics with τ and the solved wrenches gives back the solved q̈.
        let m = mass_matrix(&model, &mut data).clone();
        let h = bias_forces(&model, &mut data).clone();
        let w: Vec<f64> = x.as_slice()[model.nv()..].to_vec();
        let mut rhs = contact_forces(&model, &data, &points, &w) - h;
        for j in 0..tau.len() {
            rhs[model.joint_v_index(j)] += tau[j];
        }
        let qdd = m.cholesky().unwrap().solve(&rhs);
        assert_close(
            &qdd,
            &x.rows(0, model.nv()).into_owned(),
            1e-7,
            "forward dynamics",
        );
        // The contacts do not accelerate.
        for t in [&c_base, &c_tool] {
            let o = t.output();
            assert_close(&(&o.a * &x), &o.b, 1e-7, "contact rows");
        }
        for (j, t) in tau.iter().enumerate() {
            assert!(t.abs() <= model.effort_max()[j] + 1e-7, "torque {j} = {t}");
        }
    }
}

#[test]
fn bad_input_is_refused() {
    let fixed = spatial(false);
    let err = DynamicFeasibility::new(&fixed, vec![]).err().unwrap();
    assert!(
        matches!(err, WbcError::RequiresFloatingBase { .. }),
        "{err}"
    );
    assert!(err.to_string().contains("floating-base"), "{err}");
    let model = spatial(true);
    let vars = OptvarHelper::new(&[("qddot", model.nv()), ("f", 3)]).unwrap();
    let qddot = vars.get_variable("qddot").unwrap();
    // A force variable of 3 entries for a surface contact (6).
    let wrong = [(
        vars.get_variable("f").unwrap(),
        ContactPoint::surface(&model, "l2").unwrap(),
    )];
    let err = DynamicFeasibility::constraint("d", &model, &qddot, &wrong)
        .err()
        .unwrap();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err}");
    let err = TorqueLimits::constraint_at("t", &model, &qddot, &wrong)
        .err()
        .unwrap();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err}");
    // A qddot variable that is not of size nv (here the force variable).
    let f = vars.get_variable("f").unwrap();
    let points = [(f.clone(), ContactPoint::point(&model, "l2").unwrap())];
    for err in [
        DynamicFeasibility::constraint("d", &model, &f, &points)
            .err()
            .unwrap(),
        TorqueLimits::constraint_at("t", &model, &f, &points)
            .err()
            .unwrap(),
    ] {
        assert!(err.to_string().contains("qddot variable"), "{err}");
        assert!(err.to_string().contains("the model's nv"), "{err}");
    }
    // y of the wrong size, and NaN in y.
    let mut k = DynamicFeasibility::new(&model, contacts(&model)).unwrap();
    let mut data = Data::new(&model);
    let q = model.neutral_configuration();
    set_state(&model, &mut data, q.as_slice(), &vec![0.0; model.nv()]).unwrap();
    let err = k.computed_torque(&model, &mut data, &[0.0; 3]).unwrap_err();
    assert!(matches!(err, WbcError::Dimension { .. }), "{err}");
    let mut y = vec![0.0; model.nv() + 9];
    y[2] = f64::NAN;
    let err = k.computed_torque(&model, &mut data, &y).unwrap_err();
    assert!(matches!(err, WbcError::NotFinite { .. }), "{err}");
    // computed_torque of a constraint that is not DynamicFeasibility.
    let mut other = constraint(&model, "tau", TorqueLimits::new(&model));
    let x = DVector::zeros(model.nv());
    let err = dynamic_feasibility::computed_torque(&mut other, &model, &mut data, &x).unwrap_err();
    assert!(err.to_string().contains("DynamicFeasibility"), "{err}");
}
