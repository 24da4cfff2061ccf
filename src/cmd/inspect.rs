//! `loadercal inspect`: what a log holds: format, sheets/groups, channels with
//! units and their roles under the channel map, samples, rate, duration,
//! min/mean/max per channel in the file's own units, blanks, gaps and flags
//! (`log::inspect`).

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use crate::cli::Global;
use crate::console::Note;
use crate::log::inspect::{inspect, text};
use crate::log::{self, Log, ReadOptions};
use crate::output::{Format, print_stdout, to_json};

/// The log a command reads and how to read it (shared by the commands that read logs).
#[derive(Debug, Clone, clap::Args)]
pub struct LogArgs {
    /// The log: .xlsx/.xlsm/.xls/.ods, .csv/.tsv/.txt, .lvm or .tdms.
    #[arg(value_name = "LOG")]
    pub log: PathBuf,
    /// Channel map (TOML, schema 1). Default: `<log stem>.map.toml`, else
    /// `channels.toml` beside the log, else header names that are role names
    /// (`p_lift_piston [bar]`).
    #[arg(long, value_name = "MAP")]
    pub map: Option<PathBuf>,
    /// Only this sheet (spreadsheets) or group (TDMS). Default: every one.
    #[arg(long, value_name = "NAME")]
    pub sheet: Option<String>,
}

impl LogArgs {
    pub fn read_options(&self) -> ReadOptions {
        ReadOptions {
            sheet: self.sheet.clone(),
            ..Default::default()
        }
    }
}

/// What a log holds: channels, units, samples, rate, blanks, gaps, flags.
///
/// Statistics are in the units the file gives (a channel's unit label as found);
/// the roles column shows how the channel map (see --map) names them. Flags: blanks,
/// a channel stuck at its minimum or maximum (at least 1 % of the samples, in a run
/// of at least 5), time going backwards, gaps longer than 3 sample periods.
/// Exit status 0 even when there are flags; 2 when the log cannot be read.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: LogArgs,
    /// Output format: text (a table) or json (for scripts).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Also write a DRAFT channel map drafted from the headers to PATH (TOML; each
    /// role takes the channel named like it, with the file's unit; check it before
    /// use). Refuses to overwrite without --force.
    #[arg(long, value_name = "PATH")]
    pub write_map: Option<PathBuf>,
    /// Overwrite the --write-map file.
    #[arg(long, requires = "write_map")]
    pub force: bool,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let data = log::read(&args.input.log, &args.input.read_options())?;
    let report = inspect(&data, &args.input.log, args.input.map.as_deref())?;
    if let Some(path) = &args.write_map {
        write_draft_map(&data, &args.input.log, path, args.force, g)?;
    }
    // The reader's and the map's warnings show under --quiet too (as the help says).
    let notes: Vec<Note> = report.warnings.iter().map(Note::warning).collect();
    crate::console::print_notes(&notes, g.quiet);
    match args.format {
        Format::Json => print_stdout(&to_json(&report))?,
        Format::Text => print_stdout(&text(&report))?,
    }
    Ok(ExitCode::SUCCESS)
}

/// Drafts a channel map from the headers and writes it (never over the log).
fn write_draft_map(
    data: &Log,
    log_path: &Path,
    path: &Path,
    force: bool,
    g: &Global,
) -> anyhow::Result<()> {
    let same =
        std::fs::canonicalize(path).ok() == std::fs::canonicalize(log_path).ok() && path.exists();
    if same {
        anyhow::bail!(
            "--write-map {} is the log itself; choose another file",
            path.display()
        );
    }
    let d = log::draft::draft(data);
    crate::output::write_new(path, d.to_toml(&data.source).as_bytes(), force)?;
    if !g.quiet {
        eprintln!(
            "loadercal: wrote the DRAFT channel map {} ({} roles mapped{}); check it, then pass --map {} or name it <log stem>.map.toml",
            path.display(),
            d.map.channels.len() + usize::from(!matches!(d.map.time, log::map::TimeSpec::Auto)),
            if d.missing.is_empty() {
                String::new()
            } else {
                format!(
                    ", none found for {}",
                    d.missing
                        .iter()
                        .map(|r| r.as_str())
                        .collect::<Vec<_>>()
                        .join(", ")
                )
            },
            path.display()
        );
    }
    Ok(())
}
