//! `loadercal convert`: a log through its channel map to CSV or Parquet, one column
//! per mapped role named `role [unit]` in loadercal's output units (time s, angles
//! deg, extensions m, pressures bar, forces N, masses kg, voltages V, currents mA).
//! Blanks stay empty (CSV) or null (Parquet). Label (text) channels the map gives
//! a role (`event`) follow as text columns named by the role (no unit; CSV quoted
//! where needed, Parquet strings). The core is `table(&Frame)`, so a
//! calibration step (frame -> frame) can slot in before it.

use std::path::Path;
use std::process::ExitCode;

use anyhow::{Context, bail};

use crate::cli::Global;
use crate::cmd::inspect::LogArgs;
use crate::log::{self, Frame};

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

/// A converted table: named columns of equal length, NaN for blanks.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub columns: Vec<Vec<f64>>,
    /// Text columns (mapped label channels) after the numeric ones: name, labels.
    pub texts: Vec<(String, crate::log::Labels)>,
}

/// The frame as an output table: time, then every role, in output units.
pub fn table(frame: &Frame) -> Table {
    let mut names = vec!["time [s]".to_string()];
    let mut columns = vec![frame.time.clone()];
    for (role, col) in &frame.columns {
        let out = col.output_unit();
        let f = 1.0 / out.to_si();
        names.push(format!("{role} [{out}]"));
        columns.push(col.values.iter().map(|v| v * f).collect());
    }
    let texts = frame
        .labels
        .iter()
        .map(|(role, c)| (role.to_string(), c.labels.clone()))
        .collect();
    Table {
        names,
        columns,
        texts,
    }
}

/// A CSV field, quoted when it holds a delimiter, a quote, a line end or edge spaces.
fn csv_field(text: &str) -> std::borrow::Cow<'_, str> {
    if text.contains([',', '"', '\n', '\r']) || text.trim() != text {
        format!("\"{}\"", text.replace('"', "\"\"")).into()
    } else {
        text.into()
    }
}

/// Rounds away conversion noise (12 significant digits), so `10.3 bar` stays `10.3`.
fn clean(v: f64) -> f64 {
    if v == 0.0 || !v.is_finite() {
        return v;
    }
    format!("{v:.11e}").parse().unwrap_or(v)
}

/// The table as CSV text (comma-separated, `.` decimals, blanks empty).
pub fn csv_bytes(t: &Table) -> Vec<u8> {
    use std::fmt::Write;
    let n = t.columns.first().map_or(0, Vec::len);
    let mut s = String::with_capacity(n * t.columns.len() * 10 + 64);
    let names = t.names.iter().chain(t.texts.iter().map(|(n, _)| n));
    s.push_str(&names.map(|n| csv_field(n)).collect::<Vec<_>>().join(","));
    s.push('\n');
    for i in 0..n {
        for (k, c) in t.columns.iter().enumerate() {
            if k > 0 {
                s.push(',');
            }
            let v = c[i];
            if !v.is_nan() {
                let _ = write!(s, "{}", clean(v));
            }
        }
        for (_, l) in &t.texts {
            s.push(',');
            s.push_str(&csv_field(l.get(i).unwrap_or_default()));
        }
        s.push('\n');
    }
    s.into_bytes()
}

/// The table as Parquet (Float64 columns, String columns for labels, nulls for
/// blanks, uncompressed).
pub fn parquet_bytes(t: &Table) -> anyhow::Result<Vec<u8>> {
    use polars::prelude::{Column as PlColumn, DataFrame, ParquetCompression, ParquetWriter};
    let n = t.columns.first().map_or(0, Vec::len);
    let mut cols: Vec<PlColumn> = t
        .names
        .iter()
        .zip(&t.columns)
        .map(|(name, c)| {
            let v: Vec<Option<f64>> = c.iter().map(|&x| (!x.is_nan()).then(|| clean(x))).collect();
            PlColumn::new(name.as_str().into(), v)
        })
        .collect();
    for (name, l) in &t.texts {
        let v: Vec<Option<&str>> = l.iter().collect();
        cols.push(PlColumn::new(name.as_str().into(), v));
    }
    let mut df = DataFrame::new(n, cols).context("cannot build the output table")?;
    let mut buf = Vec::new();
    ParquetWriter::new(&mut buf)
        .with_compression(ParquetCompression::Uncompressed)
        .finish(&mut df)
        .context("cannot write Parquet")?;
    Ok(buf)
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
    use crate::log::{ChannelMap, Role};
    use crate::units::Unit;

    fn frame() -> Frame {
        let log = crate::log::csv::read(
            b"Time,P [bar],A [rad]\n0,10.3,3.141592653589793\n0.05,,0\n",
            "t.csv",
            &Default::default(),
        )
        .unwrap();
        let map = ChannelMap::from_columns([
            (Role::Time, "Time", Unit::S),
            (Role::PLiftPiston, "P", Unit::Bar),
            (Role::BoomAngle, "A", Unit::Rad),
        ]);
        map.apply(&log, "test").unwrap().0
    }

    #[test]
    fn csv_has_role_columns_in_output_units_and_empty_blanks() {
        let text = String::from_utf8(csv_bytes(&table(&frame()))).unwrap();
        // pi rad = 180 deg; 10.3 bar stays 10.3 after the trip through Pa.
        assert_eq!(
            text,
            "time [s],boom_angle [deg],p_lift_piston [bar]\n0,180,10.3\n0.05,0,\n"
        );
    }

    #[test]
    fn parquet_writes_and_the_input_is_refused_as_output() {
        let b = parquet_bytes(&table(&frame())).unwrap();
        assert_eq!(&b[..4], b"PAR1");
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        std::fs::write(&p, "x").unwrap();
        let e = check_output(&p, &p).unwrap_err().to_string();
        assert!(e.contains("is the input"), "{e}");
    }
}
