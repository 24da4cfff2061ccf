//! Writing results: atomic file writes (an exclusive temporary file with an
//! unpredictable name, then a rename), refusing to write onto an input of the run
//! (see [`crate::input`]) or to overwrite what must not be overwritten, and the
//! text/json output switch. Every file a command writes goes through
//! [`write_atomic`], [`write_new`] or [`write_toml`].

use std::io::Write;
use std::path::Path;

use anyhow::{Context, bail};

/// The result format of a command.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, clap::ValueEnum)]
pub enum Format {
    /// A readable table with units.
    #[default]
    Text,
    /// JSON on stdout, SI units with angles in degrees.
    Json,
}

/// The end of every temporary file's name (`.<name>.~<pid>.<random>.loadercal-tmp`).
const TMP_SUFFIX: &str = ".loadercal-tmp";

/// Writes `bytes` to `path` atomically: an exclusively created temporary file with
/// an unpredictable name in the same folder, then a rename over `path` (a symlink
/// at `path` is replaced, never followed), so a reader never sees half a file and
/// a kill leaves no half file under the final name. Creates the parent folders.
/// Refuses a `path` that is an input of this run ([`crate::input`]), after
/// symlinks and hard links, whatever `--force` says. Temporary files left by a
/// killed earlier run in that folder are removed.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// [`write_atomic`] of what `fill` writes (a long text streamed out as it is made,
/// in bounded memory). An error of `fill` leaves no file and no temporary file.
pub fn write_atomic_with(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> anyhow::Result<()> {
    refuse_input(path)?;
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir).with_context(|| {
        format!(
            "cannot write '{}': cannot create its folder '{}'",
            path.display(),
            dir.display()
        )
    })?;
    clean_stale(dir);
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let mut builder = tempfile::Builder::new();
    let prefix = format!(".{name}.~{}.", std::process::id());
    builder.prefix(&prefix).suffix(TMP_SUFFIX);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        builder.permissions(std::fs::Permissions::from_mode(0o644));
    }
    let result = (|| {
        // tempfile's error names the temporary file; the OS error alone is enough
        // (the context names the output).
        let mut tmp = builder.tempfile_in(dir).map_err(|e| {
            e.raw_os_error()
                .map_or(e, std::io::Error::from_raw_os_error)
        })?;
        let for_sync = tmp.as_file().try_clone()?;
        std::thread::scope(|scope| {
            let mut ahead = SyncAhead {
                file: tmp.as_file_mut(),
                for_sync: &for_sync,
                scope,
                unsynced: 0,
                syncing: None,
            };
            let filled = {
                let mut w = std::io::BufWriter::with_capacity(1 << 16, &mut ahead);
                fill(&mut w).and_then(|()| w.flush())
            };
            filled.and(ahead.finish())
        })?;
        tmp.as_file().sync_all()?;
        tmp.persist(path).map_err(|e| e.error)?;
        Ok::<(), std::io::Error>(())
    })();
    result.with_context(|| format!("failed to write '{}'", path.display()))?;
    crate::input::record_written(path);
    Ok(())
}

/// Written bytes after which [`SyncAhead`] starts a data sync in the background.
const SYNC_AHEAD_BYTES: u64 = 32 << 20;

/// The temporary file's writer: every [`SYNC_AHEAD_BYTES`] written it has the bytes
/// so far synced to disk on another thread (unless a sync still runs), so the
/// closing sync waits only for the last part. A long log's payload.csv (193 MB)
/// waited about 0.4 s in its closing sync with the cores idle.
struct SyncAhead<'scope, 'env> {
    file: &'env mut std::fs::File,
    /// A second handle of the file, for the syncing thread.
    for_sync: &'env std::fs::File,
    scope: &'scope std::thread::Scope<'scope, 'env>,
    unsynced: u64,
    syncing: Option<std::thread::ScopedJoinHandle<'scope, std::io::Result<()>>>,
}

impl SyncAhead<'_, '_> {
    /// Waits for the background sync; its error (a failed sync is reported once,
    /// so it must not be lost) is the writer's.
    fn finish(&mut self) -> std::io::Result<()> {
        match self.syncing.take() {
            Some(h) => h
                .join()
                .unwrap_or_else(|_| Err(std::io::Error::other("the sync thread panicked"))),
            None => Ok(()),
        }
    }
}

impl Write for SyncAhead<'_, '_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.file.write(buf)?;
        self.unsynced += n as u64;
        if self.unsynced >= SYNC_AHEAD_BYTES
            && self.syncing.as_ref().is_none_or(|h| h.is_finished())
        {
            self.finish()?;
            let f = self.for_sync;
            self.syncing = Some(self.scope.spawn(move || f.sync_data()));
            self.unsynced = 0;
        }
        Ok(n)
    }

    fn flush(&mut self) -> std::io::Result<()> {
        self.file.flush()
    }
}

