//! The fields of a delimited text line: delimiters, quoting, numbers with a
//! decimal point or comma, clock times and date-times (seconds since midnight, or
//! since 1970 with a date, UTC), and the civil-calendar conversions behind them.

/// How fields are separated.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Delim {
    Byte(u8),
    /// Runs of spaces and tabs.
    Whitespace,
}

impl Delim {
    pub(super) fn describe(self) -> String {
        match self {
            Delim::Byte(b'\t') => "tab".into(),
            Delim::Byte(b) => format!("{}", b as char),
            Delim::Whitespace => "spaces".into(),
        }
    }
}

/// What a field holds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Field {
    Blank,
    Num(f64),
    /// A clock time or date-time, in seconds (since midnight, or since 1970 with a date).
    Clock(f64),
    Bad,
}

/// What a column holds, from the first lines.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Kind {
    Number,
    Clock,
    /// Text only (an `Event` column): a label channel.
    Text,
    /// Blank in every first line: numbers, unless text turns up (then labels).
    Unknown,
}

/// One text line of the file.
#[derive(Debug, Clone, Copy)]
pub(super) struct Line<'a> {
    /// 1-based line number.
    pub(super) no: usize,
    /// Byte offset of its start.
    pub(super) start: usize,
    pub(super) text: &'a [u8],
}

pub(super) fn trim(b: &[u8]) -> &[u8] {
    b.trim_ascii()
}

pub(super) fn is_comment(line: &[u8]) -> bool {
    let t = trim(line);
    t.starts_with(b"#") || t.starts_with(b"%") || t.starts_with(b"//")
}

/// Decodes header text: UTF-8, else Windows-1252 (what LabVIEW on Windows writes).
pub(super) fn decode(b: &[u8]) -> String {
    match std::str::from_utf8(b) {
        Ok(s) => s.to_string(),
        Err(_) => encoding_rs::WINDOWS_1252.decode(b).0.into_owned(),
    }
}

/// Splits a line, honouring double quotes (for header and sniffing lines).
pub(super) fn split_quoted(line: &[u8], d: Delim) -> Vec<Vec<u8>> {
    if let Delim::Whitespace = d {
        return line
            .split(|b| *b == b' ' || *b == b'\t')
            .filter(|f| !f.is_empty())
            .map(unquote)
            .collect();
    }
    let Delim::Byte(delim) = d else {
        unreachable!()
    };
    let mut out = Vec::new();
    let mut cur = Vec::new();
    let mut in_q = false;
    let mut i = 0;
    while i < line.len() {
        let c = line[i];
        if in_q {
            if c == b'"' {
                if line.get(i + 1) == Some(&b'"') {
                    cur.push(b'"');
                    i += 1;
                } else {
                    in_q = false;
                }
            } else {
                cur.push(c);
            }
        } else if c == b'"' && trim(&cur).is_empty() {
            cur.clear();
            in_q = true;
        } else if c == delim {
            out.push(std::mem::take(&mut cur));
        } else {
            cur.push(c);
        }
        i += 1;
    }
    out.push(cur);
    out
}

pub(super) fn unquote(f: &[u8]) -> Vec<u8> {
    let t = trim(f);
    if t.len() >= 2 && t[0] == b'"' && t[t.len() - 1] == b'"' {
        t[1..t.len() - 1].to_vec()
    } else {
        t.to_vec()
    }
}

/// Powers of ten that are exact in f64.
pub(super) const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The common field `[-]digits[.digits]` by Clinger's fast path: with at most 15
/// significant digits (so the mantissa m < 2^53 is exact) and at most 22 decimals
/// (10^e exact), m / 10^e is one correctly rounded division: the same f64 as a
/// full parser gives. `None` for anything else (exponents, signs `+`, spaces,
/// longer mantissas), which the full parser then reads.
#[inline]
pub(super) fn decimal(f: &[u8]) -> Option<f64> {
    match decimal_prefix(f) {
        Some((v, used)) if used == f.len() => Some(v),
        _ => None,
    }
}

