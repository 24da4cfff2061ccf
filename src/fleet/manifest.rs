//! The batch manifest: which logs belong to which machine, with that machine's
//! machine file, channel map, calibration and dynamics, and an optional scale-ticket
//! table. Two forms read into the same [`Manifest`]:
//! - TOML (`manifest.toml`, schema 1): `scale_tickets = FILE` and one `[[machine]]`
//!   table per machine (`machine_id`, `machine`, `map`, `calibration`, `dynamics`,
//!   `logs = [...]`);
//! - CSV (a `.csv` file, see [`CSV_COLUMNS`]): one row per log entry, with its
//!   machine's files repeated on every row of that machine (they must agree), a blank
//!   `log` for the folder layout, and the scale-ticket table in the optional
//!   `scale_tickets` column (one file for the whole manifest).
//!
//! Paths are relative to the manifest; a log entry is a path or a glob (`*` and `?`
//! within one path segment). A machine without logs reads the folder layout
//! `<machine_id>/<date>/<log>`.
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

#[derive(Debug, Deserialize, PartialEq)]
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

/// The columns of a CSV manifest: `machine_id` and `log` (a path or a glob; blank:
/// the folder layout) are required, the others optional.
pub const CSV_COLUMNS: [&str; 7] = [
    "machine_id",
    "log",
    "machine",
    "map",
    "calibration",
    "dynamics",
    "scale_tickets",
];

/// A CSV manifest into the TOML manifest's raw form: the machines in the order of
/// their first row; a machine's file columns must be the same on each of its rows.
fn raw_of_csv(text: &str, name: &str) -> anyhow::Result<Raw> {
    let mut rd = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .flexible(false)
        .from_reader(text.as_bytes());
    let header: Vec<String> = rd
        .headers()
        .map_err(|e| anyhow::anyhow!("{name}: the header row: {e}"))?
        .iter()
        .map(str::to_string)
        .collect();
    let expected = CSV_COLUMNS.join(", ");
    for (k, h) in header.iter().enumerate() {
        if !CSV_COLUMNS.contains(&h.as_str()) {
            bail!(
                "{name}: column {} \"{h}\": unknown column, expected one of {expected}",
                k + 1
            );
        }
        if header[..k].contains(h) {
            bail!("{name}: column {} \"{h}\" appears twice", k + 1);
        }
    }
    let col = |c: &str| header.iter().position(|h| h == c);
    let (Some(c_id), Some(c_log)) = (col("machine_id"), col("log")) else {
        bail!(
            "{name}: the header row needs the columns machine_id and log (and may have {expected})"
        );
    };
    let files = ["machine", "map", "calibration", "dynamics"].map(col);
    let c_tickets = col("scale_tickets");
    let mut raw = Raw {
        schema: 1,
        scale_tickets: None,
        machine: Vec::new(),
    };
    // The row (1-based, counting the header) each machine was first given on.
    let mut first_row: Vec<usize> = Vec::new();
    let mut tickets_row = 0;
    for rec in rd.records() {
        let rec = rec.map_err(|e| match e.position() {
            Some(p) => anyhow::anyhow!("{name}: line {}: {e}", p.line()),
            None => anyhow::anyhow!("{name}: {e}"),
        })?;
        let line = rec.position().map_or(0, |p| p.line() as usize);
        let get = |c: Option<usize>| {
            c.and_then(|c| rec.get(c))
                .filter(|v| !v.is_empty())
                .map(str::to_string)
        };
        let Some(id) = get(Some(c_id)) else {
            bail!("{name}: line {line}: machine_id is blank: expected the machine's id");
        };
        if let Some(t) = get(c_tickets) {
            match &raw.scale_tickets {
                Some(before) if *before != t => bail!(
                    "{name}: line {line}: scale_tickets = \"{t}\" differs from line {tickets_row}'s \"{before}\": expected one table for the manifest"
                ),
                Some(_) => {}
                None => {
                    raw.scale_tickets = Some(t);
                    tickets_row = line;
                }
            }
        }
        let entry = RawMachine {
            machine_id: id.clone(),
            machine: get(files[0]),
            map: get(files[1]),
            calibration: get(files[2]),
            dynamics: get(files[3]),
            logs: None,
        };
        let log = get(Some(c_log));
        match raw.machine.iter().position(|m| m.machine_id == id) {
            Some(k) => {
                let m = &mut raw.machine[k];
                let same = (&m.machine, &m.map, &m.calibration, &m.dynamics)
                    == (
                        &entry.machine,
                        &entry.map,
                        &entry.calibration,
                        &entry.dynamics,
                    );
                if !same {
                    bail!(
                        "{name}: line {line}: machine_id {id}: its machine, map, calibration or dynamics differs from line {}'s: expected the same files on every row of a machine",
                        first_row[k]
                    );
                }
                // A blank log after logs (or logs after a blank) mixes the layout in.
                match (&mut m.logs, log) {
                    (Some(v), Some(l)) => v.push(l),
                    (None, None) => {}
                    _ => bail!(
                        "{name}: line {line}: machine_id {id}: a blank log (the folder layout) and named logs on different rows: expected one or the other"
                    ),
                }
            }
            None => {
                raw.machine.push(RawMachine {
                    logs: log.map(|l| vec![l]),
                    ..entry
                });
                first_row.push(line);
            }
        }
    }
    Ok(raw)
}

