//! A SYNTHETIC fleet (`loadercal synth --fleet N --days D`): N machines x D days x
//! `logs_per_day` short loading logs (the [`super::cycles`] machinery: dig, carry,
//! lift, dump; loads with their CoG off P), laid out as a fleet's on-board loggers
//! would leave them, `<machine_id>/<date>/<shift>-synthetic.tdms` (TDMS carries the
//! start time stamp), with a `manifest.toml` for `loadercal batch`, each machine's
//! machine file and channel map under `machines/<machine_id>/`, each log's truth
//! `<stem>.truth.toml`, `scale_tickets-synthetic.csv` (every log's truck net mass from
//! the truth with a scale error) and `fleet-truth-synthetic.toml`.
//!
//! The truth is richer than what the batch is told: each machine's real bucket is
//! heavier or lighter than its machine file says (a bias the scale tickets reveal),
//! every log has its own pressure-sensor offsets, and one machine's lift piston
//! pressure sensor drifts by `drift_bar_per_day` (the empty-bucket drift shows it).
//! Units: SI; the logs in s, deg and bar. Determinism: every log draws from its own
//! stream (seed and file path), so the same seed gives byte-identical files.

use std::fmt::Write as _;

use anyhow::bail;
use rayon::prelude::*;

use super::Noise;
use super::cycles::{self, LoadingSpec};
use crate::log::csv::fields::{civil_from_days, days_from_civil};
use crate::machine::Machine;
use crate::math::Real;

/// The fleet's shape.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetPlan {
    pub machines: usize,
    pub days: usize,
    pub logs_per_day: usize,
    /// Loading cycles per log (each about 20 s).
    pub cycles: usize,
    pub sample_rate_hz: Real,
    /// The first day (YYYY-MM-DD).
    pub first_date: String,
    /// The drift of the last machine's lift piston pressure sensor (bar per day).
    pub drift_bar_per_day: Real,
}

impl Default for FleetPlan {
    fn default() -> FleetPlan {
        FleetPlan {
            machines: 2,
            days: 2,
            logs_per_day: 2,
            cycles: 3,
            sample_rate_hz: 50.0,
            first_date: "2025-06-02".into(),
            drift_bar_per_day: 0.5,
        }
    }
}

/// The text of the machine file every fleet machine copies: the file `path`
/// (--machine) names, else the bundled reference machine's.
pub fn machine_text(path: Option<&std::path::Path>) -> anyhow::Result<String> {
    match path {
        Some(p) => crate::input::read_text(p, "the machine file"),
        None => Ok(crate::machine::REFERENCE_TOML.to_string()),
    }
}

/// The most logs one fleet may hold (bounded time and disk).
pub const MAX_LOGS: usize = 100_000;

/// The name of the fleet's scale-ticket table.
pub const TICKETS_FILE: &str = "scale_tickets-synthetic.csv";

/// What a machine of the fleet really is.
#[derive(Debug, Clone, PartialEq)]
struct MachineTruth {
    id: String,
    /// Real bucket mass minus the machine file's (kg).
    bucket_delta_kg: Real,
    /// The largest load its operators dig (kg).
    max_load_kg: Real,
    /// The lift piston sensor's drift (bar per day).
    drift_bar_per_day: Real,
}

/// The files of a fleet (path relative to the output folder, bytes) and a count of logs.
pub struct Fleet {
    pub files: Vec<(String, Vec<u8>)>,
    pub logs: usize,
    pub samples: usize,
}

/// The date `days` after `first` (both YYYY-MM-DD).
pub fn date_after(first: &str, days: usize) -> anyhow::Result<String> {
    let (y, m, d, ..) = super::campaign::parse_date(first, "00:00:00")?;
    let z = days_from_civil(y as i64, m as u32, d as u32) + days as i64;
    let (y, m, d) = civil_from_days(z);
    Ok(format!("{y:04}-{m:02}-{d:02}"))
}

