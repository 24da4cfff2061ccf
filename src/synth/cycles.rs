//! SYNTHETIC multi-cycle loading logs with a per-cycle truth (`loadercal synth
//! --loading-cycles`, and a truth's `[campaign.loading]`).
//!
//! A [`LoadingSpec`] and a seed give a log (written through the usual log writers, with
//! its channel map) and a [`LoadingTruth`] (`<stem>.truth.toml`): per cycle the carry
//! mass, the load's centre of gravity in the bucket frame and its horizontal offset
//! `dx` from P at the carry pose, the phase times, the breakout force; plus the link
//! and cylinder masses, the pressure offsets and the noise.
//!
//! Physics (richer than the estimator's one rigid point load, docs/model.md §17): the
//! payload is a heap of mass points ([`super::heap`]) that slumps with the bucket
//! angle, overfills and spills, and leaves front first in the dump. The truth forces
//! treat the heap as part of the bucket body (combined mass and CoG in the bucket
//! frame) in the numerical model with the link and cylinder masses (docs/model.md §8),
//! so they do not use the estimator's derivative formula. The digging contact is a
//! force at the cutting edge. The carry is never exactly
//! still (a slow drift of the lift); friction (optional) holds a fraction of the last
//! motion's Coulomb force at rest. Sensors: angle noise and quantisation (in deg, or in
//! V through the truth's nonlinear sensor curves), pressure noise, quantisation, offsets
//! and a mid-range bow.
//!
//! Frames and signs as in the models: x forward, z up, cylinder forces positive when
//! pushing; gravity along the machine's gravity vector (pitch included). Units: SI
//! inside; the log in s, deg (or V) and bar; the truth's keys name their units.

use std::path::Path as FsPath;

use anyhow::{Context, bail};
use serde::{Deserialize, Serialize};

use super::campaign::{Path, parse_date, split};
use super::heap::{Heap, Load};
use super::truth::{Friction, SensorCurve};
use super::{Column, Noise, Table, quantise};
use crate::machine::Machine;
use crate::math::{Real, Vec2, deg, rad, v2};
use crate::model::numerical::{self, Solution, Start};
use crate::model::{Forces, Options, kinematics};

/// The bundled default spec (every key; a spec file replaces some of them).
pub const DEFAULT_SPEC_TOML: &str = include_str!("../../calibrations/loading-cycles-default.toml");
/// The name the bundled spec is reported under.
pub const DEFAULT_SPEC_PATH: &str = "calibrations/loading-cycles-default.toml (built in)";
/// The pressure span (bar) the nonlinearity bow is spread over.
const PRESSURE_SPAN_BAR: Real = 400.0;
/// The most samples a loading log may hold (bounded time and memory).
const MAX_SAMPLES: Real = 2.0e6;

/// The keys of the random and sensor effects of a loading log (0 = off).
pub const NOISE_KEYS: [&str; 9] = [
    "time_jitter_s",
    "time_resolution_s",
    "angle_noise_deg",
    "angle_quantum_deg",
    "pressure_noise_bar",
    "pressure_quantum_bar",
    "pressure_offset_bar",
    "pressure_nonlinearity_bar",
    "carry_drift_m",
];

/// The plan of a loading log (see the bundled `calibrations/loading-cycles-default.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingSpec {
    pub file: String,
    pub date: String,
    pub start_time: String,
    pub cycles: usize,
    pub sample_rate_hz: Real,
    pub time_jitter_s: Real,
    pub time_resolution_s: Real,
    pub load_kg: [Real; 2],
    pub cog_offset_x_m: [Real; 2],
    pub cog_offset_z_m: [Real; 2],
    pub heap_half_length_m: Real,
    pub slump_m_per_deg: Real,
    pub slump_max_m: Real,
    pub spill_fraction: Real,
    pub dig_l1ex_m: Real,
    pub approach_s: Real,
    pub dig_s: Real,
    pub dig_rise_m: Real,
    pub breakout_s: Real,
    pub breakout_force_n: [Real; 2],
    pub carry_l1ex_m: [Real; 2],
    pub carry_bucket_deg: Real,
    pub carry_s: Real,
    pub carry_drift_m: Real,
    pub dump_l1ex_m: Real,
    pub dump_s: Real,
    pub dump_start_deg: Real,
    pub speed_m_per_s: Real,
    pub pause_s: Real,
    pub angle_unit: AngleUnit,
    pub angle_noise_deg: Real,
    pub angle_quantum_deg: Real,
    pub pressure_noise_bar: Real,
    pub pressure_quantum_bar: Real,
    pub pressure_offset_bar: Real,
    pub pressure_nonlinearity_bar: Real,
    pub rod_back_pressure_bar: Real,
    pub lift_friction: Friction,
    pub tilt_friction: Friction,
    pub stiction_fraction: Real,
}

/// The unit the angle channels are logged in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum AngleUnit {
    #[serde(rename = "deg")]
    Deg,
    #[serde(rename = "V")]
    Volt,
}

