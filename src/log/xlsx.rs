//! Spreadsheets (.xlsx, .xlsm, .xls, .ods) into a [`Log`] with calamine.
//!
//! Every sheet, or only `--sheet NAME`; each channel's group is its sheet. In each
//! sheet the first row of numbers is the data (rows above it with numbers where the
//! data has numbers and text only in text columns are data too); the row above it
//! is the header (or a units row with the header above it). Text columns (an
//! `Event` column, a column of TRUE/FALSE) are label channels; a boolean in a number
//! column and a formula cell without a cached value are blanks, counted in a
//! warning naming the first cell (.xls: only a formula whose result is missing; a
//! BIFF formula always stores a number result). Excel date/time cells become seconds since the
//! column's first value, the first date-time kept as the start time. Errors name
//! the cell in A1 form (calamine counts rows and columns from 0): `cells`, `sheet`
//! (the layout and one sheet's columns), `stream` (.xlsx past the first rows).

use std::collections::BTreeMap;
use std::io::Cursor;

use anyhow::bail;
use calamine::{Ods, Reader, Xls, Xlsx};

use super::{Log, LogFormat, ReadOptions};

mod cells;
pub mod props;
mod sheet;
mod stream;

use sheet::{SheetResult, Tally, finish_sheet, read_sheet};
use stream::streamed;

/// A cell's position in A1 form from calamine's 0-based (row, column).
pub fn a1(row: u32, col: u32) -> String {
    let mut c = col + 1;
    let mut letters = Vec::new();
    while c > 0 {
        let r = (c - 1) % 26;
        letters.push(b'A' + r as u8);
        c = (c - 1) / 26;
    }
    letters.reverse();
    format!("{}{}", String::from_utf8_lossy(&letters), row + 1)
}

/// A column's letters (A, B, ..., AA).
pub(super) fn letters(col: u32) -> String {
    let s = a1(0, col);
    s.trim_end_matches('1').to_string()
}

/// Reads a workbook held in memory.
pub fn read(
    bytes: &[u8],
    source: &str,
    format: LogFormat,
    opts: &ReadOptions,
) -> anyhow::Result<Log> {
    read_from(Cursor::new(bytes), source, format, opts)
}

/// Reads a workbook from a seekable reader (a file: the workbook is not held in memory).
/// An .xlsx's document properties ([`props`]) go into `Log.properties`.
pub fn read_from<RS: std::io::Read + std::io::Seek>(
    mut cur: RS,
    source: &str,
    format: LogFormat,
    opts: &ReadOptions,
) -> anyhow::Result<Log> {
    let what = match format {
        LogFormat::Xls => "xls workbook",
        LogFormat::Ods => "ods spreadsheet",
        _ => "xlsx workbook",
    };
    let bad =
        |e: String| anyhow::anyhow!("{source}: not a readable {what} (corrupt or truncated?): {e}");
    let mut log = Log {
        source: source.to_string(),
        format,
        channels: Vec::new(),
        labels: Vec::new(),
        start_time: None,
        properties: BTreeMap::new(),
        warnings: Vec::new(),
    };
    let names = match format {
        LogFormat::Xls => {
            let wb = calamine::open_workbook_from_rs::<Xls<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            ranges(wb, opts, source, &mut log)?
        }
        LogFormat::Ods => {
            let wb = calamine::open_workbook_from_rs::<Ods<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            ranges(wb, opts, source, &mut log)?
        }
        _ => {
            let (props, warning) = props::core_properties(&mut cur);
            log.properties.extend(props);
            log.warnings
                .extend(warning.map(|w| format!("{source}: {w}")));
            cur.rewind()
                .map_err(|e| anyhow::anyhow!("cannot read the log '{source}': {e}"))?;
            let wb = calamine::open_workbook_from_rs::<Xlsx<_>, _>(cur)
                .map_err(|e| bad(e.to_string()))?;
            streamed(wb, opts, source, &mut log)?
        }
    };
    if log.channels.is_empty() {
        bail!(
            "{source}: no data: no sheet holds a column of numbers (sheets: {})",
            names.join(", ")
        );
    }
    Ok(log)
}

