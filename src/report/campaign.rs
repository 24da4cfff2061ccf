//! CAMPAIGN.toml: what a field campaign holds (machine, channel maps, the sessions and
//! logs of each test, pile parameters) and the tolerances of its pass/fail summary.
//! Every path is relative to the campaign file. Parsed into [`RawCampaign`] (serde,
//! unknown keys refused), then resolved into [`Campaign`] (paths joined to the file's
//! folder, names checked) once.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::bail;
use serde::Deserialize;

/// The commented campaign template `init campaign` writes (every key commented).
pub const CAMPAIGN_TEMPLATE: &str = include_str!("../../assets/campaign-template.toml");

/// The file as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCampaign {
    /// Schema version: 1.
    pub schema: u32,
    /// The campaign's name (the report folder's name). Default: the file stem.
    pub name: Option<String>,
    /// A title for the pages. Default: the name.
    pub title: Option<String>,
    /// A paragraph shown on the index page.
    pub description: Option<String>,
    /// The tested machine's serial number (index page and manifest.json).
    pub machine_serial: Option<String>,
    /// Who ran the tests (index page and manifest.json).
    pub operator: Option<String>,
    /// Where the tests ran (index page and manifest.json).
    pub site: Option<String>,
    /// The inputs are synthetic (also assumed when any input file name contains
    /// `synthetic`).
    #[serde(default)]
    pub synthetic: bool,
    /// Machine file (TOML, schema 1). Default: the bundled reference machine.
    pub machine: Option<String>,
    /// An existing sensor calibration, used when there is no `[fit_sensors]` step.
    pub calibration: Option<String>,
    /// Channel maps by log path (as written in this file). Default: each step's own
    /// search (`<stem>.map.toml`, `channels.toml` beside the log).
    #[serde(default)]
    pub maps: BTreeMap<String, String>,
    pub fit_sensors: Option<RawFitSensors>,
    pub validate: Option<RawValidate>,
    pub fit_masses: Option<RawFitMasses>,
    pub scale_test: Option<RawScaleTest>,
    pub payload: Option<RawPayload>,
    /// `[dynamics]`: inertia and friction from calibration lifts (`fit-dynamics`).
    pub dynamics: Option<super::steps::dynamics::RawDynamics>,
    pub compare_models: Option<RawCompareModels>,
    pub pile: Option<RawPile>,
    pub chassis: Option<RawChassisStep>,
    #[serde(default)]
    pub tolerances: Tolerances,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFitSensors {
    /// The calibration session log.
    pub session: String,
    pub pressure_spec: Option<String>,
    pub degree: Option<u32>,
    pub tape_error_mm: Option<f64>,
    pub sheet: Option<String>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawValidate {
    /// Steady-state lift and tilt logs.
    pub logs: Vec<String>,
    /// Run validate again with the corrected machine from `[fit_masses]`. Default true.
    pub again_with_corrected: Option<bool>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFitMasses {
    /// Logs to fit. Default: the `[validate]` logs.
    pub logs: Option<Vec<String>>,
    /// `--params` (e.g. "bucket" or "bucket,minor").
    pub params: Option<String>,
    /// `--model`: analytical or numerical.
    pub model: Option<String>,
    pub mass_tolerance: Option<f64>,
    pub cog_box_m: Option<f64>,
}

/// Which machine a step uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum MachineChoice {
    /// The campaign's `machine` (or the bundled reference).
    Campaign,
    /// The machine `fit-masses` corrected (the step is skipped without it).
    Corrected,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawScaleTest {
    /// The scale table (its `log` column is relative to the table).
    pub table: String,
    /// `--model` for the log estimates.
    pub model: Option<String>,
    /// false: `--no-minor-masses` (the thesis's massless-link model); default true.
    pub minor_masses: Option<bool>,
    /// `--scale-accuracy`, e.g. "60 lb".
    pub scale_accuracy: Option<String>,
    /// Default: `corrected` when there is a `[fit_masses]` step.
    pub machine: Option<MachineChoice>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPayload {
    /// Continuous cycles.
    #[serde(default)]
    pub cycles: Vec<String>,
    /// The push-test log.
    pub push: Option<String>,
    /// Loading logs weighed in motion with the `[dynamics]` step's file.
    #[serde(default)]
    pub lifts: Vec<String>,
    pub model: Option<String>,
    /// false: `--no-minor-masses` (the thesis's massless-link model); default true.
    pub minor_masses: Option<bool>,
    /// Default: `corrected` when there is a `[fit_masses]` step.
    pub machine: Option<MachineChoice>,
}

/// `[chassis]`: pin loads over logs (`loadercal chassis`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawChassisStep {
    /// The logs to analyse (continuous loading cycles).
    #[serde(default)]
    pub logs: Vec<String>,
    pub model: Option<String>,
    /// false: `--no-minor-masses`; default true.
    pub minor_masses: Option<bool>,
    /// `--reference-cycles` of the damage-equivalent loads (default: one per second).
    pub reference_cycles: Option<f64>,
    /// Default: `corrected` when there is a `[fit_masses]` step.
    pub machine: Option<MachineChoice>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCompareModels {
    /// Grid points per stroke (`--n`).
    pub n: Option<u32>,
    pub machine: Option<MachineChoice>,
}

#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPile {
    /// Pile parameters (TOML). Default: the bundled defaults.
    pub params: Option<String>,
    /// Edge path CSV. Default: the parabola of the parameters.
    pub trajectory: Option<String>,
    pub machine: Option<MachineChoice>,
}

/// The pass/fail limits of the summary: a check passes when its value is at most its
/// tolerance. Checks without a tolerance are shown for information.
#[derive(Debug, Clone, Default, Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Tolerances {
    /// RMS residual of each angle-sensor fit, deg.
    pub sensor_fit_rms_deg: Option<f64>,
    /// Validate RMS (measured - model) per model (`analytical`, `numerical`), N.
    #[serde(default)]
    pub validate_rms_n: BTreeMap<String, f64>,
    /// Validate RMS per model, % of the measured force.
    #[serde(default)]
    pub validate_rms_pct: BTreeMap<String, f64>,
    /// The same with the corrected machine, N.
    #[serde(default)]
    pub validate_corrected_rms_n: BTreeMap<String, f64>,
    /// The same with the corrected machine, %.
    #[serde(default)]
    pub validate_corrected_rms_pct: BTreeMap<String, f64>,
    /// fit-masses RMS residual after the correction (lift and tilt), N.
    pub fit_masses_after_rms_n: Option<f64>,
    /// Largest |error| of the scale test per estimator (e.g. `log`, `soa`), %.
    #[serde(default)]
    pub scale_test_max_abs_error_pct: BTreeMap<String, f64>,
    /// Largest |numerical - analytical| angle difference, deg.
    pub compare_models_max_abs_deg: Option<f64>,
    /// Largest |numerical - analytical| force difference with the minor masses off, N.
    pub compare_models_max_abs_n: Option<f64>,
    /// Pile: relative difference of the payload check (F3 vs rho g V).
    pub pile_payload_check_rel: Option<f64>,
    /// fit-dynamics residual RMS, the larger of lift and tilt, N per cylinder.
    pub dynamics_residual_rms_n: Option<f64>,
    /// In-motion lifts of a SYNTHETIC log not weighed within max(1 % of reading,
    /// 20 kg) of their truth (a count).
    pub payload_lifts_outside_1pct_20kg: Option<f64>,
}

/// A log or file of the campaign: the path as written and the resolved path.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Input {
    pub written: String,
    pub path: PathBuf,
}

