//! `loadercal forces`: static cylinder forces, every hinge reaction and the holding
//! pressures at a pose, with an optional external force at the bucket CoG P.

use std::process::ExitCode;

use crate::cli::{AtPose, Global};
use crate::math::v2;
use crate::model;
use crate::model::summary::{ForcesOut, reactions_text};
use crate::output::{Format, print_stdout, to_json};

/// Static (quasi-static, no friction) forces at a pose.
///
/// Cylinder forces are hydraulic and positive when the cylinder pushes; the lift
/// force is given in total (all lift cylinders) and per cylinder. Reactions are the
/// force (x, z) in N that the body on the chassis side of each pin applies to the
/// body on the bucket side. Holding pressures are piston-side pressures per cylinder
/// with the rod side at zero (negative = the cylinder must pull).
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub q: AtPose<ExternalForce>,
}

/// The external force at P (N), in addition to the bucket's weight.
#[derive(Debug, Clone, Copy, clap::Args)]
pub struct ExternalForce {
    /// External force on the bucket at P, x component in N (+ = forward), in addition
    /// to the bucket's weight.
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "N",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub fx: f64,
    /// External force on the bucket at P, z component in N (+ = up; a payload of M kg
    /// is about -M * 9.81).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "N",
        default_value_t = 0.0,
        allow_negative_numbers = true
    )]
    pub fz: f64,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let (m, kind, opts, pose) = args.q.solve(g)?;
    let ext = v2(args.q.given.fx, args.q.given.fz);
    let f = model::forces(&m, kind, opts, &pose, ext)?;
    let out = ForcesOut::new(&m, kind, opts, &pose, &f, ext);
    match args.q.model.format {
        Format::Json => print_stdout(&to_json(&out))?,
        Format::Text => {
            let mut s = format!(
                "machine: {}\nmodel: {}{}\npose: L1ex {:.4} m, L2ex {:.4} m; external force at P ({:.1}, {:.1}) N\n\n",
                m.name,
                kind.name(),
                if opts.minor_masses {
                    " with link and cylinder masses"
                } else {
                    ""
                },
                args.q.at.l1ex,
                args.q.at.l2ex,
                ext.x,
                ext.y
            );
            s += &format!(
                "lift force, total ({} cyl.)   {:>12.1} N\n",
                m.lift.count, out.lift_total_n
            );
            s += &format!(
                "lift force, per cylinder      {:>12.1} N\n",
                out.lift_per_cylinder_n
            );
            s += &format!("tilt force                    {:>12.1} N\n", out.tilt_n);
            s += &format!(
                "link force (+ = tension)      {:>12.1} N\n",
                out.link_tension_n
            );
            s += &format!(
                "lift holding pressure         {:>12.2} bar (piston side, rod side at 0)\n",
                out.pressures_bar["lift_piston"]
            );
            s += &format!(
                "tilt holding pressure         {:>12.2} bar (piston side, rod side at 0)\n\n",
                out.pressures_bar["tilt_piston"]
            );
            s += &reactions_text(&f.reactions);
            print_stdout(&s)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
