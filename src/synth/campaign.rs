//! The test plan of a truth turned into logs: sensor-calibration session, steady-state
//! lift and tilt sweeps, continuous cycles, four scale-test loads with their table,
//! and a push test (docs/model.md §10, §11, §13, §14).
//!
//! Motions are smooth (a half-cosine speed profile per move); the physics is
//! quasi-static: at every sample the pose comes from forward kinematics of the
//! commanded extensions, the forces from [`super::truth_forces`] with the test's
//! external force at P, plus actuator friction while a cylinder moves.

use anyhow::{Context, bail};

use super::truth::{Campaign, Cycle, Sweep, Truth};
use super::{Column, Noise, Table, quantise, truth_forces};
use crate::machine::{Cylinder, Machine};
use crate::math::{Real, Vec2, deg, v2};
use crate::model::kinematics;

/// Kilograms per pound (the international avoirdupois pound, exact by definition).
pub const KG_PER_LB: Real = 0.453_592_37;

/// What a campaign writes: file names (relative to the output folder) and their bytes,
/// in writing order, and one summary line per log.
#[derive(Debug, Clone)]
pub struct Output {
    pub files: Vec<(String, Vec<u8>)>,
    pub logs: Vec<LogSummary>,
    /// The logs as generated (before rendering), in writing order.
    pub tables: Vec<Table>,
}

/// One log of a campaign.
#[derive(Debug, Clone, PartialEq)]
pub struct LogSummary {
    pub file: String,
    pub title: String,
    pub rows: usize,
    pub duration_s: Real,
}

/// Parses a campaign date `YYYY-MM-DD` and time `HH:MM:SS`.
pub fn parse_date(date: &str, time: &str) -> anyhow::Result<(u16, u8, u8, u16, u8, Real)> {
    let bad =
        || anyhow::anyhow!("campaign date/time '{date} {time}': expected YYYY-MM-DD and HH:MM:SS");
    let d: Vec<&str> = date.split('-').collect();
    let t: Vec<&str> = time.split(':').collect();
    if d.len() != 3 || t.len() != 3 {
        return Err(bad());
    }
    let y: u16 = d[0].parse().map_err(|_| bad())?;
    let mo: u8 = d[1].parse().map_err(|_| bad())?;
    let da: u8 = d[2].parse().map_err(|_| bad())?;
    let h: u16 = t[0].parse().map_err(|_| bad())?;
    let mi: u8 = t[1].parse().map_err(|_| bad())?;
    let s: Real = t[2].parse().map_err(|_| bad())?;
    if !(1900..=9999).contains(&y)
        || !(1..=12).contains(&mo)
        || !(1..=31).contains(&da)
        || h > 23
        || mi > 59
        || !(0.0..60.0).contains(&s)
    {
        return Err(bad());
    }
    Ok((y, mo, da, h, mi, s))
}

// ---------------------------------------------------------------------------
// Motion

pub(super) use super::path::Path;

// ---------------------------------------------------------------------------
// Sampling

/// Everything a log needs from the truth.
struct Ctx<'a> {
    truth: &'a Truth,
    m: &'a Machine,
    seed: u64,
}

