//! The layout of a delimited text log from its first lines: the delimiter, a
//! decimal comma, the header and units rows, the first data row, the column count
//! and whether each column holds numbers or clock times.

use std::collections::BTreeMap;

use anyhow::bail;

use super::fields::*;
use crate::log::ReadOptions;
use crate::log::layout::{self, Class, ColumnKind};
use crate::units::Unit;

/// What the first lines tell about the layout.
#[derive(Debug)]
pub(super) struct Layout {
    pub(super) delim: Delim,
    pub(super) comma: bool,
    /// Index (into the content lines) of the header row, the units row, the first data row.
    pub(super) header: Option<usize>,
    pub(super) units: Option<usize>,
    pub(super) data: usize,
    pub(super) ncols: usize,
    pub(super) kinds: Vec<Kind>,
}

/// At least one number or clock time (text allowed beside it: label columns).
pub(super) fn has_number(fields: &[Vec<u8>], comma: bool) -> bool {
    fields.iter().any(|f| {
        matches!(
            classify(f, comma, Kind::Number),
            Field::Num(_) | Field::Clock(_)
        )
    })
}

/// Numbers, clock times and blanks only, at least one number.
pub(super) fn is_data_like(fields: &[Vec<u8>], comma: bool) -> bool {
    let mut any = false;
    for f in fields {
        match classify(f, comma, Kind::Number) {
            Field::Bad => return false,
            Field::Blank => {}
            _ => any = true,
        }
    }
    any
}

/// Field count without trailing empty fields.
pub(super) fn width(fields: &[Vec<u8>]) -> usize {
    fields
        .iter()
        .rposition(|f| !trim(f).is_empty())
        .map_or(0, |i| i + 1)
}

pub(super) fn unit_like(f: &[u8]) -> bool {
    let s = decode(trim(f));
    let s = s.trim();
    let inner = s
        .strip_prefix('[')
        .and_then(|x| x.strip_suffix(']'))
        .or_else(|| s.strip_prefix('(').and_then(|x| x.strip_suffix(')')));
    inner.is_some() || s.parse::<Unit>().is_ok()
}

/// Refuses a line with more fields than [`crate::limits::MAX_COLUMNS`] before it
/// is split (counting delimiter bytes is linear and allocates nothing).
pub(super) fn too_wide(lines: &[Line], d: Delim, source: &str) -> anyhow::Result<()> {
    let Delim::Byte(b) = d else {
        return Ok(());
    };
    let max = crate::limits::MAX_COLUMNS;
    for l in lines {
        let fields = memchr::memchr_iter(b, l.text).count() + 1;
        if fields > max + 1 {
            bail!(
                "{source}: line {} has {fields} fields separated by {}, more than the limit of {max} columns",
                l.no,
                d.describe()
            );
        }
    }
    Ok(())
}

/// The best (delimiter, decimal comma, width) by the number of lines that count as
/// data (`data_like`) of the modal width (at least 2 fields), and that number.
fn score(
    lines: &[Line],
    candidates: &[Delim],
    opts: &ReadOptions,
    data_like: fn(&[Vec<u8>], bool) -> bool,
) -> Option<(usize, Delim, bool, usize)> {
    let mut best: Option<(usize, Delim, bool, usize)> = None;
    for &d in candidates {
        let split: Vec<Vec<Vec<u8>>> = lines.iter().map(|l| split_quoted(l.text, d)).collect();
        for comma in [false, true] {
            if comma && d == Delim::Byte(b',') {
                continue;
            }
            let mut counts: BTreeMap<usize, usize> = BTreeMap::new();
            for f in &split {
                if data_like(f, comma) {
                    *counts.entry(width(f)).or_default() += 1;
                }
            }
            let Some((&w, &n)) = counts
                .iter()
                .max_by_key(|(w, n)| (**n, std::cmp::Reverse(**w)))
            else {
                continue;
            };
            if w < 2 && opts.delimiter.is_none() {
                continue;
            }
            if best.is_none_or(|b| n > b.0) {
                best = Some((n, d, comma, w));
            }
        }
    }
    best
}

