//! Delimited text logs (.csv, .tsv, .txt) into a [`Log`].
//!
//! Detected from the first lines: the delimiter (tab, `;`, `,`, `|` or runs of
//! spaces), a decimal comma, comment lines (`#`, `%`, `//`), preamble lines, a
//! header row (or none: columns are named `column 1`, `column 2`, ...) and a units
//! row under it. Units in headers (`Lift Piston [bar]`) are kept as labels.
//! Columns of clock times or date-times (`12:00:01.5`, `2024-05-01 12:00:00`) become
//! seconds since their first value, the first value kept as the start time.
//! Values are f64 as written (no unit conversion here); blanks are NaN. Large files
//! are parsed in parallel chunks (rayon).

use std::collections::BTreeMap;

use anyhow::bail;
use rayon::prelude::*;

use super::{Channel, Log, LogFormat, ReadOptions, XAxis, split_unit};

pub(crate) mod fields;
mod sniff;

use fields::*;
pub(crate) use fields::{days_from_civil, iso, time_of_day_text};
use sniff::*;

/// Where a data line went wrong.
#[derive(Debug)]
enum LineErr {
    Bad {
        col: usize,
        value: String,
    },
    TooMany {
        found: usize,
    },
    /// A quote opened on this line is not closed before the line ends.
    Quote,
}

struct Ctx<'a> {
    delim: Delim,
    comma: bool,
    kinds: &'a [Kind],
}

/// The text cells of label columns (and of unknown columns that hold text):
/// (column, row, text as written, unquoted).
type Texts = Vec<(usize, usize, Vec<u8>)>;

/// The parsed columns (NaN for blanks and text) and the text cells.
type Parsed = (Vec<Vec<f64>>, Texts);

/// Where a chunk's fields go: its rows of every column, and the text cells.
struct Sink<'c> {
    cols: Vec<&'c mut [f64]>,
    texts: Texts,
}

/// Puts field `f` of column `k` into row `row`: a number into `cols`, the text of a
/// label column (or of an unknown one) into `texts`; text in a number column is
/// an error.
#[inline]
fn put_field(f: &[u8], ctx: &Ctx, k: usize, row: usize, sink: &mut Sink) -> Result<(), LineErr> {
    let kind = ctx.kinds[k];
    if kind == Kind::Text {
        let t = unquote(f);
        if !t.is_empty() {
            sink.texts.push((k, row, t));
        }
        return Ok(());
    }
    sink.cols[k][row] = match classify(f, ctx.comma, kind) {
        Field::Blank => f64::NAN,
        Field::Num(v) | Field::Clock(v) => v,
        Field::Bad if kind == Kind::Unknown => {
            sink.texts.push((k, row, unquote(f)));
            f64::NAN
        }
        Field::Bad => {
            return Err(LineErr::Bad {
                col: k,
                value: String::from_utf8_lossy(trim(f)).into_owned(),
            });
        }
    };
    Ok(())
}

/// Parses one data line into row `row` of `cols` (columns left out stay NaN).
#[inline]
fn parse_line(line: &[u8], ctx: &Ctx, row: usize, sink: &mut Sink) -> Result<(), LineErr> {
    let n = sink.cols.len();
    let mut k = 0;
    let mut put = |k: usize, f: &[u8]| -> Result<(), LineErr> {
        if k >= n {
            if trim(f).is_empty() {
                return Ok(());
            }
            return Err(LineErr::TooMany { found: k + 1 });
        }
        put_field(f, ctx, k, row, sink)
    };
    match ctx.delim {
        Delim::Byte(d) => {
            // A plain byte loop: fields are short, so this beats a memchr call per field.
            let mut from = 0;
            for (i, &b) in line.iter().enumerate() {
                if b == d {
                    put(k, &line[from..i])?;
                    from = i + 1;
                    k += 1;
                }
            }
            put(k, &line[from..])?;
        }
        Delim::Whitespace => {
            for f in line
                .split(|b| *b == b' ' || *b == b'\t')
                .filter(|f| !f.is_empty())
            {
                put(k, f)?;
                k += 1;
            }
        }
    }
    Ok(())
}

