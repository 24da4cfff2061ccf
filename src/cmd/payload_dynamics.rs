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

/// Weighs the lifts of `args.log` with `args.dynamics` and writes/prints the results.
pub fn run(args: &Args, g: &Global) -> anyhow::Result<Finished<Weighed>> {
    let Some(dynamics) = &args.dynamics else {
        anyhow::bail!("payload: weighing in motion needs --dynamics FILE");
    };
    for (flag, v) in [
        ("--truck-gap-s", args.truck_gap_s),
        ("--payload-gyration-m", args.payload_gyration_m),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            anyhow::bail!("{flag} {v}: expected a number >= 0");
        }
    }
    let m = crate::cmd::load_machine(g)?;
    let (s, frame) = args.input.samples(&args.log, &m, g)?;
    let gyro = Gyro::from_frame(&frame)?;
    let events = frame
        .labels
        .get(&crate::log::Role::Extra(
            crate::log::labels::EVENT_ROLE.into(),
        ))
        .and_then(|c| TruckEvents::from_labels(&c.column, &s.time, &c.labels));
    let st = Settings {
        truck_gap_s: args.truck_gap_s,
        payload_gyration_m: args.payload_gyration_m,
    };
    let out_dir = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("reports/payload").join(args.log.file_stem().unwrap_or_default())
    });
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
    let name = args
        .log
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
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
        Format::Text => {
            let mut t = lifts::text(&w.lifts, &w.trucks);
            t.push_str(&format!(
                "motion: {}\ntrucks grouped by {}\n",
                w.motion_source.text(),
                w.trucks_by
            ));
            if let Some(c) = &w.synthetic_truth {
                t.push_str(&format!(
                    "SYNTHETIC truth ({}): {} of {} lifts within max(1 % of reading, 20 kg), {} within max(0.5 %, 10 kg), {} within 2 u; largest |error| {} kg (quasi-static {} kg)\n",
                    c.file,
                    c.within_1pct_20kg,
                    c.lifts,
                    c.within_half_pct_10kg,
                    c.within_2u,
                    c.max_abs_error_kg.map_or("-".into(), |e| format!("{e:.1}")),
                    c.max_abs_quasi_static_error_kg.map_or("-".into(), |e| format!("{e:.1}")),
                ));
            }
            t
        }
    };
    print_stdout(&text)?;
    Ok(Finished::ok(w))
}
