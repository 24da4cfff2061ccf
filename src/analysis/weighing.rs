//! The payload pipeline over one log: reads a calibrated log into [`Samples`] (SI:
//! s, m, Pa, rad) and runs the payload analysis on it (per-sample estimates, steady
//! windows, contacts, cycles). Used by `payload`, the scale test and the payload
//! figure. Frames and signs as in [`crate::analysis::payload`]: Fx < 0 when the
//! bucket pushes on a pile, payload = -Fz / g (kg).

use crate::analysis::carry::{self, LoadingCycle};
use crate::analysis::loading::{self, PressureAccuracy, WeighSeries, WeighSettings};
use crate::analysis::payload::{self as pl, Contact, Cycle, Defaults, Samples, Series, Settings};
use crate::analysis::steady::Window;
use crate::calibrate::pressure::PressureSpec;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};

/// A log analysed.
#[derive(Debug, Clone)]
pub struct Analysis {
    /// Fx out of contact (N): see [`pl::fx_baseline`]; None without a steady
    /// window out of contact.
    pub fx_baseline_n: Option<f64>,
    pub series: Series,
    pub windows: Vec<Window>,
    /// Windows that qualify as carry windows (off the ground, out of contact).
    pub carry_windows: usize,
    /// Horizontal-force peaks (Fx at P) where the bucket is in contact.
    pub contacts: Vec<Contact>,
    /// The weighed cycles (their longest carry each).
    pub cycles: Vec<Cycle>,
    /// The CoG-independent weighing at every sample.
    pub weigh: WeighSeries,
    /// Loaded stretches ending in a dump without a weighed carry, with the reason.
    pub rejected: Vec<LoadingCycle>,
    /// Every loading cycle the cycle finder found, each with all its weighed carries
    /// (the chassis loads' carry states come from these).
    pub loading: Vec<LoadingCycle>,
}

/// Estimates, steady windows, contacts and cycles of a log, with the bundled
/// `[weigh]` settings (see [`analyse_with`]).
pub fn analyse(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    st: &Settings,
    min_payload_kg: f64,
) -> anyhow::Result<Analysis> {
    analyse_with(
        m,
        kind,
        opts,
        s,
        st,
        &Defaults::bundled().weigh,
        min_payload_kg,
    )
}

