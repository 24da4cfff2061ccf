//! A frame (a log through its channel map, or calibrated) as `convert` writes it: one
//! column per mapped role named `role [unit]` in loadercal's output units (time s,
//! angles deg, extensions m, pressures bar, forces N, masses kg, voltages V, currents
//! mA), label channels as text columns after them; as CSV (blanks empty, fields
//! quoted where needed) or Parquet (blanks null). The core is [`table`], so a
//! calibration step (frame -> frame) can slot in before it.

use anyhow::Context;

use crate::log::Frame;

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
    fn parquet_writes() {
        let b = parquet_bytes(&table(&frame())).unwrap();
        assert_eq!(&b[..4], b"PAR1");
    }
}