impl LoadingSpec {
    /// The bundled default spec.
    pub fn default_spec() -> LoadingSpec {
        LoadingSpec::with_overrides(&toml::Table::new(), DEFAULT_SPEC_PATH)
            .expect("the bundled loading spec is valid")
    }

    /// The bundled spec with the keys of `overrides` replaced; `source` names them in errors.
    pub fn with_overrides(overrides: &toml::Table, source: &str) -> anyhow::Result<LoadingSpec> {
        let mut table: toml::Table =
            toml::from_str(DEFAULT_SPEC_TOML).expect("the bundled loading spec parses");
        for (k, v) in overrides {
            table.insert(k.clone(), v.clone());
        }
        let spec: LoadingSpec = toml::Value::Table(table)
            .try_into()
            .map_err(|e| anyhow::anyhow!("{source}: {}", e.to_string().trim_end()))?;
        spec.check().with_context(|| source.to_string())?;
        Ok(spec)
    }

    /// Reads a spec file (keys replacing the bundled ones).
    pub fn load(path: &FsPath) -> anyhow::Result<LoadingSpec> {
        let name = path.display().to_string();
        let text = crate::input::read_text(path, "the loading spec")?;
        let table: toml::Table = crate::input::parse_toml(&text, &name)?;
        LoadingSpec::with_overrides(&table, &name)
    }

    fn check(&self) -> anyhow::Result<()> {
        if !self.file.to_ascii_lowercase().contains("synthetic") {
            bail!(
                "file = \"{}\": a synthetic log's name must say so (e.g. loading-cycles-synthetic.csv)",
                self.file
            );
        }
        super::FileFormat::from_name(&self.file)?;
        parse_date(&self.date, &self.start_time)?;
        if !(1..=10_000).contains(&self.cycles) {
            bail!("cycles = {}: expected 1 to 10000 cycles", self.cycles);
        }
        let positive = [
            ("sample_rate_hz", self.sample_rate_hz),
            ("dig_s", self.dig_s),
            ("breakout_s", self.breakout_s),
            ("carry_s", self.carry_s),
            ("dump_s", self.dump_s),
            ("speed_m_per_s", self.speed_m_per_s),
            ("heap_half_length_m", self.heap_half_length_m),
        ];
        for (k, v) in positive {
            if !(v.is_finite() && v > 0.0) {
                bail!("{k} = {v}: expected a positive number");
            }
        }
        let nonneg = [
            ("time_jitter_s", self.time_jitter_s),
            ("time_resolution_s", self.time_resolution_s),
            ("slump_m_per_deg", self.slump_m_per_deg),
            ("slump_max_m", self.slump_max_m),
            ("approach_s", self.approach_s),
            ("dig_rise_m", self.dig_rise_m),
            ("carry_drift_m", self.carry_drift_m),
            ("pause_s", self.pause_s),
            ("angle_noise_deg", self.angle_noise_deg),
            ("angle_quantum_deg", self.angle_quantum_deg),
            ("pressure_noise_bar", self.pressure_noise_bar),
            ("pressure_quantum_bar", self.pressure_quantum_bar),
            ("pressure_offset_bar", self.pressure_offset_bar),
            ("rod_back_pressure_bar", self.rod_back_pressure_bar),
            ("lift_friction.coulomb_n", self.lift_friction.coulomb_n),
            ("tilt_friction.coulomb_n", self.tilt_friction.coulomb_n),
            (
                "lift_friction.viscous_n_s_per_m",
                self.lift_friction.viscous_n_s_per_m,
            ),
            (
                "tilt_friction.viscous_n_s_per_m",
                self.tilt_friction.viscous_n_s_per_m,
            ),
        ];
        for (k, v) in nonneg {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{k} = {v}: expected a number >= 0");
            }
        }
        let ranges = [
            ("load_kg", self.load_kg),
            ("cog_offset_x_m", self.cog_offset_x_m),
            ("cog_offset_z_m", self.cog_offset_z_m),
            ("carry_l1ex_m", self.carry_l1ex_m),
        ];
        for (k, [lo, hi]) in ranges {
            if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
                bail!("{k} = [{lo}, {hi}]: expected [low, high] with low <= high");
            }
        }
        if self.load_kg[0] < 0.0 {
            bail!("load_kg = {:?}: expected masses >= 0", self.load_kg);
        }
        if !(0.0..0.5).contains(&self.spill_fraction)
            || !(0.0..=1.0).contains(&self.stiction_fraction)
        {
            bail!(
                "spill_fraction = {}, stiction_fraction = {}: expected fractions in [0, 0.5) and [0, 1]",
                self.spill_fraction,
                self.stiction_fraction
            );
        }
        if !self.pressure_nonlinearity_bar.is_finite()
            || self.breakout_force_n.iter().any(|f| !f.is_finite())
        {
            bail!("pressure_nonlinearity_bar and breakout_force_n must be finite numbers");
        }
        let samples = self.cycles as Real * self.cycle_length_bound_s() * self.sample_rate_hz;
        if samples > MAX_SAMPLES {
            bail!(
                "cycles = {} at sample_rate_hz = {}: about {samples:.0} samples, more than the {MAX_SAMPLES:.0} a log may hold",
                self.cycles,
                self.sample_rate_hz
            );
        }
        Ok(())
    }

    /// An upper bound of one cycle's duration (s), for the size check.
    fn cycle_length_bound_s(&self) -> Real {
        // Every move is at most a full stroke (< 1 m) at the speed.
        self.approach_s
            + self.dig_s
            + self.breakout_s
            + self.carry_s
            + self.dump_s
            + self.pause_s
            + 1.0
            + 3.0 / self.speed_m_per_s
    }
}

