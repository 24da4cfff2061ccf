//! Reading input files. Every file a run reads (logs, channel maps, calibrations,
//! machines, campaigns, tables, parameter files) goes through [`open`], [`read`] or
//! [`read_text`], which
//! - read only regular files: a FIFO, a device (`/dev/zero`) or a folder is refused
//!   before a byte is read, also through a symlink;
//! - bound the size ([`MAX_LOG_BYTES`], [`MAX_TEXT_BYTES`]), checked before
//!   allocating, with the limit and the size in the error;
//! - record the file (device and inode, after symlinks) as an input of this run, so
//!   that [`crate::output`] refuses to write onto it, with or without `--force`.
//!
//! Files this run wrote itself and reads back (a report's calibration step feeding
//! its validation step) are products, not inputs: they are not recorded.
//!
//! [`parse_toml`] turns a TOML error into one line naming the file, line and column.

use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use anyhow::bail;

/// The largest log file read (bytes): 2 GiB.
pub const MAX_LOG_BYTES: u64 = 2 << 30;
/// The largest text input read (TOML, CSV tables, trajectories): 64 MiB.
pub const MAX_TEXT_BYTES: u64 = 64 << 20;

/// A file's identity: device and inode (the canonical path where there are none).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) enum FileId {
    #[cfg(unix)]
    Inode(u64, u64),
    #[cfg_attr(unix, allow(dead_code))]
    Path(PathBuf),
}

impl FileId {
    /// The identity of the file `path` resolves to (after symlinks), if it exists.
    pub(crate) fn of(path: &Path) -> Option<FileId> {
        let meta = std::fs::metadata(path).ok()?;
        Some(FileId::from_meta(path, &meta))
    }

    #[cfg_attr(unix, allow(unused_variables))]
    fn from_meta(path: &Path, meta: &std::fs::Metadata) -> FileId {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt;
            FileId::Inode(meta.dev(), meta.ino())
        }
        #[cfg(not(unix))]
        {
            FileId::Path(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
        }
    }
}

struct Registry {
    /// Each input: its identity, the path as given, and that path made absolute
    /// when it was read (the working folder may change between steps).
    inputs: Vec<(FileId, PathBuf, PathBuf)>,
    /// Each file this run wrote: its identity and its change time then. A written
    /// file replaced or removed later frees its inode for a new file, which must
    /// not pass for the product (tests, where every temporary folder is removed,
    /// met that), so a product is matched by both.
    written: Vec<(FileId, Option<(i64, i64)>)>,
    /// Open handles on the inputs (the first [`HELD`]): while a file is open its
    /// inode cannot be reused by a new file, so an identity stays the input's.
    held: Vec<File>,
}

/// How many inputs are kept open (well under any descriptor limit).
const HELD: usize = 256;

static REGISTRY: Mutex<Registry> = Mutex::new(Registry {
    inputs: Vec::new(),
    written: Vec::new(),
    held: Vec::new(),
});

fn registry() -> std::sync::MutexGuard<'static, Registry> {
    REGISTRY.lock().unwrap_or_else(|p| p.into_inner())
}

/// The change time (seconds, nanoseconds) in `meta`, where the system gives one.
fn changed(meta: &std::fs::Metadata) -> Option<(i64, i64)> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        Some((meta.ctime(), meta.ctime_nsec()))
    }
    #[cfg(not(unix))]
    {
        let _ = meta;
        None
    }
}

fn record_input(meta: &std::fs::Metadata, path: &Path, file: Option<&File>) {
    let id = FileId::from_meta(path, meta);
    let stamp = (id.clone(), changed(meta));
    let mut r = registry();
    if !r.written.contains(&stamp) && !r.inputs.iter().any(|(i, _, _)| *i == id) {
        let abs = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
        r.inputs.push((id, path.to_path_buf(), abs));
        if r.held.len() < HELD
            && let Some(f) = file.and_then(|f| f.try_clone().ok())
        {
            r.held.push(f);
        }
    }
}

/// Records a file this run wrote (so reading it back does not make it an input).
pub(crate) fn record_written(path: &Path) {
    if let Ok(meta) = std::fs::symlink_metadata(path) {
        let id = FileId::from_meta(path, &meta);
        let mut r = registry();
        r.inputs.retain(|(i, _, _)| *i != id);
        r.written.push((id, changed(&meta)));
    }
}

