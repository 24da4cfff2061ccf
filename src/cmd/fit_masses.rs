//! `loadercal fit-masses LOG...`: correct the model's masses and centres of gravity
//! by least squares from steady-state windows of empty-bucket logs (docs/model.md §12).
//!
//! Plan: read every log (map, calibration) -> steady windows averaged into samples ->
//! regression from the model (link and cylinder masses included) -> unbounded fit
//! (SVD, identifiability) and bounded fit (QP, clarabel) -> corrected machine file,
//! before/after residuals, parameter table, figure.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{Context, bail};

use crate::calibrate::masses::{
    self, Bounds, Param, Regression, ResidualStats, Sample, WindowRules, WindowSample,
};
use crate::cli::Global;
use crate::cmd::{LogArgs, SteadyArgs, load_machine};
use crate::console::Finished;
use crate::machine::Machine;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json, write_atomic, write_toml};
use crate::plot::{self, LineChart, Panel, Series};

/// Fit masses and centres of gravity to steady-state cylinder forces.
///
/// Takes one or more empty-bucket logs (lift and tilt sweeps together: the more
/// different poses, the more the data can identify), finds their still windows
/// (as `validate` does) and fits the chosen bodies' parameters so that the model's
/// cylinder forces (link and cylinder masses included) match the measured ones.
/// Bodies are fitted by mass and first moment (mass x CoG, kg m, body frame); the
/// boom turns about the fixed pin O, so only its first moment shows in the cylinder
/// forces: its mass is held at nominal and its CoG follows from the first moment.
/// Parameters the data cannot identify are held at nominal and named. The bounded
/// fit (masses positive, CoGs in a box around nominal, corrections within
/// tolerances) is a quadratic program (clarabel); the unbounded one is solved by SVD
/// too, and the two must agree when no bound is active.
///
/// Writes the corrected machine (same schema; a new file, the nominal is never
/// overwritten) and, in --report-dir, residuals.png/.svg, windows.csv, params.csv,
/// summary.json.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Logs (.xlsx, .xls, .ods, .csv, .lvm, .tdms) with steady-state windows.
    #[arg(value_name = "LOG", required = true)]
    pub logs: Vec<PathBuf>,
    #[command(flatten)]
    pub log: LogArgs,
    #[command(flatten)]
    pub steady: SteadyArgs,
    /// The corrected machine file to write (TOML, schema 1).
    #[arg(long, value_name = "CORRECTED.toml")]
    pub out: PathBuf,
    /// Overwrite --out if it exists (never the nominal machine).
    #[arg(long)]
    pub force: bool,
    /// Bodies to fit, comma separated: boom, bellcrank, bucket, minor (one scale on
    /// the link and cylinder masses together), offsets (constant offsets of the
    /// measured lift and tilt forces, reported, not written into the machine).
    #[arg(
        long,
        value_name = "LIST",
        value_delimiter = ',',
        default_value = "bucket"
    )]
    pub params: Vec<String>,
    /// The model the regression is built from (both carry the link and cylinder masses).
    #[arg(long, value_enum, default_value_t = ModelKind::Analytical)]
    pub model: ModelKind,
    /// Largest mass correction, as a fraction of the nominal mass.
    #[arg(value_parser = crate::limits::finite, long, value_name = "FRACTION", default_value_t = 0.3)]
    pub mass_tolerance: f64,
    /// Half-width, in m, of the box around the nominal CoG (each body-frame axis).
    #[arg(value_parser = crate::limits::finite, long, value_name = "M", default_value_t = 0.2)]
    pub cog_box: f64,
    /// Smallest standard error, in N, given to a window's mean force (sensor resolution).
    #[arg(value_parser = crate::limits::finite, long, value_name = "N", default_value_t = 50.0)]
    pub sigma_floor: f64,
    /// Folder for the report (figure, tables, JSON). Default: reports/fit-masses/<out stem>/.
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Output format of the summary on stdout.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

/// One parameter row of the result.
#[derive(Debug, serde::Serialize)]
struct ParamOut {
    name: &'static str,
    unit: &'static str,
    nominal: f64,
    fitted: f64,
    correction: f64,
    /// Standard error of the unbounded estimate (same unit).
    std_error: f64,
    unbounded: f64,
}

