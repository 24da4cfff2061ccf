//! One log of a batch through the existing pipeline: ingest -> calibration ->
//! payload (`analysis::weighing`: every loading cycle weighed at its carry,
//! CoG-independent, docs/model.md §17), or, with a dynamics file, every lift weighed
//! in motion (`analysis::lifts`, docs/model.md §18). The result is typed rows for
//! the `lifts`, `trucks` and `logs` tables; times are seconds from the log's first
//! sample and, where the log has a start time stamp, seconds since 1970-01-01 in the
//! logger's clock (`*_epoch_s`). Masses in kg, lengths in m, pressures in bar.
//!
//! Truck totals of static cycles: the noise and holding-friction terms of the lifts
//! add in quadrature (independent), the pressure-accuracy and angle-calibration terms
//! linearly (the same sensors and calibration weigh every lift of the log).

use std::path::Path;

use crate::analysis::payload::{Cycle, Defaults};
use crate::analysis::weighing::analyse_with;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::calibrate::samples::load_samples_timed;
use crate::fleet::manifest::MachineEntry;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};

/// Settings every log of a batch is weighed with (part of the parameters' hash).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Settings {
    /// Consecutive lifts with no gap longer than this (s) load one truck.
    pub truck_gap_s: f64,
    /// In motion: a load's radius of gyration about its CoG (m).
    pub payload_gyration_m: f64,
    pub model: ModelKind,
    /// Also write the `samples` table (every sample's calibrated channels and forces).
    pub samples: bool,
}

/// One weighed lift.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct LiftRow {
    /// Its number in the log (1-based; in motion, among every candidate lift).
    pub lift: i64,
    pub start_s: f64,
    pub end_s: f64,
    pub window_start_s: f64,
    pub window_end_s: f64,
    pub payload_kg: f64,
    pub payload_u_kg: f64,
    pub load_dx_m: Option<f64>,
    pub l1ex_m: f64,
    pub obs: Option<f64>,
    pub payload_spread_kg: Option<f64>,
    pub quasi_static_kg: Option<f64>,
    pub residual_rms_lift_n: Option<f64>,
    /// The truck it loaded (1-based in the log).
    pub truck: i64,
}

/// One truck: consecutive lifts with no gap over `truck_gap_s`.
#[derive(Debug, Clone, PartialEq)]
pub struct TruckRow {
    pub truck: i64,
    pub lifts: i64,
    pub first_lift: i64,
    pub last_lift: i64,
    pub start_s: f64,
    pub end_s: f64,
    pub total_kg: f64,
    pub total_u_kg: f64,
}

/// A log weighed.
#[derive(Debug, Clone, PartialEq)]
pub struct Weighed {
    /// "static" (at each carry) or "in_motion".
    pub method: &'static str,
    pub start_time: Option<String>,
    pub start_epoch_s: Option<f64>,
    pub samples: usize,
    pub duration_s: f64,
    pub lifts: Vec<LiftRow>,
    pub trucks: Vec<TruckRow>,
    pub rejected_lifts: usize,
    /// Static: the empty level the dumps fell to (median m of the still, unloaded
    /// samples, kg): the empty bucket's reading.
    pub empty_level_kg: Option<f64>,
    pub contact_samples: usize,
    pub blank_samples: usize,
    /// (min, mean, max) of l1ex, l2ex (m) and the four pressures (bar).
    pub stats: [[Option<f64>; 3]; 6],
    pub warnings: Vec<String>,
    /// With `Settings::samples`: every sample, calibrated, with its forces.
    pub per_sample: Option<PerSample>,
}

/// Every sample of a log (SI: s, m, Pa, N, kg), the `samples` table's content.
#[derive(Debug, Clone, PartialEq)]
pub struct PerSample {
    pub samples: crate::analysis::payload::Samples,
    /// Total lift and tilt cylinder forces from the pressures (N), the external force
    /// at the bucket's reference point P (N) and the payload it holds there (kg): the
    /// quasi-static estimate of every sample (`analysis::payload::series`).
    pub series: crate::analysis::payload::Series,
    /// Static weighing: the CoG-independent payload (kg) and its u (kg, k = 1) per
    /// sample, and the contact flags; `None` in motion.
    pub mass_kg: Option<Vec<f64>>,
    pub mass_u_kg: Option<Vec<f64>>,
    pub contact: Option<Vec<bool>>,
}