/// [`decimal`] of the longest start of `b` in its grammar, with the bytes it used:
/// the caller checks that a field ends there (one pass over a field, not a scan for
/// its end and then a parse). `None` without a digit, or with more digits or
/// decimals than the fast path takes.
///
/// The usual field (under 8 digits before and after the point, 8 bytes readable
/// at each) is read eight bytes at a time ([`digit_run`], [`digits_value`]); any
/// other goes byte by byte ([`decimal_prefix_bytes`]). Both give the same result.
#[inline]
pub(super) fn decimal_prefix(b: &[u8]) -> Option<(f64, usize)> {
    let (neg, start) = match b.first() {
        Some(b'-') => (true, 1),
        _ => (false, 0),
    };
    let word = |at: usize| {
        b.get(at..at + 8)
            .map(|w| u64::from_le_bytes(w.try_into().unwrap_or([0; 8])))
    };
    let Some(w) = word(start) else {
        return decimal_prefix_bytes(b);
    };
    let (d, ni) = digit_run(w);
    if ni == 8 {
        return decimal_prefix_bytes(b);
    }
    let mut m = digits_value(d, ni);
    let (mut i, mut nf) = (start + ni, 0);
    if b[i] == b'.' {
        let Some(w) = word(i + 1) else {
            return decimal_prefix_bytes(b);
        };
        let (d, n) = digit_run(w);
        if n == 8 {
            return decimal_prefix_bytes(b);
        }
        m = m * POW10_INT[n] + digits_value(d, n);
        nf = n;
        i += 1 + n;
    }
    // At most 15 significant digits: m < 10^15 (leading zeros add nothing to m).
    if ni + nf == 0 || m >= POW10_INT[15] {
        return None;
    }
    // m < 10^15 < 2^63: the signed conversion is exact and one instruction.
    let v = (m as i64) as f64 / POW10[nf];
    Some((if neg { -v } else { v }, i))
}

/// Powers of ten as integers, 10^0 ..= 10^15.
const POW10_INT: [u64; 16] = {
    let mut p = [1u64; 16];
    let mut k = 1;
    while k < 16 {
        p[k] = p[k - 1] * 10;
        k += 1;
    }
    p
};

/// Eight text bytes `w` (the first in the low byte) as digit values (`w` ^ '0' per
/// byte), and how many of them from the first are ASCII digits (8: all).
#[inline]
fn digit_run(w: u64) -> (u64, usize) {
    let d = w ^ 0x3030_3030_3030_3030;
    // A digit byte is 0..=9 after the xor: no high nibble, and none after adding 6.
    // Adding 6 may carry out of a byte that is not a digit, but only into later
    // bytes, which the count does not look at.
    let bad = (d | d.wrapping_add(0x0606_0606_0606_0606)) & 0xF0F0_F0F0_F0F0_F0F0;
    (d, (bad.trailing_zeros() / 8) as usize)
}

/// The number written by the first `n` (< 8) digit values of `d` ([`digit_run`]):
/// they are shifted to the top bytes (the bytes under them read as leading zeros)
/// and combined in pairs, quads, then the eight (three multiplications).
#[inline]
fn digits_value(d: u64, n: usize) -> u64 {
    if n == 0 {
        return 0;
    }
    let d = d << (8 * (8 - n));
    let v = d * 10 + (d >> 8);
    // The products' parts above 2^64 are not needed (wrapping, as in fast_float).
    let v = ((v & 0x0000_00FF_0000_00FF).wrapping_mul(100 + (1_000_000 << 32)))
        .wrapping_add(((v >> 16) & 0x0000_00FF_0000_00FF).wrapping_mul(1 + (10_000 << 32)))
        >> 32;
    u64::from(v as u32)
}

/// [`decimal_prefix`] byte by byte: for fields near the end of the text, with 8 or
/// more digits before or after the point, or without a digit.
pub(super) fn decimal_prefix_bytes(b: &[u8]) -> Option<(f64, usize)> {
    let (neg, mut i) = match b.first() {
        Some(b'-') => (true, 1),
        _ => (false, 0),
    };
    let (mut m, mut sig, mut frac, mut dot, mut any) = (0u64, 0u32, 0usize, false, false);
    while let Some(&c) = b.get(i) {
        match c {
            b'0'..=b'9' => {
                any = true;
                if m != 0 || c != b'0' {
                    sig += 1;
                }
                m = m * 10 + u64::from(c - b'0');
                if dot {
                    frac += 1;
                }
                if sig > 15 || frac > 22 {
                    return None;
                }
            }
            b'.' if !dot => dot = true,
            _ => break,
        }
        i += 1;
    }
    if !any {
        return None;
    }
    let v = m as f64 / POW10[frac];
    Some((if neg { -v } else { v }, i))
}

/// Parses a number, with `,` as the decimal mark if `comma`.
#[inline]
pub(super) fn number(f: &[u8], comma: bool) -> Option<f64> {
    if comma && f.contains(&b',') {
        let mut buf = [0u8; 64];
        if f.len() > buf.len() {
            return None;
        }
        for (i, &c) in f.iter().enumerate() {
            buf[i] = if c == b',' { b'.' } else { c };
        }
        fast_float2::parse::<f64, _>(&buf[..f.len()])
            .ok()
            .map(crate::log::mark_nan)
    } else {
        fast_float2::parse::<f64, _>(f)
            .ok()
            .map(crate::log::mark_nan)
    }
}

