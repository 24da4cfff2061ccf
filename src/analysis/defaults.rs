//! The one defaults file (`src/analysis/defaults.toml`, embedded in the binary): what
//! counts as still (`[steady]`, for validate, fit-masses, payload, chassis and the
//! scale test alike) and the payload, weighing and scale-test thresholds. The
//! commands' flag defaults and the report's steps both read it, so a standalone run
//! and the report use the same numbers.

use crate::analysis::loading::WeighSettings;
use crate::analysis::payload::Settings;
use crate::analysis::scale::ScaleSettings;
use crate::analysis::steady::Limits;

/// The defaults file embedded in the binary.
pub const DEFAULTS_TOML: &str = include_str!("defaults.toml");

/// `[steady]`: the steady-state limits as the file writes them (pressure rate in
/// bar/s; [`Steady::limits`] gives them in SI).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Steady {
    /// Largest |dL/dt| of each extension that counts as still (m/s).
    pub max_extension_rate_m_per_s: f64,
    /// Largest |dp/dt| of each pressure that counts as still (bar/s).
    pub max_pressure_rate_bar_per_s: f64,
    /// The rates are least-squares slopes over this long a window (s).
    pub fit_window_s: f64,
    /// The shortest still window (s).
    pub min_duration_s: f64,
    /// Windows whose mean L1ex is below this (m) may rest on the ground: listed, left
    /// out of fits, statistics and carries.
    pub min_l1ex_m: f64,
}

impl Steady {
    /// The limits in SI (the pressure rate in Pa/s).
    pub fn limits(&self) -> Limits {
        Limits {
            extension_rate_m_per_s: self.max_extension_rate_m_per_s,
            pressure_rate_pa_per_s: self.max_pressure_rate_bar_per_s * 1e5,
            fit_window_s: self.fit_window_s,
            min_duration_s: self.min_duration_s,
        }
    }
}

/// The whole file: `[steady]`, `[payload]` (with the steady-state settings from
/// `[steady]`), `[weigh]` and `[scale]`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Defaults {
    pub steady: Steady,
    pub payload: Settings,
    pub weigh: WeighSettings,
    pub scale: ScaleSettings,
}

#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    steady: Steady,
    payload: Settings,
    weigh: WeighSettings,
    scale: ScaleSettings,
}

impl Defaults {
    /// The defaults embedded from `src/analysis/defaults.toml`.
    pub fn bundled() -> Defaults {
        Defaults::parse(DEFAULTS_TOML).expect("the bundled defaults parse")
    }

    /// A defaults file's text (every table and key required, none unknown).
    pub fn parse(text: &str) -> Result<Defaults, toml::de::Error> {
        let f: File = toml::from_str(text)?;
        let s = f.steady;
        let payload = Settings {
            max_extension_rate_m_per_s: s.max_extension_rate_m_per_s,
            max_pressure_rate_bar_per_s: s.max_pressure_rate_bar_per_s,
            fit_window_s: s.fit_window_s,
            min_duration_s: s.min_duration_s,
            min_l1ex_m: s.min_l1ex_m,
            ..f.payload
        };
        Ok(Defaults {
            steady: s,
            payload,
            weigh: f.weigh,
            scale: f.scale,
        })
    }
}

/// The bundled `[steady]` table (the flag defaults of validate and fit-masses).
pub fn steady() -> Steady {
    Defaults::bundled().steady
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_payload_takes_its_steady_state_settings_from_the_steady_table() {
        // One table, read by every command: the payload settings carry [steady]'s values.
        let d = Defaults::bundled();
        assert_eq!(
            d.payload.max_extension_rate_m_per_s,
            d.steady.max_extension_rate_m_per_s
        );
        assert_eq!(
            d.payload.max_pressure_rate_bar_per_s,
            d.steady.max_pressure_rate_bar_per_s
        );
        assert_eq!(d.payload.fit_window_s, d.steady.fit_window_s);
        assert_eq!(d.payload.min_duration_s, d.steady.min_duration_s);
        assert_eq!(d.payload.min_l1ex_m, d.steady.min_l1ex_m);
        // The SI limits: 2 bar/s is 2e5 Pa/s (1 bar = 1e5 Pa).
        let l = Steady {
            max_extension_rate_m_per_s: 0.002,
            max_pressure_rate_bar_per_s: 2.0,
            fit_window_s: 1.0,
            min_duration_s: 2.0,
            min_l1ex_m: 0.05,
        }
        .limits();
        assert_eq!(l.pressure_rate_pa_per_s, 2e5);
        assert_eq!(l.extension_rate_m_per_s, 0.002);
    }

    #[test]
    fn a_steady_key_left_in_the_payload_table_is_refused() {
        // The limits live in [steady] only: the same key under [payload] is an error,
        // not a second value.
        let text = DEFAULTS_TOML.replace("[payload]\n", "[payload]\nfit_window_s = 3.0\n");
        let e = Defaults::parse(&text).unwrap_err().to_string();
        assert!(e.contains("fit_window_s"), "{e}");
    }
}
