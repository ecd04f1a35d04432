use rapier3d_f64::prelude::*;
use crate::config::DeltaConfig;
use crate::error::SimError;
use crate::record::ColumnSpec;
use crate::runner::Scenario;
pub(crate) struct DeltaSim;
impl DeltaSim { pub fn max_loop_error(&self) -> f64 {0.0} pub fn max_platform_rotation(&self) -> f64 {0.0} }
pub(crate) fn build(_c: &DeltaConfig, _w: &mut PhysicsWorld) -> Result<DeltaSim, SimError> { Err(SimError::Cancelled) }
impl Scenario for DeltaSim {
    fn columns(&self) -> Vec<ColumnSpec> { vec![] }
    fn before_step(&mut self, _world: &mut PhysicsWorld, _t: f64, _dt: f64) {}
    fn measure(&mut self, _world: &PhysicsWorld, _t: f64, _row: &mut [f64]) {}
}
