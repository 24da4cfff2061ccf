//! Summaries of a scale test (docs/model.md §13), in kg and % of the reading:
//! each estimator's errors over the loaded rows (raw and empty-tared), its offset and
//! gain (E = offset + gain S by least squares over every row with a value, the empty
//! row at S = 0), the bias and repeatability of levels weighed more than once, and
//! every pair of estimators compared.
//!
//! Offset and gain carry two standard errors: from the residuals (s^2 (X'X)^-1 with
//! s^2 = RSS / (n - 2); none for n = 2) and propagated from the stated uncertainties
//! (A Sigma A', A = (X'X)^-1 X', Sigma the estimates' u^2 on the diagonal plus
//! gain^2 times the scale payloads' covariance: each reading's u^2 on the diagonal and
//! the tare's u^2 shared by every loaded row).
//!
//! Two estimators on one weighing differ by d = E_a - E_b, free of the scale. That
//! difference is resolvable when |d| > 2 u(d): u(d) from the estimates' stated u, or
//! from the repeatability of d at a level weighed more than once. With one weighing
//! per level and an estimator without a stated u (e.g. `soa`), it is not: its
//! repeatability is unknown. Which of the two is nearer the true load is resolvable
//! when their midpoint lies outside S +- 2 u (u of the scale payload and half the
//! estimates' in quadrature).

use serde::Serialize;

use super::RESOLVE_K;
use super::evaluate::{EstimatorResult, RowResult};

/// Statistics of a set of errors.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ErrorStats {
    /// Loaded rows with a value.
    pub n: usize,
    pub min_error_pct: f64,
    pub max_error_pct: f64,
    pub mean_error_pct: f64,
    pub mean_abs_error_pct: f64,
    pub max_abs_error_pct: f64,
    pub rms_error_pct: f64,
    pub rms_error_kg: f64,
}

fn error_stats(pairs: &[(f64, f64)]) -> Option<ErrorStats> {
    if pairs.is_empty() {
        return None;
    }
    let n = pairs.len() as f64;
    let p = pairs.iter().map(|x| x.0);
    Some(ErrorStats {
        n: pairs.len(),
        min_error_pct: p.clone().fold(f64::INFINITY, f64::min),
        max_error_pct: p.clone().fold(f64::NEG_INFINITY, f64::max),
        mean_error_pct: p.clone().sum::<f64>() / n,
        mean_abs_error_pct: p.clone().map(f64::abs).sum::<f64>() / n,
        max_abs_error_pct: p.clone().map(f64::abs).fold(0.0, f64::max),
        rms_error_pct: (p.map(|v| v * v).sum::<f64>() / n).sqrt(),
        rms_error_kg: (pairs.iter().map(|x| x.1 * x.1).sum::<f64>() / n).sqrt(),
    })
}

/// A straight line E = offset + gain S through an estimator's values.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Fit {
    pub n: usize,
    pub offset_kg: f64,
    pub gain: f64,
    /// Standard errors from the residuals (None for n = 2: no degrees of freedom).
    pub offset_se_kg: Option<f64>,
    pub gain_se: Option<f64>,
    /// Standard uncertainties propagated from the stated ones (None without any).
    pub offset_u_kg: Option<f64>,
    pub gain_u: Option<f64>,
    pub residual_rms_kg: f64,
    pub dof: usize,
}

