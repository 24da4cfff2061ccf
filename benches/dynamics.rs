//! Dynamics benchmarks (criterion): `fit-dynamics` and `payload --dynamics` on a
//! one-hour 50 Hz log (180k samples). The log is a cycle of minimum-jerk lifts and
//! lowerings of an empty bucket, the forces from the model's own dynamics plus
//! friction; what is timed is the stage work (Savitzky-Golay motion, the dynamic
//! regressor of every sample, the least squares, the lift weigher), not the CSV
//! reading (`cargo bench --bench ingest` times that). Run: `cargo bench --bench dynamics`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use loadercal::analysis::lifts::{self, Settings};
use loadercal::analysis::payload::Samples;
use loadercal::calibrate::dynamics::{self as cd, Lift, Selection};
use loadercal::calibrate::dynamics_file::{DynamicsFile, Window};
use loadercal::calibrate::motion::prepare;
use loadercal::machine::Machine;
use loadercal::math::Real;
use loadercal::model::ModelKind;
use loadercal::model::dynamics::{self as dy, Friction, Motion};

/// One hour at 50 Hz: a 12 s cycle (lift in 4 s, hold, lower in 4 s, hold), the
/// pressures from the model's forces and a friction law.
fn hour(m: &Machine) -> Samples {
    let fr = Friction {
        coulomb_extend_n: 1200.0,
        coulomb_retract_n: 1000.0,
        load_share: 0.015,
        viscous_n_s_per_m: 3000.0,
    };
    let inertia = dy::slender_inertia(m);
    let n = 3600 * 50;
    let mut s = Samples::default();
    for i in 0..n {
        let t = i as Real / 50.0;
        let c = t % 12.0;
        let (x, dir) = if c < 4.0 {
            (c / 4.0, 1.0)
        } else if c < 6.0 {
            (1.0, 0.0)
        } else if c < 10.0 {
            ((c - 6.0) / 4.0, -1.0)
        } else {
            (1.0, 0.0)
        };
        let sh = x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
        let ds = 30.0 * x * x * (1.0 - x) * (1.0 - x) / 4.0;
        let (q, v) = match dir as i32 {
            1 => (0.08 + 0.7 * sh, 0.7 * ds),
            -1 => (0.78 - 0.7 * sh, -0.7 * ds),
            _ => (if c < 6.0 { 0.78 } else { 0.08 }, 0.0),
        };
        let mo = Motion {
            q: [q, 0.35],
            qd: [v, 0.0],
            qdd: [0.0, 0.0],
        };
        let st = dy::state(m, ModelKind::Analytical, &mo).unwrap();
        let f = dy::regressor(m, &st).forces(&inertia, &[0.0; 4]);
        let lift = f[0] / 2.0 + fr.force(v, f[0] / 2.0);
        s.time.push(t);
        s.l1ex.push(q);
        s.l2ex.push(0.35);
        s.p[0].push(lift / m.lift.piston_area());
        s.p[1].push(0.0);
        s.p[2].push(f[1] / m.tilt.piston_area());
        s.p[3].push(0.0);
    }
    s
}

fn benches(c: &mut Criterion) {
    let m = Machine::reference();
    let s = hour(&m);
    let sel = Selection::default();
    let mut g = c.benchmark_group("dynamics-1h-50Hz");
    g.sample_size(10);
    g.bench_function("fit-dynamics", |b| {
        b.iter(|| {
            let lifts = vec![Lift {
                name: "hour".into(),
                payload_kg: 0.0,
                data: prepare(&m, &s, 0.3),
            }];
            black_box(
                cd::fit(&m, ModelKind::Analytical, &lifts, &sel)
                    .unwrap()
                    .0
                    .rank,
            )
        })
    });
    let lifts = vec![Lift {
        name: "hour".into(),
        payload_kg: 0.0,
        data: prepare(&m, &s, 0.3),
    }];
    let (fit, _) = cd::fit(&m, ModelKind::Analytical, &lifts, &sel).unwrap();
    let w = Window {
        l1ex_min_m: 0.1,
        l1ex_max_m: 0.76,
        rate_max_m_per_s: 0.4,
        accel_max_m_per_s2: 0.5,
    };
    let file = DynamicsFile::new(
        &fit,
        fit.inertia(&m),
        "hour",
        "analytical",
        &m.name,
        sel,
        0.3,
        w,
        1,
    );
    let st = Settings {
        truck_gap_s: 120.0,
        payload_gyration_m: 0.3,
    };
    g.bench_function("payload --dynamics", |b| {
        b.iter(|| {
            let p = prepare(&m, &s, file.half_window_s);
            black_box(lifts::weigh(&m, ModelKind::Analytical, &file, &p, &st).len())
        })
    });
    g.finish();
}

criterion_group!(group, benches);
criterion_main!(group);
