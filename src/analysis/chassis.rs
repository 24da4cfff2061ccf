//! Chassis loads over a log (docs/model.md §19): per sample, every hinge reaction
//! O..H from the measured cylinder forces, the pose and the external load, the
//! resultant of the implement on the front frame, and the sample's load state.
//!
//! Frames and signs: chassis frame, x forward, z up (docs/model.md §2). A reaction
//! `X` is the force (N) the body on the chassis side of pin X applies to the body on
//! the bucket side (§6): O chassis -> boom, A chassis -> lift cylinders (their sum),
//! C chassis -> tilt cylinder, ... H boom -> bucket. The front frame carries the
//! opposite at its pins: its resultant is F = -(O + A + C) (Fz < 0 for a hanging
//! implement), and its moment about a point X is
//! M_X = sum over O, A, C of cross(pin - X, -reaction), with cross(r, F) = r_x F_z -
//! r_z F_x: counter-clockwise in the side view (x to the right, z up) is positive,
//! the sense that lifts the front (a hanging implement gives M_O < 0 ahead of O).
//!
//! The external load (which one is recorded per sample, [`ExternalLoad`]): in
//! contact the (Fx, Fz) estimate at the bucket CoG P (§7), whose 6 x 6 solution
//! gives the pin reactions with it; out of contact the CoG-independent weighing
//! (§17): a vertical point load m g at P + dx, m and dx from the two cylinder
//! forces, then forward statics with that load (every reaction). Load states come from the payload analysis
//! ([`crate::analysis::weighing::analyse`]): contact (a pile or rig excursion of Fx),
//! carry (a steady window off the ground and out of contact), rest (another steady
//! window: the bucket low, it may rest on the ground), moving (the rest), blank (a
//! value missing, the pose unreachable, or |obs| below `min_obs`: near the line O-H
//! the estimate is singular). Quasi-static: no inertia of the bodies.
//!
//! SI inside: s, m, N, N m.

use serde::Serialize;

use crate::analysis::payload::{self as pl, Samples, Settings};
use crate::analysis::steady;
use crate::analysis::weighing::Analysis;
use crate::machine::Machine;
use crate::math::{Real, Vec2, cross};
use crate::model::{self, ModelError, ModelKind, Options, Reactions};

/// A sample's load state.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LoadState {
    Carry,
    Contact,
    Rest,
    Moving,
    Blank,
}

impl LoadState {
    /// The states in the order of the figures' legends and the summaries.
    pub const ALL: [LoadState; 5] = [
        LoadState::Carry,
        LoadState::Contact,
        LoadState::Rest,
        LoadState::Moving,
        LoadState::Blank,
    ];
    pub fn name(self) -> &'static str {
        match self {
            LoadState::Carry => "carry",
            LoadState::Contact => "contact",
            LoadState::Rest => "rest",
            LoadState::Moving => "moving",
            LoadState::Blank => "blank",
        }
    }
}

/// Why a sample is blank.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum BlankReason {
    /// A pose or pressure value is missing in the log.
    MissingValue,
    /// The pose is unreachable or the model failed.
    Unreachable,
    /// |obs| below `min_obs`: P near the line O-H, the estimate singular.
    NearSingular,
}

impl BlankReason {
    pub fn name(self) -> &'static str {
        match self {
            BlankReason::MissingValue => "missing_value",
            BlankReason::Unreachable => "unreachable",
            BlankReason::NearSingular => "near_singular",
        }
    }
}

/// The external load a sample's reactions carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExternalLoad {
    /// The (Fx, Fz) estimate at the bucket CoG P (docs/model.md §7).
    FxFzAtP,
    /// The CoG-independent weighing: a vertical point load m g at P + dx, m and dx
    /// from the two cylinder forces (docs/model.md §17).
    WeighedAtPDx,
}

impl ExternalLoad {
    pub fn name(self) -> &'static str {
        match self {
            ExternalLoad::FxFzAtP => "fx_fz_at_p",
            ExternalLoad::WeighedAtPDx => "weighed_at_p_dx",
        }
    }
}