/// Parses the lines of `region` (starting at byte `base` of the file) into the
/// rows of `cols` (NaN-filled, at least one row per line); returns the rows used.
fn parse_region(
    region: &[u8],
    base: usize,
    ctx: &Ctx,
    sink: &mut Sink,
) -> Result<usize, (usize, LineErr)> {
    let Delim::Byte(d) = ctx.delim else {
        return parse_lines(region, base, ctx, sink);
    };
    let n = sink.cols.len();
    let len = region.len();
    // A delimiter that a number can hold keeps to the two-step path.
    let fused = !matches!(d, b'0'..=b'9' | b'.' | b'-');
    let (mut pos, mut row) = (0, 0);
    while pos < len {
        let b0 = region[pos];
        // Lines that start unusually (blank, comment, leading blank) take the general path.
        if matches!(b0, b'\n' | b'\r' | b'#' | b'%' | b'/' | b' ' | b'\t') {
            let end = memchr::memchr(b'\n', &region[pos..]).map_or(len, |i| pos + i);
            let mut line = &region[pos..end];
            if line.last() == Some(&b'\r') {
                line = &line[..line.len() - 1];
            }
            let t = trim(line);
            if !t.is_empty() && !is_comment(t) {
                parse_line(line, ctx, row, sink).map_err(|e| (base + pos, e))?;
                row += 1;
            }
            pos = end + 1;
            continue;
        }
        // One pass over the line: split at the delimiter, parse numbers directly.
        let start = pos;
        let mut k = 0;
        let mut from = pos;
        loop {
            // A number field parsed in the same pass that finds its end.
            if fused
                && k < n
                && matches!(ctx.kinds[k], Kind::Number | Kind::Unknown)
                && let Some((v, used)) = decimal_prefix(&region[from..])
            {
                let e = from + used;
                let next = match region.get(e) {
                    None => Some(len),
                    Some(&b) if b == d || b == b'\n' => Some(e),
                    Some(b'\r') if matches!(region.get(e + 1), None | Some(b'\n')) => {
                        Some((e + 1).min(len))
                    }
                    _ => None,
                };
                if let Some(i) = next {
                    sink.cols[k][row] = v;
                    k += 1;
                    from = i + 1;
                    if i >= len || region[i] == b'\n' {
                        break;
                    }
                    continue;
                }
            }
            let mut i = from;
            while i < len && region[i] != d && region[i] != b'\n' {
                i += 1;
            }
            let at_end = i >= len || region[i] == b'\n';
            let mut f = &region[from..i];
            if at_end && f.last() == Some(&b'\r') {
                f = &f[..f.len() - 1];
            }
            if k < n {
                let kind = ctx.kinds[k];
                let fast = if matches!(kind, Kind::Number | Kind::Unknown) {
                    decimal(f).or_else(|| fast_float2::parse(f).ok().map(crate::log::mark_nan))
                } else {
                    None
                };
                match fast {
                    Some(v) => sink.cols[k][row] = v,
                    None => put_field(f, ctx, k, row, sink).map_err(|e| (base + start, e))?,
                }
            } else if !trim(f).is_empty() {
                return Err((base + start, LineErr::TooMany { found: k + 1 }));
            }
            k += 1;
            from = i + 1;
            if at_end {
                break;
            }
        }
        row += 1;
        pos = from;
    }
    Ok(row)
}

/// The general line-by-line path (whitespace-separated fields).
fn parse_lines(
    region: &[u8],
    base: usize,
    ctx: &Ctx,
    sink: &mut Sink,
) -> Result<usize, (usize, LineErr)> {
    let mut start = 0;
    let mut row = 0;
    while start < region.len() {
        let end = memchr::memchr(b'\n', &region[start..]).map_or(region.len(), |i| start + i);
        let mut line = &region[start..end];
        if line.last() == Some(&b'\r') {
            line = &line[..line.len() - 1];
        }
        let t = trim(line);
        if !t.is_empty() && !is_comment(t) {
            parse_line(line, ctx, row, sink).map_err(|e| (base + start, e))?;
            row += 1;
        }
        start = end + 1;
    }
    Ok(row)
}

/// Parses `region` in parallel chunks cut at line ends, into columns allocated once
/// (one row per line, then compacted past blank and comment lines).
fn parse_parallel(
    region: &[u8],
    base: usize,
    ctx: &Ctx,
    ncols: usize,
) -> Result<Parsed, (usize, LineErr)> {
    // Four chunks per thread (at least 1 MiB each): a thread that finishes early
    // takes another, where one chunk per thread left a core idle at the end.
    let parts = (4 * rayon::current_num_threads())
        .max(1)
        .min(region.len() / (1 << 20) + 1);
    let mut cuts = vec![0];
    for p in 1..parts {
        let at = region.len() * p / parts;
        let at = memchr::memchr(b'\n', &region[at..]).map_or(region.len(), |i| at + i + 1);
        if at > *cuts.last().unwrap_or(&0) {
            cuts.push(at);
        }
    }
    if *cuts.last().unwrap_or(&0) < region.len() {
        cuts.push(region.len());
    }
    let ranges: Vec<(usize, usize)> = cuts.windows(2).map(|w| (w[0], w[1])).collect();
    // Lines per chunk: an upper bound on its rows.
    let lines = |&(a, b): &(usize, usize)| {
        memchr::memchr_iter(b'\n', &region[a..b]).count() + usize::from(region[b - 1] != b'\n')
    };
    // One chunk (a region under 1 MiB): parsed on this thread, no hand-off to rayon's
    // (a thread wake-up per call cost more than parsing a small file).
    let one = ranges.len() < 2;
    let caps: Vec<usize> = if one {
        ranges.iter().map(lines).collect()
    } else {
        ranges.par_iter().map(lines).collect()
    };
    let total: usize = caps.iter().sum();
    // Zeroed (pages the system hands out as they are touched); each chunk fills its
    // own rows with NaN before parsing them, on its thread.
    let mut cols: Vec<Vec<f64>> = (0..ncols).map(|_| vec![0.0; total]).collect();
    let mut per_chunk: Vec<Vec<&mut [f64]>> = (0..ranges.len())
        .map(|_| Vec::with_capacity(ncols))
        .collect();
    for col in cols.iter_mut() {
        let mut rest: &mut [f64] = col;
        for (c, &cap) in caps.iter().enumerate() {
            let (head, tail) = rest.split_at_mut(cap);
            per_chunk[c].push(head);
            rest = tail;
        }
    }
    let parse = |(mut slices, &(a, b)): (Vec<&mut [f64]>, &(usize, usize))| {
        slices.iter_mut().for_each(|s| s.fill(f64::NAN));
        let mut sink = Sink {
            cols: slices,
            texts: Texts::new(),
        };
        let rows = parse_region(&region[a..b], base + a, ctx, &mut sink)?;
        Ok((rows, sink.texts))
    };
    let used: Vec<Result<(usize, Texts), (usize, LineErr)>> = if one {
        per_chunk
            .into_iter()
            .zip(ranges.iter())
            .map(parse)
            .collect()
    } else {
        per_chunk
            .into_par_iter()
            .zip(ranges.par_iter())
            .map(parse)
            .collect()
    };
    let mut rows = Vec::with_capacity(used.len());
    let mut texts = Texts::new();
    for u in used {
        let (r, t) = u?;
        // Chunk rows -> rows of the file's data (after the holes are closed).
        let before: usize = rows.iter().sum();
        texts.extend(t.into_iter().map(|(k, row, s)| (k, before + row, s)));
        rows.push(r);
    }
    // Close the holes left by blank and comment lines.
    if rows.iter().zip(&caps).any(|(r, c)| r != c) {
        for col in cols.iter_mut() {
            let (mut src, mut dst) = (0, 0);
            for (&r, &cap) in rows.iter().zip(&caps) {
                col.copy_within(src..src + r, dst);
                dst += r;
                src += cap;
            }
            col.truncate(dst);
        }
    }
    Ok((cols, texts))
}

