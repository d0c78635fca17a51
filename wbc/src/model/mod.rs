//! TEMPORARY stand-ins (replaced by the model branch on merge).
#[derive(Clone, Debug)]
pub struct Model;
#[derive(Clone, Debug)]
pub struct Data;
#[derive(Debug, thiserror::Error)]
#[error("model")]
pub struct ModelError;
#[derive(Clone, Debug, Default)]
pub struct ModelOptions {
    pub floating_base: bool,
    pub locked_joints: Vec<(String, f64)>,
}
impl Model {
    pub fn from_urdf_str(_xml: &str, _o: &ModelOptions) -> Result<Model, ModelError> {
        Ok(Model)
    }
}
impl Data {
    pub fn new(_m: &Model) -> Data {
        Data
    }
}
