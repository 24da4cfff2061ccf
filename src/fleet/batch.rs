//! `loadercal batch`: every log of a manifest (or of its shard) weighed and written as
//! parts of a Hive-partitioned Parquet dataset,
//! `DATASET/<table>/machine_id=<id>/date=<YYYY-MM-DD>/part-<hash>.parquet`.
//!
//! A part's name is the SHA-256 of (the input's SHA-256, the parameters' hash), so
//! the same log with the same parameters always lands in the same files. Per log the
//! `lifts` and `trucks` parts are written first and the `logs` part last: a log is
//! committed when its `logs` part exists. A re-run skips committed logs whose part
//! name is unchanged; a log whose input or parameters changed has its old parts
//! removed (the `logs` part first) before the new ones are written; parts a killed
//! run left without their `logs` part are removed when their log (named in the file
//! key `loadercal:log_path`) is in the run's share. Each part is written atomically.
//! Logs run in parallel (rayon); a log that fails is a `logs` row with its error.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};

use anyhow::Context;
use rayon::prelude::*;
use sha2::{Digest, Sha256};

use super::manifest::{Job, MachineEntry, Manifest, shard_of};
use super::parquet::{Col, key_values, part_bytes};
use super::tables::{self, Ident, LogFacts, Ticket};
use super::weigh::{self, Settings};
use crate::machine::Machine;

/// Where a log's rows go when its date is unknown (Hive's null partition).
pub const NULL_PARTITION: &str = "__HIVE_DEFAULT_PARTITION__";
/// The tables written per log, the commit marker last (`samples` only with
/// `Settings::samples`).
pub const TABLES: [&str; 4] = ["lifts", "trucks", "samples", "logs"];

/// What happened to one log.
#[derive(Debug, Clone, PartialEq)]
pub enum Status {
    /// Committed by an earlier run with the same input and parameters.
    Unchanged {
        error: Option<String>,
    },
    Weighed {
        lifts: usize,
        total_kg: f64,
    },
    Failed(String),
}

#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    pub rel: String,
    pub status: Status,
    pub bytes: u64,
}

/// Counters a progress display reads while the batch runs.
#[derive(Debug, Default)]
pub struct Progress {
    /// The logs of the run's share (set before the first log starts).
    pub total: AtomicUsize,
    /// Logs done (weighed, skipped or failed) and their input bytes.
    pub logs: AtomicUsize,
    pub bytes: AtomicU64,
}

/// A committed log found in the dataset: its part and where its parts are.
#[derive(Debug, Clone)]
struct Committed {
    part: String,
    dir: PathBuf,
    error: Option<String>,
}

fn sha_hex(bytes: &[u8]) -> String {
    crate::calibrate::file::sha256_hex(bytes)
}

fn hex(d: &[u8]) -> String {
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// The partition folder of `table` under `out`.
fn partition(out: &Path, table: &str, machine_id: &str, date: &str) -> PathBuf {
    out.join(table)
        .join(format!("machine_id={machine_id}"))
        .join(format!("date={date}"))
}

/// Every `part-*.parquet` under `out/table` (two levels of partition folders).
fn parts(out: &Path, table: &str) -> Vec<PathBuf> {
    let mut v = Vec::new();
    let dirs = |p: &Path| -> Vec<PathBuf> {
        std::fs::read_dir(p)
            .map(|r| {
                r.flatten()
                    .map(|e| e.path())
                    .filter(|p| p.is_dir())
                    .collect()
            })
            .unwrap_or_default()
    };
    for m in dirs(&out.join(table)) {
        for d in dirs(&m) {
            let Ok(rd) = std::fs::read_dir(&d) else {
                continue;
            };
            for e in rd.flatten() {
                let n = e.file_name().to_string_lossy().into_owned();
                if n.starts_with("part-") && n.ends_with(".parquet") {
                    v.push(e.path());
                }
            }
        }
    }
    v.sort();
    v
}

fn part_hash(p: &Path) -> String {
    let n = p.file_name().unwrap_or_default().to_string_lossy();
    n.trim_start_matches("part-")
        .trim_end_matches(".parquet")
        .to_string()
}

fn kv(p: &Path, key: &str) -> Option<String> {
    key_values(p)
        .ok()?
        .into_iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v)
}

