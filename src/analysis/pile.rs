//! The work-pile digging-force model (docs/model.md §15): the bucket's cutting edge
//! moves through a linear pile along a trajectory (t, x, z, tilt) and five forces
//! act on the bucket: F1 penetration at the tip (Bekker, and the empirical formula
//! with K tuned to Bekker's peak), F2 under the floor (neglected), F3 = M(t) g the
//! payload, F4 friction on the floor while the material slides, and F5 the passive
//! earth pressure ahead of the bucket (standard Coulomb K_p).
//!
//! Frame: side view, x forward into the pile, z up; the pile's toe is the origin,
//! its face rises to the crest (l_p, h_p), its top is level beyond. Angles in rad
//! inside: zeta (the tilt command, bucket floor to the ground), kappa (direction of
//! the edge's motion, atan2(dz, dx)). Forces are magnitudes in N; SI throughout.
//!
//! Parameters come from a TOML file; the defaults are `calibrations/pile-default.toml`
//! (embedded), and a user file overrides any of its keys.
//!
//! Phases (docs/model.md names them; the boundaries are ours): crowding from entering the
//! pile to the sinkage-depth peak (the edge penetrates), filling from that peak until
//! the tilt command stops rising (the bucket tilts while moving through), rollback
//! from there until the edge leaves the pile upwards.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::math::{Real, deg, rad};

/// The bundled default parameters (a copy of `calibrations/pile-default.toml`).
pub const DEFAULT_TOML: &str = include_str!("../../calibrations/pile-default.toml");
/// The name the bundled parameters are reported under.
pub const DEFAULT_PATH: &str = "calibrations/pile-default.toml (built in)";
/// Depth below the surface within which the edge counts as on the surface (m).
pub const SURFACE_TOL_M: Real = 1e-6;

/// A bad parameter set or trajectory, named.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PileError {
    #[error("{file}: {message}")]
    Parse { file: String, message: String },
    /// The file could not be read (the message names it).
    #[error("{message}")]
    Io { file: String, message: String },
    #[error("{file}: missing key `{key}`")]
    Missing { file: String, key: String },
    #[error("{file}: key `{key}` = {value}: {expected}")]
    Invalid {
        file: String,
        key: String,
        value: String,
        expected: String,
    },
    #[error(
        "{file}: Coulomb passive coefficient K_p: negative radicand {radicand:.6} \
         (sin(phi + delta) sin(phi + i) / (sin(beta_w + delta) sin(beta_w + i)) with phi {phi_deg} deg, \
         delta {delta_deg} deg, beta_w {beta_w_deg} deg, i {i_deg} deg); no passive state for these angles"
    )]
    NegativeRadicand {
        file: String,
        radicand: Real,
        phi_deg: Real,
        delta_deg: Real,
        beta_w_deg: Real,
        i_deg: Real,
    },
    #[error(
        "{file}: Coulomb passive coefficient K_p: radicand {radicand:.6} >= 1 (phi {phi_deg} deg, delta {delta_deg} deg, \
         beta_w {beta_w_deg} deg, i {i_deg} deg): the passive wedge has no solution"
    )]
    NoPassiveState {
        file: String,
        radicand: Real,
        phi_deg: Real,
        delta_deg: Real,
        beta_w_deg: Real,
        i_deg: Real,
    },
    #[error(
        "{file}: key `passive.backfill_slope_deg` = {i_deg}: the backfill slope must be smaller than the friction angle \
         phi = {phi_deg} deg (a slope at or above phi has no passive state)"
    )]
    BackfillSlope {
        file: String,
        i_deg: Real,
        phi_deg: Real,
    },
    #[error("{file}: {message}")]
    Trajectory { file: String, message: String },
    #[error(
        "{file}: the trajectory never enters the pile (the edge is never below the pile surface at x >= 0)"
    )]
    NeverEnters { file: String },
    #[error(
        "{file}: the trajectory ends inside the pile: at t = {t_s} s (x = {x_m} m) the edge is {h_m} m below the \
         surface; it must leave the pile above the surface"
    )]
    EndsInside {
        file: String,
        t_s: Real,
        x_m: Real,
        h_m: Real,
    },
    #[error(
        "cannot tune the empirical K: the empirical F1 per unit K never exceeds zero (largest {peak} N)"
    )]
    NoEmpiricalPeak { peak: Real },
}

