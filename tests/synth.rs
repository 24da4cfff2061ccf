//! `loadercal synth`: the campaign it writes reads back through the log readers, is
//! byte-identical for the same seed, and (noise off) gives the truth back through
//! the model: sensor curve inverted, inverse kinematics, forces from pressures.

use std::collections::BTreeMap;
use std::path::Path;

use loadercal::log::map::{Frame, Role};
use loadercal::log::{ReadOptions, load_frame};
use loadercal::machine::Machine;
use loadercal::math::{Real, deg, rad};
use loadercal::model::{self, ModelKind, Options, kinematics};
use loadercal::synth::{self, Truth, campaign::KG_PER_LB};

use crate::util::{run_expect, tempdir};

/// Every file of a folder by name.
fn files(dir: &Path) -> BTreeMap<String, Vec<u8>> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect()
}

fn synth(dir: &Path, extra: &[&str]) {
    let out = dir.to_str().unwrap();
    let mut args = vec!["synth", "--out", out];
    args.extend_from_slice(extra);
    run_expect(Path::new("."), &args, 0);
}

fn frame(path: &Path) -> Frame {
    load_frame(path, None, &ReadOptions::default())
        .unwrap_or_else(|e| panic!("{}: {e:#}", path.display()))
        .0
}

fn col(f: &Frame, role: Role) -> &[f64] {
    &f.require(&role).unwrap().values
}

#[test]
fn synth_writes_a_campaign_and_refuses_a_non_empty_folder_without_force() {
    let tmp = tempdir();
    let dir = tmp.path().join("demo");
    synth(&dir, &[]);
    let names = files(&dir);
    for name in [
        "sensor-calibration-synthetic.xlsx",
        "lift-synthetic.xlsx",
        "lift-synthetic.map.toml",
        "tilt-synthetic.xlsx",
        "lift-cycle-synthetic.csv",
        "tilt-cycle-synthetic.lvm",
        "scale-table-synthetic.csv",
        "push-synthetic.tdms",
        "truth.toml",
        "README.md",
    ] {
        assert!(
            names.contains_key(name),
            "{name} missing; wrote {:?}",
            names.keys()
        );
    }
    // Every log name says synthetic, and every log has its map.
    for name in names
        .keys()
        .filter(|n| n.ends_with(".xlsx") || n.ends_with(".lvm"))
    {
        assert!(name.contains("synthetic"), "{name}");
        let stem = name.rsplit_once('.').unwrap().0;
        assert!(
            names.contains_key(&format!("{stem}.map.toml")),
            "no map for {name}"
        );
    }
    let out = run_expect(
        Path::new("."),
        &["synth", "--out", dir.to_str().unwrap()],
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("not empty") && err.contains("--force"),
        "{err}"
    );
    synth(&dir, &["--force"]);
}

#[test]
fn same_seed_gives_byte_identical_files_and_another_seed_does_not() {
    let tmp = tempdir();
    let (a, b, c) = (
        tmp.path().join("a"),
        tmp.path().join("b"),
        tmp.path().join("c"),
    );
    synth(&a, &["--seed", "7"]);
    synth(&b, &["--seed", "7"]);
    synth(&c, &["--seed", "8"]);
    let (fa, fb, fc) = (files(&a), files(&b), files(&c));
    assert_eq!(fa.keys().collect::<Vec<_>>(), fb.keys().collect::<Vec<_>>());
    for (name, bytes) in &fa {
        assert!(
            bytes == &fb[name],
            "{name} differs between two runs with seed 7"
        );
    }
    assert_ne!(fa["lift-synthetic.xlsx"], fc["lift-synthetic.xlsx"]);
    // The truth.toml written beside the logs makes the same campaign again.
    let d = tmp.path().join("d");
    let truth = a.join("truth.toml");
    synth(&d, &["--truth", truth.to_str().unwrap()]);
    for (name, bytes) in files(&d) {
        assert!(
            bytes == fa[&name],
            "{name} differs when made again from truth.toml"
        );
    }
}

