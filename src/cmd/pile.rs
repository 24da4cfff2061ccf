//! `loadercal pile`: the work-pile digging-force simulation (docs/model.md §15). Loads the
//! parameters and the edge trajectory, runs [`crate::analysis::pile::simulate`], and
//! writes the series (CSV), the figures (PNG + SVG) and a summary (text or JSON).

use std::path::PathBuf;

use crate::analysis::pile::outputs::{JsonOut, series_csv, text_summary};
use crate::analysis::pile::{self, Params, Trajectory};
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
