//! Running the planned steps ([`super::steps`]): one after the other in this
//! process by the runner the caller hands over (the `report` command runs each
//! step's stage with its output folder inside the report folder, stdout and stderr
//! captured), so a step's numbers are exactly those the step prints itself; each
//! run's outcome (status, captured JSON, files written, typed result). Paths are
//! relative to the report folder, with forward slashes.

use std::path::{Component, Path, PathBuf};

use serde::Serialize;
use serde_json::Value as Json;

use super::steps::dynamics::DYNAMICS;
pub use super::steps::{CALIBRATION, CORRECTED, Need, RunSpec, StepInput, StepResult};

/// The captured stdout of each run, relative to the report folder.
pub const JSON_DIR: &str = "json";

/// What running one input gave: the exit status (0 ok, 1 a check failed, 2 an
/// error), the captured stdout and stderr, and the typed result when it ran.
#[derive(Debug, Clone)]
pub struct StepRun {
    pub exit_code: i32,
    pub stdout: Vec<u8>,
    pub stderr: String,
    pub result: Option<StepResult>,
}

/// Runs one input in the report folder (the `report` command supplies it).
pub type Runner<'a> = dyn Fn(&StepInput, &Path) -> StepRun + 'a;

/// How a run ended.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum RunStatus {
    /// Exit status 0.
    Ok,
    /// Exit status 1: the step ran, but its own check failed.
    CheckFailed,
    /// Exit status 2 (or killed): an error; stderr says why.
    Failed,
    /// Not run: an earlier step it needs did not produce its file.
    Skipped,
}

/// A finished run.
#[derive(Debug, Clone, Serialize)]
pub struct RunOutcome {
    #[serde(flatten)]
    pub spec: RunSpec,
    pub status: RunStatus,
    pub exit_code: Option<i32>,
    /// Why it was skipped.
    pub skipped_because: Option<String>,
    /// The captured stdout, verbatim, relative to the report folder.
    pub json_file: Option<String>,
    /// Its output files (relative to the report folder, sorted).
    pub files: Vec<String>,
    /// Messages and warnings the step printed.
    pub stderr: String,
    /// Its stdout parsed (null when it printed no JSON).
    pub json: Json,
    /// The typed result (none when it did not run or failed).
    #[serde(skip)]
    pub result: Option<StepResult>,
}

impl RunOutcome {
    pub fn ran(&self) -> bool {
        matches!(self.status, RunStatus::Ok | RunStatus::CheckFailed)
    }
}

/// A finished step.
#[derive(Debug, Clone, Serialize)]
pub struct StepOutcome {
    pub step: &'static str,
    pub title: &'static str,
    pub page: String,
    pub runs: Vec<RunOutcome>,
}

/// `path` relative to `base` (both absolute and free of `..` after canonicalising what
/// exists); falls back to the absolute path when they share no root.
pub fn relative_to(path: &Path, base: &Path) -> PathBuf {
    let abs = |p: &Path| {
        p.canonicalize()
            .or_else(|_| std::path::absolute(p))
            .unwrap_or_else(|_| p.to_path_buf())
    };
    let (p, b) = (abs(path), abs(base));
    let pc: Vec<Component> = p.components().collect();
    let bc: Vec<Component> = b.components().collect();
    let common = pc.iter().zip(&bc).take_while(|(a, b)| a == b).count();
    if common == 0 {
        return p;
    }
    let mut r = PathBuf::new();
    for _ in common..bc.len() {
        r.push("..");
    }
    for c in &pc[common..] {
        r.push(c);
    }
    if r.as_os_str().is_empty() {
        r.push(".");
    }
    r
}

/// A string with forward slashes (the pages' and the JSON's form).
pub fn slash(p: &Path) -> String {
    p.to_string_lossy().replace('\\', "/")
}

/// Every file under `dir` (relative to `report`, sorted), or none.
fn files_under(report: &Path, dir: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![report.join(dir)];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if !e.file_name().to_string_lossy().starts_with('.') {
                out.push(slash(&relative_to(&p, report)));
            }
        }
    }
    out.sort();
    out
}

/// Runs one planned run with `runner` in `report`; `missing` says why it cannot.
pub fn run_one(
    runner: &Runner,
    report: &Path,
    step: &str,
    spec: &RunSpec,
    missing: Option<String>,
) -> anyhow::Result<RunOutcome> {
    if let Some(why) = missing {
        return Ok(RunOutcome {
            spec: spec.clone(),
            status: RunStatus::Skipped,
            exit_code: None,
            skipped_because: Some(why),
            json_file: None,
            files: vec![],
            stderr: String::new(),
            json: Json::Null,
            result: None,
        });
    }
    let out = runner(&spec.input, report);
    let status = match out.exit_code {
        0 => RunStatus::Ok,
        1 => RunStatus::CheckFailed,
        _ => RunStatus::Failed,
    };
    let json: Json = serde_json::from_slice(&out.stdout).unwrap_or(Json::Null);
    let json_file = if out.stdout.is_empty() {
        None
    } else {
        let name = if spec.key == step {
            format!("{JSON_DIR}/{step}.json")
        } else {
            format!("{JSON_DIR}/{step}--{}.json", spec.key)
        };
        crate::output::write_atomic(&report.join(&name), &out.stdout)?;
        Some(name)
    };
    Ok(RunOutcome {
        spec: spec.clone(),
        status,
        exit_code: Some(out.exit_code),
        skipped_because: None,
        json_file,
        files: files_under(report, &spec.out_dir),
        stderr: out.stderr,
        json,
        result: out.result,
    })
}

/// Why a run cannot start, given which earlier files exist (calibration, corrected
/// machine, dynamics).
pub fn missing_need(spec: &RunSpec, have: [bool; 3]) -> Option<String> {
    let [calibration_ok, corrected_ok, dynamics_ok] = have;
    for n in &spec.needs {
        match n {
            Need::Calibration if !calibration_ok => {
                return Some(format!(
                    "needs {CALIBRATION}, which fit-sensors did not write (see its page)"
                ));
            }
            Need::Corrected if !corrected_ok => {
                return Some(format!(
                    "needs {CORRECTED}, which fit-masses did not write (see its page)"
                ));
            }
            Need::Dynamics if !dynamics_ok => {
                return Some(format!(
                    "needs {DYNAMICS}, which fit-dynamics did not write (see its page)"
                ));
            }
            _ => {}
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn relative_paths_climb_to_the_common_folder() {
        let r = relative_to(Path::new("/a/b/data/x.csv"), Path::new("/a/b/reports/demo"));
        assert_eq!(r, Path::new("../../data/x.csv"));
        let r = relative_to(
            Path::new("/a/b/reports/demo/c.toml"),
            Path::new("/a/b/reports/demo"),
        );
        assert_eq!(r, Path::new("c.toml"));
    }
}
