//! The batch manifest (`manifest.toml`, schema 1): which logs belong to which
//! machine, with that machine's machine file, channel map, calibration and dynamics,
//! and an optional scale-ticket table. Paths are relative to the manifest; a log
//! entry is a path or a glob (`*` and `?` within one path segment). A machine without
//! `logs` reads the folder layout `<machine_id>/<date>/<log>`.
//!
//! Every log becomes a [`Job`] named by its manifest-relative path (`/`-separated),
//! which is what the shard of a log and its rows' `log_path` are computed from.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Deserialize;
use sha2::{Digest, Sha256};

/// The extensions of the logs a folder layout or a glob picks up.
pub const LOG_EXTENSIONS: [&str; 8] = ["tdms", "csv", "tsv", "txt", "lvm", "xlsx", "xls", "ods"];

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Raw {
    schema: u32,
    scale_tickets: Option<String>,
    #[serde(default)]
    machine: Vec<RawMachine>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMachine {
    machine_id: String,
    machine: Option<String>,
    map: Option<String>,
    calibration: Option<String>,
    dynamics: Option<String>,
    logs: Option<Vec<String>>,
}

/// One machine of the fleet, its files resolved against the manifest's folder.
#[derive(Debug, Clone, PartialEq)]
pub struct MachineEntry {
    pub machine_id: String,
    /// None: the bundled reference machine.
    pub machine: Option<PathBuf>,
    pub map: Option<PathBuf>,
    pub calibration: Option<PathBuf>,
    /// Given: every lift is weighed in motion (`analysis::lifts`).
    pub dynamics: Option<PathBuf>,
}

/// One log to process.
#[derive(Debug, Clone, PartialEq)]
pub struct Job {
    /// The path relative to the manifest, `/`-separated (the log's identity).
    pub rel: String,
    pub path: PathBuf,
    /// Index into [`Manifest::machines`].
    pub machine: usize,
    /// A path segment that reads as a date (YYYY-MM-DD), for a log without a time stamp.
    pub date_hint: Option<String>,
}

/// A manifest read and expanded.
#[derive(Debug, Clone)]
pub struct Manifest {
    pub path: PathBuf,
    pub machines: Vec<MachineEntry>,
    pub jobs: Vec<Job>,
    pub scale_tickets: Option<PathBuf>,
}

/// A machine_id must name a Hive partition and a SQL value plainly.
fn check_id(id: &str, file: &str) -> anyhow::Result<()> {
    let ok = !id.is_empty()
        && id.len() <= 64
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !id.starts_with('.');
    if !ok {
        bail!(
            "{file}: machine_id = \"{id}\": expected 1 to 64 characters of A-Z, a-z, 0-9, '-', '_', '.'"
        );
    }
    Ok(())
}

/// Whether `name` matches the glob segment `pat` (`*` any run, `?` one character).
pub fn glob_match(pat: &str, name: &str) -> bool {
    let (p, n): (Vec<char>, Vec<char>) = (pat.chars().collect(), name.chars().collect());
    let (mut i, mut j, mut star, mut mark) = (0, 0, None, 0);
    while j < n.len() {
        if i < p.len() && (p[i] == '?' || p[i] == n[j]) {
            i += 1;
            j += 1;
        } else if i < p.len() && p[i] == '*' {
            star = Some(i);
            mark = j;
            i += 1;
        } else if let Some(s) = star {
            i = s + 1;
            mark += 1;
            j = mark;
        } else {
            return false;
        }
    }
    p[i..].iter().all(|c| *c == '*')
}

/// The files under `base` matching the relative glob `pattern`, as relative paths, sorted.
fn expand(base: &Path, pattern: &str) -> anyhow::Result<Vec<String>> {
    let mut found = vec![String::new()];
    for seg in pattern.split('/').filter(|s| !s.is_empty() && *s != ".") {
        if seg == ".." {
            bail!("{pattern}: '..' is not allowed in a manifest path");
        }
        let mut next = Vec::new();
        for rel in &found {
            let dir = base.join(rel);
            let join = |n: &str| {
                if rel.is_empty() {
                    n.to_string()
                } else {
                    format!("{rel}/{n}")
                }
            };
            if !seg.contains(['*', '?']) {
                if dir.join(seg).exists() {
                    next.push(join(seg));
                }
                continue;
            }
            let Ok(rd) = std::fs::read_dir(&dir) else {
                continue;
            };
            for e in rd.flatten() {
                let name = e.file_name().to_string_lossy().into_owned();
                if !name.starts_with('.') && glob_match(seg, &name) {
                    next.push(join(&name));
                }
            }
        }
        found = next;
    }
    found.retain(|r| base.join(r).is_file() && is_log(r));
    found.sort();
    Ok(found)
}

fn is_log(rel: &str) -> bool {
    let ext = rel.rsplit_once('.').map(|(_, e)| e.to_ascii_lowercase());
    ext.is_some_and(|e| LOG_EXTENSIONS.contains(&e.as_str()))
}

/// A path segment of the form YYYY-MM-DD.
pub fn date_segment(rel: &str) -> Option<String> {
    rel.split('/')
        .find(|s| {
            let b = s.as_bytes();
            b.len() == 10
                && b[4] == b'-'
                && b[7] == b'-'
                && b.iter()
                    .enumerate()
                    .all(|(i, c)| i == 4 || i == 7 || c.is_ascii_digit())
        })
        .map(str::to_string)
}

impl Manifest {
    /// Reads a manifest and expands its globs into jobs (sorted by path, each log once).
    pub fn load(path: &Path) -> anyhow::Result<Manifest> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path, "the batch manifest")?;
        let raw: Raw = toml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{name}: {}", e.to_string().trim_end()))?;
        if raw.schema != 1 {
            bail!("{name}: schema = {}: expected 1", raw.schema);
        }
        if raw.machine.is_empty() {
            bail!("{name}: no [[machine]] table: expected one per machine_id");
        }
        let base = path.parent().unwrap_or(Path::new("")).to_path_buf();
        let file = |p: &Option<String>| p.as_ref().map(|p| base.join(p));
        let mut machines = Vec::new();
        let mut jobs: Vec<Job> = Vec::new();
        for (k, m) in raw.machine.iter().enumerate() {
            check_id(&m.machine_id, &name)?;
            if machines
                .iter()
                .any(|e: &MachineEntry| e.machine_id == m.machine_id)
            {
                bail!("{name}: machine_id = \"{}\" appears twice", m.machine_id);
            }
            machines.push(MachineEntry {
                machine_id: m.machine_id.clone(),
                machine: file(&m.machine),
                map: file(&m.map),
                calibration: file(&m.calibration),
                dynamics: file(&m.dynamics),
            });
            let layout = vec![format!("{}/*/*", m.machine_id)];
            for pat in m.logs.as_ref().unwrap_or(&layout) {
                for rel in expand(&base, pat).with_context(|| name.clone())? {
                    if let Some(j) = jobs.iter().find(|j| j.rel == rel) {
                        bail!(
                            "{name}: {rel} is a log of both {} and {}",
                            machines[j.machine].machine_id,
                            m.machine_id
                        );
                    }
                    jobs.push(Job {
                        path: base.join(&rel),
                        date_hint: date_segment(&rel),
                        rel,
                        machine: k,
                    });
                }
            }
        }
        jobs.sort_by(|a, b| a.rel.cmp(&b.rel));
        Ok(Manifest {
            path: path.to_path_buf(),
            machines,
            jobs,
            scale_tickets: file(&raw.scale_tickets),
        })
    }
}

