//! Where a table's data begin, shared by the text and spreadsheet readers: each
//! cell of the first lines classed as blank, number (or clock time) or text; the
//! first data row found so that a data row carrying a label (an `Event` cell) is
//! data and never the header, and each column's kind (numbers, labels, unknown).

/// What a cell of the first lines holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Class {
    Blank,
    /// A number, clock time or date.
    Number,
    /// Anything else (text, a boolean, an error value).
    Text,
}

/// Cells up to the last one that is not blank.
fn width(row: &[Class]) -> usize {
    row.iter()
        .rposition(|c| *c != Class::Blank)
        .map_or(0, |i| i + 1)
}

fn has_number(row: &[Class]) -> bool {
    row.contains(&Class::Number)
}

/// Numbers and blanks only, at least one number.
fn numbers_only(row: &[Class]) -> bool {
    has_number(row) && !row.contains(&Class::Text)
}

/// The first data row of `rows` (at least `min_width` cells wide): the first row of
/// numbers only (and blanks), then back over the rows above it that hold numbers
/// where the later rows do and text only where they never hold a number (label
/// columns), so a data row with an event is data, never the header. Without a row
/// of numbers only (every row carries a label), the first row after the last one
/// without any number. None: no data.
pub(crate) fn first_data(rows: &[Vec<Class>], min_width: usize) -> Option<usize> {
    let wide = |i: usize| width(&rows[i]) >= min_width;
    let Some(s) = (0..rows.len()).find(|&i| numbers_only(&rows[i]) && wide(i)) else {
        let last_wordy = (0..rows.len()).rev().find(|&i| !has_number(&rows[i]));
        let d = last_wordy.map_or(0, |i| i + 1);
        return (d < rows.len() && wide(d)).then_some(d);
    };
    let mut numeric: Vec<bool> = Vec::new();
    for r in &rows[s..] {
        if numeric.len() < r.len() {
            numeric.resize(r.len(), false);
        }
        for (k, c) in r.iter().enumerate() {
            numeric[k] |= *c == Class::Number;
        }
    }
    let fits = |r: &[Class]| {
        r.iter().enumerate().all(|(k, c)| {
            let num = numeric.get(k).copied().unwrap_or(false);
            match c {
                Class::Blank => true,
                Class::Number => num,
                Class::Text => !num,
            }
        })
    };
    let mut d = s;
    while d > 0 && wide(d - 1) && has_number(&rows[d - 1]) && fits(&rows[d - 1]) {
        d -= 1;
    }
    Some(d)
}

/// What a column of the data holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum ColumnKind {
    /// At least one number in the first data rows (text further down is an error).
    Number,
    /// Text only: a label channel.
    Text,
    /// Blank throughout the first data rows: numbers, unless text turns up later
    /// (then a label channel, with a warning).
    Unknown,
}

/// Each column's kind from the first data rows.
pub(crate) fn kinds(data: &[Vec<Class>], ncols: usize) -> Vec<ColumnKind> {
    let mut kinds = vec![ColumnKind::Unknown; ncols];
    for r in data {
        for (k, c) in r.iter().enumerate().take(ncols) {
            kinds[k] = match (kinds[k], c) {
                (_, Class::Number) | (ColumnKind::Number, _) => ColumnKind::Number,
                (_, Class::Text) => ColumnKind::Text,
                (k, Class::Blank) => k,
            };
        }
    }
    kinds
}

#[cfg(test)]
mod tests {
    use super::Class::{Blank as B, Number as N, Text as T};
    use super::*;

    #[test]
    fn a_data_row_with_a_label_is_data_not_the_header() {
        // Header, a row with an event, a row without, another with: data from row 1.
        let rows = vec![vec![T, T, T], vec![N, N, T], vec![N, N, B], vec![N, N, T]];
        assert_eq!(first_data(&rows, 2), Some(1));
        assert_eq!(
            kinds(&rows[1..], 3),
            [ColumnKind::Number, ColumnKind::Number, ColumnKind::Text]
        );
        // A preamble line with a number ("run;3") above the header stays preamble.
        let rows = vec![vec![T, N], vec![T, T], vec![N, N]];
        assert_eq!(first_data(&rows, 2), Some(2));
        // A bad cell ("n/a") in a number column is data (an error later), not a header.
        let rows = vec![vec![T, T], vec![N, N], vec![N, T], vec![N, N]];
        assert_eq!(first_data(&rows, 2), Some(1));
        assert_eq!(kinds(&rows[1..], 2), [ColumnKind::Number; 2]);
    }

    #[test]
    fn every_row_with_a_label_starts_after_the_last_row_without_numbers() {
        let rows = vec![vec![T, N], vec![T, T, T], vec![N, N, T], vec![N, B, T]];
        assert_eq!(first_data(&rows, 2), Some(2));
        assert_eq!(
            kinds(&rows[2..], 4),
            [
                ColumnKind::Number,
                ColumnKind::Number,
                ColumnKind::Text,
                ColumnKind::Unknown
            ]
        );
        assert_eq!(first_data(&[vec![T, T]], 1), None);
    }
}