/// The truth of a loading log (written as `<stem>.truth.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadingTruth {
    pub note: String,
    pub file: String,
    pub seed: u64,
    pub machine: String,
    /// How the truth forces were computed.
    pub model: String,
    pub gravity_m_per_s2: Real,
    pub pitch_deg: Real,
    pub bucket_mass_kg: Real,
    pub bucket_cog_m: [Real; 2],
    pub link_mass_kg: Real,
    /// Per cylinder, and the number of cylinders.
    pub lift_case_mass_kg: Real,
    pub lift_rod_mass_kg: Real,
    pub lift_count: u32,
    pub tilt_case_mass_kg: Real,
    pub tilt_rod_mass_kg: Real,
    pub tilt_count: u32,
    /// Offsets of the lift piston, lift rod, tilt piston and tilt rod sensors (bar).
    pub pressure_offsets_bar: [Real; 4],
    pub pressure_noise_bar: Real,
    pub angle_noise_deg: Real,
    pub friction: bool,
    pub cycles: Vec<CycleTruth>,
}

/// One cycle's truth. The load point is the heap's CoG at the carry's middle.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CycleTruth {
    /// 1, 2, ...
    pub cycle: usize,
    /// The carried mass (kg).
    pub mass_kg: Real,
    /// The load's CoG in the bucket frame (m) and its offset from P there.
    pub load_point_bucket_m: [Real; 2],
    pub load_offset_from_p_bucket_m: [Real; 2],
    /// The load's horizontal offset from P (m, perpendicular to gravity, forward
    /// positive) at the carry pose (JSON `load_dx_m` of the estimate).
    pub load_dx_m: Real,
    pub carry_l1ex_m: Real,
    pub carry_l2ex_m: Real,
    pub carry_bucket_deg: Real,
    pub dig_start_s: Real,
    pub breakout_s: Real,
    pub carry_start_s: Real,
    pub carry_end_s: Real,
    pub dump_start_s: Real,
    pub dump_end_s: Real,
    pub end_s: Real,
    /// The contact force at the cutting edge at breakout (N).
    pub breakout_force_n: [Real; 2],
    /// Mass spilled over the lip after breakout (kg).
    pub spilled_kg: Real,
}

/// A generated loading log and its truth.
#[derive(Debug, Clone)]
pub struct LoadingLog {
    pub table: Table,
    pub truth: LoadingTruth,
}

impl LoadingLog {
    /// The truth file's name: `<stem>.truth.toml`.
    pub fn truth_file(&self) -> String {
        format!("{}.truth.toml", self.table.stem())
    }
    /// The truth as TOML text, with a SYNTHETIC header.
    pub fn truth_toml(&self) -> String {
        format!(
            "# SYNTHETIC truth of {} (loadercal synth, seed {}): what the log's machine really carried.\n{}",
            self.table.file,
            self.truth.seed,
            toml::to_string(&self.truth).expect("a truth serialises")
        )
    }
    /// The files to write: the log, its channel map and its truth.
    pub fn files(&self) -> anyhow::Result<Vec<(String, Vec<u8>)>> {
        Ok(vec![
            (self.table.file.clone(), self.table.render()?),
            (self.table.map_file(), self.table.map_toml().into_bytes()),
            (self.truth_file(), self.truth_toml().into_bytes()),
        ])
    }
    /// Writes the files into `dir` (atomically).
    pub fn write(&self, dir: &FsPath) -> anyhow::Result<()> {
        for (name, bytes) in self.files()? {
            crate::output::write_atomic(&dir.join(name), &bytes)?;
        }
        Ok(())
    }
}

/// One cycle's plan: its heap, the times of its phases and its contact force.
#[derive(Debug, Clone)]
struct CyclePlan {
    heap: Heap,
    bite: Real,
    dig0: Real,
    breakout: Real,
    rise0: Real,
    carry0: Real,
    carry1: Real,
    dump0: Real,
    dump1: Real,
    end: Real,
    force: Vec2,
    /// The bucket angle to gravity (rad) where material starts to leave and where it is gone.
    leave_from: Real,
    leave_to: Real,
}

