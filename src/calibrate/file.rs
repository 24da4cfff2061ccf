//! The sensor-calibration file (TOML, schema 1) that `loadercal fit-sensors` writes
//! and every command that reads a log applies: the machine it was fitted for (name
//! and a hash of its geometry), the angle-sensor fits with their covariance,
//! statistics, valid range and points, and the pressure maps.
//!
//! Units are in the key names: `_deg`, `_m`, `_bar`; sensor outputs (centre, scale,
//! valid range, points) are in the fit's `input_unit` (V, mV or mA).

use std::collections::BTreeMap;
use std::path::Path;

use anyhow::bail;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use super::pressure::PressureMap;
use super::sensors::{AngleSensor, DegreeChoice, eval_poly, std_error};
use crate::machine::Machine;
use crate::math::Real;
use crate::units::Unit;

/// The schema this version writes and reads.
pub const SCHEMA: u32 = 1;

/// A whole calibration file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Calibration {
    pub schema: u32,
    /// The session log it was fitted from (file name only, so the bytes do not depend
    /// on where the session lay).
    pub session: String,
    /// The channel map used (file name, or "header names").
    pub channel_map: String,
    /// Standard error of one hand-measured extension assumed in the tape-error propagation (mm).
    pub tape_error_mm: Real,
    pub machine: MachineRef,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub boom_angle: Option<AngleCalibration>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bellcrank_angle: Option<AngleCalibration>,
    /// Where the pressure maps came from (spec file name or the bundled default).
    pub pressure_spec: String,
    /// One map per pressure role (p_lift_piston, p_lift_rod, p_tilt_piston, p_tilt_rod).
    #[serde(default)]
    pub pressure: BTreeMap<String, PressureMap>,
}

/// The machine a calibration was fitted for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MachineRef {
    pub name: String,
    /// SHA-256 of the geometry (masses and CoGs excluded), see [`geometry_hash`].
    pub geometry_sha256: String,
}

/// One angle sensor's fit: `angle [deg] = sum_k coefficients_deg[k] u^k`,
/// `u = (x - centre) / scale`, x the output in `input_unit`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AngleCalibration {
    /// What the angle is.
    pub angle: String,
    pub input_unit: String,
    pub degree: usize,
    pub degree_chosen_by: DegreeChoice,
    pub centre: Real,
    pub scale: Real,
    pub coefficients_deg: Vec<Real>,
    /// Covariance of the coefficients (deg^2).
    pub covariance_deg2: Vec<Vec<Real>>,
    /// The output range the poses covered (input unit): the valid range.
    pub valid_min: Real,
    pub valid_max: Real,
    /// Outputs up to this far outside the valid range still count as inside (input
    /// unit): three times the pooled within-pose noise of the output.
    pub tolerance: Real,
    pub poses: usize,
    pub samples: usize,
    pub r_squared: Real,
    /// Residual standard deviation sqrt(SSR / (n - p)) (deg).
    pub residual_std_deg: Real,
    pub rms_residual_deg: Real,
    pub max_residual_deg: Real,
    /// Leave-one-out RMS error of degrees 1, 2, 3 (deg; nan where the session has too few poses).
    pub loo_rms_deg: Vec<Real>,
    /// RMS over the poses of the angle error the tape error alone makes (deg).
    pub tape_angle_rms_deg: Real,
    /// Pooled within-pose standard deviation of the output (input unit).
    pub output_noise: Real,
    pub points: Vec<PointRecord>,
}

/// One pose of the fit.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PointRecord {
    pub l1ex_m: Real,
    pub l2ex_m: Real,
    /// First sample of the pose in the session (counted from 1).
    pub first_sample: usize,
    pub samples: usize,
    pub output: Real,
    pub output_std: Real,
    /// The model's angle at the measured pose and the fit's there (deg).
    pub angle_deg: Real,
    pub fitted_deg: Real,
    pub residual_deg: Real,
    pub leverage: Real,
    /// Externally studentized residual (absent where it is not defined).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub studentized: Option<Real>,
    pub stands_out: bool,
    pub tape_angle_std_deg: Real,
}