// ---------------------------------------------------------------------------
// Parameters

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
            toml::from_str::<toml::Table>(text).map_err(|e| PileError::Parse {
                file: file.into(),
                message: crate::input::toml_error(text, "", &e),
            })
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
        let need = |v: Option<Real>, key: &str| {
            v.ok_or_else(|| PileError::Missing {
                file: file.into(),
                key: key.into(),
            })
        };
        let bad = |key: &str, v: Real, expected: &str| PileError::Invalid {
            file: file.into(),
            key: key.into(),
            value: format!("{v}"),
            expected: expected.into(),
        };
        let positive = |v: Option<Real>, key: &str| -> Result<Real, PileError> {
            let v = need(v, key)?;
            if v.is_finite() && v > 0.0 {
                Ok(v)
            } else {
                Err(bad(key, v, "expected a positive number"))
            }
        };
        let finite = |v: Option<Real>, key: &str| -> Result<Real, PileError> {
            let v = need(v, key)?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(key, v, "expected a finite number"))
            }
        };
        // An angle in degrees inside an open (or half-open) interval, returned in rad.
        let angle = |v: Option<Real>,
                     key: &str,
                     lo: Real,
                     lo_closed: bool,
                     hi: Real|
         -> Result<Real, PileError> {
            let v = need(v, key)?;
            let above = if lo_closed { v >= lo } else { v > lo };
            if v.is_finite() && above && v < hi {
                Ok(rad(v))
            } else {
                let l = if lo_closed { "[" } else { "(" };
                Err(bad(
                    key,
                    v,
                    &format!("angle out of range: expected deg in {l}{lo}, {hi})"),
                ))
            }
        };
        if let Some(s) = raw.schema
            && s != 1
        {
            return Err(bad("schema", Real::from(s), "expected schema 1"));
        }
        let phi = angle(
            raw.material.friction_angle_deg,
            "material.friction_angle_deg",
            0.0,
            false,
            90.0,
        )?;
        let delta = angle(
            raw.passive.wall_friction_deg,
            "passive.wall_friction_deg",
            0.0,
            true,
            90.0,
        )?;
        if delta > phi {
            return Err(bad(
                "passive.wall_friction_deg",
                deg(delta),
                &format!(
                    "angle out of range: the wall friction may not exceed phi = {} deg",
                    deg(phi)
                ),
            ));
        }
        let beta = angle(
            raw.passive.wall_angle_deg,
            "passive.wall_angle_deg",
            0.0,
            false,
            180.0,
        )?;
        let i = angle(
            raw.passive.backfill_slope_deg,
            "passive.backfill_slope_deg",
            -90.0,
            false,
            90.0,
        )?;
        let k_p = coulomb_passive(phi, delta, beta, i).map_err(|e| e.in_file(file))?;
        let mu = need(raw.material.bucket_friction, "material.bucket_friction")?;
        if !(mu.is_finite() && mu >= 0.0) {
            return Err(bad(
                "material.bucket_friction",
                mu,
                "expected a friction coefficient >= 0",
            ));
        }
        let k_c = need(raw.bekker.k_c_kn_m2, "bekker.k_c_kn_m2")?;
        let k_phi = need(raw.bekker.k_phi_kn_m2, "bekker.k_phi_kn_m2")?;
        for (key, v) in [("bekker.k_c_kn_m2", k_c), ("bekker.k_phi_kn_m2", k_phi)] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(bad(key, v, "expected a modulus >= 0"));
            }
        }
        let tol = need(
            raw.checks.payload_rel_tolerance,
            "checks.payload_rel_tolerance",
        )?;
        if !(tol.is_finite() && tol >= 0.0) {
            return Err(bad(
                "checks.payload_rel_tolerance",
                tol,
                "expected a relative tolerance >= 0",
            ));
        }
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

    /// The tip's cross-section S = width x edge thickness (m^2).
    pub fn tip_area(&self) -> Real {
        self.width * self.edge_thickness
    }

    /// Bekker penetration force F1 = (k_c / b + k_phi) H^n S, b = half the edge thickness.
    pub fn f1_bekker(&self, h: Real) -> Real {
        if h <= 0.0 {
            return 0.0;
        }
        (self.k_c / (0.5 * self.edge_thickness) + self.k_phi) * h.powf(self.n) * self.tip_area()
    }

    /// Empirical penetration force per unit K: cos(kappa) rho H S g.
    pub fn f1_empirical_per_k(&self, h: Real, kappa: Real) -> Real {
        kappa.cos() * self.density * h * self.tip_area() * self.gravity
    }

    /// Passive force ahead of the bucket F5 = 0.5 K_p rho g H^2 width.
    pub fn f5(&self, h: Real) -> Real {
        0.5 * self.k_p * self.density * self.gravity * h * h * self.width
    }

    /// Floor friction while sliding F4 = mu F3 cos(zeta) + mu F5 cos(phi - zeta).
    pub fn f4(&self, f3: Real, f5: Real, zeta: Real) -> Real {
        self.bucket_friction * (f3 * zeta.cos() + f5 * (self.friction_angle - zeta).cos())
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

impl PileError {
    fn in_file(self, file: &str) -> PileError {
        let f = file.to_string();
        match self {
            PileError::NegativeRadicand {
                radicand,
                phi_deg,
                delta_deg,
                beta_w_deg,
                i_deg,
                ..
            } => PileError::NegativeRadicand {
                file: f,
                radicand,
                phi_deg,
                delta_deg,
                beta_w_deg,
                i_deg,
            },
            PileError::NoPassiveState {
                radicand,
                phi_deg,
                delta_deg,
                beta_w_deg,
                i_deg,
                ..
            } => PileError::NoPassiveState {
                file: f,
                radicand,
                phi_deg,
                delta_deg,
                beta_w_deg,
                i_deg,
            },
            PileError::BackfillSlope { i_deg, phi_deg, .. } => PileError::BackfillSlope {
                file: f,
                i_deg,
                phi_deg,
            },
            other => other,
        }
    }
}

/// Coulomb's passive earth-pressure coefficient for a wall at `beta_w` to the
/// horizontal (pi/2 = vertical), wall friction `delta` and backfill slope `i`
/// (all rad), friction angle `phi`:
///
/// K_p = sin^2(beta_w - phi) / ( sin^2(beta_w) sin(beta_w + delta)
///        [1 - sqrt( sin(phi + delta) sin(phi + i) / (sin(beta_w + delta) sin(beta_w + i)) )]^2 )
///
/// With beta_w = 90 deg, delta = 0, i = 0 it is Rankine's tan^2(45 deg + phi/2).
/// Errors: `BackfillSlope` for i >= phi, `NegativeRadicand`, `NoPassiveState` (radicand >= 1).
pub fn coulomb_passive(phi: Real, delta: Real, beta_w: Real, i: Real) -> Result<Real, PileError> {
    let named = |r: Real| (r, deg(phi), deg(delta), deg(beta_w), deg(i));
    if i >= phi {
        return Err(PileError::BackfillSlope {
            file: String::new(),
            i_deg: deg(i),
            phi_deg: deg(phi),
        });
    }
    let radicand =
        (phi + delta).sin() * (phi + i).sin() / ((beta_w + delta).sin() * (beta_w + i).sin());
    let (radicand, phi_deg, delta_deg, beta_w_deg, i_deg) = named(radicand);
    if !radicand.is_finite() || radicand < 0.0 {
        return Err(PileError::NegativeRadicand {
            file: String::new(),
            radicand,
            phi_deg,
            delta_deg,
            beta_w_deg,
            i_deg,
        });
    }
    if radicand >= 1.0 {
        return Err(PileError::NoPassiveState {
            file: String::new(),
            radicand,
            phi_deg,
            delta_deg,
            beta_w_deg,
            i_deg,
        });
    }
    let bracket = 1.0 - radicand.sqrt();
    let s = beta_w.sin();
    Ok((beta_w - phi).sin().powi(2) / (s * s * (beta_w + delta).sin() * bracket * bracket))
}

// ---------------------------------------------------------------------------
// Trajectory

/// The edge's path: time (s), position (m) and tilt command zeta (rad) per sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Trajectory {
    /// Where it came from (file name or a description of the default).
    pub source: String,
    pub t: Vec<Real>,
    pub x: Vec<Real>,
    pub z: Vec<Real>,
    pub tilt: Vec<Real>,
}

