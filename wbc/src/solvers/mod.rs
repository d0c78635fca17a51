//! QP back-ends behind one interface ([`backend`]), and the hierarchical solvers built on them.

pub mod active_set;
pub mod backend;
pub mod clarabel_backend;