#[derive(Debug, serde::Serialize)]
struct HeldOut {
    name: &'static str,
    reason: String,
    would_identify: &'static str,
}

#[derive(Debug, serde::Serialize)]
struct WindowOut {
    log: String,
    start_s: f64,
    end_s: f64,
    samples: usize,
    l1ex_m: f64,
    l2ex_m: f64,
    lift_total_n: f64,
    tilt_n: f64,
    excluded: bool,
    lift_residual_before_n: Option<f64>,
    lift_residual_after_n: Option<f64>,
    tilt_residual_before_n: Option<f64>,
    tilt_residual_after_n: Option<f64>,
}

#[derive(Debug, serde::Serialize)]
struct Summary {
    nominal_machine: String,
    corrected_machine: String,
    model: ModelKind,
    windows_used: usize,
    windows_excluded: usize,
    distinct_poses: usize,
    parameterisation: &'static str,
    params: Vec<ParamOut>,
    held: Vec<HeldOut>,
    rank: usize,
    condition_number: f64,
    /// Residual std of the weighted rows (1 = as large as the measurement uncertainty).
    weighted_residual_sigma: f64,
    correlations: Vec<Vec<f64>>,
    bounds_active: usize,
    /// Largest |bounded - unbounded| / (std error) over the parameters.
    bounded_vs_unbounded_max_se: f64,
    before: ResidualStats,
    after: ResidualStats,
    offsets_n: Vec<(String, f64)>,
    windows: Vec<WindowOut>,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<masses::ResidualStats>> {
    let nominal = load_machine(g)?;
    let params = parse_params(&args.params)?;
    crate::output::check_toml_name(&args.out)?;
    crate::input::distinct(&args.logs, "log")?;
    // The machine is an input: never the output (also through a link).
    crate::output::refuse_input(&args.out)?;
    if args.out.exists() && !args.force {
        bail!(
            "{} exists already; pass --force to overwrite it",
            args.out.display()
        );
    }

    // Windows from every log.
    let rules = WindowRules {
        steady: args.steady.steady(),
        max_extension_rate: args.steady.max_extension_rate,
        max_pressure_rate: args.steady.max_pressure_rate_pa(),
        min_l1ex: args.steady.min_l1ex,
        sigma_floor_n: args.sigma_floor,
    };
    let mut windows: Vec<(String, WindowSample)> = Vec::new();
    for log in &args.logs {
        let cal = args.log.load(log, &nominal, g)?;
        let [plp, plr, ptp, ptr] = cal.pressures()?;
        let arrays = crate::analysis::steady::Samples {
            time: &cal.time,
            l1ex: &cal.l1ex,
            l2ex: &cal.l2ex,
            p_lift_piston: plp,
            p_lift_rod: plr,
            p_tilt_piston: ptp,
            p_tilt_rod: ptr,
        };
        let found = masses::window_samples(&nominal, &arrays, &rules)
            .with_context(|| format!("{}", log.display()))?;
        if found.is_empty() && !g.quiet {
            crate::message!(
                "loadercal: warning: {}: no steady-state window found",
                log.display()
            );
        }
        windows.extend(found.into_iter().map(|w| (log.display().to_string(), w)));
    }
    let used: Vec<&(String, WindowSample)> = windows.iter().filter(|(_, w)| !w.excluded).collect();
    let samples: Vec<Sample> = used.iter().map(|(_, w)| w.sample).collect();
    let poses = distinct_poses(&samples, 0.005);
    if samples.is_empty() {
        bail!(
            "no steady-state window above L1ex {} m in {} log(s): fit-masses needs still periods at many poses",
            args.steady.min_l1ex,
            args.logs.len()
        );
    }
    if poses < 2 {
        let s = samples[0];
        bail!(
            "all {} steady-state windows are at one pose (L1ex {:.4} m, L2ex {:.4} m): the cylinder forces at one pose cannot separate masses from centres of gravity; record windows over many poses (a lift sweep and a tilt sweep)",
            samples.len(),
            s.l1ex,
            s.l2ex
        );
    }

    let reg = masses::build(&nominal, args.model, &samples, &params)?;
    let fit = masses::solve_unbounded(&reg);
    if fit.fitted.is_empty() {
        bail!(
            "the data identify none of {}: {}",
            args.params.join(","),
            fit.held
                .iter()
                .map(|p| format!("{} needs {}", p.name(), p.hint()))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    let bounds = Bounds {
        mass_fraction: args.mass_tolerance,
        cog_box_m: args.cog_box,
        ..Bounds::default()
    };
    let bounded =
        masses::solve_bounded(&nominal, &reg, &fit, &bounds).map_err(anyhow::Error::msg)?;
    let max_se = fit
        .corrections
        .iter()
        .zip(&bounded.corrections)
        .zip(&fit.std_errors)
        .map(|((u, b), se)| (u - b).abs() / se.max(1e-12))
        .fold(0.0, f64::max);
    if bounded.active == 0 && max_se > 1e-3 && !g.quiet {
        crate::message!(
            "loadercal: warning: no bound is active but the bounded and unbounded fits differ by {max_se:.3} standard errors"
        );
    }

    let values: Vec<f64> = fit
        .fitted
        .iter()
        .zip(&bounded.corrections)
        .map(|(p, c)| masses::nominal(&nominal, *p) + c)
        .collect();
    let mut corrected = masses::corrected_machine(&nominal, &fit.fitted, &values);
    corrected.raw.name = format!("{} (mass-corrected by loadercal fit-masses)", nominal.name);
    corrected.name = corrected.raw.name.clone();
    let nominal_name = g
        .machine
        .as_ref()
        .map(|p| p.display().to_string())
        .unwrap_or_else(|| crate::machine::REFERENCE_PATH.to_string());
    // The corrected file must load as a valid machine.
    let text = format!(
        "# Machine corrected by `loadercal fit-masses` from {} steady-state windows of {}\n# nominal machine: {}; fitted: {}; held at nominal: {}\n{}",
        samples.len(),
        args.logs
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .join(", "),
        nominal_name,
        fit.fitted
            .iter()
            .map(|p| p.name())
            .collect::<Vec<_>>()
            .join(", "),
        if fit.held.is_empty() {
            "none".to_string()
        } else {
            fit.held
                .iter()
                .map(|p| p.name())
                .collect::<Vec<_>>()
                .join(", ")
        },
        corrected.to_toml()
    );
    Machine::from_toml_str(&text, &args.out.display().to_string())
        .context("the corrected machine does not validate (a bound too loose?)")?;

    let before = masses::residual_stats(&reg, &reg.residual0);
    let after_res = masses::residual_after(&reg, &fit.fitted, &bounded.corrections);
    let after = masses::residual_stats(&reg, &after_res);
    let summary = summarise(
        &nominal,
        &nominal_name,
        args,
        &reg,
        &fit,
        &bounded,
        max_se,
        &windows,
        &after_res,
        before,
        after,
        poses,
    );

    // Write: the machine, then the report.
    write_toml(&args.out, &text, args.force)?;
    let dir = args.report_dir.clone().unwrap_or_else(|| {
        PathBuf::from("reports/fit-masses").join(args.out.file_stem().unwrap_or_default())
    });
    write_report(&dir, &summary)?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {} and the report in {}",
            args.out.display(),
            dir.display()
        );
    }
    match args.format {
        Format::Json => print_stdout(&to_json(&summary))?,
        Format::Text => print_stdout(&summary_text(&summary))?,
    }
    Ok(Finished::ok(summary.after))
}

fn parse_params(list: &[String]) -> anyhow::Result<Vec<Param>> {
    let mut out: Vec<Param> = Vec::new();
    for body in list {
        let body = body.trim();
        let Some(ps) = Param::of_body(body) else {
            bail!(
                "--params: unknown body \"{body}\" (expected one of {})",
                masses::BODIES.join(", ")
            );
        };
        for p in ps {
            if !out.contains(p) {
                out.push(*p);
            }
        }
    }
    out.sort();
    Ok(out)
}

/// Number of distinct poses: samples closer than `tol` (m) in both extensions are one.
fn distinct_poses(samples: &[Sample], tol: f64) -> usize {
    let mut reps: Vec<(f64, f64)> = Vec::new();
    for s in samples {
        if !reps
            .iter()
            .any(|(a, b)| (a - s.l1ex).abs() < tol && (b - s.l2ex).abs() < tol)
        {
            reps.push((s.l1ex, s.l2ex));
        }
    }
    reps.len()
}

#[allow(clippy::too_many_arguments)]
fn summarise(
    nominal: &Machine,
    nominal_name: &str,
    args: &Args,
    reg: &Regression,
    fit: &masses::Fit,
    bounded: &masses::BoundedFit,
    max_se: f64,
    windows: &[(String, WindowSample)],
    after_res: &nalgebra::DVector<f64>,
    before: ResidualStats,
    after: ResidualStats,
    poses: usize,
) -> Summary {
    let params: Vec<ParamOut> = fit
        .fitted
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let nom = masses::nominal(nominal, *p);
            ParamOut {
                name: p.name(),
                unit: p.unit(),
                nominal: nom,
                fitted: nom + bounded.corrections[i],
                correction: bounded.corrections[i],
                std_error: fit.std_errors[i],
                unbounded: nom + fit.corrections[i],
            }
        })
        .collect();
    let held = fit
        .held
        .iter()
        .map(|p| HeldOut {
            name: p.name(),
            reason: "not identifiable from these windows (aliased with the fitted parameters or without effect on the cylinder forces); held at nominal".into(),
            would_identify: p.hint(),
        })
        .collect();
    let offsets_n = params
        .iter()
        .filter(|p| p.unit == "N")
        .map(|p| (p.name.to_string(), p.fitted))
        .collect();
    // Residuals per window row (N), before and after.
    let mut rows_out = Vec::new();
    let mut used_idx = 0usize;
    for (log, w) in windows {
        let mut wo = WindowOut {
            log: log.clone(),
            start_s: w.start_s,
            end_s: w.end_s,
            samples: w.samples,
            l1ex_m: w.sample.l1ex,
            l2ex_m: w.sample.l2ex,
            lift_total_n: w.sample.lift_total.unwrap_or(f64::NAN),
            tilt_n: w.sample.tilt.unwrap_or(f64::NAN),
            excluded: w.excluded,
            lift_residual_before_n: None,
            lift_residual_after_n: None,
            tilt_residual_before_n: None,
            tilt_residual_after_n: None,
        };
        if !w.excluded {
            for (r, &(i, lift)) in reg.rows.iter().enumerate() {
                if i != used_idx {
                    continue;
                }
                let (b, a) = (
                    reg.residual0[r] / reg.weights[r],
                    after_res[r] / reg.weights[r],
                );
                if lift {
                    wo.lift_residual_before_n = Some(b);
                    wo.lift_residual_after_n = Some(a);
                } else {
                    wo.tilt_residual_before_n = Some(b);
                    wo.tilt_residual_after_n = Some(a);
                }
            }
            used_idx += 1;
        }
        rows_out.push(wo);
    }
    Summary {
        nominal_machine: nominal_name.to_string(),
        corrected_machine: args.out.display().to_string(),
        model: args.model,
        windows_used: used_idx,
        windows_excluded: windows.len() - used_idx,
        distinct_poses: poses,
        parameterisation: "mass and first moment (mass x CoG in the body frame, kg m) per body; the boom by its first moments only (it turns about the fixed pin O), its mass held at nominal",
        params,
        held,
        rank: fit.rank,
        condition_number: fit.condition,
        weighted_residual_sigma: fit.sigma,
        correlations: fit.correlations.clone(),
        bounds_active: bounded.active,
        bounded_vs_unbounded_max_se: max_se,
        before,
        after,
        offsets_n,
        windows: rows_out,
    }
}