/// The one place the external-load model is chosen per sample: in contact the
/// (Fx, Fz) estimate at P (a pile or a rig pushes back), out of contact (carry,
/// rest, moving) the CoG-independent weighing, whose vertical load at an unknown
/// point also covers the bucket resting on level ground.
pub fn external_load(state: LoadState) -> ExternalLoad {
    match state {
        LoadState::Contact => ExternalLoad::FxFzAtP,
        LoadState::Carry | LoadState::Rest | LoadState::Moving | LoadState::Blank => {
            ExternalLoad::WeighedAtPDx
        }
    }
}

/// One sample's loads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinSample {
    pub reactions: Reactions,
    /// The external load used, and its force (N; at P, or at P + dx when weighed).
    pub load: ExternalLoad,
    pub external: Vec2,
    /// The weighed load's offset from P (m; NaN for [`ExternalLoad::FxFzAtP`] or an
    /// empty bucket).
    pub dx: Real,
    pub obs: Real,
}

/// The pin reactions at one sample from the pose and the four pressures (Pa).
pub fn pins_at(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    l1ex: Real,
    l2ex: Real,
    p: [Real; 4],
    state: LoadState,
) -> Result<PinSample, ModelError> {
    let load = external_load(state);
    match load {
        ExternalLoad::FxFzAtP => {
            let (e, _, _) = pl::estimate_at(m, kind, opts, l1ex, l2ex, p)?;
            Ok(PinSample {
                reactions: e.reactions,
                load,
                external: e.force,
                dx: Real::NAN,
                obs: e.obs,
            })
        }
        ExternalLoad::WeighedAtPDx => {
            let lift = m.lift.force_from_pressures(p[0], p[1]) * m.lift.count as Real;
            let tilt = m.tilt.force_from_pressures(p[2], p[3]) * m.tilt.count as Real;
            let pose = model::pose(m, kind, l1ex, l2ex)?;
            let w = model::weigh(m, kind, &pose, lift, tilt, opts)?;
            // m dx is defined for any mass; with no mass the point does not matter.
            let dx = if w.dx.is_finite() { w.dx } else { 0.0 };
            let f = model::forces_with_point_load(m, kind, &pose, w.mass, dx, opts)?;
            Ok(PinSample {
                reactions: f.reactions,
                load,
                external: m.gravity_vector() * w.mass,
                dx: w.dx,
                obs: crate::model::statics::observability(&pose),
            })
        }
    }
}

/// The front frame's resultant from the implement (N) and its moment (N m) about
/// `about` (see the module doc for signs).
pub fn front_frame(m: &Machine, r: &Reactions, about: Vec2) -> (Vec2, Real) {
    let f = r.on_chassis();
    let my = cross(m.o - about, -r.o) + cross(m.a - about, -r.a) + cross(m.c - about, -r.c);
    (f, my)
}

/// Loads at every sample of a log. NaN where blank.
#[derive(Debug, Clone, PartialEq)]
pub struct PinSeries {
    pub time: Vec<f64>,
    pub reactions: Vec<Reactions>,
    pub front_force: Vec<Vec2>,
    /// Moment about O (N m).
    pub front_my: Vec<f64>,
    /// Moment about the front axle (N m), when the machine file gives it.
    pub axle_my: Option<Vec<f64>>,
    pub state: Vec<LoadState>,
    pub blank_reason: Vec<Option<BlankReason>>,
    pub load: Vec<Option<ExternalLoad>>,
    /// The external force used (N).
    pub external: Vec<Vec2>,
}

impl PinSeries {
    pub fn len(&self) -> usize {
        self.time.len()
    }
    pub fn is_empty(&self) -> bool {
        self.time.is_empty()
    }
    /// One component of one pin over time: `pin` in [`crate::model::PIN_NAMES`]
    /// order, `comp` 0 = x, 1 = z, 2 = magnitude.
    pub fn component(&self, pin: usize, comp: usize) -> Vec<f64> {
        self.reactions
            .iter()
            .map(|r| {
                let v = r.named()[pin].1;
                match comp {
                    0 => v.x,
                    1 => v.y,
                    _ => v.norm(),
                }
            })
            .collect()
    }
}

