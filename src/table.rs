//! The one table writer: a [`Table`] of labelled columns (each with its unit) and rows
//! of cells, written as CSV (through the `csv` crate; numbers at full precision in the
//! column's display unit), Markdown and HTML (numbers as [`crate::format`] shows
//! them), and read by the report's `report.xlsx`. The same rows give all of them, so
//! a page, its Markdown and its CSV cannot disagree.
//!
//! A column's header reads "label [unit]"; a force column says in its label whether
//! it is per cylinder or total (docs/model.md §3: the lift force is the total of both
//! cylinders unless a key says `per_cylinder`).

use std::fmt::Write as _;

use crate::format::{self, Digits, Unit};

/// Escapes text for HTML content and attribute values.
pub fn esc(s: &str) -> String {
    let mut o = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => o.push_str("&amp;"),
            '<' => o.push_str("&lt;"),
            '>' => o.push_str("&gt;"),
            '"' => o.push_str("&quot;"),
            '\'' => o.push_str("&#39;"),
            _ => o.push(c),
        }
    }
    o
}

/// A column: what it holds and its unit ("" for none).
#[derive(Debug, Clone, PartialEq)]
pub struct Column {
    pub label: String,
    pub unit: String,
}

impl Column {
    /// "label [unit]", or the label alone.
    pub fn header(&self) -> String {
        if self.unit.is_empty() {
            self.label.clone()
        } else {
            format!("{} [{}]", self.label, self.unit)
        }
    }
}

/// One cell.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Nothing (not defined for this row).
    Blank,
    Text(String),
    /// A number in its column's display unit, and how a page shows it.
    Num {
        value: f64,
        shown: String,
    },
    /// A number with a tooltip on the page (e.g. the full-precision value in the
    /// unit of the JSON it came from).
    Titled {
        value: f64,
        shown: String,
        title: String,
    },
    /// Markup for the HTML page (a link, a badge); `text` for CSV, Markdown, xlsx.
    Html {
        html: String,
        text: String,
    },
}

impl Cell {
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// `v` (in `unit`'s source unit, usually SI) shown in `unit` to `digits`.
    pub fn num(v: f64, unit: Unit, digits: Digits) -> Cell {
        if !v.is_finite() {
            return Cell::Blank;
        }
        Cell::Num {
            value: unit.of(v),
            shown: format::number(v, unit, digits),
        }
    }

    /// A number that may be absent.
    pub fn opt(v: Option<f64>, unit: Unit, digits: Digits) -> Cell {
        v.map_or(Cell::Blank, |v| Cell::num(v, unit, digits))
    }

    /// A count.
    pub fn count(n: usize) -> Cell {
        Cell::Num {
            value: n as f64,
            shown: n.to_string(),
        }
    }

    /// `v ± u` in one cell (CSV and xlsx get the value; the uncertainty belongs in a
    /// column of its own when it is data).
    pub fn with_u(v: f64, u: f64, unit: Unit) -> Cell {
        if !v.is_finite() {
            return Cell::Blank;
        }
        let shown = format::with_uncertainty(v, u, unit);
        let shown = shown
            .strip_suffix(unit.label())
            .map(str::trim_end)
            .unwrap_or(&shown)
            .to_string();
        Cell::Num {
            value: unit.of(v),
            shown,
        }
    }

    /// What CSV, Markdown and xlsx text show.
    pub fn plain(&self) -> String {
        match self {
            Cell::Blank => String::new(),
            Cell::Text(s) => s.clone(),
            Cell::Num { shown, .. } | Cell::Titled { shown, .. } => shown.clone(),
            Cell::Html { text, .. } => text.clone(),
        }
    }

    fn html(&self) -> String {
        match self {
            Cell::Blank => "<td class=\"num\">–</td>".into(),
            Cell::Text(s) => format!("<td>{}</td>", esc(s)),
            Cell::Num { shown, .. } => format!("<td class=\"num\">{}</td>", esc(shown)),
            Cell::Titled { shown, title, .. } => format!(
                "<td class=\"num\" title=\"{}\">{}</td>",
                esc(title),
                esc(shown)
            ),
            Cell::Html { html, .. } => format!("<td>{html}</td>"),
        }
    }
}

/// A row and an optional class for the page (e.g. "fail").
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub cells: Vec<Cell>,
    pub class: Option<&'static str>,
}

/// A titled table of labelled columns.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Table {
    /// Also the sheet name in `report.xlsx` (shortened there).
    pub title: String,
    pub columns: Vec<Column>,
    pub rows: Vec<Row>,
    /// A line under the table (what the columns mean, where the rest is).
    pub note: Option<String>,
}

impl Table {
    pub fn new(title: impl Into<String>) -> Table {
        Table {
            title: title.into(),
            ..Table::default()
        }
    }

    /// Adds a column (builder style).
    pub fn col(mut self, label: impl Into<String>, unit: impl Into<String>) -> Table {
        self.columns.push(Column {
            label: label.into(),
            unit: unit.into(),
        });
        self
    }

