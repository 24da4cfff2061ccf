//! Units at the edges: parsing the unit labels that maps, headers and flags carry,
//! and converting to SI. Inside the program everything is SI (m, kg, N, Pa, rad, s,
//! V, A).

use std::fmt;
use std::str::FromStr;

/// What a unit measures.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Quantity {
    Voltage,
    Current,
    Pressure,
    Angle,
    Length,
    Time,
    Mass,
    Force,
    /// Angular rate (gyro channels: `boom_rate`, `bellcrank_rate`).
    AngularRate,
    /// Angular acceleration (`boom_accel`).
    AngularAcceleration,
}

/// A unit loadercal converts; anything else is kept as a label only.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Unit {
    V,
    MilliV,
    MilliA,
    Bar,
    MilliBar,
    Psi,
    MPa,
    KPa,
    Pa,
    Deg,
    Rad,
    M,
    Mm,
    S,
    Ms,
    Lb,
    Kg,
    N,
    KN,
    DegPerS,
    RadPerS,
    DegPerS2,
    RadPerS2,
}

impl Unit {
    /// Every unit, for messages.
    pub const ALL: [Unit; 23] = [
        Unit::V,
        Unit::MilliV,
        Unit::MilliA,
        Unit::Bar,
        Unit::MilliBar,
        Unit::Psi,
        Unit::MPa,
        Unit::KPa,
        Unit::Pa,
        Unit::Deg,
        Unit::Rad,
        Unit::M,
        Unit::Mm,
        Unit::S,
        Unit::Ms,
        Unit::Lb,
        Unit::Kg,
        Unit::N,
        Unit::KN,
        Unit::DegPerS,
        Unit::RadPerS,
        Unit::DegPerS2,
        Unit::RadPerS2,
    ];

    /// The canonical label.
    pub fn label(self) -> &'static str {
        match self {
            Unit::V => "V",
            Unit::MilliV => "mV",
            Unit::MilliA => "mA",
            Unit::Bar => "bar",
            Unit::MilliBar => "mbar",
            Unit::Psi => "psi",
            Unit::MPa => "MPa",
            Unit::KPa => "kPa",
            Unit::Pa => "Pa",
            Unit::Deg => "deg",
            Unit::Rad => "rad",
            Unit::M => "m",
            Unit::Mm => "mm",
            Unit::S => "s",
            Unit::Ms => "ms",
            Unit::Lb => "lb",
            Unit::Kg => "kg",
            Unit::N => "N",
            Unit::KN => "kN",
            Unit::DegPerS => "deg/s",
            Unit::RadPerS => "rad/s",
            Unit::DegPerS2 => "deg/s^2",
            Unit::RadPerS2 => "rad/s^2",
        }
    }

    pub fn quantity(self) -> Quantity {
        use Unit::*;
        match self {
            V | MilliV => Quantity::Voltage,
            MilliA => Quantity::Current,
            Bar | MilliBar | Psi | MPa | KPa | Pa => Quantity::Pressure,
            Deg | Rad => Quantity::Angle,
            M | Mm => Quantity::Length,
            S | Ms => Quantity::Time,
            Lb | Kg => Quantity::Mass,
            N | KN => Quantity::Force,
            DegPerS | RadPerS => Quantity::AngularRate,
            DegPerS2 | RadPerS2 => Quantity::AngularAcceleration,
        }
    }

    /// The factor that takes a value in this unit to SI (V, A, Pa, rad, m, s, kg, N,
    /// rad/s, rad/s^2).
    pub fn to_si(self) -> f64 {
        use Unit::*;
        match self {
            V => 1.0,
            MilliV => 1e-3,
            MilliA => 1e-3,
            Bar => 1e5,
            MilliBar => 100.0,
            Psi => 6_894.757_293_168_361,
            MPa => 1e6,
            KPa => 1e3,
            Pa => 1.0,
            Deg => std::f64::consts::PI / 180.0,
            Rad => 1.0,
            M => 1.0,
            Mm => 1e-3,
            S => 1.0,
            Ms => 1e-3,
            Lb => 0.453_592_37,
            Kg => 1.0,
            N => 1.0,
            KN => 1e3,
            DegPerS | DegPerS2 => std::f64::consts::PI / 180.0,
            RadPerS | RadPerS2 => 1.0,
        }
    }

    /// Converts `value` from this unit into `to` (same quantity).
    pub fn convert(self, value: f64, to: Unit) -> f64 {
        debug_assert_eq!(self.quantity(), to.quantity());
        value * self.to_si() / to.to_si()
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.label())
    }
}

