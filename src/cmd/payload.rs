//! `loadercal payload LOG`: the external force and payload at every sample of a log,
//! the loading cycles with a payload and an uncertainty each, and the horizontal-force
//! peaks (pile contacts, or the pushes of a push test). Writes a per-sample CSV, a
//! cycles CSV, a JSON summary and a figure over time to `--out`.

use std::path::{Path, PathBuf};

use crate::analysis::loading::WeighSettings;
use crate::analysis::payload::Settings;
use crate::analysis::payload_summary::{cycles_csv, weigh_log, write_per_sample_csv};
use crate::analysis::weighing::Analysis;
use crate::cli::Global;
use crate::cmd::{load_machine, logs};
use crate::console::Finished;
use crate::machine::Machine;
use crate::output::{Format, print_stdout, write_atomic, write_atomic_with};
use crate::plot;
use crate::plot::logcheck::CHECK_STEM;
use crate::plot::payload::FIGURE_STEM;

/// Per-sample payload of a log, every loading cycle weighed, horizontal-force peaks.
///
/// The log is read through its channel map and calibration (as every command does).
/// Per sample: the lift force (all lift cylinders; the pressures are those of one) and
/// the tilt force from the pressures; then the payload m (kg) and the load's horizontal
/// offset dx from the bucket CoG P (m, forward +) with the load a vertical force at
/// an unknown point of the bucket (docs/model.md §17: two forces, two unknowns, no
/// assumption on where the load sits), and beside it the external force (Fx, Fz) at P
/// (N; Fx < 0 when the bucket pushes on a pile or a rig) for contacts and push tests.
///
/// A contact is flagged where the load point leaves the bucket's floor span by more
/// than 3 standard uncertainties (or m < -3 u), or where, over 2 deg of bucket
/// rotation, one fixed load point misfits the samples (chi-square 99 %); never on Fx at
/// P alone. A loading cycle is a loaded stretch that ends in a dump (m falls to the
/// empty level, the median of the unloaded samples, while the bucket rotates
/// forward); each of its quasi-static windows off the ground (the extensions still or
/// creeping under 5 mm/s, `carry_rate_m_per_s`) is a carry, weighed as the window's
/// mean m with a standard uncertainty (k = 1) and its budget: noise over the window,
/// pressure-sensor accuracy (the pressure spec's `accuracy`), the angle calibration,
/// the friction band (+-F_c at rest, `holding_friction_bar` in
/// src/analysis/defaults.toml; `moving_friction_bar` on the window's moving
/// samples). A cycle without a weighed carry is listed with
/// one reason: too_short (still, but under 2 s), never_still, in_contact,
/// near_stroke_end (a cylinder within 5 mm of a stroke end), ill_conditioned
/// (u above --max-u-kg).
///
/// JSON keys per cycle: payload_kg, payload_u_kg (k = 1), payload_budget (terms in kg),
/// load_dx_m (null when m < 3 u), fx_at_p_n, fz_at_p_n, at_p_error_kg (what the
/// at-P estimate would be off by), dump_s. Writes payload.csv, cycles.csv,
/// payload.json and the figure over time payload-over-time.{png,svg} to --out.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The logs (.xlsx, .csv, .lvm, .tdms, ...); a `*` or `?` in a file name is
    /// expanded (sorted). With several, each log gets its own folder and the JSON is
    /// `{"logs": [...]}`, one summary per log.
    #[arg(value_name = "LOG", required = true)]
    pub logs: Vec<PathBuf>,
    /// The log of this run: one of `logs`, set for each in turn.
    #[arg(skip)]
    pub log: PathBuf,
    #[command(flatten)]
    pub input: crate::cli::LogArgs,
    #[command(flatten)]
    pub model: crate::cli::ModelChoice,
    #[command(flatten)]
    pub limits: crate::cmd::payload_limits::Limits,
    /// Output folder (with several logs: one folder per log inside it, by its stem).
    /// Default: reports/payload/<log file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: a readable summary, or the JSON summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    #[command(flatten)]
    pub motion: crate::cmd::payload_dynamics::DynamicsArgs,
}

/// reports/payload/<log stem>/
pub fn default_out(log: &Path) -> PathBuf {
    PathBuf::from("reports/payload").join(logs::stem(log))
}

/// Runs the command over every log named (globs expanded); the static analyses in
/// the order of the logs, or none with `--dynamics` (whose lifts are written by
/// `payload_dynamics`, one log at a time).
pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Vec<Analysis>>> {
    let logs = logs::expand(&args.logs)?;
    if args.motion.dynamics.is_some() {
        crate::cmd::payload_dynamics::run_logs(args, &logs, g)?;
        return Ok(Finished::ok(Vec::new()));
    }
    let m = load_machine(g)?;
    let settings = args.limits.settings()?;
    let outs = logs::out_dirs(&logs, args.out.as_deref(), default_out)?;
    let done = logs::each(&logs, &outs, ("payload", g.quiet), |log, out| {
        one(args, g, &m, (&settings.0, &settings.1), log, out)
    })?;
    let pairs: Vec<_> = done.iter().map(|d| (d.1.as_str(), &d.2)).collect();
    print_stdout(&logs::stdout_of(args.format, &pairs))?;
    Ok(Finished::ok(done.into_iter().map(|d| d.0).collect()))
}

/// One log: weighed, its warnings printed, its files written into `out`; the
/// analysis with its text and JSON summaries.
fn one(
    args: &Args,
    g: &Global,
    m: &Machine,
    settings: (&Settings, &WeighSettings),
    log: &Path,
    out: &Path,
) -> anyhow::Result<(Analysis, String, serde_json::Value)> {
    let (s, frame) = args.input.samples(log, m, g)?;
    let (kind, masses) = (args.model.model, args.model.masses.on());
    let synthetic = frame.synthetic.is_synthetic();
    // Name the log in errors that do not (the steady windows' time checks).
    let src = (log, log.display().to_string(), synthetic);
    let w = weigh_log(m, (kind, args.model.masses.options()), &s, settings, src)?;
    let a = &w.analysis;
    write_atomic(&out.join("cycles.csv"), cycles_csv(&a.cycles).as_bytes())?;
    write_atomic(&out.join("payload.json"), w.json.as_bytes())?;
    // The per-sample CSV (its formatting, writes and fsync) beside the figures.
    let (csv, figures) = rayon::join(
        || {
            write_atomic_with(&out.join("payload.csv"), |f| {
                write_per_sample_csv(f, &s, &a.series, &a.weigh)
            })
        },
        || {
            let name = logs::file_name(log);
            let state = crate::calibrate::masses::machine_state(&m.name);
            let titles = [
                plot::payload::title(&name, synthetic, kind, masses, state),
                plot::logcheck::title(&name, synthetic, ""),
            ];
            let counts = (m.lift.count as usize, m.tilt.count as usize);
            plot::payload::render_with_check(&s, a, &titles, counts, out)
        },
    );
    csv?;
    figures?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/payload.{{csv,json}}, cycles.csv, {FIGURE_STEM}.{{png,svg}} and {CHECK_STEM}.{{png,svg}}",
            out.display()
        );
    }
    Ok((w.analysis, w.text, w.value))
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_help_lists_every_rejection_reason() {
        use clap::CommandFactory;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: super::Args,
        }
        let help = Cli::command().render_long_help().to_string();
        for (name, _) in crate::analysis::carry::REJECTIONS {
            assert!(help.contains(name), "--help does not list {name}");
        }
    }
}
