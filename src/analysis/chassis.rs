//! Chassis loads over a log (docs/model.md §19): per sample, every hinge reaction
//! O..H from the measured cylinder forces, the pose and the external load, the
//! resultant of the implement on the front frame, the axle load transfer (§20) and
//! the sample's load state. Summaries (peaks, spectra, damage-equivalent loads) are
//! in [`summary`].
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
//! Axle load changes are positive when the ground pushes up harder on the axle.
//!
//! Load states come from the weighing's analysis of the log, never from Fx at P
//! ([`crate::analysis::weighing::analyse`], docs/model.md §17): contact (the
//! per-sample contact flags of [`crate::analysis::loading`]: the load point off the
//! bucket floor, a negative mass, or no fixed load point over a rotation), carry
//! (the carry windows the loading-cycle finder of [`crate::analysis::carry`] weighs),
//! rest (another steady window), moving (the rest), blank (a value missing, the
//! pose unreachable, or, in contact, |obs| below `min_obs`: the estimate singular).
//!
//! The external load (which one is recorded per sample, [`ExternalLoad`]): in
//! contact the (Fx, Fz) estimate at the cutting edge (default) or at the bucket CoG
//! P (§7); out of contact the CoG-independent weighing (§17): a vertical point load
//! m g at P + dx, m and dx from the two cylinder forces, then forward statics with
//! that load. Quasi-static, unless [`Setup::dynamics`] adds the bodies' inertial
//! loads ([`inertia`], d'Alembert).
//!
//! SI inside: s, m, N, N m.

pub mod inertia;
pub mod outputs;
pub mod summary;

pub use summary::*;

use serde::Serialize;

use crate::analysis::payload::{Samples, Settings};
use crate::analysis::weighing::Analysis;
use crate::machine::Machine;
use crate::math::{Real, Vec2, cross, v2};
use crate::model::numerical;
use crate::model::{
    self, Forces, ModelError, ModelKind, Options, Pins, Pose, Reactions, dynamics, statics,
};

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
    /// In contact, |obs| below `min_obs`: the load point near the line O-H, the
    /// estimate singular.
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

/// Where a contact force is taken to act (`--contact-point`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum, Default)]
#[serde(rename_all = "snake_case")]
pub enum ContactPoint {
    /// The bucket's cutting edge (machine file `bucket.edge`), where a pile pushes.
    #[default]
    Edge,
    /// The bucket CoG P (the thesis' estimate, docs/model.md §7).
    P,
}

/// The external load a sample's reactions carry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ExternalLoad {
    /// The (Fx, Fz) estimate at the cutting edge.
    FxFzAtEdge,
    /// The (Fx, Fz) estimate at the bucket CoG P (docs/model.md §7).
    FxFzAtP,
    /// The CoG-independent weighing: a vertical point load m g at P + dx, m and dx
    /// from the two cylinder forces (docs/model.md §17).
    WeighedAtPDx,
}

impl ExternalLoad {
    pub fn name(self) -> &'static str {
        match self {
            ExternalLoad::FxFzAtEdge => "fx_fz_at_edge",
            ExternalLoad::FxFzAtP => "fx_fz_at_p",
            ExternalLoad::WeighedAtPDx => "weighed_at_p_dx",
        }
    }
}

/// The one place the external-load model is chosen per sample: in contact the
/// (Fx, Fz) estimate at the contact point (a pile or a rig pushes back), out of
/// contact (carry, rest, moving) the CoG-independent weighing.
pub fn external_load(state: LoadState, at: ContactPoint) -> ExternalLoad {
    match (state, at) {
        (LoadState::Contact, ContactPoint::Edge) => ExternalLoad::FxFzAtEdge,
        (LoadState::Contact, ContactPoint::P) => ExternalLoad::FxFzAtP,
        _ => ExternalLoad::WeighedAtPDx,
    }
}