/// The sheets to read: `--sheet` (which must exist) or every one.
pub(super) fn wanted(
    names: &[String],
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>> {
    let list: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    log.properties.insert("sheets".into(), list.join(", "));
    match &opts.sheet {
        Some(s) if !names.iter().any(|n| n == s) => {
            bail!(
                "{source}: no sheet \"{s}\" (the workbook has: {})",
                list.join(", ")
            )
        }
        Some(s) => Ok(vec![s.clone()]),
        None => Ok(names.to_vec()),
    }
}

pub(super) fn empty_sheet(
    source: &str,
    name: &str,
    why: &str,
    opts: &ReadOptions,
    log: &mut Log,
) -> anyhow::Result<()> {
    if opts.sheet.is_some() {
        bail!("{source}: sheet \"{name}\" {why}");
    }
    log.warnings
        .push(format!("{source}: sheet \"{name}\" {why}; skipped"));
    Ok(())
}

/// Whole sheets as ranges (.xls, .ods).
fn ranges<R, RS>(
    mut wb: R,
    opts: &ReadOptions,
    source: &str,
    log: &mut Log,
) -> anyhow::Result<Vec<String>>
where
    R: Reader<RS>,
    RS: std::io::Read + std::io::Seek,
    R::Error: std::fmt::Display,
{
    let names = wb.sheet_names();
    for n in wanted(&names, opts, source, log)? {
        let r = wb.worksheet_range(&n).map_err(|e| {
            anyhow::anyhow!("{source}: sheet \"{n}\" cannot be read (corrupt?): {e}")
        })?;
        // The formulas are a range of their own (text, same absolute positions);
        // a sheet whose formulas cannot be listed is read without the count.
        let tally = wb
            .worksheet_formula(&n)
            .map(|f| uncached(&r, &f))
            .unwrap_or_default();
        match read_sheet(source, &n, &r, log)? {
            SheetResult::Read(mut sheet) => {
                sheet.tally.set_uncached(tally);
                finish_sheet(log, &sheet, &n, None)
            }
            SheetResult::Empty(why) => {
                empty_sheet(source, &n, &tally.explain(why), opts, log)?;
            }
        }
    }
    Ok(names)
}

/// The formula cells of `formulas` whose value in `values` (same absolute
/// positions) is missing or empty: formulas without a cached value (.ods: no
/// `office:value`; .xls: a string result without its STRING record). A calculated
/// empty text (`=IF(A1>0;A1;"")`) has a value and is not counted. An .xls formula
/// always stores a number result, so a never-calculated numeric formula there
/// reads as whatever number its writer stored (often 0) and cannot be told apart.
fn uncached(values: &calamine::Range<calamine::Data>, formulas: &calamine::Range<String>) -> Tally {
    let mut tally = Tally::default();
    let Some((r0, c0)) = formulas.start() else {
        return tally;
    };
    for (r, c, f) in formulas.used_cells() {
        let at = (r0 + r as u32, c0 + c as u32);
        let missing = matches!(values.get_value(at), None | Some(calamine::Data::Empty));
        if !f.trim().is_empty() && missing {
            tally.uncached(a1(at.0, at.1));
        }
    }
    tally
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a1_names_count_from_one_and_letters_roll_over() {
        assert_eq!(a1(0, 0), "A1");
        assert_eq!(a1(16, 3), "D17");
        assert_eq!(a1(0, 25), "Z1");
        assert_eq!(a1(9, 26), "AA10");
        assert_eq!(a1(0, 701), "ZZ1");
        assert_eq!(a1(0, 702), "AAA1");
    }

    fn book(f: impl FnOnce(&mut rust_xlsxwriter::Worksheet)) -> Vec<u8> {
        let mut wb = rust_xlsxwriter::Workbook::new();
        let ws = wb.add_worksheet().set_name("Log").unwrap();
        f(ws);
        wb.save_to_buffer().unwrap()
    }

    /// The workbook with every formula's cached value taken out (never calculated).
    fn uncached(bytes: &[u8]) -> Vec<u8> {
        sheet_xml_edited(bytes, |x| x.replace("</f><v>0</v>", "</f>"))
    }

    /// The workbook with `f` applied to every worksheet's XML.
    fn sheet_xml_edited(bytes: &[u8], f: impl Fn(String) -> String) -> Vec<u8> {
        use std::io::{Read, Write};
        let mut zin = zip::ZipArchive::new(Cursor::new(bytes)).unwrap();
        let mut out = zip::ZipWriter::new(Cursor::new(Vec::new()));
        for i in 0..zin.len() {
            let mut m = zin.by_index(i).unwrap();
            let mut data = Vec::new();
            m.read_to_end(&mut data).unwrap();
            let name = m.name().unwrap().to_string();
            if name.starts_with("xl/worksheets/") {
                data = f(String::from_utf8(data).unwrap()).into_bytes();
            }
            out.start_file(name, zip::write::SimpleFileOptions::default())
                .unwrap();
            out.write_all(&data).unwrap();
        }
        out.finish().unwrap().into_inner()
    }

    /// Fuzzing (issue 18, xlsx target, session 8) found a workbook whose rows come
    /// out of order past the first 200: a cell above the data rows wrapped the
    /// streamed sample index to ~4e9 and the channel's allocation aborted the
    /// process. Here a 300-row log (header in row 1) with its row 300 renumbered to
    /// row 1 (above the data) and, separately, to row 5 (after row 299: it would land
    /// on the wrong sample) is refused naming the sheet, the cell and the row it
    /// follows; the book unedited reads its 299 samples.
    #[test]
    fn rows_out_of_order_past_the_first_rows_are_an_error_not_an_allocation() {
        let bytes = book(|ws| {
            ws.write_string(0, 0, "Time").unwrap();
            ws.write_string(0, 1, "P [bar]").unwrap();
            for r in 1..300u32 {
                ws.write_number(r, 0, f64::from(r)).unwrap();
                ws.write_number(r, 1, 10.0 * f64::from(r)).unwrap();
            }
        });
        let log = read(&bytes, "t.xlsx", LogFormat::Xlsx, &ReadOptions::default()).unwrap();
        assert_eq!(log.channels[1].values.len(), 299);
        for (to, after) in [(1, 299), (5, 299)] {
            let moved = sheet_xml_edited(&bytes, |x| {
                assert!(x.contains(r#"<row r="300""#) && x.contains(r#"<c r="B300""#));
                x.replace(r#"<row r="300""#, &format!(r#"<row r="{to}""#))
                    .replace(r#"<c r="A300""#, &format!(r#"<c r="A{to}""#))
                    .replace(r#"<c r="B300""#, &format!(r#"<c r="B{to}""#))
            });
            let e = read(&moved, "t.xlsx", LogFormat::Xlsx, &ReadOptions::default())
                .unwrap_err()
                .to_string();
            assert_eq!(
                e,
                format!(
                    "t.xlsx: sheet \"Log\": cell A{to} comes after row {after}: the rows are out of order; the file is corrupt"
                )
            );
        }
        // The fuzzer's own input (kept in the fuzz corpus): an error, not an abort.
        let found =
            include_bytes!("../../fuzz/corpus/xlsx/crash-7a501b7265c19523ab864e949b72f0540e3868d1");
        let e = read(
            found,
            "crash.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("out of order"), "{e}");
    }

    #[test]
    fn labels_booleans_and_uncached_formulas_are_kept_or_counted_never_silent() {
        // Rows 1..=300 (past the 200 head rows): Time, P [bar] (TRUE in rows 5 and
        // 250), Event ("start" in row 1, so the first data row carries text),
        // Valve (TRUE/FALSE throughout: a label), Twice (a formula without a
        // cached value in rows 10 and 260), Note (blank until "pause" in row 280).
        let bytes = uncached(&book(|ws| {
            for (c, h) in ["Time", "P [bar]", "Event", "Valve", "Twice", "Note"]
                .iter()
                .enumerate()
            {
                ws.write(0, c as u16, *h).unwrap();
            }
            for r in 1..=300u32 {
                ws.write(r, 0, f64::from(r)).unwrap();
                if r == 5 || r == 250 {
                    ws.write(r, 1, true).unwrap();
                } else {
                    ws.write(r, 1, f64::from(r) * 2.0).unwrap();
                }
                ws.write(r, 3, r % 2 == 0).unwrap();
                if r == 10 || r == 260 {
                    ws.write_formula(r, 4, "=A2*2").unwrap();
                } else {
                    ws.write(r, 4, 1.0).unwrap();
                }
            }
            ws.write(1, 2, "start").unwrap();
            ws.write(150, 2, "dump, fast").unwrap();
            ws.write(280, 5, "pause").unwrap();
        }));
        let log = read(&bytes, "t.xlsx", LogFormat::Xlsx, &ReadOptions::default()).unwrap();
        let names: Vec<&str> = log.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Time", "P [bar]", "Twice"]);
        let p = &log.channels[1].values;
        assert_eq!((p.len(), p[0], p[3], p[299]), (300, 2.0, 8.0, 600.0));
        assert!(p[4].is_nan() && p[249].is_nan(), "booleans are blanks");
        let tw = &log.channels[2].values;
        assert!(tw[9].is_nan() && tw[259].is_nan() && tw[8] == 1.0);
        let labels: Vec<(&str, usize, Option<&str>)> = log
            .labels
            .iter()
            .map(|l| (l.name.as_str(), l.labels.filled(), l.labels.get(149)))
            .collect();
        assert_eq!(
            labels,
            [
                ("Event", 2, Some("dump, fast")),
                ("Valve", 300, Some("TRUE")),
                ("Note", 1, None)
            ]
        );
        assert_eq!(log.labels[2].labels.get(279), Some("pause"));
        let w = log.warnings.join("\n");
        assert!(w.contains("sheet \"Log\": 2 boolean cell(s) (TRUE/FALSE) in number columns read as blanks, the first at B6 (channel \"P [bar]\")"), "{w}");
        assert!(w.contains("sheet \"Log\": 2 formula cell(s) without a cached value (never calculated: open and save the file in a spreadsheet program) read as blanks, the first at E11"), "{w}");
        assert!(
            w.contains(
                "column \"Note\": blank in the first rows, then text (\"pause\" at sample 279)"
            ),
            "{w}"
        );
    }

    /// An .ods spreadsheet (a zip of `mimetype`, the manifest and `content.xml`)
    /// whose sheets are (name, rows), each row the XML of its cells.
    fn ods(sheets: &[(&str, Vec<String>)]) -> Vec<u8> {
        use std::io::Write;
        let ns = r#"xmlns:office="urn:oasis:names:tc:opendocument:xmlns:office:1.0" xmlns:table="urn:oasis:names:tc:opendocument:xmlns:table:1.0" xmlns:text="urn:oasis:names:tc:opendocument:xmlns:text:1.0""#;
        let tables: String = sheets
            .iter()
            .map(|(name, rows)| {
                let rows: String = rows
                    .iter()
                    .map(|r| format!("<table:table-row>{r}</table:table-row>"))
                    .collect();
                format!(r#"<table:table table:name="{name}">{rows}</table:table>"#)
            })
            .collect();
        let content = format!(
            r#"<?xml version="1.0" encoding="UTF-8"?><office:document-content {ns} office:version="1.2"><office:body><office:spreadsheet>{tables}</office:spreadsheet></office:body></office:document-content>"#
        );
        let manifest = r#"<?xml version="1.0" encoding="UTF-8"?><manifest:manifest xmlns:manifest="urn:oasis:names:tc:opendocument:xmlns:manifest:1.0" manifest:version="1.2"><manifest:file-entry manifest:full-path="/" manifest:media-type="application/vnd.oasis.opendocument.spreadsheet"/><manifest:file-entry manifest:full-path="content.xml" manifest:media-type="text/xml"/></manifest:manifest>"#;
        let mut z = zip::ZipWriter::new(Cursor::new(Vec::new()));
        let stored = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Stored);
        for (name, body) in [
            ("mimetype", "application/vnd.oasis.opendocument.spreadsheet"),
            ("META-INF/manifest.xml", manifest),
            ("content.xml", content.as_str()),
        ] {
            z.start_file(name, stored).unwrap();
            z.write_all(body.as_bytes()).unwrap();
        }
        z.finish().unwrap().into_inner()
    }

    fn ods_text(s: &str) -> String {
        format!(
            r#"<table:table-cell office:value-type="string"><text:p>{s}</text:p></table:table-cell>"#
        )
    }

    fn ods_num(v: f64) -> String {
        format!(r#"<table:table-cell office:value-type="float" office:value="{v}"/>"#)
    }

    /// .ods: a boolean in a number column and formulas without a cached value (no
    /// `office:value`, as a program that writes formulas without calculating them
    /// leaves them) are blanks counted in a warning naming the first cell, like
    /// .xlsx; a formula whose cached value is an empty text is calculated, and a
    /// blank that is not counted. A sheet holding only uncached formulas is skipped
    /// with a warning that says so.
    /// The sheet "Log" both formats' tests write: P = 10 t with the boolean of t = 3
    /// (row 4) a blank; Twice = 2 t where cached, blank in rows 3 and 5 (uncached) and
    /// 6 (an empty text result), and the two warnings naming B4 and C3. Returns the
    /// warnings joined for the caller's own checks.
    fn booleans_and_uncached_checked(log: &Log, name: &str) -> String {
        let names: Vec<&str> = log.channels.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["Time", "P [bar]", "Twice"]);
        let show = |v: &[f64]| format!("{v:?}");
        assert_eq!(
            show(&log.channels[1].values),
            "[10.0, 20.0, NaN, 40.0, 50.0]"
        );
        assert_eq!(show(&log.channels[2].values), "[2.0, NaN, 6.0, NaN, NaN]");
        let w = log.warnings.join("\n");
        assert!(w.contains(&format!("{name}: sheet \"Log\": 1 boolean cell(s) (TRUE/FALSE) in number columns read as blanks, the first at B4 (channel \"P [bar]\")")), "{w}");
        assert!(w.contains(&format!("{name}: sheet \"Log\": 2 formula cell(s) without a cached value (never calculated: open and save the file in a spreadsheet program) read as blanks, the first at C3")), "{w}");
        w
    }

    #[test]
    fn ods_booleans_and_uncached_formulas_are_counted_blanks_naming_the_first_cell() {
        let formula = r#"table:formula="of:=[.A2]*2""#;
        let mut rows = vec![[ods_text("Time"), ods_text("P [bar]"), ods_text("Twice")].concat()];
        for t in 1..=5 {
            let p = if t == 3 {
                r#"<table:table-cell office:value-type="boolean" office:boolean-value="true"/>"#
                    .to_string()
            } else {
                ods_num(10.0 * f64::from(t))
            };
            let twice = match t {
                2 | 4 => format!("<table:table-cell {formula}/>"),
                5 => format!(
                    r#"<table:table-cell {formula} office:value-type="string" office:string-value=""/>"#
                ),
                _ => format!(
                    r#"<table:table-cell {formula} office:value-type="float" office:value="{}"/>"#,
                    2 * t
                ),
            };
            rows.push([ods_num(f64::from(t)), p, twice].concat());
        }
        let calc = vec![format!(
            "<table:table-cell {formula}/><table:table-cell {formula}/>"
        )];
        let bytes = ods(&[("Log", rows), ("Calc", calc)]);
        let log = read(&bytes, "t.ods", LogFormat::Ods, &ReadOptions::default()).unwrap();
        let w = booleans_and_uncached_checked(&log, "t.ods");
        assert!(w.contains("t.ods: sheet \"Calc\" is empty (2 formula cell(s) without a cached value, the first at A1: never calculated; open and save the file in a spreadsheet program); skipped"), "{w}");
        assert_eq!(log.warnings.len(), 3, "{w}");
    }

    /// BIFF8 records: type, length, data.
    fn biff(out: &mut Vec<u8>, typ: u16, data: &[u8]) {
        out.extend(typ.to_le_bytes());
        out.extend((data.len() as u16).to_le_bytes());
        out.extend(data);
    }

    /// A cell record's row, column and format index (0).
    fn at(row: u16, col: u16) -> Vec<u8> {
        [row.to_le_bytes(), col.to_le_bytes(), [0, 0]].concat()
    }

    /// An .xls workbook (a compound file whose `Workbook` stream holds BIFF8
    /// records) of one sheet "Log" whose cell records `cells` writes.
    fn xls(cells: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
        use std::io::Write;
        let bof = |dt: u16| [&0x0600u16.to_le_bytes()[..], &dt.to_le_bytes(), &[0; 12]].concat();
        let mut s = Vec::new();
        biff(&mut s, 0x0809, &bof(0x0005)); // BOF: workbook globals
        let sheet_at = s.len() + 4;
        // BoundSheet8: the sheet's BOF offset (patched below), visible worksheet,
        // its name as a short 8-bit string.
        biff(&mut s, 0x0085, &[&[0u8; 6][..], &[3, 0], b"Log"].concat());
        biff(&mut s, 0x000A, &[]); // EOF
        let pos = s.len() as u32;
        s[sheet_at..sheet_at + 4].copy_from_slice(&pos.to_le_bytes());
        biff(&mut s, 0x0809, &bof(0x0010)); // BOF: worksheet
        cells(&mut s);
        biff(&mut s, 0x000A, &[]);
        let mut cfb = cfb::CompoundFile::create(Cursor::new(Vec::new())).unwrap();
        cfb.create_stream("Workbook")
            .unwrap()
            .write_all(&s)
            .unwrap();
        cfb.flush().unwrap();
        cfb.into_inner().into_inner()
    }

    /// .xls: a BoolErr boolean in a number column, and FORMULA records without a
    /// cached value (a text result whose STRING record is missing: calamine has no
    /// value for the cell) are counted blanks naming the first cell, like .xlsx; a
    /// formula whose result is an empty text (result type 3) has a value and is
    /// not counted. A BIFF formula always stores a number result, so a numeric
    /// formula never calculated cannot be told from a calculated one.
    #[test]
    fn xls_booleans_and_uncached_formulas_are_counted_blanks_naming_the_first_cell() {
        let bytes = xls(|s| {
            for (c, h) in ["Time", "P [bar]", "Twice"].iter().enumerate() {
                let label = [
                    &at(0, c as u16)[..],
                    &(h.len() as u16).to_le_bytes(),
                    &[0],
                    h.as_bytes(),
                ]
                .concat();
                biff(s, 0x0204, &label);
            }
            // PtgInt 2: the formula "2" (its text is all the reader needs).
            let tokens = [3u8, 0, 0x1E, 2, 0];
            for t in 1..=5u16 {
                biff(
                    s,
                    0x0203,
                    &[&at(t, 0)[..], &f64::from(t).to_le_bytes()].concat(),
                );
                if t == 3 {
                    biff(s, 0x0205, &[&at(t, 1)[..], &[1, 0]].concat()); // TRUE
                } else {
                    biff(
                        s,
                        0x0203,
                        &[&at(t, 1)[..], &(10.0 * f64::from(t)).to_le_bytes()].concat(),
                    );
                }
                let result: [u8; 8] = match t {
                    2 | 4 => [0, 0, 0, 0, 0, 0, 0xFF, 0xFF], // text, STRING record left out
                    5 => [3, 0, 0, 0, 0, 0, 0xFF, 0xFF],     // an empty text
                    _ => (2.0 * f64::from(t)).to_le_bytes(),
                };
                let formula = [&at(t, 2)[..], &result, &[0; 6], &tokens].concat();
                biff(s, 0x0006, &formula);
            }
        });
        let log = read(&bytes, "t.xls", LogFormat::Xls, &ReadOptions::default()).unwrap();
        let w = booleans_and_uncached_checked(&log, "t.xls");
        assert_eq!(log.warnings.len(), 2, "{w}");
    }

    #[test]
    fn header_units_dates_and_blanks() {
        let bytes = book(|ws| {
            ws.write(0, 0, "Test 7").unwrap();
            ws.write(2, 0, "Time").unwrap();
            ws.write(2, 1, "Lift Piston [bar]").unwrap();
            let fmt = rust_xlsxwriter::Format::new().set_num_format("yyyy-mm-dd hh:mm:ss.000");
            // 45413.5 is 2024-05-01 12:00; plus 0.5 s.
            ws.write_number_with_format(3, 0, 45413.5, &fmt).unwrap();
            ws.write_number_with_format(4, 0, 45413.5 + 0.5 / 86_400.0, &fmt)
                .unwrap();
            ws.write(3, 1, 12.5).unwrap();
        });
        let log = read(&bytes, "t.xlsx", LogFormat::Xlsx, &ReadOptions::default()).unwrap();
        assert_eq!(log.channels.len(), 2);
        assert_eq!(log.channels[1].unit.as_deref(), Some("bar"));
        assert_eq!(log.channels[1].group.as_deref(), Some("Log"));
        assert_eq!(log.channels[1].values[0], 12.5);
        assert!(log.channels[1].values[1].is_nan());
        let t = &log.channels[0].values;
        assert!((t[1] - 0.5).abs() < 1e-6, "{t:?}");
        assert_eq!(log.start_time.as_deref(), Some("2024-05-01T12:00:00.000"));
        assert_eq!(log.channels[0].properties["first_row"], "4");
    }

    #[test]
    fn a_text_cell_is_named_in_a1_form() {
        let bytes = book(|ws| {
            ws.write(0, 0, "Time").unwrap();
            ws.write(0, 3, "Lift Piston").unwrap();
            for r in 1..20 {
                ws.write(r, 0, f64::from(r)).unwrap();
                ws.write(r, 3, 1.0).unwrap();
            }
            ws.write(16, 3, "n/a").unwrap();
        });
        let e = read(
            &bytes,
            "run03.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "run03.xlsx: sheet \"Log\", cell D17 (channel \"Lift Piston\"): expected a number, found \"n/a\""
        );
    }

    #[test]
    fn long_sheets_stream_past_the_head_rows_with_dates_blanks_and_cell_errors() {
        // 500 samples (more than HEAD_ROWS): time as Excel date-times 0.1 s apart from
        // 2024-05-01 12:00, P = i, a blank P at sample 300 and trailing blank rows.
        let make = |bad: bool| {
            book(|ws| {
                let fmt = rust_xlsxwriter::Format::new().set_num_format("yyyy-mm-dd hh:mm:ss.000");
                ws.write(0, 0, "Time").unwrap();
                ws.write(0, 1, "P [bar]").unwrap();
                for i in 0..500u32 {
                    ws.write_number_with_format(
                        i + 1,
                        0,
                        45413.5 + f64::from(i) * 0.1 / 86_400.0,
                        &fmt,
                    )
                    .unwrap();
                    if i != 300 {
                        ws.write(i + 1, 1, f64::from(i)).unwrap();
                    }
                }
                ws.write_blank(600, 1, &rust_xlsxwriter::Format::new().set_bold())
                    .unwrap();
                if bad {
                    ws.write(451, 1, "over").unwrap();
                }
            })
        };
        let log = read(
            &make(false),
            "long.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap();
        let (t, p) = (&log.channels[0].values, &log.channels[1].values);
        assert_eq!((t.len(), p.len()), (500, 500));
        assert!((t[499] - 49.9).abs() < 1e-6, "{}", t[499]);
        assert_eq!(p[299], 299.0);
        assert!(p[300].is_nan());
        assert_eq!(p[499], 499.0);
        assert_eq!(log.start_time.as_deref(), Some("2024-05-01T12:00:00.000"));
        let e = read(
            &make(true),
            "long.xlsx",
            LogFormat::Xlsx,
            &ReadOptions::default(),
        )
        .unwrap_err()
        .to_string();
        assert_eq!(
            e,
            "long.xlsx: sheet \"Log\", cell B452 (channel \"P [bar]\"): expected a number, found \"over\""
        );
    }
}
