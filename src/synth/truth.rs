//! The truth of a synthetic campaign (TOML): the nominal machine, the effects that make
//! the recorded data differ from the nominal model (real masses, sensor curves, noise,
//! friction, sample clock, blanks, tape error, ground contact) and the test plan.
//!
//! Units: SI unless a key's suffix says otherwise; angles of the sensor curves in deg,
//! voltages in V, pressures in bar. Every effect defaults to zero (off) when absent,
//! except the sensor curves and the sample rate, which a truth file must give.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use crate::machine::{Machine, RawMachine};
use crate::math::Real;

/// The default truth, bundled (a copy of `calibrations/truth-default.toml`).
pub const DEFAULT_TRUTH_TOML: &str = include_str!("../../calibrations/truth-default.toml");
/// The name the bundled default truth is reported under.
pub const DEFAULT_TRUTH_PATH: &str = "calibrations/truth-default.toml (built in)";

/// A truth file as written.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Truth {
    /// The seed the campaign was made with (written into an output's truth.toml).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub machine: Option<MachineSpec>,
    pub effects: Effects,
    pub campaign: Campaign,
}

/// A body's mass, CoG and named points (body frame), for applying mass changes.
type BodyParts<'a> = (
    &'a mut Real,
    &'a mut [Real; 2],
    Vec<(&'static str, [Real; 2])>,
);

/// A finite number > 0.
fn positive(x: Real) -> bool {
    x.is_finite() && x > 0.0
}

/// The nominal machine: a path (relative to the truth file) or an inline schema-1 table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(untagged)]
pub enum MachineSpec {
    Path(String),
    Inline(Box<RawMachine>),
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Effects {
    /// Nominal sample rate of the logger (Hz).
    pub sample_rate_hz: Real,
    /// Standard deviation of the sample time stamps (s).
    #[serde(default)]
    pub time_jitter_s: Real,
    /// Resolution the time stamps are written with (s); 0 = full precision.
    #[serde(default)]
    pub time_resolution_s: Real,
    /// Probability that a value cell is blank.
    #[serde(default)]
    pub blank_probability: Real,
    pub boom_sensor: SensorCurve,
    pub bellcrank_sensor: SensorCurve,
    #[serde(default)]
    pub sensor_noise: SensorNoise,
    #[serde(default)]
    pub hydraulics: Hydraulics,
    #[serde(default)]
    pub calibration: Tape,
    #[serde(default)]
    pub ground: Ground,
    /// Mass changes of the real machine against the nominal one.
    #[serde(default)]
    pub parts: Vec<Part>,
}

/// An angle sensor: V = sum c_k a^k with a in deg.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorCurve {
    /// [c0 V, c1 V/deg, c2 V/deg^2, c3 V/deg^3, ...].
    pub coefficients_v: Vec<Real>,
}

/// The angle range (deg) over which a sensor curve must be monotonic (a 180 deg sensor).
pub const SENSOR_RANGE_DEG: (Real, Real) = (-90.0, 90.0);

