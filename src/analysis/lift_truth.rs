//! The lifts weighed in motion (`payload --dynamics`, [`Lift`]) against the truth
//! `synth-dynamics` wrote beside a SYNTHETIC loading log (`<stem>.truth.csv`: lift,
//! `start [s]`, `end [s]`, `payload [kg]`, `cog x [m]`, `cog z [m]`, `inertia [kg m^2]`): per
//! truth lift its mass, the in-motion and the quasi-static payload, their errors in kg
//! and in % of the reading, u (k = 1) and whether the truth lies within 2 u; whether
//! the error is within the limits max(1 % of reading, 20 kg) and
//! max(0.5 %, 10 kg) (docs/model.md §18).
//!
//! The truth comes from the file alone, never from the estimator. A truth lift is
//! matched by time: the first unused lift whose [start, end] overlaps the truth's.
//! Units: kg, s; error = payload - truth, its percentage of the reading.

use std::path::Path;

use anyhow::{Context, bail};
use serde::Serialize;

use crate::analysis::lifts::Lift;
use crate::math::Real;

/// The limits a lift's in-motion error is counted against: within
/// max(`pct` % of reading, `kg`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Limit {
    pub pct: Real,
    pub kg: Real,
}

/// The limit every lift must meet, and the one most must meet.
pub const LIMIT: Limit = Limit { pct: 1.0, kg: 20.0 };
pub const FINE: Limit = Limit { pct: 0.5, kg: 10.0 };

impl Limit {
    /// |error| within max(pct % of `reading`, kg).
    pub fn holds(&self, error_kg: Real, reading_kg: Real) -> bool {
        error_kg.abs() <= (0.01 * self.pct * reading_kg.abs()).max(self.kg)
    }
}

/// One truth lift of the file.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TruthLift {
    pub lift: usize,
    pub start_s: Real,
    pub end_s: Real,
    pub payload_kg: Real,
}

/// One truth lift against what was weighed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LiftRow {
    pub lift: usize,
    /// The matched lift's start and end (s; None when not found).
    pub start_s: Option<Real>,
    pub end_s: Option<Real>,
    pub truth_kg: Real,
    /// In motion (friction and inertia corrected).
    pub payload_kg: Option<Real>,
    pub error_kg: Option<Real>,
    /// 100 (payload - truth) / payload.
    pub error_pct_of_reading: Option<Real>,
    pub payload_u_kg: Option<Real>,
    /// |error| <= 2 u (k = 1).
    pub within_2u: Option<bool>,
    /// Within max(1 % of reading, 20 kg).
    pub within_1pct_20kg: Option<bool>,
    /// Within max(0.5 % of reading, 10 kg).
    pub within_half_pct_10kg: Option<bool>,
    /// The CoG-independent static estimate over the same window.
    pub quasi_static_kg: Option<Real>,
    pub quasi_static_error_kg: Option<Real>,
    pub quasi_static_error_pct_of_reading: Option<Real>,
    /// `weighed`, the rejection reason, or `not_found`.
    pub status: String,
}

/// The table and its counts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LiftTruthCheck {
    pub note: &'static str,
    /// The truth file (as found).
    pub file: String,
    pub lifts: usize,
    pub weighed: usize,
    pub within_2u: usize,
    pub within_1pct_20kg: usize,
    pub within_half_pct_10kg: usize,
    /// Truth lifts not weighed within max(1 %, 20 kg) (not found, rejected or off).
    pub outside_1pct_20kg: usize,
    pub max_abs_error_kg: Option<Real>,
    pub max_abs_quasi_static_error_kg: Option<Real>,
    /// Weighed lifts that match no truth lift (a false lift).
    pub unmatched_weighed: usize,
    pub rows: Vec<LiftRow>,
}

/// `<stem>.truth.csv` beside `log`, if there is one.
pub fn truth_file_beside(log: &Path) -> Option<std::path::PathBuf> {
    let stem = log.file_stem()?.to_string_lossy().into_owned();
    let p = log.with_file_name(format!("{stem}.truth.csv"));
    p.is_file().then_some(p)
}

/// Reads the truth CSV synth-dynamics writes (`#` lines are comments).
pub fn read_truth(path: &Path) -> anyhow::Result<Vec<TruthLift>> {
    let text = crate::input::read_text(path, "lift truth")?;
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim_start().starts_with('#') && !l.trim().is_empty());
    let Some((_, header)) = lines.next() else {
        bail!("{}: no header line", path.display());
    };
    let cols: Vec<&str> = header.split(',').map(str::trim).collect();
    let want = ["lift", "start [s]", "end [s]", "payload [kg]"];
    let at: Vec<usize> = want
        .iter()
        .map(|w| {
            cols.iter().position(|c| c == w).with_context(|| {
                format!(
                    "{}: no column {w:?} in the header (expected {})",
                    path.display(),
                    want.join(", ")
                )
            })
        })
        .collect::<anyhow::Result<_>>()?;
    let mut out = Vec::new();
    for (row, line) in lines {
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        let num = |k: usize| -> anyhow::Result<Real> {
            let cell = cells.get(at[k]).copied().unwrap_or("");
            match cell.parse::<Real>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => bail!(
                    "{}: row {}, column {:?}: {cell:?} is not a finite number",
                    path.display(),
                    row + 1,
                    want[k]
                ),
            }
        };
        out.push(TruthLift {
            lift: num(0)? as usize,
            start_s: num(1)?,
            end_s: num(2)?,
            payload_kg: num(3)?,
        });
    }
    Ok(out)
}

