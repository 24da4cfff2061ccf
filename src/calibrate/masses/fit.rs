//! The fit-masses stage (docs/model.md §12): the steady windows of every log ->
//! samples -> regression -> unbounded (SVD) and bounded (QP) fits -> the corrected
//! machine file's text and the typed [`Summary`] (its JSON is `summary.json`;
//! masses kg, first moments kg m, forces and residuals N, extensions m, times s).

use anyhow::{Context, bail};

use super::{
    BoundedFit, Bounds, Fit, Param, Regression, ResidualStats, Sample, WindowSample, build_with,
    corrected_machine, nominal, residual_after, residual_stats, solve_bounded, solve_unbounded,
};
use crate::machine::Machine;
use crate::model::ModelKind;

/// What the fit needs besides the windows.
#[derive(Debug, Clone)]
pub struct FitOptions {
    /// The nominal machine's file name (for the summary and the corrected file).
    pub nominal_name: String,
    /// The corrected machine's file name (its messages and the summary).
    pub out_name: String,
    /// The logs the windows came from (for messages and the file's header).
    pub logs: Vec<String>,
    /// The parameters asked for (`--params` resolved).
    pub params: Vec<Param>,
    /// `--params` as typed, for the message when none is identifiable.
    pub params_typed: Vec<String>,
    pub model: ModelKind,
    /// false: the thesis's massless-link model (`--no-minor-masses`).
    pub minor_masses: bool,
    pub bounds: Bounds,
    /// The ground-contact limit the windows were cut at (m), for messages.
    pub min_l1ex_m: f64,
}

/// One parameter row of the result.
#[derive(Debug, serde::Serialize)]
pub struct ParamOut {
    pub name: &'static str,
    pub unit: &'static str,
    pub nominal: f64,
    pub fitted: f64,
    pub correction: f64,
    /// Standard error of the unbounded estimate (same unit).
    pub std_error: f64,
    pub unbounded: f64,
}

/// A parameter the data cannot identify, held at nominal.
#[derive(Debug, serde::Serialize)]
pub struct HeldOut {
    pub name: &'static str,
    pub reason: String,
    pub would_identify: &'static str,
}

/// One window with its residuals before and after (N; absent when excluded).
#[derive(Debug, serde::Serialize)]
pub struct WindowOut {
    pub log: String,
    pub start_s: f64,
    pub end_s: f64,
    pub samples: usize,
    pub l1ex_m: f64,
    pub l2ex_m: f64,
    pub lift_total_n: f64,
    pub tilt_n: f64,
    pub excluded: bool,
    pub lift_residual_before_n: Option<f64>,
    pub lift_residual_after_n: Option<f64>,
    pub tilt_residual_before_n: Option<f64>,
    pub tilt_residual_after_n: Option<f64>,
}

/// The result of fit-masses (`summary.json`).
#[derive(Debug, serde::Serialize)]
pub struct Summary {
    pub nominal_machine: String,
    pub corrected_machine: String,
    pub model: ModelKind,
    /// false: fitted with the thesis's massless-link model (`--no-minor-masses`).
    pub minor_masses: bool,
    pub windows_used: usize,
    pub windows_excluded: usize,
    pub distinct_poses: usize,
    pub parameterisation: &'static str,
    pub params: Vec<ParamOut>,
    /// Each body's fitted mass and CoG in metres (body frame) with uncertainties.
    pub cog: Vec<super::CogOut>,
    pub held: Vec<HeldOut>,
    pub rank: usize,
    pub condition_number: f64,
    /// Residual std of the weighted rows (1 = as large as the measurement uncertainty).
    pub weighted_residual_sigma: f64,
    pub correlations: Vec<Vec<f64>>,
    pub bounds_active: usize,
    /// Largest |bounded - unbounded| / (std error) over the parameters.
    pub bounded_vs_unbounded_max_se: f64,
    pub before: ResidualStats,
    pub after: ResidualStats,
    pub offsets_n: Vec<(String, f64)>,
    pub windows: Vec<WindowOut>,
}

/// The fit's outputs: the summary, the corrected machine file (validated) and the
/// warnings met on the way.
#[derive(Debug)]
pub struct MassFit {
    pub summary: Summary,
    pub machine_toml: String,
    pub warnings: Vec<String>,
}

