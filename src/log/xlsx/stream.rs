//! .xlsx sheets cell by cell: the first rows as a range (the layout: header, units,
//! column kinds), the rest straight into the columns, so no whole-sheet range is
//! held in memory. Formula cells without a cached value are counted (read as
//! blanks, one warning per sheet); a column blank in the first rows that holds
//! text further down becomes a label channel, with a warning.

use std::collections::BTreeMap;

use anyhow::bail;
use calamine::{Data, DataRef, Range, Reader, Xlsx, XlsxCellReader, XlsxError};

use super::cells::{Cell, cell, label_text};
use super::sheet::{Sheet, SheetResult, Tally, finish_sheet, read_sheet, sheet_dated};
use super::{a1, empty_sheet, uncached, wanted};
use crate::log::{Labels, Log, ReadOptions, labels};

/// Rows read as a range before the layout is fixed; the rest are streamed.
const HEAD_ROWS: u32 = 200;

/// The next cell, and whether it is a formula without a cached value.
fn next_cell<RS: std::io::Read + std::io::Seek>(
    cells: &mut XlsxCellReader<'_, RS>,
) -> Result<Option<(calamine::Cell<Data>, bool)>, XlsxError> {
    Ok(cells.next_cell_with_formula_metadata()?.map(|rec| {
        let uncached = rec.formula.is_some() && matches!(rec.value, DataRef::Empty);
        (
            calamine::Cell::new(rec.pos, Data::from(rec.value)),
            uncached,
        )
    }))
}

