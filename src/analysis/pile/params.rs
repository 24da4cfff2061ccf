//! The pile's parameter file (docs/model.md §15): the bundled defaults
//! (`calibrations/pile-default.toml`) overridden key by key by a user file, read
//! through raw serde types (unknown keys refused with their line) into validated
//! [`Params`] in SI (angles in rad, Bekker moduli in N/m^(n+1) and N/m^(n+2)); and
//! the pile's geometry: the surface height and the sinkage depth (m, x forward
//! from the toe, z up).

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::soil::coulomb_passive;
use super::{DEFAULT_PATH, DEFAULT_TOML, PileError};
use crate::machine::BadKey;
use crate::math::{Real, deg, rad};

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawParams {
    schema: Option<u32>,
    gravity_m_s2: Option<Real>,
    #[serde(default)]
    pile: RawPile,
    #[serde(default)]
    bucket: RawBucket,
    #[serde(default)]
    material: RawMaterial,
    #[serde(default)]
    bekker: RawBekker,
    #[serde(default)]
    passive: RawPassive,
    #[serde(default)]
    trajectory: RawTrajectory,
    #[serde(default)]
    checks: RawChecks,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPile {
    height_m: Option<Real>,
    depth_m: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawBucket {
    width_m: Option<Real>,
    edge_thickness_m: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    density_kg_m3: Option<Real>,
    friction_angle_deg: Option<Real>,
    bucket_friction: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawBekker {
    k_c_kn_m2: Option<Real>,
    k_phi_kn_m2: Option<Real>,
    n: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawPassive {
    wall_angle_deg: Option<Real>,
    wall_friction_deg: Option<Real>,
    backfill_slope_deg: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawTrajectory {
    speed_m_s: Option<Real>,
    tilt_start_rad: Option<Real>,
    tilt_end_rad: Option<Real>,
    tilt_ramp_s: Option<Real>,
    sample_s: Option<Real>,
}

#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
struct RawChecks {
    payload_rel_tolerance: Option<Real>,
}

/// Validated parameters, SI (angles in rad, Bekker moduli in N/m^(n+1) and N/m^(n+2)).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Params {
    /// Where they came from (for messages and reports).
    pub source: String,
    pub gravity: Real,
    /// h_p, l_p.
    pub pile_height: Real,
    pub pile_depth: Real,
    pub width: Real,
    pub edge_thickness: Real,
    pub density: Real,
    /// phi.
    pub friction_angle: Real,
    /// mu.
    pub bucket_friction: Real,
    pub k_c: Real,
    pub k_phi: Real,
    pub n: Real,
    /// beta_w, delta, i.
    pub wall_angle: Real,
    pub wall_friction: Real,
    pub backfill_slope: Real,
    pub speed: Real,
    pub tilt_start: Real,
    pub tilt_end: Real,
    pub tilt_ramp: Real,
    pub sample: Real,
    pub payload_rel_tolerance: Real,
    /// Coulomb K_p of the angles above.
    pub k_p: Real,
}

impl Params {
    /// The bundled defaults.
    pub fn default_params() -> Result<Params, PileError> {
        Params::from_toml(None)
    }

    /// The defaults overridden by the file at `path` (if any).
    pub fn load(path: Option<&Path>) -> Result<Params, PileError> {
        match path {
            None => Params::from_toml(None),
            Some(p) => {
                let file = p.display().to_string();
                let text = crate::input::read_text(p, "the pile parameters").map_err(|e| {
                    PileError::Io {
                        file: file.clone(),
                        message: e.to_string(),
                    }
                })?;
                Params::from_toml(Some((&text, &file)))
            }
        }
    }

    /// The defaults overridden by `user` = (TOML text, file name for messages).
    pub fn from_toml(user: Option<(&str, &str)>) -> Result<Params, PileError> {
        let parse = |text: &str, file: &str| -> Result<toml::Table, PileError> {
            // Deserialise into the raw type first: unknown keys and wrong types get
            // toml's message with line and column.
            toml::from_str::<RawParams>(text).map_err(|e| PileError::Parse {
                file: file.into(),
                message: crate::input::toml_error(text, "", &e),
            })?;
            let t = toml::from_str::<toml::Table>(text).map_err(|e| PileError::Parse {
                file: file.into(),
                message: crate::input::toml_error(text, "", &e),
            })?;
            // Numbers at the door (issue 18): NaN, inf and 1e308 name their key.
            if let Some((key, x)) = crate::limits::bad_number(&toml::Value::Table(t.clone()), "") {
                return Err(PileError::Invalid(BadKey {
                    file: file.into(),
                    key,
                    value: format!("{x:e}"),
                    expected: format!(
                        "expected a finite number of magnitude at most {:e}",
                        crate::limits::MAX_MAGNITUDE
                    ),
                }));
            }
            Ok(t)
        };
        let mut table = parse(DEFAULT_TOML, DEFAULT_PATH)?;
        let file = match user {
            None => DEFAULT_PATH.to_string(),
            Some((text, file)) => {
                merge(&mut table, parse(text, file)?);
                file.to_string()
            }
        };
        let raw: RawParams = table
            .try_into()
            .map_err(|e: toml::de::Error| PileError::Parse {
                file: file.clone(),
                message: e.to_string(),
            })?;
        Params::from_raw(&raw, &file)
    }

    fn from_raw(raw: &RawParams, file: &str) -> Result<Params, PileError> {
        let keys = Keys { file };
        if let Some(s) = raw.schema
            && s != 1
        {
            return Err(keys.bad("schema", Real::from(s), "expected schema 1"));
        }
        let (phi, delta, beta, i) = keys.passive_angles(raw)?;
        let k_p = coulomb_passive(phi, delta, beta, i).map_err(|e| e.in_file(file))?;
        let mu = keys.need(raw.material.bucket_friction, "material.bucket_friction")?;
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(keys.bad(
                "material.bucket_friction",
                mu,
                "expected a friction coefficient >= 0",
            ));
        }
        let k_c = keys.need(raw.bekker.k_c_kn_m2, "bekker.k_c_kn_m2")?;
        let k_phi = keys.need(raw.bekker.k_phi_kn_m2, "bekker.k_phi_kn_m2")?;
        for (key, v) in [("bekker.k_c_kn_m2", k_c), ("bekker.k_phi_kn_m2", k_phi)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(keys.bad(key, v, "expected a modulus >= 0"));
            }
        }
        let tol = keys.need(
            raw.checks.payload_rel_tolerance,
            "checks.payload_rel_tolerance",
        )?;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(keys.bad(
                "checks.payload_rel_tolerance",
                tol,
                "expected a relative tolerance >= 0",
            ));
        }
        let positive = |v, key| keys.positive(v, key);
        let finite = |v, key| keys.finite(v, key);
        Ok(Params {
            source: file.into(),
            gravity: positive(raw.gravity_m_s2, "gravity_m_s2")?,
            pile_height: positive(raw.pile.height_m, "pile.height_m")?,
            pile_depth: positive(raw.pile.depth_m, "pile.depth_m")?,
            width: positive(raw.bucket.width_m, "bucket.width_m")?,
            edge_thickness: positive(raw.bucket.edge_thickness_m, "bucket.edge_thickness_m")?,
            density: positive(raw.material.density_kg_m3, "material.density_kg_m3")?,
            friction_angle: phi,
            bucket_friction: mu,
            k_c: k_c * 1e3,
            k_phi: k_phi * 1e3,
            n: positive(raw.bekker.n, "bekker.n")?,
            wall_angle: beta,
            wall_friction: delta,
            backfill_slope: i,
            speed: positive(raw.trajectory.speed_m_s, "trajectory.speed_m_s")?,
            tilt_start: finite(raw.trajectory.tilt_start_rad, "trajectory.tilt_start_rad")?,
            tilt_end: finite(raw.trajectory.tilt_end_rad, "trajectory.tilt_end_rad")?,
            tilt_ramp: positive(raw.trajectory.tilt_ramp_s, "trajectory.tilt_ramp_s")?,
            sample: positive(raw.trajectory.sample_s, "trajectory.sample_s")?,
            payload_rel_tolerance: tol,
            k_p,
        })
    }

    /// Height of the pile surface at `x` (0 before the toe, level beyond the crest).
    pub fn surface(&self, x: Real) -> Real {
        if x <= 0.0 {
            0.0
        } else if x >= self.pile_depth {
            self.pile_height
        } else {
            self.pile_height * x / self.pile_depth
        }
    }

    /// Sinkage depth at an edge position: surface above the edge, 0 outside the pile.
    pub fn sinkage(&self, x: Real, z: Real) -> Real {
        if x < 0.0 {
            0.0
        } else {
            (self.surface(x) - z).max(0.0)
        }
    }
}

/// The checks of one parameter file's keys; errors name the file and the key.
struct Keys<'a> {
    file: &'a str,
}