fn machines(plan: &FleetPlan, seed: u64) -> Vec<MachineTruth> {
    (0..plan.machines)
        .map(|k| {
            let id = format!("SYN-WL-{:03}", k + 1);
            let mut n = Noise::new(seed, &format!("fleet/{id}"));
            MachineTruth {
                bucket_delta_kg: (2.0 * n.uniform() - 1.0) * 60.0,
                max_load_kg: 3000.0 + 1485.0 * n.uniform(),
                drift_bar_per_day: if k + 1 == plan.machines && plan.machines > 1 {
                    plan.drift_bar_per_day
                } else {
                    0.0
                },
                id,
            }
        })
        .collect()
}

/// The loading spec of one log: short cycles at the fleet's rate.
fn spec_of(plan: &FleetPlan, mt: &MachineTruth, date: &str, shift: usize) -> LoadingSpec {
    let mut t = toml::Table::new();
    let mut set = |k: &str, v: toml::Value| {
        t.insert(k.into(), v);
    };
    set("file", format!("shift-{}-synthetic.tdms", shift + 1).into());
    set("date", date.into());
    set(
        "start_time",
        format!("{:02}:00:00", 6 + 2 * (shift % 8)).into(),
    );
    set("cycles", (plan.cycles as i64).into());
    set("sample_rate_hz", plan.sample_rate_hz.into());
    set(
        "load_kg",
        toml::Value::Array(vec![0.0.into(), mt.max_load_kg.into()]),
    );
    set("approach_s", 1.0.into());
    set("dig_s", 3.0.into());
    set("carry_s", 4.0.into());
    set("pause_s", 1.0.into());
    set("speed_m_per_s", 0.2.into());
    set("pressure_offset_bar", 0.3.into());
    LoadingSpec::with_overrides(&t, "synth --fleet").expect("the fleet's loading spec is valid")
}

/// Generates the fleet on the machine `m` (whose file text is `machine_toml`).
pub fn generate(
    plan: &FleetPlan,
    m: &Machine,
    machine_toml: &str,
    seed: u64,
) -> anyhow::Result<Fleet> {
    let logs = plan.machines * plan.days * plan.logs_per_day;
    if plan.machines == 0 || plan.days == 0 || plan.logs_per_day == 0 || logs > MAX_LOGS {
        bail!(
            "--fleet {} --days {} --logs-per-day {}: expected at least one of each and at most {MAX_LOGS} logs in all ({logs})",
            plan.machines,
            plan.days,
            plan.logs_per_day
        );
    }
    let fleet = machines(plan, seed);
    let mut tasks = Vec::new();
    for k in 0..fleet.len() {
        for day in 0..plan.days {
            let date = date_after(&plan.first_date, day)?;
            for shift in 0..plan.logs_per_day {
                tasks.push((k, day, date.clone(), shift));
            }
        }
    }
    // Every log on its own stream: generated in parallel, written in a fixed order.
    let logs_made: Vec<anyhow::Result<Made>> = tasks
        .par_iter()
        .map(|(k, day, date, shift)| one_log(plan, &fleet[*k], m, date, *day, *shift, seed))
        .collect();
    let mut files = Vec::new();
    let mut tickets = String::from(
        "# SYNTHETIC truck-scale tickets (loadercal synth --fleet): the truth's net mass with a scale error\nmachine_id,time,truck,net_kg\n",
    );
    let mut samples = 0;
    let mut maps: Vec<Option<String>> = vec![None; fleet.len()];
    for ((k, ..), made) in tasks.iter().zip(logs_made) {
        let made = made?;
        samples += made.samples;
        tickets.push_str(&made.ticket);
        maps[*k].get_or_insert(made.map);
        files.extend(made.files);
    }
    for (mt, map) in fleet.iter().zip(maps) {
        let dir = format!("machines/{}", mt.id);
        files.push((
            format!("{dir}/machine.toml"),
            machine_file(machine_toml, mt),
        ));
        if let Some(map) = map {
            files.push((format!("{dir}/channels.map.toml"), map.into_bytes()));
        }
    }
    files.push((TICKETS_FILE.into(), tickets.into_bytes()));
    files.push(("manifest.toml".into(), manifest(&fleet).into_bytes()));
    files.push((
        "fleet-truth-synthetic.toml".into(),
        fleet_truth(&fleet, seed).into_bytes(),
    ));
    files.push(("README.md".into(), readme(plan, seed).into_bytes()));
    Ok(Fleet {
        files,
        logs,
        samples,
    })
}