/// Least squares of e on s with the covariance of the (e - gain s) noise given by
/// `cov(i, j)` (None: not known).
pub fn fit_line(pts: &[(f64, f64)], cov: Option<&dyn Fn(usize, usize, f64) -> f64>) -> Option<Fit> {
    let n = pts.len();
    if n < 2 {
        return None;
    }
    let nf = n as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let sxx: f64 = pts.iter().map(|p| p.0 * p.0).sum();
    let sxy: f64 = pts.iter().map(|p| p.0 * p.1).sum();
    let det = nf * sxx - sx * sx;
    if det.abs() <= 1e-12 * (nf * sxx).max(1e-300) {
        return None;
    }
    // (X'X)^-1 = [[sxx, -sx], [-sx, n]] / det.
    let gain = (nf * sxy - sx * sy) / det;
    let offset = (sy - gain * sx) / nf;
    let rss: f64 = pts
        .iter()
        .map(|p| (p.1 - offset - gain * p.0).powi(2))
        .sum();
    let dof = n - 2;
    let (offset_se, gain_se) = if dof > 0 {
        let s2 = rss / dof as f64;
        (Some((s2 * sxx / det).sqrt()), Some((s2 * nf / det).sqrt()))
    } else {
        (None, None)
    };
    // Rows of A = (X'X)^-1 X': a0_i = (sxx - sx s_i) / det, a1_i = (n s_i - sx) / det.
    let a0: Vec<f64> = pts.iter().map(|p| (sxx - sx * p.0) / det).collect();
    let a1: Vec<f64> = pts.iter().map(|p| (nf * p.0 - sx) / det).collect();
    let (offset_u, gain_u) = match cov {
        Some(c) => {
            let (mut v0, mut v1) = (0.0, 0.0);
            for i in 0..n {
                for j in 0..n {
                    let cij = c(i, j, gain);
                    v0 += a0[i] * cij * a0[j];
                    v1 += a1[i] * cij * a1[j];
                }
            }
            (Some(v0.max(0.0).sqrt()), Some(v1.max(0.0).sqrt()))
        }
        None => (None, None),
    };
    Some(Fit {
        n,
        offset_kg: offset,
        gain,
        offset_se_kg: offset_se,
        gain_se,
        offset_u_kg: offset_u,
        gain_u,
        residual_rms_kg: (rss / nf).sqrt(),
        dof,
    })
}

/// One estimator over the rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EstimatorSummary {
    pub estimator: String,
    /// Loaded rows (all but the tare row) with a value.
    pub n: usize,
    /// Raw errors over the loaded rows (% of reading).
    pub min_error_pct: Option<f64>,
    pub max_error_pct: Option<f64>,
    pub mean_abs_error_pct: Option<f64>,
    pub max_abs_error_pct: Option<f64>,
    pub rms_error_pct: Option<f64>,
    pub mean_error_pct: Option<f64>,
    pub rms_error_kg: Option<f64>,
    /// Over every row with a value, the empty row included.
    pub max_abs_error_pct_full: Option<f64>,
    /// The empty-tared errors (None without a value on the empty row).
    pub tared: Option<ErrorStats>,
    /// Offset and gain against the scale payload.
    pub fit: Option<Fit>,
}

/// The covariance of the fit's noise over `members` (rows with a value): the
/// estimates' u^2 and gain^2 times the scale payloads' covariance. None when
/// nothing is stated.
fn noise_cov<'a>(
    members: &'a [(&'a RowResult, &'a EstimatorResult)],
    tare_u: Option<f64>,
) -> Option<impl Fn(usize, usize, f64) -> f64 + 'a> {
    let any = members
        .iter()
        .any(|(r, e)| e.u_kg.is_some() || r.scale_accuracy_kg.is_some());
    if !any {
        return None;
    }
    let tu = tare_u.unwrap_or(0.0);
    let reading_u = |r: &RowResult| r.scale_accuracy_kg.unwrap_or(0.0) / 3f64.sqrt();
    Some(move |i: usize, j: usize, gain: f64| {
        let (ri, ei) = members[i];
        let (rj, _) = members[j];
        let mut c = 0.0;
        if i == j {
            c += ei.u_kg.unwrap_or(0.0).powi(2);
            if !ri.is_tare {
                c += gain * gain * reading_u(ri).powi(2);
            }
        }
        if !ri.is_tare && !rj.is_tare {
            c += gain * gain * tu * tu;
        }
        c
    })
}

