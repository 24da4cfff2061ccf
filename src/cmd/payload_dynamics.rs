//! `payload LOG --dynamics dynamics.toml`: every lift of the log weighed in motion
//! (`analysis::lifts`; rates and accelerations from the log's gyro channels when it
//! has them, `calibrate::motion`) and the trucks they load (by the `event` channel's
//! truck labels when it has them, else by `--truck-gap-s`); with synth-dynamics' truth
//! `<stem>.truth.csv` beside a SYNTHETIC log, each lift against its truth
//! (`analysis::lift_truth`) and the error figure (`plot::lifts`). Prints the summary
//! (text or JSON) and writes `lifts.json`, the log's check plot
//! `log-time-series.{png,svg}` (`plot::logcheck`: the lifts weighed and not) and
//! `lifts-error.{png,svg}` with a truth into the output folder. Units: kg, s, m.

use std::path::PathBuf;

use crate::analysis::lift_truth;
use crate::analysis::lifts::{self, Settings, TruckEvents, Weighed};
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::calibrate::motion::{Gyro, prepare_with};
use crate::cli::Global;
use crate::cmd::payload::Args;
use crate::console::Finished;
use crate::output::{Format, print_stdout, to_json, write_atomic};
use crate::plot::logcheck;

/// `payload`'s flags of the weighing in motion.
#[derive(Debug, Clone, clap::Args)]
pub struct DynamicsArgs {
    /// Weigh every lift in motion with this dynamics file (from `fit-dynamics`):
    /// forces corrected for friction and inertia, the payload's own inertia in the
    /// estimate; writes lifts.json (each lift's payload_kg, payload_u_kg with its
    /// budget, quasi_static_kg, window, quality; trucks) instead of the static outputs.
    #[arg(long, value_name = "FILE")]
    pub dynamics: Option<PathBuf>,
    /// With --dynamics: lifts with no gap longer than this (s) load one truck.
    #[arg(long, value_name = "S", default_value_t = 120.0)]
    pub truck_gap_s: f64,
    /// With --dynamics: a load's radius of gyration about its CoG (m), for its own
    /// inertia J_H = m (|q|^2 + k^2); +-50 % of its effect is in the budget.
    #[arg(long, value_name = "M", default_value_t = 0.3)]
    pub payload_gyration_m: f64,
}

impl DynamicsArgs {
    /// The settings of the weighing in motion; a flag not finite or below 0 is an error.
    fn settings(&self) -> anyhow::Result<Settings> {
        for (flag, v) in [
            ("--truck-gap-s", self.truck_gap_s),
            ("--payload-gyration-m", self.payload_gyration_m),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                anyhow::bail!("{flag} {v}: expected a number >= 0");
            }
        }
        Ok(Settings {
            truck_gap_s: self.truck_gap_s,
            payload_gyration_m: self.payload_gyration_m,
        })
    }
}

/// `payload --dynamics`: weighs the one log of `logs` (an error for several) as
/// [`run`] does.
pub fn run_logs(args: &Args, logs: &[PathBuf], g: &Global) -> anyhow::Result<Finished<Weighed>> {
    let [log] = logs else {
        anyhow::bail!(
            "--dynamics weighs one log at a time ({} logs given)",
            logs.len()
        );
    };
    let one = Args {
        log: log.clone(),
        ..args.clone()
    };
    run(&one, g)
}

/// Weighs the lifts of `args.log` with `args.dynamics` and writes/prints the results.
pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Weighed>> {
    let Some(dynamics) = &args.motion.dynamics else {
        anyhow::bail!("payload: weighing in motion needs --dynamics FILE");
    };
    let st = args.motion.settings()?;
    let m = crate::cmd::load_machine(g)?;
    let (s, frame) = args.input.samples(&args.log, &m, g)?;
    let gyro = Gyro::from_frame(&frame)?;
    let events = frame
        .labels
        .get(&crate::log::Role::Extra(
            crate::log::labels::EVENT_ROLE.into(),
        ))
        .and_then(|c| TruckEvents::from_labels(&c.column, &s.time, &c.labels));
    let default = || crate::cmd::payload::default_out(&args.log);
    let out_dir = args.out.clone().unwrap_or_else(default);
    let d = DynamicsFile::load(dynamics)?;
    let p = prepare_with(&m, &s, &gyro, d.half_window_s);
    let lifts = lifts::weigh(&m, args.model.model, &d, &p, &st);
    let trucks = lifts::trucks_by(&lifts, &d, st.truck_gap_s, events.as_ref());
    let synthetic_truth = match lift_truth::truth_file_beside(&args.log) {
        Some(f) => {
            let truth = lift_truth::read_truth(&f)?;
            Some(lift_truth::check(&f.display().to_string(), &truth, &lifts))
        }
        None => None,
    };
    let src = args.log.display().to_string();
    let w = Weighed {
        synthetic: frame.synthetic.is_synthetic(),
        log: src,
        dynamics: dynamics.display().to_string(),
        model: args.model.model,
        truck_gap_s: st.truck_gap_s,
        motion_source: p.source.clone(),
        trucks_by: lifts::grouped_by(events.as_ref(), st.truck_gap_s),
        lifts,
        trucks,
        synthetic_truth,
    };
    let json = to_json(&w);
    write_atomic(&out_dir.join("lifts.json"), json.as_bytes())?;
    if let Some(t) = &w.synthetic_truth {
        crate::plot::render(&crate::plot::lifts::error(t), &out_dir.join("lifts-error"))?;
    }
    let name = crate::cmd::logs::file_name(&args.log);
    let check = logcheck::lifts_figure(
        &s,
        &p,
        &w.lifts,
        &logcheck::title(&name, w.synthetic, " (lifts weighed in motion)"),
        (m.lift.count as usize, m.tilt.count as usize),
    );
    crate::plot::render(&check, &out_dir.join(logcheck::CHECK_STEM))?;
    let text = match args.format {
        Format::Json => json,
        Format::Text => w.text(),
    };
    print_stdout(&text)?;
    Ok(Finished::ok(w))
}
