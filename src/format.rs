//! The one number formatter for text a person reads (report pages, tables, console
//! lines): a value held in SI, shown in a display unit ([`Unit`]), to the digits its
//! uncertainty supports or to a fixed count ([`Digits`]). Machine-readable outputs
//! (JSON, the data columns of CSV and xlsx) keep full precision and do not come here.
//!
//! With an uncertainty u the value is rounded to the decimal place of u's second
//! significant digit and u is shown to two significant digits (GUM 7.2.6): 1180.4 kg
//! with u = 12.3 kg reads "1180 ± 12 kg"; with u = 123 kg, "1180 ± 120 kg". Without
//! one, [`Digits::Sig`] keeps n significant digits (plain decimals from 1e-4 to 1e7,
//! exponent form `5.0e-13` outside), [`Digits::Decimals`] a fixed count after the
//! point. A value that rounds to zero prints as "0", never "-0"; a value that is not
//! finite prints as "–" (the JSON writes it as null).
//!
//! Units: forces in kN (the label says per cylinder or total, [`crate::table`]'s
//! column does it), payload in kg or t, lengths in m or mm, angles in deg, pressures
//! in bar, times in s.

/// A display unit: how a value held in SI is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// A pure number (a count, a ratio).
    One,
    /// A ratio shown as a percentage (the value is held as a fraction: 0.01 = 1 %).
    PctOfFraction,
    /// A value already in percent (e.g. `rms_pct`).
    Pct,
    M,
    Mm,
    /// Radians shown in degrees.
    DegOfRad,
    /// A value already in degrees (e.g. `rms_residual_deg`).
    Deg,
    N,
    KN,
    Kg,
    /// Kilograms shown in tonnes.
    T,
    /// Pascals shown in bar.
    BarOfPa,
    /// A value already in bar.
    Bar,
    S,
    V,
    /// Amperes shown in mA.
    MA,
    /// A first moment of mass.
    KgM,
}

impl Unit {
    /// The unit's symbol ("" for a pure number).
    pub fn label(self) -> &'static str {
        match self {
            Unit::One => "",
            Unit::PctOfFraction | Unit::Pct => "%",
            Unit::M => "m",
            Unit::Mm => "mm",
            Unit::DegOfRad | Unit::Deg => "deg",
            Unit::N => "N",
            Unit::KN => "kN",
            Unit::Kg => "kg",
            Unit::T => "t",
            Unit::BarOfPa | Unit::Bar => "bar",
            Unit::S => "s",
            Unit::V => "V",
            Unit::MA => "mA",
            Unit::KgM => "kg m",
        }
    }

    /// The value in this unit from its SI (or, for `Pct`, `Deg`, `Bar`, its stated) unit.
    pub fn of(self, v: f64) -> f64 {
        match self {
            Unit::PctOfFraction => v * 100.0,
            Unit::Mm => v * 1e3,
            Unit::DegOfRad => v.to_degrees(),
            Unit::KN => v * 1e-3,
            Unit::T => v * 1e-3,
            Unit::BarOfPa => v * 1e-5,
            Unit::MA => v * 1e3,
            _ => v,
        }
    }
}

/// How many digits a number gets.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Digits {
    /// n significant digits.
    Sig(u8),
    /// n digits after the decimal point.
    Decimals(u8),
    /// To the place of the second significant digit of this standard uncertainty
    /// (in the value's own unit, before display conversion).
    Uncertainty(f64),
}

/// Strips a leading minus from a number that reads as zero ("-0", "-0.00").
fn no_negative_zero(s: String) -> String {
    if s.starts_with('-') && s[1..].chars().all(|c| c == '0' || c == '.') {
        s[1..].to_string()
    } else {
        s
    }
}

/// The decimal exponent of |v| (v finite and non-zero).
fn exponent(v: f64) -> i32 {
    // format!'s own rounding decides the exponent, so 9.96 at 2 digits is 1.0e1.
    let s = format!("{:e}", v.abs());
    s.split('e')
        .nth(1)
        .and_then(|e| e.parse().ok())
        .unwrap_or(0)
}

/// `v` with `n` significant digits (n >= 1).
pub fn sig(v: f64, n: u8) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let n = n.max(1) as usize;
    let rounded: f64 = format!("{:.*e}", n - 1, v).parse().unwrap_or(v);
    let e = exponent(rounded);
    if !(-4..7).contains(&e) {
        return no_negative_zero(format!("{:.*e}", n - 1, rounded));
    }
    let d = (n as i32 - 1 - e).max(0) as usize;
    no_negative_zero(format!("{rounded:.d$}"))
}

/// `v` with `d` digits after the point.
pub fn decimals(v: f64, d: u8) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    no_negative_zero(format!("{v:.*}", d as usize))
}

