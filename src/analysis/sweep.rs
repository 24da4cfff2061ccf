//! The whole N x N grid of cylinder extensions through a model (`loadercal sweep`).
//!
//! Grid point (i, j) is L1ex = i/(N-1) of the lift stroke, L2ex = j/(N-1) of the tilt
//! stroke. Rows (one L1ex each) run in parallel (rayon); the boom is solved once per
//! row ([`kinematics::solve_boom`]); the analytical linkage of each row runs through
//! one [`linkage_row::Row`] (the triangles of [`kinematics::solve_linkage`], their
//! constants once per row) and the forces through [`statics::forces`]. Each
//! row's statistics are kept in grid order and the rows are combined in index
//! order, so the output is the same bytes on every run and any thread count.
//! Units: angles in deg, forces in N (no external load).

use rayon::prelude::*;

use crate::machine::Machine;
use crate::math::{Real, Vec2, deg, grid_point};
use crate::model::numerical::{self, Start};
use crate::model::{ModelError, ModelKind, Options, kinematics, linkage_row, statics};

/// Min, max and mean of a quantity over the reachable points.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Stat {
    pub min: Real,
    pub max: Real,
    pub mean: Real,
}

/// Running min, max and sum, combined in a fixed order.
#[derive(Debug, Clone, Copy)]
struct Acc {
    min: Real,
    max: Real,
    sum: Real,
}

impl Acc {
    const EMPTY: Acc = Acc {
        min: Real::INFINITY,
        max: Real::NEG_INFINITY,
        sum: 0.0,
    };
    #[inline]
    fn add(&mut self, x: Real) {
        self.min = self.min.min(x);
        self.max = self.max.max(x);
        self.sum += x;
    }
    fn merge(&mut self, o: &Acc) {
        self.min = self.min.min(o.min);
        self.max = self.max.max(o.max);
        self.sum += o.sum;
    }
    fn stat(&self, count: usize) -> Stat {
        if count == 0 {
            return Stat {
                min: Real::NAN,
                max: Real::NAN,
                mean: Real::NAN,
            };
        }
        Stat {
            min: self.min,
            max: self.max,
            mean: self.sum / count as Real,
        }
    }
}

/// One row's (or the grid's) accumulated statistics.
#[derive(Debug, Clone, Copy)]
struct Row {
    reachable: usize,
    theta_bkt: Acc,
    lift: Acc,
    tilt: Acc,
}

impl Row {
    const EMPTY: Row = Row {
        reachable: 0,
        theta_bkt: Acc::EMPTY,
        lift: Acc::EMPTY,
        tilt: Acc::EMPTY,
    };
    #[inline]
    fn add(&mut self, theta_bkt: Real, lift: Real, tilt: Real) {
        self.reachable += 1;
        self.theta_bkt.add(theta_bkt);
        self.lift.add(lift);
        self.tilt.add(tilt);
    }
}

/// What a sweep found.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Summary {
    pub model: ModelKind,
    pub minor_masses: bool,
    /// Grid points per stroke.
    pub n: usize,
    /// Grid points in all (n^2).
    pub points: usize,
    pub reachable: usize,
    pub theta_bkt_deg: Stat,
    pub lift_total_n: Stat,
    pub tilt_n: Stat,
}

fn analytical_row(m: &Machine, opts: Options, n: usize, i: usize) -> Row {
    let mut row = Row::EMPTY;
    let Some(boom) = kinematics::solve_boom(m, grid_point(m.lift.stroke, i, n)) else {
        return row;
    };
    let linkage = linkage_row::Row::new(m, boom);
    for j in 0..n {
        let Some(pose) = linkage.pose(grid_point(m.tilt.stroke, j, n)) else {
            continue;
        };
        if !kinematics::within_stops(m, &pose) {
            continue;
        }
        let f = statics::forces(m, &pose, Vec2::zeros(), opts);
        row.add(pose.theta_bkt, f.lift_total, f.tilt);
    }
    row
}

/// A numerical row: each point starts Newton from its neighbour's solution.
fn numerical_row(m: &Machine, opts: Options, n: usize, i: usize) -> Result<Row, ModelError> {
    let mut row = Row::EMPTY;
    let l1ex = grid_point(m.lift.stroke, i, n);
    let mut start = Start::Nominal;
    for j in 0..n {
        let sol = match numerical::solve(m, l1ex, grid_point(m.tilt.stroke, j, n), start) {
            Ok(s) => s,
            Err(ModelError::Unreachable(_)) => continue,
            Err(e) => return Err(e),
        };
        start = Start::From(sol.angles);
        let f = numerical::forces_at(m, &sol, Vec2::zeros(), opts)?;
        row.add(sol.pose.theta_bkt, f.lift_total, f.tilt);
    }
    Ok(row)
}

/// Sweeps the N x N grid with the chosen model (`n` >= 2).
pub fn sweep(m: &Machine, kind: ModelKind, opts: Options, n: usize) -> Result<Summary, ModelError> {
    assert!(n >= 2, "a sweep needs at least 2 grid points per stroke");
    let rows: Vec<Row> = match kind {
        ModelKind::Analytical => (0..n)
            .into_par_iter()
            .map(|i| analytical_row(m, opts, n, i))
            .collect(),
        ModelKind::Numerical => (0..n)
            .into_par_iter()
            .map(|i| numerical_row(m, opts, n, i))
            .collect::<Result<_, _>>()?,
    };
    let mut all = Row::EMPTY;
    for r in &rows {
        all.reachable += r.reachable;
        all.theta_bkt.merge(&r.theta_bkt);
        all.lift.merge(&r.lift);
        all.tilt.merge(&r.tilt);
    }
    let theta = all.theta_bkt.stat(all.reachable);
    Ok(Summary {
        model: kind,
        minor_masses: opts.minor_masses,
        n,
        points: n * n,
        reachable: all.reachable,
        theta_bkt_deg: Stat {
            min: deg(theta.min),
            max: deg(theta.max),
            mean: deg(theta.mean),
        },
        lift_total_n: all.lift.stat(all.reachable),
        tilt_n: all.tilt.stat(all.reachable),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_models_sweep_the_same_small_grid() {
        // Same physics: the two models find the same reachable points and statistics.
        let m = Machine::reference();
        let a = sweep(&m, ModelKind::Analytical, Options::default(), 12).unwrap();
        let b = sweep(&m, ModelKind::Numerical, Options::default(), 12).unwrap();
        assert_eq!(a.reachable, b.reachable);
        assert!(a.reachable > 0 && a.reachable < 144);
        for (x, y) in [
            (a.theta_bkt_deg, b.theta_bkt_deg),
            (a.lift_total_n, b.lift_total_n),
            (a.tilt_n, b.tilt_n),
        ] {
            for (u, v) in [(x.min, y.min), (x.max, y.max), (x.mean, y.mean)] {
                assert!((u - v).abs() <= 1e-6 * u.abs().max(1.0), "{u} vs {v}");
            }
        }
    }
}