/// The shard (0-based, of `n`) a log belongs to: the first 8 bytes of the SHA-256 of
/// its manifest-relative path, modulo `n` (stable across machines and runs).
pub fn shard_of(rel: &str, n: u32) -> u32 {
    let h = Sha256::digest(rel.as_bytes());
    let v = u64::from_be_bytes(h[..8].try_into().expect("8 bytes"));
    (v % n as u64) as u32
}

/// `K/N` with 1 <= K <= N.
pub fn parse_shard(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("{s}: expected K/N with 1 <= K <= N, e.g. 2/8");
    let (k, n) = s.split_once('/').ok_or_else(bad)?;
    let (k, n): (u32, u32) = (
        k.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if k == 0 || n == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn globs_match_within_a_segment() {
        assert!(glob_match("*.tdms", "shift-1-synthetic.tdms"));
        assert!(glob_match("shift-?-*", "shift-2-x.csv"));
        assert!(!glob_match("*.tdms", "a.truth.toml"));
        assert!(glob_match("*", ""));
        assert!(!glob_match("a*b", "acd"));
    }

    #[test]
    fn shards_split_the_logs_and_parse() {
        // Every path lands in exactly one of 3 shards, and the split is not degenerate
        // over 300 paths (each shard holds between 70 and 130 of them; binomial
        // sd = sqrt(300 * 1/3 * 2/3) = 8.2).
        let mut counts = [0; 3];
        for i in 0..300 {
            counts[shard_of(&format!("M/2025-06-02/log-{i}.tdms"), 3) as usize] += 1;
        }
        assert!(counts.iter().all(|c| (70..=130).contains(c)), "{counts:?}");
        assert_eq!(parse_shard("2/8"), Ok((2, 8)));
        assert!(parse_shard("0/8").is_err() && parse_shard("9/8").is_err());
    }

    #[test]
    fn a_date_segment_is_found() {
        assert_eq!(
            date_segment("M1/2025-06-02/a.tdms").as_deref(),
            Some("2025-06-02")
        );
        assert_eq!(date_segment("M1/june/a.tdms"), None);
    }
}
