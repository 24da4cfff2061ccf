//! Loading cycles of a continuous log, weighed by the CoG-independent estimate
//! (docs/model.md §17), with an uncertainty budget per carry (k = 1).
//!
//! A cycle is a loaded stretch (smoothed m at least `min_cycle_payload_kg`; blanks
//! do not end it) that ends in a dump: within
//! `dump_search_s` m falls to the empty level (the median m of the log's unloaded,
//! out-of-contact samples) plus `dump_fraction` of the load, while the bucket rotates
//! forward by at least `dump_rotation_deg`. The dig is the last contact run (see
//! [`crate::analysis::loading`]) since the previous cycle and before the first carry
//! window. Its carry windows are the quasi-static windows within it or before its
//! dump (the extensions creep slower than `carry_rate_m_per_s`, the pressures as
//! still as a steady window's), off the ground (L1ex >= `min_l1ex_m`): each one that
//! qualifies is weighed (mean m over the window); a cycle with none is listed as
//! rejected with the first applicable reason of [`Rejection`]. A creeping carry
//! needs no stillness for the estimate (two forces, two unknowns at every pose,
//! docs/model.md §17): only the friction of its moving samples is larger.
//!
//! Budget of a carry's mass (standard uncertainties, kg, k = 1, in quadrature):
//! pressure and angle noise over the window (the spread of m / sqrt(effective
//! samples)), the pressure sensors' accuracy (the pressure spec's `accuracy`, common
//! to the window), the angle calibration (the calibration fit's covariance), and the
//! friction band (rectangular: +-F_c at rest, the moving band where an extension
//! moves, weighted by the window's share of moving samples). The load's CoG position is solved for
//! (no term); `at_p_error_kg` says how far the (Fx, Fz)-at-P payload is off.

use serde::Serialize;

use crate::analysis::loading::{PressureAccuracy, WeighSeries, WeighSettings, force_variances};
use crate::analysis::payload::{Samples, Series, Settings, smooth};
use crate::analysis::steady::{self, Window};
use crate::machine::Machine;
use crate::math::effective_samples;
use crate::model::{self, ModelKind, Options};

/// Why a loaded stretch ending in a dump got no weighed carry (a fixed vocabulary).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Rejection {
    /// Still, but for less than `min_duration_s`.
    TooShort,
    /// Never still while loaded and off the ground.
    NeverStill,
    /// Every still window is flagged as a contact.
    InContact,
    /// A cylinder within `stroke_margin_m` of a stroke end (it may rest on its stop).
    NearStrokeEnd,
    /// The predicted uncertainty exceeds `max_u_kg` (the samples are blank).
    IllConditioned,
}

impl Rejection {
    /// The name in outputs (as in JSON).
    pub fn name(self) -> &'static str {
        match self {
            Rejection::TooShort => "too_short",
            Rejection::NeverStill => "never_still",
            Rejection::InContact => "in_contact",
            Rejection::NearStrokeEnd => "near_stroke_end",
            Rejection::IllConditioned => "ill_conditioned",
        }
    }
}

/// The vocabulary, for `--help` and the docs.
pub const REJECTIONS: [(&str, &str); 5] = [
    (
        "too_short",
        "still, but shorter than the shortest carry window",
    ),
    ("never_still", "never still while loaded and off the ground"),
    ("in_contact", "every still window flagged as a contact"),
    (
        "near_stroke_end",
        "a cylinder at a stroke end (on its stop)",
    ),
    ("ill_conditioned", "predicted uncertainty above --max-u-kg"),
];

/// A carry's standard uncertainty budget (kg, k = 1).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Budget {
    pub noise_kg: f64,
    pub pressure_accuracy_kg: f64,
    pub angle_calibration_kg: Option<f64>,
    pub holding_friction_kg: f64,
    /// Solved for by the estimate: 0.
    pub load_cog_kg: f64,
    /// Coverage factor of every term and of the total.
    pub coverage_k: f64,
}

