//! Mass and centre-of-gravity corrections by (constrained) least squares (docs/model.md §12).
//!
//! With the pose known, the quasi-static cylinder forces are linear in each body's
//! mass m and first moment m*c (CoG times mass, in the body frame): the weight m g
//! acts at pin + R c, so its force is linear in m and its moment linear in m c. The
//! regressor columns come from the model itself by superposition (forces with one
//! unit of one parameter minus forces without it), so any model the facade offers
//! (analytical or numerical, link and cylinder masses included) can serve.
//!
//! Identifiability: a body that turns about a fixed pin (the boom about O) shows
//! only its first moment in the cylinder forces, not m and c apart; the boom is
//! therefore fitted by its first moments with its mass held at nominal. Columns the
//! data cannot tell apart are found by rank (SVD of the column-scaled regressor),
//! held at nominal and named.
//!
//! Units: masses kg, first moments kg m, forces N; parameters are absolute values
//! (nominal + correction).

use nalgebra::{DMatrix, DVector};

use crate::analysis::steady::Samples;
use crate::machine::Machine;
use crate::math::{Real, Vec2, v2};
use crate::model::{self, ModelError, ModelKind, Options, Pose};

/// One fitted parameter.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Param {
    /// Boom first moment about O, x component in the boom frame (kg m).
    BoomMx,
    /// Boom first moment about O, z component in the boom frame (kg m).
    BoomMz,
    BellcrankMass,
    BellcrankMx,
    BellcrankMz,
    BucketMass,
    BucketMx,
    BucketMz,
    /// A scale factor on the link and cylinder masses together (1 = nominal).
    MinorScale,
    /// A constant offset of the measured lift force, total (N).
    LiftOffset,
    /// A constant offset of the measured tilt force (N).
    TiltOffset,
}

/// Which body a parameter belongs to (for `--params`).
pub const BODIES: [&str; 5] = ["boom", "bellcrank", "bucket", "minor", "offsets"];

impl Param {
    pub fn name(self) -> &'static str {
        match self {
            Param::BoomMx => "boom.first_moment_x",
            Param::BoomMz => "boom.first_moment_z",
            Param::BellcrankMass => "bellcrank.mass",
            Param::BellcrankMx => "bellcrank.first_moment_x",
            Param::BellcrankMz => "bellcrank.first_moment_z",
            Param::BucketMass => "bucket.mass",
            Param::BucketMx => "bucket.first_moment_x",
            Param::BucketMz => "bucket.first_moment_z",
            Param::MinorScale => "minor.scale",
            Param::LiftOffset => "offset.lift_total",
            Param::TiltOffset => "offset.tilt",
        }
    }
    pub fn unit(self) -> &'static str {
        match self {
            Param::BellcrankMass | Param::BucketMass => "kg",
            Param::MinorScale => "1",
            Param::LiftOffset | Param::TiltOffset => "N",
            _ => "kg m",
        }
    }
    /// The parameters of a body named in `--params`.
    pub fn of_body(body: &str) -> Option<&'static [Param]> {
        Some(match body {
            "boom" => &[Param::BoomMx, Param::BoomMz],
            "bellcrank" => &[Param::BellcrankMass, Param::BellcrankMx, Param::BellcrankMz],
            "bucket" => &[Param::BucketMass, Param::BucketMx, Param::BucketMz],
            "minor" => &[Param::MinorScale],
            "offsets" => &[Param::LiftOffset, Param::TiltOffset],
            _ => return None,
        })
    }
    /// What kind of data would identify it, for the output when it is not identified.
    pub fn hint(self) -> &'static str {
        match self {
            Param::BoomMx | Param::BoomMz => "lift-sweep windows over a wide range of boom angles",
            Param::BellcrankMass => "lift-force windows at several boom angles with the tilt held",
            Param::BellcrankMx | Param::BellcrankMz => {
                "tilt-force windows over a wide range of bellcrank angles"
            }
            Param::BucketMass | Param::BucketMx | Param::BucketMz => {
                "tilt-sweep windows at several bucket angles, at two or more boom heights"
            }
            Param::MinorScale => {
                "windows over the whole lift stroke (the cylinders' weight moment changes with the boom angle)"
            }
            Param::LiftOffset | Param::TiltOffset => {
                "windows at very different force levels of the same cylinder"
            }
        }
    }
}

