//! The Python exceptions of `wbc`: one class per kind of error of the crate, every one a
//! subclass of `wbc.WbcError` (itself a `ValueError`), carrying the message of the Rust error.
//!
//! ```text
//! ValueError
//! └── WbcError
//!     ├── ModelError                 URDF, options, state (ModelError of the crate)
//!     ├── UnknownNameError           frame, joint, task, variable, back-end names
//!     ├── DimensionError             a vector or matrix of the wrong size, an index past its end
//!     ├── NotFiniteError             NaN or inf where numbers are needed
//!     ├── InvalidParameterError      a value outside its range
//!     │   ├── InvalidWeightError     a weight that is not symmetric positive definite
//!     │   └── InvertedBoundsError    a lower bound above its upper bound
//!     ├── FloatingBaseRequiredError  asked of a fixed-base model
//!     ├── UnsupportedError           a solver or operation that cannot handle this kind
//!     ├── InvalidArgumentError       any other bad argument
//!     └── SolverError                a priority level could not be solved
//!         ├── InfeasibleError
//!         ├── IterationLimitError
//!         └── NumericalFailureError
//! ```

use pyo3::create_exception;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use wbc::model::ModelError as RustModelError;
use wbc::solvers::backend::{QpError, QpStatus};
use wbc::WbcError as RustWbcError;

create_exception!(
    wbc,
    WbcError,
    PyValueError,
    "Base class of every error raised by wbc (a ValueError)."
);
create_exception!(
    wbc,
    ModelError,
    WbcError,
    "The robot model rejected a URDF, an option or a state."
);
create_exception!(
    wbc,
    UnknownNameError,
    WbcError,
    "A frame, joint, task, variable or back-end name that does not exist (the message lists the closest ones)."
);
create_exception!(
    wbc,
    DimensionError,
    WbcError,
    "A vector or matrix of the wrong size, or an index past the end of what it indexes."
);
create_exception!(
    wbc,
    NotFiniteError,
    WbcError,
    "NaN or inf where only finite numbers are allowed."
);
create_exception!(
    wbc,
    InvalidParameterError,
    WbcError,
    "A parameter outside its admissible range (a gain, a friction coefficient, a time step, ...)."
);
create_exception!(
    wbc,
    InvalidWeightError,
    InvalidParameterError,
    "A task weight that is not symmetric positive definite (or a non-positive scalar)."
);
create_exception!(
    wbc,
    InvertedBoundsError,
    InvalidParameterError,
    "A lower bound above its upper bound."
);
create_exception!(
    wbc,
    FloatingBaseRequiredError,
    WbcError,
    "Something that exists only on a floating-base model was asked of a fixed-base one."
);
create_exception!(
    wbc,
    UnsupportedError,
    WbcError,
    "A solver or operation cannot handle this kind of task or constraint (an exact cone on active_set, an inequality on eHQP, a composite where a single task is needed)."
);
create_exception!(
    wbc,
    InvalidArgumentError,
    WbcError,
    "Any other invalid argument, with its explanation."
);
create_exception!(
    wbc,
    SolverError,
    WbcError,
    "A priority level of a hierarchical solver could not be solved (infeasible, iteration limit, numerical failure)."
);
create_exception!(
    wbc,
    InfeasibleError,
    SolverError,
    "A priority level's constraints admit no point."
);
create_exception!(
    wbc,
    IterationLimitError,
    SolverError,
    "A priority level's QP reached the iteration limit."
);
create_exception!(
    wbc,
    NumericalFailureError,
    SolverError,
    "A priority level's QP failed numerically."
);

/// A Rust error turned into the Python exception of its kind.
pub trait ToPyErr {
    /// The exception, with the error's message.
    fn to_py(&self) -> PyErr;
}

impl ToPyErr for RustModelError {
    fn to_py(&self) -> PyErr {
        let msg = self.to_string();
        match self {
            RustModelError::UnknownFrame { .. } | RustModelError::UnknownJoint { .. } => {
                UnknownNameError::new_err(msg)
            }
            RustModelError::DimensionMismatch { .. } => DimensionError::new_err(msg),
            RustModelError::NonFinite { .. } => NotFiniteError::new_err(msg),
            RustModelError::InvalidArmature { .. } => InvalidParameterError::new_err(msg),
            RustModelError::UnsupportedMujoco { .. } => UnsupportedError::new_err(msg),
            _ => ModelError::new_err(msg),
        }
    }
}

