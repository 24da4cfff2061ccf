//! The solutions of fit-masses' regression (docs/model.md §12): the unbounded least
//! squares by SVD of the column-scaled regressor (rank, identifiability, standard
//! errors, correlations) and the bounded one as a quadratic program (clarabel:
//! masses positive, CoGs in a box, corrections within tolerances); residual
//! statistics per cylinder (N).

use nalgebra::{DMatrix, DVector};

use super::{Bounds, Param, Regression, nominal};
use crate::machine::Machine;
use crate::math::Real;

/// The unbounded least-squares solution and what the data can identify.
#[derive(Debug, Clone)]
pub struct Fit {
    /// Parameters that were fitted (identifiable).
    pub fitted: Vec<Param>,
    /// Parameters held at nominal because the data cannot identify them.
    pub held: Vec<Param>,
    /// Corrections (value - nominal) of `fitted`.
    pub corrections: Vec<Real>,
    /// Standard errors of `fitted`.
    pub std_errors: Vec<Real>,
    /// Correlation matrix of `fitted` (row-major, fitted.len()^2).
    pub correlations: Vec<Vec<Real>>,
    pub rank: usize,
    /// Condition number of the column-scaled regressor of the fitted parameters.
    pub condition: Real,
    /// Residual standard deviation of the weighted rows (1 = residuals as large as
    /// the measurement uncertainty says).
    pub sigma: Real,
}

/// Which of two aliased parameters the fit keeps: the bucket first (its nominal mass is
/// known to be off, docs/model.md §11-12), then the force offsets, the bellcrank, the boom,
/// and the lumped minor masses last.
fn keep_priority(p: Param) -> u8 {
    match p {
        Param::BucketMass | Param::BucketMx | Param::BucketMz => 5,
        Param::LiftOffset | Param::TiltOffset => 4,
        Param::BellcrankMass | Param::BellcrankMx | Param::BellcrankMz => 3,
        Param::BoomMx | Param::BoomMz => 2,
        Param::MinorScale => 1,
    }
}

/// Relative singular-value threshold below which a direction is not identifiable.
pub const RANK_TOL: Real = 1e-7;

fn column_scales(phi: &DMatrix<Real>) -> Vec<Real> {
    (0..phi.ncols())
        .map(|j| {
            let n = phi.column(j).norm();
            if n > 0.0 { n } else { 1.0 }
        })
        .collect()
}

/// Solves the unbounded problem by SVD, dropping parameters the data cannot identify
/// (a zero column, or the largest component of a null direction) one at a time.
pub fn solve_unbounded(reg: &Regression) -> Fit {
    let mut keep: Vec<usize> = (0..reg.params.len()).collect();
    let mut held = Vec::new();
    let max_norm = (0..reg.phi.ncols())
        .map(|j| reg.phi.column(j).norm())
        .fold(0.0, Real::max);
    // A column whose every entry is round-off next to the others carries no information.
    keep.retain(|&j| {
        let ok = reg.phi.column(j).norm() > 1e-9 * max_norm.max(1e-300)
            && reg.phi.column(j).norm() > 1e-9;
        if !ok {
            held.push(reg.params[j]);
        }
        ok
    });
    loop {
        let sub = reg.phi.select_columns(&keep);
        let scales = column_scales(&sub);
        let mut scaled = sub.clone();
        for (j, s) in scales.iter().enumerate() {
            scaled.column_mut(j).unscale_mut(*s);
        }
        let svd = scaled.clone().svd(true, true);
        let (smax, smin_idx) = {
            let sv = &svd.singular_values;
            let mut imin = 0;
            for i in 0..sv.len() {
                if sv[i] < sv[imin] {
                    imin = i;
                }
            }
            (sv.max(), imin)
        };
        let smin = svd.singular_values[smin_idx];
        if keep.len() > 1 && smin < RANK_TOL * smax && !keep.is_empty() {
            // Drop a parameter of the null direction: among those with a large share
            // of it, the one the fit least wants to keep (see `keep_priority`).
            let vt = svd.v_t.as_ref().unwrap();
            let row = vt.row(smin_idx);
            let big = row.iter().fold(0.0, |a: Real, v| a.max(v.abs()));
            let mut worst = usize::MAX;
            for j in 0..row.len() {
                if row[j].abs() >= 0.3 * big
                    && (worst == usize::MAX
                        || keep_priority(reg.params[keep[j]])
                            < keep_priority(reg.params[keep[worst]]))
                {
                    worst = j;
                }
            }
            held.push(reg.params[keep[worst]]);
            keep.remove(worst);
            continue;
        }
        let x_scaled = svd.solve(&reg.residual0, 0.0).expect("svd with u and v");
        let corrections: Vec<Real> = (0..keep.len()).map(|j| x_scaled[j] / scales[j]).collect();
        let n = reg.phi.nrows();
        let k = keep.len();
        let fitted_res = &reg.residual0 - &sub * DVector::from_vec(corrections.clone());
        let dof = n.saturating_sub(k).max(1);
        let sigma = (fitted_res.norm_squared() / dof as Real).sqrt();
        // Cov = sigma^2 (Phi^T Phi)^-1 = sigma^2 V S^-2 V^T in scaled coordinates.
        let vt = svd.v_t.as_ref().unwrap();
        let mut cov = DMatrix::zeros(k, k);
        for a in 0..k {
            for b in 0..k {
                let mut s = 0.0;
                for i in 0..k {
                    let sv = svd.singular_values[i];
                    s += vt[(i, a)] * vt[(i, b)] / (sv * sv);
                }
                cov[(a, b)] = sigma * sigma * s / (scales[a] * scales[b]);
            }
        }
        let std_errors: Vec<Real> = (0..k).map(|a| cov[(a, a)].sqrt()).collect();
        let correlations = (0..k)
            .map(|a| {
                (0..k)
                    .map(|b| cov[(a, b)] / (std_errors[a] * std_errors[b]))
                    .collect()
            })
            .collect();
        held.sort();
        return Fit {
            fitted: keep.iter().map(|&j| reg.params[j]).collect(),
            held,
            corrections,
            std_errors,
            correlations,
            rank: k,
            condition: smax / smin,
            sigma,
        };
    }
}