impl Budget {
    pub fn total_kg(&self) -> f64 {
        let a = self.angle_calibration_kg.unwrap_or(0.0);
        (self.noise_kg.powi(2)
            + self.pressure_accuracy_kg.powi(2)
            + a * a
            + self.holding_friction_kg.powi(2)
            + self.load_cog_kg.powi(2))
        .sqrt()
    }
}

/// One weighed carry window.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Carry {
    pub window: Window,
    pub start_s: f64,
    pub end_s: f64,
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    pub payload_kg: f64,
    pub payload_u_kg: f64,
    pub payload_budget: Budget,
    /// The load's horizontal offset from P (m); None when m < 3 u.
    pub load_dx_m: Option<f64>,
    /// The (Fx, Fz)-at-P estimate over the window (N), beside.
    pub fx_at_p_n: f64,
    pub fz_at_p_n: f64,
    /// (at-P payload) - payload (kg): what assuming the load at P would do.
    pub at_p_error_kg: f64,
    /// Standard deviation of the window's samples (kg) and the samples the noise
    /// averages over (reduced for the lag-1 autocorrelation).
    pub payload_spread_kg: f64,
    pub effective_samples: f64,
    /// The conditioning figure of the at-P estimate at the window (docs/model.md §7).
    pub obs: f64,
}

/// One loading cycle (or a rejected one, `carries` empty and `rejected` set).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LoadingCycle {
    pub dig_start_s: Option<f64>,
    pub dig_end_s: Option<f64>,
    /// The loaded stretch.
    pub loaded_start_s: f64,
    pub loaded_end_s: f64,
    pub carries: Vec<Carry>,
    pub dump_s: Option<f64>,
    /// The empty level the dump fell to (kg).
    pub empty_kg: f64,
    pub rejected: Option<Rejection>,
}

impl LoadingCycle {
    /// The cycle's payload: its longest carry.
    pub fn main_carry(&self) -> Option<&Carry> {
        self.carries
            .iter()
            .max_by(|a, b| a.window.samples().cmp(&b.window.samples()))
    }
}

fn median(mut v: Vec<f64>) -> f64 {
    v.retain(|x| x.is_finite());
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let k = v.len() / 2;
    if v.len() % 2 == 1 {
        v[k]
    } else {
        0.5 * (v[k - 1] + v[k])
    }
}

/// Inputs of the cycle finder besides the samples.
pub struct Context<'a> {
    pub m: &'a Machine,
    pub kind: ModelKind,
    pub opts: Options,
    pub st: &'a Settings,
    pub wst: &'a WeighSettings,
    pub acc: &'a PressureAccuracy,
    pub at_p: &'a Series,
    /// Carry candidates found with the shortest duration (`fit_window_s`): steady
    /// windows, or for loading cycles the quasi-static ones.
    pub windows: &'a [Window],
    /// Whether each sample is at rest by the steady windows' rates (the holding- or
    /// the moving-friction band); samples beyond its end are at rest (the scale
    /// test's steady windows pass none).
    pub still: &'a [bool],
}