impl SensorCurve {
    /// Output voltage (V) at angle `deg` (deg).
    pub fn voltage(&self, deg: Real) -> Real {
        self.coefficients_v
            .iter()
            .rev()
            .fold(0.0, |acc, c| acc * deg + c)
    }
    /// dV/da (V/deg).
    pub fn slope(&self, deg: Real) -> Real {
        let n = self.coefficients_v.len();
        (1..n)
            .rev()
            .fold(0.0, |acc, k| acc * deg + k as Real * self.coefficients_v[k])
    }
    /// Checks that the curve is strictly monotonic over [`SENSOR_RANGE_DEG`].
    pub fn check(&self, name: &str) -> anyhow::Result<()> {
        let (lo, hi) = SENSOR_RANGE_DEG;
        if self.coefficients_v.len() < 2 || self.coefficients_v.iter().any(|c| !c.is_finite()) {
            bail!(
                "effects.{name}.coefficients_v = {:?}: expected at least two finite coefficients [c0 V, c1 V/deg, ...]",
                self.coefficients_v
            );
        }
        let sign = self.slope(lo).signum();
        let n = 360;
        for i in 0..=n {
            let a = lo + (hi - lo) * i as Real / n as Real;
            let s = self.slope(a);
            if s == 0.0 || s.signum() != sign {
                bail!(
                    "effects.{name}.coefficients_v = {:?}: the curve is not monotonic at {a} deg (slope {s} V/deg); expected a monotonic curve over {lo}..{hi} deg",
                    self.coefficients_v
                );
            }
        }
        Ok(())
    }
    /// The angle (deg) a voltage stands for, inside [`SENSOR_RANGE_DEG`] (bisection to
    /// round-off); `None` outside the curve's range there.
    pub fn angle(&self, volts: Real) -> Option<Real> {
        let (mut lo, mut hi) = SENSOR_RANGE_DEG;
        let (vlo, vhi) = (self.voltage(lo) - volts, self.voltage(hi) - volts);
        if !volts.is_finite() || vlo * vhi > 0.0 {
            return None;
        }
        let rising = vhi > vlo;
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid == lo || mid == hi {
                break;
            }
            let below = self.voltage(mid) < volts;
            if below == rising {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        Some(0.5 * (lo + hi))
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SensorNoise {
    #[serde(default)]
    pub voltage_noise_v: Real,
    #[serde(default)]
    pub voltage_quantum_v: Real,
    #[serde(default)]
    pub pressure_noise_bar: Real,
    #[serde(default)]
    pub pressure_quantum_bar: Real,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Hydraulics {
    /// The low side of a cylinder sits at this pressure (bar).
    #[serde(default)]
    pub rod_back_pressure_bar: Real,
    #[serde(default)]
    pub lift_friction: Friction,
    #[serde(default)]
    pub tilt_friction: Friction,
}

/// Friction of one actuator while it moves: coulomb_n sign(v) + viscous_n_s_per_m v.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Friction {
    #[serde(default)]
    pub coulomb_n: Real,
    #[serde(default)]
    pub viscous_n_s_per_m: Real,
}

impl Friction {
    /// The friction force (N) the hydraulic force must add at extension speed `v` (m/s).
    pub fn force(&self, v: Real) -> Real {
        if v == 0.0 {
            0.0
        } else {
            self.coulomb_n * v.signum() + self.viscous_n_s_per_m * v
        }
    }
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Tape {
    /// Standard deviation of a hand-measured extension (m).
    #[serde(default)]
    pub tape_error_m: Real,
    /// Reading resolution (m); 0 = exact.
    #[serde(default)]
    pub tape_resolution_m: Real,
}

#[derive(Debug, Clone, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Ground {
    /// Below this lift extension (m) the bucket rests on the ground.
    #[serde(default)]
    pub contact_l1ex_m: Real,
    /// The ground's share fades in over this much extension (m).
    #[serde(default)]
    pub ramp_m: Real,
    /// Fraction of the bucket's weight the ground carries when fully resting.
    #[serde(default)]
    pub share_of_bucket_weight: Real,
}

impl Ground {
    /// The fraction of the bucket's weight the ground carries at lift extension `l1ex`.
    pub fn share(&self, l1ex: Real) -> Real {
        if self.share_of_bucket_weight == 0.0 || l1ex >= self.contact_l1ex_m {
            return 0.0;
        }
        let fade = if self.ramp_m > 0.0 {
            ((self.contact_l1ex_m - l1ex) / self.ramp_m).min(1.0)
        } else {
            1.0
        };
        self.share_of_bucket_weight * fade
    }
}

/// A mass added to (mass_kg > 0) or missing from (< 0) a body, at a point of it.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Part {
    /// "boom", "bellcrank" or "bucket".
    pub body: String,
    pub mass_kg: Real,
    /// A point of the body by its machine-file name (e.g. "edge", "H", "cog").
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub at: Option<String>,
    /// Offset from `at` in the body frame (m).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub offset_m: Option<[Real; 2]>,
    /// The part's CoG in the body frame (m), instead of `at`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cog_m: Option<[Real; 2]>,
}

/// The test plan.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Campaign {
    /// Date of the logs, YYYY-MM-DD.
    pub date: String,
    /// Start time of the first log, HH:MM:SS.
    pub start_time: String,
    pub calibration: CalibrationPlan,
    pub lift_sweep: Sweep,
    pub tilt_sweep: Sweep,
    pub lift_cycle: Cycle,
    pub tilt_cycle: Cycle,
    pub scale: ScalePlan,
    pub push: PushPlan,
    /// A multi-cycle loading log: the keys of `calibrations/loading-cycles-default.toml`
    /// that differ (see [`crate::synth::cycles::LoadingSpec`]); absent = none.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub loading: Option<toml::Table>,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CalibrationPlan {
    pub file: String,
    pub l1ex_m: Vec<Real>,
    pub l2ex_m: Vec<Real>,
    pub samples_per_pose: usize,
    pub pose_interval_s: Real,
}

/// A steady-state sweep: one cylinder held at `held_m`, the other from `from_m` to
/// `to_m` in steps of `step_m` at `speed_m_per_s`, still for `still_s` at each step.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Sweep {
    pub file: String,
    pub held_m: Real,
    pub from_m: Real,
    pub to_m: Real,
    pub step_m: Real,
    pub speed_m_per_s: Real,
    pub still_s: Real,
}

