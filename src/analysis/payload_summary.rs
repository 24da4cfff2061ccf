//! The outputs of a payload analysis ([`crate::analysis::weighing::Analysis`]) of one
//! log: the JSON summary (its struct), the summary for a person (text), the
//! per-sample CSV and the cycles CSV; [`weigh_log`] runs the analysis and builds
//! them. `loadercal payload` writes them; nothing here writes a file, and the only
//! file read is the truth beside a SYNTHETIC log ([`cycle_truth::beside`]).

use serde::Serialize;

use crate::analysis::carry::LoadingCycle;
use crate::analysis::cycle_truth::{self, TruthCheck};
use crate::analysis::loading::{WeighSeries, WeighSettings};
use crate::analysis::payload::{Contact, Cycle, Samples, Series, Settings};
use crate::analysis::weighing::Analysis;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};

/// The JSON summary.
#[derive(Debug, Serialize)]
pub struct Summary<'a> {
    log: String,
    pub synthetic: bool,
    model: ModelKind,
    minor_masses: bool,
    machine: &'a str,
    samples: usize,
    duration_s: f64,
    blank_samples: usize,
    failed_samples: usize,
    /// Samples left blank because |obs| < settings.min_obs.
    near_singular_samples: usize,
    first_failure: Option<String>,
    settings: &'a Settings,
    weigh_settings: &'a WeighSettings,
    /// Samples left blank because the predicted u of the payload > max_u_kg.
    ill_conditioned_samples: usize,
    /// Samples flagged as in contact (the CoG-independent tests).
    contact_samples: usize,
    steady_windows: usize,
    carry_windows: usize,
    /// Fx out of contact (N): the median of the steady windows' mean Fx; not zero
    /// where the model misses something. Null without a steady window out of contact.
    fx_baseline_n: Option<f64>,
    /// The horizontal-force peaks (pile contacts or pushes).
    peaks: Peaks<'a>,
    /// Loading cycles found (the length of `cycles`).
    cycle_count: usize,
    cycles: Vec<CycleOut<'a>>,
    /// Loaded stretches ending in a dump without a weighed carry, with the reason.
    rejected_cycles: &'a [LoadingCycle],
    /// Fx over the first and the last second of the log (N): near zero out of contact.
    fx_start_n: f64,
    fx_end_n: f64,
    /// With a SYNTHETIC truth `<stem>.truth.toml` beside the log: each truth cycle's
    /// mass against the payload weighed.
    #[serde(skip_serializing_if = "Option::is_none")]
    synthetic_truth: Option<TruthCheck>,
}

#[derive(Debug, Serialize)]
struct Peaks<'a> {
    count: usize,
    times_s: Vec<f64>,
    fx_n: Vec<f64>,
    contacts: &'a [Contact],
}

#[derive(Debug, Serialize)]
struct CycleOut<'a> {
    #[serde(flatten)]
    cycle: &'a Cycle,
    /// Standard uncertainty (kg, coverage factor k = 1).
    payload_u_kg: f64,
    payload_kn: f64,
    fx_at_p_n: f64,
    fz_at_p_n: f64,
}

/// Mean of the finite values whose time lies within 1 s of `edge` on its side: the
/// first second (`start` true: t - edge < 1 s) or the last (edge - t < 1 s).
fn mean_over(time: &[f64], v: &[f64], edge: f64, start: bool) -> f64 {
    let sel: Vec<f64> = time
        .iter()
        .zip(v)
        .filter(|(t, _)| {
            if start {
                **t - edge < 1.0
            } else {
                edge - **t < 1.0
            }
        })
        .map(|(_, v)| *v)
        .collect();
    crate::analysis::steady::stats(&sel).mean
}

