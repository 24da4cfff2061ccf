//! Log ingest benchmarks (issue 3 item 7): reading and inspecting a generated
//! 1,000,000-row, 8-column CSV (about 63 MB) and a 100,000-row, 8-column xlsx.
//!
//! The files are SYNTHETIC and generated at bench time into
//! `target/bench-data/` (never into the repository): `ingest-1m.csv`,
//! `ingest-100k.xlsx`. `benches/compare_pandas.py` times `loadercal inspect` as a
//! whole process against pandas on the same files.
//!
//! `payload` (issue 19 item 4): the payload pipeline (read the log through its map,
//! per-sample weighing, steady windows, contacts, loading cycles) on SYNTHETIC
//! loading-cycle logs at 50 Hz from `synth::cycles` (`payload-90c.csv`, about an
//! hour; `payload-500c.csv`, about 1 M samples), written into `target/bench-data/`;
//! the group's throughput is in samples (elements/s).
//!
//! Run: `cargo bench --bench ingest`.
//!
//! Figures on the 2-core development machine (2026-12-15, criterion means):
//! CSV read 173 ms, inspect 223 ms; xlsx read 430 ms, inspect 387 ms.
//! compare_pandas.py, whole processes: inspect CSV 0.21 s vs pandas.read_csv 0.35 s;
//! inspect xlsx 0.32 s vs pandas.read_excel (openpyxl) 5.5 s.

use std::hint::black_box;
use std::path::{Path, PathBuf};
use std::time::Duration;

use criterion::{Criterion, criterion_group, criterion_main};
use loadercal::analysis::payload::Defaults;
use loadercal::analysis::weighing::analyse_with;
use loadercal::calibrate::samples::load_samples;
use loadercal::log::{self, ReadOptions, checks};
use loadercal::machine::Machine;
use loadercal::model::{ModelKind, Options};
use loadercal::synth::cycles::{LoadingSpec, generate};

/// The bench-data folder under the target dir.
pub fn data_dir() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target"));
    target.join("bench-data")
}

/// The value of channel `k` (1..=7) at row `i`: smooth signals of different scales.
fn value(i: usize, k: usize) -> f64 {
    let t = i as f64 * 0.05;
    match k {
        1 | 2 => 2.5 + 2.0 * (t * 0.01 * k as f64).sin(),
        _ => 100.0 + 80.0 * (t * 0.003 * k as f64).cos(),
    }
}

const HEADER: [&str; 8] = [
    "time [s]",
    "boom_angle [V]",
    "bellcrank_angle [V]",
    "p_lift_piston [bar]",
    "p_lift_rod [bar]",
    "p_tilt_piston [bar]",
    "p_tilt_rod [bar]",
    "p_aux [bar]",
];

/// Writes the CSV once (SYNTHETIC: the header comment says so).
pub fn csv_file(rows: usize) -> PathBuf {
    let p = data_dir().join(format!("ingest-{}.csv", label(rows)));
    if p.exists() {
        return p;
    }
    std::fs::create_dir_all(data_dir()).unwrap();
    let mut s = String::with_capacity(rows * 64 + 256);
    s.push_str("# SYNTHETIC benchmark log (benches/ingest.rs)\n");
    s.push_str(&HEADER.join(","));
    s.push('\n');
    use std::fmt::Write;
    for i in 0..rows {
        let _ = write!(s, "{:.2}", i as f64 * 0.05);
        for k in 1..8 {
            let v = value(i, k);
            if v < 10.0 {
                let _ = write!(s, ",{v:.5}");
            } else {
                let _ = write!(s, ",{v:.3}");
            }
        }
        s.push('\n');
    }
    std::fs::write(&p, s).unwrap();
    p
}

/// Writes the xlsx once.
pub fn xlsx_file(rows: usize) -> PathBuf {
    let p = data_dir().join(format!("ingest-{}.xlsx", label(rows)));
    if p.exists() {
        return p;
    }
    std::fs::create_dir_all(data_dir()).unwrap();
    let mut wb = rust_xlsxwriter::Workbook::new();
    let ws = wb.add_worksheet().set_name("Log").unwrap();
    ws.write(0, 0, "SYNTHETIC benchmark log (benches/ingest.rs)")
        .unwrap();
    for (k, h) in HEADER.iter().enumerate() {
        ws.write(1, k as u16, *h).unwrap();
    }
    for i in 0..rows {
        let r = i as u32 + 2;
        ws.write(r, 0, i as f64 * 0.05).unwrap();
        for k in 1..8 {
            ws.write(r, k as u16, value(i, k)).unwrap();
        }
    }
    wb.save(&p).unwrap();
    p
}

