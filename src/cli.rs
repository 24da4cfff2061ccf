//! The command line: clap derive. Each subcommand's arguments live in its own
//! `cmd/<name>.rs` beside its `run`; this file lists them, dispatches, and holds the
//! argument groups the commands share (model, minor masses, extensions, log,
//! steady state), so a flag is declared once for every command and the report.

// The Args doc comments are the commands' --help texts, which write units in
// brackets (`p [bar]`) and placeholders in angle brackets: rustdoc would read them
// as links and HTML, clap prints them as written.
#![allow(rustdoc::broken_intra_doc_links, rustdoc::invalid_html_tags)]

use std::ffi::OsString;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::cmd;
use crate::machine::Machine;
use crate::model::{ModelKind, Options, Pose};
use crate::output::Format;

/// Wheel-loader field-test logs to calibrations, validated force models and report pages.
///
/// Units: SI inside (m, kg, N, Pa, rad). On the command line and in outputs:
/// extensions in m, angles in deg, forces in N, pressures in bar, masses in kg.
/// Frames: side view, x forward (towards the bucket), z up, angles counter-clockwise
/// positive. Cylinder forces are positive when the cylinder pushes.
///
/// Exit status: 0 all done and every requested check passed; 1 everything ran but a
/// check failed its tolerance; 2 an input or step could not be processed (bad input
/// or flag, NaN/inf, a limit, unreachable pose, an output onto an input), with one
/// line on stderr naming the file, key or flag and the value.
#[derive(Debug, Parser)]
#[command(name = "loadercal", version, max_term_width = 100)]
pub struct Cli {
    #[command(flatten)]
    pub global: Global,
    #[command(subcommand)]
    pub command: Command,
}

/// Options every command takes.
#[derive(Debug, Clone, clap::Args)]
pub struct Global {
    /// Machine description (TOML, schema 1). Default: the bundled reference machine
    /// (a copy of calibrations/reference-16t.toml).
    #[arg(long, global = true, value_name = "PATH")]
    pub machine: Option<PathBuf>,
    /// No progress bars or informational messages on stderr (warnings still show).
    #[arg(long, short, global = true)]
    pub quiet: bool,
}

#[derive(Debug, Subcommand)]
pub enum Command {
    Pose(cmd::pose::Args),
    Forces(cmd::forces::Args),
    Estimate(cmd::estimate::Args),
    Inspect(cmd::inspect::Args),
    Convert(cmd::convert::Args),
    CompareModels(cmd::compare_models::Args),
    Sweep(cmd::sweep::Args),
    Synth(cmd::synth::Args),
    SynthDynamics(cmd::synth_dynamics::Args),
    FitDynamics(cmd::fit_dynamics::Args),
    FitSensors(cmd::fit_sensors::Args),
    Validate(cmd::validate::Args),
    FitMasses(cmd::fit_masses::Args),
    ScaleTest(cmd::scale_test::Args),
    Payload(cmd::payload::Args),
    Chassis(cmd::chassis::Args),
    Pile(cmd::pile::Args),
    Report(cmd::report::Args),
    Init(cmd::init::Args),
    Batch(cmd::batch::Args),
    Fleet(cmd::fleet::Args),
}

/// Parses `args` and runs the command. `Ok` carries the exit status (0 or 1).
pub fn run<I, T>(args: I) -> anyhow::Result<ExitCode>
where
    I: IntoIterator<Item = T>,
    T: Into<OsString> + Clone,
{
    let cli = match Cli::try_parse_from(args) {
        Ok(cli) => cli,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            e.print()?;
            return Ok(ExitCode::from(code));
        }
    };
    let g = &cli.global;
    match &cli.command {
        Command::Pose(a) => cmd::pose::run(a, g),
        Command::Forces(a) => cmd::forces::run(a, g),
        Command::Estimate(a) => cmd::estimate::run(a, g),
        Command::Inspect(a) => cmd::inspect::run(a, g),
        Command::Convert(a) => cmd::convert::run(a, g),
        Command::CompareModels(a) => cmd::compare_models::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Sweep(a) => cmd::sweep::run(a, g),
        Command::Synth(a) => cmd::synth::run(a, g),
        Command::SynthDynamics(a) => cmd::synth_dynamics::run(a, g),
        Command::FitDynamics(a) => cmd::fit_dynamics::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::FitSensors(a) => cmd::fit_sensors::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Validate(a) => cmd::validate::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::FitMasses(a) => cmd::fit_masses::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::ScaleTest(a) => cmd::scale_test::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Payload(a) => cmd::payload::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Chassis(a) => cmd::chassis::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Pile(a) => cmd::pile::run(a, g).map(|f| ExitCode::from(f.exit)),
        Command::Report(a) => cmd::report::run(a, g),
        Command::Init(a) => cmd::init::run(a, g),
        Command::Batch(a) => cmd::batch::run(a, g),
        Command::Fleet(a) => cmd::fleet::run(a, g),
    }
}

