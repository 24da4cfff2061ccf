//! The full-precision text of an `f64` that data columns carry (per-sample CSV):
//! the shortest digits that read back to the same bits, in plain decimal notation
//! (never an exponent), as Rust's `{}` prints it, written without `fmt`'s machinery.
//! The digits come from Żmij (the `zmij` crate: Schubfach's shortest digits in
//! Ryu's text); only the layout is ours. Where two shortest digit strings are
//! equally close to the value (an exact tie, as 1658206780088562.25 between
//! ...562.2 and ...562.3), the last digit may differ from std's; both read back to
//! the same bits. A `payload` run on a long log formats tens of millions of
//! values, and `fmt`'s path was a quarter of its time.

/// Appends the text of `format!("{v}")` for a finite `v` (also `-0` for -0.0; an
/// exact tie as above may end in the even digit instead).
/// Not finite: appends `NaN`, `inf` or `-inf`, as `{}` does.
pub fn push(out: &mut String, v: f64) {
    if !v.is_finite() {
        out.push_str(if v.is_nan() {
            "NaN"
        } else if v > 0.0 {
            "inf"
        } else {
            "-inf"
        });
        return;
    }
    let mut buf = zmij::Buffer::new();
    let s = buf.format_finite(v);
    // Without an exponent Żmij's text is std's but for a trailing ".0" on whole
    // numbers (the values of a log almost always: 1e-5 <= |v| < 1e16).
    // An exponent is the text's last 5 bytes at most (`e-308`): look there only, by
    // hand (`contains` is a memchr call, and `rev().take(5)` was as slow: measured
    // on the 830k-sample log's payload.csv).
    let b = s.as_bytes();
    #[allow(clippy::manual_contains)]
    let plain = !b[b.len().saturating_sub(5)..].iter().any(|&c| c == b'e');
    if plain {
        out.push_str(s.strip_suffix(".0").unwrap_or(s));
        return;
    }
    layout(out, s.as_bytes());
}

/// Appends Żmij's text `s` (`1.5e-7`, `1.5e+21` or plain) in std's plain decimal
/// layout: the digits without leading or trailing zeros around the point.
fn layout(out: &mut String, s: &[u8]) {
    let (neg, s) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        _ => (false, s),
    };
    let (mantissa, exp) = match s.iter().position(|&c| c == b'e') {
        Some(k) => (&s[..k], parse_exp(&s[k + 1..])),
        None => (s, 0),
    };
    // Digits without the point; `point` = digits before the decimal point.
    let mut digits = [0u8; 24];
    let (mut n, mut point) = (0usize, mantissa.len() as i32);
    for (k, &c) in mantissa.iter().enumerate() {
        if c == b'.' {
            point = k as i32;
        } else {
            digits[n] = c;
            n += 1;
        }
    }
    point += exp;
    let lead = digits[..n].iter().take_while(|&&c| c == b'0').count();
    let mut d = &digits[lead..n];
    point -= lead as i32;
    while let Some((&b'0', rest)) = d.split_last() {
        d = rest;
    }
    if neg {
        out.push('-');
    }
    if d.is_empty() {
        out.push('0');
        return;
    }
    if point <= 0 {
        out.push_str("0.");
        (0..-point).for_each(|_| out.push('0'));
        out.extend(ascii(d));
    } else if point as usize >= d.len() {
        out.extend(ascii(d));
        (0..point as usize - d.len()).for_each(|_| out.push('0'));
    } else {
        let (int, frac) = d.split_at(point as usize);
        out.extend(ascii(int));
        out.push('.');
        out.extend(ascii(frac));
    }
}

/// The digits as text (ASCII, so each byte is its char: no UTF-8 check per value).
fn ascii(b: &[u8]) -> impl Iterator<Item = char> + '_ {
    b.iter().map(|&c| char::from(c))
}

fn parse_exp(s: &[u8]) -> i32 {
    let (neg, s) = match s.first() {
        Some(b'-') => (true, &s[1..]),
        Some(b'+') => (false, &s[1..]),
        _ => (false, s),
    };
    let e = s.iter().fold(0i32, |e, &c| e * 10 + (c - b'0') as i32);
    if neg { -e } else { e }
}

#[cfg(test)]
mod tests {
    use super::{layout, push};

    #[test]
    fn the_plain_path_is_the_general_layout_of_the_digits_text() {
        // Whole numbers ("90687.0"), fractions, -0.0, the edges of the plain
        // range (1e-5, just under 1e16) and random doubles in a log's ranges: the
        // shortcut's text is the digit layout's.
        let mut x = 0x2545_f491_4f6c_dd1du64;
        let mut values = vec![
            0.0,
            -0.0,
            1.0,
            90687.0,
            -3.5,
            1e-5,
            9.999999999999998e15,
            0.017,
        ];
        for _ in 0..20_000 {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            let u = (x >> 11) as f64 / (1u64 << 53) as f64;
            values.push((u - 0.5) * 10f64.powi((x % 23) as i32 - 6));
        }
        let mut plain = 0;
        for v in values {
            let mut buf = zmij::Buffer::new();
            let r = buf.format_finite(v);
            if r.contains('e') {
                continue;
            }
            plain += 1;
            let mut general = String::new();
            layout(&mut general, r.as_bytes());
            assert_eq!(text(v), general, "{v:e}");
        }
        assert!(plain > 15_000, "{plain} plain values checked");
    }

    fn text(v: f64) -> String {
        let mut s = String::new();
        push(&mut s, v);
        s
    }

    #[test]
    fn special_values_print_as_std_prints_them() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            123.0,
            1e-7,
            1.5e-7,
            1e16,
            1.5e21,
            1e300,
            f64::MAX,
            f64::MIN_POSITIVE,
            5e-324,
            -5e-324,
            0.00001,
            123456.789,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(text(v), format!("{v}"), "{v:e}");
        }
    }

    #[test]
    fn two_hundred_thousand_random_doubles_read_back_and_match_std() {
        // Random bit patterns (every exponent) and values in a log's ranges
        // (pressures, extensions, forces) rounded to logger resolutions: each text
        // reads back to the same bits and has std's length; it is std's text except
        // on exact ties (a handful of the random bit patterns, none of the rounded
        // values).
        let mut x = 0x9e37_79b9_7f4a_7c15u64;
        let mut next = || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let (mut checked, mut ties) = (0, 0);
        for k in 0..200_000 {
            let v = match k % 3 {
                0 => f64::from_bits(next()),
                1 => (next() % 4_000_000) as f64 / 1000.0 - 2000.0,
                _ => (next() as f64 / u64::MAX as f64 - 0.5) * 3e5,
            };
            let (ours, std) = (text(v), format!("{v}"));
            if v.is_finite() {
                let back: f64 = ours.parse().expect("a number");
                assert_eq!(back.to_bits(), v.to_bits(), "{ours} for {v:e}");
            }
            assert_eq!(ours.len(), std.len(), "{ours} vs {std}");
            if ours != std {
                assert!(k % 3 != 1, "a rounded value differs: {ours} vs {std}");
                ties += 1;
            }
            checked += 1;
        }
        assert_eq!(checked, 200_000);
        assert!(ties < 100, "{ties} texts differ from std");
    }
}