/// Every estimator's summary.
pub fn estimator_summaries(
    names: &[String],
    rows: &[RowResult],
    tare: usize,
) -> Vec<EstimatorSummary> {
    let tare_u = rows[tare].scale_accuracy_kg.map(|a| a / 3f64.sqrt());
    names
        .iter()
        .map(|name| {
            let members: Vec<(&RowResult, &EstimatorResult)> = rows
                .iter()
                .filter_map(|r| r.estimates.get(name).map(|e| (r, e)))
                .collect();
            let raw: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|(_, e)| e.error_pct.map(|p| (p, e.error_kg)))
                .collect();
            let tared: Vec<(f64, f64)> = members
                .iter()
                .filter_map(|(_, e)| e.tared_error_pct.zip(e.tared_error_kg))
                .collect();
            let st = error_stats(&raw);
            let pts: Vec<(f64, f64)> = members
                .iter()
                .map(|(r, e)| (r.scale_payload_kg, e.payload_kg))
                .collect();
            let cov = noise_cov(&members, tare_u);
            let fit = match &cov {
                Some(c) => fit_line(&pts, Some(c)),
                None => fit_line(&pts, None),
            };
            EstimatorSummary {
                estimator: name.clone(),
                n: members.iter().filter(|(r, _)| !r.is_tare).count(),
                min_error_pct: st.as_ref().map(|s| s.min_error_pct),
                max_error_pct: st.as_ref().map(|s| s.max_error_pct),
                mean_abs_error_pct: st.as_ref().map(|s| s.mean_abs_error_pct),
                max_abs_error_pct: st.as_ref().map(|s| s.max_abs_error_pct),
                rms_error_pct: st.as_ref().map(|s| s.rms_error_pct),
                mean_error_pct: st.as_ref().map(|s| s.mean_error_pct),
                rms_error_kg: st.as_ref().map(|s| s.rms_error_kg),
                max_abs_error_pct_full: members
                    .iter()
                    .map(|(_, e)| e.error_pct_full.abs())
                    .reduce(f64::max),
                tared: error_stats(&tared),
                fit,
            }
        })
        .collect()
}

/// Bias and repeatability of one estimator at one load level weighed n >= 2 times.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LevelStats {
    pub level: String,
    pub estimator: String,
    pub n: usize,
    pub mean_scale_payload_kg: f64,
    /// Mean error (kg) and in % of the mean scale payload (None at the empty level).
    pub bias_kg: f64,
    pub bias_pct: Option<f64>,
    /// Sample standard deviation of the errors (kg, %), n - 1 in the denominator.
    pub repeatability_std_kg: f64,
    pub repeatability_std_pct: Option<f64>,
    /// max - min of the errors (kg).
    pub range_kg: f64,
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let mean = v.iter().sum::<f64>() / n;
    let sd = if v.len() > 1 {
        (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        f64::NAN
    };
    (mean, sd)
}

/// Levels in order of first appearance.
fn level_names(rows: &[RowResult]) -> Vec<&str> {
    let mut out: Vec<&str> = Vec::new();
    for r in rows {
        if !out.contains(&r.level.as_str()) {
            out.push(&r.level);
        }
    }
    out
}

/// Levels weighed more than once, per estimator.
pub fn level_stats(names: &[String], rows: &[RowResult]) -> Vec<LevelStats> {
    let mut out = Vec::new();
    for lv in level_names(rows) {
        for name in names {
            let errs: Vec<(f64, f64)> = rows
                .iter()
                .filter(|r| r.level == lv)
                .filter_map(|r| {
                    r.estimates
                        .get(name)
                        .map(|e| (e.error_kg, r.scale_payload_kg))
                })
                .collect();
            if errs.len() < 2 {
                continue;
            }
            let e: Vec<f64> = errs.iter().map(|x| x.0).collect();
            let (mean, sd) = mean_sd(&e);
            let (mean_s, _) = mean_sd(&errs.iter().map(|x| x.1).collect::<Vec<_>>());
            let pct =
                |v: f64| (mean_s > 0.0 && !super::is_empty_name(lv)).then(|| 100.0 * v / mean_s);
            let (lo, hi) = e
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
                    (a.min(*x), b.max(*x))
                });
            out.push(LevelStats {
                level: lv.to_string(),
                estimator: name.clone(),
                n: errs.len(),
                mean_scale_payload_kg: mean_s,
                bias_kg: mean,
                bias_pct: pct(mean),
                repeatability_std_kg: sd,
                repeatability_std_pct: pct(sd),
                range_kg: hi - lo,
            });
        }
    }
    out
}

