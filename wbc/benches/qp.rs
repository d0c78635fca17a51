//! Per-solve time of the QP back-ends on the qp_family warm-start sequence (n = 12, 40, 80):
//! `active_set` warm (the control-loop case), `active_set` cold (reset before each solve) and
//! `clarabel`. Each measured iteration solves the next problem of a 500-step sequence (as bench/qp_vs_daqp.py).
//!
//!     cargo bench -p wbc --bench qp

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use std::hint::black_box;
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{QpBackend, QpProblem};
use wbc::solvers::clarabel_backend::ClarabelBackend;

#[path = "../tests/support/qp.rs"]
#[allow(dead_code)] // the bench uses the QP family only
mod qp_common;

const STEPS: usize = 500;

fn problems(n: usize) -> Vec<QpProblem> {
    let fam = qp_common::Family::new(n, 0);
    (0..STEPS)
        .map(|t| {
            let mut p = QpProblem::new(n, fam.m());
            fam.at(t, STEPS, &mut p);
            p
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("qp_family");
    for n in [12, 40, 80] {
        let probs = problems(n);
        let m = probs[0].m();
        let mut warm = ActiveSet::new(n, m);
        let mut t = 0;
        g.bench_function(BenchmarkId::new("active_set_warm", n), |b| {
            b.iter(|| {
                t = (t + 1) % STEPS;
                black_box(warm.solve(&probs[t]).unwrap().status)
            })
        });
        let mut cold = ActiveSet::new(n, m);
        g.bench_function(BenchmarkId::new("active_set_cold", n), |b| {
            b.iter(|| {
                t = (t + 1) % STEPS;
                cold.reset();
                black_box(cold.solve(&probs[t]).unwrap().status)
            })
        });
        let mut cl = ClarabelBackend::new(n, m);
        g.sample_size(10);
        g.bench_function(BenchmarkId::new("clarabel", n), |b| {
            b.iter(|| {
                t = (t + 1) % STEPS;
                black_box(cl.solve(&probs[t]).unwrap().status)
            })
        });
        g.sample_size(100);
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
