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
    /// Something that only exists on a floating-base model (base dynamics, contacts holding
    /// the robot) was asked of a fixed-base one.
    #[error("{what} needs a floating-base model (build it with floating_base = true)")]
    RequiresFloatingBase {
        /// What was asked for.
        what: String,
    },
    /// A contact variable of a size that is neither a force (3) nor a wrench (6).
    #[error("{what} has dimension {got}; a contact force has 3 entries, a contact wrench 6")]
    ContactDimension {
        /// What was given.
        what: String,
        /// Its dimension.
        got: usize,
    },
    /// A physical parameter outside its range (a friction coefficient, a foot size, …).
    #[error("{what} must be {requirement}, got {value}")]
    InvalidParameter {
        /// The parameter.
        what: String,
        /// The value given.
        value: f64,
        /// The admissible range, in words.
        requirement: &'static str,
    },
    /// Lower limits above upper limits (`kind` is `"limit"` or `"bound"`; `at` says where).
    #[error("{what}: lower {kind} {lower} > upper {kind} {upper} at {at}")]
    InvertedLimits {
        /// What was given.
        what: String,
        /// What the two values are called.
        kind: &'static str,
        /// The lower value.
        lower: f64,
        /// The upper value.
        upper: f64,
        /// Where (`"joint 3"`, `"row 0"`).
        at: String,
    },
    /// A matrix without a property it needs (symmetry, definiteness).
    #[error("{what} must be {requirement}")]
    InvalidMatrix {
        /// The matrix.
        what: String,
        /// The property it lacks, with the measure of how far it is from it.
        requirement: String,
    },
    /// A name given twice where names must be unique.
    #[error("{what}: the {kind} '{name}' is already used")]
    DuplicateName {
        /// Where the name was given.
        what: &'static str,
        /// What kind of name.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// An index past the end of what it indexes (a row of a task, a collision pair, …).
    #[error("{what} {index} does not exist (out of range): {of} has {count} {what}s")]
    IndexOutOfRange {
        /// What the index counts, singular (`"row"`, `"pair"`).
        what: &'static str,
        /// The index given.
        index: usize,
        /// What is indexed (`"task 'reach'"`).
        of: String,
        /// How many there are.
        count: usize,
    },
    /// An operation given a task, constraint or stack of a kind it does not handle (a
    /// composite where a single task is needed, an inequality for the equality-only eHQP, a
    /// bound made relaxable, …).
    #[error("{what} needs {needs}, got {got}")]
    WrongKind {
        /// The operation.
        what: String,
        /// The kind it handles.
        needs: String,
        /// What it was given, named.
        got: String,
    },
    /// Any other invalid argument, with its explanation.
    #[error("{0}")]
    InvalidArgument(String),
}
