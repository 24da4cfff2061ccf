//! `loadercal convert`: a log through its channel map to CSV or Parquet, one column
//! per mapped role named `role [unit]` in loadercal's output units (time s, angles
//! deg, extensions m, pressures bar, forces N, masses kg, voltages V, currents mA).
//! Blanks stay empty (CSV) or null (Parquet). Label (text) channels the map gives
//! a role (`event`) follow as text columns named by the role (no unit; CSV quoted
//! where needed, Parquet strings). The table and its writers are
//! [`crate::calibrate::frame_table`]; a calibration step (frame -> frame) slots in
//! before it.

use std::path::Path;
use std::process::ExitCode;

use anyhow::bail;

use crate::calibrate::frame_table::{csv_bytes, parquet_bytes, table};
use crate::cli::Global;
use crate::cmd::inspect::LogArgs;
use crate::log;

/// Convert a log to CSV or Parquet with one column per mapped role in loadercal's units.
///
/// Columns: `time [s]` (seconds since the first sample), then every mapped role in
/// order (`boom_angle`, `bellcrank_angle`, `p_lift_piston`, `p_lift_rod`,
/// `p_tilt_piston`, `p_tilt_rod`, `l1ex`, `l2ex`, extra channels by name), each as
/// `role [unit]`: angles in deg, extensions in m, pressures in bar, forces in N,
/// masses in kg, voltages in V, currents in mA (raw sensor channels stay voltages).
/// Blanks stay empty (CSV) or null (Parquet). Text (label) columns mapped to a role
/// (`event = { column = "Event" }`; a header `Event` without a map) follow as text
/// columns named by the role. The output is written atomically, is
/// never the log itself, and an existing file is replaced only with --force.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: LogArgs,
    /// The output file: .csv or .parquet (`--to` is the same flag).
    #[arg(long = "out", visible_alias = "to", value_name = "FILE")]
    pub to: std::path::PathBuf,
    /// Replace an existing output file.
    #[arg(long)]
    pub force: bool,
    /// Sensor calibration (TOML from `loadercal fit-sensors`). Default:
    /// `calibration.toml` beside the log, if there is one. With a calibration the
    /// columns are `time [s]`, `boom_angle`, `bellcrank_angle` [deg], the pressures
    /// [bar] and `l1ex`, `l2ex` [m] (from the log, else by inverse kinematics on
    /// --machine), then the extra channels.
    #[arg(long, value_name = "FILE")]
    pub calibration: Option<std::path::PathBuf>,
    /// Keep (extrapolate) sensor outputs outside the calibrated range; by default they
    /// are flagged and left blank.
    #[arg(long)]
    pub allow_extrapolation: bool,
}

/// Refuses an output that is the input (or that is not .csv/.parquet).
fn check_output(log: &Path, out: &Path) -> anyhow::Result<&'static str> {
    let ext = out
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let kind = match ext.as_str() {
        "csv" => "csv",
        "parquet" => "parquet",
        _ => bail!("{}: the output must end in .csv or .parquet", out.display()),
    };
    let same = match (std::fs::canonicalize(log), std::fs::canonicalize(out)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        bail!(
            "{}: the output is the input log; choose another --out",
            out.display()
        );
    }
    Ok(kind)
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let kind = check_output(&args.input.log, &args.to)?;
    let (frame, notes) = log::load_frame(
        &args.input.log,
        args.input.map.as_deref(),
        &args.input.read_options(),
    )?;
    crate::console::print_notes(&notes, g.quiet);
    // Calibrate when asked to, or when a calibration lies beside a log of raw sensor outputs.
    let calibrate = args.calibration.is_some()
        || (crate::calibrate::find_calibration(&args.input.log, None).is_some()
            && !crate::calibrate::apply::needs_calibration(&frame).is_empty());
    let frame = match calibrate {
        false => frame,
        true => {
            let m = crate::cmd::load_machine(g)?;
            let opts = crate::calibrate::ApplyOptions {
                allow_extrapolation: args.allow_extrapolation,
                read: args.input.read_options(),
            };
            let (cal, notes) = crate::calibrate::calibrate_loaded(
                frame,
                &args.input.log,
                args.calibration.as_deref(),
                &m,
                &opts,
            )?;
            crate::console::print_notes(&notes, g.quiet);
            cal.to_frame()
        }
    };
    let t = table(&frame);
    let bytes = match kind {
        "csv" => csv_bytes(&t),
        _ => parquet_bytes(&t)?,
    };
    // Refuses an input of this run (the log, its map, its calibration) and, without
    // --force, any existing file.
    crate::output::write_new(&args.to, &bytes, args.force)?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {} ({} samples, columns: {})",
            args.to.display(),
            frame.len(),
            t.names
                .iter()
                .chain(t.texts.iter().map(|(n, _)| n))
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(ExitCode::SUCCESS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_input_is_refused_as_output() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        std::fs::write(&p, "x").unwrap();
        let e = check_output(&p, &p).unwrap_err().to_string();
        assert!(e.contains("is the input"), "{e}");
    }
}
