//! `loadercal chassis LOG`: every hinge reaction per sample, the implement's
//! resultant on the front frame, load states, and the summaries (peaks, percentiles,
//! directions, rainflow counts, spectra, damage-equivalent loads). Writes
//! chassis.csv, spectra.csv, chassis.json, chassis.txt and the figures to `--out`.

use std::path::PathBuf;

use crate::analysis::chassis::outputs::{Out, RunInfo, default_out, files};
use crate::analysis::chassis::{self as ch, ContactPoint, Summary};
use crate::analysis::defaults::Overrides;
use crate::analysis::payload::Settings;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::output::{Format, print_stdout, write_atomic};

/// Chassis pin loads over a log: every hinge reaction, the front-frame load, spectra.
///
/// The log is read through its channel map and calibration (as every command does).
/// Per sample, from the pressures (lift: one cylinder's, times the count) and the
/// pose: the external load on the bucket, then every hinge reaction O..H in the
/// chassis frame (x forward, z up), in N: the force the body on the chassis side of
/// the pin applies to the body on the bucket side (O chassis -> boom, A chassis ->
/// lift cylinders, C chassis -> tilt cylinder). The front frame's load from the
/// implement is -(O + A + C) (front_frame_fz < 0 for a hanging implement) with its
/// moment about O in N m (counter-clockwise in the side view positive: the sense that
/// lifts the front), about the front axle when the machine file gives
/// chassis.front_axle = [x, z], and the front and rear axle load changes (N, + = more
/// ground load) when it also gives chassis.rear_axle = [x, z] (optional
/// chassis.wheel_radius; docs/model.md §20).
///
/// Load states come from the weighing (docs/model.md §17), never from Fx at P:
/// contact (the weighing's per-sample contact flags: the load point off the bucket
/// floor, a negative mass, or no fixed load point over a rotation), carry (the carry
/// windows the loading-cycle finder weighs, as `payload` lists them), rest (another
/// steady window), moving, blank (with the reason). External load per sample
/// (column external_load): in contact the (Fx, Fz) estimate at --contact-point (the
/// cutting edge by default, or P); out of contact the CoG-independent weighing, a
/// vertical load m g at P + dx. Quasi-static unless --dynamics FILE adds the bodies'
/// inertial loads.
/// Rainflow counts (ASTM E1049-85) of O, A, C (magnitude, x, z) and of the
/// front-frame force, with damage-equivalent ranges for S-N slopes 3, 5 and 10 over
/// --reference-cycles. Every weighed carry window's mean O + A + C is listed with
/// the mass it carries (implement + payload), beside the weighed payload.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (.xlsx, .csv, .lvm, .tdms, ...).
    pub log: PathBuf,
    #[command(flatten)]
    pub input: crate::cli::LogArgs,
    #[command(flatten)]
    pub model: crate::cli::ModelChoice,
    /// Where a contact force acts: `edge` (the bucket's cutting edge, where a pile
    /// pushes) or `p` (the bucket CoG P, the thesis' estimate).
    #[arg(long, value_enum, default_value_t = ContactPoint::Edge)]
    pub contact_point: ContactPoint,
    /// Still windows with a mean L1ex below this (m) are no carry (the bucket may rest
    /// on the ground). Default: 0.05 (src/analysis/defaults.toml).
    #[arg(long, value_name = "M")]
    pub min_l1ex: Option<f64>,
    /// Contact samples with |obs| below this are blank (the contact point near the
    /// line O-H: the estimate is singular). Default: 0.05.
    #[arg(long, value_name = "OBS")]
    pub min_obs: Option<f64>,
    /// Reference cycles N_ref of the damage-equivalent loads,
    /// DEL = (sum n_i S_i^m / N_ref)^(1/m). Default: one per second of log (the 1 Hz
    /// equivalent).
    #[arg(long, value_name = "N")]
    pub reference_cycles: Option<f64>,
    /// A dynamics file from `fit-dynamics`: the bodies' inertial loads (d'Alembert,
    /// with its inertias, friction and Savitzky-Golay half window) are included in the
    /// pin reactions, and the external load is estimated from the cylinder forces less
    /// friction and inertia (docs/model.md §18, §19). Default: quasi-static.
    #[arg(long, value_name = "FILE")]
    pub dynamics: Option<PathBuf>,
    /// Output folder. Default: reports/chassis/<log file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: a readable summary, or the JSON summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// The payload settings with the flags applied.
fn settings(args: &Args) -> anyhow::Result<Settings> {
    let given = Overrides {
        min_l1ex_m: args.min_l1ex,
        min_obs: args.min_obs,
        ..Default::default()
    };
    let (st, _) = given.apply()?;
    if let Some(n) = args.reference_cycles
        && !(n.is_finite() && n > 0.0)
    {
        anyhow::bail!("--reference-cycles {n}: expected a positive number of cycles");
    }
    Ok(st)
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Summary>> {
    let m = load_machine(g)?;
    let st = settings(args)?;
    let (s, frame) = args.input.samples(&args.log, &m, g)?;
    let dynamics = args
        .dynamics
        .as_deref()
        .map(DynamicsFile::load)
        .transpose()?;
    let su = ch::Setup {
        kind: args.model.model,
        opts: args.model.masses.options(),
        contact_point: args.contact_point,
        min_obs: st.min_obs,
        dynamics: dynamics.as_ref().map(ch::inertia::Dynamics::of_file),
    };
    let loads = ch::analyse(&m, &su, &s, &st, args.reference_cycles)?;
    let run = RunInfo {
        log: args.log.display().to_string(),
        synthetic: frame.synthetic.is_synthetic(),
        model: args.model.model,
        minor_masses: args.model.masses.on(),
        contact_point: args.contact_point,
        dynamics: args.dynamics.is_some(),
    };
    let synthetic = run.synthetic;
    let out = Out::new(&m, run, &s, &st, &loads.summary);
    let dir = args.out.clone().unwrap_or_else(|| default_out(&args.log));
    let files = files(&out, &loads.pins, &loads.summary);
    for (name, body) in &files {
        write_atomic(&dir.join(name), body.as_bytes())?;
    }
    let name = crate::cmd::logs::file_name(&args.log);
    let title = crate::plot::chassis::title(&name, synthetic);
    let figures = crate::plot::chassis::render_all(&loads, &title, &dir)?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/chassis.{{csv,json,txt}}, spectra.csv and {} figures (PNG + SVG)",
            dir.display(),
            figures
        );
    }
    let [_, _, (_, js), (_, txt)] = &files;
    print_stdout(match args.format {
        Format::Json => js,
        Format::Text => txt,
    })?;
    Ok(Finished::ok(loads.summary))
}