/// A steady window is a carry window when it is off the ground and out of contact
/// (the payload analysis' rule: mean L1ex >= `min_l1ex_m`, baseline - mean Fx <
/// `contact_fx_n`).
fn is_carry(s: &Samples, a: &Analysis, w: &steady::Window, st: &Settings) -> bool {
    let l1 = steady::stats(&s.l1ex[w.range()]).mean;
    let fx = steady::stats(&a.series.fx_n[w.range()]).mean;
    l1 >= st.min_l1ex_m && a.fx_baseline_n - fx < st.contact_fx_n
}

/// The load state of every sample, before blanks: contacts, then carry and other
/// steady windows, else moving.
pub fn states(s: &Samples, a: &Analysis, st: &Settings) -> Vec<LoadState> {
    let mut out = vec![LoadState::Moving; s.time.len()];
    for w in &a.windows {
        let state = if is_carry(s, a, w, st) {
            LoadState::Carry
        } else {
            LoadState::Rest
        };
        out[w.range()].fill(state);
    }
    for c in &a.contacts {
        out[c.start..c.end].fill(LoadState::Contact);
    }
    out
}

/// Pin loads at every sample of an analysed log.
pub fn series(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    a: &Analysis,
    st: &Settings,
) -> PinSeries {
    let n = s.time.len();
    let nan2 = Vec2::new(f64::NAN, f64::NAN);
    let blank_r = Reactions {
        o: nan2,
        a: nan2,
        b: nan2,
        c: nan2,
        d: nan2,
        e: nan2,
        f: nan2,
        g: nan2,
        h: nan2,
    };
    let axle = m.front_axle;
    let mut out = PinSeries {
        time: s.time.clone(),
        reactions: vec![blank_r; n],
        front_force: vec![nan2; n],
        front_my: vec![f64::NAN; n],
        axle_my: axle.map(|_| vec![f64::NAN; n]),
        state: states(s, a, st),
        blank_reason: vec![None; n],
        load: vec![None; n],
        external: vec![nan2; n],
    };
    for i in 0..n {
        let p = [s.p[0][i], s.p[1][i], s.p[2][i], s.p[3][i]];
        let reason =
            if !(s.l1ex[i].is_finite() && s.l2ex[i].is_finite() && p.iter().all(|v| v.is_finite()))
            {
                Some(BlankReason::MissingValue)
            } else {
                match pins_at(m, kind, opts, s.l1ex[i], s.l2ex[i], p, out.state[i]) {
                    Err(_) => Some(BlankReason::Unreachable),
                    Ok(ps) if ps.load == ExternalLoad::FxFzAtP && ps.obs.abs() < st.min_obs => {
                        Some(BlankReason::NearSingular)
                    }
                    Ok(ps) => {
                        out.reactions[i] = ps.reactions;
                        let (f, my) = front_frame(m, &ps.reactions, m.o);
                        out.front_force[i] = f;
                        out.front_my[i] = my;
                        if let (Some(x), Some(v)) = (axle, out.axle_my.as_mut()) {
                            v[i] = front_frame(m, &ps.reactions, x).1;
                        }
                        out.load[i] = Some(ps.load);
                        out.external[i] = ps.external;
                        None
                    }
                }
            };
        if reason.is_some() {
            out.state[i] = LoadState::Blank;
            out.blank_reason[i] = reason;
        }
    }
    out
}

/// The implement's own mass (kg): boom, bellcrank, bucket and, with minor masses,
/// the link and every cylinder's case and rod. Out of contact with an empty bucket
/// O + A + C carry its weight (§19).
pub fn implement_mass(m: &Machine, opts: Options) -> Real {
    let mut mass = m.boom.mass + m.bellcrank.mass + m.bucket.mass;
    if opts.minor_masses {
        mass += m.link_mass
            + m.lift.count as Real * (m.lift.case_mass + m.lift.rod_mass)
            + m.tilt.count as Real * (m.tilt.case_mass + m.tilt.rod_mass);
    }
    mass
}

/// The chassis pins (on the front frame), indices in [`crate::model::PIN_NAMES`].
pub const CHASSIS_PINS: [usize; 3] = [0, 1, 3];

