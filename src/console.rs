//! Where a command's results and messages go: results on stdout, messages on stderr,
//! or both into a buffer while the report runs a step in-process
//! ([`capture`]). One note type ([`Note`]: info or warning) and one printer
//! ([`print_notes`]): warnings always show, `--quiet` drops the informational ones.

use std::cell::RefCell;
use std::io::Write as _;

/// How much a note matters.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Level {
    /// Shown unless `--quiet`.
    Info,
    /// Always shown.
    Warning,
}

/// A message for stderr.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize)]
pub struct Note {
    pub level: Level,
    /// The message, without the `warning: ` a warning is printed with.
    pub text: String,
}

impl Note {
    pub fn info(text: impl Into<String>) -> Note {
        Note {
            level: Level::Info,
            text: text.into(),
        }
    }
    pub fn warning(text: impl Into<String>) -> Note {
        Note {
            level: Level::Warning,
            text: text.into(),
        }
    }
}

/// As printed after `loadercal: `: a warning as `warning: <text>`.
impl std::fmt::Display for Note {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self.level {
            Level::Info => f.write_str(&self.text),
            Level::Warning => write!(f, "warning: {}", self.text),
        }
    }
}

/// What a command run in [`capture`] printed.
#[derive(Debug, Clone, Default)]
pub struct Captured {
    pub stdout: Vec<u8>,
    pub stderr: String,
}

thread_local! {
    static CAPTURE: RefCell<Option<Captured>> = const { RefCell::new(None) };
}

/// Runs `f` with stdout and stderr of this module going into a buffer (this thread
/// only) and returns them with `f`'s result.
pub fn capture<R>(f: impl FnOnce() -> R) -> (R, Captured) {
    let before = CAPTURE.with(|c| c.borrow_mut().replace(Captured::default()));
    let r = f();
    let got = CAPTURE.with(|c| std::mem::replace(&mut *c.borrow_mut(), before));
    (r, got.unwrap_or_default())
}

/// Writes `text` to stdout (or the capture). Results only.
pub fn stdout(text: &str) -> std::io::Result<()> {
    let captured = CAPTURE.with(|c| match c.borrow_mut().as_mut() {
        Some(cap) => {
            cap.stdout.extend_from_slice(text.as_bytes());
            true
        }
        None => false,
    });
    if !captured {
        let mut out = std::io::stdout().lock();
        out.write_all(text.as_bytes())?;
        out.flush()?;
    }
    Ok(())
}

/// Writes one line (a newline is added) to stderr (or the capture).
pub fn line(text: &str) {
    let captured = CAPTURE.with(|c| match c.borrow_mut().as_mut() {
        Some(cap) => {
            cap.stderr.push_str(text);
            cap.stderr.push('\n');
            true
        }
        None => false,
    });
    if !captured {
        eprintln!("{text}");
    }
}

/// The notes with `prefix: ` before each text (e.g. the log they are about).
pub fn prefixed(notes: &[Note], prefix: &str) -> Vec<Note> {
    notes
        .iter()
        .map(|n| Note {
            level: n.level,
            text: format!("{prefix}: {}", n.text),
        })
        .collect()
}

/// A progress bar over `n` logs on stderr: drawn only on a terminal, never with
/// `--quiet`, and not for one log (a spinner then: [`spinner`]).
pub fn progress(n: usize, quiet: bool) -> indicatif::ProgressBar {
    if quiet || n < 2 {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(n as u64);
    if let Ok(s) = indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} {msg}")
    {
        b.set_style(s.progress_chars("=> "));
    }
    b
}

/// A spinner on stderr while one log is analysed (a 500k-sample log takes seconds):
/// drawn only on a terminal, after 1 s, never with `--quiet`.
pub fn spinner(what: String, quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new_spinner();
    // The message and the ticks start after a second: a short run draws nothing.
    let ticker = b.clone();
    std::thread::spawn(move || {
        std::thread::sleep(std::time::Duration::from_secs(1));
        if !ticker.is_finished() {
            ticker.set_message(what);
            ticker.enable_steady_tick(std::time::Duration::from_millis(120));
        }
    });
    b
}

/// Runs `work` with a progress bar on stderr in indicatif's `template` (bar drawn
/// `=> `), redrawn every 120 ms from `poll` (length, position, message) by a second
/// thread; the bar is cleared however `work` ends (a panic too: the scope joins the
/// thread before it unwinds).
pub fn with_bar<T>(
    template: &str,
    poll: impl Fn() -> (u64, u64, String) + Sync,
    work: impl FnOnce() -> T,
) -> T {
    use std::sync::atomic::{AtomicBool, Ordering};
    let bar = indicatif::ProgressBar::new(0);
    bar.set_style(
        indicatif::ProgressStyle::with_template(template)
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let stop = AtomicBool::new(false);
    let out = std::thread::scope(|sc| {
        sc.spawn(|| {
            while !stop.load(Ordering::Relaxed) {
                let (len, pos, msg) = poll();
                bar.set_length(len);
                bar.set_position(pos);
                bar.set_message(msg);
                bar.tick();
                std::thread::sleep(std::time::Duration::from_millis(120));
            }
        });
        struct Stop<'a>(&'a AtomicBool);
        impl Drop for Stop<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
            }
        }
        let _stop = Stop(&stop);
        work()
    });
    bar.finish_and_clear();
    out
}

/// Prints notes as `loadercal: <note>` (a warning as `loadercal: warning: <text>`);
/// `quiet` drops the informational ones, never the warnings.
pub fn print_notes<'a>(notes: impl IntoIterator<Item = &'a Note>, quiet: bool) {
    for n in notes {
        if !quiet || n.level == Level::Warning {
            line(&format!("loadercal: {n}"));
        }
    }
}

/// Prints one warning (`loadercal: warning: <text>`), shown with or without `--quiet`.
pub fn warn(text: impl Into<String>) {
    print_notes(&[Note::warning(text)], false);
}

/// Like `eprintln!`, through [`line()`] (so the report can capture it).
#[macro_export]
macro_rules! message {
    ($($t:tt)*) => {
        $crate::console::line(&format!($($t)*))
    };
}

/// A command's exit status (0 ok, 1 a check failed) and its typed result.
#[derive(Debug, Clone)]
pub struct Finished<T> {
    pub exit: u8,
    pub result: T,
}

impl<T> Finished<T> {
    pub fn ok(result: T) -> Finished<T> {
        Finished { exit: 0, result }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_capture_holds_what_was_printed_and_quiet_keeps_warnings() {
        let ((), got) = capture(|| {
            stdout("result\n").unwrap();
            print_notes(&[Note::info("read 3 rows"), Note::warning("blank")], true);
            crate::message!("wrote {}", 2);
        });
        assert_eq!(got.stdout, b"result\n");
        assert_eq!(got.stderr, "loadercal: warning: blank\nwrote 2\n");
        assert_eq!(Note::warning("x").to_string(), "warning: x");
        assert_eq!(Note::info("read x").to_string(), "read x");
    }
}