impl Trajectory {
    /// The default: z = h_p (x / l_p)^2 from the toe to the crest at the constant
    /// horizontal speed, the tilt ramping linearly from its start to its end value
    /// over the ramp time and holding after; one sample per `sample` s plus the end.
    pub fn default_for(p: &Params) -> Trajectory {
        let duration = p.pile_depth / p.speed;
        let steps = ((duration / p.sample) - 1e-9).ceil().max(1.0) as usize;
        let mut tr = Trajectory {
            source: "default parabola toe -> crest (docs/model.md §15)".into(),
            t: Vec::with_capacity(steps + 1),
            x: Vec::with_capacity(steps + 1),
            z: Vec::with_capacity(steps + 1),
            tilt: Vec::with_capacity(steps + 1),
        };
        for k in 0..=steps {
            let t = if k == steps {
                duration
            } else {
                k as Real * p.sample
            };
            let x = if k == steps {
                p.pile_depth
            } else {
                p.speed * t
            };
            let u = x / p.pile_depth;
            tr.t.push(t);
            tr.x.push(x);
            tr.z.push(p.pile_height * u * u);
            tr.tilt
                .push(p.tilt_start + (p.tilt_end - p.tilt_start) * (t / p.tilt_ramp).min(1.0));
        }
        tr
    }

