//! The `chassis` stage on a one-hour 50 Hz log (180 000 samples), in memory:
//! payload analysis (states), every pin per sample (the weighing or the (Fx, Fz)
//! estimate, then forward statics), summaries with the rainflow counts. Target: well
//! under a few seconds. Run: `cargo bench --bench chassis`.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use loadercal::analysis::chassis;
use loadercal::analysis::payload::{Defaults, Samples};
use loadercal::machine::Machine;
use loadercal::model::{ModelKind, Options, kinematics, statics};
use loadercal::synth::Noise;
use loadercal::synth::campaign::split;

/// One hour at 50 Hz of 60 s loading cycles: lift and tilt move smoothly, a 3 t
/// load at P rides in the bucket for the first half of each cycle; 0.5 bar noise.
fn hour_log(m: &Machine) -> Samples {
    let n = 3600 * 50;
    let opts = Options { minor_masses: true };
    let mut noise = Noise::new(7, "chassis bench");
    let mut s = Samples::default();
    for i in 0..n {
        let t = i as f64 / 50.0;
        let ph = (t % 60.0) / 60.0;
        let l1 = 0.1 + 0.35 * (0.5 - 0.5 * (std::f64::consts::TAU * ph).cos());
        let l2 = 0.35 + 0.1 * (std::f64::consts::TAU * ph).sin();
        let pose = kinematics::forward(m, l1, l2).expect("the bench path is reachable");
        let load = if ph < 0.5 { -3000.0 * m.gravity } else { 0.0 };
        let f = statics::forces(m, &pose, loadercal::math::v2(0.0, load), opts);
        let (lp, lr) = split(f.lift_total / m.lift.count as f64, &m.lift, 2e5);
        let (tp, tr) = split(f.tilt / m.tilt.count as f64, &m.tilt, 2e5);
        s.time.push(t);
        s.l1ex.push(l1);
        s.l2ex.push(l2);
        for (k, v) in [lp, lr, tp, tr].into_iter().enumerate() {
            s.p[k].push(v + noise.normal(0.5e5));
        }
    }
    s
}

fn bench(c: &mut Criterion) {
    let m = Machine::reference();
    let s = hour_log(&m);
    let st = Defaults::bundled().payload;
    let opts = Options { minor_masses: true };
    let setup = chassis::Setup {
        kind: ModelKind::Analytical,
        opts,
        contact_point: chassis::ContactPoint::Edge,
        min_obs: st.min_obs,
        dynamics: None,
    };
    let mut g = c.benchmark_group("chassis");
    g.sample_size(10);
    g.bench_function("one hour at 50 Hz, analytical", |b| {
        b.iter(|| chassis::analyse(&m, &setup, black_box(&s), &st, None).expect("the stage runs"))
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