/// The input of this run that `path` resolves to (after symlinks), if any.
pub fn input_at(path: &Path) -> Option<PathBuf> {
    let id = FileId::of(path)?;
    registry()
        .inputs
        .iter()
        .find(|(i, _, _)| *i == id)
        .map(|(_, p, _)| p.clone())
}

/// Every input this run has read so far, in the order first read, as absolute
/// paths (a report lists them in its manifest).
pub fn recorded() -> Vec<PathBuf> {
    registry()
        .inputs
        .iter()
        .map(|(_, _, abs)| abs.clone())
        .collect()
}

/// Records `path` as an input without reading it (a file another library opens).
pub fn register(path: &Path) {
    if let Ok(meta) = std::fs::metadata(path)
        && meta.is_file()
    {
        let file = File::open(path).ok();
        record_input(&meta, path, file.as_ref());
    }
}

/// Refuses a list of inputs (`what`: "log") naming one file twice (after symlinks
/// and hard links): a log listed twice would count its samples twice.
pub fn distinct(paths: &[PathBuf], what: &str) -> anyhow::Result<()> {
    let mut seen: Vec<(FileId, &PathBuf)> = Vec::new();
    for p in paths {
        if let Some(id) = FileId::of(p) {
            if let Some((_, first)) = seen.iter().find(|(i, _)| *i == id) {
                if first == &p {
                    bail!("{}: this {what} is listed twice", p.display());
                }
                bail!(
                    "{}: this {what} is the same file as '{}', listed before",
                    p.display(),
                    first.display()
                );
            }
            seen.push((id, p));
        }
    }
    Ok(())
}

/// Refuses an output `out` that is one of the files `inputs` (after symlinks),
/// before anything is read: "--out OUT is an input; choose another file".
pub fn refuse_output_onto(out: &Path, inputs: &[&Path]) -> anyhow::Result<()> {
    let canon = |p: &Path| std::fs::canonicalize(p).ok();
    if let Some(o) = canon(out) {
        for i in inputs {
            if canon(i).as_ref() == Some(&o) {
                bail!("--out {} is an input; choose another file", out.display());
            }
        }
    }
    Ok(())
}

/// Opens `path` (`what`: "the log", "the channel map", ... for messages) for
/// reading: a regular file of at most `limit` bytes, recorded as an input. Returns
/// the file and its size.
pub fn open(path: &Path, what: &str, limit: u64) -> anyhow::Result<(File, u64)> {
    let shown = path.display();
    let cannot = |e: std::io::Error| anyhow::anyhow!("cannot read {what} '{shown}': {e}");
    // Look before opening: opening a FIFO blocks until someone writes to it.
    regular(path, what, &std::fs::metadata(path).map_err(cannot)?)?;
    let file = File::open(path).map_err(cannot)?;
    let meta = file.metadata().map_err(cannot)?;
    regular(path, what, &meta)?;
    if meta.len() > limit {
        bail!(
            "{shown}: {what} is {} bytes, more than the limit of {limit} bytes",
            meta.len()
        );
    }
    record_input(&meta, path, Some(&file));
    Ok((file, meta.len()))
}

fn regular(path: &Path, what: &str, meta: &std::fs::Metadata) -> anyhow::Result<()> {
    if !meta.is_file() {
        let kind = kind_of(meta);
        bail!(
            "{}: {what} is {kind}, not a regular file; only regular files are read",
            path.display()
        );
    }
    Ok(())
}

fn kind_of(meta: &std::fs::Metadata) -> &'static str {
    if meta.is_dir() {
        return "a folder";
    }
    #[cfg(unix)]
    {
        use std::os::unix::fs::FileTypeExt;
        let t = meta.file_type();
        if t.is_fifo() {
            return "a FIFO (named pipe)";
        }
        if t.is_char_device() || t.is_block_device() {
            return "a device";
        }
        if t.is_socket() {
            return "a socket";
        }
    }
    "not a regular file"
}