/// The loading cycles of a log (see the module doc).
pub fn loading_cycles(cx: &Context, s: &Samples, ws: &WeighSeries) -> Vec<LoadingCycle> {
    let n = s.time.len();
    let ms = smooth(&s.time, &ws.mass_kg, cx.st.smooth_s);
    // The empty level: the median m of the still, out-of-contact samples below the
    // smallest payload (a model error of the empty bucket shows here).
    let still: Vec<bool> = {
        let mut v = vec![false; n];
        for w in cx.windows {
            v[w.range()].fill(true);
        }
        v
    };
    let empty = median(
        (0..n)
            .filter(|&i| {
                still[i]
                    && !ws.contact[i]
                    && ms[i].is_finite()
                    && ms[i] < cx.st.min_cycle_payload_kg
            })
            .map(|i| ms[i])
            .collect(),
    );
    let empty = if empty.is_finite() { empty } else { 0.0 };
    // Loaded: above the empty level by the smallest payload and by contact_k of the
    // predicted uncertainty (friction of a moving cylinder reads as a load).
    let loaded: Vec<bool> = (0..n)
        .map(|i| {
            let above = ms[i] - empty;
            ms[i].is_finite()
                && above >= cx.st.min_cycle_payload_kg
                && (ws.u_smooth_kg[i].is_nan() || above >= cx.wst.contact_k * ws.u_smooth_kg[i])
        })
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    let mut prev_end = 0;
    while i < n {
        if !loaded[i] {
            i += 1;
            continue;
        }
        let a = i;
        // Blank samples do not end a stretch.
        while i < n && (loaded[i] || !ms[i].is_finite()) {
            i += 1;
        }
        let e = i;
        let load = median(ms[a..e].to_vec());
        let Some(dump) = dump_after(cx, s, ws, &ms, a, e, load, empty) else {
            if e < n {
                continue; // a stretch that ends without a dump (in the pile, or on the ground)
            }
            out.push(cycle_of(cx, s, ws, a, e, prev_end, None, empty));
            break;
        };
        let e = extend_to_carries(cx, s, e, dump);
        out.push(cycle_of(cx, s, ws, a, e, prev_end, Some(dump), empty));
        prev_end = dump;
        i = dump.max(e);
    }
    out
}

/// A loaded stretch `..e` that ends before its dump goes on through the carry
/// windows off the ground before the dump: whatever the bucket holds there is what
/// the dump lets go. (A lift in motion reads a large predicted uncertainty from the
/// moving cylinders' friction band, so a light load is not "loaded" while it rises;
/// a load lighter than `min_cycle_payload_kg`, dug and dumped, is still a cycle.)
fn extend_to_carries(cx: &Context, s: &Samples, e: usize, dump: usize) -> usize {
    let mut end = e;
    for w in cx.windows {
        if w.start < e || w.start >= dump {
            continue;
        }
        if steady::stats(&s.l1ex[w.range()]).mean >= cx.st.min_l1ex_m {
            end = end.max(w.end.min(dump));
        }
    }
    end
}

/// Every carry window of a log as its own cycle (the scale test: one load per log,
/// the empty bucket's too): steady windows off the ground, weighed or rejected.
pub fn every_carry(cx: &Context, s: &Samples, ws: &WeighSeries) -> Vec<LoadingCycle> {
    let mut out = Vec::new();
    for w in cx.windows {
        let r = w.range();
        if steady::stats(&s.l1ex[r]).mean < cx.st.min_l1ex_m {
            continue;
        }
        let (carries, rejected) = match carry_of(cx, s, ws, w) {
            Ok(c) => (vec![c], None),
            Err(Rejection::TooShort) => continue,
            Err(why) => (Vec::new(), Some(why)),
        };
        out.push(LoadingCycle {
            dig_start_s: None,
            dig_end_s: None,
            loaded_start_s: w.start_time(&s.time),
            loaded_end_s: w.end_time(&s.time),
            carries,
            dump_s: None,
            empty_kg: 0.0,
            rejected,
        });
    }
    out
}

/// The dump of a loaded stretch `a..e`: the first sample from `a` on (until
/// `dump_search_s` after `e`) with m at most empty + dump_fraction (load - empty)
/// and the bucket rotated forward by at least `dump_rotation_deg` from its most
/// curled angle since `a`.
#[allow(clippy::too_many_arguments)]
fn dump_after(
    cx: &Context,
    s: &Samples,
    ws: &WeighSeries,
    ms: &[f64],
    a: usize,
    e: usize,
    load: f64,
    empty: f64,
) -> Option<usize> {
    let level = empty + cx.st.dump_fraction * (load - empty);
    let t_end = s.time[e.saturating_sub(1)] + cx.wst.dump_search_s;
    let rot = cx.wst.dump_rotation_deg.to_radians();
    let mut most = f64::NEG_INFINITY;
    for k in a..s.time.len() {
        if s.time[k] > t_end {
            break;
        }
        if ws.theta_bkt[k].is_finite() {
            most = most.max(ws.theta_bkt[k]);
        }
        if ms[k].is_finite() && ms[k] <= level && most - ws.theta_bkt[k] >= rot {
            return Some(k);
        }
    }
    None
}

