//! QP back-ends behind one interface ([`backend`]), and the hierarchical solvers built on them:
//! [`ihqp`] (one QP per level) and [`ehqp`] (equality-only, pseudo-inverses); [`elimination`]
//! solves a problem's equalities by a null-space parametrisation around another back-end;
//! [`batch`] updates and solves many independent hierarchies in one call, over threads.

pub mod active_set;
pub mod backend;
pub mod batch;
pub mod clarabel_backend;
pub mod ehqp;
pub mod elimination;
pub mod ihqp;
pub mod relaxation;
pub mod row_basis;
