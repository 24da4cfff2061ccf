//! CSV writer: a header row with units (`Time [s]`, `Boom Angle [V]`, ...), comma
//! separated, decimal point, one row per sample; a blank cell is an empty field.
//! Numbers are written as the shortest text that reads back to the same f64.

use super::{Table, fmt_number};

/// The CSV bytes of a log.
pub fn write(t: &Table) -> Vec<u8> {
    let mut s = String::with_capacity(t.rows.len() * 8 * t.columns.len() + 64);
    let header: Vec<String> = t.columns.iter().map(|c| quote(&c.header())).collect();
    s.push_str(&header.join(","));
    s.push('\n');
    for row in &t.rows {
        for (i, v) in row.iter().enumerate() {
            if i > 0 {
                s.push(',');
            }
            if let Some(v) = v {
                s.push_str(&fmt_number(*v));
            }
        }
        s.push('\n');
    }
    s.into_bytes()
}

/// A header field, quoted when it holds a comma or a quote.
fn quote(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}
