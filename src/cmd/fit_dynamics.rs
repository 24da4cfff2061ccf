//! `loadercal fit-dynamics TABLE --out dynamics.toml`: identify the implement's
//! inertia and the cylinders' friction from calibration lifts with known loads
//! (docs/model.md §18). Reads flags, calls `calibrate::dynamics` (read the lifts, fit), writes
//! the file, the summary and the figures.
use std::path::PathBuf;

use crate::calibrate::dynamics::{self as cd, Selection};
use crate::calibrate::dynamics_report::FitReport;
use crate::cli::Global;
use crate::console::Finished;
use crate::model::ModelKind;
use crate::output::{self, Format};

/// Identify inertia and friction from calibration lifts (docs/model.md §18).
///
/// TABLE (csv) lists the calibration logs, columns `log` (path relative to the table)
/// and `payload [kg]` (or [t], [lb]): an empty bucket and at least one known weight,
/// each lifted up and lowered through the boom's range at three or more speeds.
/// Rates and accelerations come from the angle signals by a Savitzky-Golay
/// differentiator, or from gyro/IMU channels when a log has them (roles `boom_rate`,
/// `bellcrank_rate` in deg/s, `boom_accel` in deg/s^2; biases removed). Writes the schema-versioned TOML `--out` (never over an existing
/// file without --force), prints the parameters with standard errors, the residual
/// per actuator and what the lifts cannot identify; figures go to --report-dir.
/// `--format json` prints the report (residuals, parameters with standard errors,
/// correlations, what is not identifiable, test weights, inertias, friction, window;
/// units in the keys), not the file.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Calibration table (csv: `log`, `payload [kg]`).
    pub table: PathBuf,
    /// The dynamics file to write (TOML).
    #[arg(long, value_name = "PATH")]
    pub out: PathBuf,
    /// Replace an existing --out file.
    #[arg(long)]
    pub force: bool,
    /// The model that gives the kinematics: analytical or numerical.
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    /// Output format of the summary on stdout: a readable table, or JSON.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Folder for the figures (friction against rate per actuator; measured vs
    /// modelled force over each lift; each lift's log against time), PNG and SVG.
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Half width of the Savitzky-Golay window (s) for rates and accelerations.
    #[arg(long, value_name = "S", default_value_t = crate::calibrate::motion::DEFAULT_HALF_WINDOW_S)]
    pub half_window_s: f64,
    /// A cylinder counts as sliding above this extension rate (m/s).
    #[arg(long, value_name = "M_PER_S", default_value_t = Selection::default().rate_min_m_per_s)]
    pub rate_min_m_per_s: f64,
    /// ... and past this much travel since it stood still or reversed (m; the
    /// pre-sliding range of the friction).
    #[arg(long, value_name = "M", default_value_t = Selection::default().travel_min_m)]
    pub travel_min_m: f64,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<FitReport>> {
    if !args.force && args.out.exists() {
        anyhow::bail!(
            "{} exists already; pass --force to overwrite it",
            args.out.display()
        );
    }
    for (flag, v) in [
        ("--half-window-s", args.half_window_s),
        ("--rate-min-m-per-s", args.rate_min_m_per_s),
        ("--travel-min-m", args.travel_min_m),
    ] {
        if !(v.is_finite() && v > 0.0) {
            anyhow::bail!("{flag} {v}: expected a number > 0");
        }
    }
    let m = crate::cmd::load_machine(g)?;
    let sel = Selection {
        rate_min_m_per_s: args.rate_min_m_per_s,
        travel_min_m: args.travel_min_m,
    };
    let (lifts, samples): (Vec<_>, Vec<_>) = cd::read_lifts(&m, &args.table, args.half_window_s)?
        .into_iter()
        .unzip();
    let id = cd::identified(&m, args.model, lifts, sel, args.half_window_s, &args.table)?;
    let synthetic = id
        .lifts
        .iter()
        .any(|l| crate::log::synthetic::of_name(&l.name).is_synthetic());
    output::write_new(&args.out, id.file.to_toml(synthetic).as_bytes(), args.force)?;
    if let Some(dir) = &args.report_dir {
        std::fs::create_dir_all(dir)?;
        crate::plot::dynamics::write_all(&m, &id, &samples, dir)?;
    }
    let report = FitReport::new(&id, &args.out.display().to_string(), synthetic);
    let text = if args.format == Format::Json {
        output::to_json(&report)
    } else {
        report.text()
    };
    output::print_stdout(&text)?;
    Ok(Finished::ok(report))
}