/// Nominal value of a parameter on machine `m`.
pub fn nominal(m: &Machine, p: Param) -> Real {
    match p {
        Param::BoomMx => m.boom.mass * m.boom.cog.x,
        Param::BoomMz => m.boom.mass * m.boom.cog.y,
        Param::BellcrankMass => m.bellcrank.mass,
        Param::BellcrankMx => m.bellcrank.mass * m.bellcrank.cog.x,
        Param::BellcrankMz => m.bellcrank.mass * m.bellcrank.cog.y,
        Param::BucketMass => m.bucket.mass,
        Param::BucketMx => m.bucket.mass * m.bucket.cog.x,
        Param::BucketMz => m.bucket.mass * m.bucket.cog.y,
        Param::MinorScale => 1.0,
        Param::LiftOffset | Param::TiltOffset => 0.0,
    }
}

/// One steady-state observation: a pose and the measured forces (N), either may be absent.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    pub l1ex: Real,
    pub l2ex: Real,
    /// Measured total lift force (N).
    pub lift_total: Option<Real>,
    /// Measured tilt force (N).
    pub tilt: Option<Real>,
    /// Standard uncertainty of the measured lift and tilt force means (N, > 0): the
    /// rows are weighted by 1 / sigma.
    pub sigma: (Real, Real),
}

/// Bounds of the constrained fit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Largest correction of a mass, as a fraction of its nominal value.
    pub mass_fraction: Real,
    /// Half-width of the box around the nominal CoG (m) in each body-frame axis.
    pub cog_box_m: Real,
    /// Largest change of the minor-mass scale (fraction).
    pub minor_fraction: Real,
    /// Largest force offset (N).
    pub offset_n: Real,
}

impl Default for Bounds {
    fn default() -> Self {
        Bounds {
            mass_fraction: 0.3,
            cog_box_m: 0.2,
            minor_fraction: 0.5,
            offset_n: 20_000.0,
        }
    }
}

/// The regression: rows are (sample, cylinder) pairs; columns the parameters.
#[derive(Debug, Clone)]
pub struct Regression {
    pub params: Vec<Param>,
    /// d force / d parameter.
    pub phi: DMatrix<Real>,
    /// Measured force minus the model's force at the nominal parameters (N).
    pub residual0: DVector<Real>,
    /// For each row: sample index and whether it is the lift (true) or tilt row.
    pub rows: Vec<(usize, bool)>,
    /// Row weights 1 / sigma (1/N); `phi` and `residual0` are multiplied by them.
    pub weights: Vec<Real>,
}

/// Applies parameter values to a copy of the machine (first moments -> CoGs).
fn apply(m: &Machine, params: &[Param], values: &[Real]) -> (Machine, Vec2) {
    let mut out = m.clone();
    let mut offsets = Vec2::zeros();
    let get = |p: Param| {
        params
            .iter()
            .position(|q| *q == p)
            .map(|i| values[i])
            .unwrap_or_else(|| nominal(m, p))
    };
    // Boom: mass held at nominal, CoG = first moment / mass.
    let bm = m.boom.mass;
    out.boom.cog = v2(get(Param::BoomMx) / bm, get(Param::BoomMz) / bm);
    let set = |mass: Real, mx: Real, mz: Real, nominal_cog: Vec2| {
        if mass.abs() > 1e-12 {
            v2(mx / mass, mz / mass)
        } else {
            nominal_cog
        }
    };
    let (cm, cx, cz) = (
        get(Param::BellcrankMass),
        get(Param::BellcrankMx),
        get(Param::BellcrankMz),
    );
    out.bellcrank.cog = set(cm, cx, cz, m.bellcrank.cog);
    out.bellcrank.mass = cm;
    let (km, kx, kz) = (
        get(Param::BucketMass),
        get(Param::BucketMx),
        get(Param::BucketMz),
    );
    out.bucket.cog = set(km, kx, kz, m.bucket.cog);
    out.bucket.mass = km;
    let s = get(Param::MinorScale);
    out.link_mass *= s;
    out.lift.case_mass *= s;
    out.lift.rod_mass *= s;
    out.tilt.case_mass *= s;
    out.tilt.rod_mass *= s;
    offsets.x = get(Param::LiftOffset);
    offsets.y = get(Param::TiltOffset);
    (out, offsets)
}