impl Ctx<'_> {
    /// The sample times over `duration` s: nominal rate, jitter (clamped to 0.4 of a
    /// period, so time never runs backwards), written resolution; the first sample at 0.
    fn times(&self, noise: &mut Noise, duration: Real) -> Vec<Real> {
        let e = &self.truth.effects;
        let n = (duration * e.sample_rate_hz).floor() as usize + 1;
        let max_jitter = 0.4 / e.sample_rate_hz;
        (0..n)
            .map(|i| {
                let mut t = i as Real / e.sample_rate_hz;
                if i > 0 {
                    t += noise.normal(e.time_jitter_s).clamp(-max_jitter, max_jitter);
                }
                quantise(t, e.time_resolution_s)
            })
            .collect()
    }

    fn table(&self, file: &str, title: &str, columns: Vec<Column>) -> Table {
        Table {
            file: file.to_string(),
            title: title.to_string(),
            columns,
            rows: Vec::new(),
            date: self.truth.campaign.date.clone(),
            time: String::new(),
            sample_period_s: 1.0 / self.truth.effects.sample_rate_hz,
            seed: self.seed,
            holds: Vec::new(),
        }
    }

    /// A noisy, quantised, possibly blank cell.
    fn cell(&self, noise: &mut Noise, v: Real, std: Real, quantum: Real) -> Option<Real> {
        let v = quantise(v + noise.normal(std), quantum);
        if noise.chance(self.truth.effects.blank_probability) {
            None
        } else {
            Some(v)
        }
    }

    /// The two angle-sensor voltages (V) of a pose, noisy.
    fn angle_cells(&self, noise: &mut Noise, pose: &kinematics::Pose) -> [Option<Real>; 2] {
        let e = &self.truth.effects;
        let (std, q) = (
            e.sensor_noise.voltage_noise_v,
            e.sensor_noise.voltage_quantum_v,
        );
        let vb = e.boom_sensor.voltage(deg(pose.theta_boom));
        let vc = e.bellcrank_sensor.voltage(deg(pose.bellcrank_rel()));
        [self.cell(noise, vb, std, q), self.cell(noise, vc, std, q)]
    }

    /// A whole machine log: at each sample time the path's pose, the external force
    /// `ext(t)` at P (plus the ground's share), forces, friction, pressures, voltages.
    fn machine_log(
        &self,
        file: &str,
        title: &str,
        path: &Path,
        ext: &dyn Fn(Real) -> Vec2,
    ) -> anyhow::Result<Table> {
        let e = &self.truth.effects;
        let mut noise = Noise::new(self.seed, file);
        let mut table = self.table(file, title, machine_columns());
        table.holds = path.holds();
        let back = e.hydraulics.rod_back_pressure_bar * 1e5;
        let (pstd, pq) = (
            e.sensor_noise.pressure_noise_bar,
            e.sensor_noise.pressure_quantum_bar,
        );
        let weight_bucket = self.m.gravity_vector() * self.m.bucket.mass;
        let mut last: Option<(Real, Real, Vec2, crate::model::Forces)> = None;
        for t in self.times(&mut noise, path.now) {
            let ([l1, l2], [v1, v2]) = path.eval(t);
            let pose = kinematics::forward(self.m, l1, l2).map_err(|err| {
                anyhow::anyhow!("{file}: t = {t:.3} s: {err} (check the campaign plan)")
            })?;
            let ground = -weight_bucket * e.ground.share(l1);
            let load = ext(t) + ground;
            // Still periods repeat the same pose and load: reuse the last solution.
            let f = match last {
                Some((a, b, l, f)) if a == l1 && b == l2 && l == load => f,
                _ => truth_forces(self.m, &pose, load)
                    .with_context(|| format!("{file}: t = {t:.3} s"))?,
            };
            last = Some((l1, l2, load, f));
            let lift =
                f.lift_total / self.m.lift.count as Real + e.hydraulics.lift_friction.force(v1);
            let tilt = f.tilt / self.m.tilt.count as Real + e.hydraulics.tilt_friction.force(v2);
            let (lp, lr) = split(lift, &self.m.lift, back);
            let (tp, tr) = split(tilt, &self.m.tilt, back);
            let [vb, vc] = self.angle_cells(&mut noise, &pose);
            let mut row = vec![Some(t), vb, vc];
            for p in [lp, lr, tp, tr] {
                row.push(self.cell(&mut noise, p / 1e5, pstd, pq));
            }
            table.rows.push(row);
        }
        Ok(table)
    }
}

/// The channels of a machine log, in order, with their map roles.
fn machine_columns() -> Vec<Column> {
    vec![
        Column::new("Time", "s", None),
        Column::new("Boom Angle", "V", Some("boom_angle")),
        Column::new("Bellcrank Angle", "V", Some("bellcrank_angle")),
        Column::new("Lift Piston", "bar", Some("p_lift_piston")),
        Column::new("Lift Rod", "bar", Some("p_lift_rod")),
        Column::new("Tilt Piston", "bar", Some("p_tilt_piston")),
        Column::new("Tilt Rod", "bar", Some("p_tilt_rod")),
    ]
}

