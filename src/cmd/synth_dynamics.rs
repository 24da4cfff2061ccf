//! `loadercal synth-dynamics`: write a SYNTHETIC dynamic campaign (calibration lifts
//! with their table, held-out loading cycles with the truth of each lift, the truth
//! used, a README) into a folder. Resolves the truth, machine and seed; the campaign
//! is made by `synth::dynamic_plan`.
use std::path::PathBuf;
use std::process::ExitCode;

use anyhow::bail;

use crate::cli::Global;
use crate::output;
use crate::synth::dynamic_plan;
use crate::synth::dynamic_truth::{DynamicTruth, FrictionLaw, GyroTruth};

/// Generate a SYNTHETIC dynamic campaign: calibration lifts and loading cycles.
///
/// Writes one CSV log per calibration load and speed (`dyn-cal-<kg>kg-<s>s-synthetic.csv`,
/// each lifted up and lowered through the boom's range after a curl) with the table
/// `fit-dynamics` reads, the held-out loading log with the truth of each lift, their
/// channel maps (angles in deg, pressures in bar, 50 Hz by default), `truth.toml` and a
/// README. Physics: numerical-model positions, Lagrange's equations over every body
/// (radii of gyration in the truth), the payload a body with its own inertia, Dahl
/// friction. The same seed gives byte-identical files.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Truth file (TOML). Default: the bundled calibrations/dynamics-truth-default.toml.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,
    /// Seed of the noise. Default 1.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub seed: u64,
    /// Friction law of both cylinders, replacing the truth's: dahl or estimator (the
    /// fit's own model, for identification checks).
    #[arg(long, value_name = "LAW")]
    pub friction: Option<String>,
    /// Only the calibration lifts (no loading cycles).
    #[arg(long)]
    pub calibration_only: bool,
    /// Also log gyro/IMU channels (Boom Rate, Bellcrank Rate in deg/s, Boom Accel in
    /// deg/s^2, each with its own bias and noise): the truth's [gyro] table, or 0.05
    /// deg/s noise with +0.15/-0.10 deg/s biases and 0.5 deg/s^2 noise with a
    /// +0.2 deg/s^2 bias.
    #[arg(long)]
    pub gyro: bool,
    /// Output folder (created if missing); a non-empty one is refused unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty folder, replacing files of the same names.
    #[arg(long)]
    pub force: bool,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let mut truth = match &args.truth {
        Some(p) => DynamicTruth::load(p)?,
        None => DynamicTruth::default_truth(),
    };
    if let Some(f) = &args.friction {
        let law = match f.as_str() {
            "dahl" => FrictionLaw::Dahl,
            "estimator" => FrictionLaw::Estimator,
            other => bail!("--friction {other}: expected dahl or estimator"),
        };
        truth.friction.lift.model = law;
        truth.friction.tilt.model = law;
    }
    if args.gyro && truth.gyro.is_none() {
        truth.gyro = Some(GyroTruth::default_values());
    }
    let machine = crate::cmd::load_machine(g)?;
    if args.out.is_file() {
        bail!(
            "{}: expected a folder for --out, found a file",
            args.out.display()
        );
    }
    if !args.force && args.out.is_dir() && std::fs::read_dir(&args.out)?.next().is_some() {
        bail!(
            "{} is not empty; pass --force to write into it",
            args.out.display()
        );
    }
    let (files, lines) = dynamic_plan::files(&truth, &machine, args.seed, args.calibration_only)?;
    let text = format!(
        "SYNTHETIC dynamic campaign (seed {}, machine {}) written to {}\n{lines}",
        args.seed,
        machine.name,
        args.out.display()
    );
    for (name, bytes) in &files {
        output::write_atomic(&args.out.join(name), bytes)?;
    }
    output::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}
