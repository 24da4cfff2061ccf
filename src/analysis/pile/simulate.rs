//! The digging-force run along a trajectory (docs/model.md §15): sinkage, direction
//! of motion, swept area and payload M(t), the five forces per sample, the phases
//! (crowding, filling, rollback) and the summary with the payload check (the final
//! F3 against the closed outline's area x width x rho x g). SI throughout; the
//! summary's JSON keys carry their units.

use serde::Serialize;

use super::{Params, PileError, SURFACE_TOL_M, Trajectory};
use crate::math::Real;

/// A digging phase of one sample.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Not in the pile (before entering or after leaving).
    Outside,
    Crowding,
    Filling,
    Rollback,
}

impl Phase {
    pub fn label(self) -> &'static str {
        match self {
            Phase::Outside => "outside",
            Phase::Crowding => "crowding",
            Phase::Filling => "filling",
            Phase::Rollback => "rollback",
        }
    }
}

/// Per-sample results (all vectors as long as the trajectory).
#[derive(Debug, Clone)]
pub struct Run {
    pub t: Vec<Real>,
    pub x: Vec<Real>,
    pub z: Vec<Real>,
    /// zeta, the tilt command (rad).
    pub tilt: Vec<Real>,
    /// Pile surface height above the edge's x (m).
    pub surface: Vec<Real>,
    /// Sinkage depth H (m).
    pub h: Vec<Real>,
    /// Direction of motion kappa (rad), central differences.
    pub kappa: Vec<Real>,
    /// Horizontal speed relative to the pile (m/s), central differences.
    pub xdot: Vec<Real>,
    /// The material slides on the floor: xdot > 0 inside the pile.
    pub sliding: Vec<bool>,
    pub f1_bekker: Vec<Real>,
    pub f1_empirical: Vec<Real>,
    /// Area between the pile surface and the edge path swept so far (m^2).
    pub area: Vec<Real>,
    /// M(t) = rho width area (kg).
    pub mass: Vec<Real>,
    pub f3: Vec<Real>,
    pub f4: Vec<Real>,
    pub f5: Vec<Real>,
    pub phase: Vec<Phase>,
    pub summary: Summary,
}

/// Start and end of a phase (s); absent when the phase is empty.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Span {
    pub start_s: Real,
    pub end_s: Real,
}

/// The three phases' time spans.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Phases {
    pub crowding: Option<Span>,
    pub filling: Option<Span>,
    pub rollback: Option<Span>,
}

/// The numbers a run is summarised by (JSON keys carry their units).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Summary {
    pub params: String,
    pub trajectory: String,
    pub samples: usize,
    pub duration_s: Real,
    pub entry_t_s: Real,
    pub exit_t_s: Real,
    pub h_max_m: Real,
    pub h_max_t_s: Real,
    pub f1_bekker_peak_n: Real,
    pub f1_bekker_peak_t_s: Real,
    pub f1_empirical_k: Real,
    pub f1_empirical_peak_n: Real,
    pub f1_empirical_peak_t_s: Real,
    pub f3_final_n: Real,
    pub mass_final_kg: Real,
    pub f4_peak_n: Real,
    pub f4_peak_t_s: Real,
    pub f5_peak_n: Real,
    pub f5_peak_t_s: Real,
    pub k_p: Real,
    /// Area of the closed outline edge path + pile surface (shoelace), m^2.
    pub area_m2: Real,
    pub volume_m3: Real,
    /// area x width x rho x g.
    pub payload_check_n: Real,
    /// (F3(end) - payload_check) / payload_check.
    pub payload_check_rel_diff: Real,
    pub payload_check_rel_tolerance: Real,
    pub payload_check_ok: bool,
    pub phases: Phases,
}