/// The campaign, resolved (paths joined to the campaign file's folder).
#[derive(Debug, Clone)]
pub struct Campaign {
    pub file: PathBuf,
    pub name: String,
    pub title: String,
    pub description: Option<String>,
    pub synthetic: bool,
    pub machine: Option<Input>,
    pub calibration: Option<Input>,
    /// Channel map by log path as written.
    pub maps: BTreeMap<String, Input>,
    pub raw: RawCampaign,
    pub tolerances: Tolerances,
}

const MODELS: [&str; 2] = ["analytical", "numerical"];

/// Every problem of the campaign's values (types are serde's), one line each:
/// ranges, NaN, unknown models, bodies and estimators, grid sizes, logs listed
/// twice in one step.
fn value_problems(raw: &RawCampaign) -> Vec<String> {
    let mut out = Vec::new();
    let model = |out: &mut Vec<String>, key: &str, m: &Option<String>| {
        if let Some(m) = m
            && !MODELS.contains(&m.as_str())
        {
            out.push(format!(
                "{key} = {m:?}: expected \"analytical\" or \"numerical\""
            ));
        }
    };
    if let Some(s) = &raw.fit_sensors {
        if let Some(t) = s.tape_error_mm
            && !(t.is_finite() && t >= 0.0)
        {
            out.push(format!(
                "[fit_sensors] tape_error_mm = {t}: expected a standard error >= 0 mm"
            ));
        }
        if let Some(d) = s.degree
            && !(1..=3).contains(&d)
        {
            out.push(format!("[fit_sensors] degree = {d}: expected 1, 2 or 3"));
        }
    }
    if let Some(v) = &raw.validate {
        twice(&mut out, "[validate] logs", &v.logs);
    }
    if let Some(m) = &raw.fit_masses {
        if let Some(l) = &m.logs {
            twice(&mut out, "[fit_masses] logs", l);
        }
        model(&mut out, "[fit_masses] model", &m.model);
        if let Some(p) = &m.params {
            for body in p.split(',').map(str::trim) {
                if crate::calibrate::masses::Param::of_body(body).is_none() {
                    out.push(format!(
                        "[fit_masses] params = {p:?}: unknown body {body:?} (expected one of {})",
                        crate::calibrate::masses::BODIES.join(", ")
                    ));
                }
            }
        }
        if let Some(t) = m.mass_tolerance
            && !(t.is_finite() && t > 0.0)
        {
            out.push(format!(
                "[fit_masses] mass_tolerance = {t}: expected a fraction > 0"
            ));
        }
        if let Some(b) = m.cog_box_m
            && !(b.is_finite() && b >= 0.0)
        {
            out.push(format!(
                "[fit_masses] cog_box_m = {b}: expected a distance >= 0 m"
            ));
        }
    }
    if let Some(s) = &raw.scale_test {
        model(&mut out, "[scale_test] model", &s.model);
    }
    if let Some(p) = &raw.payload {
        twice(&mut out, "[payload] cycles", &p.cycles);
        model(&mut out, "[payload] model", &p.model);
    }
    if let Some(c) = &raw.chassis {
        twice(&mut out, "[chassis] logs", &c.logs);
        model(&mut out, "[chassis] model", &c.model);
        if c.logs.is_empty() {
            out.push("[chassis] names no log; give logs = [...]".into());
        }
        if let Some(n) = c.reference_cycles
            && !(n.is_finite() && n > 0.0)
        {
            out.push(format!(
                "[chassis] reference_cycles = {n}: expected a positive number of cycles"
            ));
        }
    }
    if let Some(c) = &raw.compare_models
        && let Some(n) = c.n
        && let Err(e) = crate::limits::grid(
            n as usize,
            crate::limits::MAX_COMPARE_N,
            "[compare_models] n =",
        )
    {
        out.push(e.to_string());
    }
    absent_steps(raw, &mut out);
    super::steps::dynamics::campaign_problems(raw, &mut out);
    tolerance_problems(&raw.tolerances, &mut out);
    for k in raw.tolerances.scale_test_max_abs_error_pct.keys() {
        if !crate::analysis::scale::ESTIMATORS.contains(&k.as_str()) {
            out.push(format!(
                "[tolerances] scale_test_max_abs_error_pct: unknown estimator {k:?}, expected one of {}",
                crate::analysis::scale::ESTIMATORS.join(", ")
            ));
        }
    }
    out
}