/// Reads the whole of `path` (see [`open`]).
pub fn read(path: &Path, what: &str, limit: u64) -> anyhow::Result<Vec<u8>> {
    let (mut file, len) = open(path, what, limit)?;
    let cannot =
        |e: std::io::Error| anyhow::anyhow!("cannot read {what} '{}': {e}", path.display());
    // A large file: its stated length read in parallel pieces (the copy out of the
    // page cache and the page faults of the buffer are most of a log's read time);
    // a file that shrank meanwhile is read again from its start, one that grew has
    // its rest read below.
    let mut bytes = match usize::try_from(len) {
        Ok(n) if n >= PARALLEL_READ_BYTES => read_in_pieces(&file, n).unwrap_or_default(),
        _ => Vec::new(),
    };
    let have = bytes.len() as u64;
    if have == 0 {
        bytes.reserve_exact(len as usize);
    } else {
        use std::io::Seek;
        file.seek(std::io::SeekFrom::Start(have)).map_err(cannot)?;
    }
    // The file may grow while it is read: never past the limit.
    file.take(limit + 1 - have)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    if bytes.len() as u64 > limit {
        bail!(
            "{}: {what} grew past the limit of {limit} bytes while it was read",
            path.display()
        );
    }
    Ok(bytes)
}

/// Files from this size (bytes) are read in parallel pieces ([`read_in_pieces`]).
const PARALLEL_READ_BYTES: usize = 8 << 20;

/// The first `len` bytes of `file`, read in one piece per thread (positioned reads,
/// the file's own position untouched); `None` if the file has fewer bytes now or a
/// read fails (the caller then reads it in one pass, which reports the error).
#[cfg(unix)]
fn read_in_pieces(file: &File, len: usize) -> Option<Vec<u8>> {
    use rayon::prelude::*;
    use std::os::unix::fs::FileExt;
    let mut bytes = vec![0u8; len];
    let step = len.div_ceil(rayon::current_num_threads().max(1)).max(1);
    let ok = bytes
        .par_chunks_mut(step)
        .enumerate()
        .all(|(k, piece)| file.read_exact_at(piece, (k * step) as u64).is_ok());
    ok.then_some(bytes)
}

/// Without positioned reads: the caller reads the file in one pass.
#[cfg(not(unix))]
fn read_in_pieces(_: &File, _: usize) -> Option<Vec<u8>> {
    None
}

/// Reads a UTF-8 text input of at most [`MAX_TEXT_BYTES`] (a BOM is dropped); a
/// UTF-16 file gets a hint to save it as UTF-8.
pub fn read_text(path: &Path, what: &str) -> anyhow::Result<String> {
    let bytes = read(path, what, MAX_TEXT_BYTES)?;
    let shown = path.display();
    if bytes.starts_with(&[0xFF, 0xFE]) || bytes.starts_with(&[0xFE, 0xFF]) {
        bail!("{shown}: {what} is UTF-16 text; save it as UTF-8");
    }
    let body = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(&bytes);
    match std::str::from_utf8(body) {
        Ok(s) => Ok(s.to_string()),
        Err(e) => bail!(
            "{shown}: {what} is not UTF-8 text (byte {} is not valid UTF-8); save it as UTF-8",
            e.valid_up_to() + (bytes.len() - body.len())
        ),
    }
}

/// Parses TOML; an error is one line: `source: line L, column C: message`.
pub fn parse_toml<T: serde::de::DeserializeOwned>(text: &str, source: &str) -> anyhow::Result<T> {
    toml::from_str(text).map_err(|e| anyhow::anyhow!("{}", toml_error(text, source, &e)))
}

/// One line for a TOML error: the file (`source`, left out when empty), line and
/// column, and the parser's message.
pub fn toml_error(text: &str, source: &str, e: &toml::de::Error) -> String {
    let msg = one_line(e.message());
    match e.span() {
        Some(span) => {
            let start = span.start.min(text.len());
            let before = &text.as_bytes()[..start];
            let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
            let line_start = before
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |i| i + 1);
            let col = String::from_utf8_lossy(&before[line_start..])
                .chars()
                .count()
                + 1;
            format!("{source}{}line {line}, column {col}: {msg}", sep(source))
        }
        None => format!("{source}{}{msg}", sep(source)),
    }
}

