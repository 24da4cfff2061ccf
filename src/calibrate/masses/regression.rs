//! The regression of fit-masses (docs/model.md §12): rows are (sample, cylinder)
//! pairs, columns the parameters, each column the model's cylinder force with one
//! step of one parameter minus the force without it (N per kg, per kg m, per unit
//! scale or per N of offset), rows weighted by 1 / sigma (1/N). Also the machine
//! with parameter values applied (first moments -> CoGs in the body frame, m).

use nalgebra::{DMatrix, DVector};

use super::{Param, Sample, nominal};
use crate::machine::Machine;
use crate::math::{Real, Vec2, v2};
use crate::model::{self, ModelError, ModelKind, Options, Pose};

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
    opts: Options,
    poses: &[Pose],
    params: &[Param],
    values: &[Real],
) -> Result<Vec<(Real, Real)>, ModelError> {
    let (mm, off) = apply(m, params, values);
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
    build_with(m, kind, Options { minor_masses: true }, samples, params)
}

/// [`build`] with the model's options (`minor_masses: false`: the thesis's
/// massless-link model, for comparison).
pub fn build_with(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    samples: &[Sample],
    params: &[Param],
) -> Result<Regression, ModelError> {
    let poses: Vec<Pose> = samples
        .iter()
        .map(|s| model::pose(m, kind, s.l1ex, s.l2ex))
        .collect::<Result<_, _>>()?;
    let nominal_values: Vec<Real> = params.iter().map(|p| nominal(m, *p)).collect();
    let f0 = model_forces(m, kind, opts, &poses, params, &nominal_values)?;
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
        let f1 = model_forces(m, kind, opts, &poses, params, &v)?;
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