/// Piston and rod pressure (Pa) of one actuator carrying force `f` (N, push positive):
/// the low side sits at the back pressure `back` (Pa), the other side holds the force,
/// so that p_piston A_piston - p_rod A_annulus = f.
pub fn split(f: Real, cyl: &Cylinder, back: Real) -> (Real, Real) {
    let (ap, aa) = (cyl.piston_area(), cyl.annulus_area());
    let piston = (f + back * aa) / ap;
    if piston >= back {
        (piston, back)
    } else {
        (back, (back * ap - f) / aa)
    }
}

// ---------------------------------------------------------------------------
// The tests of a campaign

fn sweep_path(s: &Sweep, lift: bool) -> Path {
    let at = |x: Real| if lift { [x, s.held_m] } else { [s.held_m, x] };
    let mut path = Path::new(at(s.from_m));
    path.hold(s.still_s);
    let mut x = s.from_m;
    let dir = if s.to_m >= s.from_m { 1.0 } else { -1.0 };
    while (s.to_m - x) * dir > 1e-9 {
        let next = if (s.to_m - (x + dir * s.step_m)) * dir < 1e-9 {
            s.to_m
        } else {
            x + dir * s.step_m
        };
        path.go(at(next), s.speed_m_per_s);
        path.hold(s.still_s);
        x = next;
    }
    path
}

fn cycle_path(c: &Cycle, lift: bool) -> Path {
    let at = |x: Real| if lift { [x, c.held_m] } else { [c.held_m, x] };
    let mut path = Path::new(at(c.from_m));
    path.hold(c.pause_s);
    for _ in 0..c.cycles {
        path.go(at(c.to_m), c.speed_m_per_s);
        path.hold(c.pause_s);
        path.go(at(c.from_m), c.speed_m_per_s);
        path.hold(c.pause_s);
    }
    path
}

fn calibration_session(ctx: &Ctx) -> anyhow::Result<Table> {
    let plan = &ctx.truth.campaign.calibration;
    let e = &ctx.truth.effects;
    let mut noise = Noise::new(ctx.seed, &plan.file);
    let columns = vec![
        Column::new("Time", "s", None),
        Column::new("Pose", "", None),
        Column::new("L1ex", "mm", Some("l1ex")),
        Column::new("L2ex", "mm", Some("l2ex")),
        Column::new("Boom Angle", "V", Some("boom_angle")),
        Column::new("Bellcrank Angle", "V", Some("bellcrank_angle")),
    ];
    let mut table = ctx.table(
        &plan.file,
        "sensor-calibration session (hand-measured extensions)",
        columns,
    );
    let mut k = 0usize;
    let res_mm = e.calibration.tape_resolution_m * 1000.0;
    for &l1 in &plan.l1ex_m {
        for &l2 in &plan.l2ex_m {
            let Ok(pose) = kinematics::forward(ctx.m, l1, l2) else {
                continue; // a corner outside the workspace: the lab skips it
            };
            let t0 = k as Real * plan.pose_interval_s;
            k += 1;
            let m1 = quantise(
                (l1 + noise.normal(e.calibration.tape_error_m)) * 1000.0,
                res_mm,
            );
            let m2 = quantise(
                (l2 + noise.normal(e.calibration.tape_error_m)) * 1000.0,
                res_mm,
            );
            let times = ctx.times(&mut noise, plan.samples_per_pose as Real / e.sample_rate_hz);
            for t in times.into_iter().take(plan.samples_per_pose) {
                let [vb, vc] = ctx.angle_cells(&mut noise, &pose);
                let t = quantise(t0 + t, e.time_resolution_s);
                table
                    .rows
                    .push(vec![Some(t), Some(k as Real), Some(m1), Some(m2), vb, vc]);
            }
        }
    }
    if k < 3 {
        bail!(
            "campaign.calibration: only {k} of the poses l1ex_m x l2ex_m are reachable; expected at least 3"
        );
    }
    Ok(table)
}

