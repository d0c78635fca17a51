//! The operator table of OpenSoT, asserted on A, b, W (and on the constraints each level sees).

mod support;

use nalgebra::{DMatrix, DVector};
use support::model_fixtures::empty_robot;
use wbc::constraints::generic::GenericConstraint;
use wbc::constraints::{Constraint, ConstraintRef};

use wbc::stack::{sub_task, sum, AutoStack};
use wbc::tasks::generic::GenericTask;
use wbc::tasks::{Task, TaskRef};
use wbc::variables::{AffineHelper, OptvarHelper};
use wbc::WbcError;

const N: usize = 5;

/// A deterministic pseudo-random matrix (no RNG dependency; values in [-1, 1]).
fn mat(rows: usize, cols: usize, seed: u64) -> DMatrix<f64> {
    DMatrix::from_fn(rows, cols, |i, j| {
        let k = (seed * 7919 + (i * 131 + j * 17) as u64) as f64;
        (k * 0.618_033_988_75).sin()
    })
}

fn task(name: &str, rows: usize, seed: u64) -> TaskRef {
    let kernel =
        GenericTask::new(mat(rows, N, seed), mat(rows, 1, seed + 1).column(0).into()).unwrap();
    let t = TaskRef::new(Task::new(name, Box::new(kernel), AffineHelper::identity(N)).unwrap());
    let (model, mut data) = empty_robot();
    t.update(&model, &mut data).unwrap();
    t
}

fn constraint(name: &str, seed: u64) -> ConstraintRef {
    let k = GenericConstraint::new(
        mat(2, N, seed),
        DVector::from_element(2, -1.0),
        DVector::from_element(2, 1.0),
    )
    .unwrap();
    ConstraintRef::new(Constraint::new(name, Box::new(k), AffineHelper::identity(N)).unwrap())
}

/// `AᵀWA`, `AᵀWb`, `c`: what the cost of a task depends on.
fn cost_terms(t: &TaskRef) -> (DMatrix<f64>, DVector<f64>, DVector<f64>) {
    t.with_output(|o| {
        let wa = &o.w * &o.a;
        (o.a.transpose() * &wa, wa.transpose() * &o.b, o.c.clone())
    })
}

fn assert_close(a: &DMatrix<f64>, b: &DMatrix<f64>) {
    assert_eq!(a.shape(), b.shape());
    assert!((a - b).amax() <= 1e-14, "max diff {}", (a - b).amax());
}

#[test]
fn sum_is_commutative_in_cost_and_stacks_rows() {
    let (a, b) = (task("a", 3, 1), task("b", 2, 2));
    let ab = sum(&[a.clone(), b.clone()]).unwrap();
    let ba = sum(&[b.clone(), a.clone()]).unwrap();
    let (h1, g1, c1) = cost_terms(&ab);
    let (h2, g2, c2) = cost_terms(&ba);
    assert_close(&h1, &h2);
    assert_close(
        &DMatrix::from_column_slice(N, 1, g1.as_slice()),
        &DMatrix::from_column_slice(N, 1, g2.as_slice()),
    );
    assert_eq!(c1, c2);
    let (oa, oab) = (a.output(), ab.output());
    assert_close(&oab.a.rows(0, 3).into_owned(), &oa.a);
    assert_close(&oab.w.view((0, 0), (3, 3)).into_owned(), &oa.w);
    assert_eq!(
        oab.w.view((0, 3), (3, 2)).amax(),
        0.0,
        "W is block diagonal"
    );
}

#[test]
fn sum_is_associative() {
    let (a, b, c) = (task("a", 3, 1), task("b", 2, 2), task("c", 4, 3));
    let left = sum(&[sum(&[a.clone(), b.clone()]).unwrap(), c.clone()]).unwrap();
    let right = sum(&[a, sum(&[b, c]).unwrap()]).unwrap();
    let (l, r) = (left.output(), right.output());
    assert_close(&l.a, &r.a);
    assert_eq!(l.b, r.b);
    assert_close(&l.w, &r.w);
}

#[test]
fn scalar_weight_distributes_over_sum() {
    let (a1, b1) = (task("a", 3, 1), task("b", 2, 2));
    let (a2, b2) = (task("a", 3, 1), task("b", 2, 2));
    let scaled_sum = sum(&[a1, b1]).unwrap();
    scaled_sum.scale_weight(0.3).unwrap();
    a2.scale_weight(0.3).unwrap();
    b2.scale_weight(0.3).unwrap();
    let sum_of_scaled = sum(&[a2, b2]).unwrap();
    assert_close(&scaled_sum.weight(), &sum_of_scaled.weight());
    assert_close(&scaled_sum.weight(), &(DMatrix::identity(5, 5) * 0.3));
}