/// Runs the model along `tr`. Refuses a trajectory that never enters the pile or
/// ends below the surface.
pub fn simulate(p: &Params, tr: &Trajectory) -> Result<Run, PileError> {
    let n = tr.len();
    if n < 2 {
        return Err(PileError::Trajectory {
            file: tr.source.clone(),
            message: format!("expected at least 2 samples, found {n}"),
        });
    }
    let surface: Vec<Real> = tr.x.iter().map(|&x| p.surface(x)).collect();
    let h: Vec<Real> = (0..n).map(|k| p.sinkage(tr.x[k], tr.z[k])).collect();
    let (first, last) = in_pile(tr, &h)?;
    let (kappa, xdot) = motion(tr);
    let sliding: Vec<bool> = (0..n).map(|k| h[k] > 0.0 && xdot[k] > 0.0).collect();
    let area = swept_area(p, tr, &h);
    let mass: Vec<Real> = area.iter().map(|a| p.density * p.width * a).collect();
    let f3: Vec<Real> = mass.iter().map(|m| m * p.gravity).collect();
    let f1_bekker: Vec<Real> = h.iter().map(|&h| p.f1_bekker(h)).collect();
    let (f1_empirical, k_emp) = empirical_f1(p, &h, &kappa, &f1_bekker)?;
    let f5: Vec<Real> = h.iter().map(|&h| p.f5(h)).collect();
    let f4: Vec<Real> = (0..n)
        .map(|k| {
            if sliding[k] {
                p.f4(f3[k], f5[k], tr.tilt[k])
            } else {
                0.0
            }
        })
        .collect();
    let (phase, times) = phases_of(p, tr, &h, first, last);
    let mut run = Run {
        t: tr.t.clone(),
        x: tr.x.clone(),
        z: tr.z.clone(),
        tilt: tr.tilt.clone(),
        surface,
        h,
        kappa,
        xdot,
        sliding,
        f1_bekker,
        f1_empirical,
        area,
        mass,
        f3,
        f4,
        f5,
        phase,
        summary: Summary::default(),
    };
    run.summary = summarise(p, tr, &run, k_emp, times, (first, last));
    Ok(run)
}

/// The first and last sample inside the pile; refuses a path that never enters or
/// that ends below the surface.
fn in_pile(tr: &Trajectory, h: &[Real]) -> Result<(usize, usize), PileError> {
    let n = tr.len();
    let inside = |k: usize| h[k] > 0.0;
    let Some(first) = (0..n).find(|&k| inside(k)) else {
        return Err(PileError::NeverEnters {
            file: tr.source.clone(),
        });
    };
    let last = (0..n).rev().find(|&k| inside(k)).unwrap_or(first);
    if h[n - 1] > SURFACE_TOL_M {
        return Err(PileError::EndsInside {
            file: tr.source.clone(),
            t_s: tr.t[n - 1],
            x_m: tr.x[n - 1],
            h_m: h[n - 1],
        });
    }
    Ok((first, last))
}

/// Direction of motion kappa (rad) and horizontal speed (m/s) per sample: central
/// differences, one-sided at the ends; a sample that does not move keeps the
/// previous direction.
fn motion(tr: &Trajectory) -> (Vec<Real>, Vec<Real>) {
    let n = tr.len();
    let diff = |v: &[Real], k: usize| -> (Real, Real) {
        let (a, b) = if k == 0 {
            (0, 1)
        } else if k == n - 1 {
            (n - 2, n - 1)
        } else {
            (k - 1, k + 1)
        };
        (v[b] - v[a], tr.t[b] - tr.t[a])
    };
    let mut kappa = Vec::with_capacity(n);
    let mut xdot = Vec::with_capacity(n);
    for k in 0..n {
        let (dx, dt) = diff(&tr.x, k);
        let (dz, _) = diff(&tr.z, k);
        let prev = kappa.last().copied().unwrap_or(0.0);
        kappa.push(if dx == 0.0 && dz == 0.0 {
            prev
        } else {
            dz.atan2(dx)
        });
        xdot.push(dx / dt);
    }
    (kappa, xdot)
}

/// Swept area so far (m^2): trapezoids of H over x, cut at the surface crossings.
fn swept_area(p: &Params, tr: &Trajectory, h: &[Real]) -> Vec<Real> {
    let n = tr.len();
    let gap = |k: usize| p.surface(tr.x[k]) - tr.z[k];
    let mut area = vec![0.0; n];
    for k in 1..n {
        let dx = tr.x[k] - tr.x[k - 1];
        let (g0, g1) = (gap(k - 1), gap(k));
        let both_in_x = tr.x[k - 1] >= 0.0 && tr.x[k] >= 0.0;
        let piece = if both_in_x && (g0 > 0.0) != (g1 > 0.0) {
            // The edge crosses the surface inside this step: only the part below counts.
            let s = g0 / (g0 - g1);
            if g0 > 0.0 {
                0.5 * g0 * s * dx
            } else {
                0.5 * g1 * (1.0 - s) * dx
            }
        } else {
            0.5 * (h[k - 1] + h[k]) * dx
        };
        area[k] = area[k - 1] + piece;
    }
    area
}