/// The JSON summary of one log's analysis.
pub fn summary<'a>(
    m: &'a Machine,
    (log, synthetic): (String, bool),
    (model, minor_masses): (ModelKind, bool),
    s: &Samples,
    a: &'a Analysis,
    (st, wst): (&'a Settings, &'a WeighSettings),
    synthetic_truth: Option<TruthCheck>,
) -> Summary<'a> {
    let src = log;
    let gw = m.gravity_vector().norm();
    let t0 = s.time[0];
    let t1 = *s.time.last().unwrap_or(&t0);
    Summary {
        synthetic,
        log: src,
        model,
        minor_masses,
        machine: &m.name,
        samples: s.time.len(),
        duration_s: t1 - t0,
        blank_samples: a.series.blank,
        failed_samples: a.series.failed,
        near_singular_samples: a.series.near_singular,
        first_failure: a
            .series
            .first_failure
            .as_ref()
            .map(|(i, w)| format!("sample {}: {w}", i + 1)),
        settings: st,
        weigh_settings: wst,
        ill_conditioned_samples: a.weigh.ill_conditioned,
        contact_samples: a.weigh.contact.iter().filter(|c| **c).count(),
        steady_windows: a.windows.len(),
        carry_windows: a.carry_windows,
        fx_baseline_n: a.fx_baseline_n,
        peaks: Peaks {
            count: a.contacts.len(),
            times_s: a.contacts.iter().map(|c| c.peak_s).collect(),
            fx_n: a.contacts.iter().map(|c| c.peak_fx_n).collect(),
            contacts: &a.contacts,
        },
        cycle_count: a.cycles.len(),
        cycles: a
            .cycles
            .iter()
            .map(|c| CycleOut {
                cycle: c,
                payload_u_kg: c.uncertainty.total_kg,
                payload_kn: c.payload_kg * gw / 1000.0,
                fx_at_p_n: c.fx_n,
                fz_at_p_n: c.fz_n,
            })
            .collect(),
        rejected_cycles: &a.rejected,
        fx_start_n: mean_over(&s.time, &a.series.fx_n, t0, true),
        fx_end_n: mean_over(&s.time, &a.series.fx_n, t1, false),
        synthetic_truth,
    }
}

