//! One file per subcommand: resolve inputs into a plan, run it, write the results.
//! Commands hold no equations: they call `model`, `calibrate` and `analysis`.

// The Args doc comments are the commands' --help texts, which write units in
// brackets (`p [bar]`) and placeholders in angle brackets (`<log stem>`): rustdoc
// would read them as links and HTML, clap prints them as written.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

pub mod batch;
pub mod chassis;
pub mod compare_models;
pub mod convert;
pub mod estimate;
pub mod fit_dynamics;
pub mod fit_masses;
pub mod fit_sensors;
pub mod fleet;
pub mod forces;
pub mod init;
pub mod inspect;
pub mod logs;
pub mod payload;
pub mod payload_dynamics;
pub mod payload_limits;
pub mod pile;
pub mod pose;
pub mod report;
pub mod scale_test;
pub mod sweep;
pub mod synth;
pub mod synth_dynamics;
pub mod validate;

use crate::cli::Global;
pub use crate::cli::{LogArgs, MinorMassArgs, ModelArgs, SteadyArgs};
use crate::machine::Machine;

/// The machine `--machine` names, or the bundled reference machine.
pub fn load_machine(g: &Global) -> anyhow::Result<Machine> {
    Ok(Machine::load_or_reference(g.machine.as_deref())?)
}
