//! `manifest.json`, what makes a report folder archivable and identifies it as a
//! loadercal report ([`super::folder`] replaces only a folder whose manifest lists
//! everything in it): every input the run read with its SHA-256 and size (paths
//! relative to the report folder), the log start times where the format gives one
//! (else absent with the reason), copies of the campaign, machine and calibration
//! files under `inputs/`, every file the report wrote with its SHA-256 (the manifest
//! itself excepted), the campaign's `machine_serial`/`operator`/`site`, the tool's
//! version and the run date. The run date is in the manifest only, taken from
//! `SOURCE_DATE_EPOCH` when set, so the pages are byte-identical for the same
//! inputs. No physics, no units beyond bytes and UTC seconds.

use std::io::Read;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Serialize;

use super::campaign::Campaign;
use super::folder::{FORMAT, walk};
use super::run::{relative_to, slash};

/// The manifest's name, at the top of the report folder.
pub const MANIFEST: &str = "manifest.json";
/// The folder of the input copies, inside the report folder.
pub const INPUTS_DIR: &str = "inputs";

/// The SHA-256 of a file's bytes (lowercase hex), read in blocks.
pub fn sha256_file(path: &Path) -> std::io::Result<String> {
    use sha2::{Digest, Sha256};
    let mut f = std::fs::File::open(path)?;
    let mut h = Sha256::new();
    let mut buf = vec![0u8; 1 << 16];
    loop {
        let n = f.read(&mut buf)?;
        if n == 0 {
            break;
        }
        h.update(&buf[..n]);
    }
    Ok(h.finalize().iter().map(|b| format!("{b:02x}")).collect())
}

/// The run date (UTC, RFC 3339) and where it came from.
#[derive(Debug, Clone, Serialize)]
pub struct RunDate {
    pub run_date_utc: String,
    /// `SOURCE_DATE_EPOCH` or `system clock`.
    pub run_date_source: &'static str,
}

/// The run date: `SOURCE_DATE_EPOCH` (whole seconds since 1970-01-01 UTC) when set,
/// else the clock. A malformed `SOURCE_DATE_EPOCH` is an error.
pub fn run_date() -> anyhow::Result<RunDate> {
    if let Some(v) = std::env::var_os("SOURCE_DATE_EPOCH") {
        let s = v.to_string_lossy();
        let Ok(secs) = s.trim().parse::<u64>() else {
            bail!(
                "SOURCE_DATE_EPOCH = {:?}: expected whole seconds since 1970-01-01 UTC",
                crate::input::quote(&s)
            );
        };
        return Ok(RunDate {
            run_date_utc: utc(secs),
            run_date_source: "SOURCE_DATE_EPOCH",
        });
    }
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    Ok(RunDate {
        run_date_utc: utc(secs),
        run_date_source: "system clock",
    })
}

