//! `loadercal compare-models`: the thesis's comparison of the analytical and the
//! numerical model (docs/model.md §8) as figures (PNG + SVG), the data of each figure as
//! CSV, and a summary of the largest differences on stdout.

use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::analysis::compare::{self, Comparison, Difference, Plan};
use crate::analysis::compare_summary::{Out, differences_csv, text};
use crate::cli::Global;
use crate::cmd::load_machine;
use crate::console::Finished;
use crate::machine::Machine;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot;
use crate::plot::compare::Figure;

/// Analytical vs numerical model: comparison figures, their data and a summary.
///
/// Figures: boom angle of both models over L1ex and their difference; the bucket
/// angle over the (L1ex, L2ex) grid with the unreachable region masked, and the
/// difference surface; the lift force over L1ex at a fixed L2ex; the tilt force over
/// L2ex at three fixed L1ex. Forces compare the analytical model (weightless link and
/// cylinders) with the numerical model without (same physics) and with the link and
/// cylinder masses. No external load. Each figure is written as PNG and SVG with a
/// CSV of its data (m, deg, N) into the output folder; existing files there are replaced.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Grid points per stroke (2 <= N <= 800) for the curves and for each axis of the
    /// surfaces (N x N). Default 200; the full 1600 x 1600 grid is `sweep`'s job.
    #[arg(long, value_name = "N", default_value_t = 200)]
    pub n: usize,
    /// Tilt extension L2ex in m at which the lift force is plotted over L1ex. Default 0.5.
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M",
        default_value_t = 0.5,
        allow_negative_numbers = true
    )]
    pub l2ex_fixed: f64,
    /// Lift extensions L1ex in m (comma separated) at which the tilt force is plotted
    /// over L2ex. Default 0.2,0.44,0.7.
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M,M,M",
        value_delimiter = ',',
        default_values_t = [0.2, 0.44, 0.7],
        allow_negative_numbers = true
    )]
    pub l1ex_fixed: Vec<f64>,
    /// Output folder for the figures and CSVs. Default reports/compare-models/.
    #[arg(long, value_name = "DIR", default_value = "reports/compare-models")]
    pub out: PathBuf,
    /// Summary format on stdout: a readable table with units, or JSON. Default text.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn check_plan(m: &Machine, args: &Args) -> anyhow::Result<Plan> {
    crate::limits::grid(args.n, crate::limits::MAX_COMPARE_N, "--n")?;
    if !(args.l2ex_fixed.is_finite() && (0.0..=m.tilt.stroke).contains(&args.l2ex_fixed)) {
        bail!(
            "--l2ex-fixed {}: expected a tilt extension in m within [0, {}]",
            args.l2ex_fixed,
            m.tilt.stroke
        );
    }
    if args.l1ex_fixed.is_empty() {
        bail!("--l1ex-fixed: expected at least one lift extension in m");
    }
    for &x in &args.l1ex_fixed {
        if !(x.is_finite() && (0.0..=m.lift.stroke).contains(&x)) {
            bail!(
                "--l1ex-fixed {x}: expected lift extensions in m within [0, {}]",
                m.lift.stroke
            );
        }
    }
    Ok(Plan {
        n: args.n,
        l2ex_fixed: args.l2ex_fixed,
        l1ex_fixed: args.l1ex_fixed.clone(),
    })
}

fn write(out: &Path, name: &str, text: &str, files: &mut Vec<PathBuf>) -> anyhow::Result<()> {
    let p = out.join(name);
    write_atomic(&p, text.as_bytes())?;
    files.push(p);
    Ok(())
}

/// Writes every CSV and figure of `c` into `out`; returns the files in a fixed order.
pub fn write_all(m: &Machine, c: &Comparison, out: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    write(out, "boom-angle.csv", &c.boom_csv(), &mut files)?;
    write(out, "bucket-angle.csv", &c.bucket_csv(), &mut files)?;
    write(out, "lift-force.csv", &c.lift_csv(), &mut files)?;
    write(out, "tilt-force.csv", &c.tilt_csv(), &mut files)?;
    write(
        out,
        "differences.csv",
        &differences_csv(&c.differences()),
        &mut files,
    )?;
    for (stem, fig) in plot::compare::figures(c, m) {
        let stem = out.join(stem);
        let written = match &fig {
            Figure::Line(chart) => plot::render(chart, &stem),
            Figure::Heat(map) => plot::render(map, &stem),
        }
        .with_context(|| format!("failed to draw the figure '{}'", stem.display()))?;
        files.extend(written);
    }
    Ok(files)
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Vec<Difference>>> {
    let m = load_machine(g)?;
    let plan = check_plan(&m, args)?;
    let c = compare::compare(&m, &plan)?;
    let files = write_all(&m, &c, &args.out)?;
    match args.format {
        Format::Json => print_stdout(&to_json(&Out::new(&m, &c, &files)))?,
        Format::Text => print_stdout(&text(&m, &c, &files))?,
    }
    Ok(Finished::ok(c.differences()))
}