/// The committed logs of the dataset (log path -> its part), from the `logs` parts'
/// file keys (no row is read).
fn committed(out: &Path) -> BTreeMap<String, Committed> {
    let mut m = BTreeMap::new();
    for p in parts(out, "logs") {
        let Some(rel) = kv(&p, "loadercal:log_path") else {
            continue;
        };
        let dir = p.parent().unwrap_or(out).to_path_buf();
        let error = kv(&p, "loadercal:error").filter(|e| !e.is_empty());
        m.insert(
            rel,
            Committed {
                part: part_hash(&p),
                dir,
                error,
            },
        );
    }
    m
}

/// The parameters' hash of a machine: the tool version, the settings and the bytes
/// of its machine file, map, calibration and dynamics file.
fn params_hash(e: &MachineEntry, st: &Settings) -> anyhow::Result<String> {
    let mut h = Sha256::new();
    h.update(env!("CARGO_PKG_VERSION").as_bytes());
    h.update(serde_json::to_string(st)?.as_bytes());
    for (what, p) in [
        ("machine", &e.machine),
        ("map", &e.map),
        ("calibration", &e.calibration),
        ("dynamics", &e.dynamics),
    ] {
        h.update(what.as_bytes());
        match p {
            Some(p) => {
                let b = std::fs::read(p)
                    .with_context(|| format!("{}: cannot read the {what} file", p.display()))?;
                h.update(Sha256::digest(&b));
            }
            None => h.update(b"-"),
        }
    }
    Ok(hex(&h.finalize()))
}

/// A machine of the batch, ready: its model and parameters' hash, or why it is not.
struct Ready {
    machine: Result<(Machine, String), String>,
}

fn ready(e: &MachineEntry, st: &Settings) -> Ready {
    let m = Machine::load_or_reference(e.machine.as_deref())
        .map_err(|x| format!("{x:#}"))
        .and_then(|m| {
            params_hash(e, st)
                .map(|h| (m, h))
                .map_err(|x| format!("{x:#}"))
        });
    Ready { machine: m }
}

/// Writes `cols` as `table`'s part of a log.
fn write_part(dir: &Path, hash: &str, cols: &[Col], rel: &str, error: &str) -> anyhow::Result<()> {
    let bytes = part_bytes(
        cols,
        &[
            ("loadercal:log_path", rel.to_string()),
            ("loadercal:error", error.to_string()),
            (
                "loadercal:note",
                "loadercal batch; SYNTHETIC when the log_path says so".into(),
            ),
        ],
    )?;
    crate::output::write_atomic(&dir.join(format!("part-{hash}.parquet")), &bytes)
}

/// Removes a log's parts of every table from the partition `dir` of `logs` (the
/// commit marker first).
fn remove_parts(out: &Path, logs_dir: &Path, hash: &str) {
    let rel = logs_dir.strip_prefix(out.join("logs")).unwrap_or(logs_dir);
    for table in TABLES.iter().rev() {
        let _ = std::fs::remove_file(
            out.join(table)
                .join(rel)
                .join(format!("part-{hash}.parquet")),
        );
    }
}