/// One sample's loads.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PinSample {
    pub reactions: Reactions,
    /// The external load used, and its force (N; at the edge, at P, or at P + dx).
    pub load: ExternalLoad,
    pub external: Vec2,
    /// The weighed load's offset from P (m; NaN for a contact estimate or an empty
    /// bucket).
    pub dx: Real,
    /// The contact estimate's conditioning: sin of the angle between O->H and H->
    /// (the load point); the weighing's own conditioning for a weighed sample.
    pub obs: Real,
}

/// Forward statics with `ext` (N) on the bucket at the chassis-frame point `at`, by
/// the chosen model, every hinge reaction included.
pub fn forces_load_at(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &Pose,
    ext: Vec2,
    at: Vec2,
) -> Result<Forces, ModelError> {
    match kind {
        ModelKind::Analytical => Ok(statics::forces_load_at(m, pose, ext, at, opts)),
        ModelKind::Numerical => {
            let sol = numerical::solve_near(m, pose)?;
            numerical::forces_with_load_at(m, &sol, ext, at - sol.pose.h, opts)
        }
    }
}

/// The external force (N) at the chassis-frame point `at` that, with every body's
/// weight, the measured `[total lift, tilt]` forces (N) hold, and the reactions
/// with it. The statics are linear in the load, so two unit loads give the 2 x 2
/// system (docs/model.md §7 with the load point moved).
pub fn estimate_at_point(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &Pose,
    [lift_total, tilt]: [Real; 2],
    at: Vec2,
) -> Result<(Vec2, Reactions), ModelError> {
    const UNIT_N: Real = 1e4;
    let f = |e: Vec2| forces_load_at(m, kind, opts, pose, e, at);
    let (f0, fx, fz) = (f(Vec2::zeros())?, f(v2(UNIT_N, 0.0))?, f(v2(0.0, UNIT_N))?);
    let (a, b) = (
        (fx.lift_total - f0.lift_total),
        (fz.lift_total - f0.lift_total),
    );
    let (c, d) = ((fx.tilt - f0.tilt), (fz.tilt - f0.tilt));
    let det = a * d - b * c;
    let (r1, r2) = (lift_total - f0.lift_total, tilt - f0.tilt);
    if det.abs() < 1e-12 * (a.abs() + b.abs()) * (c.abs() + d.abs()) {
        return Err(ModelError::Solver(format!(
            "at L1ex {:.4} m, L2ex {:.4} m: the load point is on the line O-H",
            pose.l1ex, pose.l2ex
        )));
    }
    let ext = v2(d * r1 - b * r2, a * r2 - c * r1) / det * UNIT_N;
    Ok((ext, f(ext)?.reactions))
}

/// The pin reactions at one sample from the pose and the four pressures (Pa).
#[allow(clippy::too_many_arguments)]
pub fn pins_at(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    l1ex: Real,
    l2ex: Real,
    p: [Real; 4],
    state: LoadState,
    at: ContactPoint,
) -> Result<PinSample, ModelError> {
    let pose = model::pose(m, kind, l1ex, l2ex)?;
    pins_from_forces(m, kind, opts, &pose, m.cylinder_forces(p), state, at)
}

/// The pin reactions with the bodies' inertial loads at motion `mo`: the external
/// load from the cylinder forces less friction and inertia, its quasi-static
/// reactions plus those of the inertial loads ([`inertia`]).
pub fn pins_in_motion(
    m: &Machine,
    su: &Setup,
    dy: &inertia::Dynamics,
    mo: &dynamics::Motion,
    p: [Real; 4],
    state: LoadState,
) -> Result<PinSample, ModelError> {
    let pose = model::pose(m, su.kind, mo.q[0], mo.q[1])?;
    let held = inertia::inertial_forces(m, su.kind, su.opts, dy, mo)?;
    let f = inertia::static_part(m, dy, mo, m.cylinder_forces(p), &held);
    let mut ps = pins_from_forces(m, su.kind, su.opts, &pose, f, state, su.contact_point)?;
    ps.reactions = inertia::add(&ps.reactions, &held.reactions);
    Ok(ps)
}

