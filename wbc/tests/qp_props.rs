//! Property tests of the QP back-ends over random problems (n = 1..100): the active-set
//! back-end meets the KKT conditions to 1e-8, agrees with Clarabel where the optimum is
//! unique, and both report infeasible problems as infeasible.

mod support;

use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use support::qp::{clarabel_reference, kkt, objective, polished, Rng};
use wbc::solvers::active_set::ActiveSet;
use wbc::solvers::backend::{QpBackend, QpProblem, QpStatus};

#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    StrictlyConvex,
    Semidefinite,
    Degenerate,
    EqualityOnly,
    Unconstrained,
    Infeasible,
}

/// A random problem of the given kind; feasible ones contain the point `x0` by construction.
fn generate(kind: Kind, n: usize, seed: u64) -> QpProblem {
    let mut r = Rng::new(seed);
    let x0 = DVector::from_fn(n, |_, _| r.range(-0.5, 0.5));
    let h = match kind {
        Kind::Semidefinite => {
            let k = (n / 2)
                .max(1)
                .min(n.saturating_sub(1))
                .max(if n == 1 { 0 } else { 1 });
            let j = r.mat(k, n) / (n as f64).sqrt();
            j.transpose() * j
        }
        _ => {
            let j = r.mat(n + 2, n) / (n as f64).sqrt();
            j.transpose() * j + 0.1 * DMatrix::identity(n, n)
        }
    };
    let gscale = if kind == Kind::Degenerate { 10.0 } else { 2.0 };
    let g = gscale * r.vec(n);
    let m = match kind {
        Kind::Unconstrained => 0,
        Kind::EqualityOnly => 1 + r.below(n),
        _ => r.below(2 * n + 1) + 1,
    };
    let mut p = QpProblem::new(n, m);
    p.h = h;
    p.g = g;
    p.a = r.mat(m, n);
    let ax0 = &p.a * &x0;
    let max_eq = n / 2;
    let mut n_eq = 0;
    for i in 0..m {
        if kind == Kind::EqualityOnly {
            p.l[i] = ax0[i];
            p.u[i] = ax0[i];
            continue;
        }
        let e = r.uniform();
        if e < 0.1 && n_eq < max_eq {
            n_eq += 1;
            p.l[i] = ax0[i];
            p.u[i] = ax0[i];
        } else {
            p.l[i] = if e < 0.4 {
                f64::NEG_INFINITY
            } else {
                ax0[i] - r.range(0.05, 1.0)
            };
            p.u[i] = if e > 0.7 {
                f64::INFINITY
            } else {
                ax0[i] + r.range(0.05, 1.0)
            };
        }
    }
    if kind == Kind::EqualityOnly && m > 1 {
        // A duplicated equality row (consistent).
        let (i, j) = (r.below(m), r.below(m));
        let row = p.a.row(j).clone_owned();
        p.a.row_mut(i).copy_from(&row);
        let v = (p.a.row(i) * &x0)[0];
        p.l[i] = v;
        p.u[i] = v;
        p.l[j] = v;
        p.u[j] = v;
    }
    let boxed = matches!(kind, Kind::Semidefinite | Kind::Degenerate);
    for i in 0..n {
        if kind == Kind::Unconstrained || kind == Kind::EqualityOnly {
            break;
        }
        if boxed || r.uniform() < 0.7 {
            p.lb[i] = if boxed {
                -1.0
            } else {
                x0[i] - r.range(0.0, 1.0)
            };
            p.ub[i] = if boxed {
                1.0
            } else {
                x0[i] + r.range(0.0, 1.0)
            };
        }
    }
    if kind == Kind::Degenerate && m >= 3 {
        // Duplicated rows, a dependent row (combination of two others) and a fixed variable.
        let dup = r.below(m);
        let src = (dup + 1) % m;
        let row = p.a.row(src).clone_owned();
        p.a.row_mut(dup).copy_from(&row);
        p.l[dup] = p.l[src];
        p.u[dup] = p.u[src];
        let dep = (dup + 2) % m;
        let (i, j) = ((dep + 1) % m, (dep + 2) % m);
        let row = 0.7 * p.a.row(i) - 1.3 * p.a.row(j);
        p.a.row_mut(dep).copy_from(&row);
        let v = (p.a.row(dep) * &x0)[0];
        p.l[dep] = v - 1e-3;
        p.u[dep] = v + 1e-3;
        let fix = r.below(n);
        p.lb[fix] = x0[fix];
        p.ub[fix] = x0[fix];
    }
    if kind == Kind::Infeasible {
        // Contradictions: a row duplicated with disjoint limits, or a bound contradicting a row.
        if r.uniform() < 0.5 || n < 2 {
            let i = r.below(m);
            let row = p.a.row(i).clone_owned();
            let k = (i + 1) % m;
            let v = (row.clone() * &x0)[0];
            if m == 1 {
                p.l[0] = f64::NEG_INFINITY;
                p.u[0] = v + 0.5;
                p.lb.fill(f64::NEG_INFINITY);
                p.ub.fill(f64::INFINITY);
                // Second contradiction needs a second row: use a bound instead.
                let j = (0..n)
                    .max_by(|&a, &b| row[a].abs().total_cmp(&row[b].abs()))
                    .unwrap();
                if n == 1 {
                    let bound = (v + 1.0) / row[0];
                    if row[0] > 0.0 {
                        p.lb[0] = bound;
                    } else {
                        p.ub[0] = bound;
                    }
                    p.l[0] = f64::NEG_INFINITY;
                    p.u[0] = v;
                } else {
                    let _ = j;
                    p.a.row_mut(0).fill(0.0);
                    p.a[(0, 0)] = 1.0;
                    p.l[0] = f64::NEG_INFINITY;
                    p.u[0] = -1.0;
                    p.lb[0] = 1.0;
                    p.ub[0] = f64::INFINITY;
                }
            } else {
                p.a.row_mut(k).copy_from(&row);
                p.l[i] = f64::NEG_INFINITY;
                p.u[i] = v;
                p.l[k] = v + 0.5;
                p.u[k] = f64::INFINITY;
            }
        } else {
            // Sum of two rows bounded away from the sum of their limits.
            let m2 = m.max(3);
            let mut q = QpProblem::new(n, m2);
            q.h = p.h.clone();
            q.g = p.g.clone();
            for i in 0..m2 {
                let row = r.mat(1, n);
                q.a.row_mut(i).copy_from(&row.row(0));
            }
            let s = q.a.row(0) + q.a.row(1);
            q.a.row_mut(2).copy_from(&s);
            let v = &q.a * &x0;
            for i in 0..m2 {
                q.l[i] = v[i] - 1.0;
                q.u[i] = v[i] + 1.0;
            }
            q.u[0] = v[0];
            q.u[1] = v[1];
            q.l[2] = v[2] + 0.1;
            return q;
        }
    }
    p
}

