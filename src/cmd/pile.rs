//! `loadercal pile`: the work-pile digging-force simulation (docs/model.md §15). Loads the
//! parameters and the edge trajectory, runs [`crate::analysis::pile::simulate`], and
//! writes the series (CSV), the figures (PNG + SVG) and a summary (text or JSON).

use std::fmt::Write as _;
use std::path::PathBuf;

use serde::Serialize;

use crate::analysis::pile::{self, Params, Run, Summary, Trajectory};
use crate::cli::Global;
use crate::console::Finished;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot;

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
    files.extend(plot::pile::figures(&params, &run, &args.out)?);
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
