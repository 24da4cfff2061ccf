//! `loadercal pose`: forward kinematics from the cylinder extensions, or inverse
//! kinematics from the two angle sensors (then the full pose).

use std::process::ExitCode;

use anyhow::bail;

use crate::cli::Global;
use crate::cmd::{ModelArgs, load_machine};
use crate::math::rad;
use crate::model::summary::PoseOut;
use crate::model::{self, kinematics};
use crate::output::{Format, print_stdout, to_json};

/// Pose of the implement: every pin and centre of gravity, boom and bucket angles.
///
/// Give the cylinder extensions (forward kinematics), or the two angle-sensor
/// readings (inverse kinematics: the extensions they imply, then the pose).
/// Extensions are measured from the fully retracted cylinder (0 = closed) in m.
/// Exit status 2 when the pose is unreachable (stroke, triangle, stop).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["l1ex", "boom_deg"])))]
pub struct Args {
    /// Lift-cylinder extension L1ex in m (0 .. stroke).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M",
        requires = "l2ex",
        allow_negative_numbers = true
    )]
    pub l1ex: Option<f64>,
    /// Tilt-cylinder extension L2ex in m (0 .. stroke; 0 = bucket fully dumped).
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "M",
        requires = "l1ex",
        allow_negative_numbers = true
    )]
    pub l2ex: Option<f64>,
    /// Boom angle (chassis-boom, at O) in deg, counter-clockwise positive.
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "D",
        requires = "bellcrank_deg",
        conflicts_with = "l1ex",
        allow_negative_numbers = true
    )]
    pub boom_deg: Option<f64>,
    /// Bellcrank angle relative to the boom (at E) in deg; 0 = the drawing pose.
    #[arg(value_parser = crate::limits::finite,
        long,
        value_name = "D",
        requires = "boom_deg",
        allow_negative_numbers = true
    )]
    pub bellcrank_deg: Option<f64>,
    #[command(flatten)]
    pub model: ModelArgs,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let m = load_machine(g)?;
    let (l1ex, l2ex) = match (args.l1ex, args.l2ex, args.boom_deg, args.bellcrank_deg) {
        (Some(a), Some(b), _, _) => (a, b),
        (_, _, Some(boom), Some(bc)) => {
            let ex = kinematics::inverse(&m, rad(boom), rad(bc));
            (ex.l1ex, ex.l2ex)
        }
        _ => bail!("give --l1ex and --l2ex, or --boom-deg and --bellcrank-deg"),
    };
    let pose = model::pose(&m, args.model.model, l1ex, l2ex)?;
    let out = PoseOut::new(&pose);
    match args.model.format {
        Format::Json => print_stdout(&to_json(&out))?,
        Format::Text => print_stdout(&format!("machine: {}\n{}", m.name, out.text()))?,
    }
    Ok(ExitCode::SUCCESS)
}