/// Seconds since 1970-01-01 UTC as `YYYY-MM-DDThh:mm:ssZ` (proleptic Gregorian;
/// the days-to-civil algorithm of H. Hinnant).
pub fn utc(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

/// One input of the run.
#[derive(Debug, Clone, Serialize)]
pub struct InputEntry {
    /// campaign, machine, calibration, channel map, log, scale table, ...
    pub role: String,
    /// Relative to the report folder (as the steps read it); the bundled
    /// reference machine has its built-in name.
    pub path: String,
    /// As the campaign file writes it, when it names it.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub written: Option<String>,
    pub sha256: String,
    pub size_bytes: u64,
    /// Its copy in this folder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub copy: Option<String>,
    /// A log's start time as the file gives it (ISO 8601; no zone unless the file
    /// has one).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_start_time: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub log_start_time_absent_because: Option<String>,
}

/// One file the report wrote.
#[derive(Debug, Clone, Serialize)]
pub struct FileEntry {
    pub path: String,
    pub sha256: String,
    pub size_bytes: u64,
}

/// The campaign's identification keys.
#[derive(Debug, Clone, Serialize)]
pub struct CampaignInfo {
    pub name: String,
    pub title: String,
    pub synthetic: bool,
    pub machine_serial: Option<String>,
    pub operator: Option<String>,
    pub site: Option<String>,
}

/// The whole `manifest.json`.
#[derive(Debug, Clone, Serialize)]
pub struct Manifest {
    pub format: &'static str,
    pub schema: u32,
    pub tool: String,
    pub tool_version: &'static str,
    #[serde(flatten)]
    pub date: RunDate,
    pub campaign: CampaignInfo,
    pub inputs: Vec<InputEntry>,
    /// Every folder and file of the report except this manifest.
    pub folders: Vec<String>,
    pub files: Vec<FileEntry>,
}

/// A file copied into `inputs/` (see [`copy_inputs`]).
#[derive(Debug, Clone)]
pub struct Copied {
    /// The original (absolute), or None for the bundled machine.
    pub from: Option<PathBuf>,
    /// Relative to the report folder.
    pub to: String,
}

/// The name of the copy of the bundled reference machine.
const BUNDLED_MACHINE: &str = "reference-16t.toml";

/// Copies the campaign file, the machine file (the bundled one when none is given)
/// and the campaign's calibration into `dir/inputs/`; the campaign's copy first.
/// A fitted calibration and the corrected machine are in the folder already.
pub fn copy_inputs(
    c: &Campaign,
    machine_override: Option<&Path>,
    dir: &Path,
) -> anyhow::Result<Vec<Copied>> {
    let mut sources: Vec<Option<PathBuf>> = vec![Some(c.file.clone())];
    match (machine_override, &c.machine) {
        (Some(m), _) => sources.push(Some(m.to_path_buf())),
        (None, Some(m)) => sources.push(Some(m.path.clone())),
        (None, None) => sources.push(None),
    }
    if let Some(cal) = &c.calibration {
        sources.push(Some(cal.path.clone()));
    }
    let mut out: Vec<Copied> = Vec::new();
    for from in sources {
        let (name, bytes) = match &from {
            Some(p) => {
                let name = p
                    .file_name()
                    .map(|n| n.to_string_lossy().into_owned())
                    .unwrap_or_else(|| "input".into());
                (
                    name,
                    crate::input::read(p, "a campaign input", crate::input::MAX_TEXT_BYTES)?,
                )
            }
            None => (
                BUNDLED_MACHINE.to_string(),
                crate::machine::REFERENCE_TOML.as_bytes().to_vec(),
            ),
        };
        let mut to = format!("{INPUTS_DIR}/{name}");
        let mut i = 2;
        while out.iter().any(|c| c.to == to) {
            to = format!("{INPUTS_DIR}/{i}-{name}");
            i += 1;
        }
        crate::output::write_atomic(&dir.join(&to), &bytes)?;
        out.push(Copied { from, to });
    }
    Ok(out)
}

/// The role of an input the campaign does not name, from its name.
fn role_of_unnamed(p: &Path) -> &'static str {
    let name = p
        .file_name()
        .map(|n| n.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    if name.ends_with(".map.toml") || name == "channels.toml" {
        "channel map"
    } else if is_log(p) {
        "log"
    } else {
        "file read by a step"
    }
}

fn is_log(p: &Path) -> bool {
    let ext = p
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    matches!(
        ext.as_str(),
        "xlsx" | "xlsm" | "xls" | "ods" | "csv" | "tsv" | "txt" | "lvm" | "tdms"
    )
}

/// A log's start time, or why there is none.
fn start_time(p: &Path) -> (Option<String>, Option<String>) {
    match crate::log::read(p, &crate::log::ReadOptions::default()) {
        Ok(log) => match log.start_time {
            Some(t) => (Some(t), None),
            None => (
                None,
                Some(format!(
                    "the {} file gives no start time (no header date, no date-time column)",
                    format!("{:?}", log.format).to_lowercase()
                )),
            ),
        },
        Err(e) => (None, Some(format!("could not read it: {e}"))),
    }
}

/// The manifest's entry of every input read (`read`, absolute paths, the run's
/// order), `dir` the report folder being built.
fn inputs(c: &Campaign, read: &[PathBuf], copies: &[Copied], dir: &Path) -> Vec<InputEntry> {
    let canon = |p: &Path| p.canonicalize().unwrap_or_else(|_| p.to_path_buf());
    let named: Vec<(PathBuf, &str, String)> = c
        .named_inputs()
        .into_iter()
        .map(|(role, i)| (canon(&i.path), role, i.written))
        .collect();
    let mut out = Vec::new();
    let mut seen: Vec<PathBuf> = Vec::new();
    for p in read {
        let cp = canon(p);
        if cp.starts_with(canon(dir)) || seen.contains(&cp) {
            continue;
        }
        seen.push(cp.clone());
        let named_as = named.iter().find(|(n, _, _)| *n == cp);
        let role = named_as.map_or_else(|| role_of_unnamed(p), |n| n.1);
        let (sha256, size_bytes) = match (sha256_file(p), std::fs::metadata(p)) {
            (Ok(h), Ok(m)) => (h, m.len()),
            _ => continue,
        };
        let (log_start_time, absent) = if role == "log" || role == "calibration session" {
            start_time(p)
        } else {
            (None, None)
        };
        out.push(InputEntry {
            role: role.to_string(),
            path: slash(&relative_to(p, dir)),
            written: named_as.map(|n| n.2.clone()),
            sha256,
            size_bytes,
            copy: copies
                .iter()
                .find(|k| k.from.as_deref().map(canon) == Some(cp.clone()))
                .map(|k| k.to.clone()),
            log_start_time,
            log_start_time_absent_because: absent,
        });
    }
    if let Some(k) = copies.iter().find(|k| k.from.is_none()) {
        let bytes = crate::machine::REFERENCE_TOML.as_bytes();
        out.push(InputEntry {
            role: "machine".into(),
            path: crate::machine::REFERENCE_PATH.into(),
            written: None,
            sha256: crate::calibrate::file::sha256_hex(bytes),
            size_bytes: bytes.len() as u64,
            copy: Some(k.to.clone()),
            log_start_time: None,
            log_start_time_absent_because: None,
        });
    }
    out
}

/// Writes `dir/manifest.json`, last: every file under `dir` is hashed.
pub fn write(
    c: &Campaign,
    date: RunDate,
    copies: &[Copied],
    dir: &Path,
) -> anyhow::Result<Manifest> {
    let read = crate::input::recorded();
    let inputs = inputs(c, &read, copies, dir);
    let mut folders = Vec::new();
    let mut files = Vec::new();
    for (rel, is_dir) in walk(dir) {
        if is_dir {
            folders.push(rel);
        } else if rel != MANIFEST {
            let p = dir.join(&rel);
            let sha256 =
                sha256_file(&p).with_context(|| format!("cannot read '{}'", p.display()))?;
            let size_bytes = std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0);
            files.push(FileEntry {
                path: rel,
                sha256,
                size_bytes,
            });
        }
    }
    let m = Manifest {
        format: FORMAT,
        schema: 1,
        tool: "loadercal".into(),
        tool_version: env!("CARGO_PKG_VERSION"),
        date,
        campaign: CampaignInfo {
            name: c.name.clone(),
            title: c.title.clone(),
            synthetic: c.synthetic,
            machine_serial: c.raw.machine_serial.clone(),
            operator: c.raw.operator.clone(),
            site: c.raw.site.clone(),
        },
        inputs,
        folders,
        files,
    };
    crate::output::write_atomic(&dir.join(MANIFEST), crate::output::to_json(&m).as_bytes())?;
    Ok(m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn utc_dates_match_known_instants() {
        // 0 s is the epoch; 951782400 s is 2000-02-29 (a leap day in a century
        // leap year); 1700000000 s is 2023-11-14T22:13:20Z (a widely quoted instant).
        assert_eq!(utc(0), "1970-01-01T00:00:00Z");
        assert_eq!(utc(951_782_400), "2000-02-29T00:00:00Z");
        assert_eq!(utc(1_700_000_000), "2023-11-14T22:13:20Z");
    }
}
