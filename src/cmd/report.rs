//! `loadercal report CAMPAIGN.toml`: the whole field campaign in one command. Runs
//! every step the campaign names in this process (from the typed inputs
//! [`report::steps::plan`] builds; outputs inside the report folder; nothing under
//! calibrations/ changes) and writes index.html, one page per step and report.json.
//! Prints the summary's checks on stdout.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};
use clap::ValueEnum;

use crate::cli::{Cli, Command, Global};
use crate::cmd;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json};
use crate::report::checks::Verdict;
use crate::report::run::StepRun;
use crate::report::steps::{self, StepInput, StepResult};
use crate::report::{self, campaign::Campaign, index::shown};

/// Run a whole field campaign and write its report pages.
///
/// CAMPAIGN.toml (schema 1; paths relative to it) names the machine, the channel
/// maps, the calibration session, the lift and tilt logs, continuous cycles, the
/// scale table, the push-test log and the pile parameters (each optional), and the
/// `[tolerances]` of the summary (see data/demo/campaign.toml for every key). Steps:
/// fit-sensors, validate, fit-masses, validate with the corrected machine,
/// scale-test, payload, compare-models, pile. A step that fails gets a page with its
/// error and the others still run.
///
/// The report folder holds copies of the campaign, machine and calibration files
/// (inputs/) and manifest.json: every input with its SHA-256 and size, the log start
/// times, every file written with its SHA-256, the tool version and the run date
/// (from SOURCE_DATE_EPOCH when set; the pages carry no date, so the same inputs give
/// the same pages). It is built in a temporary folder beside --out and swapped in
/// whole: a killed report leaves the old report or the new one. An existing --out is
/// replaced only if it is an earlier report holding nothing but the files its
/// manifest lists.
///
/// Exit status: 0 every run ran and every check passed; 1 every run ran but a check
/// failed its tolerance (or a step's own check failed); 2 a run could not run (failed
/// or skipped: the others ran and are in the report, and the summary and stderr say
/// so), or the campaign or --out is bad (nothing runs).
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The campaign file (TOML, schema 1).
    pub campaign: PathBuf,
    /// Report folder. Default: reports/<campaign>/ (<campaign>: its `name` key, else
    /// the file stem). An existing folder must be empty or an earlier report (its
    /// manifest.json lists everything in it), and must hold no input of the campaign.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: the checks as a table, or report.json's totals and checks.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let c = Campaign::load(&args.campaign)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("reports").join(&c.name));
    // The steps run in the report folder: an absolute path stays valid there.
    let abs = std::path::absolute(&out)
        .with_context(|| format!("{}: cannot make the path absolute", out.display()))?;
    let r = report::build(
        &c,
        &report::Options {
            out: abs,
            machine: g.machine.clone(),
            quiet: g.quiet,
        },
        &run_step,
    )?;
    match args.format {
        Format::Json => print_stdout(&to_json(&serde_json::json!({
            "campaign": r.campaign,
            "synthetic": r.synthetic,
            "totals": r.totals,
            "checks": r.checks,
        })))?,
        Format::Text => {
            let mut s = String::new();
            if let Some(line) = incomplete(&r) {
                let _ = writeln!(s, "{line}");
            }
            if r.synthetic {
                s.push_str("SYNTHETIC campaign (generated inputs, not measurements)\n");
            }
            let (sw, cw) = r.checks.iter().fold((4, 5), |(a, b), ch| {
                (
                    a.max(ch.step.chars().count()),
                    b.max(ch.label.chars().count()),
                )
            });
            let _ = writeln!(
                s,
                "{:<sw$} {:<cw$} {:>12} {:>12} {:<4} result",
                "step", "check", "value", "tolerance", "unit"
            );
            for ch in &r.checks {
                // Through the one number formatter, as the index page shows them.
                let unit = ch
                    .value
                    .or(ch.tolerance)
                    .map_or(ch.unit.as_str(), |x| shown(x, &ch.unit).1);
                let v = ch
                    .value
                    .map_or_else(|| "-".into(), |x| shown(x, &ch.unit).0);
                let t = ch
                    .tolerance
                    .map_or_else(|| "-".into(), |x| shown(x, &ch.unit).0);
                let verdict = match ch.verdict {
                    Verdict::Pass => "pass",
                    Verdict::Fail => "FAIL",
                    Verdict::Info => "info",
                    Verdict::NotRun => "not run",
                };
                let _ = writeln!(
                    s,
                    "{:<sw$} {:<cw$} {v:>12} {t:>12} {unit:<4} {verdict}",
                    ch.step, ch.label
                );
            }
            let t = &r.totals;
            let _ = writeln!(
                s,
                "runs: {} ran, {} failed, {} skipped; checks: {} passed, {} failed",
                t.runs_ok, t.runs_failed, t.runs_skipped, t.checks_passed, t.checks_failed
            );
            print_stdout(&s)?;
        }
    }
    if !g.quiet {
        crate::message!("loadercal: wrote {}", out.join("index.html").display());
        for st in &r.steps {
            for run in &st.runs {
                if !run.ran() {
                    crate::message!(
                        "loadercal: step {} ({}) did not run: see {}",
                        st.step,
                        run.spec.label,
                        out.join(&st.page).display()
                    );
                }
            }
        }
    }
    if let Some(line) = incomplete(&r) {
        anyhow::bail!(
            "{}: {line} (see {})",
            args.campaign.display(),
            out.join("index.html").display()
        );
    }
    if r.totals.exit_status == 1 && !g.quiet {
        crate::message!(
            "loadercal: every run ran, but {} checks failed their tolerance and {} runs their own check",
            r.totals.checks_failed,
            r.totals.runs_check_failed
        );
    }
    Ok(ExitCode::from(r.totals.exit_status))
}

