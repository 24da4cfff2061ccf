//! How `report` writes its folder so that it deletes nothing it did not write and a
//! kill at any moment leaves the old report or the new one whole:
//! - the new report is built in a temporary sibling of the output folder, created
//!   exclusively with an unpredictable name (`.<out>.~<pid>.<random>.loadercal-report`
//!   in the output's parent, so the relative paths to the inputs are the same);
//! - an existing output folder is replaced only when it is an earlier loadercal
//!   report: it holds a `manifest.json` ([`super::manifest`]) and nothing else than
//!   the files and folders that manifest lists, with the hashes it gives. Anything
//!   else (a user's notes, an edited page) and the run is refused before any step;
//! - the swap is one atomic exchange of the two folders (Linux `renameat2`
//!   `RENAME_EXCHANGE`; elsewhere two renames); the old report, now under the
//!   temporary name `.<out>.~<pid>.<random>.loadercal-old`, is then removed file by
//!   file from its manifest (the manifest last);
//! - temporary siblings left by a killed run (their pid no longer lives) are removed
//!   on the next run: a half-built one entirely (it is ours by its exclusive name), an
//!   old one from its manifest.
//! - Outside Linux the swap is two renames (old report aside, new one in), not
//!   atomic: a kill between them leaves no `out`, the old report whole under its
//!   `.loadercal-old` name and the new one under its `.loadercal-report` name. The
//!   next run then first renames the old report back to `out` (so the user always
//!   finds one whole report after the next start), then proceeds as usual. On Linux
//!   `out` is never absent during a swap.
//!
//! No physics here; paths only.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};
use serde::Deserialize;

use super::manifest::{MANIFEST, sha256_file};

/// The end of the name of a report being built.
const BUILDING: &str = ".loadercal-report";
/// The end of the name of a replaced report being removed.
const OLD: &str = ".loadercal-old";

/// What an earlier report's manifest says it wrote (the rest of the manifest is
/// not needed here).
#[derive(Debug, Deserialize)]
struct Listed {
    format: String,
    #[serde(default)]
    folders: Vec<String>,
    files: Vec<ListedFile>,
    /// Read from the report.json of a report written before manifests (no hashes).
    #[serde(skip)]
    legacy: bool,
}

#[derive(Debug, Deserialize)]
struct ListedFile {
    path: String,
    sha256: String,
}

/// The format marker of a report manifest.
pub const FORMAT: &str = "loadercal-report-manifest";

/// A report under construction: a temporary sibling of `out`, removed when dropped
/// unless [`Staging::commit`] swapped it in.
pub struct Staging {
    out: PathBuf,
    dir: Option<tempfile::TempDir>,
}

/// The output folder's parent and name (`out` is absolute).
fn split(out: &Path) -> anyhow::Result<(PathBuf, String)> {
    let (Some(parent), Some(name)) = (out.parent(), out.file_name()) else {
        bail!(
            "{}: cannot be a report folder (no parent folder or no name)",
            out.display()
        );
    };
    Ok((parent.to_path_buf(), name.to_string_lossy().into_owned()))
}

impl Staging {
    /// Checks that `out` is absent, empty or an earlier report, removes the stale
    /// siblings of killed runs, and creates the temporary sibling. `out` is absolute.
    pub fn begin(out: &Path) -> anyhow::Result<Staging> {
        let (parent, name) = split(out)?;
        replaceable(out)?;
        std::fs::create_dir_all(&parent)
            .with_context(|| format!("cannot create the folder '{}'", parent.display()))?;
        // Only the two-rename swap leaves `out` absent with a whole old report aside.
        let restore = !cfg!(target_os = "linux") && std::fs::symlink_metadata(out).is_err();
        clean_stale(&parent, &name, restore);
        let dir = tempfile::Builder::new()
            .prefix(&format!(".{name}.~{}.", std::process::id()))
            .suffix(BUILDING)
            .tempdir_in(&parent)
            .with_context(|| {
                format!(
                    "cannot create a temporary folder in '{}' for the report",
                    parent.display()
                )
            })?;
        Ok(Staging {
            out: out.to_path_buf(),
            dir: Some(dir),
        })
    }