    /// Reads a CSV with a header naming the columns `t`, `x`, `z`, `tilt`, each with
    /// its unit in brackets (`t [s]`, `x [m]`, `z [mm]`, `tilt [deg]`, ...; any order,
    /// other columns ignored). Time must increase strictly.
    pub fn from_csv(text: &str, file: &str) -> Result<Trajectory, PileError> {
        let err = |message: String| PileError::Trajectory {
            file: file.into(),
            message,
        };
        let mut rdr = csv::ReaderBuilder::new()
            .has_headers(true)
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let headers = rdr
            .headers()
            .map_err(|e| err(format!("cannot read the header: {e}")))?
            .clone();
        let wanted = [
            ("t", crate::units::Quantity::Time, "t [s]"),
            ("x", crate::units::Quantity::Length, "x [m]"),
            ("z", crate::units::Quantity::Length, "z [m]"),
            ("tilt", crate::units::Quantity::Angle, "tilt [rad]"),
        ];
        let mut cols = Vec::new();
        for (name, quantity, example) in wanted {
            let found = headers
                .iter()
                .enumerate()
                .find(|(_, h)| header_name(h).eq_ignore_ascii_case(name));
            let Some((idx, h)) = found else {
                let have: Vec<&str> = headers.iter().collect();
                return Err(err(format!(
                    "no column `{name}` in the header (have: {}); expected e.g. `{example}`",
                    have.join(", ")
                )));
            };
            let Some(unit_text) = header_unit(h) else {
                return Err(err(format!(
                    "column {} (`{h}`) has no unit; write e.g. `{example}`",
                    idx + 1
                )));
            };
            let unit: crate::units::Unit =
                unit_text.parse().map_err(|e: crate::units::UnknownUnit| {
                    err(format!("column {} (`{h}`): {e}", idx + 1))
                })?;
            if unit.quantity() != quantity {
                return Err(err(format!(
                    "column {} (`{h}`): unit {unit} is not a {quantity:?} unit; expected e.g. `{example}`",
                    idx + 1
                )));
            }
            cols.push((idx, unit.to_si(), h.to_string()));
        }
        let mut tr = Trajectory {
            source: file.into(),
            t: vec![],
            x: vec![],
            z: vec![],
            tilt: vec![],
        };
        for (r, rec) in rdr.records().enumerate() {
            let row = r + 1;
            let rec = rec.map_err(|e| err(format!("row {row}: {e}")))?;
            let line = rec.position().map(|p| p.line()).unwrap_or(row as u64 + 1);
            let mut vals = [0.0; 4];
            for (k, (idx, factor, h)) in cols.iter().enumerate() {
                let cell = rec.get(*idx).unwrap_or("");
                let v: Real = cell.parse().map_err(|_| {
                    err(format!(
                        "row {row} (line {line}), column `{h}`: expected a number, found \"{cell}\""
                    ))
                })?;
                if !v.is_finite() {
                    return Err(err(format!(
                        "row {row} (line {line}), column `{h}`: expected a finite number, found \"{cell}\""
                    )));
                }
                vals[k] = v * factor;
            }
            if let Some(&prev) = tr.t.last()
                && vals[0] <= prev
            {
                return Err(err(format!(
                    "row {row} (line {line}), column `{}`: time {} s does not increase (previous row {prev} s)",
                    cols[0].2, vals[0]
                )));
            }
            tr.t.push(vals[0]);
            tr.x.push(vals[1]);
            tr.z.push(vals[2]);
            tr.tilt.push(vals[3]);
        }
        if tr.t.len() < 2 {
            return Err(err(format!(
                "expected at least 2 rows of samples, found {}",
                tr.t.len()
            )));
        }
        Ok(tr)
    }