/// Two estimators on one loaded row.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairRow {
    pub test: String,
    /// E_a - E_b (kg): the difference of their errors, free of the scale.
    pub difference_kg: f64,
    /// u(d) from the stated u or the level's repeatability (None: unknown).
    pub difference_u_kg: Option<f64>,
    /// |d| > 2 u(d); None when u(d) is unknown (not resolvable with one weighing).
    pub difference_resolvable: Option<bool>,
    /// The estimator nearer the scale payload, and whether that ranking holds over
    /// the scale payload's +-2 u (None without a scale accuracy).
    pub nearer: String,
    pub nearer_resolvable: Option<bool>,
}

/// Two estimators compared over the loaded rows.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Comparison {
    pub a: String,
    pub b: String,
    pub rows: Vec<PairRow>,
    /// Mean of E_a - E_b over the rows (kg).
    pub mean_difference_kg: f64,
    /// One line on what can and cannot be told apart.
    pub statement: String,
}

/// u of the difference at a row: stated u of both, else the repeatability of the
/// difference at the row's level (weighed at least twice).
fn difference_u(
    r: &RowResult,
    ea: &EstimatorResult,
    eb: &EstimatorResult,
    level_sd: Option<f64>,
) -> Option<f64> {
    match (ea.u_kg, eb.u_kg) {
        (Some(a), Some(b)) => Some(a.hypot(b)),
        _ => level_sd.filter(|s| s.is_finite() && !r.is_tare),
    }
}

fn pair_rows(rows: &[RowResult], a: &str, b: &str) -> Vec<PairRow> {
    let both: Vec<(&RowResult, &EstimatorResult, &EstimatorResult)> = rows
        .iter()
        .filter(|r| !r.is_tare)
        .filter_map(|r| Some((r, r.estimates.get(a)?, r.estimates.get(b)?)))
        .collect();
    let sd_of = |lv: &str| {
        let d: Vec<f64> = both
            .iter()
            .filter(|x| x.0.level == lv)
            .map(|x| x.1.payload_kg - x.2.payload_kg)
            .collect();
        (d.len() > 1).then(|| mean_sd(&d).1)
    };
    both.iter()
        .map(|(r, ea, eb)| {
            let d = ea.payload_kg - eb.payload_kg;
            let ud = difference_u(r, ea, eb, sd_of(&r.level));
            let mid = 0.5 * (ea.payload_kg + eb.payload_kg);
            let half = 0.5 * ea.u_kg.unwrap_or(0.0).hypot(eb.u_kg.unwrap_or(0.0));
            let nearer = if ea.error_kg.abs() <= eb.error_kg.abs() {
                a
            } else {
                b
            };
            PairRow {
                test: r.test.clone(),
                difference_kg: d,
                difference_u_kg: ud,
                difference_resolvable: ud.map(|u| d.abs() > RESOLVE_K * u),
                nearer: nearer.to_string(),
                nearer_resolvable: r
                    .scale_payload_u_kg
                    .map(|us| (mid - r.scale_payload_kg).abs() > RESOLVE_K * us.hypot(half)),
            }
        })
        .collect()
}

fn statement(a: &str, b: &str, rows: &[PairRow], stated: [bool; 2]) -> String {
    let n = rows.len();
    let unknown = rows
        .iter()
        .filter(|r| r.difference_resolvable.is_none())
        .count();
    let resolved = rows
        .iter()
        .filter(|r| r.difference_resolvable == Some(true))
        .count();
    let mut s = if unknown == n {
        let who: Vec<&str> = [a, b]
            .into_iter()
            .zip(stated)
            .filter(|(_, k)| !k)
            .map(|(x, _)| x)
            .collect();
        format!(
            "the difference {a} - {b} is not resolvable with one weighing per level: the repeatability of {} is unknown (weigh each level at least twice)",
            who.join(" and ")
        )
    } else {
        format!(
            "the difference {a} - {b} is resolvable (beyond 2 u) on {resolved} of {} rows where its u is known",
            n - unknown
        )
    };
    let near_known = rows
        .iter()
        .filter(|r| r.nearer_resolvable.is_some())
        .count();
    let near_ok = rows
        .iter()
        .filter(|r| r.nearer_resolvable == Some(true))
        .count();
    if near_known == 0 {
        s += "; which is nearer the true load cannot be told without the scale's accuracy";
    } else {
        s += &format!(
            "; which is nearer the true load is resolvable on {near_ok} of {near_known} rows (the scale payload's +-2 u)"
        );
    }
    s
}