/// One log: hash, skip if committed unchanged, else weigh and write its parts.
fn one(
    out: &Path,
    job: &Job,
    e: &MachineEntry,
    r: &Ready,
    st: &Settings,
    done: &BTreeMap<String, Committed>,
) -> Outcome {
    let fail = |msg: String, bytes| Outcome {
        rel: job.rel.clone(),
        status: Status::Failed(msg),
        bytes,
    };
    let input = match crate::input::read(&job.path, "the log", crate::input::MAX_LOG_BYTES) {
        Ok(b) => b,
        Err(x) => return fail(format!("{x:#}"), 0),
    };
    let bytes = input.len() as u64;
    let input_sha = sha_hex(&input);
    drop(input);
    let (m, params) = match &r.machine {
        Ok((m, h)) => (m, h.as_str()),
        Err(x) => return fail(x.clone(), bytes),
    };
    let part = sha_hex(format!("{input_sha}{params}").as_bytes());
    if let Some(c) = done.get(&job.rel) {
        if c.part == part {
            return Outcome {
                rel: job.rel.clone(),
                status: Status::Unchanged {
                    error: c.error.clone(),
                },
                bytes,
            };
        }
        remove_parts(out, &c.dir, &c.part);
    }
    let w = weigh::weigh(&job.path, e, m, st).map_err(|x| format!("{x:#}"));
    let start = w.as_ref().ok().and_then(|w| w.start_epoch_s);
    let date = w
        .as_ref()
        .ok()
        .and_then(|w| w.start_time.as_ref())
        .filter(|t| t.len() >= 10)
        .map(|t| t[..10].to_string())
        .or(job.date_hint.clone())
        .unwrap_or_else(|| NULL_PARTITION.into());
    let id = Ident {
        rel: &job.rel,
        input_sha256: &input_sha,
        start_epoch_s: start,
    };
    let facts = LogFacts {
        id,
        log_bytes: bytes,
        params_sha256: params,
        part: &part,
        machine_file: &e
            .machine
            .as_ref()
            .map_or("(bundled reference)".into(), |p| p.display().to_string()),
    };
    let dir = |t: &str| partition(out, t, &e.machine_id, &date);
    let written = (|| -> anyhow::Result<()> {
        if let Ok(w) = &w {
            write_part(
                &dir("lifts"),
                &part,
                &tables::lifts(&facts.id, w.method, &w.lifts),
                &job.rel,
                "",
            )?;
            write_part(
                &dir("trucks"),
                &part,
                &tables::trucks(&facts.id, &w.trucks),
                &job.rel,
                "",
            )?;
            if let Some(p) = &w.per_sample {
                let cols = tables::samples(&facts.id, p);
                write_part(&dir("samples"), &part, &cols, &job.rel, "")?;
            }
        }
        let err = w.as_ref().err().map_or("", |s| s.as_str());
        write_part(
            &dir("logs"),
            &part,
            &tables::log_row(&facts, w.as_ref().map_err(|s| s.as_str())),
            &job.rel,
            err,
        )
    })();
    match (written, w) {
        (Err(x), _) => fail(format!("{x:#}"), bytes),
        (Ok(()), Err(x)) => fail(x, bytes),
        (Ok(()), Ok(w)) => Outcome {
            rel: job.rel.clone(),
            status: Status::Weighed {
                lifts: w.lifts.len(),
                total_kg: w.lifts.iter().map(|l| l.payload_kg).sum(),
            },
            bytes,
        },
    }
}

/// Removes the parts (of every table but `logs`) no `logs` part commits whose log
/// is in `mine`.
fn remove_orphans(out: &Path, done: &BTreeMap<String, Committed>, mine: &[&Job]) {
    let committed: std::collections::BTreeSet<&str> =
        done.values().map(|c| c.part.as_str()).collect();
    for table in &TABLES[..TABLES.len() - 1] {
        for p in parts(out, table) {
            if committed.contains(part_hash(&p).as_str()) {
                continue;
            }
            if kv(&p, "loadercal:log_path").is_some_and(|rel| mine.iter().any(|j| j.rel == rel)) {
                let _ = std::fs::remove_file(&p);
            }
        }
    }
}