fn scale_log(ctx: &Ctx, i: usize) -> anyhow::Result<Table> {
    let s = &ctx.truth.campaign.scale;
    let mut path = Path::new(s.in_pile);
    path.hold(1.0);
    let t_leave = path.now;
    path.go_in(s.carry, s.leave_s);
    path.hold(s.hold_s);
    let payload = ctx.m.gravity_vector() * s.payload_kg[i];
    let pile = v2(s.pile_force_n[0], s.pile_force_n[1]);
    let leave = s.leave_s;
    let ext = move |t: Real| {
        let left = ((t - t_leave) / leave).clamp(0.0, 1.0);
        payload + pile * (1.0 - left)
    };
    let title = format!(
        "scale test '{}': loaded bucket ({} kg) leaves the pile and holds still",
        s.tests[i], s.payload_kg[i]
    );
    ctx.machine_log(&s.files[i], &title, &path, &ext)
}

fn push_log(ctx: &Ctx) -> anyhow::Result<Table> {
    let p = &ctx.truth.campaign.push;
    // The machine's travel past first contact with the rig (x), as a path of its own.
    let mut travel = Path::new([-p.approach_m, 0.0]);
    travel.hold(p.pause_s);
    for _ in 0..p.phases {
        travel.go_in([p.travel_m, 0.0], p.push_s);
        travel.go_in([-p.approach_m, 0.0], p.release_s);
        travel.hold(p.pause_s);
    }
    let mut still = Path::new(p.pose);
    still.hold(travel.now);
    let (k, beta) = (p.stiffness_n_per_m, p.damping_n_s_per_m);
    let ext = move |t: Real| {
        let ([x, _], [xdot, _]) = travel.eval(t);
        // One-way spring-damper (docs/model.md §14), pushing the bucket back (-x).
        let f = if x >= 0.0 && xdot >= 0.0 {
            k * x + beta * xdot
        } else {
            0.0
        };
        v2(-f, 0.0)
    };
    ctx.machine_log(
        &p.file,
        "push test: three push/release phases against a one-way spring-damper rig",
        &still,
        &ext,
    )
}

/// The scale table: `test,scale [lb],soa [lb],log,scale_accuracy [lb]`.
fn scale_table(ctx: &Ctx) -> String {
    let s = &ctx.truth.campaign.scale;
    let mut noise = Noise::new(ctx.seed, &s.table);
    let mut out = String::from("test,scale [lb],soa [lb],log,scale_accuracy [lb]\n");
    for i in 0..s.tests.len() {
        let kg = s.machine_mass_kg - i as Real * s.fuel_burn_kg + s.payload_kg[i];
        let scale = quantise(
            kg / KG_PER_LB + noise.normal(s.scale_noise_lb),
            s.scale_resolution_lb,
        );
        let payload_lb = s.payload_kg[i] / KG_PER_LB;
        let soa = payload_lb * (1.0 + noise.normal(s.soa_error_pct / 100.0))
            + noise.normal(s.soa_zero_noise_lb);
        let soa = if s.soa_error_pct > 0.0 || s.soa_zero_noise_lb > 0.0 {
            soa.round()
        } else {
            soa
        };
        out.push_str(&format!(
            "{},{},{},{},{}\n",
            s.tests[i],
            super::fmt_number(scale),
            super::fmt_number(soa),
            s.files[i],
            super::fmt_number(s.scale_accuracy_lb)
        ));
    }
    out
}

/// `HH:MM:SS` of `start` plus `offset` seconds (wrapping at midnight).
fn clock(start: &str, offset: Real) -> String {
    let t: Vec<Real> = start.split(':').filter_map(|x| x.parse().ok()).collect();
    let secs = (t[0] * 3600.0 + t[1] * 60.0 + t[2] + offset).round() as i64 % 86400;
    format!("{:02}:{:02}:{:02}", secs / 3600, secs / 60 % 60, secs % 60)
}