/// Continuous cycles from `from_m` to `to_m` and back, `cycles` times.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Cycle {
    pub file: String,
    pub held_m: Real,
    pub from_m: Real,
    pub to_m: Real,
    pub speed_m_per_s: Real,
    pub cycles: usize,
    pub pause_s: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScalePlan {
    pub table: String,
    pub tests: Vec<String>,
    pub payload_kg: Vec<Real>,
    pub files: Vec<String>,
    pub in_pile: [Real; 2],
    pub carry: [Real; 2],
    pub pile_force_n: [Real; 2],
    pub leave_s: Real,
    pub hold_s: Real,
    pub machine_mass_kg: Real,
    #[serde(default)]
    pub fuel_burn_kg: Real,
    #[serde(default)]
    pub scale_noise_lb: Real,
    #[serde(default)]
    pub scale_resolution_lb: Real,
    pub scale_accuracy_lb: Real,
    #[serde(default)]
    pub soa_error_pct: Real,
    #[serde(default)]
    pub soa_zero_noise_lb: Real,
}

#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PushPlan {
    pub file: String,
    pub pose: [Real; 2],
    pub stiffness_n_per_m: Real,
    pub damping_n_s_per_m: Real,
    pub travel_m: Real,
    pub approach_m: Real,
    pub push_s: Real,
    pub release_s: Real,
    pub pause_s: Real,
    pub phases: usize,
}

/// What a `synth` run starts from: the truth, its nominal machine and the seed.
#[derive(Debug, Clone)]
pub struct Setup {
    pub truth: Truth,
    pub machine: Machine,
    pub seed: u64,
}

impl Setup {
    /// The truth file `truth` (--truth) names, else the bundled default; its nominal
    /// machine ([`Truth::nominal_machine`]: `machine` (--machine), the truth's own,
    /// or the reference; a relative path read from the truth file's folder); the
    /// seed `seed` (--seed), else the truth's `seed`, else 1.
    pub fn resolve(
        truth: Option<&Path>,
        machine: Option<&Path>,
        seed: Option<u64>,
    ) -> anyhow::Result<Setup> {
        let (truth, base) = match truth {
            Some(p) => (Truth::load(p)?, p.parent()),
            None => (Truth::default_truth(), None),
        };
        let machine = truth.nominal_machine(machine, base)?;
        let seed = seed.or(truth.seed).unwrap_or(1);
        Ok(Setup {
            truth,
            machine,
            seed,
        })
    }
}

impl Truth {
    /// The bundled default truth.
    pub fn default_truth() -> Truth {
        Truth::from_toml_str(DEFAULT_TRUTH_TOML, DEFAULT_TRUTH_PATH)
            .expect("the bundled truth is valid")
    }