    /// The folder the new report is built in.
    pub fn path(&self) -> &Path {
        self.dir.as_ref().expect("not committed yet").path()
    }

    /// Swaps the new report in for `out` (checked again: it must still be absent,
    /// empty or an earlier report), then removes the old one.
    pub fn commit(mut self) -> anyhow::Result<()> {
        let (_, name) = split(&self.out)?;
        let old = replaceable(&self.out)?;
        let tmp = self.dir.take().expect("not committed yet").keep();
        let result = swap(&tmp, &self.out, &name, old.is_some());
        match result {
            Ok(Some(aside)) => {
                remove_old(&aside, old);
                Ok(())
            }
            Ok(None) => Ok(()),
            Err(e) => {
                let _ = std::fs::remove_dir_all(&tmp);
                Err(e)
            }
        }
    }
}

/// Puts `tmp` at `out`; when `out` is an earlier report, returns where it went.
fn swap(tmp: &Path, out: &Path, name: &str, earlier: bool) -> anyhow::Result<Option<PathBuf>> {
    let fail = |e: std::io::Error| {
        anyhow::anyhow!("cannot move the new report into '{}': {e}", out.display())
    };
    if !earlier {
        // Absent, or an empty folder (a rename replaces an empty folder).
        std::fs::rename(tmp, out).map_err(fail)?;
        return Ok(None);
    }
    // Exchange atomically: `out` is the old report or the new one at every moment;
    // the old one is then under the temporary name (a kill before it is removed
    // leaves it to the next run's cleaning).
    if exchange(tmp, out).map_err(fail)? {
        return Ok(Some(tmp.to_path_buf()));
    }
    // No atomic exchange here: two renames (a kill in between leaves `out` absent
    // and both reports whole under their temporary names).
    let aside = tmp.with_file_name(
        tmp.file_name()
            .map(|n| n.to_string_lossy().trim_end_matches(BUILDING).to_string() + OLD)
            .unwrap_or_else(|| format!(".{name}{OLD}")),
    );
    std::fs::rename(out, &aside).map_err(fail)?;
    if let Err(e) = std::fs::rename(tmp, out) {
        let _ = std::fs::rename(&aside, out);
        return Err(fail(e));
    }
    Ok(Some(aside))
}

/// Exchanges two folders atomically; false when the system cannot.
#[cfg(target_os = "linux")]
fn exchange(a: &Path, b: &Path) -> std::io::Result<bool> {
    use rustix::fs::{CWD, RenameFlags, renameat_with};
    match renameat_with(CWD, a, CWD, b, RenameFlags::EXCHANGE) {
        Ok(()) => Ok(true),
        Err(rustix::io::Errno::INVAL) | Err(rustix::io::Errno::NOSYS) => Ok(false),
        Err(e) => Err(e.into()),
    }
}

#[cfg(not(target_os = "linux"))]
fn exchange(_: &Path, _: &Path) -> std::io::Result<bool> {
    Ok(false)
}

