//! `payload LOG --dynamics dynamics.toml`: every lift of the log weighed in motion
//! (`analysis::lifts`) and the trucks they load; prints the summary (text or JSON)
//! and writes `lifts.json` into the output folder.

use std::path::Path;

use serde::Serialize;

use crate::analysis::lifts::{self, Lift, Settings, Truck};
use crate::analysis::motion::prepare;
use crate::analysis::payload::Samples;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::machine::Machine;
use crate::model::ModelKind;
use crate::output::{Format, print_stdout, to_json, write_atomic};

#[derive(Debug, Serialize)]
struct Out<'a> {
    log: String,
    synthetic: bool,
    dynamics: String,
    model: ModelKind,
    truck_gap_s: f64,
    lifts: &'a [Lift],
    trucks: &'a [Truck],
}

/// Weighs the lifts of `s` with the dynamics file and writes/prints the results.
#[allow(clippy::too_many_arguments)]
pub fn run(
    m: &Machine,
    kind: ModelKind,
    s: &Samples,
    log: &Path,
    dynamics: &Path,
    st: &Settings,
    out_dir: &Path,
    format: Format,
) -> anyhow::Result<()> {
    let d = DynamicsFile::load(dynamics)?;
    let p = prepare(m, s, d.half_window_s);
    let lifts = lifts::weigh(m, kind, &d, &p, st);
    let trucks = lifts::trucks(&lifts, &d, st.truck_gap_s);
    let src = log.display().to_string();
    let out = Out {
        synthetic: src.to_ascii_lowercase().contains("synthetic"),
        log: src,
        dynamics: dynamics.display().to_string(),
        model: kind,
        truck_gap_s: st.truck_gap_s,
        lifts: &lifts,
        trucks: &trucks,
    };
    let json = to_json(&out);
    write_atomic(&out_dir.join("lifts.json"), json.as_bytes())?;
    let text = match format {
        Format::Json => json,
        Format::Text => lifts::text(&lifts, &trucks),
    };
    print_stdout(&text)
}