/// Runs the batch over the logs of shard `k` of `n` (1-based).
pub fn run(
    man: &Manifest,
    out: &Path,
    (k, n): (u32, u32),
    st: &Settings,
    progress: &Progress,
) -> anyhow::Result<Vec<Outcome>> {
    let mine: Vec<&Job> = man
        .jobs
        .iter()
        .filter(|j| shard_of(&j.rel, n) == k - 1)
        .collect();
    progress.total.store(mine.len(), Ordering::Relaxed);
    let done = committed(out);
    remove_orphans(out, &done, &mine);
    let ready: Vec<Ready> = man.machines.iter().map(|e| ready(e, st)).collect();
    if k == 1 {
        write_tickets(man, out)?;
    }
    // Each log runs the whole payload pipeline on a worker thread; rayon's default
    // 2 MiB stacks overflowed on a 1000-log fleet (25 machines x 20 days), so the
    // batch runs in its own pool with 64 MiB stacks (virtual: touched pages only).
    let pool = rayon::ThreadPoolBuilder::new()
        .stack_size(64 << 20)
        .build()?;
    let outcomes = pool.install(|| {
        mine.par_iter()
            .map(|j| {
                let o = one(
                    out,
                    j,
                    &man.machines[j.machine],
                    &ready[j.machine],
                    st,
                    &done,
                );
                progress.logs.fetch_add(1, Ordering::Relaxed);
                progress.bytes.fetch_add(o.bytes, Ordering::Relaxed);
                o
            })
            .collect()
    });
    Ok(outcomes)
}

/// The manifest's scale tickets as the `scale_tickets` table, one part per machine
/// (`date=` the ticket's date), replacing the parts of an earlier table.
fn write_tickets(man: &Manifest, out: &Path) -> anyhow::Result<()> {
    let Some(path) = &man.scale_tickets else {
        return Ok(());
    };
    let text = crate::input::read_text(path, "the scale-ticket table")?;
    let hash = sha_hex(text.as_bytes());
    let mut by: BTreeMap<(String, String), Vec<Ticket>> = BTreeMap::new();
    for (row, t) in parse_tickets(&text, path)? {
        if !man.machines.iter().any(|m| m.machine_id == row) {
            anyhow::bail!(
                "{}: machine_id {row} is not in the manifest",
                path.display()
            );
        }
        by.entry((row, t.time[..10].to_string()))
            .or_default()
            .push(t);
    }
    for p in parts(out, "scale_tickets") {
        if part_hash(&p) != hash {
            let _ = std::fs::remove_file(p);
        }
    }
    for ((id, date), t) in by {
        let dir = partition(out, "scale_tickets", &id, &date);
        let bytes = part_bytes(
            &tables::tickets(&t),
            &[("loadercal:source", path.display().to_string())],
        )?;
        crate::output::write_atomic(&dir.join(format!("part-{hash}.parquet")), &bytes)?;
    }
    Ok(())
}

/// Reads `machine_id,time,truck,net_kg` rows (`#` comments; time ISO 8601).
fn parse_tickets(text: &str, path: &Path) -> anyhow::Result<Vec<(String, Ticket)>> {
    let name = path.display();
    let mut lines = text
        .lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty() && !l.trim_start().starts_with('#'));
    let header: Vec<String> = match lines.next() {
        Some((_, h)) => h
            .split(',')
            .map(|c| c.trim().to_ascii_lowercase())
            .collect(),
        None => anyhow::bail!("{name}: no header row"),
    };
    let col = |c: &str| {
        header.iter().position(|h| h == c).ok_or_else(|| {
            anyhow::anyhow!("{name}: no column {c} (expected machine_id,time,truck,net_kg)")
        })
    };
    let (cm, ct, ck, cn) = (
        col("machine_id")?,
        col("time")?,
        col("truck")?,
        col("net_kg")?,
    );
    let mut v = Vec::new();
    for (i, l) in lines {
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        let get = |c: usize| f.get(c).copied().unwrap_or("");
        let at = |what: &str, v: &str| anyhow::anyhow!("{name}: row {}: {what} '{v}'", i + 1);
        let time = get(ct).to_string();
        let epoch = weigh::epoch_s(&time)
            .ok_or_else(|| at("time: expected YYYY-MM-DDTHH:MM:SS, found", &time))?;
        let net: f64 = get(cn)
            .parse()
            .ok()
            .filter(|x: &f64| x.is_finite() && *x >= 0.0)
            .ok_or_else(|| at("net_kg: expected a mass >= 0 in kg, found", get(cn)))?;
        v.push((
            get(cm).to_string(),
            Ticket {
                time,
                time_epoch_s: epoch,
                truck: get(ck).to_string(),
                net_kg: net,
            },
        ));
    }
    Ok(v)
}