/// The machine with the fitted values written in (masses and CoGs in the raw file
/// too, so it serialises in schema 1). Offsets are not part of a machine.
pub fn corrected_machine(m: &Machine, params: &[Param], values: &[Real]) -> Machine {
    let (mut out, _) = apply(m, params, values);
    out.raw.boom.cog = [out.boom.cog.x, out.boom.cog.y];
    out.raw.bellcrank.mass = out.bellcrank.mass;
    out.raw.bellcrank.cog = [out.bellcrank.cog.x, out.bellcrank.cog.y];
    out.raw.bucket.mass = out.bucket.mass;
    out.raw.bucket.cog = [out.bucket.cog.x, out.bucket.cog.y];
    out.raw.link.mass = out.link_mass;
    out.raw.lift_cylinder.case_mass = out.lift.case_mass;
    out.raw.lift_cylinder.rod_mass = out.lift.rod_mass;
    out.raw.tilt_cylinder.case_mass = out.tilt.case_mass;
    out.raw.tilt_cylinder.rod_mass = out.tilt.rod_mass;
    out
}

/// Forces (lift total, tilt) at every sample for parameter values `values`.
fn model_forces(
    m: &Machine,
    kind: ModelKind,
    poses: &[Pose],
    params: &[Param],
    values: &[Real],
) -> Result<Vec<(Real, Real)>, ModelError> {
    let (mm, off) = apply(m, params, values);
    let opts = Options { minor_masses: true };
    // The CoG points of a pose belong to the machine: solve the pose again for this one.
    poses
        .iter()
        .map(|p| {
            let pose = model::pose(&mm, kind, p.l1ex, p.l2ex)?;
            model::forces(&mm, kind, opts, &pose, Vec2::zeros())
                .map(|f| (f.lift_total + off.x, f.tilt + off.y))
        })
        .collect()
}

/// Builds the regression from the model: columns by superposition (the forces are
/// affine in the parameters, so one evaluation per parameter gives each column exactly).
pub fn build(
    m: &Machine,
    kind: ModelKind,
    samples: &[Sample],
    params: &[Param],
) -> Result<Regression, ModelError> {
    let poses: Vec<Pose> = samples
        .iter()
        .map(|s| model::pose(m, kind, s.l1ex, s.l2ex))
        .collect::<Result<_, _>>()?;
    let nominal_values: Vec<Real> = params.iter().map(|p| nominal(m, *p)).collect();
    let f0 = model_forces(m, kind, &poses, params, &nominal_values)?;
    let mut rows = Vec::new();
    for (i, s) in samples.iter().enumerate() {
        if s.lift_total.is_some() {
            rows.push((i, true));
        }
        if s.tilt.is_some() {
            rows.push((i, false));
        }
    }
    let pick = |f: &[(Real, Real)], (i, lift): (usize, bool)| if lift { f[i].0 } else { f[i].1 };
    let mut phi = DMatrix::zeros(rows.len(), params.len());
    for j in 0..params.len() {
        // Parameters enter affinely: a unit step gives the column exactly (up to round-off).
        let step = column_step(params[j]);
        let mut v = nominal_values.clone();
        v[j] += step;
        let f1 = model_forces(m, kind, &poses, params, &v)?;
        for (r, row) in rows.iter().enumerate() {
            phi[(r, j)] = (pick(&f1, *row) - pick(&f0, *row)) / step;
        }
    }
    let weights: Vec<Real> = rows
        .iter()
        .map(|&(i, lift)| {
            let s = if lift {
                samples[i].sigma.0
            } else {
                samples[i].sigma.1
            };
            1.0 / s.max(1e-9)
        })
        .collect();
    let residual0 = DVector::from_iterator(
        rows.len(),
        rows.iter().zip(&weights).map(|(&(i, lift), w)| {
            let meas = if lift {
                samples[i].lift_total.unwrap()
            } else {
                samples[i].tilt.unwrap()
            };
            (meas - pick(&f0, (i, lift))) * w
        }),
    );
    for (r, w) in weights.iter().enumerate() {
        phi.row_mut(r).scale_mut(*w);
    }
    Ok(Regression {
        params: params.to_vec(),
        phi,
        residual0,
        rows,
        weights,
    })
}