/// Every pair of estimators (in report order).
pub fn comparisons(names: &[String], rows: &[RowResult]) -> Vec<Comparison> {
    let mut out = Vec::new();
    for (k, a) in names.iter().enumerate() {
        for b in &names[k + 1..] {
            let pr = pair_rows(rows, a, b);
            if pr.is_empty() {
                continue;
            }
            let stated = [a, b].map(|x| {
                rows.iter()
                    .filter(|r| !r.is_tare)
                    .filter_map(|r| r.estimates.get(x))
                    .all(|e| e.u_kg.is_some())
            });
            out.push(Comparison {
                a: a.clone(),
                b: b.clone(),
                mean_difference_kg: pr.iter().map(|r| r.difference_kg).sum::<f64>()
                    / pr.len() as f64,
                statement: statement(a, b, &pr, stated),
                rows: pr,
            });
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn offset_and_gain_of_a_constructed_table() {
        // E = 10 + 1.01 S exactly at S = 0, 1000, 2000, 3000 kg, then +-5 kg on the
        // middle two (+5, -5): by hand, with S centred at 1500 (Sxx = 5e6):
        // gain = 1.01 + (5 x -500 + -5 x 500) / 5e6 = 1.009, offset = mean(E) - gain mean(S)
        // = (10 + 1.01 x 1500) - 1.009 x 1500 = 11.5 kg. Residuals -1.5, 4.5, -4.5, 1.5:
        // RSS = 45, s^2 = 22.5; SE(gain) = sqrt(22.5 / 5e6) = 2.1213e-3,
        // SE(offset) = sqrt(22.5 x 14e6 / 20e6) = 3.9686 kg (Sum S^2 = 14e6, det = 20e6).
        let pts = [
            (0.0, 10.0),
            (1000.0, 1025.0),
            (2000.0, 2025.0),
            (3000.0, 3040.0),
        ];
        let f = fit_line(&pts, None).unwrap();
        assert!((f.gain - 1.009).abs() < 1e-12, "{f:?}");
        assert!((f.offset_kg - 11.5).abs() < 1e-9, "{f:?}");
        assert!((f.gain_se.unwrap() - (22.5f64 / 5e6).sqrt()).abs() < 1e-12);
        assert!((f.offset_se_kg.unwrap() - (22.5f64 * 14e6 / 20e6).sqrt()).abs() < 1e-9);
        assert_eq!(f.dof, 2);
        // Independent noise of 10 kg on each E: Var(gain) = 100 / Sxx = 2e-5.
        let c = |i: usize, j: usize, _g: f64| if i == j { 100.0 } else { 0.0 };
        let f = fit_line(&pts, Some(&c)).unwrap();
        assert!((f.gain_u.unwrap() - 2e-5f64.sqrt()).abs() < 1e-12);
        // ... and Var(offset) = 100 Sum S^2 / det = 100 x 14e6 / 20e6 = 70 kg^2.
        assert!((f.offset_u_kg.unwrap() - 70f64.sqrt()).abs() < 1e-9);
    }

    #[test]
    fn two_points_have_no_residual_standard_error() {
        let f = fit_line(&[(0.0, 5.0), (1000.0, 1015.0)], None).unwrap();
        assert!((f.gain - 1.01).abs() < 1e-12 && (f.offset_kg - 5.0).abs() < 1e-12);
        assert_eq!((f.offset_se_kg, f.dof), (None, 0));
    }
}
