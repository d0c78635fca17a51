//! Rigid-body model read from URDF (placeholder: filled in by the model work).