    pub fn len(&self) -> usize {
        self.t.len()
    }

    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// `tilt [rad]` -> `tilt`.
fn header_name(h: &str) -> &str {
    h.split('[').next().unwrap_or(h).trim()
}

/// `tilt [rad]` -> `rad`.
fn header_unit(h: &str) -> Option<&str> {
    let open = h.find('[')?;
    let close = h[open..].find(']')? + open;
    Some(h[open + 1..close].trim()).filter(|u| !u.is_empty())
}

// ---------------------------------------------------------------------------
// Simulation

/// A digging phase of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Not in the pile (before entering or after leaving).
    Outside,
    Crowding,
    Filling,
    Rollback,
}

impl Phase {
    pub fn label(self) -> &'static str {
        match self {
            Phase::Outside => "outside",
            Phase::Crowding => "crowding",
            Phase::Filling => "filling",
            Phase::Rollback => "rollback",
        }
    }
}

/// Per-sample results (all vectors as long as the trajectory).
#[derive(Debug, Clone)]
pub struct Run {
    pub t: Vec<Real>,
    pub x: Vec<Real>,
    pub z: Vec<Real>,
    /// zeta, the tilt command (rad).
    pub tilt: Vec<Real>,
    /// Pile surface height above the edge's x (m).
    pub surface: Vec<Real>,
    /// Sinkage depth H (m).
    pub h: Vec<Real>,
    /// Direction of motion kappa (rad), central differences.
    pub kappa: Vec<Real>,
    /// Horizontal speed relative to the pile (m/s), central differences.
    pub xdot: Vec<Real>,
    /// The material slides on the floor: xdot > 0 inside the pile.
    pub sliding: Vec<bool>,
    pub f1_bekker: Vec<Real>,
    pub f1_empirical: Vec<Real>,
    /// Area between the pile surface and the edge path swept so far (m^2).
    pub area: Vec<Real>,
    /// M(t) = rho width area (kg).
    pub mass: Vec<Real>,
    pub f3: Vec<Real>,
    pub f4: Vec<Real>,
    pub f5: Vec<Real>,
    pub phase: Vec<Phase>,
    pub summary: Summary,
}

/// Start and end of a phase (s); absent when the phase is empty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    pub start_s: Real,
    pub end_s: Real,
}

/// The three phases' time spans.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Phases {
    pub crowding: Option<Span>,
    pub filling: Option<Span>,
    pub rollback: Option<Span>,
}

