//! The steps of a campaign report: planned from the campaign (one run per log) into
//! typed inputs ([`StepInput`]), then run one after the other in this process by the
//! runner the caller hands over (the `report` command runs each step's stage with its
//! output folder inside the report folder, stdout and stderr captured), so a step's
//! numbers are exactly those the step prints itself. Every path in an input is
//! relative to the report folder, the folder a step runs in, so the outputs hold
//! relative paths only. Each input also renders as the equivalent command line
//! ([`StepInput::command_line`]), shown on the pages.

use std::path::{Component, Path, PathBuf};

use anyhow::bail;
use serde::Serialize;
use serde_json::Value as Json;

use crate::analysis::compare::Difference;
use crate::analysis::pile;
use crate::analysis::scale::ScaleResult;
use crate::analysis::validate::Validation;
use crate::analysis::weighing::Analysis;
use crate::calibrate::Calibration;
use crate::calibrate::masses::ResidualStats;

use super::campaign::{Campaign, Input, MachineChoice};

/// The file `fit-sensors` writes, relative to the report folder.
pub const CALIBRATION: &str = "calibration.toml";
/// The file `fit-masses` writes, relative to the report folder.
pub const CORRECTED: &str = "corrected-machine.toml";
/// The captured stdout of each run, relative to the report folder.
pub const JSON_DIR: &str = "json";

/// The steps in the order they run: (id, title).
pub const STEPS: [(&str, &str); 9] = [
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
    ("chassis", "Chassis pin loads over a log (chassis)"),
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

/// What a `fit-sensors` run is given (paths relative to the report folder).
#[derive(Debug, Clone, PartialEq)]
pub struct FitSensorsInput {
    pub session: String,
    pub map: Option<String>,
    pub machine: Option<String>,
    pub pressure_spec: Option<String>,
    pub degree: Option<u32>,
    pub tape_error_mm: Option<f64>,
    pub sheet: Option<String>,
    /// The calibration written (replacing one there).
    pub out: String,
    pub report_dir: String,
}

/// What a `validate` or `payload` run over one log is given.
#[derive(Debug, Clone, PartialEq)]
pub struct LogInput {
    pub log: String,
    pub map: Option<String>,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    /// The output folder.
    pub out: String,
}

/// What a `fit-masses` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct FitMassesInput {
    pub logs: Vec<String>,
    pub map: Option<String>,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    /// `--params`, as the campaign writes it (comma-separated).
    pub params: Option<String>,
    pub model: Option<String>,
    pub mass_tolerance: Option<f64>,
    pub cog_box_m: Option<f64>,
    /// The corrected machine written (replacing one there).
    pub out: String,
    pub report_dir: String,
}

/// What a `scale-test` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleTestInput {
    pub table: String,
    pub calibration: Option<String>,
    pub machine: Option<String>,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
    pub scale_accuracy: Option<String>,
    pub out: String,
}

/// What a `payload` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct PayloadInput {
    pub log: LogInput,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
}

/// What a `chassis` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct ChassisInput {
    pub log: LogInput,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default (None) with them.
    pub minor_masses: Option<bool>,
    pub reference_cycles: Option<f64>,
}

/// What a `compare-models` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareModelsInput {
    pub machine: Option<String>,
    pub n: Option<u32>,
    pub out: String,
}

/// What a `pile` run is given.
#[derive(Debug, Clone, PartialEq)]
pub struct PileInput {
    pub machine: Option<String>,
    pub params: Option<String>,
    pub trajectory: Option<String>,
    pub out: String,
}

/// A run's typed input: built from the campaign by [`plan`]; every run writes JSON
/// to its (captured) stdout and prints warnings only.
#[derive(Debug, Clone, PartialEq)]
pub enum StepInput {
    FitSensors(FitSensorsInput),
    Validate(LogInput),
    FitMasses(FitMassesInput),
    ScaleTest(ScaleTestInput),
    Payload(PayloadInput),
    CompareModels(CompareModelsInput),
    Pile(PileInput),
    Chassis(ChassisInput),
}

/// `[flag, value]` when there is a value.
fn opt(flag: &str, v: Option<String>) -> Vec<String> {
    v.map(|v| vec![flag.to_string(), v]).unwrap_or_default()
}

/// `--out DIR --format json --quiet` (or `--report-dir DIR ...`).
fn tail(out_flag: &str, out: &str) -> Vec<String> {
    [out_flag, out, "--format", "json", "--quiet"]
        .map(String::from)
        .to_vec()
}

