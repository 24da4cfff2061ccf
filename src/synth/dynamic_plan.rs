//! The test plan of a SYNTHETIC dynamic campaign: calibration lifts (each load lifted
//! and lowered at each speed, with a curl before and a dump after) and the held-out
//! loading cycles (dig against the pile with the payload filling, curl, one
//! continuous lift, dump, lower), as logs plus the calibration table and the truth of
//! every held-out lift; [`files`] assembles the whole folder `synth-dynamics`
//! writes. Units: s, m, kg, N.

use super::Table;
use super::dynamic::{Path, Scenario, log, payload};
use super::dynamic_truth::DynamicTruth;
use super::lagrange::Payload;
use crate::machine::Machine;
use crate::math::{Real, Vec2, v2};

/// The file name of a calibration lift log.
pub fn calibration_file(load_kg: Real, dur_s: Real) -> String {
    format!("dyn-cal-{load_kg}kg-{dur_s}s-synthetic.csv")
}

/// One calibration lift of the plan: its load (kg), duration (s), commanded path, the
/// weight as a body, and its log's file name.
pub struct CalibrationLift {
    pub load_kg: Real,
    pub duration_s: Real,
    pub path: Path,
    pub weight: Payload,
    pub file: String,
}

/// The calibration lifts of a truth: each load lifted and lowered in each duration,
/// after a curl (and an uncurl after).
pub fn calibration_lifts(t: &DynamicTruth) -> Vec<CalibrationLift> {
    let c = &t.calibration;
    let mut out = Vec::new();
    for &load in &c.loads_kg {
        for &dur in &c.durations_s {
            let mut p = Path::minimum_jerk([c.low_m, c.dig_m]);
            p.hold(1.5);
            p.go_in([c.low_m, c.carry_m], 1.6);
            p.hold(1.0);
            p.go_in([c.high_m, c.carry_m], dur);
            p.hold(1.5);
            p.go_in([c.low_m, c.carry_m], dur);
            p.hold(1.0);
            p.go_in([c.low_m, c.dig_m], 1.6);
            p.hold(1.0);
            out.push(CalibrationLift {
                load_kg: load,
                duration_s: dur,
                path: p,
                weight: payload(load, c.weight_cog_m, c.weight_radius_of_gyration_m),
                file: calibration_file(load, dur),
            });
        }
    }
    out
}

/// The log of one calibration lift.
pub fn calibration_log(
    t: &DynamicTruth,
    m: &Machine,
    seed: u64,
    c: &CalibrationLift,
) -> anyhow::Result<Table> {
    let title = format!(
        "dynamic calibration: {} kg lifted and lowered in {} s",
        c.load_kg, c.duration_s
    );
    let w = c.weight;
    let sc = Scenario {
        path: &c.path,
        load: &|_| w,
        ext: &|_, _| Vec2::zeros(),
    };
    log(t, m, seed, &c.file, &title, &sc)
}

/// The calibration logs and their table (csv: `log`, `payload [kg]`).
pub fn calibration(
    t: &DynamicTruth,
    m: &Machine,
    seed: u64,
) -> anyhow::Result<(Vec<Table>, String)> {
    let mut tables = Vec::new();
    let mut table = String::from("log,payload [kg]\n");
    for c in calibration_lifts(t) {
        tables.push(calibration_log(t, m, seed, &c)?);
        table.push_str(&format!("{},{}\n", c.file, c.load_kg));
    }
    Ok((tables, table))
}

/// One held-out lift's truth.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiftTruth {
    pub start_s: Real,
    pub end_s: Real,
    pub payload: Payload,
}

/// The held-out loading log and the truth of each lift.
pub fn loading(
    t: &DynamicTruth,
    m: &Machine,
    seed: u64,
) -> anyhow::Result<(Table, Vec<LiftTruth>)> {
    let l = &t.loading;
    let mut p = Path::minimum_jerk([l.ground_l1ex_m, l.dig_m]);
    p.hold(2.0);
    // (fill start, fill end, dump start, dump end) per cycle.
    let mut phases = Vec::new();
    let mut truths = Vec::new();
    for (i, &mass) in l.payload_kg.iter().enumerate() {
        let fill0 = p.now;
        p.hold(2.0);
        let (_, fill1) = p.go_in([l.ground_l1ex_m, l.carry_m], 1.2);
        p.hold(0.3);
        let (ls, le) = p.go_in([l.top_m, l.carry_m], l.lift_s[i]);
        p.hold(1.0);
        let (d0, d1) = p.go_in([l.top_m, l.dump_m], 1.5);
        p.hold(0.5);
        p.go_in([l.ground_l1ex_m, l.dig_m], 3.5);
        p.hold(l.gap_s[i]);
        let cog = [
            l.payload_cog_m[0] + l.cog_offset_m[i][0],
            l.payload_cog_m[1] + l.cog_offset_m[i][1],
        ];
        let load = payload(mass, cog, l.payload_radius_of_gyration_m);
        phases.push((fill0, fill1, d0, d1, load));
        truths.push(LiftTruth {
            start_s: ls,
            end_s: le,
            payload: load,
        });
    }
    let load_at = |t: Real| -> Payload {
        for &(f0, f1, d0, d1, load) in &phases {
            if t >= f0 && t <= d1 {
                let share = if t < f1 {
                    (t - f0) / (f1 - f0)
                } else if t > d0 {
                    1.0 - (t - d0) / (d1 - d0)
                } else {
                    1.0
                };
                return Payload {
                    mass: load.mass * share,
                    inertia: load.inertia * share,
                    ..load
                };
            }
        }
        Payload::default()
    };
    let ext = |_t: Real, q: [Real; 2]| -> Vec2 {
        let span = (l.contact_until_m - l.ground_l1ex_m).max(1e-6);
        let share = ((l.contact_until_m - q[0]) / span).clamp(0.0, 1.0);
        v2(l.pile_force_n[0], l.pile_force_n[1]) * share
    };
    let sc = Scenario {
        path: &p,
        load: &load_at,
        ext: &ext,
    };
    let title = format!(
        "{} loading cycles lifted in one continuous motion",
        l.payload_kg.len()
    );
    Ok((log(t, m, seed, &l.file, &title, &sc)?, truths))
}