/// The tolerances' problems: unknown models, values not finite or negative.
fn tolerance_problems(t: &Tolerances, out: &mut Vec<String>) {
    for (key, map) in [
        ("validate_rms_n", &t.validate_rms_n),
        ("validate_rms_pct", &t.validate_rms_pct),
        ("validate_corrected_rms_n", &t.validate_corrected_rms_n),
        ("validate_corrected_rms_pct", &t.validate_corrected_rms_pct),
    ] {
        for k in map.keys() {
            if !MODELS.contains(&k.as_str()) {
                out.push(format!(
                    "[tolerances] {key}: unknown model {k:?}, expected analytical or numerical"
                ));
            }
        }
    }
    let mut tols: Vec<(String, f64)> = [
        ("sensor_fit_rms_deg", t.sensor_fit_rms_deg),
        ("fit_masses_after_rms_n", t.fit_masses_after_rms_n),
        ("compare_models_max_abs_deg", t.compare_models_max_abs_deg),
        ("compare_models_max_abs_n", t.compare_models_max_abs_n),
        ("pile_payload_check_rel", t.pile_payload_check_rel),
        ("dynamics_residual_rms_n", t.dynamics_residual_rms_n),
        (
            "payload_lifts_outside_1pct_20kg",
            t.payload_lifts_outside_1pct_20kg,
        ),
    ]
    .into_iter()
    .filter_map(|(k, v)| v.map(|v| (k.to_string(), v)))
    .collect();
    for (key, map) in [
        ("validate_rms_n", &t.validate_rms_n),
        ("validate_rms_pct", &t.validate_rms_pct),
        ("validate_corrected_rms_n", &t.validate_corrected_rms_n),
        ("validate_corrected_rms_pct", &t.validate_corrected_rms_pct),
        (
            "scale_test_max_abs_error_pct",
            &t.scale_test_max_abs_error_pct,
        ),
    ] {
        tols.extend(map.iter().map(|(k, v)| (format!("{key}.{k}"), *v)));
    }
    for (k, v) in tols {
        if !(v.is_finite() && v >= 0.0) {
            out.push(format!(
                "[tolerances] {k} = {v}: expected a number >= 0 (a check passes when its value is at most its tolerance)"
            ));
        }
    }
}