#[test]
fn readers_read_back_every_log_synth_wrote() {
    let truth = Truth::default_truth();
    let m = Machine::reference();
    let out = synth::generate(&truth, &m, 3).unwrap();
    let tmp = tempdir();
    for (name, bytes) in &out.files {
        std::fs::write(tmp.path().join(name), bytes).unwrap();
    }
    // The in-memory tables the writers rendered, to compare against.
    let tables = &out.tables;
    assert_eq!(tables.len(), out.logs.len());
    let mut blanks = 0;
    for t in tables {
        let f = frame(&tmp.path().join(&t.file));
        assert_eq!(f.len(), t.rows.len(), "{}: rows", t.file);
        for (i, c) in t.columns.iter().enumerate() {
            let (values, scale) = if i == 0 {
                (&f.time, 1.0)
            } else {
                let Some(role) = &c.role else { continue };
                let scale = match c.unit.as_str() {
                    "bar" => 1e5,
                    "mm" => 1e-3,
                    _ => 1.0,
                };
                (&col(&f, Role::from_name(role)).to_vec(), scale)
            };
            for (r, row) in t.rows.iter().enumerate() {
                match row[i] {
                    None => {
                        blanks += 1;
                        assert!(
                            values[r].is_nan(),
                            "{}: {} row {r}: blank expected",
                            t.file,
                            c.name
                        )
                    }
                    Some(v) => {
                        let got = values[r];
                        assert!(
                            (got - v * scale).abs() <= 1e-12 * (v * scale).abs().max(1e-9),
                            "{}: {} row {r}: wrote {v} {}, read {got} (SI)",
                            t.file,
                            c.name,
                            c.unit
                        );
                    }
                }
            }
        }
    }
    // The default truth leaves about 0.1 % of the cells blank.
    assert!(
        blanks > 0,
        "the default truth should leave some blank cells"
    );
}

/// The default truth with every random effect off but the ground contact kept.
fn quiet_truth() -> Truth {
    let default = Truth::default_truth();
    let mut t = default.without_noise();
    t.effects.ground = default.effects.ground.clone();
    t
}

/// Writes the campaign of `truth` with the binary and returns the folder.
fn synth_with(truth: &Truth) -> tempfile::TempDir {
    let tmp = tempdir();
    let path = tmp.path().join("quiet-truth.toml");
    std::fs::write(&path, truth.to_toml()).unwrap();
    synth(
        &tmp.path().join("out"),
        &["--truth", path.to_str().unwrap()],
    );
    tmp
}

/// Per sample: the pose from the logged voltages (inverse sensor curve, inverse
/// kinematics) and the cylinder forces from the logged pressures (lift: per actuator).
struct Recovered {
    pose: kinematics::Pose,
    lift_per_actuator: Real,
    tilt: Real,
}

/// The model that recovers the truth: the analytical one with minor masses. The truth
/// comes from `synth::TRUTH_MODEL` (the numerical model), the same physics solved
/// independently, which agrees to round-off (docs/model.md §8); the analytical model is fast.
const RECOVER: ModelKind = ModelKind::Analytical;

fn recover(truth: &Truth, m: &Machine, f: &Frame) -> Vec<Recovered> {
    let e = &truth.effects;
    let (vb, vc) = (col(f, Role::BoomAngle), col(f, Role::BellcrankAngle));
    let (lp, lr) = (col(f, Role::PLiftPiston), col(f, Role::PLiftRod));
    let (tp, tr) = (col(f, Role::PTiltPiston), col(f, Role::PTiltRod));
    (0..f.len())
        .map(|i| {
            let tb = rad(e.boom_sensor.angle(vb[i]).unwrap());
            let bc = rad(e.bellcrank_sensor.angle(vc[i]).unwrap());
            let ex = kinematics::inverse(m, tb, bc);
            Recovered {
                pose: kinematics::forward(m, ex.l1ex, ex.l2ex).unwrap(),
                lift_per_actuator: m.lift.force_from_pressures(lp[i], lr[i]),
                tilt: m.tilt.force_from_pressures(tp[i], tr[i]),
            }
        })
        .collect()
}