/// The summary's first line when some run could not run (exit status 2).
fn incomplete(r: &report::Report) -> Option<String> {
    let t = &r.totals;
    let not_run: Vec<String> = r
        .steps
        .iter()
        .flat_map(|st| st.runs.iter().map(move |run| (st, run)))
        .filter(|(_, run)| !run.ran())
        .map(|(st, run)| format!("{} {}", st.step, run.spec.label))
        .collect();
    (!not_run.is_empty()).then(|| {
        format!(
            "INCOMPLETE: {} of {} runs could not run ({} failed, {} skipped: {}); the others ran and are in the report",
            not_run.len(),
            t.runs,
            t.runs_failed,
            t.runs_skipped,
            not_run.join("; ")
        )
    })
}

/// A command's arguments at their clap defaults (one source of the defaults), given
/// placeholders for the required arguments (`required`, e.g. `["-"]` for one
/// positional), which the caller then sets.
fn defaults<A: clap::Args + clap::FromArgMatches>(required: &[&str]) -> anyhow::Result<A> {
    let cmd = A::augment_args(clap::Command::new("step").no_binary_name(true));
    let m = cmd.try_get_matches_from(required)?;
    Ok(A::from_arg_matches(&m)?)
}

fn path(p: &Option<String>) -> Option<PathBuf> {
    p.as_ref().map(PathBuf::from)
}

fn model(m: &Option<String>, default: ModelKind) -> anyhow::Result<ModelKind> {
    match m {
        None => Ok(default),
        Some(s) => ModelKind::from_str(s, false)
            .map_err(|_| anyhow::anyhow!("model {s:?}: expected analytical or numerical")),
    }
}

/// The command a typed step input runs: the same arguments its command line parses
/// to (checked by a test), JSON on stdout, warnings only.
pub fn command_of(input: &StepInput) -> anyhow::Result<Cli> {
    let (machine, command) = match input {
        StepInput::FitSensors(f) => (&f.machine, Command::FitSensors(args_fit_sensors(f)?)),
        StepInput::Validate(v) => (&v.machine, Command::Validate(args_validate(v)?)),
        StepInput::FitMasses(f) => (&f.machine, Command::FitMasses(args_fit_masses(f)?)),
        StepInput::ScaleTest(st) => (&st.machine, Command::ScaleTest(args_scale_test(st)?)),
        StepInput::Payload(p) => (&p.log.machine, Command::Payload(args_payload(p)?)),
        StepInput::FitDynamics(f) => (&f.machine, Command::FitDynamics(args_fit_dynamics(f)?)),
        StepInput::Chassis(c) => (&c.log.machine, Command::Chassis(args_chassis(c)?)),
        StepInput::CompareModels(c) => {
            (&c.machine, Command::CompareModels(args_compare_models(c)?))
        }
        StepInput::Pile(p) => (&p.machine, Command::Pile(args_pile(p)?)),
    };
    Ok(Cli {
        global: Global {
            machine: path(machine),
            quiet: true,
        },
        command,
    })
}

