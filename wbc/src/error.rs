//! The error type of the whole-body-control layer (tasks, constraints, stacks, solvers).

use thiserror::Error;

use crate::model::ModelError;
use crate::solvers::backend::QpError;

/// Everything that can go wrong when building or solving a stack. Bad input is always
/// reported with a message naming what is wrong, never turned into a wrong answer.
#[derive(Debug, Error)]
pub enum WbcError {
    /// An error of the robot model (unknown frame, bad state, …).
    #[error(transparent)]
    Model(#[from] ModelError),
    /// Bad input to a QP back-end.
    #[error(transparent)]
    Qp(#[from] QpError),
    /// A matrix or vector has the wrong size.
    #[error("{what} has size {got}, expected {expected}")]
    Dimension {
        /// What was given.
        what: String,
        /// Its size.
        got: String,
        /// The size required.
        expected: String,
    },
    /// NaN or inf where only finite numbers are allowed.
    #[error("{what}[{index}] is not finite ({value})")]
    NotFinite {
        /// What was given.
        what: String,
        /// Index of the first bad entry.
        index: usize,
        /// The bad value.
        value: f64,
    },
    /// A weight that is not symmetric positive definite (or a non-positive scalar).
    #[error("invalid weight for '{task}': {reason}")]
    InvalidWeight {
        /// Task name.
        task: String,
        /// Why it was refused.
        reason: String,
    },
    /// A name that is not known (variable, task, frame, back-end…); `known` lists the options.
    #[error("unknown {kind} '{name}'; known: {known}")]
    UnknownName {
        /// What kind of name.
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names that exist.
        known: String,
    },
    /// A level of a hierarchical solver did not solve; the levels above it did.
    #[error("priority level {level} could not be solved: {status}")]
    SolverFailed {
        /// Index of the level (0 = highest priority).
        level: usize,
        /// The back-end's status.
        status: String,
    },
    /// Any other invalid argument, with its explanation.
    #[error("{0}")]
    InvalidArgument(String),
}