/// Like [`write_atomic`], but refuses to replace an existing file (or symlink)
/// unless `force`.
pub fn write_new(path: &Path, bytes: &[u8], force: bool) -> anyhow::Result<()> {
    refuse_input(path)?;
    if std::fs::symlink_metadata(path).is_ok() && !force {
        bail!(
            "{} exists already; pass --force to overwrite it",
            path.display()
        );
    }
    write_atomic(path, bytes)
}

/// Writes a TOML output (a calibration, a corrected machine): its name must end in
/// `.toml`; an existing file is replaced only with `force`.
pub fn write_toml(path: &Path, text: &str, force: bool) -> anyhow::Result<()> {
    check_toml_name(path)?;
    write_new(path, text.as_bytes(), force)
}

/// Refuses a TOML output not named `.toml` (`--out log.xlsx` would bury a log).
pub fn check_toml_name(path: &Path) -> anyhow::Result<()> {
    let ext = path.extension().map(|e| e.to_ascii_lowercase());
    if ext.as_deref() != Some(std::ffi::OsStr::new("toml")) {
        bail!(
            "{}: this output is TOML, so its name must end in .toml",
            path.display()
        );
    }
    Ok(())
}

/// Refuses `path` if it resolves (after symlinks; same device and inode) to a file
/// this run read. Call it early to fail before the work; the writers call it too.
pub fn refuse_input(path: &Path) -> anyhow::Result<()> {
    if let Some(input) = crate::input::input_at(path) {
        if input == path {
            bail!(
                "{}: refusing to write onto an input of this command (--force does not change that)",
                path.display()
            );
        }
        bail!(
            "{}: refusing to write onto an input of this command, '{}' (the same file; --force does not change that)",
            path.display(),
            input.display()
        );
    }
    Ok(())
}

/// Refuses an existing `path` without `force`, before the work that would write it.
pub fn check_new(path: &Path, force: bool) -> anyhow::Result<()> {
    if path.exists() && !force {
        anyhow::bail!(
            "{} exists already; pass --force to overwrite it",
            path.display()
        );
    }
    Ok(())
}

/// Refuses an output folder `dir` that is a file.
pub fn check_folder(dir: &Path) -> anyhow::Result<()> {
    if dir.is_file() {
        anyhow::bail!(
            "{}: expected a folder for --out, found a file",
            dir.display()
        );
    }
    Ok(())
}

/// Refuses an output folder `dir` that is a file or, without `force`, one that is
/// not empty.
pub fn check_empty_folder(dir: &Path, force: bool) -> anyhow::Result<()> {
    check_folder(dir)?;
    if !force && dir.is_dir() {
        let non_empty = std::fs::read_dir(dir)
            .map_err(|e| anyhow::anyhow!("{}: cannot read the folder: {e}", dir.display()))?
            .next()
            .is_some();
        if non_empty {
            anyhow::bail!(
                "{} is not empty; pass --force to write into it",
                dir.display()
            );
        }
    }
    Ok(())
}

/// Whether a file name is one of our temporary files.
pub fn is_temporary(name: &str) -> bool {
    name.starts_with('.') && name.ends_with(TMP_SUFFIX)
}

/// Removes the temporary files in `dir` whose writer is gone (a killed run): the
/// pid in the name is not a live process. Once per folder and run.
fn clean_stale(dir: &Path) {
    static CLEANED: std::sync::Mutex<Vec<std::path::PathBuf>> = std::sync::Mutex::new(Vec::new());
    let mut cleaned = CLEANED.lock().unwrap_or_else(|p| p.into_inner());
    if cleaned.iter().any(|d| d == dir) {
        return;
    }
    cleaned.push(dir.to_path_buf());
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().into_owned();
        if is_temporary(&name) && writer_gone(&name) {
            let _ = std::fs::remove_file(entry.path());
        }
    }
}

/// Whether the process named in a temporary file's name has ended (Linux: no
/// /proc/<pid>; elsewhere the file is left alone).
pub(crate) fn writer_gone(name: &str) -> bool {
    let pid = name
        .split(".~")
        .nth(1)
        .and_then(|rest| rest.split('.').next())
        .and_then(|p| p.parse::<u32>().ok());
    let Some(pid) = pid else {
        return false;
    };
    let proc = Path::new("/proc");
    proc.join("self").exists() && pid != std::process::id() && !proc.join(pid.to_string()).exists()
}

/// Serialises `value` as pretty JSON with a final newline.
pub fn to_json<T: serde::Serialize>(value: &T) -> String {
    let mut s = serde_json::to_string_pretty(value).expect("results serialise");
    s.push('\n');
    s
}

