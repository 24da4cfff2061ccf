//! The steps of a campaign report, one module per step: each holds its typed input,
//! its planning from the campaign (one run per log) and its command line, and the
//! summary's checks on its typed result. [`plan`] runs the planners in the order the
//! steps run ([`PLANNERS`]); adding a step is adding a module, its line there, and
//! its variants of [`StepInput`] and [`StepResult`]. Every path in an input is
//! relative to the report folder, the folder a step runs in, so the outputs hold
//! relative paths only. Each input also renders as the equivalent command line
//! ([`StepInput::command_line`]), shown on the pages.

pub mod chassis;
pub mod compare_models;
pub mod dynamics;
pub mod fit_masses;
pub mod fit_sensors;
pub mod payload;
pub mod pile;
pub mod scale_test;
pub mod validate;

use std::path::Path;

use serde::Serialize;

use crate::analysis::compare::Difference;
use crate::analysis::pile as pile_stage;
use crate::analysis::scale::ScaleResult;
use crate::analysis::validate::Validation;
use crate::analysis::weighing::Analysis;
use crate::calibrate::Calibration;
use crate::calibrate::masses::ResidualStats;

use super::campaign::{Campaign, Input, MachineChoice};
use super::run::{relative_to, slash};

pub use chassis::ChassisInput;
pub use compare_models::CompareModelsInput;
pub use fit_masses::{CORRECTED, FitMassesInput};
pub use fit_sensors::{CALIBRATION, FitSensorsInput};
pub use payload::{CYCLES_RUN, PUSH_RUN, PayloadInput};
pub use pile::PileInput;
pub use scale_test::ScaleTestInput;
pub use validate::LogInput;

/// What a run needs from an earlier step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Need {
    /// The calibration `fit-sensors` writes.
    Calibration,
    /// The machine `fit-masses` writes.
    Corrected,
    /// The dynamics file `fit-dynamics` writes.
    Dynamics,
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
    FitDynamics(dynamics::FitDynamicsInput),
}

