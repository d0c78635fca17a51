//! Input checks shared by the tasks, constraints and variables: each names what is wrong.

use crate::error::WbcError;

/// The index and value of the first entry of `values` that is NaN or infinite.
pub(crate) fn first_non_finite(values: &[f64]) -> Option<(usize, f64)> {
    values
        .iter()
        .position(|v| !v.is_finite())
        .map(|index| (index, values[index]))
}

/// Error naming the first non-finite entry of `values`.
pub(crate) fn check_finite(what: &str, values: &[f64]) -> Result<(), WbcError> {
    match first_non_finite(values) {
        Some((index, value)) => Err(WbcError::NotFinite {
            what: what.into(),
            index,
            value,
        }),
        None => Ok(()),
    }
}

/// Error unless `values` has `len` entries.
pub(crate) fn check_len(what: &str, values: &[f64], len: usize) -> Result<(), WbcError> {
    if values.len() != len {
        return Err(WbcError::Dimension {
            what: what.into(),
            got: values.len().to_string(),
            expected: len.to_string(),
        });
    }
    Ok(())
}

/// Error unless `values` has `len` finite entries.
pub(crate) fn check_vector(what: &str, values: &[f64], len: usize) -> Result<(), WbcError> {
    check_len(what, values, len)?;
    check_finite(what, values)
}

/// Error unless `value` is finite and `> 0` (or `≥ 0` when `zero_ok`).
pub(crate) fn check_parameter(what: &str, value: f64, zero_ok: bool) -> Result<(), WbcError> {
    let ok = value.is_finite() && (value > 0.0 || (zero_ok && value == 0.0));
    if ok {
        return Ok(());
    }
    Err(WbcError::InvalidParameter {
        what: what.into(),
        value,
        requirement: if zero_ok {
            "finite and >= 0"
        } else {
            "finite and > 0"
        },
    })
}

/// Error unless `value` is finite and `> 0`.
pub(crate) fn check_positive(what: &str, value: f64) -> Result<(), WbcError> {
    check_parameter(what, value, false)
}

/// Error unless the distances of a collision damper are finite with `safety < influence`
/// (`what` names the constraint).
pub(crate) fn check_damper_distances(
    what: &str,
    influence: f64,
    safety: f64,
) -> Result<(), WbcError> {
    if !influence.is_finite() {
        return Err(WbcError::InvalidParameter {
            what: format!("{what} influence distance"),
            value: influence,
            requirement: "finite",
        });
    }
    // Strict: at safety = influence the damper's gain divides by zero.
    if !(safety.is_finite() && safety < influence) {
        return Err(WbcError::InvalidParameter {
            what: format!("{what} safety distance (influence distance {influence})"),
            value: safety,
            requirement: "finite, with safety distance < influence distance",
        });
    }
    Ok(())
}

/// Error unless `values` has one entry per movable joint (`n`).
fn check_joint_count(what: &str, values: &[f64], n: usize) -> Result<(), WbcError> {
    if values.len() != n {
        return Err(WbcError::Dimension {
            what: what.into(),
            got: values.len().to_string(),
            expected: format!("{n} (movable joints)"),
        });
    }
    Ok(())
}

/// Error unless `lo`, `hi` have `n` entries (one per movable joint), no NaN and `lo ≤ hi`.
pub(crate) fn check_limits(what: &str, lo: &[f64], hi: &[f64], n: usize) -> Result<(), WbcError> {
    for (name, v) in [("lower", lo), ("upper", hi)] {
        let what = format!("{what} {name} limits");
        check_joint_count(&what, v, n)?;
        if let Some(index) = v.iter().position(|x| x.is_nan()) {
            return Err(WbcError::NotFinite {
                what,
                index,
                value: f64::NAN,
            });
        }
    }
    if let Some(j) = (0..n).find(|&j| lo[j] > hi[j]) {
        return Err(WbcError::InvertedLimits {
            what: what.into(),
            kind: "limit",
            lower: lo[j],
            upper: hi[j],
            at: format!("joint {j}"),
        });
    }
    Ok(())
}

/// Error unless `values` has `n` entries (one per movable joint), each `≥ 0` (inf allowed,
/// NaN not).
pub(crate) fn check_non_negative(what: &str, values: &[f64], n: usize) -> Result<(), WbcError> {
    check_joint_count(what, values, n)?;
    if let Some(j) = values.iter().position(|v| v.is_nan() || *v < 0.0) {
        return Err(WbcError::InvalidParameter {
            what: format!("{what} of joint {j}"),
            value: values[j],
            requirement: ">= 0",
        });
    }
    Ok(())
}