impl AngleCalibration {
    /// The angle (deg) at output `x` (input unit), extrapolating freely.
    pub fn angle_deg(&self, x: Real) -> Real {
        eval_poly(&self.coefficients_deg, (x - self.centre) / self.scale)
    }

    /// Standard error of the fitted angle at `x` from the coefficient covariance (deg).
    pub fn angle_std_deg(&self, x: Real) -> Real {
        std_error(
            &self.coefficients_deg,
            &self.covariance_deg2,
            (x - self.centre) / self.scale,
        )
    }

    /// Whether `x` (input unit) lies within the valid range widened by the tolerance.
    pub fn in_range(&self, x: Real) -> bool {
        x >= self.valid_min - self.tolerance && x <= self.valid_max + self.tolerance
    }

    /// The input unit, parsed.
    pub fn unit(&self) -> anyhow::Result<Unit> {
        self.input_unit
            .parse()
            .map_err(|e| anyhow::anyhow!("input_unit = \"{}\": {e}", self.input_unit))
    }
}

impl Calibration {
    /// The fit of one angle sensor, if the file has it.
    pub fn angle(&self, sensor: AngleSensor) -> Option<&AngleCalibration> {
        match sensor {
            AngleSensor::BoomAngle => self.boom_angle.as_ref(),
            AngleSensor::BellcrankAngle => self.bellcrank_angle.as_ref(),
        }
    }

    /// Reads and checks a calibration file; errors name the file.
    pub fn load(path: &Path) -> anyhow::Result<Calibration> {
        let text = crate::input::read_text(path, "the calibration")?;
        Calibration::from_toml(&text, &path.display().to_string())
    }

    /// Parses and checks calibration TOML; `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> anyhow::Result<Calibration> {
        let cal: Calibration = crate::input::parse_toml(text, source)?;
        if cal.schema != SCHEMA {
            bail!(
                "{source}: schema = {}: expected {SCHEMA} (the only schema this version reads)",
                cal.schema
            );
        }
        for sensor in AngleSensor::ALL {
            if let Some(a) = cal.angle(sensor) {
                let key = sensor.name();
                a.unit()
                    .map_err(|e| anyhow::anyhow!("{source}: [{key}] {e}"))?;
                if a.coefficients_deg.len() != a.degree + 1 {
                    bail!(
                        "{source}: [{key}] coefficients_deg has {} entries: expected degree + 1 = {}",
                        a.coefficients_deg.len(),
                        a.degree + 1
                    );
                }
                if !(a.scale.is_finite() && a.scale > 0.0 && a.centre.is_finite()) {
                    bail!(
                        "{source}: [{key}] scale = {}: expected a positive number",
                        a.scale
                    );
                }
                if !(a.valid_min.is_finite() && a.valid_max.is_finite())
                    || a.valid_min > a.valid_max
                {
                    bail!(
                        "{source}: [{key}] valid_min {} is above valid_max {}",
                        a.valid_min,
                        a.valid_max
                    );
                }
            }
        }
        for (role, m) in &cal.pressure {
            if !super::pressure::ROLES.contains(&role.as_str()) {
                bail!(
                    "{source}: [pressure.{role}]: unknown pressure role (expected one of {})",
                    super::pressure::ROLES.join(", ")
                );
            }
            m.input_unit
                .parse::<Unit>()
                .map_err(|e| anyhow::anyhow!("{source}: [pressure.{role}] input_unit: {e}"))?;
        }
        Ok(cal)
    }

    /// The file's text: a comment header, then the TOML.
    pub fn to_toml(&self) -> String {
        let mut s = String::new();
        s.push_str(
            "# loadercal sensor calibration (schema 1), written by `loadercal fit-sensors`.\n",
        );
        s.push_str(&format!(
            "# Session: {} (channel map: {}).\n",
            self.session, self.channel_map
        ));
        if crate::log::synthetic::of_name(&self.session).is_synthetic() {
            s.push_str(
                "# The session is SYNTHETIC (made by `loadercal synth`), so is this calibration.\n",
            );
        }
        s.push_str(
            "# Angle fits: angle [deg] = sum_k coefficients_deg[k] * u^k, u = (x - centre) / scale,\n\
             # x the sensor output in input_unit; valid for valid_min - tolerance <= x <= valid_max + tolerance.\n\
             # Pressure maps: p [bar] = offset_bar + gain_bar_per_unit * x.\n",
        );
        s.push_str(&toml::to_string(self).expect("a calibration serialises"));
        s
    }
}