fn summary_text(s: &Summary) -> String {
    let mut t = String::new();
    let _ = writeln!(t, "nominal machine: {}", s.nominal_machine);
    let _ = writeln!(t, "corrected machine: {}", s.corrected_machine);
    let _ = writeln!(
        t,
        "windows: {} used, {} excluded (L1ex below the ground-contact limit); {} distinct poses; model {} with link and cylinder masses",
        s.windows_used,
        s.windows_excluded,
        s.distinct_poses,
        s.model.name()
    );
    let _ = writeln!(t, "parameterisation: {}", s.parameterisation);
    let _ = writeln!(
        t,
        "rank {}, condition number {:.3e}, weighted residual sigma {:.3}, bounds active {}\n",
        s.rank, s.condition_number, s.weighted_residual_sigma, s.bounds_active
    );
    let _ = writeln!(
        t,
        "{:<26} {:>6} {:>12} {:>12} {:>12} {:>12}",
        "parameter", "unit", "nominal", "fitted", "correction", "std error"
    );
    for p in &s.params {
        let _ = writeln!(
            t,
            "{:<26} {:>6} {:>12.3} {:>12.3} {:>12.3} {:>12.3}",
            p.name, p.unit, p.nominal, p.fitted, p.correction, p.std_error
        );
    }
    for h in &s.held {
        let _ = writeln!(
            t,
            "held at nominal: {} ({}); would need {}",
            h.name, h.reason, h.would_identify
        );
    }
    let _ = writeln!(
        t,
        "\nresiduals (measured - model)   lift RMS [N]  lift max [N]  tilt RMS [N]  tilt max [N]"
    );
    for (name, r) in [
        ("before (nominal)", &s.before),
        ("after (corrected)", &s.after),
    ] {
        let _ = writeln!(
            t,
            "{:<30} {:>12.1} {:>13.1} {:>13.1} {:>13.1}",
            name, r.lift_rms_n, r.lift_max_abs_n, r.tilt_rms_n, r.tilt_max_abs_n
        );
    }
    t
}