/// The summary for a person: through the one number formatter ([`crate::format`]),
/// forces in kN, payloads in kg to the digits their uncertainty supports.
pub fn text(s: &Summary, model_name: &str) -> String {
    use crate::format::{Digits, Unit, quantity, with_uncertainty};
    let kn = |v: f64| quantity(v, Unit::KN, Digits::Decimals(2));
    let sec = |v: f64| quantity(v, Unit::S, Digits::Decimals(2));
    let m = |v: f64| quantity(v, Unit::M, Digits::Decimals(3));
    let kg = |v: f64| quantity(v, Unit::Kg, Digits::Decimals(0));
    let mut t = format!(
        "log: {}{}\n",
        s.log,
        if s.synthetic { " (SYNTHETIC data)" } else { "" }
    );
    t += &format!(
        "model: {model_name} ({} minor masses) on {}\n",
        if s.minor_masses { "with" } else { "without" },
        s.machine
    );
    t += &format!(
        "samples: {} over {} ({} blank, {} without an estimate, {} near the singular curve |obs| < {}); {} steady windows, {} carry windows\n",
        s.samples,
        sec(s.duration_s),
        s.blank_samples,
        s.failed_samples,
        s.near_singular_samples,
        s.settings.min_obs,
        s.steady_windows,
        s.carry_windows
    );
    t += &format!(
        "Fx at P over the first second {}, over the last second {}\n",
        kn(s.fx_start_n),
        kn(s.fx_end_n)
    );
    let baseline = match s.fx_baseline_n {
        Some(v) => kn(v),
        None => "absent (no steady window out of contact; peaks measured from 0 kN)".into(),
    };
    t += &format!(
        "\nFx at P out of contact (median steady-window mean) {baseline}\nhorizontal-force peaks (Fx more than {} below it, where a contact is flagged): {}\n",
        kn(s.settings.contact_fx_n),
        s.peaks.count
    );
    for (k, c) in s.peaks.contacts.iter().enumerate() {
        t += &format!(
            "  {:>2}  peak Fx {:>10} at {:>9} (contact {} to {}, smallest |obs| {})\n",
            k + 1,
            kn(c.peak_fx_n),
            sec(c.peak_s),
            sec(c.start_s),
            sec(c.end_s),
            crate::format::sig(c.min_abs_obs, 3)
        );
    }
    t += &format!(
        "\ncycles: {} weighed (payload: CoG-independent, +- one standard uncertainty, k = 1), {} rejected\n",
        s.cycles.len(),
        s.rejected_cycles.len()
    );
    for (k, c) in s.cycles.iter().enumerate() {
        let cy = c.cycle;
        let b = &cy.payload_budget;
        t += &format!(
            "  {:>2}  payload {} ({}), load dx {}, window {} to {} ({} samples) at L1ex {}, L2ex {}; dump {}\n",
            k + 1,
            with_uncertainty(cy.payload_kg, c.payload_u_kg, Unit::Kg),
            quantity(c.payload_kn * 1e3, Unit::KN, Digits::Decimals(2)),
            cy.load_dx_m
                .map(|d| format!("{}{}", if d >= 0.0 { "+" } else { "" }, m(d)))
                .unwrap_or_else(|| "-".into()),
            sec(cy.start_s),
            sec(cy.end_s),
            cy.samples,
            quantity(cy.l1ex_m, Unit::M, Digits::Decimals(4)),
            quantity(cy.l2ex_m, Unit::M, Digits::Decimals(4)),
            cy.dump_s
                .map(|d| format!("at {}", sec(d)))
                .unwrap_or_else(|| "not seen".into())
        );
        t += &format!(
            "      budget: noise {}, pressure accuracy {}, angle calibration {}, holding friction {}, load CoG {} (solved for)\n",
            kg(b.noise_kg),
            kg(b.pressure_accuracy_kg),
            b.angle_calibration_kg
                .map(kg)
                .unwrap_or_else(|| "not given".into()),
            kg(b.holding_friction_kg),
            kg(b.load_cog_kg)
        );
        t += &format!(
            "      at P: Fx {}, Fz {} (that payload {}{} off); obs {}\n",
            kn(c.fx_at_p_n),
            kn(c.fz_at_p_n),
            if cy.at_p_error_kg >= 0.0 { "+" } else { "" },
            kg(cy.at_p_error_kg),
            crate::format::sig(cy.obs, 3)
        );
    }
    for c in s.rejected_cycles {
        t += &format!(
            "  rejected: loaded {} to {}, dump {}: {}\n",
            sec(c.loaded_start_s),
            sec(c.loaded_end_s),
            c.dump_s
                .map(|d| format!("at {}", sec(d)))
                .unwrap_or_else(|| "not seen".into()),
            c.rejected.map(|r| r.name()).unwrap_or("")
        );
    }
    t
}

