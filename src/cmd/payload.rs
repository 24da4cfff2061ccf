//! `loadercal payload LOG`: the external force and payload at every sample of a log,
//! the loading cycles with a payload and an uncertainty each, and the horizontal-force
//! peaks (pile contacts, or the pushes of a push test). Writes a per-sample CSV, a
//! cycles CSV, a JSON summary and a figure over time to `--out`.

use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::carry::LoadingCycle;
use crate::analysis::cycle_truth::{self, TruthCheck};
use crate::analysis::loading::{WeighSeries, WeighSettings};
use crate::analysis::payload::{Contact, Cycle, Defaults, Samples, Series, Settings};
use crate::analysis::weighing::{Analysis, analyse_with};
use crate::cli::Global;
use crate::cmd::{load_machine, logs};
use crate::console::Finished;
use crate::machine::Machine;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::synth::cycles::LoadingTruth;

/// Per-sample payload of a log, every loading cycle weighed, horizontal-force peaks.
///
/// The log is read through its channel map and calibration (as every command does).
/// Per sample: the lift force (all lift cylinders; the pressures are those of one) and
/// the tilt force from the pressures; then the payload m (kg) and the load's horizontal
/// offset dx from the bucket CoG P (m, forward +) with the load a vertical force at
/// an unknown point of the bucket (docs/model.md §17: two forces, two unknowns, no
/// assumption on where the load sits), and beside it the external force (Fx, Fz) at P
/// (N; Fx < 0 when the bucket pushes on a pile or a rig) for contacts and push tests.
///
/// A contact is flagged where the load point leaves the bucket's floor span by more
/// than 3 standard uncertainties (or m < -3 u), or where, over 2 deg of bucket
/// rotation, one fixed load point misfits the samples (chi-square 99 %); never on Fx at
/// P alone. A loading cycle is a loaded stretch that ends in a dump (m falls to the
/// empty level, the median of the unloaded samples, while the bucket rotates
/// forward); each of its quasi-static windows off the ground (the extensions still or
/// creeping under 5 mm/s, `carry_rate_m_per_s`) is a carry, weighed as the window's
/// mean m with a standard uncertainty (k = 1) and its budget: noise over the window,
/// pressure-sensor accuracy (the pressure spec's `accuracy`), the angle calibration,
/// the friction band (+-F_c at rest, `holding_friction_bar` in
/// src/analysis/defaults.toml; `moving_friction_bar` on the window's moving
/// samples). A cycle without a weighed carry is listed with
/// one reason: too_short (still, but under 2 s), never_still, in_contact,
/// near_stroke_end (a cylinder within 5 mm of a stroke end), ill_conditioned
/// (u above --max-u-kg).
///
/// JSON keys per cycle: payload_kg, payload_u_kg (k = 1), payload_budget (terms in kg),
/// load_dx_m (null when m < 3 u), fx_at_p_n, fz_at_p_n, at_p_error_kg (what the
/// at-P estimate would be off by), dump_s. Writes payload.csv, cycles.csv,
/// payload.json and the figure over time payload-over-time.{png,svg} to --out.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The logs (.xlsx, .csv, .lvm, .tdms, ...); a `*` or `?` in a file name is
    /// expanded (sorted). With several, each log gets its own folder and the JSON is
    /// `{"logs": [...]}`, one summary per log.
    #[arg(value_name = "LOG", required = true)]
    pub logs: Vec<PathBuf>,
    /// The log of this run: one of `logs`, set for each in turn.
    #[arg(skip)]
    pub log: PathBuf,
    #[command(flatten)]
    pub input: crate::cli::LogArgs,
    #[command(flatten)]
    pub model: crate::cli::ModelChoice,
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
    /// Output folder (with several logs: one folder per log inside it, by its stem).
    /// Default: reports/payload/<log file stem>/.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// What stdout carries: a readable summary, or the JSON summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
    /// Weigh every lift in motion with this dynamics file (from `fit-dynamics`):
    /// forces corrected for friction and inertia, the payload's own inertia in the
    /// estimate; writes lifts.json (each lift's payload_kg, payload_u_kg with its
    /// budget, quasi_static_kg, window, quality; trucks) instead of the static outputs.
    #[arg(long, value_name = "FILE")]
    pub dynamics: Option<PathBuf>,
    /// With --dynamics: lifts with no gap longer than this (s) load one truck.
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub truck_gap_s: f64,
    /// With --dynamics: a load's radius of gyration about its CoG (m), for its own
    /// inertia J_H = m (|q|^2 + k^2); +-50 % of its effect is in the budget.
    #[arg(long, value_name = "M", default_value_t = 0.3)]
    pub payload_gyration_m: f64,
}

/// The figure's file stem: forces at P, payload and extensions over time.
pub const FIGURE_STEM: &str = "payload-over-time";
/// The time-series check plot of the log (pressures, extensions, cylinder forces;
/// steady windows, contacts, blanks and unweighed samples shaded).
pub const CHECK_STEM: &str = "log-time-series";

/// The JSON summary.
#[derive(Debug, Serialize)]
struct Summary<'a> {
    log: String,
    synthetic: bool,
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