/// What `out` holds: None when absent or empty, the earlier report's listing when it
/// is one; an error naming the first thing the report did not write.
fn replaceable(out: &Path) -> anyhow::Result<Option<Listed>> {
    let o = out.display();
    let meta = match std::fs::symlink_metadata(out) {
        Ok(m) => m,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
        Err(e) => bail!("{o}: cannot read it: {e}"),
    };
    if meta.file_type().is_symlink() {
        bail!("{o} is a symlink; give the folder it points to as --out");
    }
    if !meta.is_dir() {
        bail!("{o} exists and is not a folder; pick another --out");
    }
    let mut entries = std::fs::read_dir(out)
        .with_context(|| format!("cannot read the folder '{o}'"))?
        .peekable();
    if entries.peek().is_none() {
        return Ok(None);
    }
    let manifest = out.join(MANIFEST);
    let listed: Option<Listed> = std::fs::symlink_metadata(&manifest)
        .ok()
        .filter(|m| m.is_file() && m.len() < crate::input::MAX_TEXT_BYTES)
        .and_then(|_| std::fs::read(&manifest).ok())
        .and_then(|b| serde_json::from_slice(&b).ok())
        .filter(|l: &Listed| l.format == FORMAT);
    let Some(listed) = listed.or_else(|| legacy(out)) else {
        bail!(
            "{o} is not empty and holds no report manifest.json (not a loadercal report folder); the report replaces only an earlier report: pick another --out"
        );
    };
    for (rel, is_dir) in walk(out) {
        let ok = if is_dir {
            listed.folders.contains(&rel)
        } else if rel == MANIFEST && !listed.legacy {
            true
        } else {
            listed
                .files
                .iter()
                .find(|f| f.path == rel)
                .is_some_and(|f| {
                    listed.legacy || sha256_file(&out.join(&rel)).ok().as_ref() == Some(&f.sha256)
                })
        };
        if !ok {
            let what = if listed.files.iter().any(|f| f.path == rel) {
                "was changed since the report wrote it (its SHA-256 differs from manifest.json)"
            } else {
                "is not a file the earlier report wrote (not in its manifest.json)"
            };
            bail!(
                "{o}: {rel} {what}; the report deletes nothing it did not write: move it away or pick another --out"
            );
        }
    }
    Ok(Some(listed))
}

/// An earlier report written before manifests (loadercal before they existed): its
/// report.json lists the pages and each run's files and captured JSON, without
/// hashes; the calibration and corrected machine it wrote sit at the top.
fn legacy(out: &Path) -> Option<Listed> {
    let p = out.join("report.json");
    let meta = std::fs::symlink_metadata(&p).ok()?;
    if !meta.is_file() || meta.len() >= crate::input::MAX_TEXT_BYTES {
        return None;
    }
    let j: serde_json::Value = serde_json::from_slice(&std::fs::read(&p).ok()?).ok()?;
    j.get("totals")?.get("exit_status")?.as_u64()?;
    let mut files: Vec<String> = [
        "index.html",
        "report.json",
        super::run::CALIBRATION,
        super::run::CORRECTED,
    ]
    .map(String::from)
    .to_vec();
    for st in j.get("steps")?.as_array()? {
        files.extend(st.get("page").and_then(|p| p.as_str()).map(String::from));
        for r in st.get("runs")?.as_array()? {
            let listed = r.get("files").and_then(|f| f.as_array());
            files.extend(
                listed
                    .into_iter()
                    .flatten()
                    .filter_map(|f| f.as_str().map(String::from)),
            );
            files.extend(
                r.get("json_file")
                    .and_then(|f| f.as_str())
                    .map(String::from),
            );
        }
    }
    let mut folders: Vec<String> = Vec::new();
    for f in &files {
        let mut parts: Vec<&str> = f.split('/').collect();
        parts.pop();
        for i in 1..=parts.len() {
            let d = parts[..i].join("/");
            if !folders.contains(&d) {
                folders.push(d);
            }
        }
    }
    Some(Listed {
        format: FORMAT.into(),
        folders,
        files: files
            .into_iter()
            .map(|path| ListedFile {
                path,
                sha256: String::new(),
            })
            .collect(),
        legacy: true,
    })
}

