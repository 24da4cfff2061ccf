//! The cutting edge's path through the pile (docs/model.md §15): time (s), edge
//! position x forward from the toe and z up (m), and the tilt command zeta (rad,
//! bucket floor to the ground), per sample; the default parabola from toe to crest
//! or a CSV whose header gives each column's unit.

use super::{Params, PileError};
use crate::math::Real;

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
