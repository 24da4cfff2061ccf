//! Angle-sensor calibration (docs/model.md §10): hand-measured poses -> true angles by the
//! model -> a least-squares polynomial from sensor output to angle.
//!
//! Samples that share one hand-measured pose (the same L1ex and L2ex) are averaged
//! into one point with its spread. The model turns each pose into the boom angle
//! (theta_boom, chassis-boom) and the bellcrank angle relative to the boom. The fit
//! is `angle [deg] = sum_k c_k u^k` with `u = (x - centre) / scale` (x the sensor
//! output in its input unit, e.g. V; centre and scale put the covered range on
//! [-1, 1] for conditioning). The degree (1-3) is the one with the smallest
//! leave-one-out error unless the caller fixes it. Units: extensions in m, outputs
//! in the input unit, angles in deg in every fit result.

use anyhow::bail;
use nalgebra::{DMatrix, DVector};

use crate::machine::Machine;
use crate::math::{Real, deg};
use crate::model::kinematics::{self, Pose};

/// The highest polynomial degree a fit may use.
pub const MAX_DEGREE: usize = 3;
/// |externally studentized residual| above which a pose is said to stand out.
pub const STUDENTIZED_LIMIT: Real = 3.0;
/// A degree whose leave-one-out RMS is within this factor of the best is preferred
/// when it is lower (parsimony: a higher degree must earn its coefficient).
pub const LOO_PARSIMONY: Real = 1.05;
/// Leave-one-out RMS differences below this fraction of the largest |angle| are
/// round-off (exact data: every degree fits to ~1e-15), so they are ties too.
pub const LOO_ROUNDOFF: Real = 1e-10;
/// Hand-measured extensions that agree to this resolution (m) are the same pose.
pub const SAME_POSE_M: Real = 1e-9;
/// Step of the numerical derivative of an angle w.r.t. an extension (m).
const DERIVATIVE_STEP_M: Real = 1e-5;

/// Which angle sensor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum AngleSensor {
    /// Boom angle theta_boom at O (boom relative to the chassis); depends on L1ex only.
    BoomAngle,
    /// Bellcrank angle relative to the boom at E; depends on L1ex and L2ex.
    BellcrankAngle,
}

impl AngleSensor {
    pub const ALL: [AngleSensor; 2] = [AngleSensor::BoomAngle, AngleSensor::BellcrankAngle];

    /// The role name (as channel maps and calibration files spell it).
    pub fn name(self) -> &'static str {
        match self {
            AngleSensor::BoomAngle => "boom_angle",
            AngleSensor::BellcrankAngle => "bellcrank_angle",
        }
    }

    /// What the angle is, for reports.
    pub fn describes(self) -> &'static str {
        match self {
            AngleSensor::BoomAngle => "boom angle theta_boom (boom relative to the chassis, at O)",
            AngleSensor::BellcrankAngle => "bellcrank angle relative to the boom (at E)",
        }
    }

    /// The angle of a solved pose (rad).
    pub fn of(self, pose: &Pose) -> Real {
        match self {
            AngleSensor::BoomAngle => pose.theta_boom,
            AngleSensor::BellcrankAngle => pose.bellcrank_rel(),
        }
    }
}

/// One hand-measured pose of a session: the samples (rows) recorded at it.
#[derive(Debug, Clone, PartialEq)]
pub struct PoseGroup {
    /// Hand-measured lift extension (m).
    pub l1ex: Real,
    /// Hand-measured tilt extension (m).
    pub l2ex: Real,
    /// Sample indices (0-based) in the log, ascending.
    pub rows: Vec<usize>,
}