/// The class of each field (for [`layout::first_data`] and [`layout::kinds`]).
fn classes(split: &[Vec<Vec<u8>>], comma: bool) -> Vec<Vec<Class>> {
    split
        .iter()
        .map(|f| {
            f.iter()
                .map(|x| match classify(x, comma, Kind::Number) {
                    Field::Blank => Class::Blank,
                    Field::Num(_) | Field::Clock(_) => Class::Number,
                    Field::Bad => Class::Text,
                })
                .collect()
        })
        .collect()
}

/// Each column's kind from the first data lines: clock times if any field is one,
/// else as [`layout::kinds`] (numbers, text, unknown).
fn kinds(data: &[Vec<Vec<u8>>], comma: bool, ncols: usize) -> Vec<Kind> {
    let mut kinds: Vec<Kind> = layout::kinds(&classes(data, comma), ncols)
        .into_iter()
        .map(|k| match k {
            ColumnKind::Number => Kind::Number,
            ColumnKind::Text => Kind::Text,
            ColumnKind::Unknown => Kind::Unknown,
        })
        .collect();
    for f in data {
        for (k, field) in f.iter().enumerate().take(ncols) {
            if matches!(classify(field, comma, Kind::Number), Field::Clock(_)) {
                kinds[k] = Kind::Clock;
            }
        }
    }
    kinds
}

pub(super) fn sniff(lines: &[Line], source: &str, opts: &ReadOptions) -> anyhow::Result<Layout> {
    let candidates: Vec<Delim> = match opts.delimiter {
        Some(b' ') => vec![Delim::Whitespace],
        Some(b) => vec![Delim::Byte(b)],
        None => vec![
            Delim::Byte(b'\t'),
            Delim::Byte(b';'),
            Delim::Byte(b','),
            Delim::Byte(b'|'),
            Delim::Whitespace,
        ],
    };
    for &d in &candidates {
        too_wide(lines, d, source)?;
    }
    // Lines of numbers only decide; when every data line holds text too (a label
    // column filled on every row), lines with any number do.
    let best = score(lines, &candidates, opts, is_data_like)
        .or_else(|| score(lines, &candidates, opts, has_number));
    let (delim, comma, w) = match best {
        Some((_, d, c, w)) => (d, c, w),
        // One column (or nothing numeric at all): comma-separated, one field.
        None => (Delim::Byte(b','), false, 1),
    };
    let split: Vec<Vec<Vec<u8>>> = lines.iter().map(|l| split_quoted(l.text, delim)).collect();
    let data = if opts.header == Some(false) {
        0
    } else {
        match layout::first_data(&classes(&split, comma), w.min(2)) {
            Some(i) => i,
            None => bail!(
                "{source}: no numeric data rows found (read with delimiter {})",
                delim.describe()
            ),
        }
    };
    let mut header = None;
    let mut units = None;
    if data > 0 {
        let h = data - 1;
        let hf = &split[h];
        let all_units = hf
            .iter()
            .filter(|f| !trim(f).is_empty())
            .all(|f| unit_like(f))
            && width(hf) > 0;
        if all_units && h > 0 && width(&split[h - 1]) >= width(hf) {
            units = Some(h);
            header = Some(h - 1);
        } else {
            header = Some(h);
        }
    } else if opts.header == Some(true) {
        bail!("{source}: --header was given, but the first line already holds data");
    }
    let hw = header.map_or(0, |h| width(&split[h]));
    // With a header, its width (or the common data width if wider); without, the
    // widest data line.
    let ncols = match header {
        Some(_) => w.max(hw),
        None => split[data..]
            .iter()
            .filter(|f| is_data_like(f, comma))
            .map(|f| width(f))
            .max()
            .unwrap_or(w)
            .max(w),
    };
    let kinds = kinds(&split[data..], comma, ncols);
    Ok(Layout {
        delim,
        comma,
        header,
        units,
        data,
        ncols,
        kinds,
    })
}