#[test]
fn sub_task_indices_commute_and_select_rows() {
    let t = task("t", 6, 4);
    t.set_weight(&DMatrix::from_diagonal(&DVector::from_vec(vec![
        1.0, 2.0, 3.0, 4.0, 5.0, 6.0,
    ])))
    .unwrap();
    let s1 = sub_task(&t, &[5, 1, 3]).unwrap();
    let s2 = sub_task(&t, &[3, 5, 1]).unwrap();
    let (o1, o2, ot) = (s1.output(), s2.output(), t.output());
    assert_close(&o1.a, &o2.a);
    assert_eq!(o1.b, o2.b);
    assert_close(&o1.w, &o2.w);
    assert_eq!(o1.a.row(0), ot.a.row(1));
    assert_eq!(o1.b[2], ot.b[5]);
    assert_eq!(o1.w[(1, 1)], 4.0);
}

#[test]
fn sub_task_is_not_distributive() {
    let (a, b) = (task("a", 3, 1), task("b", 3, 2));
    let whole = sub_task(&sum(&[a.clone(), b.clone()]).unwrap(), &[0, 1, 2]).unwrap();
    let parts = sum(&[
        sub_task(&a, &[0, 1, 2]).unwrap(),
        sub_task(&b, &[0, 1, 2]).unwrap(),
    ])
    .unwrap();
    assert_ne!(whole.rows(), parts.rows());
}

#[test]
fn hard_priority_is_associative_not_commutative() {
    let (a, b, c) = (task("a", 2, 1), task("b", 2, 2), task("c", 2, 3));
    let left = ((&a / &b) / &c).unwrap();
    let right = AutoStack::new(a.clone())
        .hard(
            AutoStack::new(b.clone())
                .hard(AutoStack::new(c.clone()))
                .unwrap(),
        )
        .unwrap();
    let names = |s: &AutoStack| s.levels().iter().map(TaskRef::name).collect::<Vec<_>>();
    assert_eq!(names(&left), vec!["a", "b", "c"]);
    assert_eq!(names(&left), names(&right));
    assert_ne!(names(&(&a / &b).unwrap()), names(&(&b / &a).unwrap()));
}

#[test]
fn local_constraint_distributes_over_sum() {
    let (a, b, k) = (task("a", 2, 1), task("b", 2, 2), constraint("k", 9));
    a.add_constraint(&k);
    b.add_constraint(&k);
    let separately = AutoStack::new(sum(&[a, b]).unwrap());
    let (a2, b2) = (task("a", 2, 1), task("b", 2, 2));
    let together = sum(&[a2, b2]).unwrap();
    together.add_constraint(&k);
    let together = AutoStack::new(together);
    let (c1, c2) = (
        separately.level_constraints(0),
        together.level_constraints(0),
    );
    assert_eq!(c1.len(), 1, "the shared constraint counts once");
    assert_eq!(c2.len(), 1);
    assert!(c1[0].ptr_eq(&c2[0]));
}

#[test]
fn local_constraint_applies_to_its_level_and_below() {
    let (a, b, k, g) = (
        task("a", 2, 1),
        task("b", 2, 2),
        constraint("k", 9),
        constraint("g", 10),
    );
    b.add_constraint(&k);
    let mut s = (&a / &b).unwrap();
    s.add_constraint(&g).unwrap();
    let names = |i| {
        s.level_constraints(i)
            .iter()
            .map(ConstraintRef::name)
            .collect::<Vec<_>>()
    };
    assert_eq!(names(0), vec!["g"]);
    assert_eq!(names(1), vec!["g", "k"]);
}

#[test]
fn global_constraint_distributes_over_hard_priority() {
    let (a, b, g) = (task("a", 2, 1), task("b", 2, 2), constraint("g", 9));
    let mut sa = AutoStack::new(a.clone());
    sa.add_constraint(&g).unwrap();
    let mut sb = AutoStack::new(b.clone());
    sb.add_constraint(&g).unwrap();
    let each = sa.hard(sb).unwrap();
    let mut whole = (&a / &b).unwrap();
    whole.add_constraint(&g).unwrap();
    assert_eq!(each.global_constraints().len(), 1);
    assert!(each.global_constraints()[0].ptr_eq(&whole.global_constraints()[0]));
}

#[test]
fn aggregated_constraints_expand_to_leaves() {
    let (k1, k2) = (constraint("k1", 1), constraint("k2", 2));
    let both = ConstraintRef::aggregate(&[k1.clone(), k2.clone()]).unwrap();
    let mut s = AutoStack::new(task("a", 2, 1));
    s.add_constraint(&both).unwrap();
    s.add_constraint(&k1).unwrap();
    let leaves = s.level_constraints(0);
    assert_eq!(leaves.len(), 2);
}

#[test]
fn invalid_weights_are_refused() {
    let t = task("t", 2, 1);
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let err = t.scale_weight(bad).unwrap_err();
        assert!(matches!(err, WbcError::InvalidWeight { .. }), "{err}");
    }
    let err = t.set_scalar_weight(-2.0).unwrap_err();
    assert!(err.to_string().contains("not positive definite"), "{err}");
    let not_pd = DMatrix::from_row_slice(2, 2, &[1.0, 2.0, 2.0, 1.0]);
    let err = t.set_weight(&not_pd).unwrap_err();
    assert!(
        err.to_string().contains("'t'") && err.to_string().contains("not positive definite"),
        "{err}"
    );
    let asym = DMatrix::from_row_slice(2, 2, &[1.0, 0.5, 0.0, 1.0]);
    assert!(t
        .set_weight(&asym)
        .unwrap_err()
        .to_string()
        .contains("not symmetric"));
    let wrong = DMatrix::identity(3, 3);
    assert!(t
        .set_weight(&wrong)
        .unwrap_err()
        .to_string()
        .contains("expected 2x2"));
}