fn rel_diff(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    (a - b).amax() / a.amax().max(b.amax()).max(1.0)
}

/// Solve with both back-ends; check KKT, agreement and warm re-solves.
fn check_feasible(kind: Kind, n: usize, seed: u64, unique: bool) -> Result<(), TestCaseError> {
    let p = generate(kind, n, seed);
    let mut a = ActiveSet::new(n, p.m());
    let sa = a.solve(&p).unwrap().clone();
    prop_assert_eq!(
        sa.status,
        QpStatus::Optimal,
        "active_set failed on {:?} n={} seed={}",
        kind,
        n,
        seed
    );
    let k = kkt(&p, &sa);
    prop_assert!(
        k.max() <= 1e-8,
        "KKT {:?} ({:?} n={} seed={})",
        k,
        kind,
        n,
        seed
    );
    let sc = clarabel_reference(&p);
    // On semidefinite problems whose optimal set is not a point, Clarabel sometimes stops
    // short (`AlmostSolved` or worse, mapped to NumericalFailure). active_set's KKT residuals
    // above already certify its optimality; then Clarabel's point may not beat it by more
    // than its own infeasibility allows.
    let clarabel_solved = sc.status == QpStatus::Optimal;
    prop_assert!(
        clarabel_solved || !unique,
        "clarabel failed ({:?}) on {:?} n={} seed={}",
        sc.status,
        kind,
        n,
        seed
    );
    let (fa, fc) = (objective(&p, &sa.x), objective(&p, &sc.x));
    if unique {
        // Compared with Clarabel's point made exact on its active set where that certifies
        // itself (Clarabel's own point can be off by ~1e-6 on degenerate problems whose KKT
        // residuals it meets to 1e-11).
        let reference = polished(&p, &sc).unwrap_or_else(|| sc.clone());
        let d = rel_diff(&sa.x, &reference.x);
        prop_assert!(
            d <= 1e-6,
            "x differ by {:e} ({:?} n={} seed={})",
            d,
            kind,
            n,
            seed
        );
    } else if clarabel_solved {
        prop_assert!(
            (fa - fc).abs() <= 1e-6 * fa.abs().max(1.0),
            "objectives {} vs {}",
            fa,
            fc
        );
    } else {
        let slack = 1e-6 + kkt(&p, &sc).primal;
        prop_assert!(
            fa <= fc + slack * fa.abs().max(1.0),
            "objectives {} vs {}",
            fa,
            fc
        );
    }
    // Warm re-solve of the same problem: same answer, few iterations.
    let sw = a.solve(&p).unwrap().clone();
    prop_assert_eq!(sw.status, QpStatus::Optimal);
    prop_assert!(kkt(&p, &sw).max() <= 1e-8);
    if unique {
        prop_assert!(rel_diff(&sw.x, &sa.x) <= 1e-9);
    }
    Ok(())
}

