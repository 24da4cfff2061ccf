//! `loadercal batch MANIFEST --out DATASET`: reads the flags, runs the fleet batch
//! (`fleet::batch`) over the manifest's logs (or one shard of them), prints what
//! happened to each log and the totals; exit 2 when any log failed.

use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Instant;

use crate::cli::Global;
use crate::fleet::batch::{self, Progress};
use crate::fleet::batch_summary::Summary;
use crate::fleet::manifest::{Manifest, parse_shard};
use crate::fleet::weigh::Settings;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json};

/// Weigh every log of a fleet manifest into a Hive-partitioned Parquet dataset.
///
/// MANIFEST (TOML, schema 1; `synth --fleet` writes one) lists per `[[machine]]` its
/// `machine_id`, `machine` file, channel `map`, `calibration` and `dynamics` (all
/// optional; paths relative to the manifest) and `logs` (paths or globs, `*` within
/// one path segment; default: the folder layout `<machine_id>/<date>/<log>`), and
/// optionally `scale_tickets` (CSV: machine_id, time, truck, net_kg). A `.csv`
/// MANIFEST holds the same as rows: columns machine_id, log (a path or glob; blank:
/// the folder layout), and optionally machine, map, calibration, dynamics (the same
/// on every row of a machine) and scale_tickets (one file). Each log runs
/// ingest -> calibration -> payload (every loading cycle weighed at its carry; with
/// `dynamics`, every lift weighed in motion) and lands in
/// DATASET/<table>/machine_id=<id>/date=<YYYY-MM-DD>/part-<hash>.parquet, tables
/// `lifts` (payload_kg, payload_u_kg (k = 1), times in s from the log's start and
/// start_epoch_s), `trucks` (lifts grouped by --truck-gap-s), `logs` (one row per
/// log: input SHA-256, tool version, parameters' hash, channel statistics, warnings,
/// error; written last: the commit marker), `scale_tickets` and with --samples
/// `samples`. Every column has its
/// unit in the Parquet field metadata (`unit`). The date is the log's start time
/// stamp, else a YYYY-MM-DD folder of its path. A re-run skips logs whose input and
/// parameters are unchanged and replaces the parts of those that changed; a log that
/// fails is recorded in `logs` with its error, the others still run, exit status 2.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The fleet manifest (TOML, or CSV for a `.csv` file).
    pub manifest: PathBuf,
    /// The dataset folder (created if missing; the parts of earlier runs are kept or replaced).
    #[arg(long, value_name = "DATASET")]
    pub out: PathBuf,
    /// Process only shard K of N (1 <= K <= N): the logs whose manifest-relative path
    /// hashes (SHA-256) to K-1 modulo N. N copies with K = 1..N write the same dataset
    /// as one run. Scale tickets are written by shard 1.
    #[arg(long, value_name = "K/N", default_value = "1/1", value_parser = parse_shard)]
    pub shard: (u32, u32),
    /// Lifts with no gap longer than this (s) load one truck.
    #[arg(long, value_name = "S", default_value_t = 120.0, value_parser = crate::limits::finite)]
    pub truck_gap_s: f64,
    /// In motion (a machine with `dynamics`): a load's radius of gyration about its CoG (m).
    #[arg(long, value_name = "M", default_value_t = 0.3, value_parser = crate::limits::finite)]
    pub payload_gyration_m: f64,
    /// The model: `analytical` or `numerical`.
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    /// Also write the `samples` table: every sample of every log, calibrated (time_s,
    /// time_epoch_s, l1ex_m, l2ex_m, the angles in deg, the four pressures in bar), the
    /// cylinder forces (N), the quasi-static force at P (N) and payload (kg) and, in
    /// static weighing, the CoG-independent payload_kg, payload_u_kg and contact.
    /// About 100 bytes a sample before compression; part of the parameters' hash.
    #[arg(long)]
    pub samples: bool,
    /// What stdout carries: a readable summary, or JSON (every log's outcome).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    if g.machine.is_some() {
        anyhow::bail!(
            "--machine: batch takes each machine's file from the manifest's [[machine]] tables"
        );
    }
    for (flag, v) in [
        ("--truck-gap-s", args.truck_gap_s),
        ("--payload-gyration-m", args.payload_gyration_m),
    ] {
        if v < 0.0 {
            anyhow::bail!("{flag} {v}: expected a number >= 0");
        }
    }
    let man = Manifest::load(&args.manifest)?;
    crate::output::check_folder(&args.out)?;
    let st = Settings {
        truck_gap_s: args.truck_gap_s,
        samples: args.samples,
        payload_gyration_m: args.payload_gyration_m,
        model: args.model,
    };
    let progress = Progress::default();
    let t0 = Instant::now();
    let show = !g.quiet && std::io::stderr().is_terminal();
    let work = || batch::run(&man, &args.out, args.shard, &st, &progress);
    let outcomes = if show {
        let template = "{spinner} batch [{bar:30}] {pos}/{len} logs {wide_msg}";
        crate::console::with_bar(template, || bar_state(&progress, t0), work)?
    } else {
        work()?
    };
    let secs = t0.elapsed().as_secs_f64();
    let (manifest, dataset) = (args.manifest.display(), args.out.display());
    let summary = Summary::new(
        manifest.to_string(),
        dataset.to_string(),
        args.shard,
        &outcomes,
    );
    if !g.quiet {
        let mb = progress.bytes.load(Ordering::Relaxed) as f64 / 1e6;
        let n = progress.logs.load(Ordering::Relaxed) as f64;
        crate::message!(
            "loadercal: batch: {n} logs, {mb:.1} MB in {secs:.2} s ({:.1} logs/s, {:.1} MB/s)",
            n / secs.max(1e-9),
            mb / secs.max(1e-9)
        );
    }
    match args.format {
        Format::Json => print_stdout(&to_json(&summary))?,
        Format::Text => print_stdout(&summary.text())?,
    }
    Ok(ExitCode::from(if summary.failed > 0 { 2 } else { 0 }))
}

/// The bar's length, position and message: logs done of the share, logs/s and MB/s
/// of input since `t0`.
fn bar_state(progress: &Progress, t0: Instant) -> (u64, u64, String) {
    let secs = t0.elapsed().as_secs_f64().max(1e-9);
    let n = progress.logs.load(Ordering::Relaxed);
    let mb = progress.bytes.load(Ordering::Relaxed) as f64 / 1e6;
    let len = progress.total.load(Ordering::Relaxed) as u64;
    let msg = format!("{:.1} logs/s, {:.1} MB/s", n as f64 / secs, mb / secs);
    (len, n as u64, msg)
}