/// A CSV cell: the value's full text, blank where it is not finite.
fn f(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

/// payload.csv: every sample's extensions, pressures (bar), cylinder forces, force at
/// P, the payload and its u, the load's offset and the contact flag.
///
/// Writes payload.csv to `out`: the header, then the rows in blocks of 16 384
/// formatted in parallel (rayon), a few blocks at a time into buffers that are
/// reused, written in order: the text of one sequential pass, in bounded memory (a
/// long log has tens of millions of values, and their digits were the command's
/// largest single cost after the model).
pub fn write_per_sample_csv(
    out: &mut dyn std::io::Write,
    s: &Samples,
    e: &Series,
    w: &WeighSeries,
) -> std::io::Result<()> {
    use rayon::prelude::*;
    const HEADER: &str = "time [s],l1ex [m],l2ex [m],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar],lift force total [N],tilt force [N],Fx at P [N],Fz at P [N],payload at P [kg],obs,payload [kg],payload u [kg],load dx [m],contact\n";
    const BLOCK: usize = 16_384;
    out.write_all(HEADER.as_bytes())?;
    let n = s.time.len();
    let blocks = n.div_ceil(BLOCK);
    let mut bufs = vec![String::new(); (2 * rayon::current_num_threads()).clamp(1, blocks.max(1))];
    for first in (0..blocks).step_by(bufs.len()) {
        let batch = (blocks - first).min(bufs.len());
        bufs[..batch].par_iter_mut().enumerate().for_each(|(j, t)| {
            let b = first + j;
            t.clear();
            csv_rows(t, s, e, w, b * BLOCK..((b + 1) * BLOCK).min(n));
        });
        for t in &bufs[..batch] {
            out.write_all(t.as_bytes())?;
        }
    }
    Ok(())
}

/// The payload.csv rows of samples `rows`.
fn csv_rows(
    t: &mut String,
    s: &Samples,
    e: &Series,
    w: &WeighSeries,
    rows: std::ops::Range<usize>,
) {
    t.reserve(240 * rows.len());
    for i in rows {
        let row = [
            s.time[i],
            s.l1ex[i],
            s.l2ex[i],
            s.p[0][i] / 1e5,
            s.p[1][i] / 1e5,
            s.p[2][i] / 1e5,
            s.p[3][i] / 1e5,
            e.lift_n[i],
            e.tilt_n[i],
            e.fx_n[i],
            e.fz_n[i],
            e.payload_kg[i],
            e.obs[i],
            w.mass_kg[i],
            w.u_kg[i],
            w.dx_m[i],
            if w.contact[i] { 1.0 } else { 0.0 },
        ];
        // Written in place (no String per value, no `fmt`): the same text as `f` joined by ','.
        for (k, v) in row.iter().enumerate() {
            if k > 0 {
                t.push(',');
            }
            if v.is_finite() {
                crate::shortest::push(t, *v);
            }
        }
        t.push('\n');
    }
}

/// cycles.csv: one row per loading cycle weighed, with its budget.
pub fn cycles_csv(cs: &[Cycle]) -> String {
    let mut t = String::from(
        "cycle,dig start [s],dig end [s],window start [s],window end [s],samples,l1ex [m],l2ex [m],Fx at P [N],Fz at P [N],payload [kg],payload u [kg],noise u [kg],pressure accuracy u [kg],angle calibration u [kg],holding friction u [kg],load dx [m],samples spread [kg],dump [s],obs\n",
    );
    for (k, c) in cs.iter().enumerate() {
        let o = |v: Option<f64>| v.map(f).unwrap_or_default();
        let u = &c.uncertainty;
        t += &[
            format!("{}", k + 1),
            o(c.dig_start_s),
            o(c.dig_end_s),
            f(c.start_s),
            f(c.end_s),
            format!("{}", c.samples),
            f(c.l1ex_m),
            f(c.l2ex_m),
            f(c.fx_n),
            f(c.fz_n),
            f(c.payload_kg),
            f(u.total_kg),
            f(u.pressure_noise_kg),
            o(u.calibration_pressure_kg),
            o(u.calibration_pose_kg),
            f(u.holding_friction_kg),
            o(c.load_dx_m),
            f(c.payload_spread_kg),
            o(c.dump_s),
            f(c.obs),
        ]
        .join(",");
        t += "\n";
    }
    t
}

/// One log weighed, with its summaries as `payload` writes and prints them.
pub struct Weighed {
    pub analysis: Analysis,
    /// payload.json's text.
    pub json: String,
    /// The JSON summary as a value (one of `{"logs": [...]}`).
    pub value: serde_json::Value,
    /// The summary for a person.
    pub text: String,
}

/// Weighs the samples `s` of log `log` (`src` as written, `synthetic` from its
/// metadata): the analysis ([`analyse_with`](crate::analysis::weighing::analyse_with),
/// its errors naming the log), the blank-sample warnings printed, the cycles checked
/// against the truth beside a SYNTHETIC log, the summaries.
pub fn weigh_log(
    m: &Machine,
    (kind, opts): (ModelKind, Options),
    s: &Samples,
    (st, wst): (&Settings, &WeighSettings),
    (log, src, synthetic): (&std::path::Path, String, bool),
) -> anyhow::Result<Weighed> {
    let a =
        crate::analysis::weighing::analyse_with(m, kind, opts, s, st, wst, st.min_cycle_payload_kg)
            .map_err(|e| match e.to_string().starts_with(&src) {
                true => e,
                false => anyhow::anyhow!("{src}: {e}"),
            })?;
    for w in blank_warnings(&src, s, &a, st) {
        crate::console::warn(w);
    }
    let truth =
        cycle_truth::beside(log).map(|(f, t)| cycle_truth::check(&f, &t, &a.cycles, &a.rejected));
    let sum = summary(
        m,
        (src, synthetic),
        (kind, opts.minor_masses),
        s,
        &a,
        (st, wst),
        truth,
    );
    let json = crate::output::to_json(&sum);
    let text = text(&sum, kind.name());
    let value = serde_json::to_value(&sum)?;
    drop(sum);
    Ok(Weighed {
        analysis: a,
        json,
        value,
        text,
    })
}

/// The warnings on samples without an estimate and samples near the singular curve.
pub fn blank_warnings(src: &str, s: &Samples, a: &Analysis, st: &Settings) -> Vec<String> {
    let mut out = Vec::new();
    if let Some((i, why)) = &a.series.first_failure {
        out.push(format!(
            "{src}: {} samples without an estimate, first at sample {} (t = {:.3} s): {why}",
            a.series.failed,
            i + 1,
            s.time[*i]
        ));
    }
    if let Some(i) = a.series.first_near_singular {
        out.push(format!(
            "{src}: {} samples left blank near the singular curve (|obs| < {}: P near the line O-H, where a force along O-H loads only pin O and the estimate is singular), first at sample {} (t = {:.3} s)",
            a.series.near_singular,
            st.min_obs,
            i + 1,
            s.time[i]
        ));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn per_sample_csv(s: &Samples, e: &Series, w: &WeighSeries) -> String {
        let mut out = Vec::new();
        write_per_sample_csv(&mut out, s, e, w).unwrap();
        String::from_utf8(out).unwrap()
    }

    /// 200 000 samples are 13 blocks of rows formatted in parallel, a few at a time
    /// into reused buffers (several rounds on any core count up to 6): the text is
    /// the header then every row in sample order, each as the sequential writer
    /// makes it (blank where a value is not finite, `1`/`0` for the contact flag).
    #[test]
    fn parallel_blocks_join_into_the_sequential_text() {
        let n = 200_000;
        let col = |k: usize| -> Vec<f64> {
            (0..n)
                .map(|i| {
                    if (i + k).is_multiple_of(977) {
                        f64::NAN
                    } else {
                        (i as f64) * 0.02 + k as f64 * 1.25e-3
                    }
                })
                .collect()
        };
        let s = Samples {
            time: col(0),
            l1ex: col(1),
            l2ex: col(2),
            p: [col(3), col(4), col(5), col(6)],
            ..Default::default()
        };
        let e = Series {
            lift_n: col(7),
            tilt_n: col(8),
            fx_n: col(9),
            fz_n: col(10),
            payload_kg: col(11),
            obs: col(12),
            ..Default::default()
        };
        let w = WeighSeries {
            mass_kg: col(13),
            u_kg: col(14),
            dx_m: col(15),
            contact: (0..n).map(|i| i.is_multiple_of(3)).collect(),
            ..Default::default()
        };
        let text = per_sample_csv(&s, &e, &w);
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines.len(), n + 1);
        assert!(lines[0].starts_with("time [s],l1ex [m],"));
        assert_eq!(
            &lines[1..],
            {
                let mut t = String::new();
                csv_rows(&mut t, &s, &e, &w, 0..n);
                t
            }
            .lines()
            .collect::<Vec<_>>()
        );
        // Row 20 000 (second block) by hand: time 400 s, l1ex 400.00125 m, p / 1e5.
        let row: Vec<&str> = lines[20_001].split(',').collect();
        assert_eq!(row.len(), 17);
        assert_eq!((row[0], row[1], row[16]), ("400", "400.00125", "0"));
        assert_eq!(
            row[3].parse::<f64>().unwrap(),
            (400.0 + 3.0 * 1.25e-3) / 1e5
        );
        // Sample 977 * 20 = 19 540 has time NaN: a blank first field.
        assert!(lines[19_541].starts_with(",390.8"));
    }
}