/// The canonical text of a machine's geometry: every point, length, cylinder
/// dimension and stop, one `key = value` line each in a fixed order, numbers in
/// Rust's shortest round-trip form. Masses and centres of gravity are left out, so a
/// mass-corrected machine keeps its calibrations.
pub fn geometry_text(m: &Machine) -> String {
    let r = &m.raw;
    let mut s = String::new();
    let mut p = |k: &str, v: &[Real]| {
        let vals: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
        s.push_str(&format!("{k} = [{}]\n", vals.join(", ")));
    };
    p("chassis.O", &r.chassis.O);
    p("chassis.A", &r.chassis.A);
    p("chassis.C", &r.chassis.C);
    p("boom.B", &r.boom.B);
    p("boom.E", &r.boom.E);
    p("boom.H", &r.boom.H);
    p("bellcrank.D", &r.bellcrank.D);
    p("bellcrank.F", &r.bellcrank.F);
    p("bucket.G", &r.bucket.G);
    p("bucket.edge", &r.bucket.edge);
    p("bucket.width", &[r.bucket.width]);
    p("link.length", &[r.link.length]);
    for (name, c) in [
        ("lift_cylinder", &r.lift_cylinder),
        ("tilt_cylinder", &r.tilt_cylinder),
    ] {
        p(&format!("{name}.count"), &[Real::from(c.count)]);
        p(&format!("{name}.closed_length"), &[c.closed_length]);
        p(&format!("{name}.stroke"), &[c.stroke]);
        p(&format!("{name}.bore"), &[c.bore]);
        p(&format!("{name}.rod"), &[c.rod]);
    }
    p("stops.bucket_dump_deg", &[r.stops.bucket_dump_deg]);
    p("stops.bucket_rollback_deg", &[r.stops.bucket_rollback_deg]);
    s
}

/// SHA-256 (lower-case hex) of `bytes`.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// The calibration file a result used and the SHA-256 of its bytes (JSON:
/// `{"file": ..., "sha256": ...}`), so a result names exactly what it applied.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
pub struct FileRef {
    pub file: String,
    pub sha256: String,
}

impl FileRef {
    /// Reads `path` and hashes it.
    pub fn of(path: &Path) -> anyhow::Result<FileRef> {
        let bytes = std::fs::read(path)
            .map_err(|e| anyhow::anyhow!("cannot read '{}': {e}", path.display()))?;
        Ok(FileRef {
            file: path.display().to_string(),
            sha256: sha256_hex(&bytes),
        })
    }
}

/// SHA-256 (lower-case hex) of [`geometry_text`].
pub fn geometry_hash(m: &Machine) -> String {
    let digest = Sha256::digest(geometry_text(m).as_bytes());
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hash_ignores_masses_and_cogs_but_not_geometry() {
        let m = Machine::reference();
        let h = geometry_hash(&m);
        assert_eq!(h.len(), 64);
        let mut raw = m.raw.clone();
        raw.bucket.mass -= 120.0;
        raw.bucket.cog = [0.45, 0.29];
        raw.boom.mass += 10.0;
        raw.link.mass = 0.0;
        raw.lift_cylinder.case_mass += 1.0;
        let heavier = Machine::from_raw(raw.clone(), "t").unwrap();
        assert_eq!(geometry_hash(&heavier), h);
        raw.boom.H[0] += 0.001;
        let moved = Machine::from_raw(raw, "t").unwrap();
        assert_ne!(geometry_hash(&moved), h);
    }

    #[test]
    fn sha256_of_a_known_text() {
        // FIPS 180-2 example: SHA-256("abc").
        let d = Sha256::digest(b"abc");
        let hex: String = d.iter().map(|b| format!("{b:02x}")).collect();
        assert_eq!(
            hex,
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad"
        );
    }
}