    /// Adds a row; it must have one cell per column.
    pub fn push(&mut self, cells: Vec<Cell>) {
        self.push_class(cells, None);
    }

    /// Adds a row with a class for the page.
    pub fn push_class(&mut self, cells: Vec<Cell>, class: Option<&'static str>) {
        debug_assert_eq!(cells.len(), self.columns.len(), "{}", self.title);
        self.rows.push(Row { cells, class });
    }

    pub fn with_note(mut self, note: impl Into<String>) -> Table {
        self.note = Some(note.into());
        self
    }

    /// CSV: a header of "label [unit]", numbers at full precision in the column's
    /// display unit, blanks empty.
    pub fn to_csv(&self) -> anyhow::Result<String> {
        let mut w = csv::Writer::from_writer(Vec::new());
        w.write_record(self.columns.iter().map(Column::header))?;
        for r in &self.rows {
            w.write_record(r.cells.iter().map(|c| match c {
                Cell::Num { value, .. } | Cell::Titled { value, .. } => format!("{value}"),
                other => other.plain(),
            }))?;
        }
        Ok(String::from_utf8(w.into_inner()?)?)
    }

    /// Markdown (GitHub pipes; numbers right-aligned).
    pub fn to_markdown(&self) -> String {
        let cell = |s: String| s.replace('|', "\\|").replace('\n', " ");
        let mut s = format!("### {}\n\n|", cell(self.title.clone()));
        for c in &self.columns {
            let _ = write!(s, " {} |", cell(c.header()));
        }
        s.push_str("\n|");
        for (i, _) in self.columns.iter().enumerate() {
            let numeric = self
                .rows
                .iter()
                .any(|r| matches!(r.cells.get(i), Some(Cell::Num { .. } | Cell::Titled { .. })));
            s.push_str(if numeric { "---:|" } else { "---|" });
        }
        s.push('\n');
        for r in &self.rows {
            s.push('|');
            for c in &r.cells {
                let _ = write!(s, " {} |", cell(c.plain()));
            }
            s.push('\n');
        }
        if let Some(n) = &self.note {
            let _ = write!(s, "\n{}\n", cell(n.clone()));
        }
        s
    }

    /// HTML: a titled, horizontally scrolling table (units in the headers).
    pub fn to_html(&self) -> String {
        let mut s = String::new();
        if !self.title.is_empty() {
            let _ = writeln!(s, "<h3>{}</h3>", esc(&self.title));
        }
        s.push_str("<div class=\"scroll\"><table>\n<tr>");
        for c in &self.columns {
            if c.unit.is_empty() {
                let _ = write!(s, "<th>{}</th>", esc(&c.label));
            } else {
                let _ = write!(
                    s,
                    "<th>{} <span class=\"unit\">[{}]</span></th>",
                    esc(&c.label),
                    esc(&c.unit)
                );
            }
        }
        s.push_str("</tr>\n");
        for r in &self.rows {
            match r.class {
                Some(c) => {
                    let _ = write!(s, "<tr class=\"{c}\">");
                }
                None => s.push_str("<tr>"),
            }
            for c in &r.cells {
                s.push_str(&c.html());
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</table></div>\n");
        if let Some(n) = &self.note {
            let _ = writeln!(s, "<p class=\"note\">{}</p>", esc(n));
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::new("Loads")
            .col("cycle", "")
            .col("payload", "kg")
            .col("lift force, total", "kN");
        t.push(vec![
            Cell::text("1, first"),
            Cell::with_u(1180.4, 12.3, Unit::Kg),
            Cell::num(-31_712.0, Unit::KN, Digits::Sig(3)),
        ]);
        t.push(vec![Cell::text("a|b"), Cell::Blank, Cell::Blank]);
        t
    }

    #[test]
    fn csv_keeps_full_precision_in_the_display_unit() {
        // -31712 N is -31.712 kN; the quoted comma is the csv crate's.
        assert_eq!(
            sample().to_csv().unwrap(),
            "cycle,payload [kg],\"lift force, total [kN]\"\n\"1, first\",1180.4,-31.712\na|b,,\n"
        );
    }

    #[test]
    fn markdown_and_html_show_the_rounded_numbers() {
        let md = sample().to_markdown();
        assert!(
            md.contains("| cycle | payload [kg] | lift force, total [kN] |"),
            "{md}"
        );
        assert!(md.contains("|---|---:|---:|"), "{md}");
        assert!(md.contains("| 1, first | 1180 ± 12 | -31.7 |"), "{md}");
        assert!(md.contains("| a\\|b |  |  |"), "{md}");
        let h = sample().to_html();
        assert!(
            h.contains("<th>payload <span class=\"unit\">[kg]</span></th>"),
            "{h}"
        );
        assert!(
            h.contains("<td class=\"num\">1180 ± 12</td><td class=\"num\">-31.7</td>"),
            "{h}"
        );
    }
}
