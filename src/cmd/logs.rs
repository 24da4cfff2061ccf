//! Several logs for one command (`validate`, `payload`): the arguments as typed,
//! each a path or a glob (`*` and `?` in the file name, for shells that do not expand
//! them) -> the logs, each once; the output folder of each; a progress bar over them
//! (on a terminal only).

use std::path::{Path, PathBuf};

use anyhow::bail;

use crate::console::{progress, spinner};
use crate::fleet::manifest::glob_match;

/// The logs the arguments name: a path as typed (a missing one is kept, for the
/// reader's error naming it), a glob in the file name as the files of its folder
/// that match (sorted; hidden files and folders left out). A glob that matches
/// nothing, or one file named twice, is an error.
pub fn expand(args: &[PathBuf]) -> anyhow::Result<Vec<PathBuf>> {
    let mut logs = Vec::new();
    for a in args {
        let name = a
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        if a.exists() || !name.contains(['*', '?']) {
            logs.push(a.clone());
            continue;
        }
        let dir = a.parent().unwrap_or(Path::new(""));
        let listed = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        let mut found: Vec<PathBuf> = std::fs::read_dir(listed)
            .map(|rd| {
                rd.flatten()
                    .filter(|e| e.path().is_file())
                    .map(|e| e.file_name().to_string_lossy().into_owned())
                    .filter(|n| !n.starts_with('.') && glob_match(&name, n))
                    .map(|n| dir.join(n))
                    .collect()
            })
            .unwrap_or_default();
        if found.is_empty() {
            bail!("{}: no file matches this pattern", a.display());
        }
        found.sort();
        logs.extend(found);
    }
    crate::input::distinct(&logs, "log")?;
    Ok(logs)
}

/// The log's file stem ("log" for none).
pub fn stem(log: &Path) -> String {
    log.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "log".into())
}

/// The path's file name as text ("" for none).
pub fn file_name(p: &Path) -> String {
    p.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default()
}

/// The output folder of each log: with one log, `--out` itself (default
/// `default(log)`); with several, `--out/<log stem>/` (default `default(log)`,
/// itself per stem). Two logs with one stem would share a folder: an error naming both.
pub fn out_dirs(
    logs: &[PathBuf],
    out: Option<&Path>,
    default: fn(&Path) -> PathBuf,
) -> anyhow::Result<Vec<PathBuf>> {
    if let [log] = logs {
        return Ok(vec![out.map_or_else(|| default(log), Path::to_path_buf)]);
    }
    for (i, a) in logs.iter().enumerate() {
        if let Some(b) = logs[..i].iter().find(|b| stem(b) == stem(a)) {
            bail!(
                "{} and {}: two logs with the stem `{}` would write into one folder; give them different names or run them apart",
                b.display(),
                a.display(),
                stem(a)
            );
        }
    }
    Ok(logs
        .iter()
        .map(|l| out.map_or_else(|| default(l), |o| o.join(stem(l))))
        .collect())
}

/// Runs `one` on each log with its output folder, in the order of the logs, under a
/// progress bar named `prefix` (or, for one log, a spinner: [`spinner`]); the
/// results, or the first error.
pub fn each<T>(
    logs: &[PathBuf],
    outs: &[PathBuf],
    (prefix, quiet): (&'static str, bool),
    mut one: impl FnMut(&Path, &Path) -> anyhow::Result<T>,
) -> anyhow::Result<Vec<T>> {
    let bar = progress(logs.len(), quiet);
    bar.set_prefix(prefix);
    let mut done = Vec::with_capacity(logs.len());
    for (log, out) in logs.iter().zip(outs) {
        bar.set_message(log.display().to_string());
        let what = format!("{prefix}: {}", log.display());
        let spin = spinner(what, quiet || logs.len() > 1);
        let d = one(log, out);
        spin.finish_and_clear();
        done.push(d?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    Ok(done)
}

/// What a several-logs command prints: one log's text or JSON as it is; several
/// logs' texts separated by a rule, or their JSON as `{"logs": [...]}`.
pub fn stdout_of(format: crate::output::Format, done: &[(&str, &serde_json::Value)]) -> String {
    use crate::output::{Format, to_json};
    match (format, done) {
        (Format::Text, [(text, _)]) => text.to_string(),
        (Format::Json, [(_, json)]) => to_json(json),
        (Format::Text, many) => many
            .iter()
            .map(|(text, _)| *text)
            .collect::<Vec<_>>()
            .join(&format!("\n{}\n\n", "-".repeat(72))),
        (Format::Json, many) => to_json(&serde_json::json!({
            "logs": many.iter().map(|(_, json)| json).collect::<Vec<_>>(),
        })),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_glob_in_the_file_name_lists_the_matching_files_sorted_and_nothing_is_an_error() {
        let d = tempfile::tempdir().unwrap();
        for n in [
            "b-synthetic.csv",
            "a-synthetic.csv",
            "c.lvm",
            ".hidden-synthetic.csv",
        ] {
            std::fs::write(d.path().join(n), "t\n").unwrap();
        }
        std::fs::create_dir(d.path().join("dir-synthetic.csv")).unwrap();
        let got = expand(&[d.path().join("*-synthetic.csv"), d.path().join("c.lvm")]).unwrap();
        let names: Vec<String> = got
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into_owned())
            .collect();
        // Sorted, hidden files and folders left out, the plain path kept as typed.
        assert_eq!(names, ["a-synthetic.csv", "b-synthetic.csv", "c.lvm"]);
        let e = expand(&[d.path().join("*.tdms")]).unwrap_err().to_string();
        assert!(e.contains("*.tdms: no file matches"), "{e}");
        // The same file through a glob and by name: listed twice.
        let e = expand(&[d.path().join("a-*.csv"), d.path().join("a-synthetic.csv")])
            .unwrap_err()
            .to_string();
        assert!(e.contains("listed twice"), "{e}");
    }

    #[test]
    fn several_logs_get_a_folder_each_and_one_stem_twice_is_refused() {
        let def = |l: &Path| PathBuf::from("reports/x").join(stem(l));
        let one = out_dirs(&[PathBuf::from("a/l.csv")], Some(Path::new("o")), def).unwrap();
        assert_eq!(one, [PathBuf::from("o")]);
        let two = [PathBuf::from("a/l.csv"), PathBuf::from("a/m.xlsx")];
        let dirs = out_dirs(&two, Some(Path::new("o")), def).unwrap();
        assert_eq!(dirs, [PathBuf::from("o/l"), PathBuf::from("o/m")]);
        let dirs = out_dirs(&two, None, def).unwrap();
        assert_eq!(
            dirs,
            [PathBuf::from("reports/x/l"), PathBuf::from("reports/x/m")]
        );
        let same = [PathBuf::from("a/l.csv"), PathBuf::from("b/l.xlsx")];
        let e = out_dirs(&same, None, def).unwrap_err().to_string();
        assert!(e.contains("two logs with the stem `l`"), "{e}");
    }
}