fn sep(source: &str) -> &'static str {
    if source.is_empty() { "" } else { ": " }
}

/// A message on one line: newlines and control characters become spaces, runs of
/// spaces one space.
pub fn one_line(msg: &str) -> String {
    let mut out = String::with_capacity(msg.len());
    for c in msg.chars() {
        let c = if c.is_control() { ' ' } else { c };
        if c == ' ' && (out.is_empty() || out.ends_with(' ')) {
            continue;
        }
        out.push(c);
    }
    out.trim_end().to_string()
}

/// `text` quoted for a message: control characters escaped, and at most 80
/// characters between the quotes, escapes included (a longer text is cut to 77
/// and ends in `...`).
pub fn quote(text: &str) -> String {
    let mut inner = String::new();
    let mut n = 0;
    for c in text.chars() {
        let piece: String = if c.is_control() {
            c.escape_default().collect()
        } else {
            c.to_string()
        };
        n += piece.chars().count();
        if n > 80 {
            // Cut back to room for the `...`.
            while inner.chars().count() > 77 {
                inner.pop();
            }
            inner.push_str("...");
            break;
        }
        inner.push_str(&piece);
    }
    format!("\"{inner}\"")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_large_file_read_in_pieces_is_the_file() {
        // Over PARALLEL_READ_BYTES, and not a multiple of the piece size: every byte
        // in its place (bytes that differ from their neighbours and their offsets).
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("big.csv");
        let n = PARALLEL_READ_BYTES + 12_345;
        let want: Vec<u8> = (0..n).map(|i| (i % 251) as u8).collect();
        std::fs::write(&path, &want).unwrap();
        let got = read(&path, "the log", MAX_LOG_BYTES).unwrap();
        assert_eq!(got.len(), n);
        assert!(got == want, "the bytes read differ from the file's");
        // A limit under the size is refused before reading, as for a small file.
        let err = read(&path, "the log", n as u64 - 1)
            .unwrap_err()
            .to_string();
        assert!(err.contains("more than the limit"), "{err}");
    }

    #[test]
    fn a_fifo_and_a_device_are_refused_before_reading() {
        let err = read(Path::new("/dev/zero"), "the log", MAX_LOG_BYTES)
            .unwrap_err()
            .to_string();
        assert!(err.contains("a device"), "{err}");
        let dir = tempfile::tempdir().unwrap();
        let err = read(dir.path(), "the log", MAX_LOG_BYTES)
            .unwrap_err()
            .to_string();
        assert!(err.contains("a folder"), "{err}");
    }

    #[test]
    fn a_file_read_is_an_input_also_through_a_hard_link() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("log.csv");
        std::fs::write(&p, "a\n1\n").unwrap();
        let link = dir.path().join("other.csv");
        std::fs::hard_link(&p, &link).unwrap();
        assert_eq!(input_at(&link), None);
        read(&p, "the log", 100).unwrap();
        assert_eq!(input_at(&link), Some(p.clone()));
        let err = read(&p, "the log", 3).unwrap_err().to_string();
        assert!(
            err.contains("4 bytes, more than the limit of 3 bytes"),
            "{err}"
        );
    }

    #[test]
    fn toml_errors_are_one_line_with_line_and_column() {
        let text = "a = 1\nb = = 2\n";
        let e = toml::from_str::<toml::Table>(text).unwrap_err();
        let line = toml_error(text, "m.toml", &e);
        assert!(line.starts_with("m.toml: line 2, column "), "{line}");
        assert!(!line.contains('\n'), "{line}");
    }

    #[test]
    fn quotes_are_short_and_escaped() {
        // 77 characters, `...`, two quotes.
        let long = "x".repeat(200);
        assert_eq!(quote(&long), format!("\"{}...\"", "x".repeat(77)));
        assert_eq!(quote(&"x".repeat(80)).chars().count(), 82, "80 fit");
        assert_eq!(quote("a\0b"), "\"a\\u{0}b\"");
        // Escapes count: 20 NULs are 120 escaped characters, cut to 77 + `...`.
        let q = quote(&"\0".repeat(20));
        assert_eq!(q.chars().count(), 82, "{q}");
        assert!(q.ends_with("...\""), "{q}");
    }
}
