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
    /// Then run `loadercal fit-sensors` on the calibration session: writes
    /// DIR/calibration.toml (replacing one there) and its report page under
    /// DIR/fit-sensors/, so the logs can be read with a calibration beside them.
    #[arg(long)]
    pub fit_sensors: bool,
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
    if args.fit_sensors {
        let session = args.out.join(&truth.campaign.calibration.file);
        let tape_mm = (truth.effects.calibration.tape_error_m * 1000.0).to_string();
        let mut argv: Vec<std::ffi::OsString> =
            vec!["loadercal".into(), "fit-sensors".into(), session.into()];
        for (flag, value) in [
            ("--out", args.out.join("calibration.toml").into_os_string()),
            (
                "--report-dir",
                args.out
                    .join(synth::campaign::FIT_REPORT_DIR)
                    .into_os_string(),
            ),
            ("--tape-error-mm", tape_mm.into()),
        ] {
            argv.push(flag.into());
            argv.push(value);
        }
        argv.push("--force".into());
        // The fit needs the geometry only: the nominal machine by name, or, for a truth
        // with its own machine, the real-mass copy written beside the logs (same geometry).
        let machine = match (&g.machine, &truth.machine) {
            (Some(m), _) => Some(m.clone()),
            (None, Some(_)) => Some(args.out.join(synth::campaign::TRUE_MACHINE_FILE)),
            (None, None) => None,
        };
        if let Some(m) = machine {
            argv.push("--machine".into());
            argv.push(m.into_os_string());
        }
        if g.quiet {
            argv.push("--quiet".into());
        }
        return crate::cli::run(argv);
    }
    Ok(ExitCode::SUCCESS)
}