/// The truth of the held-out lifts as CSV.
pub fn truth_csv(truths: &[LiftTruth]) -> String {
    let mut s = String::from(
        "# SYNTHETIC: the truth of each held-out lift (loadercal synth-dynamics)\nlift,start [s],end [s],payload [kg],cog x [m],cog z [m],inertia [kg m^2]\n",
    );
    for (i, t) in truths.iter().enumerate() {
        s.push_str(&format!(
            "{},{},{},{},{},{},{}\n",
            i + 1,
            t.start_s,
            t.end_s,
            t.payload.mass,
            t.payload.cog.x,
            t.payload.cog.y,
            t.payload.inertia
        ));
    }
    s
}

/// A file to write: its name in the folder and its bytes.
pub type NamedFile = (String, Vec<u8>);

/// Every file of a SYNTHETIC dynamic campaign (name, bytes), in the order written:
/// the calibration table, the loading log's truth (unless `calibration_only`), each
/// log and its channel map, `truth.toml` and `README.md`; and one summary line per
/// log. The same seed gives the same bytes (the demo's `data/demo/dynamics/` is
/// compared with it).
pub fn files(
    t: &DynamicTruth,
    m: &Machine,
    seed: u64,
    calibration_only: bool,
) -> anyhow::Result<(Vec<NamedFile>, String)> {
    let (mut tables, table) = calibration(t, m, seed)?;
    let mut files: Vec<NamedFile> = vec![(t.calibration.table.clone(), table.into_bytes())];
    if !calibration_only {
        let (log, lifts) = loading(t, m, seed)?;
        files.push((t.loading.truth.clone(), truth_csv(&lifts).into_bytes()));
        tables.push(log);
    }
    let mut text = String::new();
    for tb in &tables {
        files.push((tb.file.clone(), tb.render()?));
        files.push((tb.map_file(), tb.map_toml().into_bytes()));
        text.push_str(&format!(
            "{:<44} {:>7} samples  {}\n",
            tb.file,
            tb.rows.len(),
            tb.title
        ));
    }
    files.push((
        "truth.toml".into(),
        format!(
            "# The SYNTHETIC truth this folder was made from (loadercal synth-dynamics, seed {seed}).\n{}",
            t.to_toml()
        )
        .into_bytes(),
    ));
    files.push(("README.md".into(), readme(t, seed, &tables).into_bytes()));
    Ok((files, text))
}

/// The folder's README: how it was made and what each file is (samples, duration).
fn readme(t: &DynamicTruth, seed: u64, tables: &[Table]) -> String {
    let mut s = format!(
        "# SYNTHETIC dynamic campaign (loadercal synth-dynamics, seed {seed})\n\n\
         Not a measurement. Made from `truth.toml`: positions by the numerical model, \
         cylinder forces by Lagrange's equations over every body (radii of gyration in \
         the truth) with the payload as a body with its own inertia, {:?}/{:?} friction \
         in the lift/tilt cylinders, {} Hz, {} bar and {} deg noise (logged at {} bar and \
         {} deg resolution). Made again, byte for byte, with (DIR = this folder; \
         `--truth` a copy of `truth.toml` outside it for another truth):\n\n\
         ```\nloadercal synth-dynamics --seed {seed} --out DIR --force\n```\n\n\
         - `{}`: the calibration lifts (`loadercal fit-dynamics {} --out dynamics.toml`)\n",
        t.friction.lift.model,
        t.friction.tilt.model,
        t.sample_rate_hz,
        t.pressure_noise_bar,
        t.angle_noise_deg,
        t.pressure_resolution_bar,
        t.angle_resolution_deg,
        t.calibration.table,
        t.calibration.table,
    );
    if tables.iter().any(|tb| tb.file == t.loading.file) {
        s.push_str(&format!(
            "- `{}`: held-out loading cycles (`loadercal payload {} --dynamics dynamics.toml`), \
             truth of each lift in `{}`\n",
            t.loading.file, t.loading.file, t.loading.truth
        ));
    }
    s.push_str("\n| file | what | samples | duration [s] |\n|---|---|---|---|\n");
    for tb in tables {
        let dur = tb.rows.len().saturating_sub(1) as Real / t.sample_rate_hz;
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} |\n",
            tb.file,
            tb.title,
            tb.rows.len(),
            dur
        ));
    }
    s
}
