//! `loadercal sweep`: the whole N x N grid of cylinder extensions through a model,
//! a check a user can run and the benchmark entry point.
//!
//! The grid and its statistics are [`crate::analysis::sweep`]'s; this file reads
//! the flags and prints.

use std::process::ExitCode;

use crate::analysis::sweep::{Summary, sweep};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::machine::Machine;
use crate::model::{ModelKind, Options};
use crate::output::{Format, print_stdout, to_json};

/// Evaluate the whole N x N grid of extensions over both strokes.
///
/// Prints how many grid points are reachable (strokes, assembly, dump/rollback
/// stops) and the min, max and mean over them of the bucket angle theta_bkt (deg,
/// 0 = flat, + = curl), the total lift force (N, all lift cylinders) and the tilt
/// force (N), without external load. Cylinder forces are positive when pushing.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Grid points per stroke (2 <= N <= 4000): point i is i/(N-1) of the stroke.
    /// Default 1600.
    #[arg(long, value_name = "N", default_value_t = 1600)]
    pub n: usize,
    /// The model: `analytical` (closed-form triangles, body-by-body statics) or
    /// `numerical` (Newton constraint solver, virtual work). Default analytical.
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    #[command(flatten)]
    pub masses: crate::cmd::MinorMassArgs,
    /// Output format: a readable table with units, or JSON. Default text.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn text(m: &Machine, s: &Summary) -> String {
    let mut t = format!("machine: {}\n", m.name);
    t += &format!(
        "model: {} (minor masses {})\n",
        s.model.name(),
        if s.minor_masses { "on" } else { "off" }
    );
    t += &format!(
        "grid: {n} x {n} (L1ex 0 .. {} m, L2ex 0 .. {} m), no external load\n",
        m.lift.stroke,
        m.tilt.stroke,
        n = s.n
    );
    t += &format!("reachable: {} of {} grid points\n", s.reachable, s.points);
    t += &format!(
        "{:<28} {:>14} {:>14} {:>14}\n",
        "quantity", "min", "max", "mean"
    );
    for (name, st, prec) in [
        ("bucket angle theta_bkt [deg]", s.theta_bkt_deg, 4),
        ("lift force, total [N]", s.lift_total_n, 2),
        ("tilt force [N]", s.tilt_n, 2),
    ] {
        t += &format!(
            "{name:<28} {:>14.prec$} {:>14.prec$} {:>14.prec$}\n",
            st.min, st.max, st.mean
        );
    }
    t
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    crate::limits::grid(args.n, crate::limits::MAX_SWEEP_N, "--n")?;
    let m = load_machine(g)?;
    let opts = Options {
        minor_masses: args.masses.on(),
    };
    let s = sweep(&m, args.model, opts, args.n)?;
    match args.format {
        Format::Json => print_stdout(&to_json(&s))?,
        Format::Text => print_stdout(&text(&m, &s))?,
    }
    Ok(ExitCode::SUCCESS)
}
