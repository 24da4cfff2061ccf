//! `loadercal init machine`: a machine file from a drawing (a pin table of one pose
//! plus a spec) and the linkage check figure, or the pin table (and spec) of a
//! machine's pose. Lengths in m; the work is in `machine::drawing`.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use anyhow::{Context, bail};

use super::info;
use crate::cli::Global;
use crate::cmd::logs::file_name;
use crate::input::{read_text, refuse_output_onto};
use crate::machine::Machine;
use crate::machine::drawing::{
    PinTable, Spec, drawing_of, machine_from_drawing, pin_table_comment, spec_text,
};
use crate::output::{print_stdout, write_new};

/// A machine file from a drawing, or a drawing from a machine file.
///
/// --from-drawing PINS.csv --spec SPEC.toml --out MACHINE.toml: PINS.csv has the
/// columns `point`, `x [m]`, `z [m]` (or `[mm]`), one row for each of O, A, C, B,
/// E, H, D, F, G, edge and the centres of gravity T (boom), S (bellcrank), P
/// (bucket), in the chassis frame (x forward, z up; any origin) at one drawn pose.
/// SPEC.toml holds what one pose cannot give (`loadercal init spec` writes one).
/// Writes a schema-1 machine file (origin moved to O, body-frame points) and the
/// linkage check figure `<stem>-linkage-check.png/.svg` (the drawn pose over the
/// model's pose at the drawing's extensions), beside it or in --report-dir.
///
/// --to-drawing MACHINE.toml --l1ex M --l2ex M: the pin table of that pose (stdout,
/// or --out PINS.csv) and with --spec-out the spec that completes it, so that the
/// pair gives the machine back (to 1e-9 m).
#[derive(Debug, clap::Args)]
#[command(group(clap::ArgGroup::new("direction").required(true).args(["from_drawing", "to_drawing"])))]
pub struct MachineArgs {
    /// The pin table of a drawn pose (CSV: point, x [m], z [m]).
    #[arg(long, value_name = "PINS.csv", requires_all = ["spec", "out"])]
    pub from_drawing: Option<PathBuf>,
    /// What one pose cannot give: masses, cylinders, stops, drawn angles (TOML).
    #[arg(long, value_name = "SPEC.toml")]
    pub spec: Option<PathBuf>,
    /// A machine file (TOML, schema 1) to draw at --l1ex, --l2ex.
    #[arg(long, value_name = "MACHINE.toml", requires_all = ["l1ex", "l2ex"], conflicts_with = "spec")]
    pub to_drawing: Option<PathBuf>,
    /// Lift-cylinder extension of the pose to draw, m (0 .. stroke).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub l1ex: Option<f64>,
    /// Tilt-cylinder extension of the pose to draw, m (0 .. stroke).
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    pub l2ex: Option<f64>,
    /// The file written: the machine (--from-drawing) or the pin table (--to-drawing;
    /// default stdout).
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
    /// With --to-drawing: also write the spec of the machine at that pose.
    #[arg(long, value_name = "SPEC.toml", requires = "to_drawing")]
    pub spec_out: Option<PathBuf>,
    /// Folder for the linkage check figure. Default: beside --out.
    #[arg(long, value_name = "DIR")]
    pub report_dir: Option<PathBuf>,
    /// Overwrite existing output files.
    #[arg(long)]
    pub force: bool,
}

pub fn run(a: &MachineArgs, g: &Global) -> anyhow::Result<ExitCode> {
    match (&a.from_drawing, &a.to_drawing) {
        (Some(pins), _) => from_drawing(a, pins, g),
        (_, Some(machine)) => to_drawing(a, machine, g),
        _ => bail!("give --from-drawing PINS.csv or --to-drawing MACHINE.toml"),
    }
}

fn from_drawing(a: &MachineArgs, pins_path: &Path, g: &Global) -> anyhow::Result<ExitCode> {
    let (Some(spec_path), Some(out)) = (&a.spec, &a.out) else {
        bail!("--from-drawing needs --spec SPEC.toml and --out MACHINE.toml");
    };
    refuse_output_onto(out, &[pins_path, spec_path])?;
    let file = pins_path.display().to_string();
    let pins = PinTable::from_csv(&read_text(pins_path, "the pin table")?, &file)?;
    let spec_text = read_text(spec_path, "the machine spec")?;
    let spec = Spec::from_toml_str(&spec_text, &spec_path.display().to_string())?;
    let built = machine_from_drawing(&pins, &spec, &file)?;
    let text = built.file_text(&file_name(pins_path), &file_name(spec_path))?;
    crate::output::write_toml(out, &text, a.force)?;
    let dir = match &a.report_dir {
        Some(d) => d.clone(),
        None => out.parent().map(Path::to_path_buf).unwrap_or_default(),
    };
    let stem = crate::cmd::logs::stem(out);
    let chart = crate::plot::linkage::chart(
        &crate::plot::linkage::title(built.l1ex, built.l2ex),
        &pins,
        &built.model,
    );
    let files = crate::plot::render(&chart, &dir.join(format!("{stem}-linkage-check")))?;
    let (out_name, figure) = (out.display().to_string(), files[0].display().to_string());
    print_stdout(&built.summary(&spec.name, &out_name, &figure))?;
    let next = format!("--l1ex {:.4} --l2ex {:.4}", built.l1ex, built.l2ex);
    info(
        g,
        &format!("next: loadercal --machine {out_name} pose {next}"),
    );
    Ok(ExitCode::SUCCESS)
}

fn to_drawing(a: &MachineArgs, machine_path: &Path, g: &Global) -> anyhow::Result<ExitCode> {
    let (Some(l1ex), Some(l2ex)) = (a.l1ex, a.l2ex) else {
        bail!("--to-drawing needs --l1ex M and --l2ex M");
    };
    let m = Machine::load(machine_path)?;
    let (pins, pose) = drawing_of(&m, l1ex, l2ex)
        .with_context(|| format!("{}: L1ex {l1ex} m, L2ex {l2ex} m", machine_path.display()))?;
    let csv = pins.to_csv(&pin_table_comment(&m.name, l1ex, l2ex));
    match &a.out {
        Some(out) => write_checked(out, &csv, machine_path, a.force, g)?,
        None => print_stdout(&csv)?,
    }
    if let Some(spec_out) = &a.spec_out {
        let text = spec_text(&m, &pose, l1ex, l2ex);
        write_checked(spec_out, &text, machine_path, a.force, g)?;
    }
    Ok(ExitCode::SUCCESS)
}

/// Writes `text` to `out`, which must not be the machine file `input`.
fn write_checked(
    out: &Path,
    text: &str,
    input: &Path,
    force: bool,
    g: &Global,
) -> anyhow::Result<()> {
    refuse_output_onto(out, &[input])?;
    write_new(out, text.as_bytes(), force)?;
    info(g, &format!("wrote {}", out.display()));
    Ok(())
}
