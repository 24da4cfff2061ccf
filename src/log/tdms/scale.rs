//! The scaling chain of a TDMS channel (`NI_Scale[n]_*`: Linear and Polynomial
//! scales, read from the channel, its group or the file, as npTDMS does), and the
//! text of property values (numbers, timestamps as ISO 8601 UTC).

use super::meta::{Object, Prop};

/// `NI_Number_Of_Scales`, or one more than the highest `NI_Scale[n]_Scale_Type`.
pub(super) fn number_of_scales(o: &Object) -> Option<usize> {
    if let Some(n) = o.prop("NI_Number_Of_Scales").and_then(Prop::as_f64) {
        return (0.0..1e6).contains(&n).then_some(n as usize);
    }
    o.props
        .iter()
        .filter_map(|(k, _)| {
            k.strip_prefix("NI_Scale[")?
                .strip_suffix("]_Scale_Type")?
                .parse::<usize>()
                .ok()
        })
        .max()
        .map(|m| m + 1)
}

/// The scaled values of the last scale of `sp`'s scaling chain, from the raw values
/// (`raw`, plain data) or the DAQmx scaler outputs (`scalers`, by scale id).
pub(super) fn scale(
    sp: &Object,
    raw: Option<&Vec<f64>>,
    scalers: &[(u32, Vec<f64>)],
) -> Result<Vec<f64>, String> {
    let n = number_of_scales(sp).unwrap_or(0);
    if n == 0 {
        return Err("no scales".into());
    }
    compute_scale(sp, n - 1, raw, scalers, n + 1)
}

const RAW_INPUT: f64 = 4_294_967_295.0;

fn compute_scale(
    sp: &Object,
    index: usize,
    raw: Option<&Vec<f64>>,
    scalers: &[(u32, Vec<f64>)],
    depth: usize,
) -> Result<Vec<f64>, String> {
    if depth == 0 {
        return Err("the NI_Scale input sources form a loop".into());
    }
    let key = |s: &str| format!("NI_Scale[{index}]_{s}");
    let num = |s: &str| -> Result<f64, String> {
        sp.prop(&key(s))
            .and_then(Prop::as_f64)
            .ok_or_else(|| format!("{} is missing or not a number", key(s)))
    };
    let input = |s: &str| -> Result<Vec<f64>, String> {
        let src = sp.prop(&key(s)).and_then(Prop::as_f64).unwrap_or(RAW_INPUT);
        if src == RAW_INPUT || src < 0.0 {
            // DAQmx data has no raw values of its own: take its first scaler.
            return match raw {
                Some(r) => Ok(r.clone()),
                None if !scalers.is_empty() => Ok(first_scaler(scalers)),
                None => Err("DAQmx data without scalers cannot take the raw input source".into()),
            };
        }
        compute_scale(sp, src as usize, raw, scalers, depth - 1)
    };
    match sp.prop(&key("Scale_Type")) {
        None => scalers
            .iter()
            .find(|(id, _)| *id as usize == index)
            .map(|(_, v)| v.clone())
            .ok_or_else(|| {
                format!("scale {index} has no NI_Scale[{index}]_Scale_Type and no DAQmx scaler")
            }),
        Some(Prop::Text(t)) if t == "Linear" => {
            let slope = num("Linear_Slope")?;
            let intercept = num("Linear_Y_Intercept")?;
            let mut v = input("Linear_Input_Source")?;
            for x in &mut v {
                *x = *x * slope + intercept;
            }
            Ok(v)
        }
        Some(Prop::Text(t)) if t == "Polynomial" => {
            let size = sp
                .prop(&key("Polynomial_Coefficients_Size"))
                .and_then(Prop::as_f64)
                .map_or(4, |s| s.clamp(0.0, 64.0) as usize);
            let coeffs: Vec<f64> = (0..size)
                .map(|i| num(&format!("Polynomial_Coefficients[{i}]")))
                .collect::<Result<_, _>>()?;
            let mut v = input("Polynomial_Input_Source")?;
            for x in &mut v {
                *x = coeffs.iter().rev().fold(0.0, |acc, c| acc * *x + c);
            }
            Ok(v)
        }
        Some(other) => Err(format!(
            "scale type {} is not supported (Linear, Polynomial)",
            prop_text(other)
        )),
    }
}

/// A property as text: numbers in Rust's shortest round-trip form, times ISO 8601.
pub(super) fn prop_text(p: &Prop) -> String {
    match p {
        Prop::Int(v) => v.to_string(),
        Prop::UInt(v) => v.to_string(),
        Prop::Float(v) => number_text(*v, v.to_string(), format!("{v:e}")),
        Prop::Single(v) => number_text(f64::from(*v), v.to_string(), format!("{v:e}")),
        Prop::Bool(b) => b.to_string(),
        Prop::Text(s) => s.clone(),
        Prop::Time(s, f) => iso_time(*s, *f),
        Prop::Complex(re, im) => format!("{re}{im:+}i"),
    }
}

/// Plain decimals for everyday magnitudes, exponent form for tiny or huge ones
/// (Rust's Display never uses an exponent: 1e-300 would be 300 zeros).
fn number_text(v: f64, plain: String, exp: String) -> String {
    if v == 0.0 || !v.is_finite() || (1e-4..1e15).contains(&v.abs()) {
        plain
    } else {
        exp
    }
}

/// Seconds since 1904-01-01 00:00 UTC (+ fraction / 2^64) as ISO 8601 UTC text,
/// with up to 9 fraction digits (trailing zeros dropped).
pub(super) fn iso_time(secs: i64, frac: u64) -> String {
    const EPOCH_1904_TO_1970: i128 = 2_082_844_800;
    let unix = i128::from(secs) - EPOCH_1904_TO_1970;
    let days = unix.div_euclid(86_400);
    let sod = unix.rem_euclid(86_400);
    let (y, m, d) = civil_from_days(days);
    let (hh, mm, ss) = (sod / 3600, (sod / 60) % 60, sod % 60);
    let nanos = (u128::from(frac) * 1_000_000_000) >> 64;
    let mut s = format!("{y:04}-{m:02}-{d:02}T{hh:02}:{mm:02}:{ss:02}");
    if nanos > 0 {
        let f = format!("{nanos:09}");
        s.push('.');
        s.push_str(f.trim_end_matches('0'));
    }
    s.push('Z');
    s
}

/// Days since 1970-01-01 -> (year, month, day) in the proleptic Gregorian calendar
/// (H. Hinnant's algorithm).
fn civil_from_days(z: i128) -> (i128, u32, u32) {
    let z = z + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z.rem_euclid(146_097);
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let y = yoe + era * 400;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    (if m <= 2 { y + 1 } else { y }, m, d)
}

pub(super) fn first_scaler(scaled: &[(u32, Vec<f64>)]) -> Vec<f64> {
    scaled
        .iter()
        .min_by_key(|(id, _)| *id)
        .map(|(_, v)| v.clone())
        .unwrap_or_default()
}