impl Keys<'_> {
    fn need(&self, v: Option<Real>, key: &str) -> Result<Real, PileError> {
        v.ok_or_else(|| PileError::Missing {
            file: self.file.into(),
            key: key.into(),
        })
    }

    fn bad(&self, key: &str, v: Real, expected: &str) -> PileError {
        PileError::Invalid(BadKey {
            file: self.file.into(),
            key: key.into(),
            value: format!("{v}"),
            expected: expected.into(),
        })
    }

    fn positive(&self, v: Option<Real>, key: &str) -> Result<Real, PileError> {
        let v = self.need(v, key)?;
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(self.bad(key, v, "expected a positive number"))
        }
    }

    fn finite(&self, v: Option<Real>, key: &str) -> Result<Real, PileError> {
        let v = self.need(v, key)?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.bad(key, v, "expected a finite number"))
        }
    }

    /// An angle in degrees inside an open (or half-open) interval, returned in rad.
    fn angle(
        &self,
        v: Option<Real>,
        key: &str,
        lo: Real,
        lo_closed: bool,
        hi: Real,
    ) -> Result<Real, PileError> {
        let v = self.need(v, key)?;
        let above = if lo_closed { v >= lo } else { v > lo };
        if v.is_finite() && above && v < hi {
            Ok(rad(v))
        } else {
            let l = if lo_closed { "[" } else { "(" };
            Err(self.bad(
                key,
                v,
                &format!("angle out of range: expected deg in {l}{lo}, {hi})"),
            ))
        }
    }

    /// (phi, delta, beta_w, i) in rad: the friction angle, the wall friction (at most
    /// phi), the wall angle and the backfill slope.
    fn passive_angles(&self, raw: &RawParams) -> Result<(Real, Real, Real, Real), PileError> {
        let phi = self.angle(
            raw.material.friction_angle_deg,
            "material.friction_angle_deg",
            0.0,
            false,
            90.0,
        )?;
        let delta = self.angle(
            raw.passive.wall_friction_deg,
            "passive.wall_friction_deg",
            0.0,
            true,
            90.0,
        )?;
        if delta > phi {
            return Err(self.bad(
                "passive.wall_friction_deg",
                deg(delta),
                &format!(
                    "angle out of range: the wall friction may not exceed phi = {} deg",
                    deg(phi)
                ),
            ));
        }
        let beta = self.angle(
            raw.passive.wall_angle_deg,
            "passive.wall_angle_deg",
            0.0,
            false,
            180.0,
        )?;
        let i = self.angle(
            raw.passive.backfill_slope_deg,
            "passive.backfill_slope_deg",
            -90.0,
            false,
            90.0,
        )?;
        Ok((phi, delta, beta, i))
    }
}

/// Puts every key of `over` into `base`, descending into tables.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_bundled_defaults_load_with_every_key() {
        let p = Params::default_params().unwrap();
        assert_eq!(p.pile_height, 3.0);
        assert_eq!(p.k_c, 5270.0);
        // Rankine for the level default: tan^2(45 + 15 deg) = tan^2(60 deg) = 3.
        assert_relative_eq!(p.k_p, 3.0, max_relative = 1e-12);
    }

    #[test]
    fn a_user_file_overrides_single_keys() {
        let p = Params::from_toml(Some(("[pile]\nheight_m = 2.0\n", "mine.toml"))).unwrap();
        assert_eq!((p.pile_height, p.pile_depth), (2.0, 1.5));
        assert_eq!(p.source, "mine.toml");
    }

    #[test]
    fn unknown_keys_are_refused_with_their_line() {
        let e = Params::from_toml(Some(("[pile]\nhight_m = 2.0\n", "mine.toml")))
            .unwrap_err()
            .to_string();
        assert!(
            e.starts_with("mine.toml: ") && e.contains("hight_m") && e.contains("line 2"),
            "{e}"
        );
    }
}
