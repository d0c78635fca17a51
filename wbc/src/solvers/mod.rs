//! QP back-ends behind one interface ([`backend`]), and the hierarchical solvers built on them:
//! [`ihqp`] (one QP per level) and [`ehqp`] (equality-only, pseudo-inverses).

pub mod active_set;
pub mod backend;
pub mod clarabel_backend;
pub mod ehqp;
pub mod ihqp;
pub mod relaxation;