/// Groups the samples of a session by their hand-measured pose, in order of first
/// appearance. Rows with a blank extension are skipped (their count is returned).
pub fn group_poses(l1ex: &[Real], l2ex: &[Real]) -> (Vec<PoseGroup>, usize) {
    let mut groups: Vec<PoseGroup> = Vec::new();
    let mut index: std::collections::BTreeMap<(i64, i64), usize> =
        std::collections::BTreeMap::new();
    let mut skipped = 0;
    for (i, (&a, &b)) in l1ex.iter().zip(l2ex).enumerate() {
        if !(a.is_finite() && b.is_finite()) {
            skipped += 1;
            continue;
        }
        // Keyed by the extensions in units of SAME_POSE_M (a map, so a long log stays fast).
        let key = (
            (a / SAME_POSE_M).round() as i64,
            (b / SAME_POSE_M).round() as i64,
        );
        match index.get(&key) {
            Some(&k) => groups[k].rows.push(i),
            None => {
                index.insert(key, groups.len());
                groups.push(PoseGroup {
                    l1ex: a,
                    l2ex: b,
                    rows: vec![i],
                });
            }
        }
    }
    (groups, skipped)
}

/// One fitting point: a pose's mean sensor output and the model's angle there.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct FitPoint {
    pub l1ex_m: Real,
    pub l2ex_m: Real,
    /// First sample (0-based) of the pose in the log.
    pub first_row: usize,
    /// Samples averaged (finite outputs only).
    pub samples: usize,
    /// Mean sensor output (input unit).
    pub output: Real,
    /// Standard deviation of the output over the pose's samples (input unit; 0 for one sample).
    pub output_std: Real,
    /// The model's angle at the hand-measured pose (deg).
    pub angle_deg: Real,
    /// d angle / d L1ex and d angle / d L2ex (deg/m), by central differences through the model.
    pub dangle_dl1ex_deg_per_m: Real,
    pub dangle_dl2ex_deg_per_m: Real,
    /// The angle's standard deviation from the tape error on both extensions (deg).
    pub tape_angle_std_deg: Real,
}

/// The model's angle of a sensor at a hand-measured pose (rad), without the
/// stroke and stop checks (a pose measured at the end of the stroke may read
/// slightly outside it); None when a triangle cannot close.
pub fn model_angle(m: &Machine, sensor: AngleSensor, l1ex: Real, l2ex: Real) -> Option<Real> {
    let boom = kinematics::solve_boom(m, l1ex)?;
    let pose = kinematics::solve_linkage(m, &boom, l2ex).ok()?;
    Some(sensor.of(&pose))
}

/// Builds the fitting points of one sensor: per pose the mean and spread of the
/// output (`outputs` in the input unit, one per sample) and the model's angle with
/// its tape-error sensitivity. `tape_m` is the standard error of one hand-measured
/// extension (m). Errors name the pose that the model cannot solve.
pub fn fit_points(
    m: &Machine,
    sensor: AngleSensor,
    groups: &[PoseGroup],
    outputs: &[Real],
    tape_m: Real,
) -> anyhow::Result<Vec<FitPoint>> {
    let mut points = Vec::new();
    for (k, g) in groups.iter().enumerate() {
        let vals: Vec<Real> = g
            .rows
            .iter()
            .map(|&r| outputs[r])
            .filter(|v| v.is_finite())
            .collect();
        if vals.is_empty() {
            continue;
        }
        let (mean, std) = mean_std(&vals);
        let Some(angle) = model_angle(m, sensor, g.l1ex, g.l2ex) else {
            let why = match kinematics::forward(m, g.l1ex, g.l2ex) {
                Err(e) => e.to_string(),
                Ok(_) => "the model cannot solve it".to_string(),
            };
            bail!(
                "pose {} (sample {}, L1ex {:.4} m, L2ex {:.4} m): {why}",
                k + 1,
                g.rows[0] + 1,
                g.l1ex,
                g.l2ex
            );
        };
        let h = DERIVATIVE_STEP_M;
        let d = |dl1: Real, dl2: Real| -> anyhow::Result<Real> {
            let plus = model_angle(m, sensor, g.l1ex + dl1, g.l2ex + dl2);
            let minus = model_angle(m, sensor, g.l1ex - dl1, g.l2ex - dl2);
            match (plus, minus) {
                (Some(p), Some(q)) => Ok(deg(crate::math::wrap(p - q)) / (2.0 * h)),
                _ => bail!(
                    "pose {} (L1ex {:.4} m, L2ex {:.4} m) lies at the edge of what the linkage can assemble",
                    k + 1,
                    g.l1ex,
                    g.l2ex
                ),
            }
        };
        let d1 = d(h, 0.0)?;
        let d2 = d(0.0, h)?;
        points.push(FitPoint {
            l1ex_m: g.l1ex,
            l2ex_m: g.l2ex,
            first_row: g.rows[0],
            samples: vals.len(),
            output: mean,
            output_std: std,
            angle_deg: deg(angle),
            dangle_dl1ex_deg_per_m: d1,
            dangle_dl2ex_deg_per_m: d2,
            tape_angle_std_deg: tape_m * d1.hypot(d2),
        });
    }
    Ok(points)
}

