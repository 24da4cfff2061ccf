//! `loadercal synth`: write a SYNTHETIC field campaign (logs, channel maps, scale
//! table, the truth used) into a folder. Resolves the truth, the machine and the
//! seed, generates everything in memory, then writes each file atomically.
use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::Global;
use crate::output;
use crate::synth::{self, Setup, Truth};

/// Generate a SYNTHETIC field campaign from a known truth.
///
/// Writes a sensor-calibration session, steady-state lift and tilt sweeps, continuous
/// lift and tilt cycles, four scale-test logs with a scale table and a push-test log
/// (xlsx, csv and lvm as a LabVIEW logger writes them), each with its channel map
/// `<stem>.map.toml`; plus `truth.toml` (the effective truth, machine inline),
/// `true-machine-synthetic.toml` (the real masses) and a README.md. Every file name
/// says "synthetic". The same seed gives byte-identical files.
///
/// With --loading-cycles it writes only a multi-cycle loading log instead (dig into a
/// pile with a contact force at the cutting edge rising to breakout, carry, lift,
/// dump, lower; loads with their CoG away from the bucket's), its channel map and its
/// truth `<stem>.truth.toml` (per cycle: mass_kg, the load point in the bucket frame,
/// load_dx_m at the carry pose, the phase times). The machine is --machine (or the
/// reference) as it is; with --truth, the truth's real machine and sensor curves.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Truth file (TOML: [machine], [effects], [campaign]). Default: the bundled
    /// calibrations/truth-default.toml. The machine comes from --machine if given,
    /// else from the truth's [machine], else the bundled reference machine.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,
    /// Seed of the random effects (noise, jitter, blanks, tape error). Default: the
    /// truth's `seed` if it has one, else 1.
    #[arg(long, value_name = "N")]
    pub seed: Option<u64>,
    /// Output folder (created if missing). A folder that is not empty is refused
    /// unless --force.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Write into a non-empty folder, replacing files of the same names.
    #[arg(long)]
    pub force: bool,
    /// Then run `loadercal fit-sensors` on the calibration session: writes
    /// DIR/calibration.toml (replacing one there) and its report page under
    /// DIR/fit-sensors/, so the logs can be read with a calibration beside them.
    #[arg(long)]
    pub fit_sensors: bool,
    /// Write only a multi-cycle loading log (default plan: 8 cycles, loads 0-4485 kg,
    /// CoG offsets up to 0.15 m, carry heights 0.10-0.55 m of lift extension, 0.5 bar
    /// pressure and 0.02 deg angle noise, angles in deg, no friction) with its map and
    /// truth, instead of the campaign.
    #[arg(long, conflicts_with = "fit_sensors")]
    pub loading_cycles: bool,
    /// The loading log's plan (TOML; its keys replace those of the bundled
    /// calibrations/loading-cycles-default.toml, which lists and explains every key:
    /// cycles, load_kg, cog_offset_x_m, carry_l1ex_m, pressure_offset_bar,
    /// lift_friction, angle_unit, ...). Implies --loading-cycles.
    #[arg(long, value_name = "PATH")]
    pub loading_spec: Option<PathBuf>,
    /// Write a SYNTHETIC fleet of N machines instead: `<machine_id>/<date>/shift-<k>-synthetic.tdms`
    /// loading logs (each with its truth), every machine's machine file and channel map
    /// under machines/, manifest.toml (for `loadercal batch`), scale_tickets-synthetic.csv
    /// (each log's truck net mass, kg, with a 0.2 % scale error) and the fleet's truth
    /// (each real bucket up to +-60 kg off its file; the last machine's lift piston
    /// sensor drifts 0.5 bar per day).
    #[arg(long, value_name = "N", conflicts_with_all = ["fit_sensors", "loading_cycles", "loading_spec"])]
    pub fleet: Option<usize>,
    /// With --fleet: days of logs per machine, from 2025-06-02.
    #[arg(long, value_name = "D", default_value_t = 1, requires = "fleet")]
    pub days: usize,
    /// With --fleet: logs per machine and day (shifts, 2 h apart from 06:00).
    #[arg(long, value_name = "K", default_value_t = 2, requires = "fleet")]
    pub logs_per_day: usize,
    /// With --fleet: loading cycles per log (about 20 s each at 50 Hz: 3 make a one-minute log).
    #[arg(long, value_name = "C", default_value_t = 3, requires = "fleet")]
    pub cycles_per_log: usize,
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let (t, m) = (args.truth.as_deref(), g.machine.as_deref());
    let setup = Setup::resolve(t, m, args.seed)?;
    output::check_empty_folder(&args.out, args.force)?;
    if let Some(n) = args.fleet {
        return fleet(args, g, &setup, n);
    }
    if args.loading_cycles || args.loading_spec.is_some() {
        return loading_cycles(args, &setup);
    }
    let out = synth::generate(&setup.truth, &setup.machine, setup.seed)?;
    synth::write_files(&args.out, &out.files)?;
    let text = synth::summary::campaign(&out, setup.seed, &setup.machine.name, &args.out);
    output::print_stdout(&text)?;
    if args.fit_sensors {
        return fit_sensors(args, g, &setup.truth);
    }
    Ok(ExitCode::SUCCESS)
}

