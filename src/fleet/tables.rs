//! The dataset's tables as columns (names SQL-friendly, units in each name's suffix
//! and in the Parquet field metadata): `lifts`, `trucks`, `logs` and
//! `scale_tickets`. The partition columns `machine_id` and `date` are not in the
//! files: they are the Hive folders `machine_id=.../date=...` every engine reads.

use super::parquet::Col;
use super::weigh::{LiftRow, PerSample, TruckRow, Weighed};

/// The names of the channel statistics in `logs` (min, mean, max of six channels).
const STATS: [[&str; 3]; 6] = [
    ["l1ex_min_m", "l1ex_mean_m", "l1ex_max_m"],
    ["l2ex_min_m", "l2ex_mean_m", "l2ex_max_m"],
    [
        "p_lift_piston_min_bar",
        "p_lift_piston_mean_bar",
        "p_lift_piston_max_bar",
    ],
    [
        "p_lift_rod_min_bar",
        "p_lift_rod_mean_bar",
        "p_lift_rod_max_bar",
    ],
    [
        "p_tilt_piston_min_bar",
        "p_tilt_piston_mean_bar",
        "p_tilt_piston_max_bar",
    ],
    [
        "p_tilt_rod_min_bar",
        "p_tilt_rod_mean_bar",
        "p_tilt_rod_max_bar",
    ],
];

/// What identifies a log's rows: its path, the input's SHA-256 and the log's start.
pub struct Ident<'a> {
    pub rel: &'a str,
    pub input_sha256: &'a str,
    pub start_epoch_s: Option<f64>,
}

fn text(n: usize, v: &str) -> Vec<Option<String>> {
    vec![Some(v.to_string()); n]
}

fn epoch(id: &Ident, t: impl Iterator<Item = f64>) -> Vec<Option<f64>> {
    t.map(|t| id.start_epoch_s.map(|s| s + t)).collect()
}

/// The `lifts` table of one log.
pub fn lifts(id: &Ident, method: &str, l: &[LiftRow]) -> Vec<Col> {
    let f = |g: fn(&LiftRow) -> f64| l.iter().map(|r| Some(g(r))).collect::<Vec<_>>();
    let o = |g: fn(&LiftRow) -> Option<f64>| l.iter().map(g).collect::<Vec<_>>();
    vec![
        Col::text("log_path", text(l.len(), id.rel)),
        Col::text("log_sha256", text(l.len(), id.input_sha256)),
        Col::i64("lift", l.iter().map(|r| r.lift).collect()),
        Col::i64("truck", l.iter().map(|r| r.truck).collect()),
        Col::text("method", text(l.len(), method)),
        Col::f64("start_s", "s", f(|r| r.start_s)),
        Col::f64("end_s", "s", f(|r| r.end_s)),
        Col::f64("start_epoch_s", "s", epoch(id, l.iter().map(|r| r.start_s))),
        Col::f64("window_start_s", "s", f(|r| r.window_start_s)),
        Col::f64("window_end_s", "s", f(|r| r.window_end_s)),
        Col::f64("payload_kg", "kg", f(|r| r.payload_kg)),
        Col::f64("payload_u_kg", "kg", f(|r| r.payload_u_kg)),
        Col::f64("load_dx_m", "m", o(|r| r.load_dx_m)),
        Col::f64("l1ex_m", "m", f(|r| r.l1ex_m)),
        Col::f64("obs", "1", o(|r| r.obs)),
        Col::f64("payload_spread_kg", "kg", o(|r| r.payload_spread_kg)),
        Col::f64("quasi_static_kg", "kg", o(|r| r.quasi_static_kg)),
        Col::f64("residual_rms_lift_n", "N", o(|r| r.residual_rms_lift_n)),
    ]
}

/// The `trucks` table of one log.
pub fn trucks(id: &Ident, t: &[TruckRow]) -> Vec<Col> {
    let f = |g: fn(&TruckRow) -> f64| t.iter().map(|r| Some(g(r))).collect::<Vec<_>>();
    let i = |g: fn(&TruckRow) -> i64| t.iter().map(g).collect::<Vec<_>>();
    vec![
        Col::text("log_path", text(t.len(), id.rel)),
        Col::i64("truck", i(|r| r.truck)),
        Col::i64("lifts", i(|r| r.lifts)),
        Col::i64("first_lift", i(|r| r.first_lift)),
        Col::i64("last_lift", i(|r| r.last_lift)),
        Col::f64("start_s", "s", f(|r| r.start_s)),
        Col::f64("end_s", "s", f(|r| r.end_s)),
        Col::f64("start_epoch_s", "s", epoch(id, t.iter().map(|r| r.start_s))),
        Col::f64("end_epoch_s", "s", epoch(id, t.iter().map(|r| r.end_s))),
        Col::f64("total_kg", "kg", f(|r| r.total_kg)),
        Col::f64("total_u_kg", "kg", f(|r| r.total_u_kg)),
    ]
}

/// The facts of a log's `logs` row that do not come from its weighing.
pub struct LogFacts<'a> {
    pub id: Ident<'a>,
    pub log_bytes: u64,
    pub params_sha256: &'a str,
    pub part: &'a str,
    pub machine_file: &'a str,
}