/// Every wanted sheet of an .xlsx workbook, streamed.
pub(super) fn streamed<RS>(
    mut wb: Xlsx<RS>,
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>>
where
    RS: std::io::Read + std::io::Seek,
{
    let names = wb.sheet_names();
    for n in wanted(&names, opts, source, log)? {
        stream_sheet(&mut wb, &n, opts, source, log)?;
    }
    Ok(names)
}

/// Where a column's cells go.
#[derive(Clone, Copy)]
enum Target {
    /// `Log::channels[i]`.
    Number(usize),
    /// `Log::labels[j]`.
    Label(usize),
}

fn stream_sheet<RS>(
    wb: &mut Xlsx<RS>,
    n: &str,
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<()>
where
    RS: std::io::Read + std::io::Seek,
{
    let corrupt =
        |e: XlsxError| anyhow::anyhow!("{source}: sheet \"{n}\" cannot be read (corrupt?): {e}");
    let mut cells = wb.worksheet_cells_reader(n).map_err(corrupt)?;
    let mut head: Vec<calamine::Cell<Data>> = Vec::new();
    let mut head_tally = Tally::default();
    let mut pending = None;
    let mut first_row = None;
    while let Some((c, uncached)) = next_cell(&mut cells).map_err(corrupt)? {
        let (r, col) = c.get_position();
        let f = *first_row.get_or_insert(r);
        if uncached {
            head_tally.uncached(a1(r, col));
        }
        if r >= f + HEAD_ROWS {
            pending = Some((c, false));
            break;
        }
        head.push(c);
    }
    let range =
        Range::from_sparse(head).map_err(|e| anyhow::anyhow!("{source}: sheet \"{n}\": {e}"))?;
    let mut sheet = match read_sheet(source, n, &range, log)? {
        SheetResult::Read(sheet) => sheet,
        SheetResult::Empty(why) if pending.is_none() => {
            return empty_sheet(source, n, &head_tally.explain(why), opts, log);
        }
        SheetResult::Empty(_) => {
            // No numbers in the first rows: read the whole sheet the plain way.
            drop(cells);
            let r = wb.worksheet_range(n).map_err(corrupt)?;
            let tally = (wb.worksheet_formula(n))
                .map(|f| uncached(&r, &f))
                .unwrap_or_default();
            return match read_sheet(source, n, &r, log)? {
                SheetResult::Read(mut sheet) => {
                    sheet.tally.set_uncached(tally);
                    finish_sheet(log, &sheet, n, None);
                    Ok(())
                }
                SheetResult::Empty(why) => empty_sheet(source, n, &tally.explain(why), opts, log),
            };
        }
    };
    drop(range);
    sheet.tally.set_uncached(head_tally);
    let mut rest = Rest::new(&sheet);
    let mut next = pending;
    while let Some((c, uncached)) = next {
        if uncached {
            let (r, col) = c.get_position();
            sheet.tally.uncached(a1(r, col));
        }
        rest.put(&c, &mut sheet, log, n)?;
        next = next_cell(&mut cells).map_err(corrupt)?;
    }
    rest.finish(sheet, n, log);
    Ok(())
}

/// The streamed part of a sheet.
struct Rest {
    targets: BTreeMap<u32, Target>,
    /// The row after the last sample (absolute, 0-based).
    last: u32,
    /// The row of the last cell streamed (absolute, 0-based; the data's first row
    /// before any).
    row: u32,
    /// The first cell with a value in a column that has no channel.
    unheaded: Option<String>,
    /// Text cells of label channels (by `Log::labels` index): (sample, text).
    label_cells: BTreeMap<usize, Vec<(usize, String)>>,
    /// Text in a column the first rows left blank (by `Log::channels` index).
    late_text: BTreeMap<usize, Vec<(usize, String)>>,
}

impl Rest {
    fn new(sheet: &Sheet) -> Rest {
        let numbers =
            (sheet.cols.iter().enumerate()).map(|(i, &c)| (c, Target::Number(sheet.first + i)));
        let labels = (sheet.label_cols.iter().enumerate())
            .map(|(j, &c)| (c, Target::Label(sheet.first_label + j)));
        Rest {
            targets: numbers.chain(labels).collect(),
            last: sheet.data_row + sheet.rows as u32,
            row: sheet.data_row,
            unheaded: None,
            label_cells: BTreeMap::new(),
            late_text: BTreeMap::new(),
        }
    }

    /// One cell past the first rows into its channel.
    fn put(
        &mut self,
        c: &calamine::Cell<Data>,
        sheet: &mut Sheet,
        log: &mut Log,
        n: &str,
    ) -> anyhow::Result<()> {
        let (r, col) = c.get_position();
        // Past the first rows the cells must come in row order (as the format
        // requires): a row above the last one would land on the wrong sample, and one
        // above the data rows would index before the first (fuzzing found the
        // wrapped index sizing a channel to 4 G samples).
        if r < self.row {
            bail!(
                "{}: sheet \"{n}\": cell {} comes after row {}: the rows are out of order; the file is corrupt",
                log.source,
                a1(r, col),
                u64::from(self.row) + 1
            );
        }
        self.row = r;
        let at = (r - sheet.data_row) as usize;
        let i = match self.targets.get(&col) {
            Some(Target::Number(i)) => *i,
            Some(Target::Label(j)) => {
                if let Some(t) = label_text(c.get_value()) {
                    self.label_cells.entry(*j).or_default().push((at, t));
                    self.last = self.last.max(r + 1);
                }
                return Ok(());
            }
            None => {
                if self.unheaded.is_none() && !matches!(cell(c.get_value()), Cell::Blank) {
                    self.unheaded = Some(a1(r, col));
                }
                return Ok(());
            }
        };
        let v = match cell(c.get_value()) {
            Cell::Blank => return Ok(()),
            Cell::Num(v) => v,
            Cell::Date { days, dated } => {
                sheet_dated(log, i, dated);
                days * 86_400.0
            }
            Cell::Bool => {
                sheet.tally.boolean(a1(r, col), &log.channels[i].name);
                return Ok(());
            }
            Cell::Bad(v) if sheet.unknown[i - sheet.first] => {
                self.late_text.entry(i).or_default().push((at, v));
                self.last = self.last.max(r + 1);
                return Ok(());
            }
            Cell::Bad(v) => bail!(
                "{}: sheet \"{n}\", cell {} (channel \"{}\"): expected a number, found {}",
                log.source,
                a1(r, col),
                log.channels[i].name,
                crate::input::quote(&v)
            ),
        };
        let vals = &mut log.channels[i].values;
        if vals.len() < at {
            vals.resize(at, f64::NAN);
        }
        vals.push(v);
        self.last = self.last.max(r + 1);
        Ok(())
    }

    /// Every channel of the sheet to one length; late text columns into labels.
    fn finish(self, sheet: Sheet, n: &str, log: &mut Log) {
        if let Some(at) = self.unheaded {
            log.warnings.push(format!(
                "{}: sheet \"{n}\": values from cell {at} on lie in a column with no header and no value in the first {HEAD_ROWS} rows; ignored",
                log.source
            ));
        }
        let rows = (self.last - sheet.data_row) as usize;
        for (j, cells) in self.label_cells {
            let l = &mut log.labels[j].labels;
            let head: Vec<(usize, String)> = (l.iter().enumerate())
                .filter_map(|(i, t)| t.map(|t| (i, t.to_string())))
                .collect();
            *l = Labels::from_cells(rows, head.into_iter().chain(cells));
        }
        finish_sheet(log, &sheet, n, Some(rows));
        for (i, texts) in self.late_text.into_iter().rev() {
            let ch = log.channels.remove(i);
            let w = labels::late_text_warning(&log.source, &ch.name, &texts);
            log.warnings.push(w);
            let l = labels::from_column(ch.name, ch.group, &ch.values, texts, ch.properties);
            log.labels.push(l);
        }
    }
}