/// The empirical F1 per sample (N) with K tuned so that its peak equals Bekker's,
/// and that K.
fn empirical_f1(
    p: &Params,
    h: &[Real],
    kappa: &[Real],
    f1_bekker: &[Real],
) -> Result<(Vec<Real>, Real), PileError> {
    let per_k: Vec<Real> = (0..h.len())
        .map(|k| {
            if h[k] > 0.0 {
                p.f1_empirical_per_k(h[k], kappa[k])
            } else {
                0.0
            }
        })
        .collect();
    let (per_k_peak, _) = peak(&per_k);
    let (b_peak, _) = peak(f1_bekker);
    if per_k_peak <= 0.0 {
        return Err(PileError::NoEmpiricalPeak { peak: per_k_peak });
    }
    let k_emp = b_peak / per_k_peak;
    Ok((per_k.iter().map(|v| k_emp * v).collect(), k_emp))
}

/// The phases' spans with the entry and exit times (s).
struct PhaseTimes {
    phases: Phases,
    entry_t_s: Real,
    exit_t_s: Real,
}

/// The phase of each sample and the spans: crowding to the sinkage peak, filling
/// while the tilt command rises, rollback until the edge leaves.
fn phases_of(
    p: &Params,
    tr: &Trajectory,
    h: &[Real],
    first: usize,
    last: usize,
) -> (Vec<Phase>, PhaseTimes) {
    let n = tr.len();
    let (_, h_at) = peak(h);
    let rising_until = (h_at..last)
        .rev()
        .find(|&k| tr.tilt[k + 1] > tr.tilt[k])
        .map(|k| k + 1)
        .unwrap_or(h_at);
    let phase: Vec<Phase> = (0..n)
        .map(|k| {
            if k < first || k > last || h[k] <= 0.0 {
                Phase::Outside
            } else if k < h_at {
                Phase::Crowding
            } else if k < rising_until {
                Phase::Filling
            } else {
                Phase::Rollback
            }
        })
        .collect();
    // The sample before entering and after leaving close the spans (H = 0 there).
    // Entry and exit times: where the edge crosses the surface between the bounding
    // samples (linear in the gap surface - z), else the bounding sample's time.
    let gap = |k: usize| p.surface(tr.x[k]) - tr.z[k];
    let cross_t = |a: usize, b: usize| -> Real {
        let (ga, gb) = (gap(a), gap(b));
        if tr.x[a] >= 0.0 && tr.x[b] >= 0.0 && ga != gb && (ga > 0.0) != (gb > 0.0) {
            tr.t[a] + ga / (ga - gb) * (tr.t[b] - tr.t[a])
        } else if h[a] > 0.0 {
            tr.t[b]
        } else {
            tr.t[a]
        }
    };
    let t_in = if first == 0 {
        tr.t[0]
    } else {
        cross_t(first - 1, first)
    };
    let t_out = if last + 1 >= n {
        tr.t[n - 1]
    } else {
        cross_t(last, last + 1)
    };
    let span = |a: Real, b: Real| {
        if b > a {
            Some(Span {
                start_s: a,
                end_s: b,
            })
        } else {
            None
        }
    };
    let phases = Phases {
        crowding: span(t_in, tr.t[h_at]),
        filling: span(tr.t[h_at], tr.t[rising_until]),
        rollback: span(tr.t[rising_until], t_out),
    };
    let times = PhaseTimes {
        phases,
        entry_t_s: t_in,
        exit_t_s: t_out,
    };
    (phase, times)
}