    /// Parses and checks a truth file's text; `file` names it in errors.
    pub fn from_toml_str(text: &str, file: &str) -> anyhow::Result<Truth> {
        let truth: Truth = crate::input::parse_toml(text, file)?;
        truth.check().with_context(|| file.to_string())?;
        Ok(truth)
    }

    /// Reads a truth file.
    pub fn load(path: &Path) -> anyhow::Result<Truth> {
        let text = crate::input::read_text(path, "the truth file")?;
        Truth::from_toml_str(&text, &path.display().to_string())
    }

    /// Serialises the truth (the machine inline if it is).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("a truth serialises")
    }

    /// The same truth with every random effect, friction and the ground contact off
    /// (sensor curves and mass changes kept): the logs then follow the model exactly.
    pub fn without_noise(&self) -> Truth {
        let mut t = self.clone();
        let e = &mut t.effects;
        e.time_jitter_s = 0.0;
        e.time_resolution_s = 0.0;
        e.blank_probability = 0.0;
        e.sensor_noise = SensorNoise::default();
        e.hydraulics.lift_friction = Friction::default();
        e.hydraulics.tilt_friction = Friction::default();
        e.calibration = Tape::default();
        e.ground = Ground::default();
        if let Some(l) = &mut t.campaign.loading {
            for key in crate::synth::cycles::NOISE_KEYS {
                l.insert(key.into(), toml::Value::Float(0.0));
            }
            for key in ["lift_friction", "tilt_friction"] {
                l.remove(key);
            }
        }
        let s = &mut t.campaign.scale;
        s.fuel_burn_kg = 0.0;
        s.scale_noise_lb = 0.0;
        s.scale_resolution_lb = 0.0;
        s.soa_error_pct = 0.0;
        s.soa_zero_noise_lb = 0.0;
        t
    }

    fn check(&self) -> anyhow::Result<()> {
        let e = &self.effects;
        if !(e.sample_rate_hz.is_finite() && e.sample_rate_hz > 0.0) {
            bail!(
                "effects.sample_rate_hz = {}: expected a positive rate in Hz",
                e.sample_rate_hz
            );
        }
        e.boom_sensor.check("boom_sensor")?;
        e.bellcrank_sensor.check("bellcrank_sensor")?;
        let nonneg = [
            ("effects.time_jitter_s", e.time_jitter_s),
            ("effects.time_resolution_s", e.time_resolution_s),
            (
                "effects.sensor_noise.voltage_noise_v",
                e.sensor_noise.voltage_noise_v,
            ),
            (
                "effects.sensor_noise.voltage_quantum_v",
                e.sensor_noise.voltage_quantum_v,
            ),
            (
                "effects.sensor_noise.pressure_noise_bar",
                e.sensor_noise.pressure_noise_bar,
            ),
            (
                "effects.sensor_noise.pressure_quantum_bar",
                e.sensor_noise.pressure_quantum_bar,
            ),
            (
                "effects.hydraulics.rod_back_pressure_bar",
                e.hydraulics.rod_back_pressure_bar,
            ),
            (
                "effects.calibration.tape_error_m",
                e.calibration.tape_error_m,
            ),
            (
                "effects.calibration.tape_resolution_m",
                e.calibration.tape_resolution_m,
            ),
            ("effects.ground.ramp_m", e.ground.ramp_m),
        ];
        for (key, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{key} = {v}: expected a number >= 0");
            }
        }
        if !(0.0..1.0).contains(&e.blank_probability) {
            bail!(
                "effects.blank_probability = {}: expected a probability in [0, 1)",
                e.blank_probability
            );
        }
        if !(0.0..=1.0).contains(&e.ground.share_of_bucket_weight) {
            bail!(
                "effects.ground.share_of_bucket_weight = {}: expected a fraction in [0, 1]",
                e.ground.share_of_bucket_weight
            );
        }
        for p in &e.parts {
            if !["boom", "bellcrank", "bucket"].contains(&p.body.as_str()) {
                bail!(
                    "effects.parts: body = \"{}\": expected \"boom\", \"bellcrank\" or \"bucket\"",
                    p.body
                );
            }
            if p.at.is_some() == p.cog_m.is_some() {
                bail!(
                    "effects.parts (body {}): give either `at` (a point name) or `cog_m`, not both or neither",
                    p.body
                );
            }
        }
        let c = &self.campaign;
        crate::synth::campaign::parse_date(&c.date, &c.start_time)?;
        if let Some(l) = &c.loading {
            crate::synth::cycles::LoadingSpec::with_overrides(l, "campaign.loading")?;
        }
        let s = &c.scale;
        if s.tests.len() != s.payload_kg.len()
            || s.tests.len() != s.files.len()
            || s.tests.is_empty()
        {
            bail!(
                "campaign.scale: tests ({}), payload_kg ({}) and files ({}) must have the same number of entries, at least one",
                s.tests.len(),
                s.payload_kg.len(),
                s.files.len()
            );
        }
        for sw in [("lift_sweep", &c.lift_sweep), ("tilt_sweep", &c.tilt_sweep)] {
            if !(sw.1.step_m > 0.0 && sw.1.speed_m_per_s > 0.0 && sw.1.still_s > 0.0) {
                bail!(
                    "campaign.{}: step_m, speed_m_per_s and still_s must be positive",
                    sw.0
                );
            }
        }
        for cy in [("lift_cycle", &c.lift_cycle), ("tilt_cycle", &c.tilt_cycle)] {
            if !positive(cy.1.speed_m_per_s) {
                bail!(
                    "campaign.{}.speed_m_per_s = {}: expected a positive speed",
                    cy.0,
                    cy.1.speed_m_per_s
                );
            }
        }
        if c.calibration.samples_per_pose == 0 {
            bail!(
                "campaign.calibration.samples_per_pose = 0: expected at least one sample per pose"
            );
        }
        Ok(())
    }

    /// The nominal machine: `flag` (--machine) wins, then the truth's own, then the
    /// bundled reference. `base` is the truth file's folder (for a relative path).
    pub fn nominal_machine(
        &self,
        flag: Option<&Path>,
        base: Option<&Path>,
    ) -> anyhow::Result<Machine> {
        if let Some(p) = flag {
            return Ok(Machine::load(p)?);
        }
        match &self.machine {
            None => Ok(Machine::reference()),
            Some(MachineSpec::Path(p)) => {
                let path: PathBuf = match base {
                    Some(b) => b.join(p),
                    None => PathBuf::from(p),
                };
                Ok(Machine::load(&path)?)
            }
            Some(MachineSpec::Inline(raw)) => {
                Ok(Machine::from_raw((**raw).clone(), "truth [machine]")?)
            }
        }
    }

    /// The machine the loading log is made on: `nominal` as it is when no truth file
    /// was given (`from_file` false), else the truth's real machine.
    pub fn loading_machine(&self, nominal: &Machine, from_file: bool) -> anyhow::Result<Machine> {
        match from_file {
            true => self.true_machine(nominal),
            false => Ok(nominal.clone()),
        }
    }

    /// The real machine: the nominal one with the mass changes of `effects.parts`.
    pub fn true_machine(&self, nominal: &Machine) -> anyhow::Result<Machine> {
        let mut raw = nominal.raw.clone();
        for part in &self.effects.parts {
            let (mass, cog, points): BodyParts = match part.body.as_str() {
                "boom" => {
                    let b = &mut raw.boom;
                    let pts = vec![
                        ("B", b.B),
                        ("E", b.E),
                        ("H", b.H),
                        ("cog", b.cog),
                        ("O", [0.0, 0.0]),
                    ];
                    (&mut b.mass, &mut b.cog, pts)
                }
                "bellcrank" => {
                    let b = &mut raw.bellcrank;
                    let pts = vec![("D", b.D), ("F", b.F), ("cog", b.cog), ("E", [0.0, 0.0])];
                    (&mut b.mass, &mut b.cog, pts)
                }
                _ => {
                    let b = &mut raw.bucket;
                    let pts = vec![
                        ("G", b.G),
                        ("edge", b.edge),
                        ("cog", b.cog),
                        ("H", [0.0, 0.0]),
                    ];
                    (&mut b.mass, &mut b.cog, pts)
                }
            };
            let at = match (&part.at, part.cog_m) {
                (_, Some(c)) => c,
                (Some(name), None) => {
                    let base = points.iter().find(|(n, _)| n == name).map(|(_, p)| *p).ok_or_else(|| {
                        let names: Vec<&str> = points.iter().map(|(n, _)| *n).collect();
                        anyhow::anyhow!(
                            "effects.parts: at = \"{name}\" is no point of the {}; expected one of {}",
                            part.body,
                            names.join(", ")
                        )
                    })?;
                    let off = part.offset_m.unwrap_or([0.0, 0.0]);
                    [base[0] + off[0], base[1] + off[1]]
                }
                (None, None) => unreachable!("checked on load"),
            };
            let new_mass = *mass + part.mass_kg;
            if !positive(new_mass) {
                bail!(
                    "effects.parts: {} mass {} kg + {} kg leaves no positive mass",
                    part.body,
                    mass,
                    part.mass_kg
                );
            }
            *cog = [
                (*mass * cog[0] + part.mass_kg * at[0]) / new_mass,
                (*mass * cog[1] + part.mass_kg * at[1]) / new_mass,
            ];
            *mass = new_mass;
        }
        raw.name = format!("{} (real masses of the SYNTHETIC truth)", nominal.raw.name);
        Ok(Machine::from_raw(raw, "truth")?)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn default_truth_loads_and_removes_the_cutting_edge() {
        let t = Truth::default_truth();
        let nominal = Machine::reference();
        let real = t.true_machine(&nominal).unwrap();
        // One part of -120 kg: the real bucket weighs 120 kg less than nominal.
        assert_relative_eq!(
            real.bucket.mass,
            nominal.bucket.mass - 120.0,
            epsilon = 1e-9
        );
        // First moment is conserved: m c = m0 c0 + dm r, with r = edge + offset.
        let r = nominal.bkt_edge + crate::math::v2(-0.10, 0.03);
        let moment = nominal.bucket.cog * nominal.bucket.mass - r * 120.0;
        let got = real.bucket.cog * real.bucket.mass;
        assert_relative_eq!(got.x, moment.x, epsilon = 1e-9);
        assert_relative_eq!(got.y, moment.y, epsilon = 1e-9);
    }

    #[test]
    fn sensor_curve_inverts_to_round_off() {
        let c = SensorCurve {
            coefficients_v: vec![2.5, 0.0222, 1e-6, -1e-7],
        };
        c.check("test").unwrap();
        for a in [-40.0, -3.3, 0.0, 17.25, 60.0] {
            assert_relative_eq!(c.angle(c.voltage(a)).unwrap(), a, epsilon = 1e-10);
        }
        // Outside the voltage range of the 180 deg sensor there is no angle.
        assert!(c.angle(10.0).is_none());
    }

    #[test]
    fn a_non_monotonic_curve_is_refused_by_name() {
        let c = SensorCurve {
            coefficients_v: vec![2.5, 0.0, 1e-4],
        };
        let err = c.check("boom_sensor").unwrap_err().to_string();
        assert!(
            err.contains("boom_sensor") && err.contains("monotonic"),
            "{err}"
        );
    }

    #[test]
    fn friction_opposes_motion_and_vanishes_at_rest() {
        let f = Friction {
            coulomb_n: 1000.0,
            viscous_n_s_per_m: 10000.0,
        };
        // 1000 N + 10000 N s/m * 0.1 m/s = 2000 N when extending; opposite when retracting.
        assert_relative_eq!(f.force(0.1), 2000.0);
        assert_relative_eq!(f.force(-0.1), -2000.0);
        assert_eq!(f.force(0.0), 0.0);
    }
}