impl StepInput {
    /// The equivalent command line, after the binary's name, run in the report
    /// folder (shown on the pages; the report itself runs the stage in-process).
    pub fn command_line(&self) -> Vec<String> {
        match self {
            StepInput::FitSensors(f) => f.command_line(),
            StepInput::Validate(v) => v.command_line("validate"),
            StepInput::FitMasses(f) => f.command_line(),
            StepInput::ScaleTest(s) => s.command_line(),
            StepInput::Payload(p) => p.command_line(),
            StepInput::CompareModels(c) => c.command_line(),
            StepInput::Pile(p) => p.command_line(),
            StepInput::Chassis(c) => c.command_line(),
            StepInput::FitDynamics(f) => f.command_line(),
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
    Pile(Option<Box<pile_stage::Summary>>),
    Chassis(Box<crate::analysis::chassis::Summary>),
    FitDynamics(Box<crate::calibrate::dynamics_report::FitReport>),
    /// A payload run with `--dynamics`: the lifts weighed in motion.
    Lifts(Box<crate::analysis::lifts::Weighed>),
}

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

/// `[flag, value]` when there is a value.
pub(crate) fn opt(flag: &str, v: Option<String>) -> Vec<String> {
    v.map(|v| vec![flag.to_string(), v]).unwrap_or_default()
}

/// `--out DIR --format json --quiet` (or `--report-dir DIR ...`).
pub(crate) fn tail(out_flag: &str, out: &str) -> Vec<String> {
    [out_flag, out, "--format", "json", "--quiet"]
        .map(String::from)
        .to_vec()
}

/// `--no-minor-masses` when the campaign turns them off (default: with them).
pub(crate) fn minor_masses_flag(minor_masses: Option<bool>) -> Vec<String> {
    if minor_masses == Some(false) {
        vec!["--no-minor-masses".into()]
    } else {
        vec![]
    }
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

/// What every step's planner reads: the campaign, and the choices shared by the
/// steps (which machine, which calibration), with paths relative to the report
/// folder.
pub struct Planner<'a> {
    pub campaign: &'a Campaign,
    report: &'a Path,
    /// The campaign's machine (or `--machine`), relative to the report folder.
    campaign_machine: Option<String>,
    /// The calibration the log steps use, and whether it comes from fit-sensors.
    calibration: Option<String>,
    cal_need: Vec<Need>,
    /// The machine of the estimating steps by default: the corrected one when
    /// fit-masses runs.
    pub default_estimate: MachineChoice,
}

impl<'a> Planner<'a> {
    fn new(c: &'a Campaign, report: &'a Path, machine_override: Option<&Path>) -> Planner<'a> {
        let rel = |i: &Input| slash(&relative_to(&i.path, report));
        let campaign_machine = match machine_override {
            Some(m) => Some(slash(&relative_to(m, report))),
            None => c.machine.as_ref().map(rel),
        };
        let default_estimate = if c.raw.fit_masses.is_some() {
            MachineChoice::Corrected
        } else {
            MachineChoice::Campaign
        };
        let (calibration, cal_need) = if c.raw.fit_sensors.is_some() {
            (Some(CALIBRATION.into()), vec![Need::Calibration])
        } else {
            (c.calibration.as_ref().map(rel), vec![])
        };
        Planner {
            campaign: c,
            report,
            campaign_machine,
            calibration,
            cal_need,
            default_estimate,
        }
    }

    /// An input file relative to the report folder.
    pub fn rel(&self, i: &Input) -> String {
        slash(&relative_to(&i.path, self.report))
    }

    /// A file as written in the campaign, relative to the report folder.
    pub fn input(&self, written: &str) -> String {
        self.rel(&self.campaign.input(written))
    }

    /// The channel map `[maps]` gives a log, if any.
    pub fn map_of(&self, written: &str) -> Option<String> {
        self.campaign.maps.get(written).map(|m| self.rel(m))
    }

    /// The calibration the log steps use.
    pub fn calibration(&self) -> Option<String> {
        self.calibration.clone()
    }

    /// The machine file a choice names (None: the bundled reference machine).
    pub fn machine_of(&self, choice: MachineChoice) -> Option<String> {
        match choice {
            MachineChoice::Corrected => Some(CORRECTED.into()),
            MachineChoice::Campaign => self.campaign_machine.clone(),
        }
    }

    /// The run's note on the machine it uses.
    pub fn machine_note(&self, choice: MachineChoice) -> String {
        match choice {
            MachineChoice::Corrected => format!("machine: {CORRECTED} (from fit-masses)"),
            MachineChoice::Campaign => match &self.campaign_machine {
                Some(m) => format!("machine: {m}"),
                None => "machine: the bundled reference machine".into(),
            },
        }
    }

    /// What a run needs: the calibration when fit-sensors writes it (`with_calibration`),
    /// and the corrected machine when `choice` asks for it.
    pub fn needs(&self, with_calibration: bool, choice: MachineChoice) -> Vec<Need> {
        let mut needs = if with_calibration {
            self.cal_need.clone()
        } else {
            vec![]
        };
        if choice == MachineChoice::Corrected {
            needs.push(Need::Corrected);
        }
        needs
    }

    /// What a run over one log is given, writing into `out`.
    pub fn log_input(&self, written: &str, choice: MachineChoice, out: &str) -> LogInput {
        LogInput {
            log: self.input(written),
            map: self.map_of(written),
            calibration: self.calibration(),
            machine: self.machine_of(choice),
            out: out.into(),
        }
    }

    /// One run per log of `logs` (as written, with its label), each into
    /// `<step>/<key>`, its input made by `make` from the log's [`LogInput`].
    pub fn per_log(
        &self,
        step: &str,
        logs: &[(&str, String)],
        choice: MachineChoice,
        make: impl Fn(LogInput) -> StepInput,
    ) -> Vec<RunSpec> {
        let mut runs = Vec::new();
        let mut keys: Vec<String> = Vec::new();
        for (written, label) in logs {
            let key = key_of(written, &keys);
            keys.push(key.clone());
            let out = format!("{step}/{key}");
            let input = make(self.log_input(written, choice, &out));
            let needs = self.needs(true, choice);
            runs.push(spec(
                &key,
                label.clone(),
                input,
                &out,
                needs,
                self.machine_note(choice),
            ));
        }
        runs
    }
}

/// A run of a planned step.
pub fn spec(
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

/// A step's planner: its runs, or None when the campaign does not ask for it.
pub type PlanFn = fn(&Planner) -> anyhow::Result<Option<StepSpec>>;

/// The steps' planners, in the order the steps run.
pub const PLANNERS: [PlanFn; 10] = [
    fit_sensors::plan,
    validate::plan,
    fit_masses::plan,
    validate::plan_corrected,
    scale_test::plan,
    dynamics::plan,
    payload::plan,
    compare_models::plan,
    pile::plan,
    chassis::plan,
];

/// Plans every step the campaign asks for. `report` is the report folder (existing).
pub fn plan(
    c: &Campaign,
    report: &Path,
    machine_override: Option<&Path>,
) -> anyhow::Result<Vec<StepSpec>> {
    let p = Planner::new(c, report, machine_override);
    let mut steps = Vec::new();
    for planner in PLANNERS {
        if let Some(s) = planner(&p)? {
            steps.push(s);
        }
    }
    Ok(steps)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The typed inputs come from the campaign file, not from an argv: the values of
    /// data/demo/campaign.toml ([fit_sensors] session, [validate] logs, [fit_masses]
    /// params and model, [scale_test] table, machine, model, minor_masses) are found
    /// as fields, each path relative to the report folder resolving to the file the
    /// campaign names.
    #[test]
    fn the_demo_campaigns_values_are_the_typed_inputs_fields() {
        let dir = std::env::temp_dir().join(format!("loadercal-steps-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let c = Campaign::load(Path::new("data/demo/campaign.toml")).unwrap();
        let steps = plan(&c, &dir, None).unwrap();
        let demo = std::fs::canonicalize("data/demo").unwrap();
        let resolves_to = |rel: &str, file: &str| {
            assert_eq!(
                std::fs::canonicalize(dir.join(rel)).unwrap(),
                demo.join(file),
                "{rel}"
            );
        };
        let inputs: Vec<&StepInput> = steps
            .iter()
            .flat_map(|s| s.runs.iter().map(|r| &r.input))
            .collect();
        let mut seen = [0usize; 4];
        let mut validated = Vec::new();
        for i in &inputs {
            match i {
                StepInput::FitSensors(f) => {
                    resolves_to(&f.session, "sensor-calibration-synthetic.xlsx");
                    assert_eq!((f.degree, f.tape_error_mm), (None, None));
                    seen[0] += 1;
                }
                StepInput::Validate(v) => {
                    validated.push(v.log.rsplit('/').next().unwrap().to_string());
                    seen[1] += 1;
                }
                StepInput::FitMasses(f) => {
                    assert_eq!(f.params.as_deref(), Some("bucket"));
                    assert_eq!(f.model.as_deref(), Some("analytical"));
                    assert_eq!(f.logs.len(), 2, "the [validate] logs by default");
                    resolves_to(&f.logs[0], "lift-synthetic.xlsx");
                    resolves_to(&f.logs[1], "tilt-synthetic.xlsx");
                    seen[2] += 1;
                }
                StepInput::ScaleTest(st) => {
                    resolves_to(&st.table, "scale-table-synthetic.csv");
                    assert_eq!(st.model.as_deref(), Some("numerical"));
                    assert_eq!(st.minor_masses, Some(true));
                    // machine = "corrected": the machine fit-masses writes
                    assert!(
                        st.machine
                            .as_deref()
                            .is_some_and(|m| m.ends_with(CORRECTED))
                    );
                    seen[3] += 1;
                }
                _ => {}
            }
        }
        // one session, the two logs validated twice (nominal, corrected), one fit, one table
        assert_eq!(seen, [1, 4, 1, 1]);
        validated.sort();
        assert_eq!(
            validated,
            [
                "lift-synthetic.xlsx",
                "lift-synthetic.xlsx",
                "tilt-synthetic.xlsx",
                "tilt-synthetic.xlsx"
            ]
        );
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn keys_are_file_safe_and_unique() {
        let taken = vec!["lift".to_string()];
        assert_eq!(key_of("a/lift.csv", &taken), "lift-2");
        assert_eq!(key_of("run 3#.xlsx", &[]), "run-3-");
    }
}