/// S-N slopes of the damage-equivalent loads.
pub const SN_SLOPES: [f64; 3] = [3.0, 5.0, 10.0];

/// Linear-interpolation percentile (`q` in [0, 1]) of sorted finite values.
fn percentile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let x = q * (sorted.len() - 1) as f64;
    let (i, f) = (x.floor() as usize, x.fract());
    let j = (i + 1).min(sorted.len() - 1);
    sorted[i] + f * (sorted[j] - sorted[i])
}

/// A pin's peak load and where it happened.
#[derive(Debug, Clone, Serialize)]
pub struct Peak {
    pub magnitude_n: f64,
    pub x_n: f64,
    pub z_n: f64,
    /// Direction of the force (deg, atan2(z, x), counter-clockwise from forward).
    pub direction_deg: f64,
    pub time_s: f64,
    pub state: LoadState,
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    pub theta_boom_deg: f64,
    pub theta_bkt_deg: f64,
}

/// Percentiles of a pin's load magnitude over the non-blank samples (N).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Percentiles {
    pub p50_n: f64,
    pub p90_n: f64,
    pub p95_n: f64,
    pub p99_n: f64,
}

/// A pin's load over a log.
#[derive(Debug, Clone, Serialize)]
pub struct PinSummary {
    pub pin: &'static str,
    pub samples: usize,
    pub peak: Option<Peak>,
    pub magnitude: Percentiles,
    /// Direction (deg) of the mean force vector, and the 5 % and 95 % points of the
    /// samples' directions relative to it (deg, within (-180, 180]).
    pub mean_direction_deg: f64,
    pub direction_p05_rel_deg: f64,
    pub direction_p95_rel_deg: f64,
}

/// The rainflow count of one signal, with its damage-equivalent loads.
#[derive(Debug, Clone, Serialize)]
pub struct Fatigue {
    /// e.g. "O |F|", "O x", "front frame fz".
    pub signal: String,
    /// Counted cycles (half cycles count 0.5).
    pub cycles: f64,
    pub max_range_n: f64,
    /// Damage-equivalent ranges for the S-N slopes 3, 5, 10 over the reference cycles.
    pub del_m3_n: f64,
    pub del_m5_n: f64,
    pub del_m10_n: f64,
    /// Cumulative exceedance spectrum: (range N, cycles with that range or more).
    #[serde(skip)]
    pub spectrum: Vec<(f64, f64)>,
}

/// What O + A + C carry over a carry window (the balance of docs/model.md §19).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CarryBalance {
    pub start_s: f64,
    pub end_s: f64,
    /// Mean O_z + A_z + C_z and O_x + A_x + C_x over the window (N).
    pub sum_z_n: f64,
    pub sum_x_n: f64,
    /// The mass they carry: the component of the sum against gravity / g (kg), and
    /// the part above the implement's own mass (the payload they imply).
    pub carried_kg: f64,
    pub payload_kg: f64,
}

/// Samples per load state, and blanks per reason.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct StateCounts {
    pub carry: usize,
    pub contact: usize,
    pub rest: usize,
    pub moving: usize,
    pub blank: usize,
    pub blank_missing_value: usize,
    pub blank_unreachable: usize,
    pub blank_near_singular: usize,
}

/// The summaries of a log's chassis loads.
#[derive(Debug, Clone, Serialize)]
pub struct Summary {
    pub states: StateCounts,
    /// External loads used: samples with the (Fx, Fz) estimate at P, and with the
    /// weighed vertical load at P + dx.
    pub external_fx_fz_at_p: usize,
    pub external_weighed_at_p_dx: usize,
    pub implement_mass_kg: f64,
    pub reference_cycles: f64,
    pub pins: Vec<PinSummary>,
    pub front_frame: Vec<PinSummary>,
    pub fatigue: Vec<Fatigue>,
    pub carry: Vec<CarryBalance>,
    /// Peak |moment| about O and about the front axle (N m, signed value at the peak).
    pub front_my_peak_nm: f64,
    pub front_my_peak_s: f64,
    pub axle_my_peak_nm: Option<f64>,
}

