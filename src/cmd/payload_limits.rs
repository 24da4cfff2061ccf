//! `payload`'s flags of the static weighing's limits: when the bucket is in contact,
//! which windows may rest on the ground, which samples are too ill-conditioned to
//! weigh. Each is an override of the bundled default (src/analysis/defaults.toml).

use crate::analysis::defaults::Overrides;
use crate::analysis::loading::WeighSettings;
use crate::analysis::payload::Settings;

/// `payload`'s limits of the static weighing; unset, the bundled default.
#[derive(Debug, Clone, clap::Args)]
pub struct Limits {
    /// How far (N) Fx must fall below its out-of-contact level (the highest Fx of the
    /// steady windows) for the bucket to be in contact with a pile or a rig.
    /// Default: 5000 (src/analysis/defaults.toml).
    #[arg(value_parser = crate::limits::finite, long, value_name = "N")]
    pub contact_fx: Option<f64>,
    /// Steady windows with a mean L1ex below this (m) may rest on the ground and are
    /// not carry windows. Default: 0.05.
    #[arg(value_parser = crate::limits::finite, long, value_name = "M")]
    pub min_l1ex: Option<f64>,
    /// Samples whose conditioning figure |obs| (the sine of the angle between O->H
    /// and H->P) is below this get no Fx/Fz/payload: near the line O-H the estimate
    /// is singular. 0 keeps every sample. Default: 0.05.
    #[arg(value_parser = crate::limits::finite, long, value_name = "OBS")]
    pub min_obs: Option<f64>,
    /// Samples whose predicted standard uncertainty of the payload (pressure noise,
    /// sensor accuracy and the friction band through the estimate) exceeds this (kg)
    /// are left blank. Default: 500.
    #[arg(long, value_name = "KG")]
    pub max_u_kg: Option<f64>,
}

impl Limits {
    /// The bundled settings with the flags given; a flag out of its range is an error
    /// naming it and its value.
    pub fn settings(&self) -> anyhow::Result<(Settings, WeighSettings)> {
        Overrides {
            contact_fx_n: self.contact_fx,
            min_l1ex_m: self.min_l1ex,
            min_obs: self.min_obs,
            max_u_kg: self.max_u_kg,
        }
        .apply()
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_help_texts_name_the_bundled_defaults() {
        // `--contact-fx` and `--min-l1ex` say "Default: 5000" and "Default: 0.05".
        let d = crate::analysis::payload::Defaults::bundled().payload;
        assert_eq!(d.contact_fx_n, 5000.0);
        assert_eq!(d.min_l1ex_m, 0.05);
        // `--min-obs` says "Default: 0.05", `--max-u-kg` "Default: 500".
        assert_eq!(d.min_obs, 0.05);
        assert_eq!(
            crate::analysis::payload::Defaults::bundled().weigh.max_u_kg,
            500.0
        );
    }
}