/// A command's arguments at their clap defaults (one source of the defaults), given
/// placeholders for the required arguments (`required`, e.g. `["-"]` for one
/// positional; the caller then sets them) and any fixed ones (the report's steps:
/// `--format json`): how the report's steps and `synth --fit-sensors` run a command
/// in this process with typed arguments.
pub fn args_at_defaults<A: clap::Args + clap::FromArgMatches>(
    required: &[&str],
) -> anyhow::Result<A> {
    let cmd = A::augment_args(clap::Command::new("step").no_binary_name(true));
    let m = cmd.try_get_matches_from(required)?;
    Ok(A::from_arg_matches(&m)?)
}

// ---- Argument groups shared by the commands' --help and the report's steps ----

/// The link and cylinder masses: in by default in every command (docs/model.md §8);
/// `--no-minor-masses` gives the thesis's massless-link model for comparison.
#[derive(Debug, Clone, Copy, Default, clap::Args)]
pub struct MinorMassArgs {
    /// Leave out the link mass and the cylinders' case and rod masses: the thesis's
    /// massless-link model. Default: they are in (the real machine carries them).
    #[arg(long)]
    pub no_minor_masses: bool,
    /// The default, kept for older scripts: the link and cylinder masses are in.
    #[arg(long, conflicts_with = "no_minor_masses")]
    pub minor_masses: bool,
}

impl MinorMassArgs {
    /// Whether the model carries the link and cylinder masses.
    pub fn on(&self) -> bool {
        !self.no_minor_masses
    }
    pub fn options(&self) -> Options {
        Options {
            minor_masses: self.on(),
        }
    }
}

/// Which model to use and what it carries: shared by pose, forces and estimate.
#[derive(Debug, Clone, clap::Args)]
pub struct ModelArgs {
    /// The model: `analytical` (closed-form triangles, body-by-body statics) or
    /// `numerical` (Newton constraint solver, virtual work).
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub masses: MinorMassArgs,
    /// Output format: a readable table with units, or JSON (SI units, angles in deg).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

impl ModelArgs {
    pub fn options(&self) -> Options {
        self.masses.options()
    }
    /// The machine (`--machine`), the model and its options.
    pub fn setup(&self, g: &Global) -> anyhow::Result<(Machine, ModelKind, Options)> {
        Ok((crate::cmd::load_machine(g)?, self.model, self.options()))
    }
}

/// Which model analyses a log and what it carries: shared by payload and chassis.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ModelChoice {
    /// The model: `analytical` (closed form, the thesis's estimate) or `numerical`
    /// (constraint solver).
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub masses: MinorMassArgs,
}

/// A question at one pose, shared by forces and estimate: the two extensions, what is
/// given at the pose (`G`: the external force, or the cylinder forces or pressures),
/// the model. (The command's own doc comment, on the struct that flattens this one,
/// is its --help text.)
#[derive(Debug, Clone, clap::Args)]
pub struct AtPose<G: clap::Args> {
    #[command(flatten)]
    pub at: ExtensionArgs,
    #[command(flatten)]
    pub given: G,
    #[command(flatten)]
    pub model: ModelArgs,
}

impl<G: clap::Args> AtPose<G> {
    /// The machine (`--machine`), the model, its options and the pose they solve.
    pub fn solve(&self, g: &Global) -> anyhow::Result<(Machine, ModelKind, Options, Pose)> {
        let (m, kind, opts) = self.model.setup(g)?;
        let pose = crate::model::pose(&m, kind, self.at.l1ex, self.at.l2ex)?;
        Ok((m, kind, opts, pose))
    }
}

/// A pose given by the two cylinder extensions.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ExtensionArgs {
    /// Lift-cylinder extension L1ex in m (0 .. stroke).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M", allow_negative_numbers = true)]
    pub l1ex: f64,
    /// Tilt-cylinder extension L2ex in m (0 .. stroke).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M", allow_negative_numbers = true)]
    pub l2ex: f64,
}