#[inline]
pub(super) fn classify(f: &[u8], comma: bool, kind: Kind) -> Field {
    let t = trim(f);
    if t.is_empty() {
        return Field::Blank;
    }
    if kind == Kind::Number
        && let Some(v) = number(t, comma)
    {
        return Field::Num(v);
    }
    match clock(t) {
        Some(s) => Field::Clock(s),
        None if kind == Kind::Clock => match number(t, comma) {
            Some(v) => Field::Num(v),
            None => Field::Bad,
        },
        None => Field::Bad,
    }
}

pub(super) fn digits(s: &[u8]) -> Option<u32> {
    if s.is_empty() || s.len() > 4 || !s.iter().all(u8::is_ascii_digit) {
        return None;
    }
    Some(s.iter().fold(0u32, |a, &d| a * 10 + u32::from(d - b'0')))
}

/// `HH:MM[:SS[.fff]]` as seconds since midnight.
pub(super) fn time_of_day(t: &[u8]) -> Option<f64> {
    let parts: Vec<&[u8]> = t.split(|b| *b == b':').collect();
    if parts.len() < 2 || parts.len() > 3 {
        return None;
    }
    let h = digits(parts[0])?;
    let m = digits(parts[1])?;
    let s = match parts.get(2) {
        Some(p) => {
            let txt: Vec<u8> = p
                .iter()
                .map(|&c| if c == b',' { b'.' } else { c })
                .collect();
            if txt.first().is_none_or(|c| !c.is_ascii_digit()) {
                return None;
            }
            fast_float2::parse::<f64, _>(&txt).ok()?
        }
        None => 0.0,
    };
    if h > 47 || m > 59 || !(0.0..61.0).contains(&s) {
        return None;
    }
    Some(f64::from(h) * 3600.0 + f64::from(m) * 60.0 + s)
}

/// Days from 1970-01-01 to a civil date (proleptic Gregorian).
pub(crate) fn days_from_civil(y: i64, m: u32, d: u32) -> i64 {
    let y = if m <= 2 { y - 1 } else { y };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let mp = (i64::from(m) + 9) % 12;
    let doy = (153 * mp + 2) / 5 + i64::from(d) - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    era * 146_097 + doe - 719_468
}

/// The civil date of a day count since 1970-01-01.
pub(crate) fn civil_from_days(z: i64) -> (i64, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (yoe + era * 400 + i64::from(m <= 2), m, d)
}

/// Seconds since midnight as `HH:MM:SS.mmm`.
pub(crate) fn time_of_day_text(seconds: f64) -> String {
    let ms = (seconds * 1000.0).round() as i64;
    format!(
        "{:02}:{:02}:{:02}.{:03}",
        ms / 3_600_000,
        ms / 60_000 % 60,
        ms / 1000 % 60,
        ms % 1000
    )
}

/// Seconds since 1970 as ISO 8601 text (milliseconds).
pub(crate) fn iso(seconds: f64) -> String {
    let ms = (seconds * 1000.0).round() as i64;
    let days = ms.div_euclid(86_400_000);
    let rem = ms.rem_euclid(86_400_000);
    let (y, m, d) = civil_from_days(days);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}.{:03}",
        rem / 3_600_000,
        rem / 60_000 % 60,
        rem / 1000 % 60,
        rem % 1000
    )
}

/// A clock time (`12:00:01.5`) in seconds since midnight, or a date-time
/// (`2024-05-01 12:00:00`, `2024-05-01T12:00:00`, `01.05.2024 12:00:00`,
/// `2024/05/01 12:00`) in seconds since 1970 plus 1e10 (so the two never mix up).
pub(super) fn clock(t: &[u8]) -> Option<f64> {
    if !t.contains(&b':') {
        return None;
    }
    let sep = t.iter().position(|&b| b == b' ' || b == b'T');
    let Some(sep) = sep else {
        return time_of_day(t);
    };
    let (date, time) = (&t[..sep], trim(&t[sep + 1..]));
    let tod = time_of_day(time)?;
    let parts: Vec<&[u8]> = date
        .split(|b| *b == b'-' || *b == b'/' || *b == b'.')
        .collect();
    if parts.len() != 3 {
        return None;
    }
    let (y, m, d) = if parts[0].len() == 4 {
        (digits(parts[0])?, digits(parts[1])?, digits(parts[2])?)
    } else if parts[2].len() == 4 {
        (digits(parts[2])?, digits(parts[1])?, digits(parts[0])?)
    } else {
        return None;
    };
    if !(1..=12).contains(&m) || !(1..=31).contains(&d) {
        return None;
    }
    Some(DATE_OFFSET + days_from_civil(i64::from(y), m, d) as f64 * 86_400.0 + tod)
}

/// Date-times carry this offset to tell them from times of day.
pub(super) const DATE_OFFSET: f64 = 1e10;