impl Manifest {
    /// Reads a manifest (TOML, or CSV for a `.csv` file) and expands its globs into
    /// jobs (sorted by path, each log once).
    pub fn load(path: &Path) -> anyhow::Result<Manifest> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path, "the batch manifest")?;
        let is_csv = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("csv"));
        let raw: Raw = if is_csv {
            raw_of_csv(&text, &name)?
        } else {
            toml::from_str(&text)
                .map_err(|e| anyhow::anyhow!("{name}: {}", e.to_string().trim_end()))?
        };
        if raw.schema != 1 {
            bail!("{name}: schema = {}: expected 1", raw.schema);
        }
        if raw.machine.is_empty() {
            if is_csv {
                bail!("{name}: no rows: expected one per log (or machine_id) under the header");
            }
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

    /// A fleet folder: two machines' logs in the folder layout, one more log beside.
    fn folder() -> tempfile::TempDir {
        let d = tempfile::tempdir().unwrap();
        for rel in [
            "M1/2025-06-02/a.tdms",
            "M1/2025-06-03/b.tdms",
            "M2/2025-06-02/c.csv",
            "M2/2025-06-02/c.truth.toml",
            "extra/d.lvm",
        ] {
            let p = d.path().join(rel);
            std::fs::create_dir_all(p.parent().unwrap()).unwrap();
            std::fs::write(p, b"x").unwrap();
        }
        d
    }

    #[test]
    fn a_csv_manifest_reads_as_the_toml_one() {
        // The same fleet written both ways: M1 by the folder layout (blank log), M2 by
        // a glob and one named log, with its files on both of its rows.
        let d = folder();
        std::fs::write(
            d.path().join("m.toml"),
            "schema = 1\nscale_tickets = \"t.csv\"\n[[machine]]\nmachine_id = \"M1\"\nmachine = \"m1.toml\"\n\
             [[machine]]\nmachine_id = \"M2\"\nmap = \"m2.map.toml\"\ncalibration = \"cal.toml\"\n\
             dynamics = \"dyn.toml\"\nlogs = [\"M2/*/*.csv\", \"extra/d.lvm\"]\n",
        )
        .unwrap();
        std::fs::write(
            d.path().join("m.csv"),
            "# a comment\nmachine_id,log,machine,map,calibration,dynamics,scale_tickets\n\
             M1,,m1.toml,,,,t.csv\n\
             M2, M2/*/*.csv ,,m2.map.toml,cal.toml,dyn.toml,\n\
             M2,\"extra/d.lvm\",,m2.map.toml,cal.toml,dyn.toml,t.csv\n",
        )
        .unwrap();
        let t = Manifest::load(&d.path().join("m.toml")).unwrap();
        let c = Manifest::load(&d.path().join("m.csv")).unwrap();
        assert_eq!(t.machines, c.machines);
        assert_eq!(t.jobs, c.jobs);
        assert_eq!(t.scale_tickets, c.scale_tickets);
        // Both found the four logs (not the truth file), sorted by path.
        let rels: Vec<&str> = c.jobs.iter().map(|j| j.rel.as_str()).collect();
        assert_eq!(
            rels,
            [
                "M1/2025-06-02/a.tdms",
                "M1/2025-06-03/b.tdms",
                "M2/2025-06-02/c.csv",
                "extra/d.lvm"
            ]
        );
    }

    #[test]
    fn a_csv_manifest_names_its_bad_line_and_column() {
        let d = folder();
        let err = |text: &str| {
            let p = d.path().join("bad.csv");
            std::fs::write(&p, text).unwrap();
            format!("{:#}", Manifest::load(&p).unwrap_err())
        };
        let e = err("machine_id,log,machin\nM1,,x\n");
        assert!(e.contains("column 3 \"machin\": unknown column"), "{e}");
        let e = err("machine_id,machine\nM1,x\n");
        assert!(e.contains("needs the columns machine_id and log"), "{e}");
        let e = err("machine_id,log,machine\nM1,M1/*/*,a.toml\nM1,extra/d.lvm,b.toml\n");
        assert!(
            e.contains("line 3: machine_id M1") && e.contains("line 2's"),
            "{e}"
        );
        let e = err("machine_id,log\nM1,\nM1,extra/d.lvm\n");
        assert!(e.contains("line 3") && e.contains("folder layout"), "{e}");
        let e = err("machine_id,log,scale_tickets\nM1,,a.csv\nM2,,b.csv\n");
        assert!(
            e.contains("line 3: scale_tickets = \"b.csv\" differs from line 2's"),
            "{e}"
        );
        let e = err("machine_id,log\n,M1/*/*\n");
        assert!(e.contains("line 2: machine_id is blank"), "{e}");
        let e = err("machine_id,log\n");
        assert!(e.contains("no rows"), "{e}");
    }
}