/// Seconds since 1970-01-01 of an ISO 8601 local time (`YYYY-MM-DDTHH:MM:SS[.f]`).
pub fn epoch_s(iso: &str) -> Option<f64> {
    let (date, time) = iso.split_once(['T', ' '])?;
    let d: Vec<i64> = date
        .split('-')
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    let time: String = time
        .chars()
        .take_while(|c| c.is_ascii_digit() || *c == ':' || *c == '.')
        .collect();
    let t: Vec<f64> = time
        .split(':')
        .map(|v| v.parse().ok())
        .collect::<Option<_>>()?;
    if d.len() != 3 || t.len() != 3 || !(1..=12).contains(&d[1]) || !(1..=31).contains(&d[2]) {
        return None;
    }
    let days = crate::log::csv::fields::days_from_civil(d[0], d[1] as u32, d[2] as u32);
    Some(days as f64 * 86_400.0 + t[0] * 3600.0 + t[1] * 60.0 + t[2])
}

fn stats(v: &[f64], scale: f64) -> [Option<f64>; 3] {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        return [None; 3];
    }
    let min = f.iter().copied().fold(f64::INFINITY, f64::min);
    let max = f.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mean = f.iter().sum::<f64>() / f.len() as f64;
    [Some(min * scale), Some(mean * scale), Some(max * scale)]
}

/// Weighs one log of machine `e` (machine `m` already loaded).
pub fn weigh(path: &Path, e: &MachineEntry, m: &Machine, st: &Settings) -> anyhow::Result<Weighed> {
    let (s, notes, start_time) =
        load_samples_timed(path, e.map.as_deref(), e.calibration.as_deref(), m, false)?;
    if s.time.is_empty() {
        anyhow::bail!("{}: the log has no samples", path.display());
    }
    let mut w = Weighed {
        method: "static",
        start_epoch_s: start_time.as_deref().and_then(epoch_s),
        start_time,
        samples: s.time.len(),
        duration_s: s.time.last().copied().unwrap_or(0.0) - s.time[0],
        lifts: Vec::new(),
        trucks: Vec::new(),
        rejected_lifts: 0,
        empty_level_kg: None,
        contact_samples: 0,
        blank_samples: 0,
        stats: [
            stats(&s.l1ex, 1.0),
            stats(&s.l2ex, 1.0),
            stats(&s.p[0], 1e-5),
            stats(&s.p[1], 1e-5),
            stats(&s.p[2], 1e-5),
            stats(&s.p[3], 1e-5),
        ],
        warnings: notes.iter().map(|n| n.to_string()).collect(),
        per_sample: None,
    };
    match &e.dynamics {
        Some(d) => in_motion(&mut w, m, &s, d, st)?,
        None => at_carry(&mut w, m, &s, st)?,
    }
    if let Some(p) = &mut w.per_sample {
        p.samples = s;
    } else if st.samples {
        let min_obs = Defaults::bundled().payload.min_obs;
        let series = crate::analysis::payload::series(
            m,
            st.model,
            Options { minor_masses: true },
            &s,
            min_obs,
        );
        w.per_sample = Some(PerSample {
            samples: s,
            series,
            mass_kg: None,
            mass_u_kg: None,
            contact: None,
        });
    }
    Ok(w)
}

fn at_carry(
    w: &mut Weighed,
    m: &Machine,
    s: &crate::analysis::payload::Samples,
    st: &Settings,
) -> anyhow::Result<()> {
    let d = Defaults::bundled();
    let opts = Options { minor_masses: true };
    let a = analyse_with(
        m,
        st.model,
        opts,
        s,
        &d.payload,
        &d.weigh,
        d.payload.min_cycle_payload_kg,
    )?;
    w.rejected_lifts = a.rejected.len();
    w.empty_level_kg = a.loading.first().map(|c| c.empty_kg);
    w.contact_samples = a.weigh.contact.iter().filter(|c| **c).count();
    w.blank_samples = a.series.blank;
    w.lifts = a
        .cycles
        .iter()
        .enumerate()
        .map(|(k, c)| lift_of(k, c))
        .collect();
    let spans: Vec<(f64, f64)> = w.lifts.iter().map(|l| (l.start_s, l.end_s)).collect();
    for (t, group) in groups(&spans, st.truck_gap_s).into_iter().enumerate() {
        let (mut indep, mut sys) = (0.0, 0.0);
        for &i in &group {
            let u = &a.cycles[i].uncertainty;
            indep += u.pressure_noise_kg.powi(2) + u.holding_friction_kg.powi(2);
            sys += u.calibration_pressure_kg.unwrap_or(0.0) + u.calibration_pose_kg.unwrap_or(0.0);
            w.lifts[i].truck = t as i64 + 1;
        }
        let rows: Vec<&LiftRow> = group.iter().map(|&i| &w.lifts[i]).collect();
        w.trucks
            .push(truck_of(t, &rows, (indep + sys * sys).sqrt()));
    }
    if st.samples {
        // The samples themselves are moved in by `weigh`.
        w.per_sample = Some(PerSample {
            samples: Default::default(),
            series: a.series,
            mass_kg: Some(a.weigh.mass_kg),
            mass_u_kg: Some(a.weigh.u_kg),
            contact: Some(a.weigh.contact),
        });
    }
    Ok(())
}