/// The logs of the campaign of `truth` on the nominal machine `nominal` with `seed`,
/// in writing order, with their start times set.
pub fn tables(truth: &Truth, nominal: &Machine, seed: u64) -> anyhow::Result<Vec<Table>> {
    let real = truth.true_machine(nominal)?;
    Ok(tables_and_loading(&Ctx {
        truth,
        m: &real,
        seed,
    })?
    .0)
}

/// [`tables`] in the context `ctx` (the truth on its true machine), and the truth of
/// the loading log if the campaign has one.
fn tables_and_loading(
    ctx: &Ctx,
) -> anyhow::Result<(Vec<Table>, Option<super::cycles::LoadingLog>)> {
    let (truth, real, seed) = (ctx.truth, ctx.m, ctx.seed);
    let c: &Campaign = &truth.campaign;
    let mut tables = vec![calibration_session(ctx)?];
    tables.push(ctx.machine_log(
        &c.lift_sweep.file,
        &format!(
            "steady-state lift sweep, tilt held at {} m",
            c.lift_sweep.held_m
        ),
        &sweep_path(&c.lift_sweep, true),
        &|_| Vec2::zeros(),
    )?);
    tables.push(ctx.machine_log(
        &c.tilt_sweep.file,
        &format!(
            "steady-state tilt sweep, lift held at {} m",
            c.tilt_sweep.held_m
        ),
        &sweep_path(&c.tilt_sweep, false),
        &|_| Vec2::zeros(),
    )?);
    tables.push(ctx.machine_log(
        &c.lift_cycle.file,
        &format!(
            "continuous lift cycles, tilt held at {} m",
            c.lift_cycle.held_m
        ),
        &cycle_path(&c.lift_cycle, true),
        &|_| Vec2::zeros(),
    )?);
    tables.push(ctx.machine_log(
        &c.tilt_cycle.file,
        &format!(
            "continuous tilt cycles, lift held at {} m",
            c.tilt_cycle.held_m
        ),
        &cycle_path(&c.tilt_cycle, false),
        &|_| Vec2::zeros(),
    )?);
    for i in 0..c.scale.tests.len() {
        tables.push(scale_log(ctx, i)?);
    }
    tables.push(push_log(ctx)?);
    let loading = match &c.loading {
        Some(l) => {
            let spec = super::cycles::LoadingSpec::with_overrides(l, "campaign.loading")?;
            let curves = [&truth.effects.boom_sensor, &truth.effects.bellcrank_sensor];
            let log = super::cycles::generate(&spec, real, Some(curves), seed)?;
            tables.push(log.table.clone());
            Some(log)
        }
        None => None,
    };
    let mut offset = 0.0;
    for t in &mut tables {
        t.time = clock(&c.start_time, offset);
        offset += t.rows.last().and_then(|r| r[0]).unwrap_or(0.0) + 120.0;
    }
    let mut names: Vec<&str> = tables.iter().map(|t| t.file.as_str()).collect();
    names.push(&c.scale.table);
    for (i, n) in names.iter().enumerate() {
        if names[..i].contains(n) {
            bail!("campaign: the file name {n} is used twice; every log needs its own");
        }
    }
    Ok((tables, loading))
}