fn label(rows: usize) -> String {
    if rows.is_multiple_of(1_000_000) {
        format!("{}m", rows / 1_000_000)
    } else {
        format!("{}k", rows / 1000)
    }
}

/// What `inspect` does with a log: read it, statistics and checks per channel.
fn inspect(path: &Path) -> usize {
    let data = log::read(path, &ReadOptions::default()).unwrap();
    let mut n = 0;
    for c in &data.channels {
        let s = checks::channel_stats(&c.values);
        n += s.samples + s.saturation.len();
    }
    let t = checks::time_check(&data.channels[0].values);
    n + t.samples
}

/// A SYNTHETIC loading-cycle log of `cycles` cycles at 50 Hz with its map (written
/// once); the path of the log.
fn loading_log(cycles: usize) -> PathBuf {
    let dir = data_dir().join(format!("payload-{cycles}c"));
    let mut t = toml::Table::new();
    t.insert("cycles".into(), toml::Value::Integer(cycles as i64));
    t.insert("sample_rate_hz".into(), toml::Value::Float(50.0));
    let spec = LoadingSpec::with_overrides(&t, "benches/ingest.rs").unwrap();
    let path = dir.join(&spec.file);
    if !path.exists() {
        std::fs::create_dir_all(&dir).unwrap();
        generate(&spec, &Machine::reference(), None, 1)
            .unwrap()
            .write(&dir)
            .unwrap();
    }
    path
}

/// What `payload` computes for a log (no files written): the samples weighed.
fn payload(path: &Path, m: &Machine) -> usize {
    let d = Defaults::bundled();
    let (s, _) = load_samples(path, None, None, m, false).unwrap();
    let opts = Options { minor_masses: true };
    let a = analyse_with(
        m,
        ModelKind::Analytical,
        opts,
        &s,
        &d.payload,
        &d.weigh,
        d.payload.min_cycle_payload_kg,
    )
    .unwrap();
    a.cycles.len() + s.time.len()
}

fn bench_payload(c: &mut Criterion) {
    let m = Machine::reference();
    let mut g = c.benchmark_group("payload");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(20))
        .warm_up_time(Duration::from_secs(1));
    for cycles in [90, 500] {
        let path = loading_log(cycles);
        let (s, _) = load_samples(&path, None, None, &m, false).unwrap();
        g.throughput(criterion::Throughput::Elements(s.time.len() as u64));
        g.bench_function(format!("payload {} samples", s.time.len()), |b| {
            b.iter(|| black_box(payload(&path, &m)))
        });
    }
    g.finish();
}

fn bench(c: &mut Criterion) {
    let csv = csv_file(1_000_000);
    let xlsx = xlsx_file(100_000);
    let mut g = c.benchmark_group("ingest");
    g.sample_size(10)
        .measurement_time(Duration::from_secs(10))
        .warm_up_time(Duration::from_secs(1));
    g.bench_function("read csv 1M x 8", |b| {
        b.iter(|| {
            black_box(
                log::read(&csv, &ReadOptions::default())
                    .unwrap()
                    .channels
                    .len(),
            )
        })
    });
    g.bench_function("inspect csv 1M x 8", |b| {
        b.iter(|| black_box(inspect(&csv)))
    });
    g.bench_function("read xlsx 100k x 8", |b| {
        b.iter(|| {
            black_box(
                log::read(&xlsx, &ReadOptions::default())
                    .unwrap()
                    .channels
                    .len(),
            )
        })
    });
    g.bench_function("inspect xlsx 100k x 8", |b| {
        b.iter(|| black_box(inspect(&xlsx)))
    });
    g.finish();
}

criterion_group!(benches, bench, bench_payload);
criterion_main!(benches);
