//! `loadercal fit-masses LOG...`: correct the model's masses and centres of gravity
//! by least squares from steady-state windows of empty-bucket logs (docs/model.md §12).
//!
//! Plan: read every log (map, calibration) -> steady windows averaged into samples ->
//! regression from the model (link and cylinder masses included) -> unbounded fit
//! (SVD, identifiability) and bounded fit (QP, clarabel) -> corrected machine file,
//! before/after residuals, parameter table, figure.

use std::path::{Path, PathBuf};

use crate::calibrate::masses::{self, Bounds, FitOptions, MassFit, Summary, WindowRules, outputs};
use crate::cli::Global;
use crate::cmd::{LogArgs, MinorMassArgs, SteadyArgs, load_machine};
use crate::console::Finished;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json, write_atomic, write_toml};
use crate::plot;

/// Fit masses and centres of gravity to steady-state cylinder forces.
///
/// Takes one or more empty-bucket logs (lift and tilt sweeps together: the more
/// different poses, the more the data can identify), finds their still windows
/// (as `validate` does) and fits the chosen bodies' parameters so that the model's
/// cylinder forces (link and cylinder masses included; `--no-minor-masses`: the
/// thesis's massless-link model, for comparison) match the measured ones.
/// Bodies are fitted by mass and first moment (mass x CoG, kg m, body frame); the
/// boom turns about the fixed pin O, so only its first moment shows in the cylinder
/// forces: its mass is held at nominal and its CoG follows from the first moment.
/// Parameters the data cannot identify are held at nominal and named. The bounded
/// fit (masses positive, CoGs in a box around nominal, corrections within
/// tolerances) is a quadratic program (clarabel); the unbounded one is solved by SVD
/// too, and the two must agree when no bound is active.
///
/// Writes the corrected machine (same schema; a new file, the nominal is never
/// overwritten) and, in --report-dir, residuals.png/.svg (over the extensions),
/// residuals_histogram.png/.svg, windows.csv, params.csv, summary.json.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Logs (.xlsx, .xls, .ods, .csv, .lvm, .tdms) with steady-state windows.
    #[arg(value_name = "LOG", required = true)]
    pub logs: Vec<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub steady: SteadyArgs,
    /// The corrected machine file to write (TOML, schema 1).
    #[arg(long, value_name = "CORRECTED.toml")]
    pub out: PathBuf,
    /// Overwrite --out if it exists (never the nominal machine).
    #[arg(long)]
    pub force: bool,
    /// Bodies to fit, comma separated: boom, bellcrank, bucket, minor (one scale on
    /// the link and cylinder masses together), offsets (constant offsets of the
    /// measured lift and tilt forces, reported, not written into the machine).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "bucket"
    )]
    pub params: Vec<String>,
    /// The model the regression is built from (both carry the link and cylinder masses).
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub minor: MinorMassArgs,
    /// Largest mass correction, as a fraction of the nominal mass.
    #[arg(value_parser = crate::limits::finite, long, value_name = "FRACTION", default_value_t = 0.3)]
    pub mass_tolerance: f64,
    /// Half-width, in m, of the box around the nominal CoG (each body-frame axis).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M", default_value_t = 0.2)]
    pub cog_box: f64,
    /// Smallest standard error, in N, given to a window's mean force (sensor resolution).
    #[arg(value_parser = crate::limits::finite, long, value_name = "N", default_value_t = 50.0)]
    pub sigma_floor: f64,
    /// Folder for the report (figure, tables, JSON). Default: reports/fit-masses/<out stem>/.
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Output format of the summary on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<masses::ResidualStats>> {
    let nominal = load_machine(g)?;
    let params = masses::params_for(&args.params, args.minor.on())?;
    crate::output::check_toml_name(&args.out)?;
    crate::input::distinct(&args.logs, "log")?;
    // The machine is an input: never the output (also through a link).
    crate::output::refuse_input(&args.out)?;
    crate::output::check_new(&args.out, args.force)?;
    let rules = WindowRules {
        limits: args.steady.limits(),
        min_l1ex: args.steady.min_l1ex,
        sigma_floor_n: args.sigma_floor,
    };
    let load = |log: &Path| args.log.load(log, &nominal, g);
    let windows = masses::windows_of_logs(&nominal, &args.logs, &rules, load)?;
    let opts = FitOptions {
        nominal_name: outputs::nominal_name(g.machine.as_deref()),
        out_name: args.out.display().to_string(),
        logs: args.logs.iter().map(|p| p.display().to_string()).collect(),
        params,
        params_typed: args.params.clone(),
        model: args.model,
        minor_masses: args.minor.on(),
        bounds: Bounds {
            mass_fraction: args.mass_tolerance,
            cog_box_m: args.cog_box,
            ..Bounds::default()
        },
        min_l1ex_m: args.steady.min_l1ex,
    };
    let MassFit {
        summary,
        machine_toml,
        warnings,
    } = masses::fit(&nominal, &windows, &opts)?;
    for w in &warnings {
        crate::console::warn(w.as_str());
    }

    // Write: the machine, then the report.
    write_toml(&args.out, &machine_toml, args.force)?;
    let default = || outputs::default_report_dir(&args.out);
    let dir = args.report_dir.clone().unwrap_or_else(default);
    write_report(&dir, &summary)?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {} and the report in {}",
            args.out.display(),
            dir.display()
        );
    }
    match args.format {
        Format::Json => print_stdout(&to_json(&summary))?,
        Format::Text => print_stdout(&outputs::text(&summary))?,
    }
    Ok(Finished::ok(summary.after))
}

fn write_report(dir: &Path, s: &Summary) -> anyhow::Result<()> {
    write_atomic(&dir.join("summary.json"), to_json(s).as_bytes())?;
    write_atomic(&dir.join("params.csv"), outputs::params_csv(s).as_bytes())?;
    write_atomic(&dir.join("windows.csv"), outputs::windows_csv(s).as_bytes())?;
    plot::masses::residuals(&s.windows, &dir.join("residuals"))?;
    plot::masses::histograms(&s.windows, &dir.join("residuals_histogram"))
}
