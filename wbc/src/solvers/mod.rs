//! QP back-ends behind one interface ([`backend`]), and the hierarchical solvers built on them.

pub mod backend;