impl CyclePlan {
    /// The mass in the bucket (kg) at `t` with the bucket at `angle` to gravity (rad).
    fn held(&self, t: Real, angle: Real) -> Real {
        let m = self.heap.mass;
        if t < self.dig0 || t >= self.dump1 {
            0.0
        } else if t < self.breakout {
            self.bite * (t - self.dig0) / (self.breakout - self.dig0)
        } else if t < self.rise0 {
            self.bite
        } else if t < self.carry0 {
            self.bite + (m - self.bite) * (t - self.rise0) / (self.carry0 - self.rise0)
        } else if t < self.dump0 {
            m
        } else {
            let f = ((angle - self.leave_to) / (self.leave_from - self.leave_to)).clamp(0.0, 1.0);
            m * f
        }
    }
    /// The contact force at the cutting edge (N) at `t`: rising (as the penetration
    /// deepens) to breakout, then falling to zero over half the breakout.
    fn contact(&self, t: Real) -> Vec2 {
        if t < self.dig0 {
            return Vec2::zeros();
        }
        if t < self.breakout {
            let s = (t - self.dig0) / (self.breakout - self.dig0);
            return self.force * s.powf(1.5);
        }
        let fall = 0.5 * (self.rise0 - self.breakout);
        let u = (t - self.breakout) / fall;
        if u < 1.0 {
            self.force * (1.0 - u)
        } else {
            Vec2::zeros()
        }
    }
}

/// The tilt extension (m) at lift extension `l1` whose bucket angle to the chassis is
/// nearest `theta` (rad), kept `margin` (m) inside the reachable range.
fn l2_for(m: &Machine, l1: Real, theta: Real, margin: Real) -> anyhow::Result<Real> {
    let n = 200;
    let reach: Vec<Real> = (0..=n)
        .map(|i| m.tilt.stroke * i as Real / n as Real)
        .filter(|&l2| kinematics::forward(m, l1, l2).is_ok())
        .collect();
    let (Some(&lo), Some(&hi)) = (reach.first(), reach.last()) else {
        bail!("lift extension {l1} m: no tilt extension reaches a pose (check the spec's heights)");
    };
    let (lo, hi) = (lo + margin, hi - margin);
    let angle = |l2: Real| kinematics::forward(m, l1, l2).map(|p| p.theta_bkt);
    // theta_bkt rises with L2 (extending the tilt cylinder curls the bucket).
    let (mut a, mut b) = (lo, hi);
    if !angle(a).is_ok_and(|x| x < theta) {
        return Ok(a);
    }
    if !angle(b).is_ok_and(|x| x > theta) {
        return Ok(b);
    }
    for _ in 0..60 {
        let mid = 0.5 * (a + b);
        if angle(mid).is_ok_and(|x| x < theta) {
            a = mid;
        } else {
            b = mid;
        }
    }
    Ok(0.5 * (a + b))
}

/// Draws a value from stratum `k` (of `n`) of `[lo, hi]`.
fn stratum(noise: &mut Noise, [lo, hi]: [Real; 2], k: usize, n: usize) -> Real {
    lo + (hi - lo) * (k as Real + noise.uniform()) / n as Real
}

/// A random order of 0..n (Fisher-Yates).
fn shuffled(noise: &mut Noise, n: usize) -> Vec<usize> {
    let mut v: Vec<usize> = (0..n).collect();
    for i in (1..n).rev() {
        let j = ((noise.uniform() * (i + 1) as Real) as usize).min(i);
        v.swap(i, j);
    }
    v
}

