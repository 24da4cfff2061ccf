//! The numerical model (MODEL.md 8): placeholder until the numerical-model issue lands.
use crate::machine::Machine;
use crate::math::{Real, Vec2};
use crate::model::{Estimate, Forces, ModelError, Options, Pose};

pub fn pose(_m: &Machine, _l1ex: Real, _l2ex: Real) -> Result<Pose, ModelError> {
    Err(ModelError::Solver("not built yet".into()))
}
pub fn forces(_m: &Machine, _pose: &Pose, _ext: Vec2, _opts: Options) -> Result<Forces, ModelError> {
    Err(ModelError::Solver("not built yet".into()))
}
pub fn estimate(_m: &Machine, _pose: &Pose, _l: Real, _t: Real, _opts: Options) -> Result<Estimate, ModelError> {
    Err(ModelError::Solver("not built yet".into()))
}