#[test]
fn noise_off_the_model_recovers_the_truth_from_the_logs() {
    let truth = quiet_truth();
    let tmp = synth_with(&truth);
    let dir = tmp.path().join("out");
    let nominal = Machine::reference();
    let real = truth.true_machine(&nominal).unwrap();
    let opts = Options { minor_masses: true };
    let g = real.gravity_vector();

    // Steady-state sweeps: the logged forces are the truth model's at the logged pose
    // (within 1e-6 relative), and the external-force estimate is zero, except where
    // the ground carries its share of the bucket's weight (upwards, at P).
    for file in [
        "lift-synthetic.xlsx",
        "tilt-synthetic.xlsx",
        "lift-cycle-synthetic.csv",
        "tilt-cycle-synthetic.lvm",
    ] {
        let f = frame(&dir.join(file));
        let mut on_ground = 0;
        for r in recover(&truth, &real, &f) {
            let share = truth.effects.ground.share(r.pose.l1ex);
            let ext = -g * real.bucket.mass * share;
            on_ground += (share > 0.0) as usize;
            let model = model::forces(&real, RECOVER, opts, &r.pose, ext).unwrap();
            let lift_model = model.lift_per_cylinder(&real);
            assert!(
                (r.lift_per_actuator - lift_model).abs() <= 1e-6 * lift_model.abs(),
                "{file}: L1ex {:.4} m: lift {} N from pressures, {} N from the model",
                r.pose.l1ex,
                r.lift_per_actuator,
                lift_model
            );
            assert!(
                (r.tilt - model.tilt).abs() <= 1e-6 * model.tilt.abs().max(1e3),
                "{file}: tilt"
            );
            let lift_total = r.lift_per_actuator * real.lift.count as Real;
            let est = model::estimate(&real, RECOVER, opts, &r.pose, lift_total, r.tilt).unwrap();
            let scale = 1e-6 * lift_total.abs();
            assert!(
                (est.force - ext).norm() <= scale,
                "{file}: L1ex {:.4} m: estimated external force {:?} N, truth {:?} N",
                r.pose.l1ex,
                est.force,
                ext
            );
        }
        if file == "lift-synthetic.xlsx" {
            assert!(
                on_ground > 0,
                "the lift sweep starts with the bucket on the ground"
            );
        }
    }

    // Scale tests: after leaving the pile the bucket holds still; the payload
    // estimate there is the truth's payload within 1e-6 relative.
    let s = &truth.campaign.scale;
    for (i, file) in s.files.iter().enumerate() {
        let f = frame(&dir.join(file));
        let rec = recover(&truth, &real, &f);
        let hold_from = 1.0 + s.leave_s + 0.1; // in the pile for 1 s, then leaving
        let held: Vec<&Recovered> = rec
            .iter()
            .zip(&f.time)
            .filter(|(_, t)| **t > hold_from)
            .map(|(r, _)| r)
            .collect();
        assert!(held.len() > 100, "{file}: {} held samples", held.len());
        for r in held {
            let lift_total = r.lift_per_actuator * real.lift.count as Real;
            let est = model::estimate(&real, RECOVER, opts, &r.pose, lift_total, r.tilt).unwrap();
            let kg = est.payload_kg(&real);
            let want = s.payload_kg[i];
            assert!(
                (kg - want).abs() <= 1e-6 * want.max(1000.0),
                "{file}: payload {kg} kg, truth {want} kg"
            );
            assert!(
                est.force.x.abs() <= 1e-6 * lift_total.abs(),
                "{file}: Fx {} N",
                est.force.x
            );
        }
    }

    // Scale table (noise off): the reading is the machine plus payload, soa the payload.
    let table = std::fs::read_to_string(dir.join(&s.table)).unwrap();
    let mut lines = table.lines();
    assert_eq!(
        lines.next(),
        Some("test,scale [lb],soa [lb],log,scale_accuracy [lb]")
    );
    for (i, line) in lines.enumerate() {
        let cells: Vec<&str> = line.split(',').collect();
        assert_eq!(cells[0], s.tests[i]);
        let scale: Real = cells[1].parse().unwrap();
        let soa: Real = cells[2].parse().unwrap();
        let want = (s.machine_mass_kg + s.payload_kg[i]) / KG_PER_LB;
        assert!((scale - want).abs() <= 1e-9 * want, "{line}");
        assert!(
            (soa - s.payload_kg[i] / KG_PER_LB).abs() <= 1e-9 * want,
            "{line}"
        );
        assert_eq!(cells[3], s.files[i]);
    }

    // Push test: three peaks of -Fx near k * travel; Fx zero at the start and end, Fz zero.
    let p = &truth.campaign.push;
    let f = frame(&dir.join(&p.file));
    let fx: Vec<Real> = recover(&truth, &real, &f)
        .iter()
        .map(|r| {
            let lift_total = r.lift_per_actuator * real.lift.count as Real;
            let est = model::estimate(&real, RECOVER, opts, &r.pose, lift_total, r.tilt).unwrap();
            assert!(
                est.force.y.abs() <= 1e-6 * lift_total.abs(),
                "push: Fz {} N",
                est.force.y
            );
            est.force.x
        })
        .collect();
    let peak = p.stiffness_n_per_m * p.travel_m;
    let tol = 1e-6 * peak;
    assert!(
        fx[0].abs() < tol && fx[fx.len() - 1].abs() < tol,
        "push: Fx at the ends {} {}",
        fx[0],
        fx[fx.len() - 1]
    );
    // Split into contact phases (Fx < 0) and take each one's deepest push.
    let mut peaks = Vec::new();
    let mut cur: Option<Real> = None;
    for &x in &fx {
        if x < -tol {
            cur = Some(cur.map_or(-x, |c: Real| c.max(-x)));
        } else if let Some(c) = cur.take() {
            peaks.push(c);
        }
    }
    assert_eq!(peaks.len(), p.phases, "push phases: {peaks:?}");
    for pk in peaks {
        // At 20 Hz the last sample before the turn lies within 1 % of the deepest
        // compression; the damper can add up to beta * the peak speed.
        assert!(
            pk >= 0.99 * peak && pk <= peak + p.damping_n_s_per_m * p.travel_m,
            "push peak {pk} N vs k x = {peak} N"
        );
    }
}

