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

/// Values given for the payload and weighing settings (flags of `payload` and
/// `chassis`), each replacing its bundled default once checked.
#[derive(Debug, Clone, Copy, Default)]
pub struct Overrides {
    /// `--contact-fx`, N: > 0.
    pub contact_fx_n: Option<f64>,
    /// `--min-l1ex`, m: finite.
    pub min_l1ex_m: Option<f64>,
    /// `--min-obs`: in [0, 1).
    pub min_obs: Option<f64>,
    /// `--max-u-kg`, kg: > 0.
    pub max_u_kg: Option<f64>,
}

impl Overrides {
    /// The bundled `[payload]` and `[weigh]` settings with the values given; a value
    /// out of its range is an error naming the flag and the value.
    pub fn apply(&self) -> anyhow::Result<(Settings, WeighSettings)> {
        let mut st = Defaults::bundled().payload;
        if let Some(f) = self.contact_fx_n {
            if !(f.is_finite() && f > 0.0) {
                anyhow::bail!("--contact-fx {f}: expected a positive force in N");
            }
            st.contact_fx_n = f;
        }
        if let Some(l) = self.min_l1ex_m {
            if !l.is_finite() {
                anyhow::bail!("--min-l1ex {l}: expected an extension in m");
            }
            st.min_l1ex_m = l;
        }
        if let Some(o) = self.min_obs {
            if !(0.0..1.0).contains(&o) {
                anyhow::bail!("--min-obs {o}: expected a conditioning figure in [0, 1)");
            }
            st.min_obs = o;
        }
        let mut wst = Defaults::bundled().weigh;
        if let Some(u) = self.max_u_kg {
            if !(u.is_finite() && u > 0.0) {
                anyhow::bail!("--max-u-kg {u}: expected a positive mass in kg");
            }
            wst.max_u_kg = u;
        }
        Ok((st, wst))
    }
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

    #[test]
    fn overrides_replace_the_defaults_and_refuse_values_out_of_range() {
        let d = Defaults::bundled();
        // Nothing given: the bundled values.
        let (st, wst) = Overrides::default().apply().unwrap();
        assert_eq!((st, wst), (d.payload, d.weigh));
        let given = Overrides {
            contact_fx_n: Some(4000.0),
            min_l1ex_m: Some(0.1),
            min_obs: Some(0.0),
            max_u_kg: Some(300.0),
        };
        let (st, wst) = given.apply().unwrap();
        assert_eq!(
            (st.contact_fx_n, st.min_l1ex_m, st.min_obs, wst.max_u_kg),
            (4000.0, 0.1, 0.0, 300.0)
        );
        // Each range edge: a force and a mass must be > 0, |obs| is a sine below 1.
        for (o, flag) in [
            (
                Overrides {
                    contact_fx_n: Some(0.0),
                    ..Default::default()
                },
                "--contact-fx 0",
            ),
            (
                Overrides {
                    min_l1ex_m: Some(f64::INFINITY),
                    ..Default::default()
                },
                "--min-l1ex inf",
            ),
            (
                Overrides {
                    min_obs: Some(1.0),
                    ..Default::default()
                },
                "--min-obs 1",
            ),
            (
                Overrides {
                    max_u_kg: Some(-1.0),
                    ..Default::default()
                },
                "--max-u-kg -1",
            ),
        ] {
            let e = o.apply().unwrap_err().to_string();
            assert!(e.starts_with(flag), "{e}");
        }
    }
}
