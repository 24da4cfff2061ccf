//! `loadercal synth`: write a SYNTHETIC field campaign (logs, channel maps, scale
//! table, the truth used) into a folder. Resolves the truth, the machine and the
//! seed, generates everything in memory, then writes each file atomically.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;

use crate::cli::Global;
use crate::output;
use crate::synth::{self, Truth};

/// Generate a SYNTHETIC field campaign from a known truth.
///
/// Writes a sensor-calibration session, steady-state lift and tilt sweeps, continuous
/// lift and tilt cycles, four scale-test logs with a scale table and a push-test log
/// (xlsx, csv and lvm as a LabVIEW logger writes them), each with its channel map
/// `<stem>.map.toml`; plus `truth.toml` (the effective truth, machine inline),
/// `true-machine-synthetic.toml` (the real masses) and a README.md. Every file name
/// says "synthetic". The same seed gives byte-identical files.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Truth file (TOML: [machine], [effects], [campaign]). Default: the bundled
    /// calibrations/truth-default.toml. The machine comes from --machine if given,
    /// else from the truth's [machine], else the bundled reference machine.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,
    /// Seed of the random effects (noise, jitter, blanks, tape error). Default: the
    /// truth's `seed` if it has one, else 1.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Output folder (created if missing). A folder that is not empty is refused
    /// unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty folder, replacing files of the same names.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let (truth, base) = match &args.truth {
        Some(p) => (Truth::load(p)?, p.parent().map(|d| d.to_path_buf())),
        None => (Truth::default_truth(), None),
    };
    let machine = truth.nominal_machine(g.machine.as_deref(), base.as_deref())?;
    let seed = args.seed.or(truth.seed).unwrap_or(1);
    if args.out.is_file() {
        bail!(
            "{}: expected a folder for --out, found a file",
            args.out.display()
        );
    }
    if !args.force && args.out.is_dir() {
        let non_empty = std::fs::read_dir(&args.out)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the folder: {e}", args.out.display()))?
            .next()
            .is_some();
        if non_empty {
            bail!(
                "{} is not empty; pass --force to write into it",
                args.out.display()
            );
        }
    }
    let out = synth::generate(&truth, &machine, seed)?;
    for (name, bytes) in &out.files {
        output::write_atomic(&args.out.join(name), bytes)?;
    }
    let mut text = format!(
        "SYNTHETIC campaign (seed {seed}, machine {}) written to {}\n{:<36} {:>7} {:>12}  what\n",
        machine.name,
        args.out.display(),
        "file",
        "samples",
        "duration [s]"
    );
    for l in &out.logs {
        text.push_str(&format!(
            "{:<36} {:>7} {:>12.2}  {}\n",
            l.file, l.rows, l.duration_s, l.title
        ));
    }
    text.push_str(&format!(
        "{} files in all (logs, channel maps, scale table, truth.toml, README.md)\n",
        out.files.len()
    ));
    output::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}
