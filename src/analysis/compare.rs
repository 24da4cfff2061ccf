//! Analytical vs numerical model: the thesis's comparison (docs/model.md §8) as data
//! (its figures: `plot::compare`). No files here: the command writes the CSVs and
//! renders the figures.
//!
//! Angles compare the same kinematics (both models must agree to round-off). Forces
//! compare the analytical model of the thesis (weightless link and cylinders) with
//! the numerical model both without the minor masses (same physics: round-off) and
//! with them (the thesis's multibody model: the effect of the link and cylinder
//! masses). Units: extensions in m, angles in deg, forces in N (figures in kN).
//! Grid points are i/(n-1) of each stroke; unreachable points are NaN (masked).

use rayon::prelude::*;

use crate::machine::Machine;
use crate::math::{Real, Vec2, deg};
use crate::model::numerical::{self, Start};
use crate::model::{ModelError, Options, kinematics, statics};

/// What to compare.
#[derive(Debug, Clone, PartialEq)]
pub struct Plan {
    /// Points per stroke for the curves and per axis for the surfaces (>= 2).
    pub n: usize,
    /// Tilt extension (m) of the lift-force curve.
    pub l2ex_fixed: Real,
    /// Lift extensions (m) of the tilt-force curves.
    pub l1ex_fixed: Vec<Real>,
}

/// One model's forces at a pose (N).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ForceTriple {
    /// Analytical, weightless link and cylinders.
    pub analytical: Real,
    /// Numerical, weightless link and cylinders (same physics).
    pub numerical: Real,
    /// Numerical with the link and cylinder masses.
    pub numerical_masses: Real,
}

const NAN3: ForceTriple = ForceTriple {
    analytical: Real::NAN,
    numerical: Real::NAN,
    numerical_masses: Real::NAN,
};

/// Boom angle over L1ex (it depends on L1ex only).
#[derive(Debug, Clone, PartialEq)]
pub struct BoomCurve {
    pub l1ex: Vec<Real>,
    pub analytical_deg: Vec<Real>,
    pub numerical_deg: Vec<Real>,
}

/// The bucket angle over the (L1ex, L2ex) grid: `values[j * n + i]` at (L1ex_i, L2ex_j).
#[derive(Debug, Clone, PartialEq)]
pub struct BucketSurface {
    pub l1ex: Vec<Real>,
    pub l2ex: Vec<Real>,
    pub analytical_deg: Vec<Real>,
    pub numerical_deg: Vec<Real>,
    /// Grid points where one model calls the pose reachable and the other does not.
    pub reach_disagreements: usize,
}

/// A force over one extension at a fixed other extension.
#[derive(Debug, Clone, PartialEq)]
pub struct ForceCurve {
    /// The fixed extension (m).
    pub fixed: Real,
    /// The varied extension (m).
    pub x: Vec<Real>,
    pub forces: Vec<ForceTriple>,
}

/// One row of the summary: the largest difference of a quantity between two models.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Difference {
    /// What is compared, e.g. "lift force at L2ex 0.5 m".
    pub quantity: String,
    /// Which models, e.g. "numerical with minor masses - analytical".
    pub models: String,
    pub unit: &'static str,
    /// Smallest and largest signed difference over the reachable points.
    pub min: Real,
    pub max: Real,
    /// The largest |difference| and where it occurs (m).
    pub max_abs: Real,
    pub at_l1ex_m: Real,
    pub at_l2ex_m: Real,
    /// Reachable points compared.
    pub points: usize,
}

/// Everything the comparison found.
#[derive(Debug, Clone, PartialEq)]
pub struct Comparison {
    pub plan: Plan,
    pub boom: BoomCurve,
    pub bucket: BucketSurface,
    pub lift: ForceCurve,
    pub tilt: Vec<ForceCurve>,
}

fn grid(n: usize, stroke: Real) -> Vec<Real> {
    (0..n)
        .map(|i| crate::math::grid_point(stroke, i, n))
        .collect()
}

