//! `active_set` does not allocate inside `solve` after construction (counted with a global
//! allocator wrapper), for strictly convex and semidefinite problems, warm and cold.

mod support;

use std::alloc::System;

use nalgebra::DMatrix;
use stats_alloc::{Region, StatsAlloc, INSTRUMENTED_SYSTEM};
use support::qp::Family;
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{QpBackend, QpProblem, QpStatus};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn allocations_during(f: impl FnOnce()) -> usize {
    let region = Region::new(GLOBAL);
    f();
    let c = region.change();
    c.allocations + c.reallocations
}

#[test]
fn solve_does_not_allocate() {
    // The counter sees allocations at all.
    assert!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
    for n in [12, 40] {
        let fam = Family::new(n, 0);
        let steps = 50;
        let probs: Vec<QpProblem> = (0..steps)
            .map(|t| {
                let mut p = QpProblem::new(n, fam.m());
                fam.at(t, steps, &mut p);
                p
            })
            .collect();
        let mut semi = probs.clone();
        for p in &mut semi {
            // Rank-deficient Hessian: the proximal path.
            let j = DMatrix::from_fn(n / 2, n, |i, k| ((i * 31 + k * 17) % 11) as f64 - 5.0);
            p.h = j.transpose() * j;
        }
        let mut qp = ActiveSet::new(n, fam.m());
        for set in [&probs, &semi] {
            for (t, p) in set.iter().enumerate() {
                if t % 7 == 0 {
                    qp.reset();
                }
                let mut status = QpStatus::NumericalFailure;
                let count = allocations_during(|| status = qp.solve(p).unwrap().status);
                assert_eq!(status, QpStatus::Optimal, "n={n} t={t}");
                assert_eq!(count, 0, "n={n} t={t}: {count} allocations in solve");
            }
        }
    }
}