/// The motion and the plan of every cycle.
fn plan(
    spec: &LoadingSpec,
    m: &Machine,
    noise: &mut Noise,
) -> anyhow::Result<(Path, Vec<CyclePlan>)> {
    let n = spec.cycles;
    let (loads, heights) = (shuffled(noise, n), shuffled(noise, n));
    let carry_theta = rad(spec.carry_bucket_deg);
    let margin = 0.01;
    let flat = l2_for(m, spec.dig_l1ex_m, 0.0, margin)?;
    let dig_top = spec.dig_l1ex_m + spec.dig_rise_m;
    let dig_end = [dig_top, l2_for(m, dig_top, 0.5 * carry_theta, margin)?];
    let broke_l1 = dig_top + 0.03;
    let broke = [broke_l1, l2_for(m, broke_l1, carry_theta, margin)?];
    let dump_up = [
        spec.dump_l1ex_m,
        l2_for(m, spec.dump_l1ex_m, carry_theta, margin)?,
    ];
    let dumped = [
        spec.dump_l1ex_m,
        l2_for(m, spec.dump_l1ex_m, -std::f64::consts::PI, 0.02)?,
    ];
    let dumped_theta = kinematics::forward(m, dumped[0], dumped[1])?.theta_bkt + m.pitch;
    let leave_from = rad(spec.dump_start_deg);
    if dumped_theta >= leave_from {
        bail!(
            "dump_start_deg = {}: the dumped bucket only reaches {:.1} deg, so the material never leaves",
            spec.dump_start_deg,
            deg(dumped_theta)
        );
    }
    let leave_to = dumped_theta + 0.25 * (leave_from - dumped_theta);
    let mut path = Path::new([spec.dig_l1ex_m, flat]);
    let mut plans = Vec::with_capacity(n);
    let full = spec.load_kg[1].max(1.0);
    for k in 0..n {
        let mass = stratum(noise, spec.load_kg, loads[k], n);
        let carry_l1 = stratum(noise, spec.carry_l1ex_m, heights[k], n);
        let carry = [carry_l1, l2_for(m, carry_l1, carry_theta, margin)?];
        let dx = spec.cog_offset_x_m[0]
            + (spec.cog_offset_x_m[1] - spec.cog_offset_x_m[0]) * noise.uniform();
        let dz = spec.cog_offset_z_m[0]
            + (spec.cog_offset_z_m[1] - spec.cog_offset_z_m[0]) * noise.uniform();
        let reference = kinematics::forward(m, carry[0], carry[1])?.theta_bkt + m.pitch;
        let heap = Heap {
            mass,
            centre: m.bucket.cog + v2(dx, dz),
            half_length: spec.heap_half_length_m,
            reference_angle: reference,
            slump_m_per_rad: spec.slump_m_per_deg * deg(1.0),
            slump_max_m: spec.slump_max_m,
        };
        path.hold(spec.approach_s);
        let dig0 = path.now;
        path.go_in(dig_end, spec.dig_s);
        let breakout = path.now;
        path.go_in(broke, spec.breakout_s);
        let rise0 = path.now;
        path.go(carry, spec.speed_m_per_s);
        let carry0 = path.now;
        path.hold(spec.carry_s);
        let carry1 = path.now;
        path.go(dump_up, spec.speed_m_per_s);
        let dump0 = path.now;
        path.go_in(dumped, spec.dump_s);
        let dump1 = path.now;
        path.hold(1.0);
        path.go([spec.dig_l1ex_m, flat], spec.speed_m_per_s);
        path.hold(spec.pause_s);
        let bite_scale = 0.4 + 0.6 * (mass / full).clamp(0.0, 1.0);
        plans.push(CyclePlan {
            heap,
            bite: mass / (1.0 - spec.spill_fraction),
            dig0,
            breakout,
            rise0,
            carry0,
            carry1,
            dump0,
            dump1,
            end: path.now,
            force: v2(spec.breakout_force_n[0], spec.breakout_force_n[1]) * bite_scale,
            leave_from,
            leave_to,
        });
    }
    Ok((path, plans))
}

/// The machine for the truth forces, its bucket carrying the heap.
struct Bodies {
    loaded: Machine,
    bucket: (Real, Vec2),
}

impl Bodies {
    fn new(m: &Machine) -> Bodies {
        Bodies {
            loaded: m.clone(),
            bucket: (m.bucket.mass, m.bucket.cog),
        }
    }

    /// The cylinder forces (N) with `load` in the bucket (part of the bucket body) and
    /// `contact` at the cutting edge.
    fn forces(&mut self, sol: &Solution, load: Load, contact: Vec2) -> anyhow::Result<Forces> {
        let opts = Options { minor_masses: true };
        let (mb, cb) = self.bucket;
        let total = mb + load.mass;
        self.loaded.bucket.mass = total;
        self.loaded.bucket.cog = (cb * mb + load.cog * load.mass) / total;
        let arm = sol.pose.edge - sol.pose.h;
        Ok(numerical::forces_with_load_at(
            &self.loaded,
            sol,
            contact,
            arm,
            opts,
        )?)
    }
}

/// Friction of one actuator with memory: while moving, Coulomb plus viscous; at rest,
/// the last motion's Coulomb force held at `stiction` of its value.
struct Sticky {
    law: Friction,
    stiction: Real,
    last: Real,
}

impl Sticky {
    fn force(&mut self, v: Real) -> Real {
        if v == 0.0 {
            self.stiction * self.law.coulomb_n * self.last
        } else {
            self.last = v.signum();
            self.law.force(v)
        }
    }
}

/// A pressure as the sensor reports it (bar): offset, mid-range bow, noise, step.
fn sensed(spec: &LoadingSpec, noise: &mut Noise, bar: Real, offset: Real) -> Option<Real> {
    let u = bar / PRESSURE_SPAN_BAR;
    let bow = 4.0 * spec.pressure_nonlinearity_bar * u * (1.0 - u);
    Some(quantise(
        bar + offset + bow + noise.normal(spec.pressure_noise_bar),
        spec.pressure_quantum_bar,
    ))
}

/// The angle channels of a pose: deg, or V through the sensor curves.
fn angle_cells(
    spec: &LoadingSpec,
    noise: &mut Noise,
    pose: &kinematics::Pose,
    curves: Option<[&SensorCurve; 2]>,
) -> [Option<Real>; 2] {
    let angles = [deg(pose.theta_boom), deg(pose.bellcrank_rel())];
    let mut out = [None; 2];
    for (k, a) in angles.into_iter().enumerate() {
        let read = a + noise.normal(spec.angle_noise_deg);
        out[k] = Some(match curves {
            None => quantise(read, spec.angle_quantum_deg),
            Some(c) => {
                let step = spec.angle_quantum_deg * c[k].slope(0.0).abs();
                quantise(c[k].voltage(read), step)
            }
        });
    }
    out
}