fn config() -> ProptestConfig {
    let cases = std::env::var("QP_PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(40);
    ProptestConfig {
        cases,
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config())]

    #[test]
    fn strictly_convex(n in 1usize..=100, seed in any::<u64>()) {
        check_feasible(Kind::StrictlyConvex, n, seed, true)?;
    }

    #[test]
    fn semidefinite(n in 1usize..=100, seed in any::<u64>()) {
        check_feasible(Kind::Semidefinite, n, seed, false)?;
    }

    #[test]
    fn degenerate(n in 1usize..=100, seed in any::<u64>()) {
        check_feasible(Kind::Degenerate, n, seed, true)?;
    }

    #[test]
    fn equality_only(n in 1usize..=100, seed in any::<u64>()) {
        check_feasible(Kind::EqualityOnly, n, seed, true)?;
    }

    #[test]
    fn unconstrained(n in 1usize..=100, seed in any::<u64>()) {
        check_feasible(Kind::Unconstrained, n, seed, true)?;
    }

    /// One back-end object across unrelated problems of the same sizes (stale warm starts,
    /// a semidefinite H after a definite one, an infeasible problem in between).
    #[test]
    fn warm_start_across_unrelated_problems(n in 1usize..=60, seed in any::<u64>()) {
        let kinds = [Kind::StrictlyConvex, Kind::Semidefinite, Kind::Degenerate, Kind::StrictlyConvex];
        let probs: Vec<QpProblem> = kinds.iter().enumerate().map(|(i, &k)| generate(k, n, seed.wrapping_add(i as u64))).collect();
        let m = probs.iter().map(|p| p.m()).max().unwrap();
        // Pad every problem to m rows with free rows so that one back-end fits all.
        let mut a = ActiveSet::new(n, m);
        for p in &probs {
            let mut q = QpProblem::new(n, m);
            q.h = p.h.clone();
            q.g = p.g.clone();
            q.lb = p.lb.clone();
            q.ub = p.ub.clone();
            for i in 0..p.m() {
                q.a.row_mut(i).copy_from(&p.a.row(i));
                q.l[i] = p.l[i];
                q.u[i] = p.u[i];
            }
            let s = a.solve(&q).unwrap().clone();
            prop_assert_eq!(s.status, QpStatus::Optimal);
            prop_assert!(kkt(&q, &s).max() <= 1e-8, "{:?}", kkt(&q, &s));
        }
        let inf = generate(Kind::Infeasible, n, seed);
        let mut b = ActiveSet::new(n, inf.m());
        let feas = generate(Kind::StrictlyConvex, n, seed);
        if feas.m() == inf.m() {
            prop_assert_eq!(b.solve(&feas).unwrap().status, QpStatus::Optimal);
        }
        prop_assert_eq!(b.solve(&inf).unwrap().status, QpStatus::Infeasible);
    }

    #[test]
    fn infeasible(n in 1usize..=100, seed in any::<u64>()) {
        let p = generate(Kind::Infeasible, n, seed);
        let mut a = ActiveSet::new(n, p.m());
        let sa = a.solve(&p).unwrap().status;
        prop_assert_eq!(sa, QpStatus::Infeasible, "active_set n={} seed={}", n, seed);
        let sc = clarabel_reference(&p).status;
        prop_assert_eq!(sc, QpStatus::Infeasible, "clarabel n={} seed={}", n, seed);
    }
}

