//! The outputs of a chassis analysis ([`super::ChassisLoads`]) of one log: the JSON
//! summary (its struct), the summary for a person (text), the per-sample CSV and the
//! exceedance spectra CSV. `loadercal chassis` writes them; nothing here reads or
//! writes a file.

use serde::Serialize;

use crate::analysis::chassis::{self as ch, ContactPoint, PinSeries, Summary};
use crate::analysis::payload::{Samples, Settings};
use crate::format::decimals;
use crate::machine::Machine;
use crate::model::{ModelKind, PIN_NAMES};

/// The JSON summary.
#[derive(Debug, Serialize)]
pub struct Out<'a> {
    log: String,
    synthetic: bool,
    model: ModelKind,
    minor_masses: bool,
    machine: &'a str,
    /// The front and rear axles' centres and the wheel radius (m), when the machine
    /// file gives them.
    front_axle_m: Option<[f64; 2]>,
    rear_axle_m: Option<[f64; 2]>,
    wheel_radius_m: Option<f64>,
    contact_point: ContactPoint,
    samples: usize,
    duration_s: f64,
    /// Bodies' inertial loads included (a dynamics file given), else quasi-static.
    dynamics: bool,
    settings: &'a Settings,
    /// Per pin and the front frame: the peak, when, at which pose and load state.
    peaks: Vec<ch::PeakRow>,
    #[serde(flatten)]
    summary: &'a Summary,
}

/// What the run was, beside the analysis: the log's name, whether it is SYNTHETIC,
/// the model and minor masses, the contact point and whether a dynamics file was given.
#[derive(Debug, Clone)]
pub struct RunInfo {
    pub log: String,
    pub synthetic: bool,
    pub model: ModelKind,
    pub minor_masses: bool,
    pub contact_point: ContactPoint,
    pub dynamics: bool,
}

impl<'a> Out<'a> {
    /// The summary of one run: the machine's axles, the samples' count and span, the
    /// settings used and the analysis' summary with its peak rows.
    pub fn new(
        m: &'a Machine,
        run: RunInfo,
        s: &Samples,
        st: &'a Settings,
        summary: &'a Summary,
    ) -> Out<'a> {
        Out {
            log: run.log,
            synthetic: run.synthetic,
            model: run.model,
            minor_masses: run.minor_masses,
            machine: &m.name,
            front_axle_m: m.front_axle.map(|v| [v.x, v.y]),
            rear_axle_m: m.rear_axle.map(|v| [v.x, v.y]),
            wheel_radius_m: m.wheel_radius,
            contact_point: run.contact_point,
            samples: s.time.len(),
            duration_s: s.time[s.time.len() - 1] - s.time[0],
            dynamics: run.dynamics,
            settings: st,
            peaks: ch::peak_rows(summary),
            summary,
        }
    }
}

fn f(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        String::new()
    }
}

/// The default output folder: `reports/chassis/<log file stem>/`.
pub fn default_out(log: &std::path::Path) -> std::path::PathBuf {
    std::path::PathBuf::from("reports/chassis").join(log.file_stem().unwrap_or_default())
}

