//! `loadercal chassis LOG`: every hinge reaction per sample, the implement's
//! resultant on the front frame, load states, and the summaries (peaks, percentiles,
//! directions, rainflow counts, spectra, damage-equivalent loads). Writes
//! chassis.csv, spectra.csv, chassis.json, chassis.txt and the figures to `--out`.

use std::path::PathBuf;

use serde::Serialize;

use crate::analysis::chassis::{self as ch, ChassisLoads, ContactPoint, PinSeries, Summary};
use crate::analysis::payload::{Defaults, Settings};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::model::{ModelKind, PIN_NAMES};
use crate::output::{Format, print_stdout, to_json, write_atomic};

/// Chassis pin loads over a log: every hinge reaction, the front-frame load, spectra.
///
/// The log is read through its channel map and calibration (as every command does).
/// Per sample, from the pressures (lift: one cylinder's, times the count) and the
/// pose: the external load on the bucket, then every hinge reaction O..H in the
/// chassis frame (x forward, z up), in N: the force the body on the chassis side of
/// the pin applies to the body on the bucket side (O chassis -> boom, A chassis ->
/// lift cylinders, C chassis -> tilt cylinder). The front frame's load from the
/// implement is -(O + A + C) (front_frame_fz < 0 for a hanging implement) with its
/// moment about O in N m (counter-clockwise in the side view positive: the sense that
/// lifts the front), about the front axle when the machine file gives
/// chassis.front_axle = [x, z], and the front and rear axle load changes (N, + = more
/// ground load) when it also gives chassis.rear_axle = [x, z] (optional
/// chassis.wheel_radius; docs/model.md §20).
///
/// Load states come from the weighing (docs/model.md §17), never from Fx at P:
/// contact (the weighing's per-sample contact flags: the load point off the bucket
/// floor, a negative mass, or no fixed load point over a rotation), carry (the carry
/// windows the loading-cycle finder weighs, as `payload` lists them), rest (another
/// steady window), moving, blank (with the reason). External load per sample
/// (column external_load): in contact the (Fx, Fz) estimate at --contact-point (the
/// cutting edge by default, or P); out of contact the CoG-independent weighing, a
/// vertical load m g at P + dx. Quasi-static unless --dynamics FILE adds the bodies'
/// inertial loads.
/// Rainflow counts (ASTM E1049-85) of O, A, C (magnitude, x, z) and of the
/// front-frame force, with damage-equivalent ranges for S-N slopes 3, 5 and 10 over
/// --reference-cycles. Every weighed carry window's mean O + A + C is listed with
/// the mass it carries (implement + payload), beside the weighed payload.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The log (.xlsx, .csv, .lvm, .tdms, ...).
    pub log: PathBuf,
    #[command(flatten)]
    pub input: crate::cli::LogArgs,
    #[command(flatten)]
    pub model: crate::cli::ModelChoice,
    /// Where a contact force acts: `edge` (the bucket's cutting edge, where a pile
    /// pushes) or `p` (the bucket CoG P, the thesis' estimate).
    #[arg(long, value_enum, default_value_t = ContactPoint::Edge)]
    pub contact_point: ContactPoint,
    /// Still windows with a mean L1ex below this (m) are no carry (the bucket may rest
    /// on the ground). Default: 0.05 (src/analysis/defaults.toml).
    #[arg(long, value_name = "M")]
    pub min_l1ex: Option<f64>,
    /// Contact samples with |obs| below this are blank (the contact point near the
    /// line O-H: the estimate is singular). Default: 0.05.
    #[arg(long, value_name = "OBS")]
    pub min_obs: Option<f64>,
    /// Reference cycles N_ref of the damage-equivalent loads,
    /// DEL = (sum n_i S_i^m / N_ref)^(1/m). Default: one per second of log (the 1 Hz
    /// equivalent).
    #[arg(long, value_name = "N")]
    pub reference_cycles: Option<f64>,
    /// A dynamics file from `fit-dynamics`: the bodies' inertial loads (d'Alembert,
    /// with its inertias, friction and Savitzky-Golay half window) are included in the
    /// pin reactions, and the external load is estimated from the cylinder forces less
    /// friction and inertia (docs/model.md §18, §19). Default: quasi-static.
    #[arg(long, value_name = "FILE")]
    pub dynamics: Option<PathBuf>,
    /// Output folder. Default: reports/chassis/<log file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: a readable summary, or the JSON summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// The JSON summary.
#[derive(Debug, Serialize)]
struct Out<'a> {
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