/// A tolerance whose step the campaign does not run could never be checked.
fn absent_steps(raw: &RawCampaign, out: &mut Vec<String>) {
    let t = &raw.tolerances;
    let corrected = raw.fit_masses.is_some()
        && raw
            .validate
            .as_ref()
            .is_some_and(|v| v.again_with_corrected.unwrap_or(true));
    let rows = [
        (
            "sensor_fit_rms_deg",
            t.sensor_fit_rms_deg.is_some(),
            raw.fit_sensors.is_some(),
            "[fit_sensors]",
        ),
        (
            "validate_rms_n/_pct",
            !t.validate_rms_n.is_empty() || !t.validate_rms_pct.is_empty(),
            raw.validate.is_some(),
            "[validate]",
        ),
        (
            "validate_corrected_rms_n/_pct",
            !t.validate_corrected_rms_n.is_empty() || !t.validate_corrected_rms_pct.is_empty(),
            corrected,
            "[validate] again_with_corrected with [fit_masses]",
        ),
        (
            "fit_masses_after_rms_n",
            t.fit_masses_after_rms_n.is_some(),
            raw.fit_masses.is_some(),
            "[fit_masses]",
        ),
        (
            "scale_test_max_abs_error_pct",
            !t.scale_test_max_abs_error_pct.is_empty(),
            raw.scale_test.is_some(),
            "[scale_test]",
        ),
        (
            "compare_models_max_abs_deg/_n",
            t.compare_models_max_abs_deg.is_some() || t.compare_models_max_abs_n.is_some(),
            raw.compare_models.is_some(),
            "[compare_models]",
        ),
        (
            "pile_payload_check_rel",
            t.pile_payload_check_rel.is_some(),
            raw.pile.is_some(),
            "[pile]",
        ),
    ];
    for (key, given, runs, step) in rows {
        if given && !runs {
            out.push(format!(
                "[tolerances] {key}: the campaign has no {step} step, so this check could never run; add the step or remove the tolerance"
            ));
        }
    }
}

fn twice(out: &mut Vec<String>, key: &str, logs: &[String]) {
    for (i, l) in logs.iter().enumerate() {
        if logs[..i].contains(l) {
            out.push(format!("{key}: {l:?} is listed twice"));
        }
    }
}

impl Campaign {
    /// Reads and resolves a campaign file.
    pub fn load(file: &Path) -> anyhow::Result<Campaign> {
        let text = crate::input::read_text(file, "the campaign")?;
        let raw: RawCampaign = crate::input::parse_toml(&text, &file.display().to_string())?;
        Campaign::resolve(file, raw)
    }