/// Mean and sample standard deviation (0 for one value), summed in order.
pub fn mean_std(v: &[Real]) -> (Real, Real) {
    let n = v.len() as Real;
    let mean = v.iter().sum::<Real>() / n;
    if v.len() < 2 {
        return (mean, 0.0);
    }
    let ss: Real = v.iter().map(|x| (x - mean) * (x - mean)).sum();
    (mean, (ss / (n - 1.0)).sqrt())
}

/// A least-squares polynomial `y = sum_k c_k u^k`, `u = (x - centre) / scale`.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct PolyFit {
    pub degree: usize,
    /// Centre and half-width of the fitted x range (x units).
    pub centre: Real,
    pub scale: Real,
    /// Ascending powers of u (y units).
    pub coefficients: Vec<Real>,
    /// Covariance of the coefficients, s^2 (X^T X)^-1 (y units squared).
    pub covariance: Vec<Vec<Real>>,
    /// Residual standard deviation s = sqrt(SSR / (n - p)) (y units).
    pub sigma: Real,
    pub r_squared: Real,
    pub rms: Real,
    pub max_abs: Real,
    /// Leave-one-out RMS error e_i / (1 - h_ii) (y units); infinite where a point alone fixes a coefficient.
    pub loo_rms: Real,
    /// Per point: residual y - fit (y units), leverage h_ii, externally studentized residual.
    pub residuals: Vec<Real>,
    pub leverage: Vec<Real>,
    /// None where n - p - 1 = 0 (no degree of freedom left without the point).
    pub studentized: Vec<Option<Real>>,
}

impl PolyFit {
    /// The fitted y at x.
    pub fn eval(&self, x: Real) -> Real {
        eval_poly(&self.coefficients, (x - self.centre) / self.scale)
    }

    /// Standard error of the fitted y at x, sqrt(g^T C g) with g = (1, u, u^2, ..).
    pub fn std_error(&self, x: Real) -> Real {
        std_error(
            &self.coefficients,
            &self.covariance,
            (x - self.centre) / self.scale,
        )
    }
}

/// Horner evaluation of ascending coefficients at u.
pub fn eval_poly(c: &[Real], u: Real) -> Real {
    c.iter().rev().fold(0.0, |acc, &ck| acc * u + ck)
}

/// sqrt(g^T C g), g = (1, u, u^2, ..).
pub fn std_error(c: &[Real], cov: &[Vec<Real>], u: Real) -> Real {
    let g: Vec<Real> = (0..c.len()).map(|k| u.powi(k as i32)).collect();
    let mut v = 0.0;
    for i in 0..g.len() {
        for j in 0..g.len() {
            v += g[i] * cov[i][j] * g[j];
        }
    }
    v.max(0.0).sqrt()
}

