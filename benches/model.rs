//! Model benchmarks (criterion, one core): the numerical model's cost per pose
//! (target <= 20 us: Newton positions + whole-system statics) against the
//! analytical model's, and the sweep's rows.
//!
//! Each iteration evaluates the same 100 reachable poses spread over the stroke
//! rectangle; criterion reports the time per iteration and, through the
//! throughput, per pose. Run: `cargo bench --bench model`.
//! The whole-process target of `loadercal sweep --n 1600` (< 0.3 s) is measured on
//! the release binary, e.g. `time target/release/loadercal sweep --n 1600`.
//!
//! Figures on the 2-core development machine (2026-12-15): numerical positions +
//! forces with minor masses 5.6 us per pose, analytical pose + forces 0.42 us per
//! pose; `sweep --n 1600` 0.14-0.17 s as a whole process.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use loadercal::machine::Machine;
use loadercal::math::{Real, Vec2, grid_point, v2};
use loadercal::model::numerical::{self, Start};
use loadercal::model::{ModelKind, Options, kinematics, statics};

/// 100 reachable (L1ex, L2ex) of a 12 x 12 grid over both strokes.
fn poses(m: &Machine) -> Vec<(Real, Real)> {
    let n = 12;
    let mut v = Vec::new();
    for i in 0..n {
        for j in 0..n {
            let (a, b) = (
                grid_point(m.lift.stroke, i, n),
                grid_point(m.tilt.stroke, j, n),
            );
            if kinematics::forward(m, a, b).is_ok() && v.len() < 100 {
                v.push((a, b));
            }
        }
    }
    assert_eq!(v.len(), 100);
    v
}

fn per_pose(c: &mut Criterion) {
    let m = Machine::reference();
    let grid = poses(&m);
    let on = Options { minor_masses: true };
    let mut g = c.benchmark_group("per pose (100 poses per iteration)");
    g.throughput(Throughput::Elements(grid.len() as u64));

    g.bench_function(
        "numerical: positions from the nominal start + forces (minor masses)",
        |b| {
            b.iter(|| {
                let mut s = 0.0;
                for &(l1, l2) in &grid {
                    let sol =
                        numerical::solve(&m, black_box(l1), black_box(l2), Start::Nominal).unwrap();
                    s += numerical::forces_at(&m, &sol, Vec2::zeros(), on)
                        .unwrap()
                        .lift_total;
                }
                s
            })
        },
    );
    g.bench_function("numerical: positions from the nominal start only", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &(l1, l2) in &grid {
                s += numerical::solve(&m, black_box(l1), black_box(l2), Start::Nominal)
                    .unwrap()
                    .pose
                    .theta_bkt;
            }
            s
        })
    });
    let solved: Vec<_> = grid
        .iter()
        .map(|&(a, b)| numerical::solve(&m, a, b, Start::Nominal).unwrap())
        .collect();
    g.bench_function("numerical: whole-system statics only (24 x 24)", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for sol in &solved {
                s += numerical::forces_at(&m, black_box(sol), Vec2::zeros(), on)
                    .unwrap()
                    .lift_total;
            }
            s
        })
    });
    g.bench_function(
        "numerical: estimate (positions re-solved from the pose + inverse statics)",
        |b| {
            b.iter(|| {
                let mut s = 0.0;
                for sol in &solved {
                    s += numerical::estimate(&m, black_box(&sol.pose), 2.0e5, 5.0e4, on)
                        .unwrap()
                        .force
                        .y;
                }
                s
            })
        },
    );
    g.bench_function("analytical: pose + forces (minor masses)", |b| {
        b.iter(|| {
            let mut s = 0.0;
            for &(l1, l2) in &grid {
                let p = kinematics::forward(&m, black_box(l1), black_box(l2)).unwrap();
                s += statics::forces(&m, &p, v2(0.0, 0.0), on).lift_total;
            }
            s
        })
    });
    g.finish();
}

fn sweep(c: &mut Criterion) {
    let m = Machine::reference();
    let mut g = c.benchmark_group("sweep");
    g.sample_size(10);
    for (kind, n) in [(ModelKind::Analytical, 400), (ModelKind::Numerical, 100)] {
        g.throughput(Throughput::Elements((n * n) as u64));
        g.bench_function(format!("{kind:?} {n} x {n} (rayon, all cores)"), |b| {
            b.iter(|| {
                loadercal::analysis::sweep::sweep(&m, kind, Options::default(), black_box(n))
                    .unwrap()
            })
        });
    }
    g.finish();
}

/// Per-sample cost of the CoG-independent weighing (docs/model.md §17), both models: the
/// pose is known (as in `payload`, from the angle sensors), the estimate builds the
/// sensitivity S, the empty-bucket forces and solves the 2 x 2 system.
fn weighing(c: &mut Criterion) {
    let m = Machine::reference();
    let on = Options { minor_masses: true };
    let poses: Vec<_> = poses(&m)
        .iter()
        .map(|&(a, b)| kinematics::forward(&m, a, b).unwrap())
        .collect();
    let mut g = c.benchmark_group("weigh per sample (100 poses per iteration)");
    g.throughput(Throughput::Elements(poses.len() as u64));
    for kind in [ModelKind::Analytical, ModelKind::Numerical] {
        g.bench_function(
            format!("{}: weigh (m, dx) from two forces", kind.name()),
            |b| {
                b.iter(|| {
                    let mut s = 0.0;
                    for p in &poses {
                        s += loadercal::model::weigh(&m, kind, black_box(p), 2.0e5, 5.0e4, on)
                            .unwrap()
                            .mass;
                    }
                    s
                })
            },
        );
    }
    g.finish();
}

criterion_group!(benches, per_pose, sweep, weighing);
criterion_main!(benches);