/// Generates the whole campaign of `truth` on the nominal machine `nominal` with `seed`:
/// every file's name and bytes.
pub fn generate(truth: &Truth, nominal: &Machine, seed: u64) -> anyhow::Result<Output> {
    let real = truth.true_machine(nominal)?;
    let ctx = Ctx {
        truth,
        m: &real,
        seed,
    };
    let c: &Campaign = &truth.campaign;
    let (tables, loading) = tables_and_loading(&ctx)?;
    let mut out = Output {
        files: Vec::new(),
        logs: Vec::new(),
        tables: Vec::new(),
    };
    for t in &tables {
        let duration = t.rows.last().and_then(|r| r[0]).unwrap_or(0.0);
        out.logs.push(LogSummary {
            file: t.file.clone(),
            title: t.title.clone(),
            rows: t.rows.len(),
            duration_s: duration,
        });
        out.files.push((t.file.clone(), t.render()?));
        out.files.push((t.map_file(), t.map_toml().into_bytes()));
    }
    out.files
        .push((c.scale.table.clone(), scale_table(&ctx).into_bytes()));
    if let Some(l) = &loading {
        out.files
            .push((l.truth_file(), l.truth_toml().into_bytes()));
    }
    let mut effective = truth.clone();
    effective.seed = Some(seed);
    effective.machine = Some(super::truth::MachineSpec::Inline(Box::new(
        nominal.raw.clone(),
    )));
    let truth_text = format!(
        "# The SYNTHETIC truth this folder was made from (loadercal synth, seed {seed}).\n# `loadercal synth --truth truth.toml --out DIR` makes the same files again.\n{}",
        effective.to_toml()
    );
    out.files
        .push(("truth.toml".into(), truth_text.into_bytes()));
    let real_text = format!(
        "# The real masses of the SYNTHETIC truth: the nominal machine with effects.parts applied.\n{}",
        toml::to_string(&real.raw).expect("a machine serialises")
    );
    out.files
        .push((TRUE_MACHINE_FILE.into(), real_text.into_bytes()));
    out.files.push((
        "README.md".into(),
        readme(truth, nominal, &real, seed, &out.logs, loading.as_ref()).into_bytes(),
    ));
    out.tables = tables;
    Ok(out)
}

/// Where `synth --fit-sensors` puts the fit's report page, inside the output folder.
pub const FIT_REPORT_DIR: &str = "fit-sensors";

/// The file holding the real machine (nominal plus mass changes).
pub const TRUE_MACHINE_FILE: &str = "true-machine-synthetic.toml";

/// The machine `synth --fit-sensors` fits with (the geometry only): `given`
/// (--machine), or, for a truth with its own machine, the real-mass copy written
/// beside the logs in `out` (same geometry); none for the bundled reference.
pub fn fit_machine(
    given: Option<&std::path::Path>,
    truth: &Truth,
    out: &std::path::Path,
) -> Option<std::path::PathBuf> {
    match (given, &truth.machine) {
        (Some(m), _) => Some(m.to_path_buf()),
        (None, Some(_)) => Some(out.join(TRUE_MACHINE_FILE)),
        (None, None) => None,
    }
}

fn readme(
    truth: &Truth,
    nominal: &Machine,
    real: &Machine,
    seed: u64,
    logs: &[LogSummary],
    loading: Option<&super::cycles::LoadingLog>,
) -> String {
    let c = &truth.campaign;
    let mut s = String::new();
    s.push_str("# SYNTHETIC field campaign (not measured data)\n\n");
    s.push_str(&format!(
        "Every file in this folder was generated by `loadercal synth` with seed {seed} from a known\n\
         truth (`truth.toml`, which holds the nominal machine, the effects and the test plan).\n\
         No file here is a measurement. Made again, byte for byte, with one command\n\
         (DIR = this folder; add `--truth truth.toml` for a truth other than the bundled default):\n\n\
         ```\nloadercal synth --seed {seed} --out DIR --force --fit-sensors\n```\n\n\
         `--fit-sensors` also runs `loadercal fit-sensors` on the calibration session, which writes\n\
         `calibration.toml` beside the logs and its report page under `{FIT_REPORT_DIR}/`.\n\n"
    ));
    s.push_str(&format!(
        "Machine: {} (nominal). Real masses: `{}` (bucket {} kg instead of {} kg, CoG [{:.4}, {:.4}] m instead of [{:.4}, {:.4}] m).\n\n",
        nominal.name,
        TRUE_MACHINE_FILE,
        fmt_kg(real.bucket.mass),
        fmt_kg(nominal.bucket.mass),
        real.bucket.cog.x,
        real.bucket.cog.y,
        nominal.bucket.cog.x,
        nominal.bucket.cog.y
    ));
    s.push_str("| file | what | samples | duration [s] |\n|---|---|---|---|\n");
    for l in logs {
        s.push_str(&format!(
            "| {} | {} | {} | {:.1} |\n",
            l.file, l.title, l.rows, l.duration_s
        ));
    }
    s.push_str(&format!(
        "| {} | four-point scale table: truck-scale readings of the whole machine, the machine's own payload system (soa), the logs |  |  |\n",
        c.scale.table
    ));
    if let Some(l) = loading {
        s.push_str(&format!(
            "| {} | the loading log's truth: per cycle the carried mass, the load's CoG in the bucket frame and its offset dx from P at the carry, the phase times |  |  |\n",
            l.truth_file()
        ));
    }
    s.push('\n');
    s.push_str(
        "Each log has its channel map beside it (`<stem>.map.toml`, schema 1). Angle sensors are\n\
         logged in V (their curves are in `truth.toml`, `[effects.boom_sensor]` and\n\
         `[effects.bellcrank_sensor]`), pressures in bar, hand-measured extensions in mm.\n\n",
    );
    s.push_str(&format!(
        "Without `--fit-sensors`, the same calibration comes from, in this folder:\n\n\
         ```\nloadercal fit-sensors {} --out calibration.toml --report-dir {FIT_REPORT_DIR} --force\n```\n\n\
         Then, for example (map and calibration found beside each log):\n\n\
         ```\nloadercal validate {}\nloadercal validate {}\nloadercal scale-test {}\nloadercal payload {}\n```\n",
        c.calibration.file, c.lift_sweep.file, c.tilt_sweep.file, c.scale.table, c.push.file
    ));
    s.push_str(
        "\nThe subfolder `dynamics/` (the report's `[dynamics]` step and the in-motion lifts of\n\
         `[payload]`) is a SYNTHETIC dynamic campaign made by `loadercal synth-dynamics --seed 1\n\
         --out DIR/dynamics --force`; its README says what each file is.\n",
    );
    s
}

