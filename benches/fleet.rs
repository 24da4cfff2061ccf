//! Fleet batch benchmark (issue 19 item 4): logs/s and MB/s of `batch` over a
//! SYNTHETIC fleet of one-minute 50 Hz TDMS loading logs (3 cycles each, the
//! `synth --fleet` defaults), every log weighed and written as Parquet parts.
//!
//! The fleet is generated once at bench time into `target/bench-data/fleet-<N>/`
//! (never into the repository); each iteration writes a fresh dataset beside it (a
//! re-run into the same dataset would skip every log). N logs per iteration:
//! `LOADERCAL_FLEET_LOGS` (default 100; the figure is for 1000, e.g.
//! `LOADERCAL_FLEET_LOGS=1000 cargo bench --bench fleet`). The target is >= 20 logs/s
//! on the 2-core machine. Criterion reports one measurement as both elements/s
//! (logs/s) and bytes/s (MB/s of log input).
//!
//! Run: `cargo bench --bench fleet`.

use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use loadercal::fleet::batch::{self, Progress};
use loadercal::fleet::manifest::Manifest;
use loadercal::fleet::weigh::Settings;
use loadercal::machine::{Machine, REFERENCE_TOML};
use loadercal::model::ModelKind;
use loadercal::synth::fleet::{FleetPlan, generate};

fn data_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("bench-data")
}

/// The fleet of `n` logs (10 machines x n/20 days x 2 logs), made once.
fn fleet(n: usize) -> (PathBuf, u64) {
    let dir = data_dir().join(format!("fleet-{n}"));
    let plan = FleetPlan {
        machines: 10,
        days: n.div_ceil(20).max(1),
        ..FleetPlan::default()
    };
    if !dir.join("manifest.toml").is_file() {
        let out = generate(&plan, &Machine::reference(), REFERENCE_TOML, 1).expect("a fleet");
        for (name, bytes) in &out.files {
            let p = dir.join(name);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, bytes).unwrap();
        }
    }
    let man = Manifest::load(&dir.join("manifest.toml")).expect("the manifest");
    let bytes = man
        .jobs
        .iter()
        .map(|j| std::fs::metadata(&j.path).map_or(0, |m| m.len()))
        .sum();
    (dir, bytes)
}

fn bench(c: &mut Criterion) {
    let n: usize = std::env::var("LOADERCAL_FLEET_LOGS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(100);
    let (dir, bytes) = fleet(n);
    let man = Manifest::load(&dir.join("manifest.toml")).expect("the manifest");
    let logs = man.jobs.len() as u64;
    let st = Settings {
        truck_gap_s: 120.0,
        samples: false,
        payload_gyration_m: 0.3,
        model: ModelKind::Analytical,
    };
    let mut k = 0u64;
    let mut run = || {
        k += 1;
        let out = dir.with_file_name(format!("fleet-{n}-dataset-{k}"));
        let o = batch::run(&man, &out, (1, 1), &st, &Progress::default()).expect("the batch");
        assert!(
            o.iter()
                .all(|o| matches!(o.status, batch::Status::Weighed { .. }))
        );
        let _ = std::fs::remove_dir_all(&out);
    };
    // One measurement, both rates: logs/s (elements) and MB/s of log input (bytes).
    let mut g = c.benchmark_group("fleet");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(30))
        .throughput(Throughput::ElementsAndBytes {
            elements: logs,
            bytes,
        });
    g.bench_function(format!("batch {logs} one-minute 50 Hz logs"), |b| {
        b.iter(&mut run)
    });
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