/// Every entry under `dir` (relative, forward slashes; folders flagged), sorted;
/// symlinks and other non-regular files are listed as files (never followed).
pub fn walk(dir: &Path) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            let is_dir = e.file_type().is_ok_and(|t| t.is_dir());
            if let Ok(rel) = p.strip_prefix(dir) {
                out.push((super::run::slash(rel), is_dir));
            }
            if is_dir {
                stack.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Removes the temporary siblings of `name` in `parent` left by runs that are gone.
fn clean_stale(parent: &Path, name: &str, mut restore: bool) {
    let Ok(rd) = std::fs::read_dir(parent) else {
        return;
    };
    let prefix = format!(".{name}.~");
    for e in rd.flatten() {
        let n = e.file_name().to_string_lossy().into_owned();
        let Some(rest) = n.strip_prefix(&prefix) else {
            continue;
        };
        if !crate::output::writer_gone(&format!(".~{rest}")) {
            continue;
        }
        let p = e.path();
        let has_manifest = p.join(MANIFEST).is_file();
        if n.ends_with(BUILDING) && e.file_type().is_ok_and(|t| t.is_dir()) && !has_manifest {
            let _ = std::fs::remove_dir_all(&p);
        } else if restore && n.ends_with(OLD) && std::fs::rename(&p, parent.join(name)).is_ok() {
            // A two-rename swap killed between its renames: the old report goes back.
            restore = false;
        } else if n.ends_with(BUILDING) || n.ends_with(OLD) {
            remove_old(&p, None);
        }
    }
}

/// Removes a replaced report: the files `listed` (else its manifest) lists, the
/// manifest, then its folders when empty. Anything else stays, with a warning.
fn remove_old(dir: &Path, listed: Option<Listed>) {
    let listed: Option<Listed> = listed.or_else(|| {
        std::fs::read(dir.join(MANIFEST))
            .ok()
            .and_then(|b| serde_json::from_slice(&b).ok())
            .filter(|l: &Listed| l.format == FORMAT)
    });
    if let Some(l) = &listed {
        for f in &l.files {
            let _ = std::fs::remove_file(dir.join(&f.path));
        }
        let _ = std::fs::remove_file(dir.join(MANIFEST));
    }
    // Folders deepest first; only empty ones go.
    let mut dirs: Vec<String> = walk(dir)
        .into_iter()
        .filter(|(_, d)| *d)
        .map(|(p, _)| p)
        .collect();
    dirs.sort_by_key(|d| std::cmp::Reverse(d.matches('/').count()));
    for d in dirs {
        let _ = std::fs::remove_dir(dir.join(d));
    }
    if std::fs::remove_dir(dir).is_err() && dir.exists() {
        crate::console::warn(format!(
            "left {} in place: it holds files the replaced report did not write",
            dir.display()
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest(files: &[(&str, &[u8])], folders: &[&str]) -> String {
        let files: Vec<_> = files
            .iter()
            .map(|(p, b)| {
                serde_json::json!({"path": p, "sha256": crate::calibrate::file::sha256_hex(b)})
            })
            .collect();
        serde_json::json!({"format": FORMAT, "folders": folders, "files": files}).to_string()
    }

    #[test]
    fn only_an_earlier_report_with_nothing_foreign_is_replaceable() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("r");
        assert!(replaceable(&out).unwrap().is_none(), "absent");
        std::fs::create_dir(&out).unwrap();
        assert!(replaceable(&out).unwrap().is_none(), "empty");
        std::fs::create_dir(out.join("step")).unwrap();
        std::fs::write(out.join("step/a.png"), b"png").unwrap();
        std::fs::write(out.join("report.json"), b"{}").unwrap();
        let e = replaceable(&out).unwrap_err().to_string();
        assert!(e.contains("not a loadercal report folder"), "{e}");
        std::fs::write(
            out.join(MANIFEST),
            manifest(&[("step/a.png", b"png"), ("report.json", b"{}")], &["step"]),
        )
        .unwrap();
        assert!(replaceable(&out).unwrap().is_some());
        std::fs::write(out.join("step/notes.txt"), b"mine").unwrap();
        let e = replaceable(&out).unwrap_err().to_string();
        assert!(
            e.contains("step/notes.txt is not a file the earlier report wrote"),
            "{e}"
        );
        std::fs::remove_file(out.join("step/notes.txt")).unwrap();
        std::fs::write(out.join("report.json"), b"{\"edited\": 1}").unwrap();
        let e = replaceable(&out).unwrap_err().to_string();
        assert!(e.contains("report.json was changed"), "{e}");
    }

    #[test]
    fn a_report_from_before_manifests_is_replaceable_only_with_its_own_files() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("r");
        std::fs::create_dir_all(out.join("pile")).unwrap();
        let rep = serde_json::json!({
            "totals": {"exit_status": 0},
            "steps": [{"page": "pile.html", "runs": [{"files": ["pile/pile.png"], "json_file": null}]}]
        });
        std::fs::write(out.join("report.json"), rep.to_string()).unwrap();
        for f in ["index.html", "pile.html", "pile/pile.png"] {
            std::fs::write(out.join(f), b"x").unwrap();
        }
        assert!(replaceable(&out).unwrap().is_some_and(|l| l.legacy));
        std::fs::write(out.join("pile/notes.txt"), b"mine").unwrap();
        let e = replaceable(&out).unwrap_err().to_string();
        assert!(e.contains("pile/notes.txt is not a file"), "{e}");
        // The issue's case: `{}` is no report.json of ours.
        std::fs::write(out.join("report.json"), b"{}").unwrap();
        let e = replaceable(&out).unwrap_err().to_string();
        assert!(e.contains("not a loadercal report folder"), "{e}");
    }

    #[test]
    fn a_commit_swaps_in_the_new_report_and_removes_only_the_old_reports_files() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("r");
        std::fs::create_dir(&out).unwrap();
        std::fs::write(out.join("old.html"), b"old").unwrap();
        std::fs::write(out.join(MANIFEST), manifest(&[("old.html", b"old")], &[])).unwrap();
        let s = Staging::begin(&out).unwrap();
        std::fs::write(s.path().join("new.html"), b"new").unwrap();
        s.commit().unwrap();
        assert_eq!(std::fs::read(out.join("new.html")).unwrap(), b"new");
        assert!(!out.join("old.html").exists());
        let left: Vec<_> = std::fs::read_dir(t.path()).unwrap().flatten().collect();
        assert_eq!(left.len(), 1, "only the report: {left:?}");
    }

    #[test]
    fn stale_siblings_of_a_dead_run_are_removed_and_a_dropped_build_leaves_nothing() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("r");
        // pid 0 is never a live process's pid in /proc.
        let half = t.path().join(format!(".r.~0.abc{BUILDING}"));
        std::fs::create_dir_all(half.join("validate")).unwrap();
        std::fs::write(half.join("validate/x.png"), b"x").unwrap();
        let old = t.path().join(format!(".r.~0.def{OLD}"));
        std::fs::create_dir(&old).unwrap();
        std::fs::write(old.join("a.html"), b"a").unwrap();
        std::fs::write(old.join(MANIFEST), manifest(&[("a.html", b"a")], &[])).unwrap();
        let s = Staging::begin(&out).unwrap();
        assert!(!half.exists() && !old.exists());
        assert_eq!(
            out.exists(),
            !cfg!(target_os = "linux"),
            "restored elsewhere"
        );
        let tmp = s.path().to_path_buf();
        drop(s);
        assert!(!tmp.exists() && !out.exists());
    }

    /// A two-rename swap (outside Linux) killed between its renames leaves no
    /// `out` and the old report aside: the next start puts the old one back.
    #[test]
    fn an_old_report_left_aside_by_a_killed_two_rename_swap_comes_back() {
        let t = tempfile::tempdir().unwrap();
        let out = t.path().join("r");
        let old = t.path().join(format!(".r.~0.def{OLD}"));
        std::fs::create_dir(&old).unwrap();
        std::fs::write(old.join("a.html"), b"a").unwrap();
        std::fs::write(old.join(MANIFEST), manifest(&[("a.html", b"a")], &[])).unwrap();
        clean_stale(t.path(), "r", true);
        assert!(!old.exists());
        assert_eq!(std::fs::read(out.join("a.html")).unwrap(), b"a");
        assert!(
            replaceable(&out).unwrap().is_some(),
            "an earlier report again"
        );
    }
}