/// `--fit-sensors`: `fit-sensors` on the calibration session just written, into
/// DIR/calibration.toml (replacing one there) and DIR/fit-sensors/.
fn fit_sensors(args: &Args, g: &Global, truth: &Truth) -> anyhow::Result<ExitCode> {
    let mut a: crate::cmd::fit_sensors::Args = crate::cli::args_at_defaults(&["-"])?;
    a.session = args.out.join(&truth.campaign.calibration.file);
    a.out = Some(args.out.join("calibration.toml"));
    a.report_dir = Some(args.out.join(synth::campaign::FIT_REPORT_DIR));
    a.tape_error_mm = truth.effects.calibration.tape_error_m * 1000.0;
    a.force = true;
    let machine = synth::campaign::fit_machine(g.machine.as_deref(), truth, &args.out);
    let g = Global {
        machine,
        quiet: g.quiet,
    };
    crate::cmd::fit_sensors::run(&a, &g).map(|f| ExitCode::from(f.exit))
}

/// `--fleet N`: the fleet's logs, machine files, maps, manifest, tickets and truth.
fn fleet(args: &Args, g: &Global, setup: &Setup, machines: usize) -> anyhow::Result<ExitCode> {
    let (m, seed) = (&setup.machine, setup.seed);
    let text = synth::fleet::machine_text(g.machine.as_deref())?;
    let plan = synth::fleet::FleetPlan {
        machines,
        days: args.days,
        logs_per_day: args.logs_per_day,
        cycles: args.cycles_per_log,
        ..Default::default()
    };
    let out = synth::fleet::generate(&plan, m, &text, seed)?;
    synth::write_files(&args.out, &out.files)?;
    let text = synth::summary::fleet(&out, &plan, seed, &m.name, &args.out);
    output::print_stdout(&text)?;
    Ok(ExitCode::SUCCESS)
}

/// `--loading-cycles`: the loading log, its map and truth on the truth's real machine
/// (the machine as given unless a truth file says how the real one differs).
fn loading_cycles(args: &Args, setup: &Setup) -> anyhow::Result<ExitCode> {
    let Setup { truth, seed, .. } = setup;
    let spec = synth::cycles::LoadingSpec::load_or_default(args.loading_spec.as_deref())?;
    let real = truth.loading_machine(&setup.machine, args.truth.is_some())?;
    let curves = [&truth.effects.boom_sensor, &truth.effects.bellcrank_sensor];
    let log = synth::cycles::generate(&spec, &real, Some(curves), *seed)?;
    log.write(&args.out)?;
    output::print_stdout(&synth::summary::loading(&log, *seed, &real.name, &args.out))?;
    Ok(ExitCode::SUCCESS)
}
