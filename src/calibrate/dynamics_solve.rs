//! The least-squares solver of `fit-dynamics` (docs/model.md §18): weighted, with the
//! rank from the SVD of the column-scaled design, and bias-compensated for the noise
//! of differentiated accelerations.
//!
//! Why the compensation: the accelerations come from noisy angles through a
//! differentiator, and the same noisy acceleration enters the known part of a row (the
//! machine file's masses times their accelerations, subtracted from the measured
//! force) and the inertia columns. Ordinary least squares then fits the noise: the
//! inertias move to cancel the masses' share of it (on the reference campaign with
//! 0.02 deg angle noise, the boom's inertia came out -2500 kg m^2 off, 3.5 standard
//! errors, the same sign every seed). Each row is affine in the accelerations,
//! x = x0 + sum_j dx_j e_j, y = y0 + sum_j dy_j e_j, with e the acceleration noise of
//! covariance S (from the extensions' noise and the filter's gain), so
//!   E[X^T X] = X0^T X0 + sum_rows dX S dX^T,  E[X^T y] = X0^T y0 + sum_rows dX S dy,
//! and subtracting the two sums gives the noise-free normal equations in expectation
//! (bias-compensated least squares). Units: N (per cylinder), the parameters' own.

use nalgebra::{DMatrix, DVector};

use crate::calibrate::dynamics::{Fit, Row, Unidentified};
use crate::math::Real;
use crate::math::effective_samples;

fn hint(name: &str) -> &'static str {
    if name.starts_with("tilt") {
        "move the tilt cylinder both ways (curl and dump) at two or more speeds, boom held"
    } else if name.starts_with("lift") {
        "lift and lower the boom at two or more speeds through the range"
    } else if name.starts_with("weight") {
        "lift the test weight at two speeds with the bucket at two tilt angles"
    } else {
        "add a tilt cycle at two boom heights (separates the bellcrank and bucket inertias from the boom's)"
    }
}

/// The residual of a row for parameters `theta` (N).
pub fn residual(r: &Row, theta: &[Real]) -> Real {
    r.y - r.x.iter().zip(theta).map(|(x, t)| x * t).sum::<Real>()
}

/// The noise correction of the normal equations: sum over rows of w dX S dX^T and
/// w dX S dy (w the row's weight), with S = L L^T factored per row.
fn correction(rows: &[Row], np: usize, sigma: &[Real; 2]) -> (DMatrix<Real>, DVector<Real>) {
    let mut cn = DMatrix::zeros(np, np);
    let mut cb = DVector::zeros(np);
    for r in rows {
        let w = 1.0 / (sigma[r.actuator] * sigma[r.actuator]);
        let s = r.cov;
        if s[0][0] <= 0.0 && s[1][1] <= 0.0 {
            continue;
        }
        // Cholesky of the 2x2 covariance (semi-definite: clamp).
        let l00 = s[0][0].max(0.0).sqrt();
        let l10 = if l00 > 0.0 { s[1][0] / l00 } else { 0.0 };
        let l11 = (s[1][1] - l10 * l10).max(0.0).sqrt();
        for (a, b) in [(l00, l10), (0.0, l11)] {
            // u = dx_0 a + dx_1 b, v = dy_0 a + dy_1 b.
            let u = DVector::from_fn(np, |c, _| r.dx[0][c] * a + r.dx[1][c] * b);
            let v = r.dy[0] * a + r.dy[1] * b;
            cn += &u * u.transpose() * w;
            cb += &u * (v * w);
        }
    }
    (cn, cb)
}

/// The parameter estimate and its unscaled covariance factor in the kept subspace:
/// bias-compensated when the corrected normal matrix stays positive definite there,
/// ordinary least squares otherwise. Returns (z, cov_z, compensated) in scaled units.
fn estimate(
    svd: &nalgebra::SVD<Real, nalgebra::Dyn, nalgebra::Dyn>,
    keep: &[bool],
    y: &DVector<Real>,
    cn: &DMatrix<Real>,
    cb: &DVector<Real>,
) -> (DVector<Real>, DMatrix<Real>, bool) {
    let (u, vt) = (svd.u.as_ref().unwrap(), svd.v_t.as_ref().unwrap());
    let idx: Vec<usize> = (0..keep.len()).filter(|&j| keep[j]).collect();
    let np = vt.ncols();
    let vk = DMatrix::from_fn(np, idx.len(), |c, k| vt[(idx[k], c)]);
    let s2 = DMatrix::from_fn(idx.len(), idx.len(), |a, b| {
        if a == b {
            svd.singular_values[idx[a]].powi(2)
        } else {
            0.0
        }
    });
    // A^T y in the kept subspace: S U^T y.
    let aty = DVector::from_fn(idx.len(), |k, _| {
        svd.singular_values[idx[k]] * u.column(idx[k]).dot(y)
    });
    let m = &s2 - vk.transpose() * cn * &vk;
    let rhs = &aty - vk.transpose() * cb;
    if let Some(ch) = m.clone().cholesky() {
        let minv = ch.inverse();
        let z = &vk * (&minv * rhs);
        // Sandwich: M^-1 (A^T A) M^-1 (times the residual variance, outside).
        let cov = &vk * (&minv * &s2 * &minv) * vk.transpose();
        return (z, cov, true);
    }
    let s2inv = DMatrix::from_fn(idx.len(), idx.len(), |a, b| {
        if a == b { 1.0 / s2[(a, a)] } else { 0.0 }
    });
    let z = &vk * (&s2inv * aty);
    let cov = &vk * s2inv * vk.transpose();
    (z, cov, false)
}