/// The number of decimals that keeps two significant digits of `u` (may be
/// negative: round to tens, hundreds, ...); None when u is not a positive number.
pub fn decimals_of_uncertainty(u: f64) -> Option<i32> {
    (u.is_finite() && u > 0.0).then(|| 1 - exponent(u))
}

/// `v` rounded to `d` decimals, `d` possibly negative.
fn at_place(v: f64, d: i32) -> String {
    if d >= 0 {
        return decimals(v, d.min(15) as u8);
    }
    let p = 10f64.powi(-d);
    no_negative_zero(format!("{:.0}", (v / p).round() * p))
}

/// `v` (in `unit`'s source unit) as a number in the display unit, without the unit.
pub fn number(v: f64, unit: Unit, digits: Digits) -> String {
    let x = unit.of(v);
    match digits {
        Digits::Sig(n) => sig(x, n),
        Digits::Decimals(d) => decimals(x, d),
        Digits::Uncertainty(u) => match decimals_of_uncertainty(unit.of(u).abs()) {
            Some(d) => at_place(x, d),
            None => sig(x, 3),
        },
    }
}

/// `v` with its unit: "12.3 kN" (no space before "%").
pub fn quantity(v: f64, unit: Unit, digits: Digits) -> String {
    with_label(number(v, unit, digits), unit)
}

fn with_label(n: String, unit: Unit) -> String {
    match unit.label() {
        "" => n,
        "%" => format!("{n} %"),
        l => format!("{n} {l}"),
    }
}

/// `v ± u` to the digits u supports, with the unit: "1180 ± 12 kg". Without a
/// usable u (zero, negative, not finite) the value gets 3 significant digits.
pub fn with_uncertainty(v: f64, u: f64, unit: Unit) -> String {
    let du = unit.of(u).abs();
    match decimals_of_uncertainty(du) {
        Some(d) => with_label(
            format!("{} ± {}", at_place(unit.of(v), d), at_place(du, d)),
            unit,
        ),
        None => quantity(v, unit, Digits::Sig(3)),
    }
}

/// `v` to 7 significant digits, without conversion noise (2.6042062500000003 -> 2.604206).
pub fn sig7(v: f64) -> f64 {
    format!("{v:.6e}").parse().unwrap_or(v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn significant_digits_by_hand() {
        assert_eq!(sig(697.6255439814961, 6), "697.626");
        assert_eq!(sig(0.204822, 3), "0.205");
        assert_eq!(sig(42445.30403, 3), "42400");
        assert_eq!(sig(9.96, 2), "10");
        assert_eq!(sig(0.000996, 2), "0.0010");
        assert_eq!(sig(4.9738e-13, 2), "5.0e-13");
        assert_eq!(sig(-0.0004, 1), "-0.0004");
        assert_eq!(sig(0.0, 3), "0");
        assert_eq!(sig(f64::NAN, 3), "–");
    }

    #[test]
    fn the_uncertainty_sets_the_place() {
        // u = 12.3 kg: second significant digit in the units place.
        assert_eq!(with_uncertainty(1180.4, 12.3, Unit::Kg), "1180 ± 12 kg");
        // u = 123 kg: tens.
        assert_eq!(with_uncertainty(1184.0, 123.0, Unit::Kg), "1180 ± 120 kg");
        // u = 0.0042 m (4.2 mm): in m to 4 decimals, in mm to 1.
        assert_eq!(
            with_uncertainty(0.51234, 0.0042, Unit::M),
            "0.5123 ± 0.0042 m"
        );
        assert_eq!(
            with_uncertainty(0.51234, 0.0042, Unit::Mm),
            "512.3 ± 4.2 mm"
        );
        // u = 95 kg rounds to 2 digits at the units place, shown in t.
        assert_eq!(with_uncertainty(4412.0, 95.0, Unit::T), "4.412 ± 0.095 t");
        assert_eq!(with_uncertainty(-0.03, 5.0, Unit::Kg), "0.0 ± 5.0 kg");
        assert_eq!(with_uncertainty(10.0, 0.0, Unit::Kg), "10.0 kg");
    }

    #[test]
    fn display_units_convert_from_si() {
        assert_eq!(quantity(-31_700.0, Unit::KN, Digits::Sig(3)), "-31.7 kN");
        assert_eq!(
            quantity(0.0123, Unit::PctOfFraction, Digits::Decimals(2)),
            "1.23 %"
        );
        assert_eq!(
            quantity(
                std::f64::consts::FRAC_PI_2,
                Unit::DegOfRad,
                Digits::Decimals(1)
            ),
            "90.0 deg"
        );
        assert_eq!(quantity(1.5e7, Unit::BarOfPa, Digits::Sig(3)), "150 bar");
        assert_eq!(
            number(12_346.0, Unit::KN, Digits::Uncertainty(120.0)),
            "12.35"
        );
        assert_eq!(quantity(3.0, Unit::One, Digits::Sig(3)), "3.00");
    }
}
