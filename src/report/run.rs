//! The steps of a campaign report: planned from the campaign (one run per log), then
//! run one after the other, each as a subprocess of this same binary with
//! `--format json --quiet` and its output folder inside the report folder, so a step's
//! numbers are exactly those the step prints itself. Subprocesses run in the report
//! folder; every path handed to them is relative to it, so the outputs hold relative
//! paths only.

use std::path::{Component, Path, PathBuf};
use std::process::Command;

use anyhow::{Context, bail};
use serde::Serialize;
use serde_json::Value as Json;

use super::campaign::{Campaign, Input, MachineChoice};

/// The file `fit-sensors` writes, relative to the report folder.
pub const CALIBRATION: &str = "calibration.toml";
/// The file `fit-masses` writes, relative to the report folder.
pub const CORRECTED: &str = "corrected-machine.toml";
/// The captured stdout of each run, relative to the report folder.
pub const JSON_DIR: &str = "json";

/// The steps in the order they run: (id, title).
pub const STEPS: [(&str, &str); 8] = [
    ("fit-sensors", "Sensor calibration (fit-sensors)"),
    ("validate", "Steady-state validation (validate)"),
    ("fit-masses", "Mass and CoG correction (fit-masses)"),
    (
        "validate-corrected",
        "Validation with the corrected machine (validate --machine)",
    ),
    ("scale-test", "Four-point scale test (scale-test)"),
    ("payload", "Payload, cycles and push test (payload)"),
    (
        "compare-models",
        "Analytical vs numerical model (compare-models)",
    ),
    ("pile", "Work-pile digging forces (pile)"),
];

/// What a run needs from an earlier step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Need {
    /// The calibration `fit-sensors` writes.
    Calibration,
    /// The machine `fit-masses` writes.
    Corrected,
}

/// What a payload run looks at, the tail of its label: continuous loading cycles
/// (checked by the cycles found) or a push test (by its horizontal-force peaks).
pub const CYCLES_RUN: &str = "continuous cycles";
pub const PUSH_RUN: &str = "push test";

/// One invocation of a step.
#[derive(Debug, Clone, Serialize)]
pub struct RunSpec {
    /// Unique within the step (a log stem, or the step id for single runs).
    pub key: String,
    /// What the run looks at, e.g. the log as written in the campaign.
    pub label: String,
    /// The arguments after the binary's name.
    pub args: Vec<String>,
    /// The run's output folder, relative to the report folder.
    pub out_dir: String,
    pub needs: Vec<Need>,
    /// A note on the choices the report made (e.g. which machine).
    pub note: Option<String>,
}

/// A step and its runs.
#[derive(Debug, Clone, Serialize)]
pub struct StepSpec {
    pub id: &'static str,
    pub title: &'static str,
    pub runs: Vec<RunSpec>,
}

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

/// A file-name-safe key from a log's stem.
fn key_of(written: &str, taken: &[String]) -> String {
    let stem = Path::new(written)
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut k: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.') {
                c
            } else {
                '-'
            }
        })
        .collect();
    if k.is_empty() || k.starts_with('.') {
        k = format!("log{k}");
    }
    let base = k.clone();
    let mut i = 2;
    while taken.contains(&k) {
        k = format!("{base}-{i}");
        i += 1;
    }
    k
}

