//! `report.xlsx`: the report's tables in one workbook, for those who work in a
//! spreadsheet. Sheet `summary` holds the index's tables (headline results, field
//! checks, self-consistency checks); one sheet per step holds its page's tables
//! (each run's, titled with the run). Each table is its title (bold), its header
//! row ("label [unit]", bold), then its rows: numbers as numbers in the column's
//! display unit at full precision, text as text. A SYNTHETIC campaign says so in
//! every sheet's first row and in the document properties. The creation date is
//! fixed, so the same inputs give the same bytes (the run date is in manifest.json).

use std::path::Path;

use anyhow::Context;
use rust_xlsxwriter::{DocProperties, ExcelDateTime, Format, Workbook, Worksheet, XlsxError};

use crate::table::{Cell, Table};

use super::Report;
use super::checks::Check;

/// The file written into the report folder.
pub const FILE: &str = "report.xlsx";

fn err(e: XlsxError) -> anyhow::Error {
    anyhow::anyhow!("{FILE}: {e}")
}

/// A sheet name Excel accepts: at most 31 characters, none of `[]:*?/\`.
fn sheet_name(s: &str) -> String {
    s.chars()
        .map(|c| if "[]:*?/\\".contains(c) { '-' } else { c })
        .take(31)
        .collect()
}

/// Writes `tables` one under the other from row `row`; returns the next free row.
fn put(ws: &mut Worksheet, mut row: u32, tables: &[Table]) -> anyhow::Result<u32> {
    let bold = Format::new().set_bold();
    for t in tables {
        if !t.title.is_empty() {
            ws.write_string_with_format(row, 0, &t.title, &bold)
                .map_err(err)?;
            row += 1;
        }
        for (c, col) in t.columns.iter().enumerate() {
            ws.write_string_with_format(row, c as u16, col.header(), &bold)
                .map_err(err)?;
        }
        row += 1;
        for r in &t.rows {
            for (c, cell) in r.cells.iter().enumerate() {
                match cell {
                    Cell::Blank => {}
                    Cell::Num { value, .. } | Cell::Titled { value, .. } => {
                        ws.write_number(row, c as u16, *value).map_err(err)?;
                    }
                    other => {
                        ws.write_string(row, c as u16, other.plain()).map_err(err)?;
                    }
                }
            }
            row += 1;
        }
        if let Some(n) = &t.note {
            ws.write_string(row, 0, n).map_err(err)?;
            row += 1;
        }
        row += 1;
    }
    Ok(row)
}

fn sheet(wb: &mut Workbook, r: &Report, name: &str, tables: &[Table]) -> anyhow::Result<()> {
    let ws = wb.add_worksheet();
    ws.set_name(sheet_name(name)).map_err(err)?;
    ws.set_column_width(0, 36).map_err(err)?;
    let mut row = 0;
    if r.synthetic {
        ws.write_string_with_format(
            0,
            0,
            "SYNTHETIC DATA: the inputs of this campaign were generated, not measured.",
            &Format::new()
                .set_bold()
                .set_font_color(rust_xlsxwriter::Color::Red),
        )
        .map_err(err)?;
        row = 2;
    }
    put(ws, row, tables)?;
    Ok(())
}

/// The index's tables: headline results, then the checks.
fn summary_tables(r: &Report) -> Vec<Table> {
    use super::index::{checks_table, failing_first, is_self_consistency};
    let mut out: Vec<Table> = super::index::headline_tables(r);
    let field: Vec<&Check> = failing_first(r.checks.iter().filter(|c| !is_self_consistency(c)));
    let own: Vec<&Check> = failing_first(r.checks.iter().filter(|c| is_self_consistency(c)));
    if !field.is_empty() {
        out.push(checks_table(r, &field, "Field checks"));
    }
    if !own.is_empty() {
        out.push(checks_table(r, &own, "Self-consistency checks"));
    }
    out
}

/// Writes `report.xlsx` into `out`.
pub fn write(r: &Report, out: &Path) -> anyhow::Result<()> {
    let created = ExcelDateTime::from_ymd(2000, 1, 1).map_err(err)?;
    let synthetic = if r.synthetic { "SYNTHETIC " } else { "" };
    let props = DocProperties::new()
        .set_title(format!("{synthetic}loadercal report: {}", r.title))
        .set_author("loadercal report")
        .set_keywords(if r.synthetic {
            "SYNTHETIC, loadercal"
        } else {
            "loadercal"
        })
        .set_creation_datetime(&created);
    let mut wb = Workbook::new();
    wb.set_properties(&props);
    sheet(&mut wb, r, "summary", &summary_tables(r))?;
    for st in &r.steps {
        let mut tables = super::step_tables::tables(r, st);
        for run in &st.runs {
            for mut t in super::run_tables::tables(st.step, &run.json).unwrap_or_default() {
                t.title = format!("{}: {}", run.spec.label, t.title);
                tables.push(t);
            }
            for p in super::json_tables::parts(&run.json) {
                let mut t = p.table;
                t.title = format!("{}: {}", run.spec.label, t.title);
                tables.push(t);
            }
        }
        sheet(&mut wb, r, st.step, &tables)?;
    }
    let bytes = wb.save_to_buffer().map_err(err)?;
    crate::output::write_atomic(&out.join(FILE), &bytes)
        .with_context(|| format!("cannot write {FILE}"))
}