/// The payload settings with the flags applied.
fn settings(args: &Args) -> anyhow::Result<Settings> {
    let mut st = Defaults::bundled().payload;
    if let Some(l) = args.min_l1ex {
        if !l.is_finite() {
            anyhow::bail!("--min-l1ex {l}: expected an extension in m");
        }
        st.min_l1ex_m = l;
    }
    if let Some(o) = args.min_obs {
        if !(0.0..1.0).contains(&o) {
            anyhow::bail!("--min-obs {o}: expected a conditioning figure in [0, 1)");
        }
        st.min_obs = o;
    }
    if let Some(n) = args.reference_cycles
        && !(n.is_finite() && n > 0.0)
    {
        anyhow::bail!("--reference-cycles {n}: expected a positive number of cycles");
    }
    Ok(st)
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Summary>> {
    let m = load_machine(g)?;
    let st = settings(args)?;
    let opts = args.model.masses.options();
    let (s, frame) = args.input.samples(&args.log, &m, g)?;
    let su = ch::Setup {
        kind: args.model.model,
        opts,
        contact_point: args.contact_point,
        min_obs: st.min_obs,
        dynamics: match &args.dynamics {
            Some(p) => Some(ch::inertia::Dynamics::of_file(
                &crate::calibrate::dynamics_file::DynamicsFile::load(p)?,
            )),
            None => None,
        },
    };
    let loads = ch::analyse(&m, &su, &s, &st, args.reference_cycles)?;
    let src = args.log.display().to_string();
    let synthetic = frame.synthetic.is_synthetic();
    let out = Out {
        log: src.clone(),
        synthetic,
        model: args.model.model,
        minor_masses: args.model.masses.on(),
        machine: &m.name,
        front_axle_m: m.front_axle.map(|v| [v.x, v.y]),
        rear_axle_m: m.rear_axle.map(|v| [v.x, v.y]),
        wheel_radius_m: m.wheel_radius,
        contact_point: args.contact_point,
        samples: s.time.len(),
        duration_s: s.time[s.time.len() - 1] - s.time[0],
        dynamics: args.dynamics.is_some(),
        settings: &st,
        peaks: ch::peak_rows(&loads.summary),
        summary: &loads.summary,
    };
    let dir = match &args.out {
        Some(d) => d.clone(),
        None => PathBuf::from("reports/chassis").join(args.log.file_stem().unwrap_or_default()),
    };
    let js = to_json(&out);
    let txt = text(&out);
    write_atomic(
        &dir.join("chassis.csv"),
        per_sample_csv(&loads.pins).as_bytes(),
    )?;
    write_atomic(
        &dir.join("spectra.csv"),
        spectra_csv(&loads.summary).as_bytes(),
    )?;
    write_atomic(&dir.join("chassis.json"), js.as_bytes())?;
    write_atomic(&dir.join("chassis.txt"), txt.as_bytes())?;
    let name = args
        .log
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let title = format!("{name}{}", if synthetic { ", SYNTHETIC" } else { "" });
    let figures = figures(&loads, &title, &dir)?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/chassis.{{csv,json,txt}}, spectra.csv and {} figures (PNG + SVG)",
            dir.display(),
            figures
        );
    }
    match args.format {
        Format::Json => print_stdout(&js)?,
        Format::Text => print_stdout(&txt)?,
    }
    Ok(Finished::ok(loads.summary))
}

/// Renders every chassis figure into `dir`; returns how many.
fn figures(loads: &ChassisLoads, title: &str, dir: &std::path::Path) -> anyhow::Result<usize> {
    use crate::plot::{chassis as pc, render};
    render(
        &pc::pins_over_time(&loads.pins, title),
        &dir.join("chassis-pins"),
    )?;
    render(
        &pc::front_frame(&loads.pins, title),
        &dir.join("chassis-front-frame"),
    )?;
    let mut n = 2;
    for &k in &ch::CHASSIS_PINS {
        let stem = format!("chassis-polar-{}", PIN_NAMES[k]);
        render(&pc::polar(&loads.pins, k, title), &dir.join(stem))?;
        n += 1;
    }
    render(
        &pc::spectra(&loads.summary, title),
        &dir.join("chassis-spectra"),
    )?;
    Ok(n + 1)
}

fn f(v: f64, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        String::new()
    }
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
fn spectra_csv(s: &Summary) -> String {
    let mut t = String::from("signal,range [N],cycles exceeding\n");
    for fa in &s.fatigue {
        for (r, c) in &fa.spectrum {
            t += &format!("{},{},{}\n", fa.signal, f(*r, 1), c);
        }
    }
    t
}

fn text(o: &Out) -> String {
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
                "  {:>5} {:>9.2} {:>8.2} {:>10.1} {:>11.1} {:>13.1} {:>13.1} {:>13}\n",
                c.cycle.map(|k| k.to_string()).unwrap_or_default(),
                c.start_s,
                c.end_s,
                c.sum_x_n,
                c.sum_z_n,
                c.carried_kg,
                c.payload_kg,
                c.weighed_payload_kg
                    .map(|v| format!("{v:.1}"))
                    .unwrap_or_default()
            );
        }
    }
    t
}