/// A vector signal's summary. `v` NaN where blank.
fn vector_summary(
    m: &Machine,
    kind: ModelKind,
    name: &'static str,
    v: &[Vec2],
    ps: &PinSeries,
    s: &Samples,
) -> PinSummary {
    let ok: Vec<usize> = (0..v.len()).filter(|&i| v[i].x.is_finite()).collect();
    let mut mags: Vec<f64> = ok.iter().map(|&i| v[i].norm()).collect();
    let peak = ok
        .iter()
        .copied()
        .max_by(|&i, &j| v[i].norm().total_cmp(&v[j].norm()))
        .map(|i| {
            let pose = crate::model::pose(m, kind, s.l1ex[i], s.l2ex[i]).ok();
            Peak {
                magnitude_n: v[i].norm(),
                x_n: v[i].x,
                z_n: v[i].y,
                direction_deg: v[i].y.atan2(v[i].x).to_degrees(),
                time_s: ps.time[i],
                state: ps.state[i],
                l1ex_m: s.l1ex[i],
                l2ex_m: s.l2ex[i],
                theta_boom_deg: pose
                    .as_ref()
                    .map_or(f64::NAN, |p| p.theta_boom.to_degrees()),
                theta_bkt_deg: pose.as_ref().map_or(f64::NAN, |p| p.theta_bkt.to_degrees()),
            }
        });
    mags.sort_by(f64::total_cmp);
    let mean = ok.iter().fold(Vec2::zeros(), |a, &i| a + v[i]);
    let dir = mean.y.atan2(mean.x);
    let mut rel: Vec<f64> = ok
        .iter()
        .map(|&i| {
            let d = v[i].y.atan2(v[i].x) - dir;
            d.sin().atan2(d.cos()).to_degrees()
        })
        .collect();
    rel.sort_by(f64::total_cmp);
    PinSummary {
        pin: name,
        samples: ok.len(),
        peak,
        magnitude: Percentiles {
            p50_n: percentile(&mags, 0.5),
            p90_n: percentile(&mags, 0.9),
            p95_n: percentile(&mags, 0.95),
            p99_n: percentile(&mags, 0.99),
        },
        mean_direction_deg: if ok.is_empty() {
            f64::NAN
        } else {
            dir.to_degrees()
        },
        direction_p05_rel_deg: percentile(&rel, 0.05),
        direction_p95_rel_deg: percentile(&rel, 0.95),
    }
}

/// Rainflow count and damage-equivalent loads of one signal (NaN = blank, skipped).
pub fn fatigue(signal: String, v: &[f64], reference_cycles: f64) -> Fatigue {
    use crate::analysis::rainflow as rf;
    let c = rf::count(v);
    let del = SN_SLOPES.map(|k| rf::damage_equivalent(&c, k, reference_cycles));
    Fatigue {
        signal,
        cycles: rf::total(&c),
        max_range_n: c.iter().map(|c| c.range).fold(0.0, f64::max),
        del_m3_n: del[0],
        del_m5_n: del[1],
        del_m10_n: del[2],
        spectrum: rf::exceedance(&c),
    }
}

/// The mean pin balance over each carry window.
pub fn carry_balance(
    m: &Machine,
    opts: Options,
    ps: &PinSeries,
    a: &Analysis,
) -> Vec<CarryBalance> {
    let g = m.gravity_vector();
    let own = implement_mass(m, opts);
    let mut out = Vec::new();
    for w in &a.windows {
        let r = w.range();
        if !ps.state[r.clone()].contains(&LoadState::Carry) {
            continue;
        }
        let idx: Vec<usize> = r.filter(|&i| ps.state[i] == LoadState::Carry).collect();
        let sum = idx.iter().fold(Vec2::zeros(), |acc, &i| {
            let x = &ps.reactions[i];
            acc + x.o + x.a + x.c
        }) / idx.len() as f64;
        let carried = -sum.dot(&g) / g.norm_squared();
        out.push(CarryBalance {
            start_s: ps.time[idx[0]],
            end_s: ps.time[idx[idx.len() - 1]],
            sum_z_n: sum.y,
            sum_x_n: sum.x,
            carried_kg: carried,
            payload_kg: carried - own,
        });
    }
    out
}