impl StepInput {
    /// The equivalent command line, after the binary's name, run in the report
    /// folder (shown on the pages; the report itself runs the stage in-process).
    pub fn command_line(&self) -> Vec<String> {
        let machine = |m: &Option<String>| opt("--machine", m.clone());
        match self {
            StepInput::FitSensors(f) => {
                let mut a = vec!["fit-sensors".to_string(), f.session.clone()];
                a.extend(opt("--map", f.map.clone()));
                a.extend(machine(&f.machine));
                a.extend(opt("--pressure-spec", f.pressure_spec.clone()));
                a.extend(opt("--degree", f.degree.map(|d| d.to_string())));
                a.extend(opt(
                    "--tape-error-mm",
                    f.tape_error_mm.map(|d| d.to_string()),
                ));
                a.extend(opt("--sheet", f.sheet.clone()));
                a.extend(["--out".into(), f.out.clone(), "--force".into()]);
                a.extend(tail("--report-dir", &f.report_dir));
                a
            }
            StepInput::Validate(v) => {
                let mut a = vec!["validate".to_string(), v.log.clone()];
                a.extend(opt("--map", v.map.clone()));
                a.extend(opt("--calibration", v.calibration.clone()));
                a.extend(machine(&v.machine));
                a.extend(tail("--out", &v.out));
                a
            }
            StepInput::FitMasses(f) => {
                let mut a = vec!["fit-masses".to_string()];
                a.extend(f.logs.iter().cloned());
                a.extend(opt("--map", f.map.clone()));
                a.extend(opt("--calibration", f.calibration.clone()));
                a.extend(machine(&f.machine));
                a.extend(opt("--params", f.params.clone()));
                a.extend(opt("--model", f.model.clone()));
                a.extend(opt(
                    "--mass-tolerance",
                    f.mass_tolerance.map(|v| v.to_string()),
                ));
                a.extend(opt("--cog-box", f.cog_box_m.map(|v| v.to_string())));
                a.extend(["--out".into(), f.out.clone(), "--force".into()]);
                a.extend(tail("--report-dir", &f.report_dir));
                a
            }
            StepInput::ScaleTest(st) => {
                let mut a = vec!["scale-test".to_string(), st.table.clone()];
                a.extend(opt("--calibration", st.calibration.clone()));
                a.extend(machine(&st.machine));
                a.extend(opt("--model", st.model.clone()));
                if st.minor_masses == Some(false) {
                    a.push("--no-minor-masses".into());
                }
                a.extend(opt("--scale-accuracy", st.scale_accuracy.clone()));
                a.extend(tail("--out", &st.out));
                a
            }
            StepInput::Payload(p) => {
                let l = &p.log;
                let mut a = vec!["payload".to_string(), l.log.clone()];
                a.extend(opt("--map", l.map.clone()));
                a.extend(opt("--calibration", l.calibration.clone()));
                a.extend(machine(&l.machine));
                a.extend(opt("--model", p.model.clone()));
                if p.minor_masses == Some(false) {
                    a.push("--no-minor-masses".into());
                }
                a.extend(tail("--out", &l.out));
                a
            }
            StepInput::CompareModels(c) => {
                let mut a = vec!["compare-models".to_string()];
                a.extend(machine(&c.machine));
                a.extend(opt("--n", c.n.map(|n| n.to_string())));
                a.extend(tail("--out", &c.out));
                a
            }
            StepInput::Chassis(c) => {
                let l = &c.log;
                let mut a = vec!["chassis".to_string(), l.log.clone()];
                a.extend(opt("--map", l.map.clone()));
                a.extend(opt("--calibration", l.calibration.clone()));
                a.extend(machine(&l.machine));
                a.extend(opt("--model", c.model.clone()));
                if c.minor_masses == Some(false) {
                    a.push("--no-minor-masses".into());
                }
                a.extend(opt(
                    "--reference-cycles",
                    c.reference_cycles.map(|v| v.to_string()),
                ));
                a.extend(tail("--out", &l.out));
                a
            }
            StepInput::Pile(p) => {
                let mut a = vec!["pile".to_string()];
                a.extend(machine(&p.machine));
                a.extend(opt("--params", p.params.clone()));
                a.extend(opt("--trajectory", p.trajectory.clone()));
                a.extend(tail("--out", &p.out));
                a
            }
        }
    }
}

