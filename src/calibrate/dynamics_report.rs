//! What `fit-dynamics` reports (docs/model.md §18), from an [`Identified`]: the fit
//! residual per actuator (N per cylinder), each parameter with its standard error,
//! the strong correlations, what the lifts cannot identify and what lift would, the
//! test weights' identified CoG, the inertias and friction laws, and the weighing
//! window the lifts support. Its JSON is `fit-dynamics --format json` (and the
//! report's `[dynamics]` page); [`FitReport::text`] the readable summary. Units in
//! the key suffixes (N, kg, m, kg m^2, m/s).

use serde::Serialize;

use crate::calibrate::dynamics::Identified;
use crate::calibrate::dynamics_file::{TestWeight, UnidentifiedOut, Window};
use crate::calibrate::motion::MotionSource;
use crate::math::Real;
use crate::model::dynamics::Friction;

/// Correlations above this (absolute) are listed: the lifts tell the two apart poorly.
pub const STRONG_CORRELATION: Real = 0.95;

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CalibrationLiftOut {
    pub log: String,
    pub payload_kg: Real,
    /// Where its rates and accelerations came from (differentiator or gyro channels).
    pub motion_source: MotionSource,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParameterOut {
    pub parameter: String,
    pub estimate: Real,
    pub standard_error: Real,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationOut {
    pub a: String,
    pub b: String,
    pub correlation: Real,
}

#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BodyInertiaOut {
    pub body: String,
    /// About the body's CoG.
    pub inertia_kg_m2: Real,
}

/// The report of one identification.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FitReport {
    pub synthetic: bool,
    pub table: String,
    /// The dynamics file written.
    pub file: String,
    pub model: String,
    pub machine: String,
    pub calibration_lifts: Vec<CalibrationLiftOut>,
    pub rows_lift: usize,
    pub rows_tilt: usize,
    /// Fit residual RMS (measured - modelled force), N per cylinder.
    pub residual_rms_lift_n: Real,
    pub residual_rms_tilt_n: Real,
    pub rank: usize,
    pub parameter_count: usize,
    pub condition: Real,
    /// The normal equations were corrected for the differentiated accelerations' noise.
    pub noise_compensated: bool,
    pub parameters: Vec<ParameterOut>,
    pub strong_correlations: Vec<CorrelationOut>,
    /// Directions of the parameters the lifts do not determine (empty: all are).
    pub not_identifiable: Vec<UnidentifiedOut>,
    pub identifiability: String,
    pub test_weights: Vec<TestWeight>,
    pub inertia: Vec<BodyInertiaOut>,
    pub lift_friction: Friction,
    pub tilt_friction: Friction,
    pub window: Window,
}

impl FitReport {
    /// The report of `id`, whose file was written to `file`.
    pub fn new(id: &Identified, file: &str, synthetic: bool) -> FitReport {
        let f = &id.fit;
        let d = &id.file;
        let mut strong = Vec::new();
        for a in 0..f.names.len() {
            for b in a + 1..f.names.len() {
                let den = (f.covariance[a][a] * f.covariance[b][b]).sqrt();
                let r = if den > 0.0 {
                    f.covariance[a][b] / den
                } else {
                    0.0
                };
                if r.abs() > STRONG_CORRELATION {
                    strong.push(CorrelationOut {
                        a: f.names[a].clone(),
                        b: f.names[b].clone(),
                        correlation: r,
                    });
                }
            }
        }
        FitReport {
            synthetic,
            table: d.table.clone(),
            file: file.to_string(),
            model: d.model.clone(),
            machine: d.machine.clone(),
            calibration_lifts: id
                .lifts
                .iter()
                .map(|l| CalibrationLiftOut {
                    log: l.name.clone(),
                    payload_kg: l.payload_kg,
                    motion_source: l.data.source.clone(),
                })
                .collect(),
            rows_lift: f.rows[0],
            rows_tilt: f.rows[1],
            residual_rms_lift_n: f.residual_rms_n[0],
            residual_rms_tilt_n: f.residual_rms_n[1],
            rank: f.rank,
            parameter_count: f.names.len(),
            condition: f.condition,
            noise_compensated: f.noise_compensated,
            parameters: (0..f.names.len())
                .map(|i| ParameterOut {
                    parameter: f.names[i].clone(),
                    estimate: f.estimate[i],
                    standard_error: f.se[i],
                })
                .collect(),
            strong_correlations: strong,
            identifiability: if d.unidentified.is_empty() {
                "every parameter is identifiable from these lifts".into()
            } else {
                format!(
                    "{} directions are not identifiable from these lifts (left at 0; each names the lift that would determine it)",
                    d.unidentified.len()
                )
            },
            not_identifiable: d.unidentified.clone(),
            test_weights: d.weights.clone(),
            inertia: d
                .bodies
                .iter()
                .zip(&d.inertia_kg_m2)
                .map(|(b, i)| BodyInertiaOut {
                    body: b.clone(),
                    inertia_kg_m2: *i,
                })
                .collect(),
            lift_friction: d.lift_friction,
            tilt_friction: d.tilt_friction,
            window: d.window,
        }
    }