#[test]
fn degenerate_duplicates_at_the_optimum() {
    // Two identical rows and a bound all active at x* = (1, 1).
    let mut p = QpProblem::new(2, 3);
    p.h = DMatrix::identity(2, 2);
    p.g = DVector::from_vec(vec![-3.0, -3.0]);
    p.a = DMatrix::from_row_slice(3, 2, &[1.0, 1.0, 1.0, 1.0, 2.0, 2.0]);
    p.u = DVector::from_vec(vec![2.0, 2.0, 4.0]);
    p.ub = DVector::from_vec(vec![1.0, 5.0]);
    let mut a = ActiveSet::new(2, 3);
    let s = a.solve(&p).unwrap().clone();
    assert_eq!(s.status, QpStatus::Optimal);
    assert!(
        (s.x[0] - 1.0).abs() < 1e-12 && (s.x[1] - 1.0).abs() < 1e-12,
        "{}",
        s.x
    );
    assert!(kkt(&p, &s).max() < 1e-12);
}

#[test]
fn unbounded_problem_is_never_optimal() {
    // H = 0, g ≠ 0, no limits: the proximal iterations drift and stop at the cap.
    let mut p = QpProblem::new(3, 0);
    p.g = DVector::from_vec(vec![1.0, 0.0, -1.0]);
    let mut a = ActiveSet::new(3, 0);
    let s = a.solve(&p).unwrap();
    assert_eq!(s.status, QpStatus::IterationLimit);
    // Bounded by limits, the same problem is solved.
    p.lb.fill(-2.0);
    p.ub.fill(2.0);
    let s = a.solve(&p).unwrap().clone();
    assert_eq!(s.status, QpStatus::Optimal);
    assert!(
        (s.x[0] + 2.0).abs() < 1e-9 && (s.x[2] - 2.0).abs() < 1e-9,
        "{}",
        s.x
    );
    assert!(kkt(&p, &s).max() < 1e-9);
}

#[test]
fn iteration_cap_is_reported() {
    use wbc::solvers::active_set::ActiveSetSettings;
    let p = generate(Kind::Degenerate, 30, 7);
    let settings = ActiveSetSettings {
        max_iter: 2,
        ..ActiveSetSettings::default()
    };
    let mut a = ActiveSet::with_settings(30, p.m(), settings).unwrap();
    assert_eq!(a.solve(&p).unwrap().status, QpStatus::IterationLimit);
    let bad = ActiveSetSettings {
        primal_tol: -1.0,
        ..ActiveSetSettings::default()
    };
    assert!(ActiveSet::with_settings(3, 1, bad).is_err());
}

#[test]
fn degenerate_case_where_clarabel_is_off_by_4e_6() {
    // Found by `degenerate`: both back-ends meet the KKT conditions to 1e-11, yet Clarabel's x
    // is 3.8e-6 from active_set's; the polished reference agrees with active_set to 2e-10.
    check_feasible(Kind::Degenerate, 92, 8873435646054678153, true).unwrap();
}