/// The truth synth writes beside a loading log (`<stem>.truth.toml`), if there is
/// one; one that does not read as a loading truth is named in a warning and left out.
fn truth_beside(log: &Path) -> Option<(String, LoadingTruth)> {
    let stem = log.file_stem()?.to_string_lossy().into_owned();
    let path = log.with_file_name(format!("{stem}.truth.toml"));
    let text = std::fs::read_to_string(&path).ok()?;
    match toml::from_str::<LoadingTruth>(&text) {
        Ok(t) => Some((path.display().to_string(), t)),
        Err(e) => {
            crate::console::warn(format!(
                "{}: not a loading-log truth, no truth table: {}",
                path.display(),
                e.message()
            ));
            None
        }
    }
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

/// The log's samples through its map and calibration (notes printed); an empty log
/// is an error. `args.log` is the log of this run.
pub fn samples(args: &Args, g: &Global, m: &Machine) -> anyhow::Result<Samples> {
    samples_of(&args.log, args, g, m)
}

fn samples_of(log: &Path, args: &Args, g: &Global, m: &Machine) -> anyhow::Result<Samples> {
    Ok(args.input.samples(log, m, g)?.0)
}

/// reports/payload/<log stem>/
pub fn default_out(log: &Path) -> PathBuf {
    PathBuf::from("reports/payload").join(logs::stem(log))
}

/// Runs the command over every log named (globs expanded); the static analyses in
/// the order of the logs, or none with `--dynamics` (whose lifts are written by
/// `payload_dynamics`, one log at a time).
pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Vec<Analysis>>> {
    let logs = logs::expand(&args.logs)?;
    if args.dynamics.is_some() {
        let [log] = logs.as_slice() else {
            anyhow::bail!(
                "--dynamics weighs one log at a time ({} logs given)",
                logs.len()
            );
        };
        let one = Args {
            log: log.clone(),
            ..args.clone()
        };
        crate::cmd::payload_dynamics::run(&one, g)?;
        return Ok(Finished::ok(Vec::new()));
    }
    let m = load_machine(g)?;
    let (st, wst) = settings(args)?;
    let outs = logs::out_dirs(&logs, args.out.as_deref(), default_out)?;
    let bar = logs::progress(logs.len(), g.quiet);
    bar.set_prefix("payload");
    let mut done = Vec::new();
    for (log, out) in logs.iter().zip(&outs) {
        bar.set_message(log.display().to_string());
        let spin = logs::spinner(
            format!("payload: {}", log.display()),
            g.quiet || logs.len() > 1,
        );
        let d = one(args, g, &m, (&st, &wst), log, out);
        spin.finish_and_clear();
        done.push(d?);
        bar.inc(1);
    }
    bar.finish_and_clear();
    let pairs: Vec<_> = done.iter().map(|d| (d.text.as_str(), &d.json)).collect();
    let stdout = logs::stdout_of(args.format, &pairs);
    print_stdout(&stdout)?;
    Ok(Finished::ok(done.into_iter().map(|d| d.analysis).collect()))
}

/// The bundled defaults (src/analysis/defaults.toml) with the flags given.
fn settings(args: &Args) -> anyhow::Result<(Settings, WeighSettings)> {
    let mut st = Defaults::bundled().payload;
    if let Some(f) = args.contact_fx {
        if !(f.is_finite() && f > 0.0) {
            anyhow::bail!("--contact-fx {f}: expected a positive force in N");
        }
        st.contact_fx_n = f;
    }
    if let Some(l) = args.min_l1ex {
        st.min_l1ex_m = l;
    }
    if let Some(o) = args.min_obs {
        if !(0.0..1.0).contains(&o) {
            anyhow::bail!("--min-obs {o}: expected a conditioning figure in [0, 1)");
        }
        st.min_obs = o;
    }
    let mut wst = Defaults::bundled().weigh;
    if let Some(u) = args.max_u_kg {
        if !(u.is_finite() && u > 0.0) {
            anyhow::bail!("--max-u-kg {u}: expected a positive mass in kg");
        }
        wst.max_u_kg = u;
    }
    Ok((st, wst))
}

/// One log's outcome: the analysis and its summaries as printed.
struct Done {
    analysis: Analysis,
    text: String,
    json: serde_json::Value,
}

/// One log: analysed, its warnings printed, its files written into `out`.
fn one(
    args: &Args,
    g: &Global,
    m: &Machine,
    (st, wst): (&Settings, &WeighSettings),
    log: &Path,
    out: &Path,
) -> anyhow::Result<Done> {
    let (s, frame) = args.input.samples(log, m, g)?;
    // Name the log in errors that do not (the steady windows' time checks).
    let src = log.display().to_string();
    let opts = args.model.masses.options();
    let a = analyse_with(
        m,
        args.model.model,
        opts,
        &s,
        st,
        wst,
        st.min_cycle_payload_kg,
    )
    .map_err(|e| match e.to_string().starts_with(&src) {
        true => e,
        false => anyhow::anyhow!("{src}: {e}"),
    })?;
    warn_blanks(&src, &s, &a, st);
    let synthetic = frame.synthetic.is_synthetic();
    let summary = summary(args, m, (log, synthetic), &s, &a, (st, wst));
    let js = to_json(&summary);
    write_atomic(
        &out.join("payload.csv"),
        per_sample_csv(&s, &a.series, &a.weigh).as_bytes(),
    )?;
    write_atomic(&out.join("cycles.csv"), cycles_csv(&a.cycles).as_bytes())?;
    write_atomic(&out.join("payload.json"), js.as_bytes())?;
    let title = format!(
        "Payload: {}{} - {} model{}, {} machine",
        log.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        if summary.synthetic { ", SYNTHETIC" } else { "" },
        args.model.model.name(),
        if args.model.masses.on() {
            " with minor masses"
        } else {
            ""
        },
        crate::calibrate::masses::machine_state(&m.name)
    );
    crate::plot::render(
        &crate::plot::payload::figure(&s, &a, &title),
        &out.join(FIGURE_STEM),
    )?;
    let check_title = format!(
        "{}{}: the log against time",
        if summary.synthetic { "SYNTHETIC: " } else { "" },
        log.file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    );
    crate::plot::render(
        &crate::plot::logcheck::figure(
            &s,
            &a,
            &check_title,
            (m.lift.count as usize, m.tilt.count as usize),
        ),
        &out.join(CHECK_STEM),
    )?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/payload.{{csv,json}}, cycles.csv, {FIGURE_STEM}.{{png,svg}} and {CHECK_STEM}.{{png,svg}}",
            out.display()
        );
    }
    let text = text(&summary, args.model.model.name());
    let json = serde_json::to_value(&summary)?;
    drop(summary);
    Ok(Done {
        analysis: a,
        text,
        json,
    })
}