fn fmt_kg(v: Real) -> String {
    format!("{}", (v * 1000.0).round() / 1000.0)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn split_holds_the_force_and_keeps_the_low_side_at_back_pressure() {
        let m = Machine::reference();
        let back = 6e5;
        for f in [50_000.0, 1_000.0, -20_000.0] {
            let (pp, pr) = split(f, &m.tilt, back);
            assert_relative_eq!(m.tilt.force_from_pressures(pp, pr), f, max_relative = 1e-12);
            assert!(pp == back || pr == back);
            assert!(pp >= back && pr >= back);
        }
    }

    #[test]
    fn a_move_ends_where_it_was_sent_at_the_mean_speed() {
        let mut p = Path::new([0.1, 0.3]);
        p.hold(2.0);
        p.go([0.3, 0.3], 0.05); // 0.2 m at 0.05 m/s: 4 s
        assert_relative_eq!(p.now, 6.0);
        assert_eq!(p.eval(1.0), ([0.1, 0.3], [0.0, 0.0]));
        let (x, v) = p.eval(4.0); // half way, peak speed pi/2 * mean
        assert_relative_eq!(x[0], 0.2, epsilon = 1e-12);
        assert_relative_eq!(v[0], 0.05 * std::f64::consts::FRAC_PI_2, epsilon = 1e-12);
        assert_eq!(p.eval(7.0).0, [0.3, 0.3]);
        p.hold(1.5);
        // Still for 2 s before the move and 1.5 s after it.
        assert_eq!(p.holds(), vec![(0.0, 2.0), (6.0, 7.5)]);
    }

    #[test]
    fn the_default_lift_sweep_holds_nine_times() {
        // 0.02 -> 0.80 m in 0.10 m steps: 0.12, ..., 0.72, then 0.80 (8 moves), still
        // before the first and after every move: 9 holds of still_s each.
        let t = Truth::default_truth();
        let path = sweep_path(&t.campaign.lift_sweep, true);
        let holds = path.holds();
        assert_eq!(holds.len(), 9);
        for (a, b) in holds {
            assert!((b - a - t.campaign.lift_sweep.still_s).abs() < 1e-9);
        }
        assert_eq!(path.at, [0.80, 0.37]);
    }

    #[test]
    fn clock_adds_seconds() {
        assert_eq!(clock("09:00:00", 3725.4), "10:02:05");
    }
}
