//! Contacts from Python: a frame name, or `(frame, offset)`, with the size of its force variable
//! (3: a point contact's force, 6: a surface contact's wrench).

use nalgebra::Vector3;
use pyo3::prelude::*;
use pyo3::types::PyTuple;

use wbc::contact::{ContactKind, ContactPoint};
use wbc::model::Model;
use wbc::variables::AffineHelper;

use crate::convert::py_to_vector3;
use crate::errors::{to_py_err, DimensionError, InvalidArgumentError};
use crate::variables::PyAffineHelper;

/// The contact at `offset` (3, frame axes; the origin if omitted) of `frame`: a point contact
/// (a force) or, with `surface`, a surface contact (a wrench).
pub(crate) fn contact_point(
    model: &Model,
    frame: &str,
    offset: Option<&Bound<'_, PyAny>>,
    surface: bool,
) -> PyResult<ContactPoint> {
    let offset = match offset {
        Some(o) => py_to_vector3(o, &format!("offset of contact '{frame}'"))?,
        None => Vector3::zeros(),
    };
    let kind = if surface {
        ContactKind::Surface
    } else {
        ContactKind::Point
    };
    ContactPoint::new(model, frame, offset, kind).map_err(to_py_err)
}

/// One contact of a list: `"frame"` or `("frame", offset[3])`, with a variable of `dim`
/// entries (3: point contact, 6: surface contact).
fn contact_of(model: &Model, spec: &Bound<'_, PyAny>, dim: usize) -> PyResult<ContactPoint> {
    let surface = match dim {
        3 => false,
        6 => true,
        got => {
            return Err(to_py_err(wbc::WbcError::ContactDimension {
                what: "a contact force variable".into(),
                got,
            }))
        }
    };
    if let Ok(frame) = spec.extract::<String>() {
        return contact_point(model, &frame, None, surface);
    }
    let items = spec.cast::<PyTuple>().map_err(|_| {
        InvalidArgumentError::new_err("a contact is a frame name or a tuple (frame, offset[3])")
    })?;
    if items.len() != 2 {
        return Err(InvalidArgumentError::new_err(format!(
            "a contact tuple is (frame, offset[3]), got {} items",
            items.len()
        )));
    }
    let frame: String = items.get_item(0)?.extract()?;
    contact_point(model, &frame, Some(&items.get_item(1)?), surface)
}

/// `(variable, contact)` pairs from parallel lists of force variables and contacts.
pub(crate) fn contact_forces(
    model: &Model,
    forces: &[PyAffineHelper],
    contacts: &[Bound<'_, PyAny>],
) -> PyResult<Vec<(AffineHelper, ContactPoint)>> {
    if forces.len() != contacts.len() {
        return Err(DimensionError::new_err(format!(
            "{} force variables for {} contacts: give one variable per contact",
            forces.len(),
            contacts.len()
        )));
    }
    forces
        .iter()
        .zip(contacts)
        .map(|(f, c)| {
            Ok((
                f.inner.clone(),
                contact_of(model, c, f.inner.output_size())?,
            ))
        })
        .collect()
}
