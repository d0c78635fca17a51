//! The warm-start sequence of shared/bench/qp_family.py (ported; seeded Rust RNG): every step
//! is optimal and within 1e-7 of Clarabel at tight tolerance.

mod support;

use support::qp::{clarabel_reference, kkt, Family};
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{QpBackend, QpProblem, QpStatus};

fn run(n: usize, steps: usize) {
    let fam = Family::new(n, 0);
    let mut p = QpProblem::new(n, fam.m());
    let mut warm = ActiveSet::new(n, fam.m());
    let mut cold = ActiveSet::new(n, fam.m());
    let (mut warm_iters, mut cold_iters) = (0, 0);
    for t in 0..steps {
        fam.at(t, steps, &mut p);
        let s = warm.solve(&p).unwrap().clone();
        assert_eq!(s.status, QpStatus::Optimal, "n={n} t={t}");
        assert!(kkt(&p, &s).max() <= 1e-8, "n={n} t={t}: {:?}", kkt(&p, &s));
        cold.reset();
        let c = cold.solve(&p).unwrap();
        assert_eq!(c.status, QpStatus::Optimal);
        warm_iters += s.iterations;
        cold_iters += c.iterations;
        let r = clarabel_reference(&p);
        assert_eq!(r.status, QpStatus::Optimal, "clarabel n={n} t={t}");
        let d = (&s.x - &r.x).amax() / s.x.amax().max(1.0);
        assert!(d <= 1e-7, "n={n} t={t}: |x - x_clarabel| = {d:e}");
    }
    // The warm start must pay off on a slowly drifting sequence.
    assert!(
        warm_iters < cold_iters,
        "warm {warm_iters} vs cold {cold_iters} iterations"
    );
}

#[test]
fn family_n12() {
    run(12, 200);
}

#[test]
fn family_n40() {
    run(40, 200);
}

#[test]
fn family_n80() {
    run(80, 200);
}
