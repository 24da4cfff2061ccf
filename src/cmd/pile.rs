//! `loadercal pile`: the work-pile digging-force simulation (docs/model.md §15). Loads the
//! parameters and the edge trajectory, runs [`crate::analysis::pile::simulate`], and
//! writes the series (CSV), the figures (PNG + SVG) and a summary (text or JSON).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde::Serialize;

use crate::analysis::pile::{self, Params, Phase, Run, Summary, Trajectory};
use crate::cli::Global;
use crate::console::Finished;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot::{self, Legend, LineChart, Panel, Series, SeriesStyle};

/// Work-pile digging forces along a bucket-edge path (docs/model.md §15).
///
/// The edge moves through a linear pile (toe at x = 0, crest at (l_p, h_p), level
/// top beyond). Per sample: sinkage depth H, F1 penetration (Bekker, and the
/// empirical K cos(kappa) rho H S g with K tuned to Bekker's peak), F3 = M(t) g,
/// F4 floor friction while the material slides, F5 passive pressure (Coulomb K_p),
/// and the phase (crowding, filling, rollback). Checks the payload: the area between
/// the pile surface and the edge path x width x rho x g against F3 at the end.
///
/// Writes <OUT>/pile-simulation.csv and the figures pile-path, pile-sinkage,
/// pile-f1, pile-f3, pile-f4, pile-f5, pile-forces (.png and .svg). Exit status 1
/// when the payload check fails its tolerance, 2 for bad parameters or trajectory.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Pile parameters (TOML, the layout of calibrations/pile-default.toml, units in
    /// the key names); keys given replace those of the bundled defaults (the thesis's
    /// table; print them with --show-defaults). Default: the bundled file.
    #[arg(long, value_name = "FILE")]
    pub params: Option<PathBuf>,
    /// Edge path: CSV with a header naming `t`, `x`, `z`, `tilt`, each with its unit
    /// in brackets (e.g. `t [s]`, `x [m]`, `z [mm]`, `tilt [rad]` or `tilt [deg]`);
    /// x from the pile toe, z above the ground, tilt = bucket floor to the ground.
    /// Default: the parabola z = h_p (x / l_p)^2 from toe to crest at the constant
    /// speed, with the linear tilt ramp, sampled every 1 ms (the parameters' values).
    #[arg(long, value_name = "CSV")]
    pub trajectory: Option<PathBuf>,
    /// Output folder for the CSV and the figures.
    #[arg(long, value_name = "DIR", default_value = "reports/pile")]
    pub out: PathBuf,
    /// Print the bundled default parameter file (TOML, with units and sources) and exit.
    #[arg(long)]
    pub show_defaults: bool,
    /// Summary on stdout: text (default) or json (SI units; keys carry them).
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// The JSON summary: the model's numbers and the files written.
#[derive(Serialize)]
struct JsonOut<'a> {
    #[serde(flatten)]
    summary: &'a Summary,
    files: Vec<String>,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Option<pile::Summary>>> {
    if args.show_defaults {
        print_stdout(pile::DEFAULT_TOML)?;
        return Ok(Finished::ok(None));
    }
    let params = Params::load(args.params.as_deref())?;
    let traj = match &args.trajectory {
        None => Trajectory::default_for(&params),
        Some(path) => {
            let file = path.display().to_string();
            let text = crate::input::read_text(path, "the trajectory")?;
            Trajectory::from_csv(&text, &file)?
        }
    };
    let run = pile::simulate(&params, &traj)?;
    let mut files = Vec::new();
    let csv_path = args.out.join("pile-simulation.csv");
    write_atomic(&csv_path, series_csv(&run).as_bytes())?;
    files.push(csv_path);
    files.extend(figures(&params, &run, &args.out)?);
    let s = &run.summary;
    match args.format {
        Format::Json => {
            let names = files.iter().map(|p| p.display().to_string()).collect();
            print_stdout(&to_json(&JsonOut {
                summary: s,
                files: names,
            }))?;
        }
        Format::Text => print_stdout(&text_summary(&params, s))?,
    }
    if !g.quiet {
        for f in &files {
            crate::message!("wrote {}", f.display());
        }
    }
    if !s.payload_check_ok {
        crate::message!(
            "loadercal: payload check failed: F3 at the end {:.1} N differs from area x width x rho x g {:.1} N by {:.3e} \
             (tolerance {})",
            s.f3_final_n,
            s.payload_check_n,
            s.payload_check_rel_diff,
            s.payload_check_rel_tolerance
        );
    }
    let exit = if s.payload_check_ok { 0 } else { 1 };
    Ok(Finished {
        exit,
        result: Some(run.summary),
    })
}