/// The numbers a run is summarised by (JSON keys carry their units).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    pub params: String,
    pub trajectory: String,
    pub samples: usize,
    pub duration_s: Real,
    pub entry_t_s: Real,
    pub exit_t_s: Real,
    pub h_max_m: Real,
    pub h_max_t_s: Real,
    pub f1_bekker_peak_n: Real,
    pub f1_bekker_peak_t_s: Real,
    pub f1_empirical_k: Real,
    pub f1_empirical_peak_n: Real,
    pub f1_empirical_peak_t_s: Real,
    pub f3_final_n: Real,
    pub mass_final_kg: Real,
    pub f4_peak_n: Real,
    pub f4_peak_t_s: Real,
    pub f5_peak_n: Real,
    pub f5_peak_t_s: Real,
    pub k_p: Real,
    /// Area of the closed outline edge path + pile surface (shoelace), m^2.
    pub area_m2: Real,
    pub volume_m3: Real,
    /// area x width x rho x g.
    pub payload_check_n: Real,
    /// (F3(end) - payload_check) / payload_check.
    pub payload_check_rel_diff: Real,
    pub payload_check_rel_tolerance: Real,
    pub payload_check_ok: bool,
    pub phases: Phases,
}

/// Runs the model along `tr`. Refuses a trajectory that never enters the pile or
/// ends below the surface.
pub fn simulate(p: &Params, tr: &Trajectory) -> Result<Run, PileError> {
    let n = tr.len();
    if n < 2 {
        return Err(PileError::Trajectory {
            file: tr.source.clone(),
            message: format!("expected at least 2 samples, found {n}"),
        });
    }
    let surface: Vec<Real> = tr.x.iter().map(|&x| p.surface(x)).collect();
    let h: Vec<Real> = (0..n).map(|k| p.sinkage(tr.x[k], tr.z[k])).collect();
    let inside = |k: usize| h[k] > 0.0;
    let Some(first) = (0..n).find(|&k| inside(k)) else {
        return Err(PileError::NeverEnters {
            file: tr.source.clone(),
        });
    };
    let last = (0..n).rev().find(|&k| inside(k)).unwrap_or(first);
    if h[n - 1] > SURFACE_TOL_M {
        return Err(PileError::EndsInside {
            file: tr.source.clone(),
            t_s: tr.t[n - 1],
            x_m: tr.x[n - 1],
            h_m: h[n - 1],
        });
    }

    // Central differences (one-sided at the ends).
    let diff = |v: &[Real], k: usize| -> (Real, Real) {
        let (a, b) = if k == 0 {
            (0, 1)
        } else if k == n - 1 {
            (n - 2, n - 1)
        } else {
            (k - 1, k + 1)
        };
        (v[b] - v[a], tr.t[b] - tr.t[a])
    };
    let mut kappa = Vec::with_capacity(n);
    let mut xdot = Vec::with_capacity(n);
    for k in 0..n {
        let (dx, dt) = diff(&tr.x, k);
        let (dz, _) = diff(&tr.z, k);
        let prev = kappa.last().copied().unwrap_or(0.0);
        kappa.push(if dx == 0.0 && dz == 0.0 {
            prev
        } else {
            dz.atan2(dx)
        });
        xdot.push(dx / dt);
    }
    let sliding: Vec<bool> = (0..n).map(|k| inside(k) && xdot[k] > 0.0).collect();

    // Swept area: trapezoids of H over x, cut at the surface crossings.
    let gap = |k: usize| p.surface(tr.x[k]) - tr.z[k];
    let mut area = vec![0.0; n];
    for k in 1..n {
        let dx = tr.x[k] - tr.x[k - 1];
        let (g0, g1) = (gap(k - 1), gap(k));
        let both_in_x = tr.x[k - 1] >= 0.0 && tr.x[k] >= 0.0;
        let piece = if both_in_x && (g0 > 0.0) != (g1 > 0.0) {
            // The edge crosses the surface inside this step: only the part below counts.
            let s = g0 / (g0 - g1);
            if g0 > 0.0 {
                0.5 * g0 * s * dx
            } else {
                0.5 * g1 * (1.0 - s) * dx
            }
        } else {
            0.5 * (h[k - 1] + h[k]) * dx
        };
        area[k] = area[k - 1] + piece;
    }
    let mass: Vec<Real> = area.iter().map(|a| p.density * p.width * a).collect();
    let f3: Vec<Real> = mass.iter().map(|m| m * p.gravity).collect();
    let f1_bekker: Vec<Real> = h.iter().map(|&h| p.f1_bekker(h)).collect();
    let per_k: Vec<Real> = (0..n)
        .map(|k| {
            if inside(k) {
                p.f1_empirical_per_k(h[k], kappa[k])
            } else {
                0.0
            }
        })
        .collect();
    let (per_k_peak, _) = peak(&per_k);
    let (b_peak, b_at) = peak(&f1_bekker);
    if per_k_peak <= 0.0 {
        return Err(PileError::NoEmpiricalPeak { peak: per_k_peak });
    }
    let k_emp = b_peak / per_k_peak;
    let f1_empirical: Vec<Real> = per_k.iter().map(|v| k_emp * v).collect();
    let f5: Vec<Real> = h.iter().map(|&h| p.f5(h)).collect();
    let f4: Vec<Real> = (0..n)
        .map(|k| {
            if sliding[k] {
                p.f4(f3[k], f5[k], tr.tilt[k])
            } else {
                0.0
            }
        })
        .collect();

    // Phases.
    let (h_max, h_at) = peak(&h);
    let rising_until = (h_at..last)
        .rev()
        .find(|&k| tr.tilt[k + 1] > tr.tilt[k])
        .map(|k| k + 1)
        .unwrap_or(h_at);
    let phase: Vec<Phase> = (0..n)
        .map(|k| {
            if k < first || k > last || !inside(k) {
                Phase::Outside
            } else if k < h_at {
                Phase::Crowding
            } else if k < rising_until {
                Phase::Filling
            } else {
                Phase::Rollback
            }
        })
        .collect();
    // The sample before entering and after leaving close the spans (H = 0 there).
    // Entry and exit times: where the edge crosses the surface between the bounding
    // samples (linear in the gap surface - z), else the bounding sample's time.
    let cross_t = |a: usize, b: usize| -> Real {
        let (ga, gb) = (gap(a), gap(b));
        if tr.x[a] >= 0.0 && tr.x[b] >= 0.0 && ga != gb && (ga > 0.0) != (gb > 0.0) {
            tr.t[a] + ga / (ga - gb) * (tr.t[b] - tr.t[a])
        } else if h[a] > 0.0 {
            tr.t[b]
        } else {
            tr.t[a]
        }
    };
    let t_in = if first == 0 {
        tr.t[0]
    } else {
        cross_t(first - 1, first)
    };
    let t_out = if last + 1 >= n {
        tr.t[n - 1]
    } else {
        cross_t(last, last + 1)
    };
    let span = |a: Real, b: Real| {
        if b > a {
            Some(Span {
                start_s: a,
                end_s: b,
            })
        } else {
            None
        }
    };
    let phases = Phases {
        crowding: span(t_in, tr.t[h_at]),
        filling: span(tr.t[h_at], tr.t[rising_until]),
        rollback: span(tr.t[rising_until], t_out),
    };

    let outline = outline_area(p, tr, first, last);
    let volume = outline * p.width;
    let check = volume * p.density * p.gravity;
    let f3_final = f3[n - 1];
    let rel = if check != 0.0 {
        (f3_final - check) / check
    } else {
        Real::INFINITY
    };
    let (e_peak, e_at) = peak(&f1_empirical);
    let (f4_peak, f4_at) = peak(&f4);
    let (f5_peak, f5_at) = peak(&f5);
    let summary = Summary {
        params: p.source.clone(),
        trajectory: tr.source.clone(),
        samples: n,
        duration_s: tr.t[n - 1] - tr.t[0],
        entry_t_s: t_in,
        exit_t_s: t_out,
        h_max_m: h_max,
        h_max_t_s: tr.t[h_at],
        f1_bekker_peak_n: b_peak,
        f1_bekker_peak_t_s: tr.t[b_at],
        f1_empirical_k: k_emp,
        f1_empirical_peak_n: e_peak,
        f1_empirical_peak_t_s: tr.t[e_at],
        f3_final_n: f3_final,
        mass_final_kg: mass[n - 1],
        f4_peak_n: f4_peak,
        f4_peak_t_s: tr.t[f4_at],
        f5_peak_n: f5_peak,
        f5_peak_t_s: tr.t[f5_at],
        k_p: p.k_p,
        area_m2: outline,
        volume_m3: volume,
        payload_check_n: check,
        payload_check_rel_diff: rel,
        payload_check_rel_tolerance: p.payload_rel_tolerance,
        payload_check_ok: rel.abs() <= p.payload_rel_tolerance,
        phases,
    };
    Ok(Run {
        t: tr.t.clone(),
        x: tr.x.clone(),
        z: tr.z.clone(),
        tilt: tr.tilt.clone(),
        surface,
        h,
        kappa,
        xdot,
        sliding,
        f1_bekker,
        f1_empirical,
        area,
        mass,
        f3,
        f4,
        f5,
        phase,
        summary,
    })
}