/// The warnings on samples without an estimate and samples near the singular curve.
fn warn_blanks(src: &str, s: &Samples, a: &Analysis, st: &Settings) {
    if let Some((i, why)) = &a.series.first_failure {
        crate::console::warn(format!(
            "{src}: {} samples without an estimate, first at sample {} (t = {:.3} s): {why}",
            a.series.failed,
            i + 1,
            s.time[*i]
        ));
    }
    if let Some(i) = a.series.first_near_singular {
        crate::console::warn(format!(
            "{src}: {} samples left blank near the singular curve (|obs| < {}: P near the line O-H, where a force along O-H loads only pin O and the estimate is singular), first at sample {} (t = {:.3} s)",
            a.series.near_singular,
            st.min_obs,
            i + 1,
            s.time[i]
        ));
    }
}

/// The JSON summary of one log's analysis.
fn summary<'a>(
    args: &Args,
    m: &'a Machine,
    (log, synthetic): (&Path, bool),
    s: &Samples,
    a: &'a Analysis,
    (st, wst): (&'a Settings, &'a WeighSettings),
) -> Summary<'a> {
    let src = log.display().to_string();
    let gw = m.gravity_vector().norm();
    let t0 = s.time[0];
    let t1 = *s.time.last().unwrap_or(&t0);
    Summary {
        synthetic,
        log: src,
        model: args.model.model,
        minor_masses: args.model.masses.on(),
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
        synthetic_truth: truth_beside(log)
            .map(|(f, t)| cycle_truth::check(&f, &t, &a.cycles, &a.rejected)),
    }
}

/// The summary for a person: through the one number formatter ([`crate::format`]),
/// forces in kN, payloads in kg to the digits their uncertainty supports.
fn text(s: &Summary, model_name: &str) -> String {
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

fn f(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

fn per_sample_csv(s: &Samples, e: &Series, w: &WeighSeries) -> String {
    let mut t = String::with_capacity(160 * (s.time.len() + 1));
    t.push_str(
        "time [s],l1ex [m],l2ex [m],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar],lift force total [N],tilt force [N],Fx at P [N],Fz at P [N],payload at P [kg],obs,payload [kg],payload u [kg],load dx [m],contact\n",
    );
    for i in 0..s.time.len() {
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
                crate::shortest::push(&mut t, *v);
            }
        }
        t.push('\n');
    }
    t
}

fn cycles_csv(cs: &[Cycle]) -> String {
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

#[cfg(test)]
mod tests {
    #[test]
    fn the_help_texts_name_the_bundled_defaults() {
        // `--contact-fx` and `--min-l1ex` say "Default: 5000" and "Default: 0.05".
        let d = crate::analysis::payload::Defaults::bundled().payload;
        assert_eq!(d.contact_fx_n, 5000.0);
        assert_eq!(d.min_l1ex_m, 0.05);
        // `--max-u-kg` says "Default: 500".
        assert_eq!(
            crate::analysis::payload::Defaults::bundled().weigh.max_u_kg,
            500.0
        );
    }

    #[test]
    fn the_help_lists_every_rejection_reason() {
        use clap::CommandFactory;
        #[derive(clap::Parser)]
        struct Cli {
            #[command(flatten)]
            args: super::Args,
        }
        let help = Cli::command().render_long_help().to_string();
        for (name, _) in crate::analysis::carry::REJECTIONS {
            assert!(help.contains(name), "--help does not list {name}");
        }
    }
}