/// Refuses, with a hint, text this reader cannot split: UTF-16 (a BOM, or NUL
/// bytes between ASCII ones) and CR-only line ends (classic Mac OS).
fn encoding_hint(bytes: &[u8], source: &str) -> anyhow::Result<()> {
    let head = &bytes[..bytes.len().min(4096)];
    let nuls = head.iter().filter(|&&b| b == 0).count();
    if head.starts_with(&[0xFF, 0xFE]) || head.starts_with(&[0xFE, 0xFF]) || nuls * 4 > head.len() {
        bail!("{source}: the file looks like UTF-16 text; save it as UTF-8 (or ANSI) text");
    }
    if memchr::memchr(b'\n', bytes).is_none() && memchr::memchr(b'\r', bytes).is_some() {
        bail!(
            "{source}: the lines end in CR only (classic Mac OS); convert the line ends to LF or CRLF"
        );
    }
    Ok(())
}

/// Reads delimited text.
pub fn read(bytes: &[u8], source: &str, opts: &ReadOptions) -> anyhow::Result<Log> {
    let bytes = bytes.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(bytes);
    encoding_hint(bytes, source)?;
    let lines = first_lines(bytes);
    if lines.is_empty() {
        bail!("{source}: no data: the file holds only blank or comment lines");
    }
    let lay = sniff(&lines, source, opts)?;
    // Bounded before the columns are allocated: rows estimated by the line count.
    let rows = count_byte(b'\n', bytes) + 1;
    crate::limits::table(rows, lay.ncols, source)?;
    let names = column_names(&lines, &lay);
    let first = lines[lay.data];
    let region = &bytes[first.start..];
    let ctx = Ctx {
        delim: lay.delim,
        comma: lay.comma,
        kinds: &lay.kinds,
    };
    let quoted = has_byte(b'"', region);
    let result = if quoted {
        parse_quoted(region, first.start, &ctx, lay.ncols)
    } else {
        parse_parallel(region, first.start, &ctx, lay.ncols)
    };
    let (cols, texts) =
        result.map_err(|(offset, e)| line_error(bytes, source, offset, e, &names, &lay))?;

    let mut log = Log {
        source: source.to_string(),
        format: LogFormat::Csv,
        channels: Vec::with_capacity(lay.ncols),
        labels: Vec::new(),
        start_time: None,
        properties: BTreeMap::new(),
        warnings: Vec::new(),
    };
    log.properties
        .insert("delimiter".into(), lay.delim.describe());
    log.properties.insert(
        "decimal".into(),
        if lay.comma { "comma" } else { "point" }.into(),
    );
    if let Some(h) = lay.header {
        log.properties
            .insert("header_line".into(), lines[h].no.to_string());
    }
    let preamble_end = lay.header.unwrap_or(lay.data);
    if preamble_end > 0 {
        for l in &lines[..preamble_end] {
            log.properties
                .insert(format!("preamble line {}", l.no), decode(trim(l.text)));
        }
        log.warnings.push(format!(
            "{source}: skipped {preamble_end} line(s) before the header (kept as properties)"
        ));
    }
    let units: Vec<Vec<u8>> = lay
        .units
        .map(|i| split_quoted(lines[i].text, lay.delim))
        .unwrap_or_default();
    add_columns(&mut log, names, cols, texts, &units, &lay, first.no);
    Ok(log)
}