/// The per-sample series as CSV (headers with units).
pub fn series_csv(r: &Run) -> String {
    let mut s = String::from(
        "t [s],x [m],z [m],tilt [rad],surface z [m],H [m],kappa [rad],xdot [m/s],sliding,F1 Bekker [N],\
         F1 empirical [N],area [m^2],M [kg],F3 [N],F4 [N],F5 [N],phase\n",
    );
    for k in 0..r.t.len() {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.t[k],
            r.x[k],
            r.z[k],
            r.tilt[k],
            r.surface[k],
            r.h[k],
            r.kappa[k],
            r.xdot[k],
            u8::from(r.sliding[k]),
            r.f1_bekker[k],
            r.f1_empirical[k],
            r.area[k],
            r.mass[k],
            r.f3[k],
            r.f4[k],
            r.f5[k],
            r.phase[k].label()
        );
    }
    s
}

fn text_summary(p: &Params, s: &Summary) -> String {
    let kn = |v: f64| v / 1e3;
    let span = |name: &str, sp: &Option<pile::Span>| match sp {
        Some(sp) => format!("{name} {:.3} .. {:.3} s", sp.start_s, sp.end_s),
        None => format!("{name} (none)"),
    };
    let mut t = String::new();
    let _ = writeln!(t, "parameters: {}", s.params);
    let _ = writeln!(
        t,
        "trajectory: {} ({} samples, {:.3} s)",
        s.trajectory, s.samples, s.duration_s
    );
    let _ = writeln!(
        t,
        "in the pile:        {:.3} .. {:.3} s",
        s.entry_t_s, s.exit_t_s
    );
    let _ = writeln!(
        t,
        "phases:             {}, {}, {}",
        span("crowding", &s.phases.crowding),
        span("filling", &s.phases.filling),
        span("rollback", &s.phases.rollback)
    );
    let _ = writeln!(
        t,
        "sinkage depth H:    max {:.4} m at t = {:.3} s",
        s.h_max_m, s.h_max_t_s
    );
    let _ = writeln!(
        t,
        "F1 Bekker:          peak {:.2} kN at t = {:.3} s",
        kn(s.f1_bekker_peak_n),
        s.f1_bekker_peak_t_s
    );
    let _ = writeln!(
        t,
        "F1 empirical:       K = {:.4} (tuned to Bekker's peak); peak {:.2} kN at t = {:.3} s",
        s.f1_empirical_k,
        kn(s.f1_empirical_peak_n),
        s.f1_empirical_peak_t_s
    );
    let _ = writeln!(
        t,
        "F3 = M g at the end: {:.2} kN (M = {:.1} kg)",
        kn(s.f3_final_n),
        s.mass_final_kg
    );
    let _ = writeln!(
        t,
        "F4 (sliding):       peak {:.2} kN at t = {:.3} s",
        kn(s.f4_peak_n),
        s.f4_peak_t_s
    );
    let _ = writeln!(
        t,
        "F5 (passive):       peak {:.2} kN at t = {:.3} s (K_p = {:.4})",
        kn(s.f5_peak_n),
        s.f5_peak_t_s,
        s.k_p
    );
    let _ = writeln!(
        t,
        "payload check:      area {:.6} m^2 x width {} m x rho {} kg/m^3 x g {} m/s^2 = {:.2} kN (volume {:.4} m^3)",
        s.area_m2,
        p.width,
        p.density,
        p.gravity,
        kn(s.payload_check_n),
        s.volume_m3
    );
    let _ = writeln!(
        t,
        "                    F3 at the end {:.2} kN: relative difference {:.3e} (tolerance {}): {}",
        kn(s.f3_final_n),
        s.payload_check_rel_diff,
        s.payload_check_rel_tolerance,
        if s.payload_check_ok { "ok" } else { "FAILED" }
    );
    t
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
            out.push(Series::line(ph.label(), pts).with_color(plot::color(ci)));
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
    Series::line("phase boundaries", pts)
        .with_style(SeriesStyle::Dashed)
        .with_color(plot::color(7))
}