/// Forces of the three model variants at a pose; NaN when unreachable.
fn forces(m: &Machine, l1ex: Real, l2ex: Real) -> Result<(ForceTriple, ForceTriple), ModelError> {
    let Ok(pose) = kinematics::forward(m, l1ex, l2ex) else {
        return Ok((NAN3, NAN3));
    };
    let sol = match numerical::solve(m, l1ex, l2ex, Start::From(numerical::angles_of(&pose))) {
        Ok(s) => s,
        Err(ModelError::Unreachable(_)) => return Ok((NAN3, NAN3)),
        Err(e) => return Err(e),
    };
    let off = Options {
        minor_masses: false,
    };
    let on = Options { minor_masses: true };
    let a = statics::forces(m, &pose, Vec2::zeros(), off);
    let n0 = numerical::forces_at(m, &sol, Vec2::zeros(), off)?;
    let n1 = numerical::forces_at(m, &sol, Vec2::zeros(), on)?;
    Ok((
        ForceTriple {
            analytical: a.lift_total,
            numerical: n0.lift_total,
            numerical_masses: n1.lift_total,
        },
        ForceTriple {
            analytical: a.tilt,
            numerical: n0.tilt,
            numerical_masses: n1.tilt,
        },
    ))
}

/// Runs the comparison. Errors only when the numerical solver fails at a reachable pose.
pub fn compare(m: &Machine, plan: &Plan) -> Result<Comparison, ModelError> {
    let n = plan.n;
    let l1 = grid(n, m.lift.stroke);
    let l2 = grid(n, m.tilt.stroke);

    // Boom angle: the boom triangle alone, over the whole lift stroke.
    let mut boom = BoomCurve {
        l1ex: l1.clone(),
        analytical_deg: Vec::with_capacity(n),
        numerical_deg: Vec::with_capacity(n),
    };
    for &x in &l1 {
        boom.analytical_deg
            .push(kinematics::solve_boom(m, x).map_or(Real::NAN, |b| deg(b.theta_boom)));
        boom.numerical_deg.push(
            numerical::positions::solve_lift(m, m.lift.length(x), Start::Nominal)
                .map_or(Real::NAN, |b| deg(crate::math::wrap(b.0))),
        );
    }

    // Bucket angle over the grid, numerical rows warm-started along L2ex. Rows (one
    // L1ex each) run in parallel and are placed by index: the same numbers on any
    // thread count.
    type Column = (Vec<(Real, Real)>, usize);
    let columns: Vec<Column> = l1
        .par_iter()
        .map(|&x| -> Result<Column, ModelError> {
            let mut start = Start::Nominal;
            let mut out = vec![(Real::NAN, Real::NAN); n];
            let mut disagreements = 0;
            for (j, &y) in l2.iter().enumerate() {
                let a = kinematics::forward(m, x, y).ok();
                let b = match numerical::solve(m, x, y, start) {
                    Ok(s) => {
                        start = Start::From(s.angles);
                        Some(s)
                    }
                    Err(ModelError::Unreachable(_)) => None,
                    Err(e) => return Err(e),
                };
                match (a, b) {
                    (Some(a), Some(b)) => out[j] = (deg(a.theta_bkt), deg(b.pose.theta_bkt)),
                    (None, None) => {}
                    _ => disagreements += 1,
                }
            }
            Ok((out, disagreements))
        })
        .collect::<Result<_, _>>()?;
    let mut bucket = BucketSurface {
        l1ex: l1.clone(),
        l2ex: l2.clone(),
        analytical_deg: vec![Real::NAN; n * n],
        numerical_deg: vec![Real::NAN; n * n],
        reach_disagreements: 0,
    };
    for (i, (col, disagreements)) in columns.into_iter().enumerate() {
        for (j, (a, b)) in col.into_iter().enumerate() {
            bucket.analytical_deg[j * n + i] = a;
            bucket.numerical_deg[j * n + i] = b;
        }
        bucket.reach_disagreements += disagreements;
    }

    let lift = ForceCurve {
        fixed: plan.l2ex_fixed,
        x: l1.clone(),
        forces: l1
            .iter()
            .map(|&x| forces(m, x, plan.l2ex_fixed).map(|f| f.0))
            .collect::<Result<_, _>>()?,
    };
    let tilt = plan
        .l1ex_fixed
        .iter()
        .map(|&fixed| {
            Ok(ForceCurve {
                fixed,
                x: l2.clone(),
                forces: l2
                    .iter()
                    .map(|&y| forces(m, fixed, y).map(|f| f.1))
                    .collect::<Result<_, _>>()?,
            })
        })
        .collect::<Result<_, ModelError>>()?;
    Ok(Comparison {
        plan: plan.clone(),
        boom,
        bucket,
        lift,
        tilt,
    })
}