/// Pieces of a large text scanned in parallel by [`count_byte`] and [`has_byte`].
const SCAN_PIECE: usize = 1 << 20;

/// How many bytes `b` the text holds (memchr; large texts in parallel pieces).
fn count_byte(b: u8, text: &[u8]) -> usize {
    if text.len() < 4 * SCAN_PIECE {
        return memchr::memchr_iter(b, text).count();
    }
    text.par_chunks(SCAN_PIECE)
        .map(|p| memchr::memchr_iter(b, p).count())
        .sum()
}

/// Whether the text holds byte `b` (memchr; large texts in parallel pieces).
fn has_byte(b: u8, text: &[u8]) -> bool {
    if text.len() < 4 * SCAN_PIECE {
        return memchr::memchr(b, text).is_some();
    }
    text.par_chunks(SCAN_PIECE)
        .any(|p| memchr::memchr(b, p).is_some())
}

/// The first content lines (not blank, not comments; at most 100): they decide the layout.
fn first_lines(bytes: &[u8]) -> Vec<Line<'_>> {
    let mut lines = Vec::new();
    let mut start = 0;
    let mut no = 0;
    while start < bytes.len() && lines.len() < 100 {
        no += 1;
        let end = memchr::memchr(b'\n', &bytes[start..]).map_or(bytes.len(), |i| start + i);
        let mut text = &bytes[start..end];
        if text.last() == Some(&b'\r') {
            text = &text[..text.len() - 1];
        }
        if !trim(text).is_empty() && !is_comment(text) {
            lines.push(Line { no, start, text });
        }
        start = end + 1;
    }
    lines
}

/// The header's names (`column 3` where it has none), duplicates made distinct
/// with LabVIEW's suffixes before the unit: `A [V]`, `A 1 [V]`.
fn column_names(lines: &[Line], lay: &Layout) -> Vec<String> {
    let header: Vec<Vec<u8>> = lay
        .header
        .map(|i| split_quoted(lines[i].text, lay.delim))
        .unwrap_or_default();
    let mut names: Vec<String> = (0..lay.ncols)
        .map(|k| {
            let n = header
                .get(k)
                .map(|f| decode(trim(f)).trim().to_string())
                .unwrap_or_default();
            if n.is_empty() {
                format!("column {}", k + 1)
            } else {
                n
            }
        })
        .collect();
    super::unique_names(&mut names);
    names
}

/// The parsed columns into the log: numbers (and clock times, as seconds since
/// their first value) as channels, text columns as label channels.
fn add_columns(
    log: &mut Log,
    names: Vec<String>,
    mut cols: Vec<Vec<f64>>,
    texts: Texts,
    units: &[Vec<u8>],
    lay: &Layout,
    first_row: usize,
) {
    let mut texts_of: Vec<Vec<(usize, Vec<u8>)>> = vec![Vec::new(); lay.ncols];
    for (k, row, t) in texts {
        texts_of[k].push((row, t));
    }
    for (k, (name, values)) in names.into_iter().zip(cols.iter_mut()).enumerate() {
        let mut values = std::mem::take(values);
        let mut properties = BTreeMap::new();
        properties.insert("first_row".to_string(), first_row.to_string());
        let mut unit = match units.get(k) {
            Some(u) if !trim(u).is_empty() => {
                let s = decode(trim(u));
                let s = s.trim();
                let inner = s
                    .strip_prefix('[')
                    .and_then(|x| x.strip_suffix(']'))
                    .or_else(|| s.strip_prefix('(').and_then(|x| x.strip_suffix(')')))
                    .unwrap_or(s);
                Some(inner.trim().to_string())
            }
            _ => split_unit(&name).1.map(str::to_string),
        };
        if lay.kinds[k] == Kind::Clock {
            let (rel, start) = clock_to_relative(&values);
            values = rel;
            if let Some(st) = start {
                properties.insert("start_time".into(), st.clone());
                log.start_time.get_or_insert(st);
            }
            unit = Some("s".into());
        }
        if lay.kinds[k] == Kind::Text || !texts_of[k].is_empty() {
            let texts: Vec<(usize, String)> = std::mem::take(&mut texts_of[k])
                .into_iter()
                .map(|(r, t)| (r, decode(&t)))
                .collect();
            if lay.kinds[k] == Kind::Unknown {
                let w = super::labels::late_text_warning(&log.source, &name, &texts);
                log.warnings.push(w);
            }
            let label = super::labels::from_column(name, None, &values, texts, properties);
            log.labels.push(label);
            continue;
        }
        // A trailing delimiter makes an unnamed, empty last column: drop it.
        if k + 1 == lay.ncols
            && name.starts_with("column ")
            && lay.header.is_some()
            && values.iter().all(|v| v.is_nan())
        {
            continue;
        }
        log.channels.push(Channel {
            name,
            group: None,
            unit,
            values,
            x: XAxis::None,
            properties,
        });
    }
}

