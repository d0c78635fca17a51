//! `solvers::batch::solve_batch`: K arm controllers (`Cartesian / Postural << JointLimits <<
//! VelocityLimits << TorqueLimits`, each with its own robot workspace at its own state)
//! updated and solved over 1–4 threads give, bit for bit, what updating and solving them one
//! after the other gives; a failing item reports its error and leaves the others solved.

mod support;

use nalgebra::{DMatrix, DVector, Isometry3, Vector6};
use support::acceleration::*;
use support::model_fixtures::{empty_robot, random_q, Rng};
use support::velocity::*;
use support::{data_at_rest, set_qv};
use wbc::constraints::acceleration::{JointLimits, TorqueLimits, VelocityLimits};
use wbc::constraints::generic::GenericConstraint;
use wbc::constraints::ConstraintRef;
use wbc::model::{Data, Model};
use wbc::solvers::batch::{default_threads, solve_batch, BatchItem};
use wbc::solvers::ihqp::IHqp;
use wbc::stack::AutoStack;
use wbc::tasks::acceleration::{Cartesian, Postural};
use wbc::WbcError;

const DT: f64 = 0.002;
const K: usize = 7;

/// One arm controller at a random state, its hand sent to a random target.
struct Controller {
    model: Model,
    data: Data,
    solver: IHqp,
}

fn controller(seed: u64) -> Controller {
    let model = arm();
    let mut data = data_at_rest(&model, &arm_home());
    let mut cart = Cartesian::new(&model, &data, "hand", "world").unwrap();
    let mut rng = Rng::new(seed);
    let target = Isometry3::translation(rng.uniform(), rng.uniform(), 0.5 + rng.uniform());
    cart.set_reference(&target, &Vector6::zeros(), &Vector6::zeros())
        .unwrap();
    let cart = task(&model, "cart", cart);
    let post = task(&model, "post", Postural::new(&model, &data).unwrap());
    let mut stack = (&cart / &post).unwrap();
    let limits = [
        constraint(
            &model,
            "joints",
            JointLimits::new(&model, &mut data, DT).unwrap(),
        ),
        constraint(
            &model,
            "velocities",
            VelocityLimits::new(&model, DT).unwrap(),
        ),
        constraint(&model, "torques", TorqueLimits::new(&model)),
    ];
    for c in limits {
        stack.add_constraint(&ConstraintRef::new(c)).unwrap();
    }
    let q = random_q(&model, &mut rng);
    let v = rng.vector(model.nv(), 0.5);
    set_qv(&model, &mut data, &q, &v);
    Controller {
        solver: ihqp_active_set(stack),
        model,
        data,
    }
}

fn controllers() -> Vec<Controller> {
    (0..K as u64).map(|s| controller(100 + s)).collect()
}

/// Each controller's solution, updating and solving them one after the other.
fn one_by_one(cs: &mut [Controller]) -> Vec<DVector<f64>> {
    cs.iter_mut()
        .map(|c| {
            c.solver.stack().update(&c.model, &mut c.data).unwrap();
            c.solver.solve().unwrap().clone()
        })
        .collect()
}

fn items(cs: &mut [Controller]) -> Vec<BatchItem<'_>> {
    cs.iter_mut()
        .map(|c| BatchItem {
            solver: &mut c.solver,
            robot: Some((&c.model, &mut c.data)),
        })
        .collect()
}

#[test]
fn a_batch_equals_solving_one_after_the_other_bit_for_bit() {
    let expected = one_by_one(&mut controllers());
    for threads in [1, 2, 3, 4, K + 3] {
        let mut cs = controllers();
        let results = solve_batch(&mut items(&mut cs), threads);
        assert_eq!(results.len(), K);
        for (i, (r, c)) in results.iter().zip(&cs).enumerate() {
            assert!(r.is_ok(), "threads {threads}, item {i}: {r:?}");
            assert_eq!(
                c.solver.last_solution(),
                &expected[i],
                "threads {threads}, item {i}"
            );
        }
    }
}

#[test]
fn a_batch_keeps_each_solvers_warm_start_as_a_sequence_of_solves_does() {
    // two control steps in a row: the second solve of each item starts from its own first
    let (mut seq, mut par) = (controllers(), controllers());
    one_by_one(&mut seq);
    solve_batch(&mut items(&mut par), 2);
    let advance = |cs: &mut [Controller]| {
        for c in cs.iter_mut() {
            let q = DVector::from_column_slice(c.data.q().as_slice());
            let v = DVector::from_column_slice(c.data.v().as_slice()) * 0.9;
            set_qv(&c.model, &mut c.data, &q, &v);
        }
    };
    advance(&mut seq);
    advance(&mut par);
    let expected = one_by_one(&mut seq);
    let results = solve_batch(&mut items(&mut par), 2);
    for (i, c) in par.iter().enumerate() {
        assert!(results[i].is_ok());
        assert_eq!(c.solver.last_solution(), &expected[i], "item {i}");
    }
}

#[test]
fn an_item_without_a_robot_is_solved_at_its_last_update() {
    let mut cs = controllers();
    let expected = one_by_one(&mut cs);
    let mut batch: Vec<BatchItem<'_>> = cs
        .iter_mut()
        .map(|c| BatchItem {
            solver: &mut c.solver,
            robot: None,
        })
        .collect();
    let results = solve_batch(&mut batch, 2);
    assert!(results.iter().all(Result::is_ok));
    drop(batch);
    for (i, c) in cs.iter().enumerate() {
        // same problem, solved again from its own optimum
        let diff = (c.solver.last_solution() - &expected[i]).amax();
        assert!(diff < 1e-9, "item {i}: {diff:e}");
    }
}

#[test]
fn a_failing_item_reports_its_error_and_the_others_are_solved() {
    let mut cs = controllers();
    let expected = one_by_one(&mut controllers());
    // a model-free stack whose constraint wants x[0] = 1 and x[0] = -1: level 0 infeasible
    let n = cs[0].solver.stack().x_size();
    let mut c = DMatrix::zeros(2, n);
    c[(0, 0)] = 1.0;
    c[(1, 0)] = 1.0;
    let both = DVector::from_vec(vec![1.0, -1.0]);
    let kernel = GenericConstraint::new(c, both.clone(), both).unwrap();
    let mut stack = AutoStack::new(support::stack::task(
        "rest",
        DMatrix::identity(n, n),
        DVector::zeros(n),
    ));
    stack
        .add_constraint(&support::stack::constraint(
            "contradiction",
            Box::new(kernel),
            n,
        ))
        .unwrap();
    let mut broken = ihqp_active_set(stack);
    let (empty, mut empty_data) = empty_robot();
    let mut batch = items(&mut cs);
    batch[3] = BatchItem {
        solver: &mut broken,
        robot: Some((&empty, &mut empty_data)),
    };
    let results = solve_batch(&mut batch, 2);
    drop(batch);
    assert!(
        matches!(results[3], Err(WbcError::SolverFailed { .. })),
        "{:?}",
        results[3]
    );
    for i in (0..K).filter(|&i| i != 3) {
        assert!(results[i].is_ok(), "item {i}");
        assert_eq!(cs[i].solver.last_solution(), &expected[i], "item {i}");
    }
}

#[test]
fn an_empty_batch_gives_no_results_and_the_default_threads_are_at_least_one() {
    assert!(solve_batch(&mut [], 4).is_empty());
    assert!(default_threads() >= 1);
}
