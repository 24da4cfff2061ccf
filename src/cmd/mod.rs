//! One file per subcommand: resolve inputs into a plan, run it, write the results.
//! Commands hold no equations: they call `model`, `calibrate` and `analysis`.

pub mod compare_models;
pub mod convert;
pub mod estimate;
pub mod fit_masses;
pub mod fit_sensors;
pub mod forces;
pub mod inspect;
pub mod payload;
pub mod pile;
pub mod pose;
pub mod report;
pub mod scale_test;
pub mod sweep;
pub mod synth;
pub mod validate;

use crate::cli::Global;
use crate::machine::Machine;

/// The machine `--machine` names, or the bundled reference machine.
pub fn load_machine(g: &Global) -> anyhow::Result<Machine> {
    Ok(Machine::load_or_reference(g.machine.as_deref())?)
}