/// One log made: its files (log and truth), its ticket row, its map and size.
struct Made {
    files: Vec<(String, Vec<u8>)>,
    ticket: String,
    map: String,
    samples: usize,
}

fn one_log(
    plan: &FleetPlan,
    mt: &MachineTruth,
    m: &Machine,
    date: &str,
    day: usize,
    shift: usize,
    seed: u64,
) -> anyhow::Result<Made> {
    let mut real = m.clone();
    real.bucket.mass += mt.bucket_delta_kg;
    let spec = spec_of(plan, mt, date, shift);
    let path = format!("{}/{date}/{}", mt.id, spec.file);
    let mut log = cycles::generate(&spec, &real, None, seed ^ hash(&path))?;
    let drift = mt.drift_bar_per_day * day as Real;
    add_offset(&mut log, "p_lift_piston", drift);
    log.truth.pressure_offsets_bar[0] += drift;
    log.truth.note = format!(
        "SYNTHETIC fleet log of {} (bucket {:+.1} kg against its machine file, lift piston drift {drift:+.2} bar)",
        mt.id, mt.bucket_delta_kg
    );
    let stem = path.trim_end_matches(".tdms").to_string();
    let mut ticket_row = String::new();
    ticket(&mut ticket_row, mt, &log, seed, &path);
    Ok(Made {
        samples: log.table.rows.len(),
        map: log.table.map_toml(),
        files: vec![
            (path, log.table.render()?),
            (format!("{stem}.truth.toml"), log.truth_toml().into_bytes()),
        ],
        ticket: ticket_row,
    })
}

/// FNV-1a of a path: each log's own seed.
fn hash(s: &str) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in s.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

/// Adds `bar` to every sample of the column with `role` (a sensor offset).
fn add_offset(log: &mut cycles::LoadingLog, role: &str, bar: Real) {
    let Some(k) = log
        .table
        .columns
        .iter()
        .position(|c| c.role.as_deref() == Some(role))
    else {
        return;
    };
    for row in &mut log.table.rows {
        if let Some(v) = row[k].as_mut() {
            *v = super::quantise(*v + bar, 0.01);
        }
    }
}

/// One ticket per log: the truck the log's cycles loaded, weighed 60 s after the last
/// dump; the scale reads the truth's net mass with a 0.2 % (1 sigma) gain error and a
/// 10 kg division.
fn ticket(out: &mut String, mt: &MachineTruth, log: &cycles::LoadingLog, seed: u64, path: &str) {
    let net: Real = log.truth.cycles.iter().map(|c| c.mass_kg).sum();
    let last = log
        .truth
        .cycles
        .iter()
        .map(|c| c.dump_end_s)
        .fold(0.0, Real::max);
    let mut n = Noise::new(seed, &format!("ticket/{path}"));
    let read = super::quantise(net * (1.0 + n.normal(0.002)), 10.0);
    let t = &log.table;
    let (h, mi, s) = {
        let p: Vec<Real> = t.time.split(':').filter_map(|v| v.parse().ok()).collect();
        (p[0], p[1], p[2])
    };
    let secs = (h * 3600.0 + mi * 60.0 + s + last + 60.0).round() as i64;
    let _ = writeln!(
        out,
        "{},{}T{:02}:{:02}:{:02},1,{read}",
        mt.id,
        t.date,
        secs / 3600,
        secs / 60 % 60,
        secs % 60
    );
}