/// The largest difference `b - a` over points (l1ex, l2ex, a, b); NaN points skipped.
fn difference(
    quantity: String,
    models: &str,
    unit: &'static str,
    points: impl Iterator<Item = (Real, Real, Real, Real)>,
) -> Difference {
    let mut d = Difference {
        quantity,
        models: models.to_string(),
        unit,
        min: Real::NAN,
        max: Real::NAN,
        max_abs: Real::NAN,
        at_l1ex_m: Real::NAN,
        at_l2ex_m: Real::NAN,
        points: 0,
    };
    for (x, y, a, b) in points {
        let v = b - a;
        if !v.is_finite() {
            continue;
        }
        d.points += 1;
        if d.points == 1 || v < d.min {
            d.min = v;
        }
        if d.points == 1 || v > d.max {
            d.max = v;
        }
        if d.points == 1 || v.abs() > d.max_abs {
            d.max_abs = v.abs();
            d.at_l1ex_m = x;
            d.at_l2ex_m = y;
        }
    }
    d
}

const SAME: &str = "numerical - analytical (no minor masses)";
const MASSES: &str = "numerical with minor masses - analytical";

impl Comparison {
    /// The summary table: the largest differences of every compared quantity.
    pub fn differences(&self) -> Vec<Difference> {
        let n = self.plan.n;
        let mut out = vec![
            difference(
                "boom angle theta_boom".into(),
                "numerical - analytical",
                "deg",
                self.boom
                    .l1ex
                    .iter()
                    .zip(
                        self.boom
                            .analytical_deg
                            .iter()
                            .zip(&self.boom.numerical_deg),
                    )
                    .map(|(&x, (&a, &b))| (x, Real::NAN, a, b)),
            ),
            difference(
                "bucket angle theta_bkt".into(),
                "numerical - analytical",
                "deg",
                (0..n * n).map(|k| {
                    let (i, j) = (k % n, k / n);
                    (
                        self.bucket.l1ex[i],
                        self.bucket.l2ex[j],
                        self.bucket.analytical_deg[k],
                        self.bucket.numerical_deg[k],
                    )
                }),
            ),
        ];
        let lift = |pick: fn(&ForceTriple) -> Real, models: &str| {
            difference(
                format!("lift force (total) at L2ex {} m", self.lift.fixed),
                models,
                "N",
                self.lift
                    .x
                    .iter()
                    .zip(&self.lift.forces)
                    .map(|(&x, f)| (x, self.lift.fixed, f.analytical, pick(f))),
            )
        };
        out.push(lift(|f| f.numerical, SAME));
        out.push(lift(|f| f.numerical_masses, MASSES));
        for c in &self.tilt {
            let tilt = |pick: fn(&ForceTriple) -> Real, models: &str| {
                difference(
                    format!("tilt force (total) at L1ex {} m", c.fixed),
                    models,
                    "N",
                    c.x.iter()
                        .zip(&c.forces)
                        .map(|(&y, f)| (c.fixed, y, f.analytical, pick(f))),
                )
            };
            out.push(tilt(|f| f.numerical, SAME));
            out.push(tilt(|f| f.numerical_masses, MASSES));
        }
        out
    }