#[allow(clippy::too_many_arguments)]
fn cycle_of(
    cx: &Context,
    s: &Samples,
    ws: &WeighSeries,
    a: usize,
    e: usize,
    prev_end: usize,
    dump: Option<usize>,
    empty: f64,
) -> LoadingCycle {
    let first_still = cx
        .windows
        .iter()
        .map(|w| w.start)
        .find(|&k| k >= a && k < e)
        .unwrap_or(e);
    // The dig: the last contact run between the previous cycle and the first still window.
    let dig_end = (prev_end..first_still).rev().find(|&k| ws.contact[k]);
    let dig_start = dig_end.map(|d| {
        (prev_end..=d)
            .rev()
            .take_while(|&k| ws.contact[k] || ws.mass_kg[k].is_nan())
            .last()
            .unwrap_or(d)
    });
    let mut carries = Vec::new();
    let mut reasons = Vec::new();
    for w in cx.windows {
        let mid = (w.start + w.end) / 2;
        if mid < a || mid >= e {
            continue;
        }
        let r = w.range();
        let l1 = steady::stats(&s.l1ex[r.clone()]).mean;
        if l1 < cx.st.min_l1ex_m {
            continue;
        }
        match carry_of(cx, s, ws, w) {
            Ok(c) => carries.push(c),
            Err(why) => reasons.push(why),
        }
    }
    let rejected = if !carries.is_empty() {
        None
    } else {
        // The most telling reason: a problem of a still window before "too short".
        Some(
            [
                Rejection::InContact,
                Rejection::NearStrokeEnd,
                Rejection::IllConditioned,
                Rejection::TooShort,
            ]
            .into_iter()
            .find(|r| reasons.contains(r))
            .unwrap_or(Rejection::NeverStill),
        )
    };
    LoadingCycle {
        dig_start_s: dig_start.map(|k| s.time[k]),
        dig_end_s: dig_end.map(|k| s.time[k]),
        loaded_start_s: s.time[a],
        loaded_end_s: s.time[e - 1],
        carries,
        dump_s: dump.map(|k| s.time[k]),
        empty_kg: empty,
        rejected,
    }
}

/// A steady window weighed, or why not.
fn carry_of(cx: &Context, s: &Samples, ws: &WeighSeries, w: &Window) -> Result<Carry, Rejection> {
    let r = w.range();
    if w.duration(&s.time) < cx.st.min_duration_s {
        return Err(Rejection::TooShort);
    }
    if ws.contact[r.clone()].iter().any(|c| *c) {
        return Err(Rejection::InContact);
    }
    let l1 = steady::stats(&s.l1ex[r.clone()]);
    let l2 = steady::stats(&s.l2ex[r.clone()]);
    let margin = cx.wst.stroke_margin_m;
    let near = |v: &steady::Stats, stroke: f64| v.min < margin || v.max > stroke - margin;
    if near(&l1, cx.m.lift.stroke) || near(&l2, cx.m.tilt.stroke) {
        return Err(Rejection::NearStrokeEnd);
    }
    let mass = steady::stats(&ws.mass_kg[r.clone()]);
    if mass.n * 2 < w.samples() {
        return Err(Rejection::IllConditioned);
    }
    let moment = steady::stats(&ws.moment_kgm[r.clone()]).mean;
    let n_eff = effective_samples(&ws.mass_kg[r.clone()]).min(mass.n as f64);
    let budget = budget_of(cx, s, ws, w, mass.std / n_eff.sqrt(), [l1.mean, l2.mean]);
    let u = budget.total_kg();
    let fx = steady::stats(&cx.at_p.fx_n[r.clone()]).mean;
    let fz = steady::stats(&cx.at_p.fz_n[r.clone()]).mean;
    let at_p = steady::stats(&cx.at_p.payload_kg[r.clone()]).mean;
    Ok(Carry {
        window: *w,
        start_s: w.start_time(&s.time),
        end_s: w.end_time(&s.time),
        l1ex_m: l1.mean,
        l2ex_m: l2.mean,
        payload_kg: mass.mean,
        payload_u_kg: u,
        payload_budget: budget,
        load_dx_m: (mass.mean > 3.0 * u).then(|| moment / mass.mean),
        fx_at_p_n: fx,
        fz_at_p_n: fz,
        at_p_error_kg: at_p - mass.mean,
        payload_spread_kg: mass.std,
        effective_samples: n_eff,
        obs: steady::stats(&cx.at_p.obs[r.clone()]).mean,
    })
}