/// Weighted, bias-compensated least squares with SVD rank detection: directions with
/// a singular value below 1e-7 of the largest are not identifiable, left at zero and
/// named with the lift that would identify them.
pub fn solve(rows: &[Row], names: &[String], weights: &[Real]) -> Fit {
    let np = names.len();
    let mut sigma = [1.0; 2];
    let mut result = None;
    for _pass in 0..2 {
        let n = rows.len();
        let a = DMatrix::from_fn(n, np, |r, c| rows[r].x[c] / sigma[rows[r].actuator]);
        let y = DVector::from_fn(n, |r, _| rows[r].y / sigma[rows[r].actuator]);
        let scale: Vec<Real> = (0..np)
            .map(|c| {
                let s = a.column(c).norm();
                if s > 0.0 { s } else { 1.0 }
            })
            .collect();
        let mut as_ = a.clone();
        for c in 0..np {
            as_.column_mut(c).scale_mut(1.0 / scale[c]);
        }
        let (mut cn, mut cb) = correction(rows, np, &sigma);
        for r in 0..np {
            cb[r] /= scale[r];
            for c in 0..np {
                cn[(r, c)] /= scale[r] * scale[c];
            }
        }
        let svd = as_.svd(true, true);
        let vt = svd.v_t.as_ref().unwrap();
        let smax = svd.singular_values.max();
        let keep: Vec<bool> = svd
            .singular_values
            .iter()
            .map(|&s| s > 1e-7 * smax && s > 0.0)
            .collect();
        let mut unid = Vec::new();
        for (j, &k) in keep.iter().enumerate() {
            if k {
                continue;
            }
            let vj = vt.row(j).transpose();
            let mut parts: Vec<(String, Real)> = (0..np)
                .filter(|&c| vj[c].abs() > 0.05)
                .map(|c| (names[c].clone(), vj[c]))
                .collect();
            parts.sort_by(|a, b| b.1.abs().total_cmp(&a.1.abs()));
            let h = parts.first().map(|p| hint(&p.0)).unwrap_or("");
            unid.push(Unidentified {
                parameters: parts,
                hint: h.to_string(),
            });
        }
        let (z, cov_s, compensated) = estimate(&svd, &keep, &y, &cn, &cb);
        let theta: Vec<Real> = (0..np).map(|c| z[c] / scale[c]).collect();
        result = Some(statistics(
            rows,
            names,
            weights,
            theta,
            &cov_s,
            &scale,
            &svd.singular_values,
            &keep,
            &sigma,
            unid,
            compensated,
        ));
        let rms = result.as_ref().map(|f: &Fit| f.residual_rms_n).unwrap();
        for i in 0..2 {
            if rms[i] > 0.0 {
                sigma[i] = rms[i];
            }
        }
    }
    result.expect("two passes ran")
}

/// Residuals, the covariance scaled by the residual variance and by n / n_eff for
/// the residuals' autocorrelation, and the rest of the fit's figures.
#[allow(clippy::too_many_arguments)]
fn statistics(
    rows: &[Row],
    names: &[String],
    weights: &[Real],
    theta: Vec<Real>,
    cov_s: &DMatrix<Real>,
    scale: &[Real],
    singular: &DVector<Real>,
    keep: &[bool],
    sigma: &[Real; 2],
    unidentified: Vec<Unidentified>,
    compensated: bool,
) -> Fit {
    let np = names.len();
    let mut ss = [0.0; 2];
    let mut cnt = [0usize; 2];
    let mut chi2 = 0.0;
    for r in rows {
        let e = residual(r, &theta);
        ss[r.actuator] += e * e;
        cnt[r.actuator] += 1;
        chi2 += (e / sigma[r.actuator]).powi(2);
    }
    let rms = [0, 1].map(|i| {
        if cnt[i] > 0 {
            (ss[i] / cnt[i] as Real).sqrt()
        } else {
            0.0
        }
    });
    let rank = keep.iter().filter(|&&k| k).count();
    chi2 /= (rows.len() as Real - rank as Real).max(1.0);
    // The residuals are correlated over the differentiator's window (and any
    // unmodelled smooth force): inflate by n / n_eff of the worse actuator.
    let mut inflate: Real = 1.0;
    for i in 0..2 {
        let e: Vec<Real> = rows
            .iter()
            .filter(|r| r.actuator == i)
            .map(|r| residual(r, &theta))
            .collect();
        if e.len() > 2 {
            inflate = inflate.max(e.len() as Real / effective_samples(&e));
        }
    }
    let covariance: Vec<Vec<Real>> = (0..np)
        .map(|r| {
            (0..np)
                .map(|c| cov_s[(r, c)] * chi2 * inflate / (scale[r] * scale[c]))
                .collect()
        })
        .collect();
    let se = (0..np).map(|c| covariance[c][c].sqrt()).collect();
    let kept = singular
        .iter()
        .zip(keep)
        .filter(|(_, k)| **k)
        .map(|(s, _)| *s);
    let smin = kept.clone().fold(Real::INFINITY, Real::min);
    let smax = kept.fold(0.0, Real::max);
    Fit {
        names: names.to_vec(),
        estimate: theta,
        se,
        covariance,
        residual_rms_n: rms,
        rows: cnt,
        rank,
        condition: smax / smin,
        unidentified,
        weights: weights.to_vec(),
        noise_compensated: compensated,
    }
}