/// The pin reactions at a pose from the total lift and tilt forces (N) the weights
/// and the external load take.
pub fn pins_from_forces(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    pose: &Pose,
    [lift, tilt]: [Real; 2],
    state: LoadState,
    at: ContactPoint,
) -> Result<PinSample, ModelError> {
    let load = external_load(state, at);
    let obs_at = |q: Vec2| {
        let (oh, hq) = (pose.h - pose.o, q - pose.h);
        cross(oh / oh.norm(), hq / hq.norm())
    };
    match load {
        ExternalLoad::FxFzAtEdge | ExternalLoad::FxFzAtP => {
            let q = if load == ExternalLoad::FxFzAtEdge {
                pose.edge
            } else {
                pose.p
            };
            let (external, reactions) = estimate_at_point(m, kind, opts, pose, [lift, tilt], q)?;
            Ok(PinSample {
                reactions,
                load,
                external,
                dx: Real::NAN,
                obs: obs_at(q),
            })
        }
        ExternalLoad::WeighedAtPDx => {
            let w = model::weigh(m, kind, pose, lift, tilt, opts)?;
            // m dx is defined for any mass; with no mass the point does not matter.
            let dx = if w.dx.is_finite() { w.dx } else { 0.0 };
            let f = model::forces_with_point_load(m, kind, pose, w.mass, dx, opts)?;
            Ok(PinSample {
                reactions: f.reactions,
                load,
                external: m.gravity_vector() * w.mass,
                dx: w.dx,
                obs: obs_at(pose.p),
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

/// The implement's axle load transfer (docs/model.md §20): the change (N) of the
/// front and of the rear axle's ground load from the implement's load on the front
/// frame, for a machine rigid in the side view (articulation straight) on two axles
/// whose ground contacts lie `chassis.wheel_radius` below their mean height (at it
/// without the key), horizontal ground forces at that height. None without both
/// `chassis.front_axle` and `chassis.rear_axle`.
pub fn axle_transfer(m: &Machine, r: &Reactions) -> Option<(Real, Real)> {
    let (front, rear) = (m.front_axle?, m.rear_axle?);
    let ground_z = 0.5 * (front.y + rear.y) - m.wheel_radius.unwrap_or(0.0);
    let (f, my_rear) = front_frame(m, r, v2(rear.x, ground_z));
    // Moments about the rear contact: dN_front (x_f - x_r) + M = 0; vertical sum:
    // dN_front + dN_rear + F_z = 0.
    let dn_front = -my_rear / (front.x - rear.x);
    Some((dn_front, -f.y - dn_front))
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
    /// The front and rear axle load changes (N), when the machine file gives both axles.
    pub axle_dn: Option<[Vec<f64>; 2]>,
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

/// The load state of every sample, before blanks: moving, then steady windows as
/// rest, the weighing's contact flags, and the carry windows the loading-cycle
/// finder weighed (a weighed carry is out of contact by the finder's judgement).
pub fn states(s: &Samples, a: &Analysis) -> Vec<LoadState> {
    let mut out = vec![LoadState::Moving; s.time.len()];
    for w in &a.windows {
        out[w.range()].fill(LoadState::Rest);
    }
    for (o, c) in out.iter_mut().zip(&a.weigh.contact) {
        if *c {
            *o = LoadState::Contact;
        }
    }
    for k in a.loading.iter().flat_map(|c| &c.carries) {
        out[k.window.range()].fill(LoadState::Carry);
    }
    out
}

fn blank_reactions() -> Reactions {
    Reactions(Pins::splat(Vec2::new(f64::NAN, f64::NAN)))
}

/// The per-sample model inputs beside the samples.
#[derive(Debug, Clone, Copy)]
pub struct Setup {
    pub kind: ModelKind,
    pub opts: Options,
    pub contact_point: ContactPoint,
    /// In contact, |obs| below this is blank.
    pub min_obs: f64,
    /// With a fit-dynamics file: the bodies' inertial loads are included.
    pub dynamics: Option<inertia::Dynamics>,
}

/// Pin loads at every sample of an analysed log.
pub fn series(m: &Machine, su: &Setup, s: &Samples, a: &Analysis) -> PinSeries {
    let n = s.time.len();
    let nan2 = Vec2::new(f64::NAN, f64::NAN);
    let axle = m.front_axle;
    let both = m.front_axle.is_some() && m.rear_axle.is_some();
    let motion = su.dynamics.map(|d| inertia::motions(s, d.half_window_s));
    let mut out = PinSeries {
        time: s.time.clone(),
        reactions: vec![blank_reactions(); n],
        front_force: vec![nan2; n],
        front_my: vec![f64::NAN; n],
        axle_my: axle.map(|_| vec![f64::NAN; n]),
        axle_dn: both.then(|| [vec![f64::NAN; n], vec![f64::NAN; n]]),
        state: states(s, a),
        blank_reason: vec![None; n],
        load: vec![None; n],
        external: vec![nan2; n],
    };
    for i in 0..n {
        let p = [s.p[0][i], s.p[1][i], s.p[2][i], s.p[3][i]];
        let finite =
            s.l1ex[i].is_finite() && s.l2ex[i].is_finite() && p.iter().all(|v| v.is_finite());
        let got = if finite {
            let st = out.state[i];
            match (&su.dynamics, &motion) {
                (Some(dy), Some(mo))
                    if mo[i].qd.iter().chain(&mo[i].qdd).all(|v| v.is_finite()) =>
                {
                    pins_in_motion(m, su, dy, &mo[i], p, st)
                }
                _ => pins_at(
                    m,
                    su.kind,
                    su.opts,
                    s.l1ex[i],
                    s.l2ex[i],
                    p,
                    st,
                    su.contact_point,
                ),
            }
            .map_err(|_| BlankReason::Unreachable)
            .and_then(|ps| {
                if ps.load != ExternalLoad::WeighedAtPDx && ps.obs.abs() < su.min_obs {
                    Err(BlankReason::NearSingular)
                } else {
                    Ok(ps)
                }
            })
        } else {
            Err(BlankReason::MissingValue)
        };
        match got {
            Ok(ps) => {
                out.reactions[i] = ps.reactions;
                let (f, my) = front_frame(m, &ps.reactions, m.o);
                out.front_force[i] = f;
                out.front_my[i] = my;
                if let (Some(x), Some(v)) = (axle, out.axle_my.as_mut()) {
                    v[i] = front_frame(m, &ps.reactions, x).1;
                }
                if let (Some((df, dr)), Some(v)) =
                    (axle_transfer(m, &ps.reactions), out.axle_dn.as_mut())
                {
                    v[0][i] = df;
                    v[1][i] = dr;
                }
                out.load[i] = Some(ps.load);
                out.external[i] = ps.external;
            }
            Err(why) => {
                out.state[i] = LoadState::Blank;
                out.blank_reason[i] = Some(why);
            }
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

/// A log's chassis loads: the weighing's analysis (states), the per-sample pin
/// loads and their summaries.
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
    su: &Setup,
    s: &Samples,
    st: &Settings,
    reference_cycles: Option<f64>,
) -> anyhow::Result<ChassisLoads> {
    let analysis =
        crate::analysis::weighing::analyse(m, su.kind, su.opts, s, st, st.min_cycle_payload_kg)?;
    let pins = series(m, su, s, &analysis);
    let duration = match (s.time.first(), s.time.last()) {
        (Some(a), Some(b)) => b - a,
        _ => 0.0,
    };
    let n_ref = reference_cycles.unwrap_or(duration.max(1.0));
    let summary = summarise(m, su, s, st, &analysis, &pins, n_ref);
    Ok(ChassisLoads {
        analysis,
        pins,
        summary,
    })
}