fn columns(unit: AngleUnit) -> Vec<Column> {
    let u = match unit {
        AngleUnit::Deg => "deg",
        AngleUnit::Volt => "V",
    };
    vec![
        Column::new("Time", "s", None),
        Column::new("Boom Angle", u, Some("boom_angle")),
        Column::new("Bellcrank Angle", u, Some("bellcrank_angle")),
        Column::new("Lift Piston", "bar", Some("p_lift_piston")),
        Column::new("Lift Rod", "bar", Some("p_lift_rod")),
        Column::new("Tilt Piston", "bar", Some("p_tilt_piston")),
        Column::new("Tilt Rod", "bar", Some("p_tilt_rod")),
    ]
}

/// The sample times over `duration` s (jittered, clamped, quantised; the first at 0).
fn times(spec: &LoadingSpec, noise: &mut Noise, duration: Real) -> Vec<Real> {
    let rate = spec.sample_rate_hz;
    let n = (duration * rate).floor() as usize + 1;
    let max_jitter = 0.4 / rate;
    (0..n)
        .map(|i| {
            let mut t = i as Real / rate;
            if i > 0 {
                t += noise
                    .normal(spec.time_jitter_s)
                    .clamp(-max_jitter, max_jitter);
            }
            quantise(t, spec.time_resolution_s)
        })
        .collect()
}

/// Generates the loading log of `spec` on machine `m` (the real machine: its masses
/// are the truth's) with `seed`. `curves` are the angle sensors' curves, needed when
/// the spec logs angles in V.
pub fn generate(
    spec: &LoadingSpec,
    m: &Machine,
    curves: Option<[&SensorCurve; 2]>,
    seed: u64,
) -> anyhow::Result<LoadingLog> {
    if spec.angle_unit == AngleUnit::Volt && curves.is_none() {
        bail!("angle_unit = \"V\" needs the truth's sensor curves (a truth file's [effects])");
    }
    let curves = if spec.angle_unit == AngleUnit::Volt {
        curves
    } else {
        None
    };
    let file = spec.file.as_str();
    let mut noise = Noise::new(seed, file);
    let offsets: [Real; 4] =
        std::array::from_fn(|_| spec.pressure_offset_bar * (2.0 * noise.uniform() - 1.0));
    let (path, plans) = plan(spec, m, &mut noise)?;
    let mut table = Table {
        file: file.to_string(),
        title: format!(
            "{} loading cycles (dig, break out, carry, lift, dump, lower), loads {}-{} kg",
            spec.cycles, spec.load_kg[0], spec.load_kg[1]
        ),
        columns: columns(spec.angle_unit),
        rows: Vec::new(),
        date: spec.date.clone(),
        time: spec.start_time.clone(),
        sample_period_s: 1.0 / spec.sample_rate_hz,
        seed,
        holds: plans.iter().map(|p| (p.carry0, p.carry1)).collect(),
    };
    let mut bodies = Bodies::new(m);
    let mut lift_fr = Sticky {
        law: spec.lift_friction,
        stiction: spec.stiction_fraction,
        last: 0.0,
    };
    let mut tilt_fr = Sticky {
        law: spec.tilt_friction,
        stiction: spec.stiction_fraction,
        last: 0.0,
    };
    let back = spec.rod_back_pressure_bar * 1e5;
    let mut start = Start::Nominal;
    let mut k = 0usize;
    for t in times(spec, &mut noise, path.now) {
        while k + 1 < plans.len() && t >= plans[k].end {
            k += 1;
        }
        let c = &plans[k];
        let ([mut l1, l2], [mut v1, v2v]) = path.eval(t);
        if t >= c.carry0 && t < c.carry1 && spec.carry_drift_m > 0.0 {
            let w = std::f64::consts::TAU / (c.carry1 - c.carry0);
            l1 += spec.carry_drift_m * (w * (t - c.carry0)).sin();
            v1 += spec.carry_drift_m * w * (w * (t - c.carry0)).cos();
        }
        let pose = kinematics::forward(m, l1, l2).map_err(|e| {
            anyhow::anyhow!(
                "{file}: t = {t:.3} s (cycle {}): {e} (check the loading spec)",
                k + 1
            )
        })?;
        let sol =
            numerical::solve(m, l1, l2, start).with_context(|| format!("{file}: t = {t:.3} s"))?;
        start = Start::From(sol.angles);
        let angle = pose.theta_bkt + m.pitch;
        let load = c.heap.at(c.held(t, angle), angle);
        let f = bodies.forces(&sol, load, c.contact(t))?;
        let lift = f.lift_total / m.lift.count as Real + lift_fr.force(v1);
        let tilt = f.tilt / m.tilt.count as Real + tilt_fr.force(v2v);
        let (lp, lr) = split(lift, &m.lift, back);
        let (tp, tr) = split(tilt, &m.tilt, back);
        let [a, b] = angle_cells(spec, &mut noise, &pose, curves);
        let mut row = vec![Some(t), a, b];
        for (i, p) in [lp, lr, tp, tr].into_iter().enumerate() {
            row.push(sensed(spec, &mut noise, p / 1e5, offsets[i]));
        }
        table.rows.push(row);
    }
    let truth = truth_of(spec, m, seed, offsets, &path, &plans)?;
    Ok(LoadingLog { table, truth })
}