#[test]
fn noise_off_the_calibration_session_follows_the_sensor_curves() {
    let truth = Truth::default_truth().without_noise();
    let tmp = synth_with(&truth);
    let real = truth.true_machine(&Machine::reference()).unwrap();
    let f = frame(
        &tmp.path()
            .join("out")
            .join(&truth.campaign.calibration.file),
    );
    let (l1, l2) = (col(&f, Role::L1ex), col(&f, Role::L2ex));
    let (vb, vc) = (col(&f, Role::BoomAngle), col(&f, Role::BellcrankAngle));
    // Samples per pose times the reachable poses of the grid.
    let plan = &truth.campaign.calibration;
    let reachable = plan
        .l1ex_m
        .iter()
        .flat_map(|a| plan.l2ex_m.iter().map(move |b| (*a, *b)))
        .filter(|(a, b)| kinematics::forward(&real, *a, *b).is_ok())
        .count();
    assert_eq!(f.len(), reachable * plan.samples_per_pose);
    for i in 0..f.len() {
        let pose = kinematics::forward(&real, l1[i], l2[i]).unwrap();
        let want_b = truth.effects.boom_sensor.voltage(deg(pose.theta_boom));
        let want_c = truth
            .effects
            .bellcrank_sensor
            .voltage(deg(pose.bellcrank_rel()));
        assert!(
            (vb[i] - want_b).abs() < 1e-9 && (vc[i] - want_c).abs() < 1e-9,
            "row {i}"
        );
    }
}