/// Lower and upper bounds of every parameter's value, plus the CoG-box rows
/// (linear in (m, m c): c_lo m - m c <= 0 and m c - c_hi m <= 0).
struct Constraints {
    /// Rows a x <= b over the fitted parameters' corrections.
    a: Vec<Vec<Real>>,
    b: Vec<Real>,
}

fn constraints(m: &Machine, fitted: &[Param], bounds: &Bounds) -> Constraints {
    let idx = |p: Param| fitted.iter().position(|q| *q == p);
    let k = fitted.len();
    let mut a = Vec::new();
    let mut b = Vec::new();
    let mut push = |row: Vec<Real>, rhs: Real| {
        a.push(row);
        b.push(rhs);
    };
    for (j, p) in fitted.iter().enumerate() {
        let nom = nominal(m, *p);
        let half = match p {
            Param::BellcrankMass | Param::BucketMass => bounds.mass_fraction * nom.abs(),
            Param::MinorScale => bounds.minor_fraction,
            Param::LiftOffset | Param::TiltOffset => bounds.offset_n,
            // First moments: limited through the CoG box below; a loose box here too.
            Param::BoomMx | Param::BoomMz => bounds.cog_box_m * m.boom.mass,
            Param::BellcrankMx | Param::BellcrankMz => {
                bounds.cog_box_m * m.bellcrank.mass * (1.0 + bounds.mass_fraction)
            }
            Param::BucketMx | Param::BucketMz => {
                bounds.cog_box_m * m.bucket.mass * (1.0 + bounds.mass_fraction)
            }
        };
        let mut up = vec![0.0; k];
        up[j] = 1.0;
        push(up, half);
        let mut lo = vec![0.0; k];
        lo[j] = -1.0;
        // Masses stay positive: correction >= -nominal.
        let lower = match p {
            Param::BellcrankMass | Param::BucketMass => half.min(nom),
            Param::MinorScale => half.min(1.0),
            _ => half,
        };
        push(lo, lower);
    }
    // CoG boxes for bodies whose mass and first moments are both fitted.
    for (mass, mx, mz, body) in [
        (
            Param::BellcrankMass,
            Param::BellcrankMx,
            Param::BellcrankMz,
            m.bellcrank,
        ),
        (
            Param::BucketMass,
            Param::BucketMx,
            Param::BucketMz,
            m.bucket,
        ),
    ] {
        let Some(im) = idx(mass) else { continue };
        for (moment, c_nom) in [(mx, body.cog.x), (mz, body.cog.y)] {
            let Some(ic) = idx(moment) else { continue };
            let (lo, hi) = (c_nom - bounds.cog_box_m, c_nom + bounds.cog_box_m);
            let (m0, mc0) = (body.mass, body.mass * c_nom);
            // (mc0 + d_mc) - hi (m0 + d_m) <= 0
            let mut r = vec![0.0; k];
            r[ic] = 1.0;
            r[im] = -hi;
            push(r, hi * m0 - mc0);
            // lo (m0 + d_m) - (mc0 + d_mc) <= 0
            let mut r = vec![0.0; k];
            r[ic] = -1.0;
            r[im] = lo;
            push(r, mc0 - lo * m0);
        }
    }
    Constraints { a, b }
}

/// The bounded solution (a quadratic program solved with clarabel).
#[derive(Debug, Clone)]
pub struct BoundedFit {
    pub corrections: Vec<Real>,
    /// Constraint rows active at the solution (slack below a tolerance).
    pub active: usize,
    pub status: String,
}