/// The four files of a run, (name, text): chassis.csv (per sample), spectra.csv,
/// chassis.json and chassis.txt.
pub fn files(o: &Out, pins: &PinSeries, summary: &Summary) -> [(&'static str, String); 4] {
    [
        ("chassis.csv", per_sample_csv(pins)),
        ("spectra.csv", spectra_csv(summary)),
        ("chassis.json", crate::output::to_json(o)),
        ("chassis.txt", text(o)),
    ]
}

/// One row per sample: time, every pin (x, z), the front frame, state.
pub fn per_sample_csv(p: &PinSeries) -> String {
    let mut t = String::from("time [s]");
    for n in PIN_NAMES {
        t += &format!(",{n}_x [N],{n}_z [N]");
    }
    t += ",front_frame_fx [N],front_frame_fz [N],front_frame_my [N m]";
    if p.axle_my.is_some() {
        t += ",front_axle_my [N m]";
    }
    if p.axle_dn.is_some() {
        t += ",front_axle_dn [N],rear_axle_dn [N]";
    }
    t += ",external_load,external_fx [N],external_fz [N],state,blank_reason\n";
    for i in 0..p.len() {
        let mut row = vec![format!("{}", p.time[i])];
        for (_, v) in p.reactions[i].named() {
            row.push(f(v.x, 1));
            row.push(f(v.y, 1));
        }
        row.push(f(p.front_force[i].x, 1));
        row.push(f(p.front_force[i].y, 1));
        row.push(f(p.front_my[i], 1));
        if let Some(v) = &p.axle_my {
            row.push(f(v[i], 1));
        }
        if let Some([df, dr]) = &p.axle_dn {
            row.push(f(df[i], 1));
            row.push(f(dr[i], 1));
        }
        row.push(p.load[i].map(|l| l.name()).unwrap_or_default().to_string());
        row.push(f(p.external[i].x, 1));
        row.push(f(p.external[i].y, 1));
        row.push(p.state[i].name().to_string());
        row.push(
            p.blank_reason[i]
                .map(|b| b.name())
                .unwrap_or_default()
                .to_string(),
        );
        t += &row.join(",");
        t += "\n";
    }
    t
}

/// The cumulative exceedance spectra: signal, range, cycles at or above it.
pub fn spectra_csv(s: &Summary) -> String {
    let mut t = String::from("signal,range [N],cycles exceeding\n");
    for fa in &s.fatigue {
        for (r, c) in &fa.spectrum {
            t += &format!("{},{},{}\n", fa.signal, f(*r, 1), c);
        }
    }
    t
}

/// The summary for a person: the run, the load states, the pins' peaks and percentiles,
/// the front-frame moment, the rainflow counts, the axles and the still windows.
pub fn text(o: &Out) -> String {
    let s = o.summary;
    let st = &s.states;
    let mut t = format!(
        "log: {}{}\nmodel: {} ({} minor masses) on {}; {}\n",
        o.log,
        if o.synthetic { " (SYNTHETIC data)" } else { "" },
        o.model.name(),
        if o.minor_masses { "with" } else { "without" },
        o.machine,
        if o.dynamics {
            "with the bodies' inertial loads (d'Alembert, the dynamics file's inertias and friction)"
        } else {
            "quasi-static (the bodies' inertia not included)"
        }
    );
    t += &format!(
        "samples: {} over {:.2} s: carry {}, contact {}, rest {}, moving {}, blank {} (missing value {}, unreachable {}, near singular {})\n",
        o.samples,
        o.duration_s,
        st.carry,
        st.contact,
        st.rest,
        st.moving,
        st.blank,
        st.blank_missing_value,
        st.blank_unreachable,
        st.blank_near_singular
    );
    t += &format!(
        "external load: the (Fx, Fz) estimate at the cutting edge on {} samples and at P on {} (contact), the weighed vertical load at P + dx on {} (out of contact); implement mass {:.1} kg\n\n",
        s.external_fx_fz_at_edge,
        s.external_fx_fz_at_p,
        s.external_weighed_at_p_dx,
        s.implement_mass_kg
    );
    t += "pin           peak [kN]   at [s]   state    L1ex [m] L2ex [m]  dir [deg]  p50 [kN]  p95 [kN]  p99 [kN]  mean dir [deg] (p05..p95 rel)\n";
    for p in s.pins.iter().chain(&s.front_frame) {
        let Some(k) = &p.peak else {
            t += &format!("{:<12} no sample\n", p.pin);
            continue;
        };
        t += &format!(
            "{:<12} {:>10.2} {:>8.2}   {:<8} {:>8.4} {:>8.4} {:>10.1} {:>9.2} {:>9.2} {:>9.2}  {:>8.1} ({:+.1}..{:+.1})\n",
            p.pin,
            k.magnitude_n / 1e3,
            k.at.time_s,
            k.at.state.name(),
            k.at.l1ex_m,
            k.at.l2ex_m,
            k.at.direction_deg,
            p.magnitude.p50_n / 1e3,
            p.magnitude.p95_n / 1e3,
            p.magnitude.p99_n / 1e3,
            p.mean_direction_deg,
            p.direction_p05_rel_deg,
            p.direction_p95_rel_deg
        );
    }
    t += &format!(
        "\nfront-frame moment about O: peak {:.2} kN m at {:.2} s",
        s.front_my_peak_nm / 1e3,
        s.front_my_peak_s
    );
    match s.axle_my_peak_nm {
        Some(v) => t += &format!("; about the front axle: peak {:.2} kN m\n", v / 1e3),
        None => t += "; about the front axle: not given (machine file chassis.front_axle)\n",
    }
    t += &format!(
        "\nrainflow (ASTM E1049-85), damage-equivalent ranges over {} reference cycles:\nsignal            cycles  max range [kN]  DEL m=3 [kN]  m=5 [kN]  m=10 [kN]\n",
        s.reference_cycles
    );
    for fa in &s.fatigue {
        t += &format!(
            "{:<16} {:>8.1} {:>15.2} {:>13.2} {:>9.2} {:>10.2}\n",
            fa.signal,
            fa.cycles,
            fa.max_range_n / 1e3,
            fa.del_m3_n / 1e3,
            fa.del_m5_n / 1e3,
            fa.del_m10_n / 1e3
        );
    }
    t + &balances_text(s)
}

/// The axle load changes and the still windows' balances.
fn balances_text(s: &Summary) -> String {
    let mut t = String::new();
    if !s.axles.is_empty() {
        t += "\naxle load change from the implement [kN] (+ = more ground load; docs/model.md §20)\naxle    min (at [s], state)           max (at [s], state)            p05     p50     p95\n";
        for a in &s.axles {
            t += &format!(
                "{:<6} {:>8.2} ({:>7.2}, {:<8}) {:>8.2} ({:>7.2}, {:<8}) {:>7.2} {:>7.2} {:>7.2}\n",
                a.axle,
                a.min_n / 1e3,
                a.min_s,
                a.min_state.name(),
                a.max_n / 1e3,
                a.max_s,
                a.max_state.name(),
                a.p05_n / 1e3,
                a.p50_n / 1e3,
                a.p95_n / 1e3
            );
        }
    }
    for (title, list) in [
        ("carry windows the loading-cycle finder weighed", &s.carry),
        (
            "other still windows off the ground (held, not weighed)",
            &s.held,
        ),
    ] {
        if list.is_empty() {
            continue;
        }
        t += &format!(
            "\n{title}: mean O + A + C and the mass it carries\n  cycle  start [s]  end [s]  sum_x [N]   sum_z [N]  carried [kg]  payload [kg]  weighed [kg]\n"
        );
        for c in list {
            t += &format!(
                "  {:>5} {:>9.2} {:>8.2} {:>10} {:>11} {:>13} {:>13} {:>13}\n",
                c.cycle.map(|k| k.to_string()).unwrap_or_default(),
                c.start_s,
                c.end_s,
                // One decimal, a value that rounds to zero without a sign (a mean
                // force of round-off size printed -0.0 or 0.0 by its last bit).
                decimals(c.sum_x_n, 1),
                decimals(c.sum_z_n, 1),
                decimals(c.carried_kg, 1),
                decimals(c.payload_kg, 1),
                c.weighed_payload_kg
                    .map(|v| decimals(v, 1))
                    .unwrap_or_default()
            );
        }
    }
    t
}