/// How a log is read: channel map, calibration, sheet. Shared by every command
/// that reads field logs.
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// Channel map (TOML). Default: `<log stem>.map.toml`, then `channels.toml`
    /// beside the log, then header names matching role names.
    #[arg(long, value_name = "MAP")]
    pub map: Option<std::path::PathBuf>,
    /// Sensor calibration (from `loadercal fit-sensors`). Default: `calibration.toml`
    /// beside the log, when the log holds sensor outputs (V, mA).
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<std::path::PathBuf>,
    /// Only this sheet (spreadsheets) or group (TDMS). Default: every one.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
    /// Keep sensor outputs outside the calibrated range (extrapolate) instead of
    /// treating them as blanks.
    #[arg(long)]
    pub allow_extrapolation: bool,
}

impl LogArgs {
    /// Reads `log` through the map and calibration; notes go to stderr unless quiet.
    pub fn load(
        &self,
        log: &std::path::Path,
        m: &Machine,
        g: &Global,
    ) -> anyhow::Result<crate::calibrate::Calibrated> {
        let opts = crate::calibrate::ApplyOptions {
            allow_extrapolation: self.allow_extrapolation,
            read: crate::log::ReadOptions {
                sheet: self.sheet.clone(),
                ..Default::default()
            },
        };
        let (cal, notes) = crate::calibrate::load_calibrated(
            log,
            self.map.as_deref(),
            self.calibration.as_deref(),
            m,
            &opts,
        )?;
        crate::console::print_notes(&notes, g.quiet);
        Ok(cal)
    }

    /// [`LogArgs::load`] as samples in SI (`calibrate::samples`), with the mapped log
    /// (its extra roles: gyro channels, `event` labels); a log without samples is an error.
    pub fn samples(
        &self,
        log: &std::path::Path,
        m: &Machine,
        g: &Global,
    ) -> anyhow::Result<(crate::calibrate::Samples, crate::log::Frame)> {
        let (s, _, frame) = crate::calibrate::samples::from_calibrated(self.load(log, m, g)?)?;
        if s.time.is_empty() {
            anyhow::bail!("{}: the log has no samples", log.display());
        }
        Ok((s, frame))
    }
}

/// What counts as a steady-state (still) window. Shared by validate and fit-masses;
/// the defaults are the `[steady]` table of the one defaults file
/// (src/analysis/defaults.toml), which payload, chassis and scale-test read too.
#[derive(Debug, Clone, clap::Args)]
pub struct SteadyArgs {
    /// Largest extension rate, in m/s, that counts as still (both extensions).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M/S",
        default_value_t = steady_defaults().max_extension_rate_m_per_s)]
    pub max_extension_rate: f64,
    /// Largest pressure rate, in bar/s, that counts as still (all four pressures).
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR/S",
        default_value_t = steady_defaults().max_pressure_rate_bar_per_s)]
    pub max_pressure_rate: f64,
    /// Length, in s, of the sliding window over which each rate is fitted as a
    /// least-squares slope (1 s = 21 samples at 20 Hz).
    #[arg(value_parser = crate::limits::finite, long, value_name = "S",
        default_value_t = steady_defaults().fit_window_s)]
    pub fit_window: f64,
    /// Shortest still period, in s (last minus first time stamp), that counts as a window.
    #[arg(value_parser = crate::limits::finite, long, value_name = "S",
        default_value_t = steady_defaults().min_duration_s)]
    pub min_duration: f64,
    /// Windows whose mean L1ex is below this, in m, are listed but left out (the
    /// bucket may rest on the ground).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M",
        default_value_t = steady_defaults().min_l1ex_m,
        allow_negative_numbers = true
    )]
    pub min_l1ex: f64,
}

/// The `[steady]` table of the bundled defaults file.
fn steady_defaults() -> crate::analysis::defaults::Steady {
    crate::analysis::defaults::steady()
}

impl SteadyArgs {
    /// The limits in SI (the pressure rate from bar/s to Pa/s).
    pub fn limits(&self) -> crate::analysis::steady::Limits {
        crate::analysis::steady::Limits {
            extension_rate_m_per_s: self.max_extension_rate,
            pressure_rate_pa_per_s: self.max_pressure_rate * 1e5,
            fit_window_s: self.fit_window,
            min_duration_s: self.min_duration,
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn clap_definition_is_consistent() {
        use clap::CommandFactory;
        super::Cli::command().debug_assert();
    }
}
