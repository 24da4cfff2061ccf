//! `loadercal init`: set up a new machine and campaign. `init machine` builds a
//! machine file from a drawing (a pin table of one pose plus a spec) or writes the
//! pin table of a machine's pose; `init spec` and `init campaign` write commented
//! templates. Lengths in m, angles in deg; the work is in `machine::drawing`,
//! `init machine`'s flags and run in `init/machine.rs`.

mod machine;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::cli::Global;
use crate::machine::drawing::SPEC_TEMPLATE;
use crate::output::write_new;
use crate::report::campaign::CAMPAIGN_TEMPLATE;
pub use machine::MachineArgs;

/// Set up a new machine or campaign: machine file from a drawing, templates.
///
/// From a drawing to a first report: `init spec SPEC.toml` (fill in masses,
/// cylinders, stops), `init machine --from-drawing PINS.csv --spec SPEC.toml --out
/// MACHINE.toml` (look at the linkage check figure), `init campaign DIR`, then
/// `inspect LOG --write-map` for each log and `report DIR/campaign.toml`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Debug, clap::Subcommand)]
pub enum What {
    Machine(MachineArgs),
    Spec(SpecArgs),
    Campaign(CampaignArgs),
}

/// A commented spec template for `init machine --from-drawing` (the reference
/// machine's numbers, to replace).
#[derive(Debug, clap::Args)]
pub struct SpecArgs {
    /// The file to write.
    #[arg(value_name = "SPEC.toml")]
    pub out: PathBuf,
    /// Overwrite an existing file.
    #[arg(long)]
    pub force: bool,
}

/// A template campaign, DIR/campaign.toml, with every key commented.
#[derive(Debug, clap::Args)]
pub struct CampaignArgs {
    /// The campaign folder (created when missing).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// Overwrite an existing campaign.toml.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    match &args.what {
        What::Machine(a) => machine::run(a, g),
        What::Spec(a) => template(&a.out, SPEC_TEMPLATE, a.force, g, " (replace every number)"),
        What::Campaign(a) => template(
            &a.dir.join("campaign.toml"),
            CAMPAIGN_TEMPLATE,
            a.force,
            g,
            "",
        ),
    }
}

/// Writes a template to `path` (never over a file without --force).
fn template(
    path: &Path,
    text: &str,
    force: bool,
    g: &Global,
    note: &str,
) -> anyhow::Result<ExitCode> {
    write_new(path, text.as_bytes(), force)?;
    info(g, &format!("wrote {}{note}", path.display()));
    Ok(ExitCode::SUCCESS)
}

/// An informational line on stderr (none with --quiet).
fn info(g: &Global, msg: &str) {
    if !g.quiet {
        eprintln!("loadercal: {msg}");
    }
}
