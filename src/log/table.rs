//! Tables of text cells (a scale table, a test plan) from the same files the logs
//! come in: delimited text (.csv/.tsv/.txt: comma, tab or semicolon, `#` comments) and
//! spreadsheets (.xlsx/.xlsm/.xls/.ods through calamine, the first sheet or a named
//! one). Unlike a [`crate::log::Log`], cells stay text (names, paths and numbers as
//! written, so the decimals a number was written with are kept); each cell carries
//! where it sits (`row 3, column 2`, or `row 3, sheet "S", cell B3`) for messages.
//! Leading blank rows are skipped; the first other row is the header. No units here.

use std::path::Path;

use anyhow::bail;

/// One text cell and where it sits in the file.
#[derive(Debug, Clone, PartialEq)]
pub struct Cell {
    pub text: String,
    /// `row 3, column 2` (text) or `row 3, sheet "S", cell B3` (spreadsheets).
    pub at: String,
}

/// A table as read: a header row and data rows of text cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The file (for messages).
    pub source: String,
    pub header: Vec<Cell>,
    pub rows: Vec<Vec<Cell>>,
}

/// The formats [`read`] takes, for messages.
pub const TABLE_EXTENSIONS: &str = ".csv, .tsv, .txt, .xlsx, .xlsm, .xls or .ods";

/// Reads a table file (`what` names it in messages, e.g. "the scale table").
pub fn read(path: &Path, what: &str, sheet: Option<&str>) -> anyhow::Result<Grid> {
    let source = path.display().to_string();
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    let grid = match ext.as_str() {
        "csv" | "tsv" | "txt" => {
            let bytes = crate::input::read(path, what, crate::input::MAX_TEXT_BYTES)?;
            let text = String::from_utf8(bytes)
                .map_err(|_| anyhow::anyhow!("{source}: not UTF-8 text"))?;
            text_cells(&text, &source, ext == "tsv")?
        }
        "xlsx" | "xlsm" | "xls" | "ods" => sheet_cells(path, what, &source, sheet)?,
        "" => bail!("{source}: no file extension (expected {what} as {TABLE_EXTENSIONS})"),
        other => bail!("{source}: unknown table format `.{other}` (expected {TABLE_EXTENSIONS})"),
    };
    let mut rows = grid
        .into_iter()
        .skip_while(|r| r.iter().all(|c| c.text.trim().is_empty()));
    let header = rows
        .next()
        .ok_or_else(|| anyhow::anyhow!("{source}: the table is empty"))?;
    Ok(Grid {
        source,
        header,
        rows: rows.collect(),
    })
}

/// Delimited text into cells: tab (a .tsv, or a header with tabs and no comma),
/// semicolon (a header with `;` and no comma), else comma; the header is the first
/// line that is not blank or a `#` comment.
pub fn text_cells(text: &str, source: &str, tsv: bool) -> anyhow::Result<Vec<Vec<Cell>>> {
    // The header: the first line that is neither blank nor a comment.
    let first = text
        .lines()
        .find(|l| !l.trim().is_empty() && !l.trim_start().starts_with('#'))
        .unwrap_or("");
    let delim = if tsv || (first.contains('\t') && !text.contains(',')) {
        b'\t'
    } else if first.contains(';') && !first.contains(',') {
        b';'
    } else {
        b','
    };
    let mut rd = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .delimiter(delim)
        .comment(Some(b'#'))
        .from_reader(text.as_bytes());
    let mut out = Vec::new();
    for rec in rd.records() {
        let rec = rec.map_err(|e| anyhow::anyhow!("{source}: {e}"))?;
        let line = rec.position().map(|p| p.line()).unwrap_or(0);
        out.push(
            rec.iter()
                .enumerate()
                .map(|(j, t)| Cell {
                    text: t.to_string(),
                    at: format!("row {line}, column {}", j + 1),
                })
                .collect(),
        );
    }
    Ok(out)
}

/// One sheet of a spreadsheet into cells (numbers as calamine writes them).
fn sheet_cells(
    path: &Path,
    what: &str,
    source: &str,
    sheet: Option<&str>,
) -> anyhow::Result<Vec<Vec<Cell>>> {
    use calamine::Reader;
    let (file, _) = crate::input::open(path, what, crate::input::MAX_LOG_BYTES)?;
    crate::log::zip_limits::check(std::io::BufReader::new(file), source)?;
    let mut wb = calamine::open_workbook_auto(path)
        .map_err(|e| anyhow::anyhow!("{source}: not a readable spreadsheet: {e}"))?;
    let names = wb.sheet_names();
    let name = match sheet {
        Some(s) if names.iter().any(|n| n == s) => s.to_string(),
        Some(s) => bail!(
            "{source}: no sheet \"{s}\" (the file has: {})",
            names.join(", ")
        ),
        None => names
            .first()
            .cloned()
            .ok_or_else(|| anyhow::anyhow!("{source}: no sheets"))?,
    };
    let range = wb
        .worksheet_range(&name)
        .map_err(|e| anyhow::anyhow!("{source}: sheet \"{name}\": {e}"))?;
    let (r0, c0) = range.start().unwrap_or((0, 0));
    Ok(range
        .rows()
        .enumerate()
        .map(|(i, row)| {
            row.iter()
                .enumerate()
                .map(|(j, d)| {
                    let text = match d {
                        calamine::Data::Empty => String::new(),
                        other => other.to_string(),
                    };
                    let a1 = crate::log::xlsx::a1(r0 + i as u32, c0 + j as u32);
                    Cell {
                        text,
                        at: format!("row {}, sheet \"{name}\", cell {a1}", r0 as usize + i + 1),
                    }
                })
                .collect()
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_keep_their_text_and_place() {
        // Row 1 is a comment: the header is on line 2, the data on line 3.
        let g = text_cells(
            "# made by hand\ntest;scale [lb]\nempty;35000.0\n",
            "t.csv",
            false,
        )
        .unwrap();
        assert_eq!(g.len(), 2);
        assert_eq!(g[1][1].text, "35000.0");
        assert_eq!(g[1][1].at, "row 3, column 2");
    }
}
