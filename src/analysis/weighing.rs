//! The payload pipeline over one log: reads a calibrated log into [`Samples`] (SI:
//! s, m, Pa, rad) and runs the payload analysis on it (per-sample estimates, steady
//! windows, contacts, cycles). Used by `payload`, the scale test and the payload
//! figure. Frames and signs as in [`crate::analysis::payload`]: Fx < 0 when the
//! bucket pushes on a pile, payload = -Fz / g (kg).

use std::path::Path;

use crate::analysis::payload::{
    self as pl, CalibrationUncertainty, Contact, Cycle, Samples, Series, Settings,
};
use crate::analysis::steady::Window;
use crate::calibrate::sensors::AngleSensor;
use crate::calibrate::{ApplyOptions, Calibration, load_calibrated};
use crate::log::Role;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};
use crate::units::{Quantity, Unit};

/// A log analysed.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Fx out of contact (N): see [`pl::fx_baseline`].
    pub fx_baseline_n: f64,
    pub series: Series,
    pub windows: Vec<Window>,
    /// Windows that qualify as carry windows (off the ground, out of contact).
    pub carry_windows: usize,
    pub contacts: Vec<Contact>,
    pub cycles: Vec<Cycle>,
}

/// Reads a log into [`Samples`] (calibrated; angle uncertainties from the calibration's
/// covariance where it fitted the angles). Returns the notes for stderr.
pub fn load_samples(
    path: &Path,
    map: Option<&Path>,
    calibration: Option<&Path>,
    m: &Machine,
    allow_extrapolation: bool,
) -> anyhow::Result<(Samples, Vec<String>)> {
    let opts = ApplyOptions {
        allow_extrapolation,
        ..Default::default()
    };
    let (c, notes) = load_calibrated(path, map, calibration, m, &opts)?;
    let p = c.pressures()?;
    let mut angle_u = None;
    if let Some(cp) = &c.calibration {
        let cal = Calibration::load(cp)?;
        let mut u = [vec![0.0; c.len()], vec![0.0; c.len()]];
        let mut any = false;
        for (k, (sensor, role)) in [
            (AngleSensor::BoomAngle, Role::BoomAngle),
            (AngleSensor::BellcrankAngle, Role::BellcrankAngle),
        ]
        .into_iter()
        .enumerate()
        {
            let (Some(fit), Some(col)) = (cal.angle(sensor), c.frame.get(&role)) else {
                continue;
            };
            if !matches!(col.unit.quantity(), Quantity::Voltage | Quantity::Current) {
                continue;
            }
            let unit: Unit = fit.unit()?;
            for (i, v) in col.values.iter().enumerate() {
                u[k][i] = fit.angle_std_deg(v / unit.to_si()).to_radians();
            }
            any = true;
        }
        if any {
            angle_u = Some(u);
        }
    }
    Ok((
        Samples {
            time: c.time.clone(),
            l1ex: c.l1ex.clone(),
            l2ex: c.l2ex.clone(),
            p: p.map(|v| v.to_vec()),
            angles: Some([c.boom_angle.clone(), c.bellcrank_angle.clone()]),
            angle_u,
        },
        notes,
    ))
}

/// Estimates, steady windows, contacts and cycles of a log.
/// `min_payload_kg`: carry windows with less payload are no cycle (the payload
/// command uses the defaults' `min_cycle_payload_kg`; the scale test takes every one).
pub fn analyse(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    st: &Settings,
    min_payload_kg: f64,
) -> anyhow::Result<Analysis> {
    let series = pl::series(m, kind, opts, s, st.min_obs);
    let found =
        pl::steady_windows(s, st).map_err(|e| anyhow::anyhow!("steady-state windows: {e}"))?;
    let baseline = pl::fx_baseline(&series, &found.windows);
    let contacts = pl::contacts_of(&s.time, &series, baseline, st);
    let carry_windows = found
        .windows
        .iter()
        .filter(|w| {
            let l1 = crate::analysis::steady::stats(&s.l1ex[w.range()]).mean;
            let fx = crate::analysis::steady::stats(&series.fx_n[w.range()]).mean;
            l1 >= st.min_l1ex_m && baseline - fx < st.contact_fx_n
        })
        .count();
    let cycles = pl::cycles(
        m,
        kind,
        opts,
        s,
        &series,
        &found.windows,
        &contacts,
        baseline,
        min_payload_kg,
        &CalibrationUncertainty::default(),
        st,
    );
    Ok(Analysis {
        fx_baseline_n: baseline,
        series,
        windows: found.windows,
        carry_windows,
        contacts,
        cycles,
    })
}