/// The budget of a carry at the window's mean pose and forces.
fn budget_of(
    cx: &Context,
    s: &Samples,
    ws: &WeighSeries,
    w: &Window,
    noise_kg: f64,
    l: [f64; 2],
) -> Budget {
    let r = w.range();
    let var = force_variances(cx.m, cx.wst, cx.acc);
    // The mean weighing's gradient (the window holds one pose).
    let mid = r
        .clone()
        .find(|&k| ws.weighings[k].is_some())
        .and_then(|k| ws.weighings[k]);
    let g = mid.map(|w| w.mass_gradient()).unwrap_or([f64::NAN; 2]);
    let q = |v: [f64; 2]| (g[0] * g[0] * v[0] + g[1] * g[1] * v[1]).sqrt();
    let angle = angle_term(cx, s, w, l);
    // The window's mean friction lies within the bands' mean: +-F_c where at rest,
    // the moving band where an extension moves (rectangular).
    let moving = r
        .clone()
        .filter(|&k| !cx.still.get(k).copied().unwrap_or(true));
    let f = moving.count() as f64 / w.samples().max(1) as f64;
    let band = |i: usize| ((1.0 - f) * var[2][i].sqrt() + f * var[3][i].sqrt()).powi(2);
    Budget {
        noise_kg,
        pressure_accuracy_kg: q(var[1]),
        angle_calibration_kg: angle,
        holding_friction_kg: q([band(0), band(1)]),
        load_cog_kg: 0.0,
        coverage_k: 1.0,
    }
}