/// Fits the parameters of `opts` to the windows (each with the log it came from).
/// Refuses no usable window, windows at one pose, nothing identifiable, and a
/// corrected machine that does not validate.
pub fn fit(
    nominal_machine: &Machine,
    windows: &[(String, WindowSample)],
    opts: &FitOptions,
) -> anyhow::Result<MassFit> {
    let samples: Vec<Sample> = windows
        .iter()
        .filter(|(_, w)| !w.excluded)
        .map(|(_, w)| w.sample)
        .collect();
    let poses = distinct_poses(&samples, 0.005);
    if samples.is_empty() {
        bail!(
            "no steady-state window above L1ex {} m in {} log(s): fit-masses needs still periods at many poses",
            opts.min_l1ex_m,
            opts.logs.len()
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
    let model_opts = crate::model::Options {
        minor_masses: opts.minor_masses,
    };
    let reg = build_with(
        nominal_machine,
        opts.model,
        model_opts,
        &samples,
        &opts.params,
    )?;
    let fit = solve_unbounded(&reg);
    if fit.fitted.is_empty() {
        bail!(
            "the data identify none of {}: {}",
            opts.params_typed.join(","),
            fit.held
                .iter()
                .map(|p| format!("{} needs {}", p.name(), p.hint()))
                .collect::<Vec<_>>()
                .join("; ")
        );
    }
    let bounded =
        solve_bounded(nominal_machine, &reg, &fit, &opts.bounds).map_err(anyhow::Error::msg)?;
    let max_se = fit
        .corrections
        .iter()
        .zip(&bounded.corrections)
        .zip(&fit.std_errors)
        .map(|((u, b), se)| (u - b).abs() / se.max(1e-12))
        .fold(0.0, f64::max);
    let mut warnings = Vec::new();
    if bounded.active == 0 && max_se > 1e-3 {
        warnings.push(format!(
            "no bound is active but the bounded and unbounded fits differ by {max_se:.3} standard errors"
        ));
    }
    let machine_toml = corrected_toml(nominal_machine, &fit, &bounded, samples.len(), opts)?;
    let after_res = residual_after(&reg, &fit.fitted, &bounded.corrections);
    let fits = Fits {
        reg: &reg,
        fit: &fit,
        bounded: &bounded,
        after_res: &after_res,
        max_se,
    };
    let summary = summarise(nominal_machine, opts, &fits, windows, poses);
    Ok(MassFit {
        summary,
        machine_toml,
        warnings,
    })
}

/// The corrected machine file: a header naming the data and the parameters, then
/// the machine; it must load as a valid machine.
fn corrected_toml(
    nominal_machine: &Machine,
    fit: &Fit,
    bounded: &BoundedFit,
    windows: usize,
    opts: &FitOptions,
) -> anyhow::Result<String> {
    let values: Vec<f64> = fit
        .fitted
        .iter()
        .zip(&bounded.corrections)
        .map(|(p, c)| nominal(nominal_machine, *p) + c)
        .collect();
    let mut corrected = corrected_machine(nominal_machine, &fit.fitted, &values);
    corrected.raw.name = format!("{} ({})", nominal_machine.name, super::CORRECTED_MARK);
    corrected.name = corrected.raw.name.clone();
    let names = |ps: &[Param]| ps.iter().map(|p| p.name()).collect::<Vec<_>>().join(", ");
    let text = format!(
        "# Machine corrected by `loadercal fit-masses` from {} steady-state windows of {}\n# nominal machine: {}; fitted: {}; held at nominal: {}\n{}",
        windows,
        opts.logs.join(", "),
        opts.nominal_name,
        names(&fit.fitted),
        if fit.held.is_empty() {
            "none".to_string()
        } else {
            names(&fit.held)
        },
        corrected.to_toml()
    );
    Machine::from_toml_str(&text, &opts.out_name)
        .context("the corrected machine does not validate (a bound too loose?)")?;
    Ok(text)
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

/// The regression and its two solutions, for the summary.
struct Fits<'a> {
    reg: &'a Regression,
    fit: &'a Fit,
    bounded: &'a BoundedFit,
    after_res: &'a nalgebra::DVector<f64>,
    max_se: f64,
}

fn summarise(
    nominal_machine: &Machine,
    opts: &FitOptions,
    f: &Fits<'_>,
    windows: &[(String, WindowSample)],
    poses: usize,
) -> Summary {
    let (fit, bounded) = (f.fit, f.bounded);
    let params: Vec<ParamOut> = fit
        .fitted
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let nom = nominal(nominal_machine, *p);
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
    let (rows_out, used) = window_rows(f.reg, f.after_res, windows);
    let names: Vec<&str> = params.iter().map(|p| p.name).collect();
    let values: Vec<(f64, f64)> = params.iter().map(|p| (p.fitted, p.std_error)).collect();
    let cog = super::cog::cogs(&names, &values, &fit.correlations, |body| {
        let b = match body {
            "boom" => &nominal_machine.boom,
            "bellcrank" => &nominal_machine.bellcrank,
            "bucket" => &nominal_machine.bucket,
            _ => return None,
        };
        Some((b.mass, [b.cog.x, b.cog.y]))
    });
    Summary {
        nominal_machine: opts.nominal_name.clone(),
        corrected_machine: opts.out_name.clone(),
        model: opts.model,
        minor_masses: opts.minor_masses,
        windows_used: used,
        windows_excluded: windows.len() - used,
        distinct_poses: poses,
        parameterisation: "mass and first moment (mass x CoG in the body frame, kg m) per body; the boom by its first moments only (it turns about the fixed pin O), its mass held at nominal",
        params,
        cog,
        held,
        rank: fit.rank,
        condition_number: fit.condition,
        weighted_residual_sigma: fit.sigma,
        correlations: fit.correlations.clone(),
        bounds_active: bounded.active,
        bounded_vs_unbounded_max_se: f.max_se,
        before: residual_stats(f.reg, &f.reg.residual0),
        after: residual_stats(f.reg, f.after_res),
        offsets_n,
        windows: rows_out,
    }
}

/// Every window with its residuals per row (N), before and after; and the number
/// of windows used.
fn window_rows(
    reg: &Regression,
    after_res: &nalgebra::DVector<f64>,
    windows: &[(String, WindowSample)],
) -> (Vec<WindowOut>, usize) {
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
    (rows_out, used_idx)
}