/// A step that keeps the superposition well above round-off for each parameter.
fn column_step(p: Param) -> Real {
    match p {
        Param::MinorScale => 1.0,
        Param::LiftOffset | Param::TiltOffset => 1000.0,
        _ => 100.0,
    }
}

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

/// One steady-state window turned into a regression sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSample {
    pub start_s: Real,
    pub end_s: Real,
    pub samples: usize,
    pub sample: Sample,
    /// Left out of the fit (the bucket may rest on the ground: L1ex below the limit).
    pub excluded: bool,
}

/// What counts as still, for [`window_samples`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowRules {
    pub steady: crate::analysis::steady::Options,
    /// m/s
    pub max_extension_rate: Real,
    /// Pa/s
    pub max_pressure_rate: Real,
    /// m: windows below are excluded (ground contact).
    pub min_l1ex: Real,
    /// N: the smallest standard error a window mean is given (sensor resolution).
    pub sigma_floor_n: Real,
}

/// Finds the steady-state windows of a log and averages each into a [`Sample`]:
/// mean L1ex, L2ex, total lift force (the per-actuator force from the pressures times
/// the count) and tilt force, with the standard error of each mean (floored).
/// Windows with mean L1ex below `min_l1ex` are marked excluded.
pub fn window_samples(
    m: &Machine,
    a: &Samples<'_>,
    rules: &WindowRules,
) -> Result<Vec<WindowSample>, crate::analysis::steady::SteadyError> {
    use crate::analysis::steady::{self, Signal};
    let sig = |name, values, max_rate| Signal {
        name,
        values,
        max_rate,
    };
    let signals = [
        sig("l1ex", a.l1ex, rules.max_extension_rate),
        sig("l2ex", a.l2ex, rules.max_extension_rate),
        sig("p_lift_piston", a.p_lift_piston, rules.max_pressure_rate),
        sig("p_lift_rod", a.p_lift_rod, rules.max_pressure_rate),
        sig("p_tilt_piston", a.p_tilt_piston, rules.max_pressure_rate),
        sig("p_tilt_rod", a.p_tilt_rod, rules.max_pressure_rate),
    ];
    let found = steady::find(a.time, &signals, &rules.steady)?;
    let (lc, tc) = (m.lift.count as Real, m.tilt.count as Real);
    let mut out = Vec::new();
    for w in &found.windows {
        let r = w.range();
        let lift: Vec<Real> = r
            .clone()
            .map(|i| {
                m.lift
                    .force_from_pressures(a.p_lift_piston[i], a.p_lift_rod[i])
                    * lc
            })
            .collect();
        let tilt: Vec<Real> = r
            .clone()
            .map(|i| {
                m.tilt
                    .force_from_pressures(a.p_tilt_piston[i], a.p_tilt_rod[i])
                    * tc
            })
            .collect();
        let (sl, st) = (steady::stats(&lift), steady::stats(&tilt));
        let (s1, s2) = (steady::stats(&a.l1ex[r.clone()]), steady::stats(&a.l2ex[r]));
        if sl.n == 0 || st.n == 0 || s1.n == 0 || s2.n == 0 {
            continue;
        }
        let se = |s: &steady::Stats| (s.std / (s.n as Real).sqrt()).max(rules.sigma_floor_n);
        out.push(WindowSample {
            start_s: w.start_time(a.time),
            end_s: w.end_time(a.time),
            samples: w.samples(),
            sample: Sample {
                l1ex: s1.mean,
                l2ex: s2.mean,
                lift_total: Some(sl.mean),
                tilt: Some(st.mean),
                sigma: (se(&sl), se(&st)),
            },
            excluded: s1.mean < rules.min_l1ex,
        });
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::kinematics;

    fn grid_samples(truth: &Machine) -> Vec<Sample> {
        let mut out = Vec::new();
        for i in 0..6 {
            for j in 0..6 {
                let (l1, l2) = (0.05 + 0.13 * i as Real, 0.05 + 0.1 * j as Real);
                let Ok(p) = kinematics::forward(truth, l1, l2) else {
                    continue;
                };
                let f = model::forces(
                    truth,
                    ModelKind::Analytical,
                    Options { minor_masses: true },
                    &p,
                    Vec2::zeros(),
                )
                .unwrap();
                out.push(Sample {
                    l1ex: l1,
                    l2ex: l2,
                    lift_total: Some(f.lift_total),
                    tilt: Some(f.tilt),
                    sigma: (100.0, 100.0),
                });
            }
        }
        out
    }

    #[test]
    fn a_bucket_without_its_cutting_edge_is_recovered_exactly_without_noise() {
        // Truth: bucket 120 kg lighter and its CoG 30 mm back; noise-free forces from the model.
        let nominal_m = Machine::reference();
        let mut truth = nominal_m.clone();
        truth.bucket.mass -= 120.0;
        truth.bucket.cog.x -= 0.03;
        let samples = grid_samples(&truth);
        let params = [Param::BucketMass, Param::BucketMx, Param::BucketMz];
        let reg = build(&nominal_m, ModelKind::Analytical, &samples, &params).unwrap();
        let fit = solve_unbounded(&reg);
        assert_eq!(fit.fitted.len(), 3, "held: {:?}", fit.held);
        let mass = nominal(&nominal_m, Param::BucketMass) + fit.corrections[0];
        let mx = nominal(&nominal_m, Param::BucketMx) + fit.corrections[1];
        assert!((mass - (1300.0 - 120.0)).abs() < 1e-6, "mass {mass}");
        assert!(
            (mx / mass - (truth.bucket.cog.x)).abs() < 1e-9,
            "cog x {}",
            mx / mass
        );
        // Bounds slack: the QP gives the same answer.
        let b = solve_bounded(&nominal_m, &reg, &fit, &Bounds::default()).unwrap();
        for (u, c) in fit.corrections.iter().zip(&b.corrections) {
            assert!(
                (u - c).abs() < 1e-4 * (1.0 + u.abs()),
                "unbounded {u} vs bounded {c}"
            );
        }
        assert_eq!(b.active, 0);
    }

    #[test]
    fn boom_first_moments_are_identifiable_and_a_bucket_mass_aliases_them() {
        // The boom turns about the fixed pin O, so it is fitted by its first moments.
        // A bucket mass at fixed bucket first moment acts through pin H, a point of the
        // boom: in the lift force it is indistinguishable from a boom first moment m*H_b,
        // and it does not enter the tilt force. The rank test must find that.
        let m = Machine::reference();
        let samples = grid_samples(&m);
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BoomMx, Param::BoomMz],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        assert!(fit.held.is_empty(), "{:?}", fit.held);
        // Noise-free data of the nominal machine: corrections zero to round-off.
        for c in &fit.corrections {
            assert!(c.abs() < 1e-6, "{c}");
        }
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BoomMx, Param::BoomMz, Param::BucketMass],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        assert_eq!(fit.rank, 2, "fitted {:?}, held {:?}", fit.fitted, fit.held);
        assert_eq!(fit.held.len(), 1);
    }

    #[test]
    fn a_single_pose_cannot_identify_three_bucket_parameters() {
        let m = Machine::reference();
        let samples = vec![grid_samples(&m)[7]; 5];
        let reg = build(
            &m,
            ModelKind::Analytical,
            &samples,
            &[Param::BucketMass, Param::BucketMx, Param::BucketMz],
        )
        .unwrap();
        let fit = solve_unbounded(&reg);
        // Two equations (lift and tilt) at one pose: at most rank 2.
        assert!(fit.rank <= 2 && !fit.held.is_empty());
    }

    #[test]
    fn an_active_bound_holds_the_correction_at_the_bound() {
        // Truth: bucket 600 kg lighter; the bound allows at most 10 % (130 kg).
        let nominal_m = Machine::reference();
        let mut truth = nominal_m.clone();
        truth.bucket.mass -= 600.0;
        let samples = grid_samples(&truth);
        let params = [Param::BucketMass, Param::BucketMx, Param::BucketMz];
        let reg = build(&nominal_m, ModelKind::Analytical, &samples, &params).unwrap();
        let fit = solve_unbounded(&reg);
        assert!((fit.corrections[0] + 600.0).abs() < 1e-6);
        let bounds = Bounds {
            mass_fraction: 0.1,
            ..Bounds::default()
        };
        let b = solve_bounded(&nominal_m, &reg, &fit, &bounds).unwrap();
        assert!(
            (b.corrections[0] + 130.0).abs() < 1e-3,
            "{}",
            b.corrections[0]
        );
        assert!(b.active >= 1);
    }
}