fn figures(p: &Params, r: &Run, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let n = r.t.len();
    let idx = stride_indices(n);
    let pick = |v: &[f64]| -> Vec<(f64, f64)> { idx.iter().map(|&k| (r.t[k], v[k])).collect() };
    let kn = |v: &[f64]| -> Vec<f64> { v.iter().map(|x| x / 1e3).collect() };
    let time = "time t [s]";
    let mut files = Vec::new();

    // The pile and the bucket path.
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
        .with_color(plot::color(8)),
        Series::line("pile surface", surface).with_color(plot::RGBColor(90, 90, 90)),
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
                .with_color(plot::color(7)),
        );
    }
    for mut s in by_phase(r, &r.x, &r.z, &idx) {
        s.name = format!("edge path: {}", s.name);
        series.push(s);
    }
    let mut panel = Panel::new("x from the pile toe [m]", "z above the ground [m]", series);
    panel.equal_aspect = true;
    panel.legend = Legend::UpperLeft;
    let chart = LineChart::stacked("Work pile and bucket-edge path", vec![panel]);
    files.extend(plot::render(&chart, &out.join("pile-path"))?);

    // Sinkage depth.
    let mut panel = Panel::new(time, "sinkage depth H [m]", by_phase(r, &r.t, &r.h, &idx));
    panel.legend = Legend::UpperRight;
    files.extend(plot::render(
        &LineChart::stacked("Sinkage depth H over time", vec![panel]),
        &out.join("pile-sinkage"),
    )?);

    // F1.
    let f1 = vec![
        Series::line("Bekker", pick(&kn(&r.f1_bekker))),
        Series::line(
            format!("empirical, K = {:.4}", r.summary.f1_empirical_k),
            pick(&kn(&r.f1_empirical)),
        )
        .with_style(SeriesStyle::Dashed),
    ];
    let chart = LineChart::new("F1: penetration force at the tip", time, "F1 [kN]", f1);
    files.extend(plot::render(&chart, &out.join("pile-f1"))?);

    // F3 and M(t).
    let check = r.summary.payload_check_n / 1e3;
    let (t0, t1) = (r.t[0], r.t[n - 1]);
    let mut top = Panel::new(
        time,
        "F3 = M g [kN]",
        vec![
            Series::line("F3", pick(&kn(&r.f3))),
            Series::line("area x width x rho x g", vec![(t0, check), (t1, check)])
                .with_style(SeriesStyle::Dashed),
        ],
    );
    top.legend = Legend::LowerRight;
    let mut bottom = Panel::new(
        time,
        "payload M [kg]",
        vec![Series::line("M(t)", pick(&r.mass)).with_color(plot::color(2))],
    );
    bottom.legend = Legend::LowerRight;
    let chart = LineChart::stacked(
        "F3: payload weight, and the payload M(t)",
        vec![top, bottom],
    )
    .with_size((plot::SIZE.0, 820));
    files.extend(plot::render(&chart, &out.join("pile-f3"))?);

    // F4, F5.
    let chart = LineChart::new(
        "F4: friction on the bucket floor (while sliding)",
        time,
        "F4 [kN]",
        vec![Series::line("F4", pick(&kn(&r.f4)))],
    );
    files.extend(plot::render(&chart, &out.join("pile-f4"))?);
    let chart = LineChart::new(
        "F5: passive pressure ahead of the bucket",
        time,
        "F5 [kN]",
        vec![Series::line(
            format!("F5, K_p = {:.4}", p.k_p),
            pick(&kn(&r.f5)),
        )],
    );
    files.extend(plot::render(&chart, &out.join("pile-f5"))?);

    // All forces.
    let all = vec![
        Series::line("F1 Bekker", pick(&kn(&r.f1_bekker))),
        Series::line("F1 empirical", pick(&kn(&r.f1_empirical))).with_style(SeriesStyle::Dashed),
        Series::line("F3 payload", pick(&kn(&r.f3))),
        Series::line("F4 floor friction", pick(&kn(&r.f4))),
        Series::line("F5 passive", pick(&kn(&r.f5))),
    ];
    let top = all
        .iter()
        .flat_map(|s| s.points.iter().map(|q| q.1))
        .fold(0.0, f64::max);
    let mut all = all;
    all.push(phase_marks(&r.summary, top));
    let mut panel = Panel::new(time, "force [kN]", all);
    panel.legend = Legend::UpperRight;
    files.extend(plot::render(
        &LineChart::stacked("Digging forces over time", vec![panel]),
        &out.join("pile-forces"),
    )?);
    Ok(files)
}