    /// Checks `raw` and joins its paths to `file`'s folder.
    pub fn resolve(file: &Path, raw: RawCampaign) -> anyhow::Result<Campaign> {
        let f = file.display();
        if raw.schema != 1 {
            bail!("{f}: schema {} is not supported, expected 1", raw.schema);
        }
        let dir = file.parent().unwrap_or(Path::new("")).to_path_buf();
        let input = |s: &str| Input {
            written: s.to_string(),
            path: dir.join(s),
        };
        let name = match &raw.name {
            Some(n) => n.clone(),
            None => file
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        if name.is_empty()
            || name.starts_with('.')
            || name.contains(['/', '\\'])
            || name.chars().any(char::is_control)
        {
            bail!(
                "{f}: name {name:?} cannot name a folder; expected a plain name like \"site-2026\""
            );
        }
        let problems = value_problems(&raw);
        if !problems.is_empty() {
            let lines: Vec<String> = problems.iter().map(|p| format!("{f}: {p}")).collect();
            bail!("{}", lines.join("\n"));
        }
        let mut logs: Vec<&String> = Vec::new();
        if let Some(s) = &raw.fit_sensors {
            logs.push(&s.session);
        }
        if let Some(v) = &raw.validate {
            if v.logs.is_empty() {
                bail!(
                    "{f}: [validate] logs is empty; list the lift and tilt logs or leave the table out"
                );
            }
            logs.extend(&v.logs);
        }
        if let Some(m) = &raw.fit_masses {
            match (&m.logs, &raw.validate) {
                (Some(l), _) if !l.is_empty() => logs.extend(l),
                (None, Some(_)) => {}
                _ => {
                    bail!("{f}: [fit_masses] needs logs (or a [validate] table whose logs it fits)")
                }
            }
        }
        if let Some(c) = &raw.chassis {
            logs.extend(&c.logs);
        }
        if let Some(p) = &raw.payload {
            logs.extend(&p.cycles);
            logs.extend(&p.push);
            logs.extend(&p.lifts);
            if p.cycles.is_empty() && p.push.is_none() && p.lifts.is_empty() {
                bail!(
                    "{f}: [payload] names no log; give cycles = [...], push = \"...\" or lifts = [...]"
                );
            }
        }
        for k in raw.maps.keys() {
            if !logs.contains(&k) {
                bail!(
                    "{f}: [maps] {k:?} is not a log of this campaign (maps are keyed by the log path as written)"
                );
            }
        }
        if raw.calibration.is_some() && raw.fit_sensors.is_some() {
            bail!(
                "{f}: both calibration and [fit_sensors]; the report fits its own calibration, leave one out"
            );
        }
        let mut all: Vec<&str> = logs.iter().map(|s| s.as_str()).collect();
        all.extend(raw.scale_test.as_ref().map(|s| s.table.as_str()));
        all.extend(raw.machine.as_deref());
        let synthetic = raw.synthetic
            || all
                .iter()
                .any(|p| crate::log::synthetic::of_name(p).is_synthetic());
        Ok(Campaign {
            file: file.to_path_buf(),
            title: raw.title.clone().unwrap_or_else(|| name.clone()),
            name,
            description: raw.description.clone(),
            synthetic,
            machine: raw.machine.as_deref().map(input),
            calibration: raw.calibration.as_deref().map(input),
            maps: raw
                .maps
                .iter()
                .map(|(k, v)| (k.clone(), input(v)))
                .collect(),
            tolerances: raw.tolerances.clone(),
            raw,
        })
    }

    /// Every file the campaign names, with its role: the campaign itself, machine,
    /// calibration, channel maps, logs, scale table, pressure spec, pile files.
    pub fn named_inputs(&self) -> Vec<(&'static str, Input)> {
        let r = &self.raw;
        let mut out = vec![(
            "campaign file",
            Input {
                written: self.file.display().to_string(),
                path: self.file.clone(),
            },
        )];
        out.extend(self.machine.iter().map(|m| ("machine", m.clone())));
        out.extend(self.calibration.iter().map(|m| ("calibration", m.clone())));
        out.extend(self.maps.values().map(|m| ("channel map", m.clone())));
        let mut named = |role: &'static str, w: &str| out.push((role, self.input(w)));
        if let Some(f) = &r.fit_sensors {
            named("calibration session", &f.session);
            if let Some(p) = &f.pressure_spec {
                named("pressure spec", p);
            }
        }
        for l in r.validate.iter().flat_map(|v| &v.logs) {
            named("log", l);
        }
        for l in r.fit_masses.iter().flat_map(|f| f.logs.iter().flatten()) {
            named("log", l);
        }
        if let Some(s) = &r.scale_test {
            named("scale table", &s.table);
        }
        if let Some(p) = &r.payload {
            for l in p.cycles.iter().chain(&p.push).chain(&p.lifts) {
                named("log", l);
            }
        }
        if let Some(d) = &r.dynamics {
            named("dynamics calibration table", &d.table);
        }
        if let Some(p) = &r.pile {
            if let Some(x) = &p.params {
                named("pile parameters", x);
            }
            if let Some(x) = &p.trajectory {
                named("edge path", x);
            }
        }
        out
    }

    /// The logs the `[scale_test]` table names in its `log` column (relative to the
    /// table), as written there; empty without the step, or when the table cannot
    /// be read (the step then reports why).
    pub fn scale_table_logs(&self) -> Vec<Input> {
        let Some(st) = &self.raw.scale_test else {
            return Vec::new();
        };
        let table = self.input(&st.table).path;
        let dir = table.parent().unwrap_or(Path::new("")).to_path_buf();
        let rows = crate::log::table::read(&table, "the scale table", None)
            .and_then(|g| crate::analysis::scale::table::parse(&g))
            .map(|t| t.rows)
            .unwrap_or_default();
        rows.into_iter()
            .filter_map(|r| r.log)
            .map(|l| Input {
                path: dir.join(&l),
                written: l,
            })
            .collect()
    }

    /// A path of this campaign (as written) resolved.
    pub fn input(&self, written: &str) -> Input {
        let dir = self.file.parent().unwrap_or(Path::new(""));
        Input {
            written: written.to_string(),
            path: dir.join(written),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> anyhow::Result<Campaign> {
        let raw: RawCampaign = crate::input::parse_toml(text, "")?;
        Campaign::resolve(Path::new("site/field-2026.toml"), raw)
    }

    #[test]
    fn the_campaign_template_with_every_key_uncommented_is_a_valid_campaign() {
        // Remove the `# ` of every commented key: the campaign reader (unknown keys
        // refused) must take the result, so the template names only real keys.
        let text: String = CAMPAIGN_TEMPLATE
            .lines()
            .map(|l| l.strip_prefix("# ").unwrap_or(l))
            .map(|l| format!("{l}\n"))
            .collect();
        let raw: RawCampaign = toml::from_str(&text).unwrap();
        assert!(raw.fit_sensors.is_some() && raw.pile.is_some());
        assert_eq!(raw.tolerances.sensor_fit_rms_deg, Some(0.5));
        // As written (keys commented), it parses too: a campaign with no steps.
        let bare: RawCampaign = toml::from_str(CAMPAIGN_TEMPLATE).unwrap();
        assert!(bare.validate.is_none());
    }

    #[test]
    fn name_defaults_to_the_file_stem_and_paths_join_the_file_folder() {
        let c = parse("schema = 1\n[validate]\nlogs = [\"lift.csv\"]\n").unwrap();
        assert_eq!(c.name, "field-2026");
        assert!(!c.synthetic);
        assert_eq!(c.input("lift.csv").path, Path::new("site/lift.csv"));
    }

    #[test]
    fn a_synthetic_file_name_marks_the_campaign_synthetic() {
        let c = parse("schema = 1\n[validate]\nlogs = [\"lift-synthetic.csv\"]\n").unwrap();
        assert!(c.synthetic);
    }

    #[test]
    fn unknown_keys_models_and_maps_are_refused() {
        let e = parse("schema = 1\nmachin = \"m.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown field `machin`"), "{e}");
        let e = parse(
            "schema = 1\n[validate]\nlogs = [\"l.csv\"]\n[tolerances]\nvalidate_rms_n = { analytic = 1.0 }\n",
        )
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown model \"analytic\""), "{e}");
        let e = parse("schema = 1\n[maps]\n\"lift.csv\" = \"lift.map.toml\"\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a log of this campaign"), "{e}");
        let e =
            parse("schema = 1\n[scale_test]\ntable = \"s.csv\"\n[tolerances]\nscale_test_max_abs_error_pct = { model = -1.0 }\n")
                .unwrap_err()
                .to_string();
        assert!(e.contains("scale_test_max_abs_error_pct.model = -1"), "{e}");
        // A typo in a tolerance key names the key and the valid ones.
        let e = parse(
            "schema = 1\n[scale_test]\ntable = \"s.csv\"\n[tolerances]\nscale_test_max_abs_error_pct = { modle = 2.5 }\n",
        )
        .unwrap_err()
        .to_string();
        assert!(
            e.contains("unknown estimator \"modle\", expected one of soa, model"),
            "{e}"
        );
        // A tolerance of a step the campaign does not run could never be checked.
        let e = parse("schema = 1\n[pile]\n[tolerances]\nsensor_fit_rms_deg = 0.5\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("sensor_fit_rms_deg: the campaign has no [fit_sensors] step"),
            "{e}"
        );
        let e = parse("schema = 2\n").unwrap_err().to_string();
        assert!(e.contains("schema 2"), "{e}");
    }
}