/// A unit label loadercal does not convert.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error(
    "unknown unit \"{0}\" (expected one of V, mV, mA, bar, mbar, psi, MPa, kPa, Pa, deg, rad, m, mm, s, ms, lb, kg, N, kN, deg/s, rad/s, deg/s^2, rad/s^2)"
)]
pub struct UnknownUnit(pub String);

impl FromStr for Unit {
    type Err = UnknownUnit;
    fn from_str(s: &str) -> Result<Unit, UnknownUnit> {
        let t = s.trim();
        // Exact labels first (case matters for mV/MPa/mbar), then common spellings.
        for u in Unit::ALL {
            if u.label() == t {
                return Ok(u);
            }
        }
        let lower = t.to_ascii_lowercase();
        Ok(match lower.as_str() {
            "volt" | "volts" => Unit::V,
            "millivolt" | "millivolts" => Unit::MilliV,
            "ma" | "milliamp" | "milliamps" => Unit::MilliA,
            "bars" => Unit::Bar,
            "°" | "degree" | "degrees" | "grad" => Unit::Deg,
            "radian" | "radians" => Unit::Rad,
            "metre" | "meter" | "metres" | "meters" => Unit::M,
            "sec" | "second" | "seconds" => Unit::S,
            "lbs" | "pound" | "pounds" => Unit::Lb,
            "kn" => Unit::KN,
            "mpa" => Unit::MPa,
            "kpa" => Unit::KPa,
            "°/s" | "deg/sec" | "dps" => Unit::DegPerS,
            "rad/sec" => Unit::RadPerS,
            "°/s^2" | "°/s²" | "deg/s²" | "deg/s2" | "deg/sec^2" => Unit::DegPerS2,
            "rad/s²" | "rad/s2" | "rad/sec^2" => Unit::RadPerS2,
            _ => return Err(UnknownUnit(t.to_string())),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bar_to_pascal_and_psi() {
        assert_eq!(Unit::Bar.convert(1.0, Unit::Pa), 1e5);
        // 1 psi = 6894.757 Pa, so 1 bar = 14.5038 psi.
        assert!((Unit::Bar.convert(1.0, Unit::Psi) - 14.503_773_8).abs() < 1e-6);
    }

    #[test]
    fn labels_parse_and_unknown_ones_are_named() {
        assert_eq!("mV".parse::<Unit>().unwrap(), Unit::MilliV);
        assert_eq!("Volts".parse::<Unit>().unwrap(), Unit::V);
        assert_eq!("MPa".parse::<Unit>().unwrap(), Unit::MPa);
        // Gyro channels: deg/s and deg/s^2 to SI by pi / 180 (90 deg/s = pi/2 rad/s).
        assert_eq!("deg/s".parse::<Unit>().unwrap(), Unit::DegPerS);
        assert_eq!("°/s²".parse::<Unit>().unwrap(), Unit::DegPerS2);
        assert_eq!("rad/s".parse::<Unit>().unwrap(), Unit::RadPerS);
        assert_eq!(Unit::DegPerS.quantity(), Quantity::AngularRate);
        assert!((90.0 * Unit::DegPerS.to_si() - std::f64::consts::FRAC_PI_2).abs() < 1e-15);
        let err = "Grd C".parse::<Unit>().unwrap_err().to_string();
        assert!(err.contains("Grd C"), "{err}");
    }
}