fn args_fit_sensors(f: &steps::FitSensorsInput) -> anyhow::Result<cmd::fit_sensors::Args> {
    let mut a: cmd::fit_sensors::Args = defaults(&["-"])?;
    a.session = f.session.clone().into();
    a.map = path(&f.map);
    a.pressure_spec = path(&f.pressure_spec);
    if let Some(d) = f.degree {
        let max = crate::calibrate::sensors::MAX_DEGREE;
        match u8::try_from(d) {
            Ok(d) if (1..=max as u8).contains(&d) => a.degree = Some(d),
            _ => bail!("degree {d}: expected 1 to {max}"),
        }
    }
    if let Some(t) = f.tape_error_mm {
        a.tape_error_mm = t;
    }
    a.sheet = f.sheet.clone();
    a.out = Some(f.out.clone().into());
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_validate(v: &steps::LogInput) -> anyhow::Result<cmd::validate::Args> {
    let mut a: cmd::validate::Args = defaults(&["-"])?;
    a.logs = vec![v.log.clone().into()];
    a.input.map = path(&v.map);
    a.input.calibration = path(&v.calibration);
    a.out = Some(v.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_fit_masses(f: &steps::FitMassesInput) -> anyhow::Result<cmd::fit_masses::Args> {
    let mut a: cmd::fit_masses::Args = defaults(&["-", "--out", "-"])?;
    a.logs = f.logs.iter().map(PathBuf::from).collect();
    a.log.map = path(&f.map);
    a.log.calibration = path(&f.calibration);
    if let Some(p) = &f.params {
        a.params = p.split(',').map(String::from).collect();
    }
    a.model = model(&f.model, a.model)?;
    if let Some(t) = f.mass_tolerance {
        a.mass_tolerance = t;
    }
    if let Some(b) = f.cog_box_m {
        a.cog_box = b;
    }
    a.out = f.out.clone().into();
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_scale_test(st: &steps::ScaleTestInput) -> anyhow::Result<cmd::scale_test::Args> {
    let mut a: cmd::scale_test::Args = defaults(&["-"])?;
    a.table = st.table.clone().into();
    a.calibration = path(&st.calibration);
    a.model = model(&st.model, a.model)?;
    a.masses.no_minor_masses = st.minor_masses == Some(false);
    a.scale_accuracy = st.scale_accuracy.clone();
    a.out = Some(st.out.clone().into());
    a.format = cmd::scale_test::TableFormat::Json;
    Ok(a)
}

fn args_payload(p: &steps::PayloadInput) -> anyhow::Result<cmd::payload::Args> {
    let l = &p.log;
    let mut a: cmd::payload::Args = defaults(&["-"])?;
    a.logs = vec![l.log.clone().into()];
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&p.model, a.model.model)?;
    a.model.masses.no_minor_masses = p.minor_masses == Some(false);
    a.dynamics = path(&p.dynamics);
    a.out = Some(l.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_fit_dynamics(
    f: &steps::dynamics::FitDynamicsInput,
) -> anyhow::Result<cmd::fit_dynamics::Args> {
    let mut a: cmd::fit_dynamics::Args = defaults(&["-", "--out", "-"])?;
    a.table = f.table.clone().into();
    a.model = model(&f.model, a.model)?;
    a.out = f.out.clone().into();
    a.force = true;
    a.report_dir = Some(f.report_dir.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_chassis(c: &steps::ChassisInput) -> anyhow::Result<cmd::chassis::Args> {
    let l = &c.log;
    let mut a: cmd::chassis::Args = defaults(&["-"])?;
    a.log = l.log.clone().into();
    a.input.map = path(&l.map);
    a.input.calibration = path(&l.calibration);
    a.model.model = model(&c.model, a.model.model)?;
    a.model.masses.no_minor_masses = c.minor_masses == Some(false);
    a.reference_cycles = c.reference_cycles;
    a.out = Some(l.out.clone().into());
    a.format = Format::Json;
    Ok(a)
}

fn args_compare_models(c: &steps::CompareModelsInput) -> anyhow::Result<cmd::compare_models::Args> {
    let mut a: cmd::compare_models::Args = defaults(&[])?;
    if let Some(n) = c.n {
        a.n = n as usize;
    }
    a.out = c.out.clone().into();
    a.format = Format::Json;
    Ok(a)
}

fn args_pile(p: &steps::PileInput) -> anyhow::Result<cmd::pile::Args> {
    let mut a: cmd::pile::Args = defaults(&[])?;
    a.params = path(&p.params);
    a.trajectory = path(&p.trajectory);
    a.out = p.out.clone().into();
    a.format = Format::Json;
    Ok(a)
}

/// Runs a step's command; its typed result.
fn dispatch(cli: &Cli) -> anyhow::Result<(u8, StepResult)> {
    let g = &cli.global;
    Ok(match &cli.command {
        Command::FitSensors(a) => {
            let f = cmd::fit_sensors::run(a, g)?;
            (f.exit, StepResult::FitSensors(Box::new(f.result)))
        }
        Command::Validate(a) => {
            let f = cmd::validate::run(a, g)?;
            let v = f.result.into_iter().next();
            let v = v.ok_or_else(|| anyhow::anyhow!("validate: a report step runs one log"))?;
            (f.exit, StepResult::Validate(Box::new(v)))
        }
        Command::FitMasses(a) => {
            let f = cmd::fit_masses::run(a, g)?;
            (f.exit, StepResult::FitMasses(f.result))
        }
        Command::ScaleTest(a) => {
            let f = cmd::scale_test::run(a, g)?;
            (f.exit, StepResult::ScaleTest(Box::new(f.result)))
        }
        Command::Payload(a) if a.dynamics.is_some() => {
            // The log of the run is set as `payload` sets it for each of its logs.
            let log = a.logs.first().cloned().unwrap_or_default();
            let f = cmd::payload_dynamics::run(&cmd::payload::Args { log, ..a.clone() }, g)?;
            (f.exit, StepResult::Lifts(Box::new(f.result)))
        }
        Command::FitDynamics(a) => {
            let f = cmd::fit_dynamics::run(a, g)?;
            (f.exit, StepResult::FitDynamics(Box::new(f.result)))
        }
        Command::Payload(a) => {
            let f = cmd::payload::run(a, g)?;
            let analysis = f.result.into_iter().next().ok_or_else(|| {
                anyhow::anyhow!("payload: a report step runs one log without --dynamics")
            })?;
            (f.exit, StepResult::Payload(Box::new(analysis)))
        }
        Command::CompareModels(a) => {
            let f = cmd::compare_models::run(a, g)?;
            (f.exit, StepResult::CompareModels(f.result))
        }
        Command::Pile(a) => {
            let f = cmd::pile::run(a, g)?;
            (f.exit, StepResult::Pile(f.result.map(Box::new)))
        }
        Command::Chassis(a) => {
            let f = cmd::chassis::run(a, g)?;
            (f.exit, StepResult::Chassis(Box::new(f.result)))
        }
        other => bail!("{other:?} is not a report step"),
    })
}

/// The working folder, restored when dropped.
struct InFolder(PathBuf);

impl InFolder {
    fn enter(dir: &Path) -> anyhow::Result<InFolder> {
        let before = std::env::current_dir().context("cannot read the working folder")?;
        std::env::set_current_dir(dir)
            .with_context(|| format!("cannot enter the report folder '{}'", dir.display()))?;
        Ok(InFolder(before))
    }
}

impl Drop for InFolder {
    fn drop(&mut self) {
        let _ = std::env::set_current_dir(&self.0);
    }
}

/// Runs one step in the report folder (its paths are relative to it, as on its
/// command line), stdout and stderr captured; an error is its stderr and exit 2.
fn run_step(input: &StepInput, report: &Path) -> StepRun {
    let (r, cap) = crate::console::capture(|| {
        let cli = command_of(input)?;
        let _here = InFolder::enter(report)?;
        dispatch(&cli)
    });
    let mut stderr = cap.stderr;
    let (exit_code, result) = match r {
        Ok((code, result)) => (i32::from(code), Some(result)),
        Err(e) => {
            stderr.push_str(&format!("loadercal: {e:#}\n"));
            (2, None)
        }
    };
    StepRun {
        exit_code,
        stdout: cap.stdout,
        stderr,
        result,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::Parser;

    #[test]
    fn each_typed_input_runs_what_its_command_line_parses_to() {
        let dir =
            std::env::temp_dir().join(format!("loadercal-report-plan-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = Campaign::load(Path::new("data/demo/campaign.toml")).unwrap();
        let steps = report::steps::plan(&c, &dir, None).unwrap();
        let mut runs = 0;
        for s in &steps {
            for r in &s.runs {
                let line = std::iter::once("loadercal".to_string()).chain(r.args.iter().cloned());
                let parsed = Cli::try_parse_from(line).unwrap();
                let typed = command_of(&r.input).unwrap();
                assert_eq!(
                    format!("{typed:?}"),
                    format!("{parsed:?}"),
                    "{} {}",
                    s.id,
                    r.key
                );
                runs += 1;
            }
        }
        // The demo: fit-sensors, 2 validate, fit-masses, 2 validate-corrected,
        // scale-test, fit-dynamics, 5 payload (lift and tilt cycles, push test, the
        // loading-cycle log, the dynamic loading log weighed in motion),
        // compare-models, pile, chassis (the loading-cycle log).
        assert_eq!(runs, 16);
        std::fs::remove_dir_all(&dir).ok();
    }
}