fn machine_file(text: &str, mt: &MachineTruth) -> Vec<u8> {
    format!(
        "# SYNTHETIC machine file of {} (loadercal synth --fleet): the nominal machine; its real bucket is {:+.1} kg off (fleet-truth-synthetic.toml)\n{text}",
        mt.id, mt.bucket_delta_kg
    )
    .into_bytes()
}

fn manifest(fleet: &[MachineTruth]) -> String {
    let mut s = String::from(
        "# SYNTHETIC fleet manifest (loadercal synth --fleet), read by `loadercal batch`.\n# Paths relative to this file; logs are globs (`*` within one path segment).\nschema = 1\nscale_tickets = \"scale_tickets-synthetic.csv\"\n",
    );
    for mt in fleet {
        let _ = write!(
            s,
            "\n[[machine]]\nmachine_id = \"{id}\"\nmachine = \"machines/{id}/machine.toml\"\nmap = \"machines/{id}/channels.map.toml\"\nlogs = [\"{id}/*/*.tdms\"]\n",
            id = mt.id
        );
    }
    s
}

fn fleet_truth(fleet: &[MachineTruth], seed: u64) -> String {
    let mut s = format!(
        "# SYNTHETIC truth of the fleet (loadercal synth --fleet, seed {seed}); each log's own truth is <stem>.truth.toml\n"
    );
    for mt in fleet {
        let _ = write!(
            s,
            "\n[[machine]]\nmachine_id = \"{}\"\nbucket_delta_kg = {}\nmax_load_kg = {}\nlift_piston_drift_bar_per_day = {}\n",
            mt.id, mt.bucket_delta_kg, mt.max_load_kg, mt.drift_bar_per_day
        );
    }
    s
}

fn readme(plan: &FleetPlan, seed: u64) -> String {
    format!(
        "# SYNTHETIC fleet (loadercal synth --fleet {} --days {}, seed {seed})\n\nNot a measurement. {} machines x {} days x {} logs, each {} loading cycles at {} Hz, in\n`<machine_id>/<date>/shift-<k>-synthetic.tdms`, each with its truth beside it.\nEvery machine's real bucket differs from its machine file (fleet-truth-synthetic.toml);\nthe last machine's lift piston pressure sensor drifts by {} bar per day.\n\n    loadercal batch manifest.toml --out dataset\n    loadercal fleet dataset\n",
        plan.machines,
        plan.days,
        plan.machines,
        plan.days,
        plan.logs_per_day,
        plan.cycles,
        plan.sample_rate_hz,
        plan.drift_bar_per_day
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dates_step_over_month_ends() {
        // 2025-06-29 + 3 days is 2025-07-02 (June has 30 days).
        assert_eq!(date_after("2025-06-29", 3).unwrap(), "2025-07-02");
        assert_eq!(date_after("2024-02-28", 1).unwrap(), "2024-02-29");
    }

    #[test]
    fn a_small_fleet_has_its_layout_and_is_deterministic() {
        let plan = FleetPlan {
            cycles: 1,
            sample_rate_hz: 10.0,
            ..FleetPlan::default()
        };
        let m = Machine::reference();
        let a = generate(&plan, &m, crate::machine::REFERENCE_TOML, 3).unwrap();
        let b = generate(&plan, &m, crate::machine::REFERENCE_TOML, 3).unwrap();
        assert_eq!(a.logs, 8);
        assert!(a.files == b.files);
        let names: Vec<&str> = a.files.iter().map(|(n, _)| n.as_str()).collect();
        assert!(names.contains(&"SYN-WL-002/2025-06-03/shift-2-synthetic.tdms"));
        assert!(names.contains(&"machines/SYN-WL-001/channels.map.toml"));
        let tickets = &a.files.iter().find(|(n, _)| n == TICKETS_FILE).unwrap().1;
        // One ticket per log, after the header and the comment.
        assert_eq!(String::from_utf8_lossy(tickets).lines().count(), 2 + 8);
    }
}