#[test]
fn sub_task_rows_are_checked() {
    let t = task("t", 3, 1);
    assert!(sub_task(&t, &[3])
        .unwrap_err()
        .to_string()
        .contains("out of range"));
    assert!(sub_task(&t, &[1, 1])
        .unwrap_err()
        .to_string()
        .contains("twice"));
    assert!(sub_task(&t, &[]).is_err());
}

#[test]
fn mismatched_variables_are_refused() {
    let a = task("a", 2, 1);
    let kernel = GenericTask::new(mat(2, 3, 1), DVector::zeros(2)).unwrap();
    let small =
        TaskRef::new(Task::new("small", Box::new(kernel), AffineHelper::identity(3)).unwrap());
    assert!(matches!(
        sum(&[a.clone(), small.clone()]),
        Err(WbcError::Dimension { .. })
    ));
    assert!((&a / &small).is_err());
    let kernel = GenericTask::new(mat(2, 3, 1), DVector::zeros(2)).unwrap();
    let err = Task::new("t", Box::new(kernel), AffineHelper::identity(4))
        .err()
        .unwrap();
    assert!(err.to_string().contains("variable of task 't'"), "{err}");
}

#[test]
fn optvar_helper_names_variables() {
    let vars = OptvarHelper::new(&[("qddot", 4), ("f1", 3), ("f2", 3)]).unwrap();
    assert_eq!(vars.size(), 10);
    let f1 = vars.get_variable("f1").unwrap();
    let x = DVector::from_fn(10, |i, _| i as f64);
    assert_eq!(f1.value(&x).unwrap().as_slice(), &[4.0, 5.0, 6.0]);
    assert_eq!(f1.slice_offset(), Some(4));
    let err = vars.get_variable("f3").unwrap_err().to_string();
    assert!(
        err.contains("unknown variable 'f3'") && err.contains("qddot, f1, f2"),
        "{err}"
    );
    assert!(OptvarHelper::new(&[("a", 1), ("a", 2)]).is_err());
}

#[test]
fn affine_helper_algebra() {
    let vars = OptvarHelper::new(&[("a", 2), ("b", 2)]).unwrap();
    let (a, b) = (
        vars.get_variable("a").unwrap(),
        vars.get_variable("b").unwrap(),
    );
    let x = DVector::from_vec(vec![1.0, 2.0, 3.0, 4.0]);
    assert_eq!(
        a.try_add(&b).unwrap().value(&x).unwrap().as_slice(),
        &[4.0, 6.0]
    );
    assert_eq!(
        a.try_sub(&b).unwrap().value(&x).unwrap().as_slice(),
        &[-2.0, -2.0]
    );
    let k = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]);
    assert_eq!(
        a.premultiply(&k).unwrap().value(&x).unwrap().as_slice(),
        &[3.0]
    );
    let both = a.vstack(&b).unwrap();
    assert_eq!(both.value(&x).unwrap(), x);
    let shifted = a.add_constant(&DVector::from_vec(vec![1.0, 1.0])).unwrap();
    assert_eq!(shifted.value(&x).unwrap().as_slice(), &[2.0, 3.0]);
    assert_eq!(shifted.slice_offset(), None);
    assert!(a.value(&DVector::zeros(3)).is_err());
}

#[test]
fn task_on_a_slice_writes_its_columns() {
    let vars = OptvarHelper::new(&[("q", 2), ("f", 3)]).unwrap();
    let kernel = GenericTask::new(mat(2, 3, 1), DVector::from_vec(vec![1.0, 2.0])).unwrap();
    let t =
        TaskRef::new(Task::new("f", Box::new(kernel), vars.get_variable("f").unwrap()).unwrap());
    let (model, mut data) = empty_robot();
    t.update(&model, &mut data).unwrap();
    let o = t.output();
    assert_eq!(o.a.columns(0, 2).amax(), 0.0);
    assert_close(&o.a.columns(2, 3).into_owned(), &mat(2, 3, 1));
    let get = t.clone();
    let mut s = AutoStack::new(t);
    s.add_constraint(&constraint_on(&vars)).unwrap();
    assert!(s.get_task("f").unwrap().ptr_eq(&get));
    let err = s.get_task("nope").err().unwrap().to_string();
    assert!(
        err.contains("unknown task 'nope'") && err.contains("f"),
        "{err}"
    );
}

fn constraint_on(vars: &OptvarHelper) -> ConstraintRef {
    let k = GenericConstraint::new(
        mat(1, 5, 3),
        DVector::from_element(1, -1.0),
        DVector::from_element(1, 1.0),
    )
    .unwrap();
    ConstraintRef::new(
        Constraint::new("g", Box::new(k), AffineHelper::identity(vars.size())).unwrap(),
    )
}