fn lift_of(k: usize, c: &Cycle) -> LiftRow {
    LiftRow {
        lift: k as i64 + 1,
        start_s: c.dig_start_s.unwrap_or(c.start_s),
        end_s: c.dump_s.unwrap_or(c.end_s),
        window_start_s: c.start_s,
        window_end_s: c.end_s,
        payload_kg: c.payload_kg,
        payload_u_kg: c.uncertainty.total_kg,
        load_dx_m: c.load_dx_m,
        l1ex_m: c.l1ex_m,
        obs: Some(c.obs),
        payload_spread_kg: Some(c.payload_spread_kg),
        ..LiftRow::default()
    }
}

/// Indices of `spans` (start, end; sorted) grouped where the gap to the previous end is
/// at most `gap_s`.
fn groups(spans: &[(f64, f64)], gap_s: f64) -> Vec<Vec<usize>> {
    let mut out: Vec<Vec<usize>> = Vec::new();
    let mut last_end = f64::NEG_INFINITY;
    for (i, &(a, b)) in spans.iter().enumerate() {
        match out.last_mut() {
            Some(g) if a - last_end <= gap_s => g.push(i),
            _ => out.push(vec![i]),
        }
        last_end = b;
    }
    out
}

fn truck_of(t: usize, rows: &[&LiftRow], total_u_kg: f64) -> TruckRow {
    TruckRow {
        truck: t as i64 + 1,
        lifts: rows.len() as i64,
        first_lift: rows.first().map_or(0, |l| l.lift),
        last_lift: rows.last().map_or(0, |l| l.lift),
        start_s: rows.first().map_or(0.0, |l| l.start_s),
        end_s: rows.last().map_or(0.0, |l| l.end_s),
        total_kg: rows.iter().map(|l| l.payload_kg).sum(),
        total_u_kg,
    }
}

fn in_motion(
    w: &mut Weighed,
    m: &Machine,
    s: &crate::analysis::payload::Samples,
    dynamics: &Path,
    st: &Settings,
) -> anyhow::Result<()> {
    use crate::analysis::lifts;
    w.method = "in_motion";
    let d = DynamicsFile::load(dynamics)?;
    let p = crate::calibrate::motion::prepare(m, s, d.half_window_s);
    let lst = lifts::Settings {
        truck_gap_s: st.truck_gap_s,
        payload_gyration_m: st.payload_gyration_m,
    };
    let all = lifts::weigh(m, st.model, &d, &p, &lst);
    let trucks = lifts::trucks(&all, &d, st.truck_gap_s);
    w.rejected_lifts = all.iter().filter(|l| l.payload_kg.is_none()).count();
    for (k, l) in all.iter().enumerate() {
        let (Some(kg), Some(u)) = (l.payload_kg, l.payload_u_kg) else {
            continue;
        };
        let t = trucks.iter().position(|t| t.lifts.contains(&(k + 1)));
        w.lifts.push(LiftRow {
            lift: k as i64 + 1,
            start_s: l.start_s,
            end_s: l.end_s,
            window_start_s: l.window.map_or(l.start_s, |x| x.start_s),
            window_end_s: l.window.map_or(l.end_s, |x| x.end_s),
            payload_kg: kg,
            payload_u_kg: u,
            l1ex_m: l
                .window
                .map_or(f64::NAN, |x| 0.5 * (x.l1ex_from_m + x.l1ex_to_m)),
            quasi_static_kg: l.quasi_static_kg,
            residual_rms_lift_n: Some(l.quality.residual_rms_lift_n),
            truck: t.map_or(0, |t| t as i64 + 1),
            ..LiftRow::default()
        });
    }
    for (t, tr) in trucks.iter().enumerate() {
        let rows: Vec<&LiftRow> = w.lifts.iter().filter(|l| l.truck == t as i64 + 1).collect();
        let mut row = truck_of(t, &rows, tr.total_u_kg);
        row.total_kg = tr.total_kg;
        w.trucks.push(row);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_read_as_epoch_seconds() {
        // 2025-06-02 is day 20241 since 1970-01-01 (55 years, 14 leap days, 152 days).
        assert_eq!(
            epoch_s("2025-06-02T06:00:00"),
            Some(20241.0 * 86400.0 + 21600.0)
        );
        assert_eq!(epoch_s("1970-01-01T00:00:01.500"), Some(1.5));
        assert_eq!(epoch_s("2025-13-02T06:00:00"), None);
    }

    #[test]
    fn trucks_split_at_gaps() {
        // Gaps 10 s and 200 s: with 120 s the first two lifts are one truck.
        let g = groups(&[(0.0, 20.0), (30.0, 50.0), (250.0, 260.0)], 120.0);
        assert_eq!(g, vec![vec![0, 1], vec![2]]);
    }
}
