//! Excel (.xlsx) writer, as LabVIEW's Excel export looks: one sheet, a header row
//! with units (`Time [s]`, `Boom Angle [V]`, ...), then one row of numbers per
//! sample; a blank is an empty cell. The document properties say SYNTHETIC and
//! carry a fixed creation date (the log's own), so the bytes depend on the data only.

use anyhow::Context;
use rust_xlsxwriter::{DocProperties, ExcelDateTime, Workbook};

use super::Table;
use super::campaign::parse_date;

/// The sheet name.
pub const SHEET: &str = "Log";

/// The xlsx bytes of a log.
pub fn write(t: &Table) -> anyhow::Result<Vec<u8>> {
    let (y, mo, d, h, mi, s) = parse_date(&t.date, &t.time)?;
    let created = ExcelDateTime::from_ymd(y, mo, d)
        .and_then(|dt| dt.and_hms(h, mi, s))
        .map_err(|e| anyhow::anyhow!("{}: bad log date {} {}: {e}", t.file, t.date, t.time))?;
    let props = DocProperties::new()
        .set_title(format!("SYNTHETIC field-test log: {}", t.title))
        .set_subject("SYNTHETIC wheel-loader field-test data")
        .set_author("loadercal synth")
        .set_keywords("SYNTHETIC, loadercal")
        .set_comment(t.note())
        .set_creation_datetime(&created);
    let mut wb = Workbook::new();
    wb.set_properties(&props);
    let ws = wb.add_worksheet();
    let err = |e: rust_xlsxwriter::XlsxError| anyhow::anyhow!("{}: {e}", t.file);
    ws.set_name(SHEET).map_err(err)?;
    for (c, col) in t.columns.iter().enumerate() {
        ws.write_string(0, c as u16, col.header()).map_err(err)?;
    }
    for (r, row) in t.rows.iter().enumerate() {
        for (c, v) in row.iter().enumerate() {
            if let Some(v) = v {
                ws.write_number(r as u32 + 1, c as u16, *v).map_err(err)?;
            }
        }
    }
    wb.save_to_buffer()
        .map_err(err)
        .with_context(|| format!("cannot build {}", t.file))
}
