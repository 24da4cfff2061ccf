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
//!
//! Files: `spec.rs` the plan of a log (the spec file and its checks), `plan.rs` the
//! cycles' heaps, poses and phase times, `truth.rs` the truth written beside the log;
//! this file the sampling (the truth forces, friction, sensors) into the log.

mod plan;
mod spec;
mod truth;

pub use spec::{AngleUnit, DEFAULT_SPEC_PATH, DEFAULT_SPEC_TOML, LoadingSpec, NOISE_KEYS};
pub use truth::{CycleTruth, LoadingLog, LoadingTruth};

use anyhow::{Context, bail};

use super::campaign::{Path, split};
use super::heap::Load;
use super::truth::{Friction, SensorCurve};
use super::{Column, Noise, Table, quantise};
use crate::machine::Machine;
use crate::math::{Real, Vec2, deg, v2};
use crate::model::numerical::{self, Solution, Start};
use crate::model::{Forces, Options, kinematics};
use plan::{CyclePlan, plan};
use spec::PRESSURE_SPAN_BAR;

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