/// The one-line message of a data line that cannot be read: the file, the line,
/// the column and its header name, at most 80 quoted characters of the value.
fn line_error(
    bytes: &[u8],
    source: &str,
    offset: usize,
    e: LineErr,
    names: &[String],
    lay: &Layout,
) -> anyhow::Error {
    let line = memchr::memchr_iter(b'\n', &bytes[..offset]).count() + 1;
    match e {
        LineErr::Bad { col, value } => anyhow::anyhow!(
            "{source}: line {line}, column {} ({}): expected a number, found {}",
            col + 1,
            crate::input::quote(&names[col]),
            crate::input::quote(&value)
        ),
        LineErr::TooMany { found } => anyhow::anyhow!(
            "{source}: line {line} has {found} fields, the header has {} (delimiter {})",
            lay.ncols,
            lay.delim.describe()
        ),
        LineErr::Quote => {
            let rest = &bytes[offset..bytes.len().min(offset + 400)];
            let text = rest.split(|&b| b == b'\n').next().unwrap_or_default();
            anyhow::anyhow!(
                "{source}: line {line}: a quoted field is not closed before the line ends (an unterminated \"?): {}",
                crate::input::quote(&decode(text))
            )
        }
    }
}

/// A clock column (seconds of day, or DATE_OFFSET + seconds since 1970) as seconds
/// since its first value (a time of day past midnight wraps), and the start time.
fn clock_to_relative(v: &[f64]) -> (Vec<f64>, Option<String>) {
    let Some(&t0) = v.iter().find(|x| x.is_finite()) else {
        return (v.to_vec(), None);
    };
    let dated = t0 >= DATE_OFFSET;
    let start = if dated {
        iso(t0 - DATE_OFFSET)
    } else {
        time_of_day_text(t0)
    };
    let mut day = 0.0;
    let mut prev = t0;
    let out = v
        .iter()
        .map(|&t| {
            if !t.is_finite() {
                return f64::NAN;
            }
            if !dated && t + day < prev - 43_200.0 {
                day += 86_400.0;
            }
            let r = t + day - t0;
            prev = t + day;
            r
        })
        .collect();
    (out, Some(start))
}