#[test]
fn a_truth_with_a_non_monotonic_sensor_curve_is_refused_by_key() {
    let tmp = tempdir();
    let text = synth::truth::DEFAULT_TRUTH_TOML.replace(
        "coefficients_v = [2.4863, 0.022385, 1.8e-6, -1.1e-7]",
        "coefficients_v = [2.5, 0.0, 1e-4]",
    );
    let path = tmp.path().join("bad-truth.toml");
    std::fs::write(&path, text).unwrap();
    let out = run_expect(
        Path::new("."),
        &[
            "synth",
            "--truth",
            path.to_str().unwrap(),
            "--out",
            tmp.path().join("o").to_str().unwrap(),
        ],
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad-truth.toml") && err.contains("effects.boom_sensor"),
        "{err}"
    );
}

#[test]
fn the_calibration_session_covers_the_sensor_range_of_every_other_log() {
    // A fit from the session must apply to every log without extrapolation: noise
    // off, every log's voltages lie inside the session's voltage range.
    let truth = Truth::default_truth().without_noise();
    let tables = synth::campaign::tables(&truth, &Machine::reference(), 1).unwrap();
    let range = |t: &synth::Table, name: &str| {
        let i = t.columns.iter().position(|c| c.name == name).unwrap();
        let v = t.rows.iter().filter_map(|r| r[i]);
        (
            v.clone().fold(Real::INFINITY, Real::min),
            v.fold(Real::NEG_INFINITY, Real::max),
        )
    };
    let session = &tables[0];
    assert_eq!(session.file, truth.campaign.calibration.file);
    for name in ["Boom Angle", "Bellcrank Angle"] {
        let (lo, hi) = range(session, name);
        for t in &tables[1..] {
            let (a, b) = range(t, name);
            assert!(
                a >= lo && b <= hi,
                "{}: {name} {a}..{b} V outside the session's {lo}..{hi} V",
                t.file
            );
        }
    }
}

#[test]
fn continuous_cycles_carry_the_friction_of_the_moving_cylinder() {
    // Noise off, friction on: while the lift extends, the logged lift force exceeds the
    // static model by at least the Coulomb friction (and at most Coulomb + viscous at
    // the peak speed, pi/2 times the mean speed of a half-cosine move); while it
    // retracts it falls short by the same; the tilt force, held, stays the model's.
    let default = Truth::default_truth();
    let mut truth = default.without_noise();
    truth.effects.hydraulics = default.effects.hydraulics.clone();
    let tmp = synth_with(&truth);
    let real = truth.true_machine(&Machine::reference()).unwrap();
    let fr = truth.effects.hydraulics.lift_friction;
    let plan = &truth.campaign.lift_cycle;
    let vmax = plan.speed_m_per_s * std::f64::consts::FRAC_PI_2;
    let f = frame(&tmp.path().join("out").join(&plan.file));
    let rec = recover(&truth, &real, &f);
    let opts = Options { minor_masses: true };
    let (mut up, mut down) = (0, 0);
    for w in rec.windows(3) {
        let (before, r, after) = (&w[0], &w[1], &w[2]);
        let model =
            model::forces(&real, RECOVER, opts, &r.pose, loadercal::math::v2(0.0, 0.0)).unwrap();
        let diff = r.lift_per_actuator - model.lift_per_cylinder(&real);
        let (rising, falling) = (
            after.pose.l1ex > before.pose.l1ex + 1e-9,
            after.pose.l1ex < before.pose.l1ex - 1e-9,
        );
        let band = fr.coulomb_n..=fr.coulomb_n + fr.viscous_n_s_per_m * vmax + 1e-6;
        if rising && before.pose.l1ex < r.pose.l1ex && r.pose.l1ex < after.pose.l1ex {
            up += 1;
            assert!(
                band.contains(&diff),
                "extending at L1ex {:.4} m: friction {diff} N",
                r.pose.l1ex
            );
        } else if falling && before.pose.l1ex > r.pose.l1ex && r.pose.l1ex > after.pose.l1ex {
            down += 1;
            assert!(
                band.contains(&-diff),
                "retracting at L1ex {:.4} m: friction {diff} N",
                r.pose.l1ex
            );
        } else if (after.pose.l1ex - before.pose.l1ex).abs() < 1e-12 {
            assert!(
                diff.abs() <= 1e-6 * model.lift_total.abs(),
                "still: {diff} N"
            );
        }
        assert!(
            (r.tilt - model.tilt).abs() <= 1e-6 * model.tilt.abs().max(1e3),
            "tilt held"
        );
    }
    assert!(up > 50 && down > 50, "moving samples: {up} up, {down} down");
}