/// The run's summary: peaks and their times, the final payload and the payload
/// check against the closed outline between `first` and `last`.
fn summarise(
    p: &Params,
    tr: &Trajectory,
    run: &Run,
    k_emp: Real,
    times: PhaseTimes,
    (first, last): (usize, usize),
) -> Summary {
    let n = tr.len();
    let outline = outline_area(p, tr, first, last);
    let volume = outline * p.width;
    let check = volume * p.density * p.gravity;
    let f3_final = run.f3[n - 1];
    let rel = if check != 0.0 {
        (f3_final - check) / check
    } else {
        Real::INFINITY
    };
    let (h_max, h_at) = peak(&run.h);
    let (b_peak, b_at) = peak(&run.f1_bekker);
    let (e_peak, e_at) = peak(&run.f1_empirical);
    let (f4_peak, f4_at) = peak(&run.f4);
    let (f5_peak, f5_at) = peak(&run.f5);
    Summary {
        params: p.source.clone(),
        trajectory: tr.source.clone(),
        samples: n,
        duration_s: tr.t[n - 1] - tr.t[0],
        entry_t_s: times.entry_t_s,
        exit_t_s: times.exit_t_s,
        h_max_m: h_max,
        h_max_t_s: tr.t[h_at],
        f1_bekker_peak_n: b_peak,
        f1_bekker_peak_t_s: tr.t[b_at],
        f1_empirical_k: k_emp,
        f1_empirical_peak_n: e_peak,
        f1_empirical_peak_t_s: tr.t[e_at],
        f3_final_n: f3_final,
        mass_final_kg: run.mass[n - 1],
        f4_peak_n: f4_peak,
        f4_peak_t_s: tr.t[f4_at],
        f5_peak_n: f5_peak,
        f5_peak_t_s: tr.t[f5_at],
        k_p: p.k_p,
        area_m2: outline,
        volume_m3: volume,
        payload_check_n: check,
        payload_check_rel_diff: rel,
        payload_check_rel_tolerance: p.payload_rel_tolerance,
        payload_check_ok: rel.abs() <= p.payload_rel_tolerance,
        phases: times.phases,
    }
}

/// Largest value and its first index.
fn peak(v: &[Real]) -> (Real, usize) {
    let mut best = (Real::NEG_INFINITY, 0);
    for (k, &x) in v.iter().enumerate() {
        if x > best.0 {
            best = (x, k);
        }
    }
    best
}

/// Area of the closed outline: the edge path from where it enters the pile to where
/// it leaves (crossings interpolated), then back along the pile surface (toe and
/// crest corners included), by the shoelace formula. Positive when the path runs
/// forward below the surface.
pub fn outline_area(p: &Params, tr: &Trajectory, first: usize, last: usize) -> Real {
    let n = tr.len();
    let gap = |k: usize| p.surface(tr.x[k]) - tr.z[k];
    let crossing = |a: usize, b: usize| -> (Real, Real) {
        let (ga, gb) = (gap(a), gap(b));
        let s = if ga == gb { 0.0 } else { ga / (ga - gb) };
        (
            tr.x[a] + s * (tr.x[b] - tr.x[a]),
            tr.z[a] + s * (tr.z[b] - tr.z[a]),
        )
    };
    let mut poly: Vec<(Real, Real)> = Vec::new();
    if first > 0 && tr.x[first - 1] >= 0.0 {
        poly.push(crossing(first - 1, first));
    } else if first > 0 {
        poly.push((tr.x[first - 1], tr.z[first - 1]));
    }
    poly.extend((first..=last).map(|k| (tr.x[k], tr.z[k])));
    if last + 1 < n {
        poly.push(crossing(last, last + 1));
    }
    // Back along the surface from the exit x to the entry x.
    let (x_end, x_start) = (poly[poly.len() - 1].0, poly[0].0);
    poly.push((x_end, p.surface(x_end)));
    let corners = if x_end >= x_start {
        [p.pile_depth, 0.0]
    } else {
        [0.0, p.pile_depth]
    };
    for corner in corners {
        if (x_start.min(x_end)..x_start.max(x_end)).contains(&corner) && corner != x_end {
            poly.push((corner, p.surface(corner)));
        }
    }
    poly.push((x_start, p.surface(x_start)));
    let mut twice = 0.0;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        twice += a.0 * b.1 - b.0 * a.1;
    }
    0.5 * twice
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn the_outline_of_the_default_path_is_a_sixth_of_the_box() {
        // Area between z = h_p x / l_p and z = h_p (x / l_p)^2 over 0..l_p:
        // h_p l_p (1/2 - 1/3) = h_p l_p / 6 = 3 * 1.5 / 6 = 0.75 m^2.
        let p = Params::default_params().unwrap();
        let tr = Trajectory::default_for(&p);
        let a = outline_area(&p, &tr, 1, tr.len() - 2);
        assert_relative_eq!(a, 0.75, max_relative = 1e-6);
    }
}
