//! The figures of `pile` (docs/model.md §15), built from the simulation's typed result
//! ([`Run`]): the pile and the bucket-edge path with the swept material, the sinkage
//! depth, F1 (Bekker and empirical), F3 with the payload M(t), F4, F5 and all forces
//! over time with the phase boundaries. Forces in kN, lengths in m, time in s; at most
//! about 1500 points per series.

use std::path::{Path, PathBuf};

use crate::analysis::pile::{Params, Phase, Run, Summary};
use crate::plot::{Legend, LineChart, Panel, RGBColor, SIZE, Series, SeriesStyle, color, render};

const TIME: &str = "time t [s]";

/// Renders every figure into `out` (pile-path, pile-sinkage, pile-f1, pile-f3,
/// pile-f4, pile-f5, pile-forces; .png and .svg); returns the files in that order.
pub fn figures(p: &Params, r: &Run, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let s = Sampled {
        r,
        idx: stride_indices(r.t.len()),
    };
    let charts = [
        ("pile-path", path_chart(p, &s)),
        ("pile-sinkage", sinkage_chart(&s)),
        ("pile-f1", f1_chart(&s)),
        ("pile-f3", f3_chart(&s)),
        ("pile-f4", f4_chart(&s)),
        ("pile-f5", f5_chart(p, &s)),
        ("pile-forces", forces_chart(&s)),
    ];
    let mut files = Vec::new();
    for (stem, chart) in &charts {
        files.extend(render(chart, &out.join(stem))?);
    }
    Ok(files)
}

/// The run and the samples plotted.
struct Sampled<'a> {
    r: &'a Run,
    idx: Vec<usize>,
}

impl Sampled<'_> {
    /// `v` over time at the plotted samples.
    fn pick(&self, v: &[f64]) -> Vec<(f64, f64)> {
        self.idx.iter().map(|&k| (self.r.t[k], v[k])).collect()
    }
    /// A force in N over time at the plotted samples, in kN.
    fn kn(&self, v: &[f64]) -> Vec<(f64, f64)> {
        self.idx
            .iter()
            .map(|&k| (self.r.t[k], v[k] / 1e3))
            .collect()
    }
}

/// The pile and the bucket path.
fn path_chart(p: &Params, s: &Sampled) -> LineChart {
    let (r, idx) = (s.r, &s.idx);
    let (xmin, xmax) =
        r.x.iter()
            .fold((0.0f64, p.pile_depth), |(a, b), &x| (a.min(x), b.max(x)));
    let pad = 0.1 * (xmax - xmin).max(p.pile_depth);
    let surface = vec![
        (xmin - pad, 0.0),
        (0.0, 0.0),
        (p.pile_depth, p.pile_height),
        (xmax + pad, p.pile_height),
    ];
    // The swept material: below the surface, above the path, where the edge is in the pile.
    let inside: Vec<usize> = idx.iter().copied().filter(|&k| r.h[k] > 0.0).collect();
    let mut swept: Vec<(f64, f64)> = inside.iter().map(|&k| (r.x[k], r.z[k])).collect();
    swept.extend(inside.iter().rev().map(|&k| (r.x[k], r.surface[k])));
    let mut series = vec![
        Series::line(
            format!("swept material, {:.4} m²", r.summary.area_m2),
            swept,
        )
        .with_style(SeriesStyle::Filled)
        .with_color(color(8)),
        Series::line("pile surface", surface).with_color(RGBColor(90, 90, 90)),
    ];
    let outside: Vec<(f64, f64)> = idx
        .iter()
        .map(|&k| {
            if r.phase[k] == Phase::Outside {
                (r.x[k], r.z[k])
            } else {
                (f64::NAN, f64::NAN)
            }
        })
        .collect();
    if outside
        .windows(2)
        .any(|w| w[0].0.is_finite() && w[1].0.is_finite())
    {
        series.push(
            Series::line("edge outside the pile", outside)
                .with_style(SeriesStyle::Dashed)
                .with_color(color(7)),
        );
    }
    for mut ph in by_phase(r, &r.x, &r.z, idx) {
        ph.name = format!("edge path: {}", ph.name);
        series.push(ph);
    }
    let mut panel = Panel::new("x from the pile toe [m]", "z above the ground [m]", series);
    panel.equal_aspect = true;
    panel.legend = Legend::UpperLeft;
    LineChart::stacked("Work pile and bucket-edge path", vec![panel])
}

fn sinkage_chart(s: &Sampled) -> LineChart {
    let r = s.r;
    let mut panel = Panel::new(TIME, "sinkage depth H [m]", by_phase(r, &r.t, &r.h, &s.idx));
    panel.legend = Legend::UpperRight;
    LineChart::stacked("Sinkage depth H over time", vec![panel])
}

fn f1_chart(s: &Sampled) -> LineChart {
    let r = s.r;
    let f1 = vec![
        Series::line("Bekker", s.kn(&r.f1_bekker)),
        Series::line(
            format!("empirical, K = {:.4}", r.summary.f1_empirical_k),
            s.kn(&r.f1_empirical),
        )
        .with_style(SeriesStyle::Dashed),
    ];
    LineChart::new("F1: penetration force at the tip", TIME, "F1 [kN]", f1)
}