/// Solves min |Phi d - r0|^2 subject to the bounds, over the parameters `fit.fitted`.
pub fn solve_bounded(
    m: &Machine,
    reg: &Regression,
    fit: &Fit,
    bounds: &Bounds,
) -> Result<BoundedFit, String> {
    use clarabel::algebra::CscMatrix;
    use clarabel::solver::{
        DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus,
    };

    let cols: Vec<usize> = fit
        .fitted
        .iter()
        .map(|p| reg.params.iter().position(|q| q == p).unwrap())
        .collect();
    let sub = reg.phi.select_columns(&cols);
    let scales = column_scales(&sub);
    let k = cols.len();
    // Scaled variables y = d * scale: Phi d = (Phi / scale) y.
    let mut scaled = sub.clone();
    for (j, s) in scales.iter().enumerate() {
        scaled.column_mut(j).unscale_mut(*s);
    }
    let norm = reg.residual0.norm().max(1.0);
    let p_dense = scaled.transpose() * &scaled;
    let q_vec = -(scaled.transpose() * &reg.residual0) / norm;
    let cons = constraints(m, &fit.fitted, bounds);
    let a_rows: Vec<Vec<Real>> = cons
        .a
        .iter()
        .map(|r| (0..k).map(|j| r[j] / scales[j]).collect())
        .collect();
    let b_vec: Vec<Real> = cons.b.iter().map(|b| b / norm).collect();

    let p_upper: Vec<Vec<Real>> = (0..k)
        .map(|i| {
            (0..k)
                .map(|j| if j >= i { p_dense[(i, j)] } else { 0.0 })
                .collect()
        })
        .collect();
    let p_csc = CscMatrix::from(&p_upper);
    let a_csc = CscMatrix::from(&a_rows);
    let q: Vec<Real> = q_vec.iter().copied().collect();
    let cones = [NonnegativeConeT(b_vec.len())];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .tol_gap_abs(1e-12)
        .tol_gap_rel(1e-12)
        .tol_feas(1e-12)
        .build()
        .map_err(|e| format!("clarabel settings: {e:?}"))?;
    let mut solver = DefaultSolver::new(&p_csc, &q, &a_csc, &b_vec, &cones, settings)
        .map_err(|e| format!("clarabel setup: {e:?}"))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(format!(
            "the bounded fit did not solve: clarabel status {status:?}"
        ));
    }
    let corrections: Vec<Real> = solver
        .solution
        .x
        .iter()
        .zip(&scales)
        .map(|(y, s)| y * norm / s)
        .collect();
    let active = solver
        .solution
        .s
        .iter()
        .zip(&b_vec)
        .filter(|(s, b)| **s < 1e-7 * (1.0 + b.abs()))
        .count();
    Ok(BoundedFit {
        corrections,
        active,
        status: format!("{status:?}"),
    })
}

/// Before/after residuals per cylinder (N): RMS and max |.|.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct ResidualStats {
    pub lift_rms_n: Real,
    pub lift_max_abs_n: Real,
    pub tilt_rms_n: Real,
    pub tilt_max_abs_n: Real,
}

/// Residual statistics (N) of a weighted `residual` (rows as in `reg.rows`).
pub fn residual_stats(reg: &Regression, residual: &DVector<Real>) -> ResidualStats {
    let mut out = ResidualStats {
        lift_rms_n: 0.0,
        lift_max_abs_n: 0.0,
        tilt_rms_n: 0.0,
        tilt_max_abs_n: 0.0,
    };
    let (mut nl, mut nt) = (0usize, 0usize);
    for (r, &(_, lift)) in reg.rows.iter().enumerate() {
        let v = residual[r] / reg.weights[r];
        if lift {
            out.lift_rms_n += v * v;
            out.lift_max_abs_n = out.lift_max_abs_n.max(v.abs());
            nl += 1;
        } else {
            out.tilt_rms_n += v * v;
            out.tilt_max_abs_n = out.tilt_max_abs_n.max(v.abs());
            nt += 1;
        }
    }
    out.lift_rms_n = if nl > 0 {
        (out.lift_rms_n / nl as Real).sqrt()
    } else {
        0.0
    };
    out.tilt_rms_n = if nt > 0 {
        (out.tilt_rms_n / nt as Real).sqrt()
    } else {
        0.0
    };
    out
}

/// The weighted residual after applying `corrections` to `params_subset` (others at nominal).
pub fn residual_after(
    reg: &Regression,
    params_subset: &[Param],
    corrections: &[Real],
) -> DVector<Real> {
    let mut d = DVector::zeros(reg.params.len());
    for (p, c) in params_subset.iter().zip(corrections) {
        let j = reg.params.iter().position(|q| q == p).unwrap();
        d[j] = *c;
    }
    &reg.residual0 - &reg.phi * d
}