/// A finished run's typed result: what the stage returned (the JSON it printed is
/// built from it).
#[derive(Debug, Clone)]
pub enum StepResult {
    FitSensors(Box<Calibration>),
    Validate(Box<Validation>),
    /// The residuals after the correction.
    FitMasses(ResidualStats),
    ScaleTest(Box<ScaleResult>),
    Payload(Box<Analysis>),
    CompareModels(Vec<Difference>),
    Pile(Option<Box<pile::Summary>>),
    Chassis(Box<crate::analysis::chassis::Summary>),
}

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

/// One invocation of a step.
#[derive(Debug, Clone, Serialize)]
pub struct RunSpec {
    /// Unique within the step (a log stem, or the step id for single runs).
    pub key: String,
    /// What the run looks at, e.g. the log as written in the campaign.
    pub label: String,
    /// The typed input.
    #[serde(skip)]
    pub input: StepInput,
    /// The equivalent command line after the binary's name ([`StepInput::command_line`]).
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

/// A run of a planned step.
fn spec(
    key: &str,
    label: String,
    input: StepInput,
    out_dir: &str,
    needs: Vec<Need>,
    note: String,
) -> RunSpec {
    RunSpec {
        key: key.into(),
        label,
        args: input.command_line(),
        input,
        out_dir: out_dir.into(),
        needs,
        note: Some(note),
    }
}

/// `needs` plus the corrected machine when `choice` asks for it.
fn with_machine_need(mut needs: Vec<Need>, choice: MachineChoice) -> Vec<Need> {
    if choice == MachineChoice::Corrected {
        needs.push(Need::Corrected);
    }
    needs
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
    let machine_of = |choice: MachineChoice| -> Option<String> {
        match choice {
            MachineChoice::Corrected => Some(CORRECTED.into()),
            MachineChoice::Campaign => campaign_machine.clone(),
        }
    };
    let machine_note = |choice: MachineChoice| match choice {
        MachineChoice::Corrected => format!("machine: {CORRECTED} (from fit-masses)"),
        MachineChoice::Campaign => match &campaign_machine {
            Some(m) => format!("machine: {m}"),
            None => "machine: the bundled reference machine".into(),
        },
    };
    let default_estimate = if raw.fit_masses.is_some() {
        MachineChoice::Corrected
    } else {
        MachineChoice::Campaign
    };
    // The calibration the log steps use, and whether it comes from fit-sensors.
    let (calibration, cal_need): (Option<String>, Vec<Need>) = if raw.fit_sensors.is_some() {
        (Some(CALIBRATION.into()), vec![Need::Calibration])
    } else {
        (c.calibration.as_ref().map(rel), vec![])
    };
    let map_of = |written: &str| c.maps.get(written).map(rel);
    let log_input = |written: &str, choice: MachineChoice, out: &str| LogInput {
        log: rel(&c.input(written)),
        map: map_of(written),
        calibration: calibration.clone(),
        machine: machine_of(choice),
        out: out.into(),
    };
    let mut steps = Vec::new();
    let mut push = |id: &'static str, runs: Vec<RunSpec>| {
        let title = STEPS.iter().find(|s| s.0 == id).map(|s| s.1).unwrap_or(id);
        steps.push(StepSpec { id, title, runs });
    };

    if let Some(fs) = &raw.fit_sensors {
        let input = StepInput::FitSensors(FitSensorsInput {
            session: rel(&c.input(&fs.session)),
            map: map_of(&fs.session),
            machine: machine_of(MachineChoice::Campaign),
            pressure_spec: fs.pressure_spec.as_deref().map(|p| rel(&c.input(p))),
            degree: fs.degree,
            tape_error_mm: fs.tape_error_mm,
            sheet: fs.sheet.clone(),
            out: CALIBRATION.into(),
            report_dir: "fit-sensors".into(),
        });
        let note = format!("calibration written to {CALIBRATION} in this folder");
        let run = spec(
            "fit-sensors",
            fs.session.clone(),
            input,
            "fit-sensors",
            vec![],
            note,
        );
        push("fit-sensors", vec![run]);
    }