#[test]
fn another_machine_file_is_used_and_written_into_the_truth() {
    // The same geometry with a heavier boom: the written truth carries that machine
    // inline, and the real machine has the heavier boom too.
    let tmp = tempdir();
    let text = loadercal::machine::REFERENCE_TOML.replace("mass = 1420.0", "mass = 1500.0");
    let mpath = tmp.path().join("heavy-boom.toml");
    std::fs::write(&mpath, text).unwrap();
    let out = tmp.path().join("o");
    synth(&out, &["--machine", mpath.to_str().unwrap()]);
    let truth = Truth::load(&out.join("truth.toml")).unwrap();
    let nominal = truth.nominal_machine(None, Some(&out)).unwrap();
    assert_eq!(nominal.boom.mass, 1500.0);
    let real = Machine::load(&out.join(synth::campaign::TRUE_MACHINE_FILE)).unwrap();
    assert_eq!(real.boom.mass, 1500.0);
}

#[test]
fn fit_sensors_flag_writes_a_calibration_beside_the_logs() {
    let tmp = tempdir();
    let out = tmp.path().join("o");
    synth(&out, &["--fit-sensors"]);
    let cal = std::fs::read_to_string(out.join("calibration.toml")).unwrap();
    assert!(cal.contains("sensor-calibration-synthetic.xlsx"), "{cal}");
}

#[test]
fn sensor_noise_has_the_spread_the_truth_asks_for() {
    // The same campaign with and without sensor noise (same times, same poses): the
    // difference is noise plus quantisation, whose std is sqrt(std^2 + q^2 / 12).
    let quiet = Truth::default_truth().without_noise();
    let mut noisy = quiet.clone();
    noisy.effects.sensor_noise = Truth::default_truth().effects.sensor_noise;
    let m = Machine::reference();
    let (a, b) = (
        synth::campaign::tables(&quiet, &m, 1).unwrap(),
        synth::campaign::tables(&noisy, &m, 1).unwrap(),
    );
    let n = &noisy.effects.sensor_noise;
    for (unit, std, q) in [
        ("bar", n.pressure_noise_bar, n.pressure_quantum_bar),
        ("V", n.voltage_noise_v, n.voltage_quantum_v),
    ] {
        let mut d = Vec::new();
        // The loading log has its own noise (campaign.loading), not effects.sensor_noise.
        let loading = |t: &&synth::Table| !t.file.starts_with("loading-cycles");
        for (ta, tb) in a.iter().filter(loading).zip(b.iter().filter(loading)) {
            assert_eq!(ta.rows.len(), tb.rows.len());
            for (c, col) in ta.columns.iter().enumerate() {
                if col.unit != unit {
                    continue;
                }
                d.extend(
                    ta.rows
                        .iter()
                        .zip(&tb.rows)
                        .map(|(ra, rb)| rb[c].unwrap() - ra[c].unwrap()),
                );
            }
        }
        let mean = d.iter().sum::<Real>() / d.len() as Real;
        let sd =
            (d.iter().map(|x| (x - mean).powi(2)).sum::<Real>() / (d.len() - 1) as Real).sqrt();
        let want = (std * std + q * q / 12.0).sqrt();
        // Thousands of samples: the sample std lies within 3 % (more than 4 standard errors).
        assert!(
            (sd / want - 1.0).abs() < 0.03,
            "{unit}: std {sd}, expected {want} ({} samples)",
            d.len()
        );
        assert!(mean.abs() < 0.1 * want, "{unit}: mean {mean}");
    }
}