/// The general path for data with quoted fields (csv crate, one thread). A quoted
/// field that runs over a line end is an unterminated quote.
fn parse_quoted(
    region: &[u8],
    base: usize,
    ctx: &Ctx,
    ncols: usize,
) -> Result<Parsed, (usize, LineErr)> {
    let Delim::Byte(d) = ctx.delim else {
        // Quotes with whitespace-separated fields: strip them field by field.
        return parse_parallel(region, base, ctx, ncols);
    };
    // Lines bound the records: the columns are allocated once.
    let cap = memchr::memchr_iter(b'\n', region).count() + 1;
    let mut cols: Vec<Vec<f64>> = (0..ncols).map(|_| vec![f64::NAN; cap]).collect();
    let mut sink = Sink {
        cols: cols.iter_mut().map(|c| c.as_mut_slice()).collect(),
        texts: Texts::new(),
    };
    let mut rdr = csv::ReaderBuilder::new()
        .delimiter(d)
        .has_headers(false)
        .flexible(true)
        .comment(Some(b'#'))
        .from_reader(region);
    let mut rec = csv::ByteRecord::new();
    let mut row = 0;
    loop {
        let pos = rdr.position().byte() as usize;
        let unreadable = |pos| (base + pos, LineErr::Quote);
        match rdr.read_byte_record(&mut rec) {
            Ok(false) => break,
            Ok(true) => {}
            Err(_) => return Err(unreadable(pos)),
        }
        if rec.iter().all(|f| trim(f).is_empty()) || rec.get(0).is_some_and(is_comment) {
            continue;
        }
        for (k, f) in rec.iter().enumerate() {
            if memchr::memchr(b'\n', f).is_some() || row >= cap {
                return Err(unreadable(pos));
            }
            if k >= ncols {
                if !trim(f).is_empty() {
                    return Err((base + pos, LineErr::TooMany { found: rec.len() }));
                }
                continue;
            }
            put_field(f, ctx, k, row, &mut sink).map_err(|e| (base + pos, e))?;
        }
        row += 1;
    }
    let texts = sink.texts;
    for c in cols.iter_mut() {
        c.truncate(row);
    }
    Ok((cols, texts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_decimal_fast_path_gives_the_bits_of_a_full_parse() {
        // Fixed cases at the edges of the fast path, then 200k generated decimals
        // (xorshift: 1..=17 digits, the dot anywhere or nowhere, signs): every
        // accepted field must equal str::parse bit for bit; refused ones go to
        // the full parser.
        for (t, ok) in [
            ("0", true),
            ("-0", true),
            ("5.", true),
            (".5", true),
            ("-12.345", true),
            ("999999999999999", true),
            ("9999999999999999", false),
            ("0.0000000000000000000001", true),
            ("0.00000000000000000000001", false),
            ("1e3", false),
            ("+1", false),
            (" 1", false),
            ("-", false),
            (".", false),
            ("1.2.3", false),
        ] {
            let got = decimal(t.as_bytes());
            assert_eq!(got.is_some(), ok, "{t}");
            if let Some(v) = got {
                assert_eq!(v.to_bits(), t.parse::<f64>().unwrap().to_bits(), "{t}");
            }
        }
        let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let mut accepted = 0;
        for _ in 0..200_000 {
            let digits = 1 + (next() % 17) as usize;
            let dot = (next() % (digits as u64 + 2)) as usize;
            let mut t = String::new();
            if next() % 2 == 0 {
                t.push('-');
            }
            for i in 0..digits {
                if i == dot {
                    t.push('.');
                }
                t.push(char::from(b'0' + (next() % 10) as u8));
            }
            if let Some(v) = decimal(t.as_bytes()) {
                accepted += 1;
                assert_eq!(v.to_bits(), t.parse::<f64>().unwrap().to_bits(), "{t}");
            }
        }
        assert!(
            accepted > 100_000,
            "the fast path takes most fields: {accepted}"
        );
    }

    #[test]
    fn the_eight_byte_reader_gives_what_the_byte_reader_gives() {
        // In a file a field has the rest of the file after it, so the eight-byte
        // reader runs: for every field (edge cases, then 100k generated ones with
        // 0..=9 digits each side of the dot) and every follower (delimiter, line
        // end, exponent, second dot, text), it must give the same value bits and
        // length as the byte-by-byte reader, which the test above holds to
        // str::parse. The padding keeps 8 bytes readable after every position.
        let mut fields: Vec<String> = [
            "0",
            "-0",
            "5.",
            ".5",
            "-.5",
            ".",
            "-",
            "",
            "--1",
            "1234567",
            "12345678",
            "1234567.1234567",
            "1234567.12345678",
            "0000000.0000001",
            "999999.99999999",
            "9999999.9999999",
            "00000001",
            "2.50100",
            "180.000",
            "-0.05",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        let mut x: u64 = 0x2545_F491_4F6C_DD1D;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        for _ in 0..100_000 {
            let mut t = String::new();
            if next() % 4 == 0 {
                t.push('-');
            }
            for _ in 0..next() % 10 {
                t.push(char::from(b'0' + (next() % 10) as u8));
            }
            if next() % 3 != 0 {
                t.push('.');
                for _ in 0..next() % 10 {
                    t.push(char::from(b'0' + (next() % 10) as u8));
                }
            }
            fields.push(t);
        }
        let followers = [",", "\n", "\r\n", "e5,", ".5,", "x", ";", " "];
        let (mut cases, mut some) = (0, 0);
        for f in &fields {
            for end in followers {
                let text = format!("{f}{end}0123456789abcdef");
                let b = text.as_bytes();
                let got = decimal_prefix(b).map(|(v, n)| (v.to_bits(), n));
                let want = decimal_prefix_bytes(b).map(|(v, n)| (v.to_bits(), n));
                assert_eq!(got, want, "{text:?}");
                cases += 1;
                some += usize::from(got.is_some());
            }
        }
        assert_eq!(cases, (20 + 100_000) * 8);
        assert!(some > 400_000, "most fields are numbers: {some}");
    }

    fn rd(text: &str) -> Log {
        read(text.as_bytes(), "t.csv", &ReadOptions::default()).unwrap()
    }

    fn err(text: &str) -> String {
        format!(
            "{:#}",
            read(text.as_bytes(), "t.csv", &ReadOptions::default()).unwrap_err()
        )
    }

    #[test]
    fn comma_file_with_units_in_headers() {
        let log = rd("Time [s],Lift Piston [bar],Boom Angle (V)\n0,10.5,1\n0.05,11,\n");
        assert_eq!(log.channels.len(), 3);
        assert_eq!(log.channels[1].name, "Lift Piston [bar]");
        assert_eq!(log.channels[1].unit.as_deref(), Some("bar"));
        assert_eq!(log.channels[2].unit.as_deref(), Some("V"));
        assert_eq!(log.channels[1].values, vec![10.5, 11.0]);
        assert!(log.channels[2].values[1].is_nan(), "a blank is NaN");
    }

    #[test]
    fn semicolon_decimal_comma_comments_and_units_row() {
        let log = rd(
            "# exported by the lab\nrun;3\nZeit;Druck\ns;bar\n0,0;1,5\n0,5;2,25\n# pause\n1,0;3\n",
        );
        assert_eq!(log.properties["delimiter"], ";");
        assert_eq!(log.properties["decimal"], "comma");
        assert_eq!(log.channels[0].name, "Zeit");
        assert_eq!(log.channels[1].unit.as_deref(), Some("bar"));
        assert_eq!(log.channels[1].values, vec![1.5, 2.25, 3.0]);
        assert_eq!(log.channels[0].properties["first_row"], "5");
    }

    #[test]
    fn tabs_and_no_header() {
        let log = rd("0\t1.5\t2\n1\t2.5\t3\n");
        assert_eq!(log.channels.len(), 3);
        assert_eq!(log.channels[2].name, "column 3");
        assert_eq!(log.channels[2].values, vec![2.0, 3.0]);
    }

    #[test]
    fn clock_times_become_seconds_since_the_first() {
        let log = rd("Time,A\n2024-05-01 23:59:59.5,1\n2024-05-02 00:00:00.5,2\n");
        // 23:59:59.5 -> 00:00:00.5 the next day is 1 s.
        assert_eq!(log.channels[0].values, vec![0.0, 1.0]);
        assert_eq!(log.start_time.as_deref(), Some("2024-05-01T23:59:59.500"));
        let log = rd("Time;A\n23:59:59,0;1\n00:00:01,0;2\n");
        assert_eq!(
            log.channels[0].values,
            vec![0.0, 2.0],
            "past midnight wraps"
        );
    }

    #[test]
    fn a_bad_cell_names_line_column_and_value() {
        let e = err("Time,Lift Piston [bar]\n0,1\n0.05,n/a\n");
        assert_eq!(
            e,
            "t.csv: line 3, column 2 (\"Lift Piston [bar]\"): expected a number, found \"n/a\""
        );
    }

    #[test]
    fn quoted_headers_and_trailing_delimiters() {
        let log = rd("\"Time, s\",\"P\"\n\"0\",\"1\"\n1,2\n");
        assert_eq!(log.channels[0].name, "Time, s");
        assert_eq!(log.channels[1].values, vec![1.0, 2.0]);
        let log = rd("a,b,\n1,2,\n3,4,\n");
        assert_eq!(log.channels.len(), 2);
    }

    #[test]
    fn civil_dates_round_trip() {
        // 2000-03-01 is day 11017 after 1970-01-01 (30 years, 7 leap days, Jan+Feb 2000 = 60).
        assert_eq!(days_from_civil(2000, 3, 1), 11017);
        assert_eq!(civil_from_days(11017), (2000, 3, 1));
        assert_eq!(iso(0.25), "1970-01-01T00:00:00.250");
    }

    #[test]
    fn number_fields_end_at_the_delimiter_the_line_end_or_crlf() {
        // CRLF lines, a CR inside a line, a field that is a number and then text, an
        // exponent, a 17-digit mantissa, a blank last field and a file without a
        // final newline: each value is the field's number, as str::parse reads the
        // trimmed field; the blank is NaN.
        let log = rd(
            "a,b,c\r\n1.5,-2,3e2\r\n 4,5.,-0.25\r\n7,8\r,9\r\n12345678901234567,0.1,\r\n-3,.5,6",
        );
        let col = |k: usize| log.channels[k].values.clone();
        assert_eq!(col(0), vec![1.5, 4.0, 7.0, 12345678901234567.0, -3.0]);
        assert_eq!(col(1), vec![-2.0, 5.0, 8.0, 0.1, 0.5]);
        let c = col(2);
        assert_eq!(&c[..3], &[300.0, -0.25, 9.0]);
        assert!(c[3].is_nan());
        assert_eq!(c[4], 6.0);
        // Text after a number's digits is the text, not the number.
        assert_eq!(
            err("a,b\n1,2\n3,4x\n"),
            "t.csv: line 3, column 2 (\"b\"): expected a number, found \"4x\""
        );
    }

    #[test]
    fn the_parallel_scans_count_and_find_what_one_pass_does() {
        // Over 4 pieces, so the parallel path runs; the byte sought near the end, at
        // a piece edge and nowhere.
        let mut text = vec![b'1'; 5 * SCAN_PIECE + 7];
        for i in (0..text.len()).step_by(61) {
            text[i] = b'\n';
        }
        text[SCAN_PIECE - 1] = b'\n';
        let one_pass = memchr::memchr_iter(b'\n', &text).count();
        assert_eq!(count_byte(b'\n', &text), one_pass);
        assert!(!has_byte(b'"', &text));
        let last = text.len() - 1;
        text[last] = b'"';
        assert!(has_byte(b'"', &text));
        assert_eq!(count_byte(b'"', &text), 1);
    }

    #[test]
    fn parallel_chunks_skip_blank_and_comment_lines_and_keep_line_numbers() {
        // 200,000 rows (about 3 MB, so several chunks), a comment every 1000 rows and a
        // blank line every 777: the values must come back in order, i and 2 i.
        let mut text = String::from("i,twice\n");
        for i in 0..200_000 {
            if i % 1000 == 0 {
                text.push_str("# note\n");
            }
            if i % 777 == 0 {
                text.push('\n');
            }
            text.push_str(&format!("{i},{}\n", 2 * i));
        }
        let log = rd(&text);
        assert_eq!(log.channels[0].values.len(), 200_000);
        assert!(
            log.channels[0]
                .values
                .iter()
                .enumerate()
                .all(|(i, v)| *v == i as f64)
        );
        assert!(
            log.channels[1]
                .values
                .iter()
                .enumerate()
                .all(|(i, v)| *v == 2.0 * i as f64)
        );
        // A bad value near the end: its line number counts every line before it.
        let bad = text.replace("\n199990,399980\n", "\n199990,x\n");
        let lines_before = bad[..bad.find("199990,x").unwrap()].matches('\n').count();
        assert_eq!(
            err(&bad),
            format!(
                "t.csv: line {}, column 2 (\"twice\"): expected a number, found \"x\"",
                lines_before + 1
            )
        );
    }

    #[test]
    fn an_event_column_is_a_label_channel_and_the_header_stays_the_header() {
        // The first data row carries an event, so a numbers-only rule would make it
        // the header; "dump, fast" is quoted (it holds the delimiter).
        let log = rd("Time [s],P [bar],Event\n0,1,start\n0.02,2,\n0.04,3,\"dump, fast\"\n");
        assert_eq!(log.channels.len(), 2);
        assert_eq!(log.channels[1].values, vec![1.0, 2.0, 3.0]);
        assert_eq!(log.labels.len(), 1);
        let ev = &log.labels[0];
        assert_eq!(ev.name, "Event");
        assert_eq!(
            ev.labels.iter().collect::<Vec<_>>(),
            [Some("start"), None, Some("dump, fast")]
        );
        // Unquoted (no quote anywhere: the parallel path), semicolons, a label on
        // every row, a preamble line with a number above the header.
        let log = rd("run;3\nt;p;phase\n0;1;dig\n1;2;carry\n2;;carry\n");
        assert_eq!(log.channels[0].name, "t");
        assert_eq!(log.channels[1].values[..2], [1.0, 2.0]);
        assert!(log.channels[1].values[2].is_nan());
        assert_eq!(log.labels[0].labels.texts, ["dig", "carry"]);
        assert_eq!(log.labels[0].labels.filled(), 3);
    }

    #[test]
    fn a_column_blank_in_the_first_lines_then_text_becomes_labels_with_a_warning() {
        // 150 rows (past the 100 sniffed lines); the Note column is blank until row
        // 120, then "3" (kept as text) and "pause".
        let mut t = String::from("t,p,Note\n");
        for i in 0..150 {
            let note = match i {
                120 => "3",
                130 => "pause",
                _ => "",
            };
            t.push_str(&format!("{i},{},{note}\n", 2 * i));
        }
        let log = rd(&t);
        assert_eq!(log.channels.len(), 2);
        let l = &log.labels[0].labels;
        assert_eq!(
            (l.len(), l.get(120), l.get(130), l.filled()),
            (150, Some("3"), Some("pause"), 2)
        );
        assert!(
            log.warnings.iter().any(|w| w.contains(
                "\"Note\": blank in the first rows, then text (\"pause\" at sample 130)"
            )),
            "{:?}",
            log.warnings
        );
        // Text in a number column far down is still an error naming the header's column.
        let bad = t.replace("140,280,", "140,dump fast,");
        assert_eq!(
            err(&bad),
            "t.csv: line 142, column 2 (\"p\"): expected a number, found \"dump fast\""
        );
    }

    #[test]
    fn nan_samples_are_blanks_counted_in_a_warning() {
        let log = crate::log::read_bytes(
            b"t,p\n0,NaN\n1,nan\n2,\n3,inf\n",
            "t.csv",
            LogFormat::Csv,
            &ReadOptions::default(),
        )
        .unwrap();
        assert!(log.channels[1].values.iter().all(|v| v.is_nan()));
        // Two NaN, one blank (not counted), one infinite.
        assert!(
            log.warnings.contains(
                &"t.csv: channel \"p\": 2 NaN (not-a-number) value(s) read as blanks".to_string()
            ),
            "{:?}",
            log.warnings
        );
        assert!(
            log.warnings
                .contains(&"t.csv: channel \"p\": 1 infinite value(s) read as blanks".to_string())
        );
    }

    #[test]
    fn an_unterminated_quote_is_one_line_with_at_most_80_quoted_characters() {
        // The quote opened on line 3 swallows the 500 lines after it (with a NUL).
        let mut t = String::from("t,p\n0,1\n1,\"2\n");
        for i in 0..500 {
            t.push_str(&format!("{i},\0{i}\n"));
        }
        let e = err(&t);
        assert_eq!(e.lines().count(), 1, "{e}");
        assert!(
            e.starts_with("t.csv: line 3: a quoted field is not closed before the line ends"),
            "{e}"
        );
        assert!(!e.contains('\0'));
        let quoted = &e[e.find(": \"").unwrap() + 2..];
        assert!(quoted.chars().count() <= 80 + 5, "{quoted}");
    }

    proptest::proptest! {
        #![proptest_config(proptest::prelude::ProptestConfig::with_cases(200))]

        /// Any bytes: an error or a log, never a panic.
        #[test]
        fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(proptest::prelude::any::<u8>(), 0..400)) {
            let _ = read(&bytes, "fuzz.csv", &ReadOptions::default());
        }

        /// A table written with any delimiter and decimal mark reads back as written.
        #[test]
        fn written_tables_read_back(
            rows in proptest::collection::vec(proptest::collection::vec(-1e6f64..1e6, 3), 1..30),
            style in 0usize..4,
        ) {
            let (d, comma) = [(",", false), (";", true), ("\t", false), ("\t", true)][style];
            let mut text = format!("a{d}b [bar]{d}c\n");
            for r in &rows {
                let cells: Vec<String> = r.iter().map(|v| {
                    let s = format!("{v}");
                    if comma { s.replace('.', ",") } else { s }
                }).collect();
                text.push_str(&cells.join(d));
                text.push('\n');
            }
            let log = read(text.as_bytes(), "p.csv", &ReadOptions::default()).unwrap();
            proptest::prop_assert_eq!(log.channels.len(), 3);
            for (k, c) in log.channels.iter().enumerate() {
                let want: Vec<f64> = rows.iter().map(|r| r[k]).collect();
                proptest::prop_assert_eq!(&c.values, &want);
            }
        }
    }
}