/// Fits a polynomial of `degree` to (x, y) by least squares (SVD of the scaled
/// Vandermonde matrix). Needs at least degree + 2 points (one degree of freedom
/// for the residual statistics) and degree + 1 distinct x values.
pub fn fit_poly(x: &[Real], y: &[Real], degree: usize) -> anyhow::Result<PolyFit> {
    let n = x.len();
    let p = degree + 1;
    if !(1..=MAX_DEGREE).contains(&degree) {
        bail!("polynomial degree {degree} is not supported (expected 1 to {MAX_DEGREE})");
    }
    if n < p + 1 {
        bail!(
            "degree {degree} needs at least {} poses ({p} coefficients and one degree of freedom for the residual), found {n}",
            p + 1
        );
    }
    let (lo, hi) = x
        .iter()
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let centre = 0.5 * (lo + hi);
    let scale = 0.5 * (hi - lo);
    if scale.is_nan() || scale <= 0.0 {
        bail!("the sensor output is the same ({lo}) at every pose");
    }
    let mut distinct: Vec<Real> = x.to_vec();
    distinct.sort_by(Real::total_cmp);
    distinct.dedup();
    if distinct.len() < p {
        bail!(
            "degree {degree} needs at least {p} different sensor outputs, found {}",
            distinct.len()
        );
    }
    let u: Vec<Real> = x.iter().map(|v| (v - centre) / scale).collect();
    let a = DMatrix::from_fn(n, p, |i, k| u[i].powi(k as i32));
    let b = DVector::from_column_slice(y);
    let svd = a.clone().svd(true, true);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    if smin.is_nan() || smin <= smax * 1e-10 {
        bail!(
            "the fit of degree {degree} is singular (condition {:.3e}): too few different sensor outputs",
            smax / smin
        );
    }
    let coef = svd
        .solve(&b, 0.0)
        .map_err(|e| anyhow::anyhow!("least squares failed: {e}"))?;
    // (A^T A)^-1 = V diag(1/s^2) V^T.
    let v_t = svd.v_t.as_ref().expect("V^T was computed");
    let inv_s2 = DMatrix::from_diagonal(&svd.singular_values.map(|s| 1.0 / (s * s)));
    let ata_inv = v_t.transpose() * inv_s2 * v_t;
    let fitted = &a * &coef;
    let residuals: Vec<Real> = (0..n).map(|i| y[i] - fitted[i]).collect();
    let ssr: Real = residuals.iter().map(|e| e * e).sum();
    let ymean = y.iter().sum::<Real>() / n as Real;
    let sst: Real = y.iter().map(|v| (v - ymean) * (v - ymean)).sum();
    let dof = (n - p) as Real;
    let s2 = ssr / dof;
    let leverage: Vec<Real> = (0..n)
        .map(|i| {
            let row = a.row(i);
            (row * &ata_inv * row.transpose())[(0, 0)]
        })
        .collect();
    let mut loo_ss = 0.0;
    for i in 0..n {
        let one_minus_h = 1.0 - leverage[i];
        loo_ss += if one_minus_h > 1e-9 {
            (residuals[i] / one_minus_h).powi(2)
        } else {
            Real::INFINITY
        };
    }
    let studentized = (0..n)
        .map(|i| {
            let one_minus_h = 1.0 - leverage[i];
            if n < p + 2 || one_minus_h <= 1e-9 {
                return None;
            }
            let s2_i = (ssr - residuals[i] * residuals[i] / one_minus_h) / (dof - 1.0);
            if s2_i.is_nan() || s2_i <= 0.0 {
                return None;
            }
            Some(residuals[i] / (s2_i.sqrt() * one_minus_h.sqrt()))
        })
        .collect();
    let cov = ata_inv * s2;
    Ok(PolyFit {
        degree,
        centre,
        scale,
        coefficients: coef.iter().copied().collect(),
        covariance: (0..p)
            .map(|i| (0..p).map(|j| cov[(i, j)]).collect())
            .collect(),
        sigma: s2.sqrt(),
        r_squared: if sst > 0.0 {
            1.0 - ssr / sst
        } else {
            Real::NAN
        },
        rms: (ssr / n as Real).sqrt(),
        max_abs: residuals.iter().fold(0.0, |m: Real, e| m.max(e.abs())),
        loo_rms: (loo_ss / n as Real).sqrt(),
        residuals,
        leverage,
        studentized,
    })
}

