//! TEMPORARY stand-ins (replaced by the model branch on merge).
#[derive(Clone, Debug)]
pub struct Model;
#[derive(Clone, Debug)]
pub struct Data;
#[derive(Debug, thiserror::Error)]
#[error("model")]
pub struct ModelError;