impl ToPyErr for QpError {
    fn to_py(&self) -> PyErr {
        let msg = self.to_string();
        match self {
            QpError::Dimension { .. } => DimensionError::new_err(msg),
            QpError::NotFinite { .. } => NotFiniteError::new_err(msg),
            QpError::InvertedBounds { .. } => InvertedBoundsError::new_err(msg),
            QpError::Unsupported { .. } => UnsupportedError::new_err(msg),
            QpError::Setting(_) => InvalidParameterError::new_err(msg),
        }
    }
}

impl ToPyErr for RustWbcError {
    fn to_py(&self) -> PyErr {
        let msg = self.to_string();
        match self {
            RustWbcError::Model(e) => e.to_py(),
            RustWbcError::Qp(e) => e.to_py(),
            RustWbcError::Dimension { .. }
            | RustWbcError::ContactDimension { .. }
            | RustWbcError::IndexOutOfRange { .. } => DimensionError::new_err(msg),
            RustWbcError::NotFinite { .. } => NotFiniteError::new_err(msg),
            RustWbcError::InvalidWeight { .. } => InvalidWeightError::new_err(msg),
            RustWbcError::UnknownName { .. } => UnknownNameError::new_err(msg),
            RustWbcError::SolverFailed { .. } => SolverError::new_err(msg),
            RustWbcError::RequiresFloatingBase { .. } => FloatingBaseRequiredError::new_err(msg),
            RustWbcError::InvalidParameter { .. } | RustWbcError::InvalidMatrix { .. } => {
                InvalidParameterError::new_err(msg)
            }
            RustWbcError::InvertedLimits { .. } => InvertedBoundsError::new_err(msg),
            RustWbcError::WrongKind { .. } => UnsupportedError::new_err(msg),
            RustWbcError::InvalidArgument(_) | RustWbcError::DuplicateName { .. } => {
                InvalidArgumentError::new_err(msg)
            }
        }
    }
}

/// The Python exception of a Rust error (for `map_err`).
pub fn to_py_err(e: impl ToPyErr) -> PyErr {
    e.to_py()
}

/// The `SolverError` subclass of a failed level's QP status, with `level` and `status`
/// (`"infeasible"`, `"iteration_limit"`, `"numerical_failure"`) as attributes.
pub fn solver_error(py: Python<'_>, message: String, level: usize, status: QpStatus) -> PyErr {
    let err = match status {
        QpStatus::Infeasible => InfeasibleError::new_err(message),
        QpStatus::IterationLimit => IterationLimitError::new_err(message),
        QpStatus::NumericalFailure | QpStatus::Optimal => NumericalFailureError::new_err(message),
    };
    let value = err.value(py);
    // Setting attributes on a fresh exception object cannot fail in practice; if it did, the
    // exception still carries its message.
    let _ = value.setattr("level", level);
    let _ = value.setattr("status", crate::solvers::status_name(status));
    err
}

/// Add every exception class to the module.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("WbcError", py.get_type::<WbcError>())?;
    m.add("ModelError", py.get_type::<ModelError>())?;
    m.add("UnknownNameError", py.get_type::<UnknownNameError>())?;
    m.add("DimensionError", py.get_type::<DimensionError>())?;
    m.add("NotFiniteError", py.get_type::<NotFiniteError>())?;
    m.add(
        "InvalidParameterError",
        py.get_type::<InvalidParameterError>(),
    )?;
    m.add("InvalidWeightError", py.get_type::<InvalidWeightError>())?;
    m.add("InvertedBoundsError", py.get_type::<InvertedBoundsError>())?;
    m.add(
        "FloatingBaseRequiredError",
        py.get_type::<FloatingBaseRequiredError>(),
    )?;
    m.add("UnsupportedError", py.get_type::<UnsupportedError>())?;
    m.add(
        "InvalidArgumentError",
        py.get_type::<InvalidArgumentError>(),
    )?;
    m.add("SolverError", py.get_type::<SolverError>())?;
    m.add("InfeasibleError", py.get_type::<InfeasibleError>())?;
    m.add("IterationLimitError", py.get_type::<IterationLimitError>())?;
    m.add(
        "NumericalFailureError",
        py.get_type::<NumericalFailureError>(),
    )?;
    Ok(())
}

/// An error of the bindings themselves (a broken invariant, never bad user input).
pub fn internal_error(what: &str) -> PyErr {
    WbcError::new_err(format!("internal error: {what}"))
}