    let validate_runs = |step: &str, logs: &[String], choice: MachineChoice| {
        let mut runs = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for written in logs {
            let key = key_of(written, &keys);
            keys.push(key.clone());
            let out = format!("{step}/{key}");
            let input = StepInput::Validate(log_input(written, choice, &out));
            let needs = with_machine_need(cal_need.clone(), choice);
            runs.push(spec(
                &key,
                written.clone(),
                input,
                &out,
                needs,
                machine_note(choice),
            ));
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
        let maps: Vec<Option<&Input>> = logs.iter().map(|l| c.maps.get(l)).collect();
        if maps.iter().any(|m| *m != maps[0]) {
            bail!(
                "{}: [fit_masses] takes one channel map for all its logs, but [maps] gives them different ones",
                c.file.display()
            );
        }
        let input = StepInput::FitMasses(FitMassesInput {
            logs: logs.iter().map(|l| rel(&c.input(l))).collect(),
            map: maps.first().copied().flatten().map(rel),
            calibration: calibration.clone(),
            machine: machine_of(MachineChoice::Campaign),
            params: fm.params.clone(),
            model: fm.model.clone(),
            mass_tolerance: fm.mass_tolerance,
            cog_box_m: fm.cog_box_m,
            out: CORRECTED.into(),
            report_dir: "fit-masses".into(),
        });
        let note = format!(
            "{}; corrected machine written to {CORRECTED} in this folder",
            machine_note(MachineChoice::Campaign)
        );
        let run = spec(
            "fit-masses",
            logs.join(", "),
            input,
            "fit-masses",
            cal_need.clone(),
            note,
        );
        push("fit-masses", vec![run]);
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
        let input = StepInput::ScaleTest(ScaleTestInput {
            table: rel(&c.input(&st.table)),
            calibration: calibration.clone(),
            machine: machine_of(choice),
            model: st.model.clone(),
            minor_masses: st.minor_masses,
            scale_accuracy: st.scale_accuracy.clone(),
            out: "scale-test".into(),
        });
        let needs = with_machine_need(cal_need.clone(), choice);
        let run = spec(
            "scale-test",
            st.table.clone(),
            input,
            "scale-test",
            needs,
            machine_note(choice),
        );
        push("scale-test", vec![run]);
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
            let input = StepInput::Payload(PayloadInput {
                log: log_input(written, choice, &out),
                model: p.model.clone(),
                minor_masses: p.minor_masses,
            });
            let needs = with_machine_need(cal_need.clone(), choice);
            let label = format!("{written} ({what})");
            runs.push(spec(&key, label, input, &out, needs, machine_note(choice)));
        }
        push("payload", runs);
    }
    if let Some(cm) = &raw.compare_models {
        let choice = cm.machine.unwrap_or(MachineChoice::Campaign);
        let input = StepInput::CompareModels(CompareModelsInput {
            machine: machine_of(choice),
            n: cm.n,
            out: "compare-models".into(),
        });
        let needs = with_machine_need(vec![], choice);
        let label = "model grid".to_string();
        let run = spec(
            "compare-models",
            label,
            input,
            "compare-models",
            needs,
            machine_note(choice),
        );
        push("compare-models", vec![run]);
    }
    if let Some(pl) = &raw.pile {
        let choice = pl.machine.unwrap_or(MachineChoice::Campaign);
        let input = StepInput::Pile(PileInput {
            machine: machine_of(choice),
            params: pl.params.as_deref().map(|p| rel(&c.input(p))),
            trajectory: pl.trajectory.as_deref().map(|p| rel(&c.input(p))),
            out: "pile".into(),
        });
        let label = pl
            .params
            .clone()
            .unwrap_or_else(|| "bundled pile parameters".into());
        let needs = with_machine_need(vec![], choice);
        let run = spec("pile", label, input, "pile", needs, machine_note(choice));
        push("pile", vec![run]);
    }
    if let Some(ch) = &raw.chassis {
        let choice = ch.machine.unwrap_or(default_estimate);
        let mut runs = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for written in &ch.logs {
            let key = key_of(written, &keys);
            keys.push(key.clone());
            let out = format!("chassis/{key}");
            let input = StepInput::Chassis(ChassisInput {
                log: log_input(written, choice, &out),
                model: ch.model.clone(),
                minor_masses: ch.minor_masses,
                reference_cycles: ch.reference_cycles,
            });
            let needs = with_machine_need(cal_need.clone(), choice);
            runs.push(spec(
                &key,
                written.clone(),
                input,
                &out,
                needs,
                machine_note(choice),
            ));
        }
        push("chassis", runs);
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
