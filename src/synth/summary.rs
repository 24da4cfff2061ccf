//! What `synth` prints on stdout once its files are written: the campaign's logs, the
//! fleet's size, the loading log's cycles. Every line says SYNTHETIC.

use std::path::Path;

use crate::synth::Output;
use crate::synth::cycles::LoadingLog;
use crate::synth::fleet::{Fleet, FleetPlan};

/// The campaign written to `dir`: one row per log (file, samples, duration in s,
/// what it is), then the number of files.
pub fn campaign(out: &Output, seed: u64, machine: &str, dir: &Path) -> String {
    let mut text = format!(
        "SYNTHETIC campaign (seed {seed}, machine {machine}) written to {}\n{:<36} {:>7} {:>12}  what\n",
        dir.display(),
        "file",
        "samples",
        "duration [s]"
    );
    for l in &out.logs {
        text.push_str(&format!(
            "{:<36} {:>7} {:>12.2}  {}\n",
            l.file, l.rows, l.duration_s, l.title
        ));
    }
    text.push_str(&format!(
        "{} files in all (logs, channel maps, scale table, truth.toml, README.md)\n",
        out.files.len()
    ));
    text
}

/// The fleet written to `dir`: machines x days x logs, samples, files, MB, and the
/// batch command that reads it.
pub fn fleet(out: &Fleet, plan: &FleetPlan, seed: u64, machine: &str, dir: &Path) -> String {
    let bytes: usize = out.files.iter().map(|(_, b)| b.len()).sum();
    format!(
        "SYNTHETIC fleet (seed {seed}, machine {machine}) written to {}: {} machines x {} days x {} logs = {} logs ({} samples), {} files, {:.1} MB; then: loadercal batch {} --out DATASET\n",
        dir.display(),
        plan.machines,
        plan.days,
        plan.logs_per_day,
        out.logs,
        out.samples,
        out.files.len(),
        bytes as f64 / 1e6,
        dir.join("manifest.toml").display()
    )
}

/// The loading log written to `dir`: its files, samples and length, then one row per
/// truth cycle (mass in kg, load offset dx in m, carry L1ex in m, carry times in s).
pub fn loading(log: &LoadingLog, seed: u64, machine: &str, dir: &Path) -> String {
    let mut text = format!(
        "SYNTHETIC loading log (seed {seed}, machine {machine}) written to {}\n{} ({} samples, {:.1} s), {}, {}\n{:>5} {:>9} {:>10} {:>9} {:>13}\n",
        dir.display(),
        log.table.file,
        log.table.rows.len(),
        log.table.rows.last().and_then(|r| r[0]).unwrap_or(0.0),
        log.table.map_file(),
        log.truth_file(),
        "cycle",
        "mass [kg]",
        "dx [m]",
        "L1ex [m]",
        "carry [s]"
    );
    for c in &log.truth.cycles {
        text.push_str(&format!(
            "{:>5} {:>9.1} {:>10.4} {:>9.3} {:>6.1}-{:<6.1}\n",
            c.cycle, c.mass_kg, c.load_dx_m, c.carry_l1ex_m, c.carry_start_s, c.carry_end_s
        ));
    }
    text
}