    /// The readable summary.
    pub fn text(&self) -> String {
        let mut s = format!(
            "fit-dynamics: {} lifts, {} lift rows, {} tilt rows; rank {} of {}, condition {:.3e}\n\
             residual RMS per cylinder: lift {:.0} N, tilt {:.0} N\n\n{:<44} {:>14} {:>12}\n",
            self.calibration_lifts.len(),
            self.rows_lift,
            self.rows_tilt,
            self.rank,
            self.parameter_count,
            self.condition,
            self.residual_rms_lift_n,
            self.residual_rms_tilt_n,
            "parameter",
            "estimate",
            "std error"
        );
        for p in &self.parameters {
            s.push_str(&format!(
                "{:<44} {:>14.5e} {:>12.3e}\n",
                p.parameter, p.estimate, p.standard_error
            ));
        }
        for l in self
            .calibration_lifts
            .iter()
            .filter(|l| l.motion_source.uses_gyro())
        {
            s.push_str(&format!("{}: {}\n", l.log, l.motion_source.text()));
        }
        for w in &self.test_weights {
            s.push_str(&format!(
                "test weight {} kg: CoG ({:.3}, {:.3}) m from H in the bucket frame, J_H {:.0} kg m^2\n",
                w.payload_kg, w.cog_x_m, w.cog_z_m, w.inertia_about_h_kg_m2
            ));
        }
        if !self.strong_correlations.is_empty() {
            s.push_str(&format!(
                "correlations above {STRONG_CORRELATION} (the lifts tell these apart poorly):\n"
            ));
            for c in &self.strong_correlations {
                s.push_str(&format!("  {} ~ {}: {:+.3}\n", c.a, c.b, c.correlation));
            }
        }
        s.push_str(if self.noise_compensated {
            "normal equations corrected for the differentiated accelerations' noise (docs/model.md §18)\n"
        } else {
            "not corrected for the accelerations' noise (the correction left the normal equations indefinite): inertias may be biased\n"
        });
        if self.not_identifiable.is_empty() {
            s.push_str(&self.identifiability);
            s.push('\n');
        }
        for u in &self.not_identifiable {
            let parts: Vec<String> = u
                .parameters
                .iter()
                .zip(&u.direction)
                .map(|(n, w)| format!("{w:+.2} {n}"))
                .collect();
            s.push_str(&format!(
                "not identifiable: {} (left at 0); would be: {}\n",
                parts.join(", "),
                u.hint
            ));
        }
        let w = &self.window;
        s.push_str(&format!(
            "weighing window supported: L1ex {:.3}..{:.3} m, rate up to {:.3} m/s, acceleration up to {:.3} m/s^2\n",
            w.l1ex_min_m, w.l1ex_max_m, w.rate_max_m_per_s, w.accel_max_m_per_s2
        ));
        s
    }
}