/// Largest value and its first index.
fn peak(v: &[Real]) -> (Real, usize) {
    let mut best = (Real::NEG_INFINITY, 0);
    for (k, &x) in v.iter().enumerate() {
        if x > best.0 {
            best = (x, k);
        }
    }
    best
}

/// Area of the closed outline: the edge path from where it enters the pile to where
/// it leaves (crossings interpolated), then back along the pile surface (toe and
/// crest corners included), by the shoelace formula. Positive when the path runs
/// forward below the surface.
pub fn outline_area(p: &Params, tr: &Trajectory, first: usize, last: usize) -> Real {
    let n = tr.len();
    let gap = |k: usize| p.surface(tr.x[k]) - tr.z[k];
    let crossing = |a: usize, b: usize| -> (Real, Real) {
        let (ga, gb) = (gap(a), gap(b));
        let s = if ga == gb { 0.0 } else { ga / (ga - gb) };
        (
            tr.x[a] + s * (tr.x[b] - tr.x[a]),
            tr.z[a] + s * (tr.z[b] - tr.z[a]),
        )
    };
    let mut poly: Vec<(Real, Real)> = Vec::new();
    if first > 0 && tr.x[first - 1] >= 0.0 {
        poly.push(crossing(first - 1, first));
    } else if first > 0 {
        poly.push((tr.x[first - 1], tr.z[first - 1]));
    }
    poly.extend((first..=last).map(|k| (tr.x[k], tr.z[k])));
    if last + 1 < n {
        poly.push(crossing(last, last + 1));
    }
    // Back along the surface from the exit x to the entry x.
    let (x_end, x_start) = (poly[poly.len() - 1].0, poly[0].0);
    poly.push((x_end, p.surface(x_end)));
    let corners = if x_end >= x_start {
        [p.pile_depth, 0.0]
    } else {
        [0.0, p.pile_depth]
    };
    for corner in corners {
        if (x_start.min(x_end)..x_start.max(x_end)).contains(&corner) && corner != x_end {
            poly.push((corner, p.surface(corner)));
        }
    }
    poly.push((x_start, p.surface(x_start)));
    let mut twice = 0.0;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        twice += a.0 * b.1 - b.0 * a.1;
    }
    0.5 * twice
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

    #[test]
    fn the_outline_of_the_default_path_is_a_sixth_of_the_box() {
        // Area between z = h_p x / l_p and z = h_p (x / l_p)^2 over 0..l_p:
        // h_p l_p (1/2 - 1/3) = h_p l_p / 6 = 3 * 1.5 / 6 = 0.75 m^2.
        let p = Params::default_params().unwrap();
        let tr = Trajectory::default_for(&p);
        let a = outline_area(&p, &tr, 1, tr.len() - 2);
        assert_relative_eq!(a, 0.75, max_relative = 1e-6);
    }
}