/// `100 e / reading` when the reading is not zero.
fn pct(e: Real, reading: Real) -> Option<Real> {
    (reading != 0.0).then(|| 100.0 * e / reading)
}

/// One truth lift against the lift matched to it (if any).
fn row(t: &TruthLift, l: Option<&Lift>) -> LiftRow {
    let qs = l.and_then(|l| l.quasi_static_kg);
    let qs_e = qs.map(|q| q - t.payload_kg);
    let mut r = LiftRow {
        lift: t.lift,
        start_s: l.map(|l| l.start_s),
        end_s: l.map(|l| l.end_s),
        truth_kg: t.payload_kg,
        payload_kg: None,
        error_kg: None,
        error_pct_of_reading: None,
        payload_u_kg: None,
        within_2u: None,
        within_1pct_20kg: None,
        within_half_pct_10kg: None,
        quasi_static_kg: qs,
        quasi_static_error_kg: qs_e,
        quasi_static_error_pct_of_reading: qs.zip(qs_e).and_then(|(q, e)| pct(e, q)),
        status: "not_found".into(),
    };
    let Some(l) = l else { return r };
    r.status = l
        .quality
        .rejected
        .clone()
        .unwrap_or_else(|| "weighed".into());
    if let (Some(p), Some(u)) = (l.payload_kg, l.payload_u_kg) {
        let e = p - t.payload_kg;
        r.payload_kg = Some(p);
        r.error_kg = Some(e);
        r.error_pct_of_reading = pct(e, p);
        r.payload_u_kg = Some(u);
        r.within_2u = Some(e.abs() <= 2.0 * u);
        r.within_1pct_20kg = Some(LIMIT.holds(e, p));
        r.within_half_pct_10kg = Some(FINE.holds(e, p));
    }
    r
}

/// The lifts weighed against the truth lifts.
pub fn check(file: &str, truth: &[TruthLift], lifts: &[Lift]) -> LiftTruthCheck {
    let mut used = vec![false; lifts.len()];
    let rows: Vec<LiftRow> = truth
        .iter()
        .map(|t| {
            let hit = lifts
                .iter()
                .enumerate()
                .find(|(k, l)| !used[*k] && l.start_s < t.end_s && l.end_s > t.start_s);
            if let Some((k, _)) = hit {
                used[k] = true;
            }
            row(t, hit.map(|(_, l)| l))
        })
        .collect();
    let count =
        |f: fn(&LiftRow) -> Option<bool>| rows.iter().filter(|r| f(r) == Some(true)).count();
    let max_abs = |f: fn(&LiftRow) -> Option<Real>| {
        rows.iter()
            .filter_map(f)
            .map(Real::abs)
            .fold(None, |m: Option<Real>, v| Some(m.map_or(v, |m| m.max(v))))
    };
    let within = count(|r| r.within_1pct_20kg);
    LiftTruthCheck {
        note: "SYNTHETIC: the truth synth-dynamics wrote for this log, not a measurement",
        file: file.to_string(),
        lifts: rows.len(),
        weighed: rows.iter().filter(|r| r.payload_kg.is_some()).count(),
        within_2u: count(|r| r.within_2u),
        within_1pct_20kg: within,
        within_half_pct_10kg: count(|r| r.within_half_pct_10kg),
        outside_1pct_20kg: rows.len() - within,
        max_abs_error_kg: max_abs(|r| r.error_kg),
        max_abs_quasi_static_error_kg: max_abs(|r| r.quasi_static_error_kg),
        unmatched_weighed: lifts
            .iter()
            .zip(&used)
            .filter(|(l, u)| !**u && l.payload_kg.is_some())
            .count(),
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn limits_take_the_larger_of_the_share_and_the_floor() {
        // 1 % of 4000 kg is 40 kg (> 20 kg); 1 % of 900 kg is 9 kg, so 20 kg holds.
        assert!(LIMIT.holds(39.9, 4000.0) && !LIMIT.holds(40.1, 4000.0));
        assert!(LIMIT.holds(-19.9, 900.0) && !LIMIT.holds(20.1, 900.0));
        assert!(FINE.holds(10.0, 1000.0) && !FINE.holds(10.1, 1000.0));
    }

    #[test]
    fn the_truth_csv_reads_back_and_bad_cells_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("x.truth.csv");
        std::fs::write(
            &p,
            "# SYNTHETIC\nlift,start [s],end [s],payload [kg],cog x [m]\n1,2.5,6,1450,0.6\n2,30,34.5,3900,0.4\n",
        )
        .unwrap();
        let t = read_truth(&p).unwrap();
        assert_eq!(t.len(), 2);
        assert_eq!(
            (t[1].lift, t[1].start_s, t[1].payload_kg),
            (2, 30.0, 3900.0)
        );
        std::fs::write(&p, "lift,start [s],end [s],payload [kg]\n1,2.5,x,1450\n").unwrap();
        let e = read_truth(&p).unwrap_err().to_string();
        assert!(
            e.contains("row 2") && e.contains("end [s]") && e.contains("\"x\""),
            "{e}"
        );
    }
}