/// How the degree of a fit was chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum DegreeChoice {
    /// The lowest degree whose leave-one-out RMS is within [`LOO_PARSIMONY`] of the best.
    LeaveOneOut,
    /// Given by the user (`--degree`).
    Given,
}

/// A fit with the leave-one-out RMS of every degree tried (index 0 = degree 1;
/// NaN where the session has too few poses for that degree).
#[derive(Debug, Clone, PartialEq)]
pub struct ChosenFit {
    pub fit: PolyFit,
    pub loo_rms_by_degree: Vec<Real>,
    pub choice: DegreeChoice,
}

/// Fits every degree the points allow (1-3) and keeps the one chosen by
/// leave-one-out error, or fits `degree` when given.
pub fn fit_chosen(x: &[Real], y: &[Real], degree: Option<usize>) -> anyhow::Result<ChosenFit> {
    let mut loo = vec![Real::NAN; MAX_DEGREE];
    let mut fits: Vec<PolyFit> = Vec::new();
    for d in 1..=MAX_DEGREE {
        if x.len() < d + 2 {
            break;
        }
        match fit_poly(x, y, d) {
            Ok(f) => {
                loo[d - 1] = f.loo_rms;
                fits.push(f);
            }
            Err(e) if Some(d) == degree => return Err(e),
            Err(_) => break,
        }
    }
    if let Some(d) = degree {
        let fit = match fits.iter().find(|f| f.degree == d) {
            Some(f) => f.clone(),
            None => fit_poly(x, y, d)?,
        };
        return Ok(ChosenFit {
            fit,
            loo_rms_by_degree: loo,
            choice: DegreeChoice::Given,
        });
    }
    if fits.is_empty() {
        // Reproduce the reason from degree 1.
        fit_poly(x, y, 1)?;
        bail!("no polynomial of degree 1 to {MAX_DEGREE} fits these poses");
    }
    let best = fits
        .iter()
        .map(|f| f.loo_rms)
        .fold(Real::INFINITY, Real::min);
    // Errors this small are the arithmetic's, not the data's (exact data): a tie.
    let roundoff = LOO_ROUNDOFF * y.iter().fold(0.0, |a: Real, v| a.max(v.abs()));
    let fit = fits
        .iter()
        .find(|f| f.loo_rms <= best * LOO_PARSIMONY + roundoff || f.loo_rms == best)
        .unwrap_or(&fits[0])
        .clone();
    Ok(ChosenFit {
        fit,
        loo_rms_by_degree: loo,
        choice: DegreeChoice::LeaveOneOut,
    })
}