#[test]
fn the_committed_demo_is_what_synth_makes_now() {
    // data/demo is made by `cargo run -- synth --out data/demo --force --fit-sensors`;
    // every file synth writes must equal what it writes today (calibration.toml and
    // the fit's report come from fit-sensors and are not compared here).
    let demo = crate::util::root().join("data/demo");
    let out = synth::generate(&Truth::default_truth(), &Machine::reference(), 1).unwrap();
    for (name, bytes) in &out.files {
        let committed = std::fs::read(demo.join(name)).unwrap_or_default();
        assert!(
            &committed == bytes,
            "data/demo/{name} is stale: run `cargo run -- synth --out data/demo --force --fit-sensors`"
        );
    }
}

#[test]
fn the_committed_dynamic_demo_is_what_synth_dynamics_makes_now() {
    // data/demo/dynamics is made by `cargo run -- synth-dynamics --seed 1 --out
    // data/demo/dynamics --force`: every file must equal what it writes today, and the
    // folder holds no other file.
    let demo = crate::util::root().join("data/demo/dynamics");
    let t = loadercal::synth::dynamic_truth::DynamicTruth::default_truth();
    let (out, _) =
        loadercal::synth::dynamic_plan::files(&t, &Machine::reference(), 1, false).unwrap();
    for (name, bytes) in &out {
        let committed = std::fs::read(demo.join(name)).unwrap_or_default();
        assert!(
            &committed == bytes,
            "data/demo/dynamics/{name} is stale: run `cargo run -- synth-dynamics --seed 1 --out data/demo/dynamics --force`"
        );
    }
    let mut names: Vec<String> = out.iter().map(|f| f.0.clone()).collect();
    names.sort();
    assert_eq!(files(&demo).keys().cloned().collect::<Vec<_>>(), names);
}

#[test]
fn synth_loading_cycles_writes_a_log_its_map_and_truth_that_read_back() {
    // Two cycles, noise off, as an .lvm: the log's angles at the middle of each carry
    // give back the truth's carry extensions through inverse kinematics.
    let tmp = tempdir();
    let spec = tmp.path().join("spec.toml");
    std::fs::write(
        &spec,
        "cycles = 2\nfile = \"lc-synthetic.lvm\"\nangle_noise_deg = 0.0\nangle_quantum_deg = 0.0\ntime_jitter_s = 0.0\ncarry_drift_m = 0.0\n",
    )
    .unwrap();
    let dir = tmp.path().join("out");
    let args = ["--loading-spec", spec.to_str().unwrap(), "--seed", "5"];
    synth(&dir, &args);
    let names = files(&dir);
    let keys: Vec<&String> = names.keys().collect();
    assert_eq!(
        keys,
        [
            "lc-synthetic.lvm",
            "lc-synthetic.map.toml",
            "lc-synthetic.truth.toml"
        ]
    );
    let text = String::from_utf8_lossy(&names["lc-synthetic.truth.toml"]).into_owned();
    let truth: synth::cycles::LoadingTruth =
        toml::from_str(&text).unwrap_or_else(|e| panic!("{e}\n{text}"));
    assert!(text.starts_with("# SYNTHETIC"));
    assert_eq!(truth.cycles.len(), 2);
    let f = frame(&dir.join("lc-synthetic.lvm"));
    let (t, boom, bc) = (
        &f.time,
        col(&f, Role::BoomAngle),
        col(&f, Role::BellcrankAngle),
    );
    let m = Machine::reference();
    for c in &truth.cycles {
        let mid = 0.5 * (c.carry_start_s + c.carry_end_s);
        let i = t.iter().position(|&x| x >= mid).unwrap();
        let ext = kinematics::inverse(&m, boom[i], bc[i]);
        assert!(
            (ext.l1ex - c.carry_l1ex_m).abs() < 1e-9,
            "{} {}",
            ext.l1ex,
            c.carry_l1ex_m
        );
        assert!((ext.l2ex - c.carry_l2ex_m).abs() < 1e-9);
        assert!(c.load_dx_m.abs() < 0.2 && c.mass_kg <= 4485.0);
    }
    // The same seed again: the same bytes.
    let again = tmp.path().join("again");
    synth(&again, &args);
    assert_eq!(files(&again), names);
}