    /// CSV of the boom-angle figure.
    pub fn boom_csv(&self) -> String {
        let mut s = String::from(
            "l1ex [m],theta_boom analytical [deg],theta_boom numerical [deg],numerical - analytical [deg]\n",
        );
        for ((x, a), b) in self
            .boom
            .l1ex
            .iter()
            .zip(&self.boom.analytical_deg)
            .zip(&self.boom.numerical_deg)
        {
            s += &format!("{x},{},{},{}\n", num(*a), num(*b), num(b - a));
        }
        s
    }

    /// CSV of both bucket-angle surfaces (one row per grid point, L2ex fastest).
    pub fn bucket_csv(&self) -> String {
        let n = self.plan.n;
        let mut s = String::from(
            "l1ex [m],l2ex [m],reachable,theta_bkt analytical [deg],theta_bkt numerical [deg],numerical - analytical [deg]\n",
        );
        for i in 0..n {
            for j in 0..n {
                let k = j * n + i;
                let (a, b) = (self.bucket.analytical_deg[k], self.bucket.numerical_deg[k]);
                s += &format!(
                    "{},{},{},{},{},{}\n",
                    self.bucket.l1ex[i],
                    self.bucket.l2ex[j],
                    a.is_finite() && b.is_finite(),
                    num(a),
                    num(b),
                    num(b - a)
                );
            }
        }
        s
    }

    /// CSV of the lift-force figure.
    pub fn lift_csv(&self) -> String {
        force_csv(&[&self.lift], "l1ex [m]", "l2ex [m]", "lift force total")
    }

    /// CSV of the tilt-force figure (the curves one after the other).
    pub fn tilt_csv(&self) -> String {
        let curves: Vec<&ForceCurve> = self.tilt.iter().collect();
        force_csv(&curves, "l2ex [m]", "l1ex [m]", "tilt force")
    }
}

/// A CSV number: empty when not finite (masked / unreachable).
fn num(v: Real) -> String {
    if v.is_finite() {
        v.to_string()
    } else {
        String::new()
    }
}

fn force_csv(curves: &[&ForceCurve], x: &str, fixed: &str, what: &str) -> String {
    let mut s = format!(
        "{fixed},{x},{what} analytical [N],{what} numerical [N],{what} numerical with minor masses [N],numerical - analytical [N],numerical with minor masses - analytical [N]\n"
    );
    for c in curves {
        for (v, f) in c.x.iter().zip(&c.forces) {
            s += &format!(
                "{},{v},{},{},{},{},{}\n",
                c.fixed,
                num(f.analytical),
                num(f.numerical),
                num(f.numerical_masses),
                num(f.numerical - f.analytical),
                num(f.numerical_masses - f.analytical)
            );
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_physics_differences_are_round_off_and_the_masses_add_lift() {
        let m = Machine::reference();
        let plan = Plan {
            n: 9,
            l2ex_fixed: 0.5,
            l1ex_fixed: vec![0.2, 0.44],
        };
        let c = compare(&m, &plan).unwrap();
        assert_eq!(c.bucket.reach_disagreements, 0);
        let d = c.differences();
        assert_eq!(d.len(), 2 + 2 + 2 * 2);
        for row in d.iter().filter(|r| r.models != MASSES) {
            let tol = if row.unit == "deg" { 1e-9 } else { 1e-3 };
            assert!(row.max_abs < tol, "{row:?}");
            assert!(row.points > 0);
        }
        // docs/model.md §8: the minor masses raise the lift force by 7.1-8.3 kN.
        let lift = d
            .iter()
            .find(|r| r.models == MASSES && r.quantity.starts_with("lift"))
            .unwrap();
        assert!(lift.min > 7_000.0 && lift.max < 8_400.0, "{lift:?}");
    }
}