/// The calibration of one angle sensor from its points, with the checks that make
/// a session degenerate. `unit` names the output unit in messages.
pub fn fit_sensor(
    sensor: AngleSensor,
    points: &[FitPoint],
    degree: Option<usize>,
    unit: &str,
) -> anyhow::Result<ChosenFit> {
    let name = sensor.name();
    if points.is_empty() {
        bail!("{name}: no pose has both hand-measured extensions and a sensor output");
    }
    let first = &points[0];
    if points.iter().all(|p| {
        (p.l1ex_m - first.l1ex_m).abs() <= SAME_POSE_M
            && (p.l2ex_m - first.l2ex_m).abs() <= SAME_POSE_M
    }) {
        bail!(
            "{name}: every sample is one pose (L1ex {:.4} m, L2ex {:.4} m): a fit needs poses that differ",
            first.l1ex_m,
            first.l2ex_m
        );
    }
    let (alo, ahi) = range(points.iter().map(|p| p.angle_deg));
    if ahi - alo < 1e-6 {
        let why = match sensor {
            AngleSensor::BoomAngle => format!(
                "the boom angle depends on L1ex only, and every pose has L1ex = {:.4} m",
                first.l1ex_m
            ),
            AngleSensor::BellcrankAngle => "vary L1ex or L2ex between poses".to_string(),
        };
        bail!("{name}: every pose gives the same angle ({alo:.3} deg): {why}");
    }
    let (xlo, xhi) = range(points.iter().map(|p| p.output));
    let noise = pooled_std(points);
    if xhi - xlo <= 1e-12 * xhi.abs().max(1.0) || (noise > 0.0 && xhi - xlo < noise) {
        bail!(
            "{name}: the sensor output stays at {:.6} {unit} (it changes by {:.3e} {unit} across poses whose angles span {:.3} deg; noise {:.3e} {unit}): is the sensor connected?",
            0.5 * (xlo + xhi),
            xhi - xlo,
            ahi - alo,
            noise
        );
    }
    if let Some(d) = degree
        && points.len() < d + 2
    {
        bail!(
            "{name}: degree {d} needs at least {} poses ({} coefficients and one degree of freedom for the residual), the session has {}",
            d + 2,
            d + 1,
            points.len()
        );
    }
    if points.len() < 3 {
        bail!(
            "{name}: a fit needs at least 3 poses (a line and one degree of freedom for the residual), the session has {}",
            points.len()
        );
    }
    let x: Vec<Real> = points.iter().map(|p| p.output).collect();
    let y: Vec<Real> = points.iter().map(|p| p.angle_deg).collect();
    fit_chosen(&x, &y, degree).map_err(|e| anyhow::anyhow!("{name}: {e}"))
}

/// The pooled within-pose standard deviation of the output (0 if no pose has two samples).
pub fn pooled_std(points: &[FitPoint]) -> Real {
    let (mut ss, mut dof) = (0.0, 0usize);
    for p in points.iter().filter(|p| p.samples > 1) {
        ss += p.output_std * p.output_std * (p.samples - 1) as Real;
        dof += p.samples - 1;
    }
    if dof == 0 {
        0.0
    } else {
        (ss / dof as Real).sqrt()
    }
}

