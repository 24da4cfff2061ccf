//! `loadercal report CAMPAIGN.toml`: the whole field campaign in one command. Runs
//! every step the campaign names in this process (from the typed inputs
//! [`report::steps::plan`] builds; outputs inside the report folder; nothing under
//! calibrations/ changes) and writes index.html, one page per step and report.json.
//! Prints the summary's checks on stdout.

mod steps;

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::Context;

use crate::cli::Global;
use crate::output::{Format, print_stdout};
use crate::report::run::StepRun;
use crate::report::steps::StepInput;
use crate::report::{self, campaign::Campaign};
pub use steps::command_of;
use steps::dispatch;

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
            commands: <crate::cli::Cli as clap::CommandFactory>::command(),
        },
        &run_step,
    )?;
    match args.format {
        Format::Json => print_stdout(&report::stdout::json(&r))?,
        Format::Text => print_stdout(&report::stdout::text(&r))?,
    }
    if !g.quiet {
        crate::message!("loadercal: wrote {}", out.join("index.html").display());
        for line in report::stdout::not_run(&r, &out) {
            crate::message!("{line}");
        }
    }
    if let Some(line) = report::stdout::incomplete(&r) {
        anyhow::bail!(
            "{}: {line} (see {})",
            args.campaign.display(),
            out.join("index.html").display()
        );
    }
    if let Some(line) = report::stdout::checks_failed(&r)
        && !g.quiet
    {
        crate::message!("{line}");
    }
    Ok(ExitCode::from(r.totals.exit_status))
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
    use crate::cli::Cli;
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