/// Estimates, steady windows, contacts and cycles of a log.
/// `min_payload_kg`: above 0, the loading cycles (a loaded stretch that ends in a
/// dump, [`carry::loading_cycles`]); at or below 0 (the scale test), every carry
/// window is weighed as its own cycle, the empty bucket's too.
/// The payload is the CoG-independent estimate (docs/model.md §17); the
/// (Fx, Fz)-at-P estimate stays beside it and gives the push-test peaks, kept only
/// where the CoG-independent contact test flags a contact.
pub fn analyse_with(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
    st: &Settings,
    wst: &WeighSettings,
    min_payload_kg: f64,
) -> anyhow::Result<Analysis> {
    let (estimates, weighed) = per_sample(m, kind, opts, s);
    // The signals' rates once (the costly part; beside the estimates' gathering); the
    // three looks below differ only in rate limits and durations, so each finds what
    // steady_windows would.
    let (series, rates) = rayon::join(
        || pl::series_of(estimates, st.min_obs),
        || pl::steady_rates(s, st),
    );
    let rates = rates.map_err(|e| anyhow::anyhow!("steady-state windows: {e}"))?;
    // The three looks run beside each other (each a pass over the rates).
    let look = |limits: &Settings, what: &str| {
        pl::steady_windows_with(s, limits, &rates).map_err(|e| anyhow::anyhow!("{what}: {e}"))
    };
    // Short still windows too: a carry too short is listed with that reason.
    let short_limits = Settings {
        min_duration_s: st.fit_window_s,
        ..*st
    };
    // A loading cycle's carry may creep (quasi-static); a scale-test hold is still.
    // The holds are exempt from the fixed-load-point fit (they hold one pose).
    let hold_limits = Settings {
        min_duration_s: st.fit_window_s,
        max_extension_rate_m_per_s: wst.carry_rate_m_per_s,
        ..*st
    };
    let (found, (short, holds)) = rayon::join(
        || look(st, "steady-state windows"),
        || {
            rayon::join(
                || look(&short_limits, "steady-state windows"),
                || (min_payload_kg > 0.0).then(|| look(&hold_limits, "carry windows")),
            )
        },
    );
    let (found, short) = (found?, short?);
    let (holds, still) = match holds {
        Some(holds) => (holds?.windows, &short.still[..]),
        None => (short.windows.clone(), &[][..]),
    };
    let acc = s.pressure_u.unwrap_or_else(bundled_accuracy);
    let weigh = loading::weigh_series_of(
        m,
        s,
        wst,
        &acc,
        st.smooth_s,
        (&holds, &short.still),
        weighed,
    );
    let free: Vec<Window> = found
        .windows
        .iter()
        .copied()
        .filter(|w| !weigh.contact[w.range()].iter().any(|c| *c))
        .collect();
    let baseline = pl::fx_baseline(&series, &free);
    // Without a steady window out of contact, contacts are measured from Fx = 0.
    let contacts: Vec<Contact> = pl::contacts_of(&s.time, &series, baseline.unwrap_or(0.0), st)
        .into_iter()
        .filter(|c| weigh.contact[c.start..c.end].iter().any(|f| *f))
        .collect();
    let carry_windows = free
        .iter()
        .filter(|w| crate::analysis::steady::stats(&s.l1ex[w.range()]).mean >= st.min_l1ex_m)
        .count();
    let cx = carry::Context {
        m,
        kind,
        opts,
        st,
        wst,
        acc: &acc,
        at_p: &series,
        windows: &holds,
        still,
    };
    let loading = if min_payload_kg > 0.0 {
        carry::loading_cycles(&cx, s, &weigh)
    } else {
        carry::every_carry(&cx, s, &weigh)
    };
    let cycles = loading
        .iter()
        .filter_map(|c| c.main_carry().map(|k| pl::Cycle::of_carry(c, k)))
        .collect();
    let rejected = loading
        .iter()
        .filter(|c| c.rejected.is_some())
        .cloned()
        .collect();
    Ok(Analysis {
        fx_baseline_n: baseline,
        series,
        windows: found.windows,
        carry_windows,
        contacts,
        cycles,
        weigh,
        rejected,
        loading,
    })
}

/// Every sample's estimate at P and its CoG-independent weighing, from one pose
/// solved per sample (in parallel, gathered in order): what [`pl::series`] and
/// `loading::weigh_series` (tests) each compute, the pose shared.
fn per_sample(
    m: &Machine,
    kind: ModelKind,
    opts: Options,
    s: &Samples,
) -> (Vec<pl::EstimateAt>, Vec<Option<loading::WeighedAt>>) {
    use rayon::prelude::*;
    (0..s.time.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let Some(p) = pl::complete(s, i) else {
                return (None, None);
            };
            match crate::model::pose(m, kind, s.l1ex[i], s.l2ex[i]) {
                Ok(pose) => (
                    Some(pl::estimate_at_pose(m, kind, opts, &pose, p)),
                    loading::weigh_at_pose(m, kind, opts, &pose, p),
                ),
                Err(e) => (Some(Err(e)), None),
            }
        })
        .unzip()
}

/// The bundled pressure spec's standard uncertainties (Pa), [`pl::PRESSURES`] order
/// (0 where it gives no accuracy): for logs whose pressures come in bar already.
pub fn bundled_accuracy() -> PressureAccuracy {
    let spec = PressureSpec::bundled();
    pl::PRESSURES.map(|r| {
        spec.sensors
            .get(r)
            .and_then(|s| s.accuracy_u_pa)
            .unwrap_or(0.0)
    })
}