/// The one-row `logs` table of a log: weighed, or failed with `error`.
pub fn log_row(f: &LogFacts, w: Result<&Weighed, &str>) -> Vec<Col> {
    let ok = w.ok();
    let num = |g: fn(&Weighed) -> f64| vec![ok.map(g)];
    let int = |g: fn(&Weighed) -> usize| vec![ok.map_or(0, |w| g(w) as i64)];
    let mut cols = vec![
        Col::text("log_path", text(1, f.id.rel)),
        Col::text("log_sha256", text(1, f.id.input_sha256)),
        Col::i64("log_bytes", vec![f.log_bytes as i64]),
        Col::text("params_sha256", text(1, f.params_sha256)),
        Col::text("part", text(1, f.part)),
        Col::text("tool_version", text(1, env!("CARGO_PKG_VERSION"))),
        Col::text("machine_file", text(1, f.machine_file)),
        Col::text("method", vec![ok.map(|w| w.method.to_string())]),
        Col::text("start_time", vec![ok.and_then(|w| w.start_time.clone())]),
        Col::f64("start_epoch_s", "s", vec![f.id.start_epoch_s]),
        Col::f64("duration_s", "s", num(|w| w.duration_s)),
        Col::i64("samples", int(|w| w.samples)),
        Col::i64("lifts", int(|w| w.lifts.len())),
        Col::i64("rejected_lifts", int(|w| w.rejected_lifts)),
        Col::i64("trucks", int(|w| w.trucks.len())),
        Col::f64(
            "total_kg",
            "kg",
            num(|w| w.lifts.iter().map(|l| l.payload_kg).sum()),
        ),
        Col::f64(
            "empty_level_kg",
            "kg",
            vec![ok.and_then(|w| w.empty_level_kg)],
        ),
        Col::i64("contact_samples", int(|w| w.contact_samples)),
        Col::i64("blank_samples", int(|w| w.blank_samples)),
        Col::text("warnings", vec![ok.map(|w| w.warnings.join("; "))]),
        Col::text("error", vec![w.err().map(str::to_string)]),
    ];
    for (k, names) in STATS.iter().enumerate() {
        for (j, name) in names.iter().enumerate() {
            let unit = if k < 2 { "m" } else { "bar" };
            cols.push(Col::f64(name, unit, vec![ok.and_then(|w| w.stats[k][j])]));
        }
    }
    cols
}

/// The `samples` table of one log: every sample's calibrated channels (m, bar,
/// deg), the cylinder forces from the pressures (N), the quasi-static external force
/// at P and its payload (N, kg), and in static weighing the CoG-independent payload,
/// its u and the contact flag (null in motion). Blanks are nulls.
pub fn samples(id: &Ident, p: &PerSample) -> Vec<Col> {
    let s = &p.samples;
    let n = s.time.len();
    let scaled = |v: &[f64], k: f64| v.iter().map(|x| Some(x * k)).collect::<Vec<_>>();
    let some = |v: &[f64]| scaled(v, 1.0);
    let or_null = |v: Option<&Vec<f64>>| v.map_or(vec![None; n], |v| some(v));
    let angle = |k: usize| {
        s.angles.as_ref().map_or(vec![None; n], |a| {
            scaled(&a[k], 180.0 / std::f64::consts::PI)
        })
    };
    vec![
        Col::text("log_path", text(n, id.rel)),
        Col::i64("sample", (0..n as i64).collect()),
        Col::f64("time_s", "s", some(&s.time)),
        Col::f64("time_epoch_s", "s", epoch(id, s.time.iter().copied())),
        Col::f64("l1ex_m", "m", some(&s.l1ex)),
        Col::f64("l2ex_m", "m", some(&s.l2ex)),
        Col::f64("boom_angle_deg", "deg", angle(0)),
        Col::f64("bellcrank_to_boom_deg", "deg", angle(1)),
        Col::f64("p_lift_piston_bar", "bar", scaled(&s.p[0], 1e-5)),
        Col::f64("p_lift_rod_bar", "bar", scaled(&s.p[1], 1e-5)),
        Col::f64("p_tilt_piston_bar", "bar", scaled(&s.p[2], 1e-5)),
        Col::f64("p_tilt_rod_bar", "bar", scaled(&s.p[3], 1e-5)),
        Col::f64("lift_force_total_n", "N", some(&p.series.lift_n)),
        Col::f64("tilt_force_n", "N", some(&p.series.tilt_n)),
        Col::f64("fx_at_p_n", "N", some(&p.series.fx_n)),
        Col::f64("fz_at_p_n", "N", some(&p.series.fz_n)),
        Col::f64("payload_at_p_kg", "kg", some(&p.series.payload_kg)),
        Col::f64("obs", "1", some(&p.series.obs)),
        Col::f64("payload_kg", "kg", or_null(p.mass_kg.as_ref())),
        Col::f64("payload_u_kg", "kg", or_null(p.mass_u_kg.as_ref())),
        Col::flag(
            "contact",
            p.contact
                .as_ref()
                .map_or(vec![None; n], |c| c.iter().map(|b| Some(*b)).collect()),
        ),
    ]
}

/// One scale ticket: when the truck was weighed, its id and the net mass (kg).
#[derive(Debug, Clone, PartialEq)]
pub struct Ticket {
    pub time: String,
    pub time_epoch_s: f64,
    pub truck: String,
    pub net_kg: f64,
}

/// The `scale_tickets` table of one machine.
pub fn tickets(t: &[Ticket]) -> Vec<Col> {
    vec![
        Col::text("time", t.iter().map(|x| Some(x.time.clone())).collect()),
        Col::f64(
            "time_epoch_s",
            "s",
            t.iter().map(|x| Some(x.time_epoch_s)).collect(),
        ),
        Col::text(
            "ticket_truck",
            t.iter().map(|x| Some(x.truck.clone())).collect(),
        ),
        Col::f64("net_kg", "kg", t.iter().map(|x| Some(x.net_kg)).collect()),
    ]
}
