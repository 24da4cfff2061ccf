//! `loadercal estimate`: the inverse problem, the external force (Fx, Fz) at the
//! bucket CoG P from the pose and the measured cylinder forces or pressures.

use std::process::ExitCode;

use anyhow::bail;

use crate::cli::{AtPose, Global};
use crate::model;
use crate::model::summary::{EstimateOut, OBS_WARN, reactions_text};
use crate::output::{Format, print_stdout, to_json};

/// External force on the bucket from cylinder forces or pressures.
///
/// Give either both cylinder forces (N, + = push; the lift force is the TOTAL of all
/// lift cylinders) or the four pressures in bar (the lift pressures are those of ONE
/// lift cylinder, where the sensors sit; force = p_piston * A_piston - p_rod * A_annulus,
/// times the lift-cylinder count). Prints Fx, Fz at P (N, + = forward/up), the payload
/// they stand for (kg, + = load in the bucket), every hinge reaction and `obs`, the sine
/// of the angle between O->H and H->P: the estimate is singular where obs = 0 and a
/// warning is printed when |obs| < 0.05.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: AtPose<Measured>,
}

/// What was measured at the pose: both cylinder forces (N) or the four pressures (bar).
#[derive(Debug, Clone, Copy, clap::Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["lift_force", "p_lift_piston"])))]
pub struct Measured {
    /// Total lift force of all lift cylinders in N (+ = push).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "N",
        requires = "tilt_force",
        conflicts_with = "p_lift_piston",
        allow_negative_numbers = true
    )]
    pub lift_force: Option<f64>,
    /// Tilt-cylinder force in N (+ = push).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "N",
        requires = "lift_force",
        allow_negative_numbers = true
    )]
    pub tilt_force: Option<f64>,
    /// Piston-side pressure of one lift cylinder in bar.
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR", requires_all = ["p_lift_rod", "p_tilt_piston", "p_tilt_rod"], allow_negative_numbers = true)]
    pub p_lift_piston: Option<f64>,
    /// Rod-side pressure of one lift cylinder in bar.
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR", allow_negative_numbers = true)]
    pub p_lift_rod: Option<f64>,
    /// Piston-side pressure of the tilt cylinder in bar.
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR", allow_negative_numbers = true)]
    pub p_tilt_piston: Option<f64>,
    /// Rod-side pressure of the tilt cylinder in bar.
    #[arg(value_parser = crate::limits::finite, long, value_name = "BAR", allow_negative_numbers = true)]
    pub p_tilt_rod: Option<f64>,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let (m, kind, opts, pose) = args.q.solve(g)?;
    let given = &args.q.given;
    let (lift_total, tilt) = match (given.lift_force, given.tilt_force, given.p_lift_piston) {
        (Some(l), Some(t), _) => (l, t),
        (_, _, Some(_)) => {
            let bar = 1e5;
            let p = [
                given.p_lift_piston,
                given.p_lift_rod,
                given.p_tilt_piston,
                given.p_tilt_rod,
            ];
            let [lift, tilt] = m.cylinder_forces(p.map(|p| p.unwrap_or_default() * bar));
            (lift, tilt)
        }
        _ => bail!(
            "give --lift-force and --tilt-force, or the four pressures --p-lift-piston, --p-lift-rod, --p-tilt-piston, --p-tilt-rod"
        ),
    };
    let e = model::estimate(&m, kind, opts, &pose, lift_total, tilt)?;
    if e.obs.abs() < OBS_WARN {
        crate::console::warn(format!(
            "ill-conditioned estimate: obs = {:.4} (|obs| < {OBS_WARN}): P lies nearly on the line O-H, where a force along that line loads only pin O; the error grows as about 1e-16 |F| / |obs|",
            e.obs
        ));
    }
    let out = EstimateOut::new(&m, kind, opts, &pose, lift_total, tilt, &e);
    match args.q.model.format {
        Format::Json => print_stdout(&to_json(&out))?,
        Format::Text => {
            let mut s = format!(
                "machine: {}\npose: L1ex {:.4} m, L2ex {:.4} m; lift force (total) {:.1} N, tilt force {:.1} N\n\n",
                m.name, args.q.at.l1ex, args.q.at.l2ex, lift_total, tilt
            );
            s += &format!(
                "external force at P, Fx   {:>12.1} N (+ = forward)\n",
                out.fx_n
            );
            s += &format!("external force at P, Fz   {:>12.1} N (+ = up)\n", out.fz_n);
            s += &format!("payload                   {:>12.1} kg\n", out.payload_kg);
            s += &format!(
                "obs (conditioning)        {:>12.4} (sin of angle O->H to H->P; singular at 0)\n",
                out.obs
            );
            s += &format!(
                "link force (+ = tension)  {:>12.1} N\n\n",
                out.link_tension_n
            );
            s += &reactions_text(&e.reactions);
            print_stdout(&s)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