/// F3 and M(t).
fn f3_chart(s: &Sampled) -> LineChart {
    let r = s.r;
    let check = r.summary.payload_check_n / 1e3;
    let (t0, t1) = (r.t[0], r.t[r.t.len() - 1]);
    let mut top = Panel::new(
        TIME,
        "F3 = M g [kN]",
        vec![
            Series::line("F3", s.kn(&r.f3)),
            Series::line("area x width x rho x g", vec![(t0, check), (t1, check)])
                .with_style(SeriesStyle::Dashed),
        ],
    );
    top.legend = Legend::LowerRight;
    let mut bottom = Panel::new(
        TIME,
        "payload M [kg]",
        vec![Series::line("M(t)", s.pick(&r.mass)).with_color(color(2))],
    );
    bottom.legend = Legend::LowerRight;
    LineChart::stacked(
        "F3: payload weight, and the payload M(t)",
        vec![top, bottom],
    )
    .with_size((SIZE.0, 820))
}

fn f4_chart(s: &Sampled) -> LineChart {
    LineChart::new(
        "F4: friction on the bucket floor (while sliding)",
        TIME,
        "F4 [kN]",
        vec![Series::line("F4", s.kn(&s.r.f4))],
    )
}

fn f5_chart(p: &Params, s: &Sampled) -> LineChart {
    LineChart::new(
        "F5: passive pressure ahead of the bucket",
        TIME,
        "F5 [kN]",
        vec![Series::line(
            format!("F5, K_p = {:.4}", p.k_p),
            s.kn(&s.r.f5),
        )],
    )
}

/// All forces with the phase boundaries.
fn forces_chart(s: &Sampled) -> LineChart {
    let r = s.r;
    let mut all = vec![
        Series::line("F1 Bekker", s.kn(&r.f1_bekker)),
        Series::line("F1 empirical", s.kn(&r.f1_empirical)).with_style(SeriesStyle::Dashed),
        Series::line("F3 payload", s.kn(&r.f3)),
        Series::line("F4 floor friction", s.kn(&r.f4)),
        Series::line("F5 passive", s.kn(&r.f5)),
    ];
    let top = all
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .fold(0.0, f64::max);
    all.push(phase_marks(&r.summary, top));
    let mut panel = Panel::new(TIME, "force [kN]", all);
    panel.legend = Legend::UpperRight;
    LineChart::stacked("Digging forces over time", vec![panel])
}

/// At most about 1500 points per plotted series (the last sample always kept).
fn stride_indices(n: usize) -> Vec<usize> {
    let step = n.div_ceil(1500).max(1);
    let mut v: Vec<usize> = (0..n).step_by(step).collect();
    if v.last() != Some(&(n - 1)) {
        v.push(n - 1);
    }
    v
}

/// One series per phase (crowding, filling, rollback) of `y` over `xs`, each
/// including the samples just before and after it so the line has no gaps.
fn by_phase(r: &Run, xs: &[f64], y: &[f64], idx: &[usize]) -> Vec<Series> {
    let phases = [
        (Phase::Crowding, 0usize),
        (Phase::Filling, 1),
        (Phase::Rollback, 2),
    ];
    let mut out = Vec::new();
    for (ph, ci) in phases {
        let is = |j: usize| idx.get(j).is_some_and(|&k| r.phase[k] == ph);
        let mut pts: Vec<(f64, f64)> = Vec::new();
        for (j, &k) in idx.iter().enumerate() {
            if is(j) || (j > 0 && is(j - 1)) || is(j + 1) {
                pts.push((xs[k], y[k]));
            } else if pts.last().is_some_and(|p| p.0.is_finite()) {
                pts.push((f64::NAN, f64::NAN));
            }
        }
        if pts.iter().any(|p| p.0.is_finite()) {
            out.push(Series::line(ph.label(), pts).with_color(color(ci)));
        }
    }
    out
}

/// Dashed vertical lines from 0 to `top` at the phase boundaries (crowding ->
/// filling -> rollback), as one series.
fn phase_marks(s: &Summary, top: f64) -> Series {
    let ph = &s.phases;
    let mut times: Vec<f64> = [ph.filling, ph.rollback]
        .iter()
        .flatten()
        .map(|sp| sp.start_s)
        .collect();
    times.dedup();
    let mut pts = Vec::new();
    for t in times {
        pts.extend([(t, 0.0), (t, top), (f64::NAN, f64::NAN)]);
    }
    // The legend names the phases the boundaries separate, in order (text over
    // the curves would cross them).
    let names: Vec<&str> = [
        ("crowding", ph.crowding.is_some()),
        ("filling", ph.filling.is_some()),
        ("rollback", ph.rollback.is_some()),
    ]
    .into_iter()
    .filter_map(|(n, there)| there.then_some(n))
    .collect();
    let name = format!("phase boundaries ({})", names.join(" | "));
    Series::line(name, pts)
        .with_style(SeriesStyle::Dashed)
        .with_color(color(7))
}