/// Prints to stdout (results only; messages go to stderr).
pub fn print_stdout(text: &str) -> anyhow::Result<()> {
    crate::console::stdout(text)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_streamed_file_synced_ahead_is_the_bytes_written() {
        // Over two SYNC_AHEAD_BYTES, written in odd pieces: background syncs start,
        // and the file is every byte in order, with no temporary file left.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("long.csv");
        let piece: Vec<u8> = (0..99_991u32).map(|i| (i % 253) as u8).collect();
        let pieces = (2 * SYNC_AHEAD_BYTES as usize) / piece.len() + 3;
        write_atomic_with(&path, |w| (0..pieces).try_for_each(|_| w.write_all(&piece))).unwrap();
        let got = std::fs::read(&path).unwrap();
        assert_eq!(got.len(), pieces * piece.len());
        assert!(got.chunks(piece.len()).all(|c| c == &piece[..]));
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        // A fill that fails after a sync started leaves no file and no temporary file.
        let bad = dir.path().join("bad.csv");
        let err = write_atomic_with(&bad, |w| {
            w.write_all(&vec![b'x'; SYNC_AHEAD_BYTES as usize + 1])?;
            Err(std::io::Error::other("the text could not be made"))
        })
        .unwrap_err();
        assert!(
            format!("{err:#}").contains("the text could not be made"),
            "{err:#}"
        );
        assert!(!bad.exists());
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn write_new_refuses_an_existing_file_without_force() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("cal.toml");
        write_new(&p, b"one", false).unwrap();
        let err = write_new(&p, b"two", false).unwrap_err().to_string();
        assert!(err.contains("--force"), "{err}");
        assert_eq!(std::fs::read(&p).unwrap(), b"one");
        write_new(&p, b"two", true).unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
    }

    #[test]
    fn a_symlink_at_the_target_is_replaced_not_followed() {
        let dir = tempfile::tempdir().unwrap();
        let victim = dir.path().join("victim.txt");
        std::fs::write(&victim, "precious").unwrap();
        let out = dir.path().join("out.csv");
        std::os::unix::fs::symlink(&victim, &out).unwrap();
        write_atomic(&out, b"a,b\n").unwrap();
        assert_eq!(std::fs::read(&victim).unwrap(), b"precious");
        assert!(!std::fs::symlink_metadata(&out).unwrap().is_symlink());
        assert_eq!(std::fs::read(&out).unwrap(), b"a,b\n");
        let left: Vec<_> = std::fs::read_dir(dir.path())
            .unwrap()
            .flatten()
            .filter(|e| is_temporary(&e.file_name().to_string_lossy()))
            .collect();
        assert!(left.is_empty(), "{left:?}");
    }

    #[test]
    fn an_input_is_never_an_output_even_through_a_symlink() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.toml");
        std::fs::write(&input, "x = 1").unwrap();
        crate::input::read_text(&input, "the file").unwrap();
        let link = dir.path().join("link.toml");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        for p in [&input, &link] {
            let err = write_toml(p, "y = 2", true).unwrap_err().to_string();
            assert!(err.contains("refusing to write onto an input"), "{err}");
        }
        assert_eq!(std::fs::read(&input).unwrap(), b"x = 1");
        let err = write_toml(&dir.path().join("cal.xlsx"), "y", true)
            .unwrap_err()
            .to_string();
        assert!(err.contains("must end in .toml"), "{err}");
    }

    #[test]
    fn a_new_file_on_a_removed_products_inode_is_still_an_input() {
        // A product written, then removed: its inode is free, and a new file often
        // gets it. Read as an input, that file is protected like any other (the
        // product is matched by inode and change time, not by inode alone).
        let dir = tempfile::tempdir().unwrap();
        let product = dir.path().join("product.csv");
        write_atomic(&product, b"a").unwrap();
        std::fs::remove_file(&product).unwrap();
        let input = dir.path().join("later.toml");
        std::fs::write(&input, "x = 1").unwrap();
        crate::input::read_text(&input, "the file").unwrap();
        let err = write_toml(&input, "y = 2", true).unwrap_err().to_string();
        assert!(err.contains("refusing to write onto an input"), "{err}");
    }

    #[test]
    fn stale_temporaries_of_a_dead_writer_are_removed() {
        let dir = tempfile::tempdir().unwrap();
        // pid 0 is never a live process's pid in /proc.
        let stale = dir.path().join(format!(".a.csv.~0.xyz{TMP_SUFFIX}"));
        std::fs::write(&stale, "half").unwrap();
        write_atomic(&dir.path().join("b.csv"), b"b").unwrap();
        assert!(!stale.exists());
    }
}