/// The truth record of a generated log.
fn truth_of(
    spec: &LoadingSpec,
    m: &Machine,
    seed: u64,
    offsets: [Real; 4],
    path: &Path,
    plans: &[CyclePlan],
) -> anyhow::Result<LoadingTruth> {
    let g = m.gravity_vector();
    // Forward, perpendicular to gravity: (cos pitch, -sin pitch) on a pitched chassis.
    let across = v2(-g.y, g.x) / g.norm();
    let mut cycles = Vec::with_capacity(plans.len());
    for (k, c) in plans.iter().enumerate() {
        let mid = 0.5 * (c.carry0 + c.carry1);
        // The drift is zero at the carry's middle: the commanded carry pose.
        let ([l1, l2], _) = path.eval(mid);
        let carry = kinematics::forward(m, l1, l2)?;
        let angle = carry.theta_bkt + m.pitch;
        let load = c.heap.at(c.held(mid, angle), angle);
        let rot = |v: Vec2| crate::math::rotate(v, carry.theta_bkt);
        let q = carry.h + rot(load.cog);
        let r = load.cog - m.bucket.cog;
        cycles.push(CycleTruth {
            cycle: k + 1,
            mass_kg: c.heap.mass,
            load_point_bucket_m: [load.cog.x, load.cog.y],
            load_offset_from_p_bucket_m: [r.x, r.y],
            load_dx_m: (q - carry.p).dot(&across),
            carry_l1ex_m: carry.l1ex,
            carry_l2ex_m: carry.l2ex,
            carry_bucket_deg: deg(carry.theta_bkt),
            dig_start_s: c.dig0,
            breakout_s: c.breakout,
            carry_start_s: c.carry0,
            carry_end_s: c.carry1,
            dump_start_s: c.dump0,
            dump_end_s: c.dump1,
            end_s: c.end,
            breakout_force_n: [c.force.x, c.force.y],
            spilled_kg: c.bite - c.heap.mass,
        });
    }
    let (l, t) = (&m.lift, &m.tilt);
    Ok(LoadingTruth {
        note: "SYNTHETIC: made by loadercal synth, not a measurement".into(),
        file: spec.file.clone(),
        seed,
        machine: m.name.clone(),
        model: "numerical model with the link and cylinder masses; the heap as part of the bucket body; the contact force at the cutting edge; quasi-static".into(),
        gravity_m_per_s2: m.gravity,
        pitch_deg: deg(m.pitch),
        bucket_mass_kg: m.bucket.mass,
        bucket_cog_m: [m.bucket.cog.x, m.bucket.cog.y],
        link_mass_kg: m.link_mass,
        lift_case_mass_kg: l.case_mass,
        lift_rod_mass_kg: l.rod_mass,
        lift_count: l.count,
        tilt_case_mass_kg: t.case_mass,
        tilt_rod_mass_kg: t.rod_mass,
        tilt_count: t.count,
        pressure_offsets_bar: offsets,
        pressure_noise_bar: spec.pressure_noise_bar,
        angle_noise_deg: spec.angle_noise_deg,
        friction: spec.lift_friction.coulomb_n > 0.0
            || spec.tilt_friction.coulomb_n > 0.0
            || spec.lift_friction.viscous_n_s_per_m > 0.0
            || spec.tilt_friction.viscous_n_s_per_m > 0.0,
        cycles,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// d(point)/dL_i (m/m) by central differences of the numerical model's positions.
    fn derivative(
        m: &Machine,
        l: [Real; 2],
        i: usize,
        point: &dyn Fn(&kinematics::Pose) -> Vec2,
    ) -> Vec2 {
        let h = 1e-6;
        let at = |d: Real| {
            let mut q = l;
            q[i] += d;
            point(&numerical::pose(m, q[0], q[1]).unwrap())
        };
        (at(h) - at(-h)) / (2.0 * h)
    }

    #[test]
    fn a_heap_in_the_bucket_loads_the_cylinders_by_virtual_work() {
        // The truth treats the heap as part of the bucket body. Virtual work says the
        // same load adds m g dQ_z/dL_i to cylinder i (docs/model.md §17): checked with
        // the load point's derivative by finite differences of the positions.
        let m = Machine::reference();
        let l = [0.31, 0.42];
        let sol = numerical::solve(&m, l[0], l[1], Start::Nominal).unwrap();
        let mut b = Bodies::new(&m);
        let q_b = m.bucket.cog + v2(0.13, -0.04);
        let load = Load {
            mass: 3200.0,
            cog: q_b,
        };
        let empty = b
            .forces(
                &sol,
                Load {
                    mass: 0.0,
                    cog: q_b,
                },
                Vec2::zeros(),
            )
            .unwrap();
        let full = b.forces(&sol, load, Vec2::zeros()).unwrap();
        let q = |p: &kinematics::Pose| p.h + crate::math::rotate(q_b, p.theta_bkt);
        let g = m.gravity;
        let d1 = derivative(&m, l, 0, &q);
        let d2 = derivative(&m, l, 1, &q);
        assert_relative_eq!(
            full.lift_total - empty.lift_total,
            3200.0 * g * d1.y,
            max_relative = 1e-6
        );
        assert_relative_eq!(
            full.tilt - empty.tilt,
            3200.0 * g * d2.y,
            max_relative = 1e-6
        );
    }

    #[test]
    fn a_contact_force_at_the_edge_loads_the_cylinders_by_virtual_work() {
        // f_i = -F . d(edge)/dL_i for a force F at the cutting edge.
        let m = Machine::reference();
        let l = [0.08, 0.35];
        let sol = numerical::solve(&m, l[0], l[1], Start::Nominal).unwrap();
        let mut b = Bodies::new(&m);
        let none = Load {
            mass: 0.0,
            cog: m.bucket.cog,
        };
        let f0 = b.forces(&sol, none, Vec2::zeros()).unwrap();
        let force = v2(-40000.0, -15000.0);
        let f = b.forces(&sol, none, force).unwrap();
        let edge = |p: &kinematics::Pose| p.edge;
        let d1 = derivative(&m, l, 0, &edge);
        let d2 = derivative(&m, l, 1, &edge);
        assert_relative_eq!(
            f.lift_total - f0.lift_total,
            -force.dot(&d1),
            max_relative = 1e-6
        );
        assert_relative_eq!(f.tilt - f0.tilt, -force.dot(&d2), max_relative = 1e-6);
    }

    fn small_spec() -> LoadingSpec {
        let mut t = toml::Table::new();
        t.insert("cycles".into(), toml::Value::Integer(2));
        LoadingSpec::with_overrides(&t, "test").unwrap()
    }

    #[test]
    fn the_same_seed_gives_the_same_bytes_and_another_seed_other_bytes() {
        let m = Machine::reference();
        let spec = small_spec();
        let a = generate(&spec, &m, None, 3).unwrap().files().unwrap();
        let b = generate(&spec, &m, None, 3).unwrap().files().unwrap();
        let c = generate(&spec, &m, None, 4).unwrap().files().unwrap();
        assert_eq!(a, b);
        assert_ne!(a[0].1, c[0].1);
        // Every file name says synthetic; the map and the truth say so inside too.
        for (name, _) in &a {
            assert!(name.contains("synthetic"), "{name}");
        }
        for (_, bytes) in &a[1..] {
            assert!(String::from_utf8_lossy(bytes).contains("SYNTHETIC"));
        }
    }

    #[test]
    fn the_truth_covers_the_spec_and_the_dump_empties_the_bucket() {
        let m = Machine::reference();
        let spec = LoadingSpec::default_spec();
        let mut noise = Noise::new(1, "plan");
        let (path, plans) = plan(&spec, &m, &mut noise).unwrap();
        assert_eq!(plans.len(), 8);
        // One load per stratum of 0..4485 kg (each 560.6 kg wide).
        let mut loads: Vec<Real> = plans.iter().map(|p| p.heap.mass).collect();
        loads.sort_by(Real::total_cmp);
        for (k, x) in loads.iter().enumerate() {
            assert!(
                (k as Real * 560.625..(k + 1) as Real * 560.625).contains(x),
                "{k}: {x}"
            );
        }
        for p in &plans {
            // Full at the carry, empty at the end of the dump pose's angle.
            let ([l1, l2], _) = path.eval(p.dump1);
            let dumped = kinematics::forward(&m, l1, l2).unwrap().theta_bkt;
            assert_eq!(p.held(p.carry0 + 1.0, 0.2), p.heap.mass);
            assert_eq!(p.held(p.dump1 - 1e-9, dumped), 0.0);
            assert!(p.contact(p.breakout).norm() > 0.0 && p.contact(p.carry0) == Vec2::zeros());
            // The carry height from its stratum of 0.10-0.55 m.
            let ([l1, _], _) = path.eval(0.5 * (p.carry0 + p.carry1));
            assert!((0.10..=0.55).contains(&l1), "{l1}");
        }
    }

    #[test]
    fn a_spec_without_synthetic_in_the_name_is_refused() {
        let mut t = toml::Table::new();
        t.insert("file".into(), toml::Value::String("cycles.csv".into()));
        let err = LoadingSpec::with_overrides(&t, "spec.toml").unwrap_err();
        assert!(format!("{err:#}").contains("must say so"), "{err:#}");
    }
}