/// Every summary of a log's chassis loads. `reference_cycles`: the N_ref of the
/// damage-equivalent loads.
pub fn summarise(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    a: &Analysis,
    ps: &PinSeries,
    reference_cycles: f64,
) -> Summary {
    let mut states = StateCounts::default();
    for (st, why) in ps.state.iter().zip(&ps.blank_reason) {
        match st {
            LoadState::Carry => states.carry += 1,
            LoadState::Contact => states.contact += 1,
            LoadState::Rest => states.rest += 1,
            LoadState::Moving => states.moving += 1,
            LoadState::Blank => states.blank += 1,
        }
        match why {
            Some(BlankReason::MissingValue) => states.blank_missing_value += 1,
            Some(BlankReason::Unreachable) => states.blank_unreachable += 1,
            Some(BlankReason::NearSingular) => states.blank_near_singular += 1,
            None => {}
        }
    }
    let names = crate::model::PIN_NAMES;
    let pins = (0..9)
        .map(|k| {
            let v: Vec<Vec2> = ps.reactions.iter().map(|r| r.named()[k].1).collect();
            vector_summary(m, kind, names[k], &v, ps, s)
        })
        .collect();
    let front_frame = vec![vector_summary(
        m,
        kind,
        "front frame",
        &ps.front_force,
        ps,
        s,
    )];
    let mut fatigue_out = Vec::new();
    for &k in &CHASSIS_PINS {
        for (comp, label) in [(2, "|F|"), (0, "x"), (1, "z")] {
            let sig = format!("{} {label}", names[k]);
            fatigue_out.push(fatigue(sig, &ps.component(k, comp), reference_cycles));
        }
    }
    for (comp, label) in [(0, "fx"), (1, "fz")] {
        let v: Vec<f64> = ps.front_force.iter().map(|f| f[comp]).collect();
        fatigue_out.push(fatigue(
            format!("front frame {label}"),
            &v,
            reference_cycles,
        ));
    }
    let peak_of = |v: &[f64]| {
        (0..v.len())
            .filter(|&i| v[i].is_finite())
            .max_by(|&i, &j| v[i].abs().total_cmp(&v[j].abs()))
    };
    let my_peak = peak_of(&ps.front_my);
    Summary {
        states,
        external_fx_fz_at_p: ps
            .load
            .iter()
            .filter(|l| **l == Some(ExternalLoad::FxFzAtP))
            .count(),
        external_weighed_at_p_dx: ps
            .load
            .iter()
            .filter(|l| **l == Some(ExternalLoad::WeighedAtPDx))
            .count(),
        implement_mass_kg: implement_mass(m, opts),
        reference_cycles,
        pins,
        front_frame,
        fatigue: fatigue_out,
        carry: carry_balance(m, opts, ps, a),
        front_my_peak_nm: my_peak.map_or(f64::NAN, |i| ps.front_my[i]),
        front_my_peak_s: my_peak.map_or(f64::NAN, |i| ps.time[i]),
        axle_my_peak_nm: ps
            .axle_my
            .as_ref()
            .map(|v| peak_of(v).map_or(f64::NAN, |i| v[i])),
    }
}

/// A log's chassis loads: the payload analysis (states), the per-sample pin loads
/// and their summaries.
#[derive(Debug, Clone)]
pub struct ChassisLoads {
    pub analysis: Analysis,
    pub pins: PinSeries,
    pub summary: Summary,
}

/// The whole stage over a loaded log. `reference_cycles`: N_ref of the
/// damage-equivalent loads (None: one per second of log, the 1 Hz equivalent).
pub fn analyse(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    st: &Settings,
    reference_cycles: Option<f64>,
) -> anyhow::Result<ChassisLoads> {
    let analysis =
        crate::analysis::weighing::analyse(m, kind, opts, s, st, st.min_cycle_payload_kg)?;
    let pins = series(m, kind, opts, s, &analysis, st);
    let duration = match (s.time.first(), s.time.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let n_ref = reference_cycles.unwrap_or(duration.max(1.0));
    let summary = summarise(m, kind, opts, s, &analysis, &pins, n_ref);
    Ok(ChassisLoads {
        analysis,
        pins,
        summary,
    })
}
