//! LabVIEW Measurement (.lvm, text) writer, laid out as LabVIEW's "Write To
//! Measurement File" writes it: the file header (ending `***End_of_Header***`), one
//! segment header (Channels, Samples, Date, Time, Y_Unit_Label, X_Dimension, X0,
//! Delta_X, one cell per channel), tab separators, decimal point, `X_Columns One`
//! (the time stamps in the first column, headed `X_Value`) and a trailing `Comment`
//! heading. The header's Description and the segment's Notes say SYNTHETIC.

use super::{Table, fmt_number};

/// The heading of the X (time) column, as LabVIEW writes it.
pub const X_NAME: &str = "X_Value";

/// The LVM bytes of a log.
pub fn write(t: &Table) -> Vec<u8> {
    let ch = &t.columns[1..];
    let n = ch.len();
    let date = t.date.replace('-', "/");
    let note = t.note();
    let mut s = String::new();
    let mut line = |cells: &[&str]| {
        s.push_str(&cells.join("\t"));
        s.push('\n');
    };
    line(&["LabVIEW Measurement", ""]);
    line(&["Writer_Version", "2"]);
    line(&["Reader_Version", "2"]);
    line(&["Separator", "Tab"]);
    line(&["Decimal_Separator", "."]);
    line(&["Multi_Headings", "No"]);
    line(&["X_Columns", "One"]);
    line(&["Time_Pref", "Relative"]);
    line(&["Operator", "loadercal synth"]);
    line(&["Description", &note]);
    line(&["Date", &date]);
    line(&["Time", &t.time]);
    line(&["***End_of_Header***", ""]);
    line(&["", ""]);
    let per = |tag: &str, v: &str| {
        let mut cells = vec![tag.to_string()];
        cells.extend(std::iter::repeat_n(v.to_string(), n));
        cells.push(String::new());
        cells
    };
    let mut seg: Vec<Vec<String>> = Vec::new();
    seg.push(vec!["Notes".into(), note.clone()]);
    let mut channels = vec!["Channels".to_string(), n.to_string()];
    channels.extend(std::iter::repeat_n(String::new(), n));
    seg.push(channels);
    seg.push(per("Samples", &t.rows.len().to_string()));
    seg.push(per("Date", &date));
    seg.push(per("Time", &t.time));
    let mut units = vec!["Y_Unit_Label".to_string()];
    units.extend(ch.iter().map(|c| c.unit.clone()));
    units.push(String::new());
    seg.push(units);
    seg.push(per("X_Dimension", "Time"));
    seg.push(per("X0", "0.0000000000000000E+0"));
    let dx = t.sample_period_s;
    seg.push(per("Delta_X", &format!("{dx:.6}")));
    let mut end = vec!["***End_of_Header***".to_string()];
    end.extend(std::iter::repeat_n(String::new(), n + 1));
    seg.push(end);
    let mut names = vec![X_NAME.to_string()];
    names.extend(ch.iter().map(|c| c.name.clone()));
    names.push("Comment".into());
    seg.push(names);
    for cells in &seg {
        s.push_str(&cells.join("\t"));
        s.push('\n');
    }
    for row in &t.rows {
        let cells: Vec<String> = row
            .iter()
            .map(|v| v.map(fmt_number).unwrap_or_default())
            .collect();
        s.push_str(&cells.join("\t"));
        s.push('\n');
    }
    s.into_bytes()
}
