//! Summaries of a log's chassis loads (docs/model.md §19, §20): per pin the peak
//! with its time, pose and load state, magnitude percentiles and direction; rainflow
//! counts (ASTM E1049-85) with exceedance spectra and damage-equivalent loads; the
//! balance of every weighed carry window; the axle load changes.
//!
//! Frames, signs and units as in [`super`]: chassis frame, x forward, z up; N, N m,
//! s, kg; directions in deg, atan2(z, x), counter-clockwise from forward.

use serde::Serialize;

use super::{BlankReason, CHASSIS_PINS, ExternalLoad, LoadState, PinSeries, Setup, implement_mass};
use crate::analysis::payload::{Samples, Settings};
use crate::analysis::steady;
use crate::analysis::weighing::Analysis;
use crate::machine::Machine;
use crate::math::Vec2;
use crate::model::ModelKind;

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

/// Where and how a peak load happened: its components and direction, the time,
/// the load state and the pose.
#[derive(Debug, Clone, Serialize)]
pub struct PeakAt {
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

/// A pin's peak load and where it happened (JSON: `magnitude_n`, then the keys of
/// [`PeakAt`]).
#[derive(Debug, Clone, Serialize)]
pub struct Peak {
    pub magnitude_n: f64,
    #[serde(flatten)]
    pub at: PeakAt,
}

/// One row of the peaks table: a pin's (or the front frame's) peak with its time,
/// pose and load state, and the 95th percentile beside (JSON: `pin`, `peak_n`, the
/// keys of [`PeakAt`], `p95_n`).
#[derive(Debug, Clone, Serialize)]
pub struct PeakRow {
    pub pin: &'static str,
    pub peak_n: f64,
    #[serde(flatten)]
    pub at: PeakAt,
    pub p95_n: f64,
}

/// The peaks table of the pins and the front frame (those with a sample).
pub fn peak_rows(s: &Summary) -> Vec<PeakRow> {
    s.pins
        .iter()
        .chain(&s.front_frame)
        .filter_map(|p| {
            let k = p.peak.as_ref()?;
            Some(PeakRow {
                pin: p.pin,
                peak_n: k.magnitude_n,
                at: k.at.clone(),
                p95_n: p.magnitude.p95_n,
            })
        })
        .collect()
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

/// What O + A + C carry over a still window (the balance of docs/model.md §19).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CarryBalance {
    /// The loading cycle (1-based, in the cycle finder's order) whose carry this is;
    /// None for another still window off the ground (the bucket held, not weighed).
    pub cycle: Option<usize>,
    pub start_s: f64,
    pub end_s: f64,
    /// Non-blank samples averaged.
    pub samples: usize,
    /// Mean O_z + A_z + C_z and O_x + A_x + C_x over the window (N).
    pub sum_z_n: f64,
    pub sum_x_n: f64,
    /// The mass they carry: the component of the sum against gravity / g (kg), and
    /// the part above the implement's own mass (the payload they imply).
    pub carried_kg: f64,
    pub payload_kg: f64,
    /// The cycle finder's payload of the carry (kg), beside.
    pub weighed_payload_kg: Option<f64>,
}

/// The front and rear axle load change over the log (N, docs/model.md §20).
#[derive(Debug, Clone, Serialize)]
pub struct AxleSummary {
    pub axle: &'static str,
    pub min_n: f64,
    pub min_s: f64,
    pub min_state: LoadState,
    pub max_n: f64,
    pub max_s: f64,
    pub max_state: LoadState,
    pub p05_n: f64,
    pub p50_n: f64,
    pub p95_n: f64,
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
    /// External loads used: samples with the (Fx, Fz) estimate at the cutting edge,
    /// at P, and with the weighed vertical load at P + dx.
    pub external_fx_fz_at_edge: usize,
    pub external_fx_fz_at_p: usize,
    pub external_weighed_at_p_dx: usize,
    pub implement_mass_kg: f64,
    pub reference_cycles: f64,
    pub pins: Vec<PinSummary>,
    pub front_frame: Vec<PinSummary>,
    pub fatigue: Vec<Fatigue>,
    /// Every carry window the loading-cycle finder weighed.
    pub carry: Vec<CarryBalance>,
    /// The other still windows off the ground without contact (not weighed).
    pub held: Vec<CarryBalance>,
    /// The front and rear axle load changes, when the machine file gives both axles.
    pub axles: Vec<AxleSummary>,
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
                at: PeakAt {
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
                },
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

/// The mean of O + A + C over the non-blank samples of `r`.
fn balance_over(
    m: &Machine,
    own: f64,
    ps: &PinSeries,
    r: std::ops::Range<usize>,
) -> Option<CarryBalance> {
    let g = m.gravity_vector();
    let idx: Vec<usize> = r.filter(|&i| ps.state[i] != LoadState::Blank).collect();
    let (first, last) = (*idx.first()?, *idx.last()?);
    let sum = idx.iter().fold(Vec2::zeros(), |acc, &i| {
        let x = &ps.reactions[i];
        acc + x.o + x.a + x.c
    }) / idx.len() as f64;
    let carried = -sum.dot(&g) / g.norm_squared();
    Some(CarryBalance {
        cycle: None,
        start_s: ps.time[first],
        end_s: ps.time[last],
        samples: idx.len(),
        sum_z_n: sum.y,
        sum_x_n: sum.x,
        carried_kg: carried,
        payload_kg: carried - own,
        weighed_payload_kg: None,
    })
}

/// The mean pin balance over each carry window the loading-cycle finder weighed,
/// and over the other still windows off the ground that hold no contact (held).
pub fn carry_balance(
    m: &Machine,
    su: &Setup,
    st: &Settings,
    s: &Samples,
    ps: &PinSeries,
    a: &Analysis,
) -> (Vec<CarryBalance>, Vec<CarryBalance>) {
    let own = implement_mass(m, su.opts);
    let mut carry = Vec::new();
    for (j, c) in a.loading.iter().enumerate() {
        for k in &c.carries {
            if let Some(b) = balance_over(m, own, ps, k.window.range()) {
                carry.push(CarryBalance {
                    cycle: Some(j + 1),
                    weighed_payload_kg: Some(k.payload_kg),
                    ..b
                });
            }
        }
    }
    let held = a
        .windows
        .iter()
        .filter(|w| {
            steady::stats(&s.l1ex[w.range()]).mean >= st.min_l1ex_m
                && ps.state[w.range()].iter().all(|x| *x == LoadState::Rest)
        })
        .filter_map(|w| balance_over(m, own, ps, w.range()))
        .collect();
    (carry, held)
}

/// The axle load changes' extremes and percentiles (docs/model.md §20).
fn axle_summaries(ps: &PinSeries) -> Vec<AxleSummary> {
    let Some(dn) = &ps.axle_dn else {
        return Vec::new();
    };
    ["front", "rear"]
        .into_iter()
        .zip(dn)
        .filter_map(|(axle, v)| {
            let ok: Vec<usize> = (0..v.len()).filter(|&i| v[i].is_finite()).collect();
            let lo = *ok.iter().min_by(|&&i, &&j| v[i].total_cmp(&v[j]))?;
            let hi = *ok.iter().max_by(|&&i, &&j| v[i].total_cmp(&v[j]))?;
            let mut sorted: Vec<f64> = ok.iter().map(|&i| v[i]).collect();
            sorted.sort_by(f64::total_cmp);
            Some(AxleSummary {
                axle,
                min_n: v[lo],
                min_s: ps.time[lo],
                min_state: ps.state[lo],
                max_n: v[hi],
                max_s: ps.time[hi],
                max_state: ps.state[hi],
                p05_n: percentile(&sorted, 0.05),
                p50_n: percentile(&sorted, 0.5),
                p95_n: percentile(&sorted, 0.95),
            })
        })
        .collect()
}

/// Every summary of a log's chassis loads. `reference_cycles`: the N_ref of the
/// damage-equivalent loads.
pub fn summarise(
    m: &Machine,
    su: &Setup,
    s: &Samples,
    st: &Settings,
    a: &Analysis,
    ps: &PinSeries,
    reference_cycles: f64,
) -> Summary {
    let kind = su.kind;
    let mut states = StateCounts::default();
    for (x, why) in ps.state.iter().zip(&ps.blank_reason) {
        match x {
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
    let used = |e: ExternalLoad| ps.load.iter().filter(|l| **l == Some(e)).count();
    let (carry, held) = carry_balance(m, su, st, s, ps, a);
    Summary {
        states,
        external_fx_fz_at_edge: used(ExternalLoad::FxFzAtEdge),
        external_fx_fz_at_p: used(ExternalLoad::FxFzAtP),
        external_weighed_at_p_dx: used(ExternalLoad::WeighedAtPDx),
        implement_mass_kg: implement_mass(m, su.opts),
        reference_cycles,
        pins,
        front_frame,
        fatigue: fatigue_out,
        carry,
        held,
        axles: axle_summaries(ps),
        front_my_peak_nm: my_peak.map_or(f64::NAN, |i| ps.front_my[i]),
        front_my_peak_s: my_peak.map_or(f64::NAN, |i| ps.time[i]),
        axle_my_peak_nm: ps
            .axle_my
            .as_ref()
            .map(|v| peak_of(v).map_or(f64::NAN, |i| v[i])),
    }
}