fn titled(title: &str, x: &str, y: &str, series: Vec<Series>) -> Panel {
    Panel {
        title: Some(title.to_string()),
        ..Panel::new(x, y, series)
    }
}

fn write_report(dir: &Path, s: &Summary) -> anyhow::Result<()> {
    write_atomic(&dir.join("summary.json"), to_json(s).as_bytes())?;
    let mut csv = String::from("parameter,unit,nominal,fitted,correction,std_error,unbounded\n");
    for p in &s.params {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{}",
            p.name, p.unit, p.nominal, p.fitted, p.correction, p.std_error, p.unbounded
        );
    }
    for h in &s.held {
        let _ = writeln!(csv, "{},held at nominal,,,,,", h.name);
    }
    write_atomic(&dir.join("params.csv"), csv.as_bytes())?;
    let mut w = String::from(
        "log,start [s],end [s],samples,l1ex [m],l2ex [m],lift_total [N],tilt [N],excluded,lift residual before [N],lift residual after [N],tilt residual before [N],tilt residual after [N]\n",
    );
    let opt = |v: Option<f64>| v.map(|x| format!("{x}")).unwrap_or_default();
    for r in &s.windows {
        let _ = writeln!(
            w,
            "{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.log,
            r.start_s,
            r.end_s,
            r.samples,
            r.l1ex_m,
            r.l2ex_m,
            r.lift_total_n,
            r.tilt_n,
            r.excluded,
            opt(r.lift_residual_before_n),
            opt(r.lift_residual_after_n),
            opt(r.tilt_residual_before_n),
            opt(r.tilt_residual_after_n)
        );
    }
    write_atomic(&dir.join("windows.csv"), w.as_bytes())?;

    let pts = |f: &dyn Fn(&WindowOut) -> Option<(f64, f64)>| -> Vec<(f64, f64)> {
        s.windows.iter().filter_map(f).collect()
    };
    let kn = 1e-3;
    let lift = titled(
        "lift force residual over the lift extension",
        "lift extension L1ex [m]",
        "measured - model, total [kN]",
        vec![
            Series::points(
                "before (nominal)",
                pts(&|r| r.lift_residual_before_n.map(|v| (r.l1ex_m, v * kn))),
            ),
            Series::points(
                "after (corrected)",
                pts(&|r| r.lift_residual_after_n.map(|v| (r.l1ex_m, v * kn))),
            ),
        ],
    );
    let tilt = titled(
        "tilt force residual over the tilt extension",
        "tilt extension L2ex [m]",
        "measured - model [kN]",
        vec![
            Series::points(
                "before (nominal)",
                pts(&|r| r.tilt_residual_before_n.map(|v| (r.l2ex_m, v * kn))),
            ),
            Series::points(
                "after (corrected)",
                pts(&|r| r.tilt_residual_after_n.map(|v| (r.l2ex_m, v * kn))),
            ),
        ],
    );
    let chart = LineChart::stacked(
        "fit-masses: steady-state force residuals before and after",
        vec![lift, tilt],
    );
    plot::render(&chart, &dir.join("residuals"))?;
    Ok(())
}
