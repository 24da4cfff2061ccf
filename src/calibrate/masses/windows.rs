//! Steady-state windows of one log averaged into fit-masses samples (docs/model.md
//! §12): mean extensions (m), total lift and tilt forces (N) with the standard error
//! of each mean; windows below the ground-contact L1ex are kept but excluded.

use super::Sample;
use crate::analysis::steady::Samples;
use crate::machine::Machine;
use crate::math::Real;

/// One steady-state window turned into a regression sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowSample {
    pub start_s: Real,
    pub end_s: Real,
    pub samples: usize,
    pub sample: Sample,
    /// Left out of the fit (the bucket may rest on the ground: L1ex below the limit).
    pub excluded: bool,
}

/// What counts as still, for [`window_samples`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindowRules {
    /// What counts as still (SI).
    pub limits: crate::analysis::steady::Limits,
    /// m: windows below are excluded (ground contact).
    pub min_l1ex: Real,
    /// N: the smallest standard error a window mean is given (sensor resolution).
    pub sigma_floor_n: Real,
}

/// Finds the steady-state windows of a log and averages each into a [`Sample`]:
/// mean L1ex, L2ex, total lift force (the per-actuator force from the pressures times
/// the count) and tilt force, with the standard error of each mean (floored).
/// Windows with mean L1ex below `min_l1ex` are marked excluded.
pub fn window_samples(
    m: &Machine,
    a: &Samples<'_>,
    rules: &WindowRules,
) -> Result<Vec<WindowSample>, crate::analysis::steady::SteadyError> {
    use crate::analysis::steady;
    let found = rules.limits.find(a)?;
    let (lc, tc) = (m.lift.count as Real, m.tilt.count as Real);
    let mut out = Vec::new();
    for w in &found.windows {
        let r = w.range();
        let lift: Vec<Real> = r
            .clone()
            .map(|i| {
                m.lift
                    .force_from_pressures(a.p_lift_piston[i], a.p_lift_rod[i])
                    * lc
            })
            .collect();
        let tilt: Vec<Real> = r
            .clone()
            .map(|i| {
                m.tilt
                    .force_from_pressures(a.p_tilt_piston[i], a.p_tilt_rod[i])
                    * tc
            })
            .collect();
        let (sl, st) = (steady::stats(&lift), steady::stats(&tilt));
        let (s1, s2) = (steady::stats(&a.l1ex[r.clone()]), steady::stats(&a.l2ex[r]));
        if sl.n == 0 || st.n == 0 || s1.n == 0 || s2.n == 0 {
            continue;
        }
        let se = |s: &steady::Stats| (s.std / (s.n as Real).sqrt()).max(rules.sigma_floor_n);
        out.push(WindowSample {
            start_s: w.start_time(a.time),
            end_s: w.end_time(a.time),
            samples: w.samples(),
            sample: Sample {
                l1ex: s1.mean,
                l2ex: s2.mean,
                lift_total: Some(sl.mean),
                tilt: Some(st.mean),
                sigma: (se(&sl), se(&st)),
            },
            excluded: s1.mean < rules.min_l1ex,
        });
    }
    Ok(out)
}

/// The windows of one calibrated log ([`window_samples`] over its arrays); a
/// steady-state error is prefixed with `log`, the file's name.
pub fn log_windows(
    m: &Machine,
    cal: &crate::calibrate::Calibrated,
    rules: &WindowRules,
    log: &str,
) -> anyhow::Result<Vec<WindowSample>> {
    let [plp, plr, ptp, ptr] = cal.pressures()?;
    let arrays = Samples {
        time: &cal.time,
        l1ex: &cal.l1ex,
        l2ex: &cal.l2ex,
        p_lift_piston: plp,
        p_lift_rod: plr,
        p_tilt_piston: ptp,
        p_tilt_rod: ptr,
    };
    use anyhow::Context as _;
    window_samples(m, &arrays, rules).with_context(|| log.to_string())
}

/// The windows of every log in turn, each with its log's name; `load` reads a log
/// through its map and calibration. A log without a window is named in a warning.
pub fn windows_of_logs(
    m: &Machine,
    logs: &[std::path::PathBuf],
    rules: &WindowRules,
    load: impl Fn(&std::path::Path) -> anyhow::Result<crate::calibrate::Calibrated>,
) -> anyhow::Result<Vec<(String, WindowSample)>> {
    let mut windows = Vec::new();
    for log in logs {
        let cal = load(log)?;
        let found = log_windows(m, &cal, rules, &log.display().to_string())?;
        if found.is_empty() {
            crate::console::warn(format!("{}: no steady-state window found", log.display()));
        }
        windows.extend(found.into_iter().map(|w| (log.display().to_string(), w)));
    }
    Ok(windows)
}