/// Plans every step the campaign asks for. `report` is the report folder (existing).
pub fn plan(
    c: &Campaign,
    report: &Path,
    machine_override: Option<&Path>,
) -> anyhow::Result<Vec<StepSpec>> {
    let rel = |i: &Input| slash(&relative_to(&i.path, report));
    let raw = &c.raw;
    let campaign_machine: Option<String> = match machine_override {
        Some(m) => Some(slash(&relative_to(m, report))),
        None => c.machine.as_ref().map(rel),
    };
    let machine_args = |choice: MachineChoice| -> Vec<String> {
        match choice {
            MachineChoice::Corrected => vec!["--machine".into(), CORRECTED.into()],
            MachineChoice::Campaign => match &campaign_machine {
                Some(m) => vec!["--machine".into(), m.clone()],
                None => vec![],
            },
        }
    };
    let machine_note = |choice: MachineChoice| match choice {
        MachineChoice::Corrected => format!("machine: {CORRECTED} (from fit-masses)"),
        MachineChoice::Campaign => match &campaign_machine {
            Some(m) => format!("machine: {m}"),
            None => "machine: the bundled reference machine".into(),
        },
    };
    let has_fit_masses = raw.fit_masses.is_some();
    let default_estimate = if has_fit_masses {
        MachineChoice::Corrected
    } else {
        MachineChoice::Campaign
    };
    // The calibration the log steps use, and whether it comes from fit-sensors.
    let (cal_args, cal_need): (Vec<String>, Vec<Need>) = if raw.fit_sensors.is_some() {
        (
            vec!["--calibration".into(), CALIBRATION.into()],
            vec![Need::Calibration],
        )
    } else if let Some(cal) = &c.calibration {
        (vec!["--calibration".into(), rel(cal)], vec![])
    } else {
        (vec![], vec![])
    };
    let map_args = |written: &str| -> Vec<String> {
        match c.maps.get(written) {
            Some(m) => vec!["--map".into(), rel(m)],
            None => vec![],
        }
    };
    let tail = |out_flag: &str, out: &str| -> Vec<String> {
        vec![
            out_flag.into(),
            out.into(),
            "--format".into(),
            "json".into(),
            "--quiet".into(),
        ]
    };
    let opt = |flag: &str, v: Option<String>| -> Vec<String> {
        v.map(|v| vec![flag.to_string(), v]).unwrap_or_default()
    };
    let mut steps = Vec::new();
    let mut push = |id: &'static str, runs: Vec<RunSpec>| {
        let title = STEPS.iter().find(|s| s.0 == id).map(|s| s.1).unwrap_or(id);
        steps.push(StepSpec { id, title, runs });
    };

    if let Some(fs) = &raw.fit_sensors {
        let session = c.input(&fs.session);
        let mut args = vec!["fit-sensors".to_string(), rel(&session)];
        args.extend(map_args(&fs.session));
        args.extend(machine_args(MachineChoice::Campaign));
        args.extend(opt(
            "--pressure-spec",
            fs.pressure_spec.as_deref().map(|p| rel(&c.input(p))),
        ));
        args.extend(opt("--degree", fs.degree.map(|d| d.to_string())));
        args.extend(opt(
            "--tape-error-mm",
            fs.tape_error_mm.map(|d| d.to_string()),
        ));
        args.extend(opt("--sheet", fs.sheet.clone()));
        args.extend(["--out".into(), CALIBRATION.into(), "--force".into()]);
        args.extend(tail("--report-dir", "fit-sensors"));
        push(
            "fit-sensors",
            vec![RunSpec {
                key: "fit-sensors".into(),
                label: fs.session.clone(),
                args,
                out_dir: "fit-sensors".into(),
                needs: vec![],
                note: Some(format!(
                    "calibration written to {CALIBRATION} in this folder"
                )),
            }],
        );
    }

    let validate_runs = |step: &str, logs: &[String], choice: MachineChoice| {
        let mut runs = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for written in logs {
            let key = key_of(written, &keys);
            keys.push(key.clone());
            let out = format!("{step}/{key}");
            let mut args = vec!["validate".to_string(), rel(&c.input(written))];
            args.extend(map_args(written));
            args.extend(cal_args.clone());
            args.extend(machine_args(choice));
            args.extend(tail("--out", &out));
            let mut needs = cal_need.clone();
            if choice == MachineChoice::Corrected {
                needs.push(Need::Corrected);
            }
            runs.push(RunSpec {
                key,
                label: written.clone(),
                args,
                out_dir: out,
                needs,
                note: Some(machine_note(choice)),
            });
        }
        runs
    };
    if let Some(v) = &raw.validate {
        push(
            "validate",
            validate_runs("validate", &v.logs, MachineChoice::Campaign),
        );
    }
    if let Some(fm) = &raw.fit_masses {
        let logs = fm
            .logs
            .clone()
            .or_else(|| raw.validate.as_ref().map(|v| v.logs.clone()))
            .unwrap_or_default();
        let mut args = vec!["fit-masses".to_string()];
        args.extend(logs.iter().map(|l| rel(&c.input(l))));
        let maps: Vec<Option<&Input>> = logs.iter().map(|l| c.maps.get(l)).collect();
        if maps.iter().any(|m| m.is_some()) {
            if maps.iter().any(|m| *m != maps[0]) {
                bail!(
                    "{}: [fit_masses] takes one channel map for all its logs, but [maps] gives them different ones",
                    c.file.display()
                );
            }
            if let Some(m) = maps[0] {
                args.extend(["--map".into(), rel(m)]);
            }
        }
        args.extend(cal_args.clone());
        args.extend(machine_args(MachineChoice::Campaign));
        args.extend(opt("--params", fm.params.clone()));
        args.extend(opt("--model", fm.model.clone()));
        args.extend(opt(
            "--mass-tolerance",
            fm.mass_tolerance.map(|v| v.to_string()),
        ));
        args.extend(opt("--cog-box", fm.cog_box_m.map(|v| v.to_string())));
        args.extend(["--out".into(), CORRECTED.into(), "--force".into()]);
        args.extend(tail("--report-dir", "fit-masses"));
        push(
            "fit-masses",
            vec![RunSpec {
                key: "fit-masses".into(),
                label: logs.join(", "),
                args,
                out_dir: "fit-masses".into(),
                needs: cal_need.clone(),
                note: Some(format!(
                    "{}; corrected machine written to {CORRECTED} in this folder",
                    machine_note(MachineChoice::Campaign)
                )),
            }],
        );
        if let Some(v) = &raw.validate
            && v.again_with_corrected.unwrap_or(true)
        {
            push(
                "validate-corrected",
                validate_runs("validate-corrected", &v.logs, MachineChoice::Corrected),
            );
        }
    }
    if let Some(st) = &raw.scale_test {
        let choice = st.machine.unwrap_or(default_estimate);
        let mut args = vec!["scale-test".to_string(), rel(&c.input(&st.table))];
        args.extend(cal_args.clone());
        args.extend(machine_args(choice));
        args.extend(opt("--model", st.model.clone()));
        if st.minor_masses == Some(false) {
            args.push("--no-minor-masses".into());
        }
        args.extend(opt("--scale-accuracy", st.scale_accuracy.clone()));
        args.extend(tail("--out", "scale-test"));
        let mut needs = cal_need.clone();
        if choice == MachineChoice::Corrected {
            needs.push(Need::Corrected);
        }
        push(
            "scale-test",
            vec![RunSpec {
                key: "scale-test".into(),
                label: st.table.clone(),
                args,
                out_dir: "scale-test".into(),
                needs,
                note: Some(machine_note(choice)),
            }],
        );
    }
    if let Some(p) = &raw.payload {
        let choice = p.machine.unwrap_or(default_estimate);
        let mut runs = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        let logs: Vec<(&String, &str)> = p
            .cycles
            .iter()
            .map(|l| (l, CYCLES_RUN))
            .chain(p.push.iter().map(|l| (l, PUSH_RUN)))
            .collect();
        for (written, what) in logs {
            let key = key_of(written, &keys);
            keys.push(key.clone());
            let out = format!("payload/{key}");
            let mut args = vec!["payload".to_string(), rel(&c.input(written))];
            args.extend(map_args(written));
            args.extend(cal_args.clone());
            args.extend(machine_args(choice));
            args.extend(opt("--model", p.model.clone()));
            if p.minor_masses == Some(false) {
                args.push("--no-minor-masses".into());
            }
            args.extend(tail("--out", &out));
            let mut needs = cal_need.clone();
            if choice == MachineChoice::Corrected {
                needs.push(Need::Corrected);
            }
            runs.push(RunSpec {
                key,
                label: format!("{written} ({what})"),
                args,
                out_dir: out,
                needs,
                note: Some(machine_note(choice)),
            });
        }
        push("payload", runs);
    }
    if let Some(cm) = &raw.compare_models {
        let choice = cm.machine.unwrap_or(MachineChoice::Campaign);
        let mut args = vec!["compare-models".to_string()];
        args.extend(machine_args(choice));
        args.extend(opt("--n", cm.n.map(|n| n.to_string())));
        args.extend(tail("--out", "compare-models"));
        push(
            "compare-models",
            vec![RunSpec {
                key: "compare-models".into(),
                label: "model grid".into(),
                args,
                out_dir: "compare-models".into(),
                needs: if choice == MachineChoice::Corrected {
                    vec![Need::Corrected]
                } else {
                    vec![]
                },
                note: Some(machine_note(choice)),
            }],
        );
    }
    if let Some(pl) = &raw.pile {
        let choice = pl.machine.unwrap_or(MachineChoice::Campaign);
        let mut args = vec!["pile".to_string()];
        args.extend(machine_args(choice));
        args.extend(opt(
            "--params",
            pl.params.as_deref().map(|p| rel(&c.input(p))),
        ));
        args.extend(opt(
            "--trajectory",
            pl.trajectory.as_deref().map(|p| rel(&c.input(p))),
        ));
        args.extend(tail("--out", "pile"));
        push(
            "pile",
            vec![RunSpec {
                key: "pile".into(),
                label: pl
                    .params
                    .clone()
                    .unwrap_or_else(|| "bundled pile parameters".into()),
                args,
                out_dir: "pile".into(),
                needs: if choice == MachineChoice::Corrected {
                    vec![Need::Corrected]
                } else {
                    vec![]
                },
                note: Some(machine_note(choice)),
            }],
        );
    }
    Ok(steps)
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

/// Runs one planned run with `exe` in `report`. `have` says which needs are met.
pub fn run_one(
    exe: &Path,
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
        });
    }
    let out = Command::new(exe)
        .args(&spec.args)
        .current_dir(report)
        .output()
        .with_context(|| format!("cannot run '{}' for the step {step}", exe.display()))?;
    let code = out.status.code();
    let status = match code {
        Some(0) => RunStatus::Ok,
        Some(1) => RunStatus::CheckFailed,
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
    let mut stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    if code.is_none() {
        stderr.push_str("\n(the step was killed by a signal)\n");
    }
    Ok(RunOutcome {
        spec: spec.clone(),
        status,
        exit_code: code,
        skipped_because: None,
        json_file,
        files: files_under(report, &spec.out_dir),
        stderr,
        json,
    })
}

/// Why a run cannot start, given which earlier files exist.
pub fn missing_need(spec: &RunSpec, calibration_ok: bool, corrected_ok: bool) -> Option<String> {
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

    #[test]
    fn keys_are_file_safe_and_unique() {
        let taken = vec!["lift".to_string()];
        assert_eq!(key_of("a/lift.csv", &taken), "lift-2");
        assert_eq!(key_of("run 3#.xlsx", &[]), "run-3-");
    }
}