/// (min, max) of finite values.
pub fn range(v: impl IntoIterator<Item = Real>) -> (Real, Real) {
    v.into_iter()
        .filter(|x| x.is_finite())
        .fold((Real::INFINITY, Real::NEG_INFINITY), |(a, b), x| {
            (a.min(x), b.max(x))
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn a_polynomial_is_recovered_exactly_and_leave_one_out_picks_its_degree() {
        // y = 3 - 2x + 0.5x^2 (a quadratic): every degree >= 2 reproduces it to
        // round-off, so parsimony picks 2; degree 1 cannot.
        let x: Vec<Real> = (0..9).map(|i| 0.5 + 0.5 * i as Real).collect();
        let y: Vec<Real> = x.iter().map(|x| 3.0 - 2.0 * x + 0.5 * x * x).collect();
        let c = fit_chosen(&x, &y, None).unwrap();
        assert_eq!(c.fit.degree, 2);
        assert!(c.loo_rms_by_degree[0] > 0.01, "{:?}", c.loo_rms_by_degree);
        for (xi, yi) in x.iter().zip(&y) {
            assert_relative_eq!(c.fit.eval(*xi), *yi, epsilon = 1e-11);
        }
        assert!(c.fit.max_abs < 1e-11);
    }

    #[test]
    fn a_line_through_noisy_points_matches_the_textbook_formulas() {
        // Simple regression: slope = Sxy / Sxx, var(slope) = s^2 / Sxx.
        let x = [1.0, 2.0, 3.0, 4.0, 5.0];
        let y = [1.1, 1.9, 3.2, 3.9, 5.1];
        let f = fit_poly(&x, &y, 1).unwrap();
        let (mx, my) = (3.0, 3.04);
        let sxx: Real = x.iter().map(|v| (v - mx) * (v - mx)).sum();
        let sxy: Real = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let slope = sxy / sxx;
        // u = (x - 3) / 2, so c1 = 2 slope and var(c1) = 4 var(slope).
        assert_relative_eq!(f.coefficients[1], 2.0 * slope, epsilon = 1e-12);
        assert_relative_eq!(f.coefficients[0], my, epsilon = 1e-12);
        let s2 = f.sigma * f.sigma;
        assert_relative_eq!(f.covariance[1][1], 4.0 * s2 / sxx, epsilon = 1e-12);
        // Leverage of a line: 1/n + (x - mean)^2 / Sxx.
        assert_relative_eq!(f.leverage[0], 0.2 + 4.0 / sxx, epsilon = 1e-12);
    }

    #[test]
    fn an_outlier_stands_out_by_its_studentized_residual() {
        let x: Vec<Real> = (0..10).map(|i| i as Real).collect();
        let noise = [
            0.01, -0.02, 0.015, -0.01, 0.0, 0.02, -0.015, 0.01, -0.005, 0.012,
        ];
        let mut y: Vec<Real> = x.iter().zip(noise).map(|(x, e)| 2.0 * x + e).collect();
        y[6] += 0.5;
        let f = fit_poly(&x, &y, 1).unwrap();
        let t: Vec<Real> = f.studentized.iter().map(|t| t.unwrap().abs()).collect();
        let worst = (0..10).max_by(|&a, &b| t[a].total_cmp(&t[b])).unwrap();
        assert_eq!(worst, 6);
        assert!(
            t[6] > STUDENTIZED_LIMIT
                && t.iter()
                    .enumerate()
                    .all(|(i, v)| i == 6 || *v < STUDENTIZED_LIMIT)
        );
    }

    #[test]
    fn too_few_poses_and_constant_outputs_are_errors() {
        let e = fit_poly(&[1.0, 2.0, 3.0], &[1.0, 2.0, 3.0], 2)
            .unwrap_err()
            .to_string();
        assert!(e.contains("at least 4 poses"), "{e}");
        let e = fit_poly(&[1.0, 1.0, 1.0], &[1.0, 2.0, 3.0], 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("same"), "{e}");
    }

    #[test]
    fn poses_group_by_value_in_order_of_first_appearance() {
        let l1 = [0.1, 0.1, 0.2, Real::NAN, 0.1, 0.2];
        let l2 = [0.3, 0.3, 0.3, 0.3, 0.3, 0.3];
        let (g, skipped) = group_poses(&l1, &l2);
        assert_eq!(skipped, 1);
        assert_eq!(g.len(), 2);
        assert_eq!(g[0].rows, vec![0, 1, 4]);
        assert_eq!(g[1].rows, vec![2, 5]);
    }

    #[test]
    fn tape_sensitivity_of_the_boom_angle_is_the_model_slope() {
        // The boom angle depends on L1ex only, so d/dL2ex = 0 and d/dL1ex equals a
        // coarse difference quotient over 1 mm.
        let m = Machine::reference();
        let (g, _) = group_poses(&[0.3], &[0.3]);
        let p = fit_points(&m, AngleSensor::BoomAngle, &g, &[2.0], 0.002).unwrap();
        assert_eq!(p[0].dangle_dl2ex_deg_per_m, 0.0);
        let a = |l1| deg(kinematics::forward(&m, l1, 0.3).unwrap().theta_boom);
        let coarse = (a(0.3005) - a(0.2995)) / 0.001;
        assert_relative_eq!(p[0].dangle_dl1ex_deg_per_m, coarse, max_relative = 1e-5);
        assert_relative_eq!(
            p[0].tape_angle_std_deg,
            0.002 * coarse.abs(),
            max_relative = 1e-5
        );
    }
}
