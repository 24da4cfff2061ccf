//! LabVIEW TDMS (binary) writer: one segment (lead-in, metadata with a new object
//! list, contiguous little-endian raw data), TDMS version 4713. Objects: the root
//! (name, description and author properties saying SYNTHETIC), one group
//! [`GROUP`] and one DBL channel per column, the time stamps included as channel
//! `Time` (unit s). Channels carry `unit_string`, `wf_start_time`, `wf_start_offset`
//! and `wf_increment` (the nominal sample period) as LabVIEW waveforms do. A blank
//! cell is NaN.

use super::Table;
use super::campaign::parse_date;

/// The group every channel is written into.
pub const GROUP: &str = "Log";

const TOC_META_DATA: u32 = 1 << 1;
const TOC_NEW_OBJ_LIST: u32 = 1 << 2;
const TOC_RAW_DATA: u32 = 1 << 3;
const VERSION: u32 = 4713;
const TYPE_DOUBLE: u32 = 0x0A;
const TYPE_STRING: u32 = 0x20;
const TYPE_TIMESTAMP: u32 = 0x44;

enum Prop<'a> {
    Str(&'a str),
    F64(f64),
    /// Seconds since 1904-01-01 00:00 UTC (whole seconds).
    Time(i64),
}

fn put_str(buf: &mut Vec<u8>, s: &str) {
    buf.extend_from_slice(&(s.len() as u32).to_le_bytes());
    buf.extend_from_slice(s.as_bytes());
}

fn put_props(buf: &mut Vec<u8>, props: &[(&str, Prop)]) {
    buf.extend_from_slice(&(props.len() as u32).to_le_bytes());
    for (name, p) in props {
        put_str(buf, name);
        match p {
            Prop::Str(s) => {
                buf.extend_from_slice(&TYPE_STRING.to_le_bytes());
                put_str(buf, s);
            }
            Prop::F64(v) => {
                buf.extend_from_slice(&TYPE_DOUBLE.to_le_bytes());
                buf.extend_from_slice(&v.to_le_bytes());
            }
            Prop::Time(secs) => {
                buf.extend_from_slice(&TYPE_TIMESTAMP.to_le_bytes());
                buf.extend_from_slice(&0u64.to_le_bytes()); // fractions of a second (2^-64 s)
                buf.extend_from_slice(&secs.to_le_bytes());
            }
        }
    }
}

/// An object path component: the name in single quotes, quotes doubled.
fn quoted(name: &str) -> String {
    format!("'{}'", name.replace('\'', "''"))
}

/// Days from 1970-01-01 to a civil date (proleptic Gregorian).
fn days_from_civil(y: i64, m: i64, d: i64) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (m + 9) % 12;
    let doy = (153 * mp + 2) / 5 + d - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// Seconds between 1904-01-01 (the LabVIEW epoch) and 1970-01-01.
const LABVIEW_EPOCH_TO_UNIX_S: i64 = 2_082_844_800;

/// The TDMS bytes of a log.
pub fn write(t: &Table) -> anyhow::Result<Vec<u8>> {
    let (y, mo, d, h, mi, s) = parse_date(&t.date, &t.time)?;
    let start = days_from_civil(y as i64, mo as i64, d as i64) * 86_400
        + h as i64 * 3600
        + mi as i64 * 60
        + s as i64
        + LABVIEW_EPOCH_TO_UNIX_S;
    let note = t.note();
    let n = t.rows.len() as u64;
    let mut meta = Vec::new();
    meta.extend_from_slice(&(2 + t.columns.len() as u32).to_le_bytes());
    put_str(&mut meta, "/");
    meta.extend_from_slice(&u32::MAX.to_le_bytes());
    put_props(
        &mut meta,
        &[
            ("name", Prop::Str(t.stem())),
            ("description", Prop::Str(&note)),
            ("author", Prop::Str("loadercal synth")),
        ],
    );
    let group = format!("/{}", quoted(GROUP));
    put_str(&mut meta, &group);
    meta.extend_from_slice(&u32::MAX.to_le_bytes());
    put_props(&mut meta, &[("description", Prop::Str(&t.title))]);
    for c in &t.columns {
        put_str(&mut meta, &format!("{group}/{}", quoted(&c.name)));
        meta.extend_from_slice(&20u32.to_le_bytes()); // raw data index length
        meta.extend_from_slice(&TYPE_DOUBLE.to_le_bytes());
        meta.extend_from_slice(&1u32.to_le_bytes()); // array dimension
        meta.extend_from_slice(&n.to_le_bytes());
        put_props(
            &mut meta,
            &[
                ("unit_string", Prop::Str(&c.unit)),
                ("wf_start_time", Prop::Time(start)),
                ("wf_start_offset", Prop::F64(0.0)),
                ("wf_increment", Prop::F64(t.sample_period_s)),
            ],
        );
    }
    let mut raw = Vec::with_capacity(t.rows.len() * t.columns.len() * 8);
    for i in 0..t.columns.len() {
        for row in &t.rows {
            raw.extend_from_slice(&row[i].unwrap_or(f64::NAN).to_le_bytes());
        }
    }
    let mut out = Vec::with_capacity(28 + meta.len() + raw.len());
    out.extend_from_slice(b"TDSm");
    out.extend_from_slice(&(TOC_META_DATA | TOC_NEW_OBJ_LIST | TOC_RAW_DATA).to_le_bytes());
    out.extend_from_slice(&VERSION.to_le_bytes());
    out.extend_from_slice(&((meta.len() + raw.len()) as u64).to_le_bytes());
    out.extend_from_slice(&(meta.len() as u64).to_le_bytes());
    out.extend_from_slice(&meta);
    out.extend_from_slice(&raw);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn civil_days_match_known_dates() {
        // 1970-01-01 is day 0; 2000-03-01 is day 11017 (30 years of 365 days + 7 leap days + Jan + Feb 2000).
        assert_eq!(days_from_civil(1970, 1, 1), 0);
        assert_eq!(days_from_civil(2000, 3, 1), 11_017);
        // The LabVIEW epoch 1904-01-01 lies 2082844800 s before the Unix epoch.
        assert_eq!(
            -days_from_civil(1904, 1, 1) * 86_400,
            LABVIEW_EPOCH_TO_UNIX_S
        );
    }
}