/// The angle calibration's term: the mass at the window's mean forces re-weighed at
/// the pose moved by each angle's calibration uncertainty (central differences).
fn angle_term(cx: &Context, s: &Samples, w: &Window, l: [f64; 2]) -> Option<f64> {
    let (Some(a), Some(u)) = (&s.angles, &s.angle_u) else {
        return None;
    };
    let r = w.range();
    let mean = |v: &[f64]| steady::stats(&v[r.clone()]).mean;
    let (th, ps, uth, ups) = (mean(&a[0]), mean(&a[1]), mean(&u[0]), mean(&u[1]));
    let f = [mean(&cx.at_p.lift_n), mean(&cx.at_p.tilt_n)];
    let mass_at = |t: f64, p: f64| -> Option<f64> {
        let ex = model::kinematics::inverse(cx.m, t, p);
        let pose = model::pose(cx.m, cx.kind, ex.l1ex, ex.l2ex).ok()?;
        Some(
            model::weigh(cx.m, cx.kind, &pose, f[0], f[1], cx.opts)
                .ok()?
                .mass,
        )
    };
    let _ = l;
    let d_th = (mass_at(th + uth, ps)? - mass_at(th - uth, ps)?) / 2.0;
    let d_ps = (mass_at(th, ps + ups)? - mass_at(th, ps - ups)?) / 2.0;
    let v = (d_th * d_th + d_ps * d_ps).sqrt();
    v.is_finite().then_some(v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::analysis::loading::weigh_series;
    use crate::analysis::payload::{Defaults, steady_windows};
    use crate::math::v2;
    use crate::model::{forces_with_point_load, kinematics, statics};

    /// A log at 20 Hz made by the analytical statics from a scripted motion: per
    /// sample (l1ex, l2ex, mass, dx, push) with `push` a horizontal force (N) at the
    /// cutting edge (a dig), the pressures those forces need (rod sides at 5 bar).
    fn log(m: &Machine, script: &[(f64, f64, f64, f64, f64)]) -> Samples {
        let opts = Options { minor_masses: true };
        let mut s = Samples::default();
        let bar = 1e5;
        for (i, &(l1, l2, mass, dx, push)) in script.iter().enumerate() {
            let pose = kinematics::forward(m, l1, l2).unwrap();
            let mut f =
                forces_with_point_load(m, ModelKind::Analytical, &pose, mass, dx, opts).unwrap();
            if push != 0.0 {
                let e = statics::forces_load_at(m, &pose, v2(push, 0.0), pose.edge, opts);
                let z = statics::forces(m, &pose, v2(0.0, 0.0), opts);
                f.lift_total += e.lift_total - z.lift_total;
                f.tilt += e.tilt - z.tilt;
            }
            let pp = |c: &crate::machine::Cylinder, total: f64| {
                (total / c.count as f64 + 5.0 * bar * c.annulus_area()) / c.piston_area()
            };
            s.time.push(i as f64 * 0.05);
            s.l1ex.push(l1);
            s.l2ex.push(l2);
            s.p[0].push(pp(&m.lift, f.lift_total));
            s.p[1].push(5.0 * bar);
            s.p[2].push(pp(&m.tilt, f.tilt));
            s.p[3].push(5.0 * bar);
        }
        s
    }

    /// Linear from a to b over n samples.
    fn ramp(
        a: (f64, f64, f64, f64, f64),
        b: (f64, f64, f64, f64, f64),
        n: usize,
    ) -> Vec<(f64, f64, f64, f64, f64)> {
        (0..n)
            .map(|k| {
                let t = k as f64 / n as f64;
                let l = |x: f64, y: f64| x + (y - x) * t;
                (
                    l(a.0, b.0),
                    l(a.1, b.1),
                    l(a.2, b.2),
                    l(a.3, b.3),
                    l(a.4, b.4),
                )
            })
            .collect()
    }

    fn hold(a: (f64, f64, f64, f64, f64), n: usize) -> Vec<(f64, f64, f64, f64, f64)> {
        vec![a; n]
    }

    /// Two cycles: dig (an 80 kN push back at the edge while curling), carry still 4 s
    /// with the load off P, lift, dump (the bucket rolls forward as the load leaves).
    fn two_cycles(loads: [(f64, f64); 2]) -> Vec<(f64, f64, f64, f64, f64)> {
        let mut v = hold((0.2, 0.3, 0.0, 0.0, 0.0), 60);
        for (mass, dx) in loads {
            v.extend(ramp(
                (0.2, 0.3, 0.0, 0.0, 0.0),
                (0.22, 0.4, 0.0, 0.0, -80e3),
                30,
            ));
            v.extend(ramp(
                (0.22, 0.4, 0.0, 0.0, -80e3),
                (0.3, 0.5, mass, dx, 0.0),
                30,
            ));
            v.extend(hold((0.3, 0.5, mass, dx, 0.0), 80));
            v.extend(ramp(
                (0.3, 0.5, mass, dx, 0.0),
                (0.6, 0.5, mass, dx, 0.0),
                60,
            ));
            v.extend(ramp(
                (0.6, 0.5, mass, dx, 0.0),
                (0.6, 0.2, 0.0, 0.0, 0.0),
                60,
            ));
            v.extend(ramp(
                (0.6, 0.2, 0.0, 0.0, 0.0),
                (0.2, 0.3, 0.0, 0.0, 0.0),
                60,
            ));
            v.extend(hold((0.2, 0.3, 0.0, 0.0, 0.0), 60));
        }
        v
    }

    fn analyse(m: &Machine, s: &Samples) -> (WeighSeries, Vec<LoadingCycle>) {
        let d = Defaults::bundled();
        let st = Settings {
            min_duration_s: 2.0,
            ..d.payload
        };
        let short = steady_windows(
            s,
            &Settings {
                min_duration_s: st.fit_window_s,
                ..st
            },
        )
        .unwrap();
        let opts = Options { minor_masses: true };
        let acc = [0.0; 4];
        let at_p = crate::analysis::payload::series(m, ModelKind::Analytical, opts, s, st.min_obs);
        let ws = weigh_series(
            m,
            ModelKind::Analytical,
            opts,
            s,
            &d.weigh,
            &acc,
            st.smooth_s,
            &short.windows,
            &short.still,
        );
        let cx = Context {
            m,
            kind: ModelKind::Analytical,
            opts,
            st: &st,
            wst: &d.weigh,
            acc: &acc,
            at_p: &at_p,
            windows: &short.windows,
            still: &short.still,
        };
        let c = loading_cycles(&cx, s, &ws);
        (ws, c)
    }

    #[test]
    fn every_cycle_of_a_noise_free_log_is_found_and_weighed_exactly() {
        // The statics made the pressures: each carry weighs its load and its offset
        // to round-off (no noise), the dig is a contact, the dump is seen.
        let m = Machine::reference();
        let loads = [(3200.0, 0.15), (1800.0, -0.1)];
        let s = log(&m, &two_cycles(loads));
        let (ws, cycles) = analyse(&m, &s);
        assert_eq!(cycles.len(), 2, "{cycles:#?}");
        for (c, (mass, dx)) in cycles.iter().zip(loads) {
            assert!(c.rejected.is_none(), "{c:?}");
            let k = c.main_carry().unwrap();
            assert!((k.payload_kg - mass).abs() < 1e-6, "{k:?}");
            assert!((k.load_dx_m.unwrap() - dx).abs() < 1e-9, "{k:?}");
            assert!(c.dump_s.is_some() && c.dig_end_s.is_some(), "{c:?}");
            // The at-P estimate reads the offset load wrong (by tens of kg or more).
            assert!(k.at_p_error_kg.abs() > 10.0, "{k:?}");
        }
        // The pushes are contacts; the carries are not.
        assert!(ws.contact.iter().any(|c| *c));
    }

    #[test]
    fn a_carry_that_never_stops_is_listed_as_never_still() {
        // The boom keeps moving through the carry: the cycle is there, rejected.
        let m = Machine::reference();
        let mut v = hold((0.2, 0.3, 0.0, 0.0, 0.0), 60);
        v.extend(ramp(
            (0.2, 0.3, 0.0, 0.0, 0.0),
            (0.3, 0.5, 2500.0, 0.05, 0.0),
            30,
        ));
        v.extend(ramp(
            (0.3, 0.5, 2500.0, 0.05, 0.0),
            (0.6, 0.5, 2500.0, 0.05, 0.0),
            100,
        ));
        v.extend(ramp(
            (0.6, 0.5, 2500.0, 0.05, 0.0),
            (0.6, 0.2, 0.0, 0.0, 0.0),
            60,
        ));
        v.extend(hold((0.6, 0.2, 0.0, 0.0, 0.0), 60));
        let s = log(&m, &v);
        let (_, cycles) = analyse(&m, &s);
        assert_eq!(cycles.len(), 1, "{cycles:#?}");
        assert_eq!(cycles[0].rejected, Some(Rejection::NeverStill));
    }

    #[test]
    fn chi_square_quantile_matches_the_table() {
        // Wilson-Hilferty against tabulated chi-square 99 % quantiles: 10 -> 23.209,
        // 30 -> 50.892, 100 -> 135.807 (within 0.2 %: 0.13 % off at 10).
        for (dof, q) in [(10.0, 23.209), (30.0, 50.892), (100.0, 135.807)] {
            let v = crate::analysis::loading::chi2_99(dof);
            assert!((v / q - 1.0).abs() < 2e-3, "{dof}: {v}");
        }
    }
}
