//! `loadercal payload`: a log built here with the model (pressures from
//! `model::forces` at known poses with a known external force, plus seeded noise)
//! gives the known load back within its noise; a push log gives its peaks back.

use std::path::Path;

use loadercal::machine::Machine;
use loadercal::math::v2;
use loadercal::model::{self, ModelKind, Options};

use crate::util::{json, run_expect, tempdir};

/// A small deterministic normal generator (xorshift64* + Box-Muller).
pub struct Noise(u64);

impl Noise {
    pub fn new(seed: u64) -> Noise {
        Noise(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (2.0 * std::f64::consts::PI * u2).cos()
    }
}

/// One phase of a synthetic log: from pose a to pose b and external force fa to fb
/// (N at P), linearly over `secs`.
pub struct Phase {
    pub secs: f64,
    pub pose: [[f64; 2]; 2],
    pub ext: [[f64; 2]; 2],
}

pub const RATE_HZ: f64 = 20.0;
/// Rod-side pressure held in every cylinder (bar) and the pressure noise (bar, std).
pub const ROD_BAR: f64 = 5.0;

/// Writes `<dir>/<name>.csv` (SYNTHETIC, made by this test) with time, extensions and
/// the four pressures from the analytical model with the link and cylinder masses
/// (the default model of every command), and the map
/// `<name>.map.toml` beside it.
pub fn write_log(dir: &Path, name: &str, phases: &[Phase], noise_bar: f64, seed: u64) {
    write_log_with(
        dir,
        name,
        phases,
        noise_bar,
        seed,
        ModelKind::Analytical,
        Options { minor_masses: true },
    );
}

/// [`write_log`] with the pressures from another model.
pub fn write_log_with(
    dir: &Path,
    name: &str,
    phases: &[Phase],
    noise_bar: f64,
    seed: u64,
    kind: ModelKind,
    opts: Options,
) {
    let m = Machine::reference();
    let mut rng = Noise::new(seed);
    let mut s = String::from(
        "# SYNTHETIC log written by tests/payload.rs\nTime [s],L1ex [m],L2ex [m],Lift Piston [bar],Lift Rod [bar],Tilt Piston [bar],Tilt Rod [bar]\n",
    );
    let mut t0 = 0.0;
    let mut k = 0usize;
    for ph in phases {
        let n = (ph.secs * RATE_HZ).round() as usize;
        for i in 0..n {
            let u = i as f64 / n as f64;
            let lerp = |a: f64, b: f64| a + (b - a) * u;
            let (l1, l2) = (
                lerp(ph.pose[0][0], ph.pose[1][0]),
                lerp(ph.pose[0][1], ph.pose[1][1]),
            );
            let ext = v2(
                lerp(ph.ext[0][0], ph.ext[1][0]),
                lerp(ph.ext[0][1], ph.ext[1][1]),
            );
            let pose = model::pose(&m, kind, l1, l2).expect("reachable test pose");
            let f = model::forces(&m, kind, opts, &pose, ext).unwrap();
            // F_cyl = p_piston A_piston - p_rod A_annulus, per cylinder.
            let rod = ROD_BAR * 1e5;
            let plp = (f.lift_total / m.lift.count as f64 + rod * m.lift.annulus_area())
                / m.lift.piston_area();
            let ptp =
                (f.tilt / m.tilt.count as f64 + rod * m.tilt.annulus_area()) / m.tilt.piston_area();
            let p = [plp / 1e5, ROD_BAR, ptp / 1e5, ROD_BAR].map(|v| v + noise_bar * rng.normal());
            let t = t0 + i as f64 / RATE_HZ;
            s += &format!(
                "{t:.3},{l1:.6},{l2:.6},{:.4},{:.4},{:.4},{:.4}\n",
                p[0], p[1], p[2], p[3]
            );
            k += 1;
        }
        t0 += n as f64 / RATE_HZ;
    }
    assert!(k > 0);
    std::fs::write(dir.join(format!("{name}.csv")), s).unwrap();
    let map = r#"schema = 1
[time]
column = "Time"
unit = "s"
[channels]
l1ex = { column = "L1ex", unit = "m" }
l2ex = { column = "L2ex", unit = "m" }
p_lift_piston = { column = "Lift Piston", unit = "bar" }
p_lift_rod = { column = "Lift Rod", unit = "bar" }
p_tilt_piston = { column = "Tilt Piston", unit = "bar" }
p_tilt_rod = { column = "Tilt Rod", unit = "bar" }
"#;
    std::fs::write(dir.join(format!("{name}.map.toml")), map).unwrap();
}

/// A loading cycle: 3 s in the pile (Fx = -14 kN plus the load), 3 s leaving it
/// (the pile force fades out), 8 s carrying still, 2 s dumping, 3 s still empty.
pub fn cycle_phases(load_kg: f64) -> Vec<Phase> {
    let g = Machine::reference().gravity;
    let w = -load_kg * g;
    let (dig, carry, dumped) = ([0.06, 0.32], [0.26, 0.56], [0.26, 0.30]);
    vec![
        Phase {
            secs: 3.0,
            pose: [dig, dig],
            ext: [[-14000.0, w + 6000.0], [-14000.0, w + 6000.0]],
        },
        Phase {
            secs: 3.0,
            pose: [dig, carry],
            ext: [[-14000.0, w + 6000.0], [0.0, w]],
        },
        Phase {
            secs: 8.0,
            pose: [carry, carry],
            ext: [[0.0, w], [0.0, w]],
        },
        Phase {
            secs: 2.0,
            pose: [carry, dumped],
            ext: [[0.0, w], [0.0, 0.0]],
        },
        Phase {
            secs: 3.0,
            pose: [dumped, dumped],
            ext: [[0.0, 0.0], [0.0, 0.0]],
        },
    ]
}

#[test]
fn a_log_with_a_known_load_gives_it_back_within_its_noise() {
    let dir = tempdir();
    // 2500 kg in the bucket; pressure noise 0.35 bar (std) on every channel (the
    // synthetic campaign's default).
    let load = 2500.0;
    write_log(dir.path(), "cycle-synthetic", &cycle_phases(load), 0.35, 7);
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "cycle-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    assert_eq!(v["model"], "analytical");
    assert_eq!(v["minor_masses"], true, "the default model carries them");
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 1, "{v:#}");
    let c = &cycles[0];
    let (w, u) = (
        c["payload_kg"].as_f64().unwrap(),
        c["payload_u_kg"].as_f64().unwrap(),
    );
    // The noise term comes from 0.35 bar of noise averaged over ~160 samples: a few kg,
    // not zero and not hundreds; the total (k = 1) is the budget in quadrature, with
    // the bundled spec's sensor accuracy (0.25 % FS, rectangular) and the holding-friction
    // band, tens of kg each.
    let b = &c["payload_budget"];
    let noise = b["noise_kg"].as_f64().unwrap();
    assert!(noise > 0.1 && noise < 50.0, "noise {noise}");
    let terms = [
        "noise_kg",
        "pressure_accuracy_kg",
        "holding_friction_kg",
        "load_cog_kg",
    ];
    let sum: f64 = terms.iter().map(|k| b[*k].as_f64().unwrap().powi(2)).sum();
    assert!((sum.sqrt() - u).abs() < 1e-9 * u, "{u} vs the budget {b}");
    assert!(b["pressure_accuracy_kg"].as_f64().unwrap() > 5.0, "{b}");
    assert_eq!(b["coverage_k"], 1.0);
    // No calibration: no angle-calibration term.
    assert!(c["uncertainty"]["calibration_pose_kg"].is_null());
    assert!(b["angle_calibration_kg"].is_null());
    assert!(
        (w - load).abs() <= 4.0 * u,
        "payload {w} kg +- {u}, expected {load}"
    );
    // The carry window lies within the 8 s hold (6-14 s) and the dump follows it.
    let (s, e) = (c["start_s"].as_f64().unwrap(), c["end_s"].as_f64().unwrap());
    assert!(s >= 5.9 && e <= 14.1 && e - s > 5.0, "window {s}-{e}");
    let dump = c["dump_s"].as_f64().unwrap();
    assert!(dump > e && dump < 16.1, "dump at {dump}");
    // The "dig" (a still 14 kN push at P, 6 kN up) fits a vertical load near the heel
    // at one pose (docs/model.md §17): the load-point test need not call it a
    // contact, and a peak is only reported where it does.
    let peaks = v["peaks"]["count"].as_u64().unwrap();
    assert!(peaks <= 1, "{peaks}");
    if peaks == 1 {
        let peak = v["peaks"]["fx_n"][0].as_f64().unwrap();
        assert!((peak + 14000.0).abs() < 1500.0, "peak {peak}");
    }
    for f in [
        "payload.csv",
        "cycles.csv",
        "payload.json",
        "payload-over-time.png",
        "payload-over-time.svg",
    ] {
        assert!(dir.path().join("rep").join(f).is_file(), "{f} missing");
    }
    // The per-sample CSV names its units.
    let csv = std::fs::read_to_string(dir.path().join("rep/payload.csv")).unwrap();
    assert!(csv.starts_with("time [s],"), "{}", &csv[..80]);
    assert!(csv.lines().next().unwrap().contains("payload [kg]"));
}

#[test]
fn without_noise_the_load_comes_back_to_round_off() {
    // The log is written with 6 decimals of m and 4 of bar: that rounding is the
    // only error left, far below a kilogram.
    let dir = tempdir();
    write_log(dir.path(), "exact-synthetic", &cycle_phases(3000.0), 0.0, 1);
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "exact-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    let w = v["cycles"][0]["payload_kg"].as_f64().unwrap();
    assert!((w - 3000.0).abs() < 0.5, "payload {w}");
}

#[test]
fn a_push_test_gives_three_peaks() {
    // Three pushes against a rig at a fixed pose: Fx ramps to -20, -22, -21 kN and back.
    let dir = tempdir();
    let pose = [0.10, 0.42];
    let mut phases = vec![Phase {
        secs: 2.0,
        pose: [pose, pose],
        ext: [[0.0, 0.0], [0.0, 0.0]],
    }];
    for peak in [-20000.0, -22000.0, -21000.0] {
        phases.push(Phase {
            secs: 3.0,
            pose: [pose, pose],
            ext: [[0.0, 0.0], [peak, 0.0]],
        });
        phases.push(Phase {
            secs: 2.0,
            pose: [pose, pose],
            ext: [[peak, 0.0], [0.0, 0.0]],
        });
        phases.push(Phase {
            secs: 2.0,
            pose: [pose, pose],
            ext: [[0.0, 0.0], [0.0, 0.0]],
        });
    }
    write_log(dir.path(), "push-synthetic", &phases, 0.5, 3);
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "push-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    assert_eq!(v["peaks"]["count"], 3, "{:#}", v["peaks"]);
    let times: Vec<f64> = v["peaks"]["times_s"]
        .as_array()
        .unwrap()
        .iter()
        .map(|t| t.as_f64().unwrap())
        .collect();
    // Peaks at the end of each push ramp: 2 + 3 = 5 s, then every 7 s.
    for (t, want) in times.iter().zip([5.0, 12.0, 19.0]) {
        assert!((t - want).abs() <= 0.15, "peak at {t} s, expected {want}");
    }
    // A peak is Fx averaged over 0.25 s: a rise at a N/s (peak / 3 s) and a fall at
    // b N/s (peak / 2 s) lose about 0.125 s x ab / (a + b) = peak / 40 at the apex:
    // 500, 550 and 525 N.
    for (f, want) in v["peaks"]["fx_n"]
        .as_array()
        .unwrap()
        .iter()
        .zip([-19500.0, -21450.0, -20475.0])
    {
        assert!(
            (f.as_f64().unwrap() - want).abs() < 300.0,
            "peak {f}, expected {want}"
        );
    }
    // Fx starts and ends near zero: within 4 standard errors of its per-sample noise
    // over the first and the last second (payload.csv, column 10 = Fx [N]).
    let csv = std::fs::read_to_string(dir.path().join("rep/payload.csv")).unwrap();
    let fx: Vec<f64> = csv
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(9).unwrap().parse().unwrap())
        .collect();
    for (key, part) in [
        ("fx_start_n", &fx[..20]),
        ("fx_end_n", &fx[fx.len() - 20..]),
    ] {
        let n = part.len() as f64;
        let mean = part.iter().sum::<f64>() / n;
        let sd = (part.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
        let got = v[key].as_f64().unwrap();
        assert!(
            (got - mean).abs() < 1e-6 * sd.max(1.0) + 1e-9,
            "{key} {got} vs {mean}"
        );
        assert!(
            got.abs() < 4.0 * sd / n.sqrt(),
            "{key} = {got} N, noise {sd} N per sample"
        );
    }
}

#[test]
fn the_numerical_model_with_minor_masses_reads_its_own_log() {
    // Pressures from the numerical model with the link and cylinder masses: the same
    // model recovers 1800 kg to round-off of the written digits; the thesis's model
    // (analytical, no minor masses) reads the masses' extra lift force as payload.
    let dir = tempdir();
    let opts = Options { minor_masses: true };
    write_log_with(
        dir.path(),
        "num-synthetic",
        &cycle_phases(1800.0),
        0.0,
        1,
        ModelKind::Numerical,
        opts,
    );
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "num-synthetic.csv",
            "--model",
            "numerical",
            "--minor-masses",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    assert_eq!(v["model"], "numerical");
    assert_eq!(v["minor_masses"], true);
    let w = v["cycles"][0]["payload_kg"].as_f64().unwrap();
    assert!((w - 1800.0).abs() < 0.5, "payload {w}");
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "num-synthetic.csv",
            "--no-minor-masses",
            "--format",
            "json",
            "--out",
            "rep2",
        ],
        0,
    );
    let w_thesis = json(&out)["cycles"][0]["payload_kg"].as_f64().unwrap();
    assert!(
        (w_thesis - 1800.0).abs() > 10.0,
        "the minor masses matter: {w_thesis}"
    );
}

#[test]
fn two_cycles_give_two_payloads_and_two_dumps() {
    let dir = tempdir();
    let mut phases = cycle_phases(1200.0);
    phases.extend(cycle_phases(2600.0));
    write_log(dir.path(), "two-synthetic", &phases, 0.2, 5);
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            "two-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    let cycles = v["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2, "{v:#}");
    // Each cycle lasts 19 s: the second carry window lies 19 s after the first.
    for (c, want) in cycles.iter().zip([1200.0, 2600.0]) {
        let (w, u) = (
            c["payload_kg"].as_f64().unwrap(),
            c["payload_u_kg"].as_f64().unwrap(),
        );
        assert!((w - want).abs() <= 4.0 * u, "{w} +- {u}, expected {want}");
        assert!(c["dump_s"].as_f64().unwrap() > c["end_s"].as_f64().unwrap());
    }
    let s0 = cycles[0]["start_s"].as_f64().unwrap();
    let s1 = cycles[1]["start_s"].as_f64().unwrap();
    assert!((s1 - s0 - 19.0).abs() < 1.0, "{s0} {s1}");
    // The "dig" here is a still 14 kN push at P with 6 kN up: at one pose a vertical
    // load near the heel gives the same two forces (docs/model.md §17), so the
    // load-point test does not call it a contact and its Fx is no peak; Fx at P
    // alone never gates one. The carries are weighed either way.
    assert!(v["peaks"]["count"].as_u64().unwrap() <= 2);
    assert_eq!(v["rejected_cycles"].as_array().unwrap().len(), 0);
}

#[test]
fn samples_near_the_singular_curve_get_no_estimate_and_are_counted() {
    // A tilt sweep at a held L1ex crosses the curve where P lies on the line O-H
    // (obs = 0): there the inverse problem has no answer and rounding alone makes
    // Fx spikes. Every sample with |obs| < 0.05 (the default) must be blank and
    // counted; every other sample gives the 2 t load back (no noise).
    let dir = tempdir();
    let w = -2000.0 * Machine::reference().gravity;
    let sweep = vec![Phase {
        secs: 20.0,
        pose: [[0.44, 0.05], [0.44, 0.55]],
        ext: [[0.0, w], [0.0, w]],
    }];
    write_log(dir.path(), "singular-synthetic", &sweep, 0.0, 1);
    let args = [
        "payload",
        "singular-synthetic.csv",
        "--format",
        "json",
        "--out",
        "rep",
    ];
    let out = run_expect(dir.path(), &args, 0);
    let err = String::from_utf8_lossy(&out.stderr);
    let v = json(&out);
    let csv = std::fs::read_to_string(dir.path().join("rep/payload.csv")).unwrap();
    let (mut near, mut far) = (0, 0);
    for line in csv.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let obs: f64 = f[12].parse().unwrap();
        if obs.abs() < 0.05 {
            near += 1;
            assert_eq!((f[9], f[10], f[11]), ("", "", ""), "blank at obs {obs}");
        } else {
            far += 1;
            let kg: f64 = f[11].parse().unwrap();
            // Rounding of the log (1e-6 m, 1e-4 bar) grows as 1/obs near the curve.
            assert!(
                (kg - 2000.0).abs() < 2.0 / obs.abs(),
                "{kg} kg at obs {obs}"
            );
        }
    }
    assert!(
        near > 0 && far > 300,
        "the sweep crosses the curve: {near} near, {far} far"
    );
    assert_eq!(v["near_singular_samples"].as_u64(), Some(near));
    assert!(err.contains("near the singular curve"), "{err}");
    // --min-obs 0 keeps them all.
    let mut all = args[..4].to_vec();
    all.extend(["--min-obs", "0", "--out", "rep0"]);
    let v0 = json(&run_expect(dir.path(), &all, 0));
    assert_eq!(v0["near_singular_samples"].as_u64(), Some(0));
    let bad = run_expect(dir.path(), &[&args[..], &["--min-obs", "1.5"]].concat(), 2);
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--min-obs 1.5: expected"));
}

/// The demo's SYNTHETIC loading-cycle log (heap payloads off P, dig to breakout,
/// carry, progressive dump; link and cylinder masses, 0.5 bar and 0.02 deg noise,
/// pressure offsets) weighed with the truth's machine and default flags: each of its
/// 8 cycles is found and its carry payload is within max(0.5 % of reading, 15 kg) of
/// the mass in its truth file (issue 14). Cycle 8 (334 kg) is a regression: its
/// lift's moving-friction band broke the loaded stretch before the carry, and the
/// cycle was listed as never still.
#[test]
fn every_demo_loading_cycle_is_weighed_within_half_a_percent_of_its_truth() {
    let demo = crate::util::root().join("data/demo");
    let truth: toml::Value = toml::from_str(
        &std::fs::read_to_string(demo.join("loading-cycles-synthetic.truth.toml")).unwrap(),
    )
    .unwrap();
    let masses: Vec<f64> = truth["cycles"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["mass_kg"].as_float().unwrap())
        .collect();
    assert_eq!(masses.len(), 8);
    let dir = tempdir();
    let out = run_expect(
        dir.path(),
        &[
            "payload",
            demo.join("loading-cycles-synthetic.csv").to_str().unwrap(),
            "--machine",
            demo.join("true-machine-synthetic.toml").to_str().unwrap(),
            "--out",
            dir.path().join("out").to_str().unwrap(),
            "--format",
            "json",
        ],
        0,
    );
    let j = json(&out);
    let cycles = j["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 8, "rejected: {}", j["rejected_cycles"]);
    for (c, truth) in cycles.iter().zip(&masses) {
        let m = c["payload_kg"].as_f64().unwrap();
        let tol = (0.005 * truth).max(15.0);
        assert!(
            (m - truth).abs() <= tol,
            "{m} kg against the truth's {truth} kg"
        );
    }
    // The truth table (what the report's payload page shows): the truth file's masses,
    // in order, against the cycles weighed: error = payload - truth, in kg and in % of
    // the reading, and the truth within 2 u.
    let t = &j["synthetic_truth"];
    assert!(t["note"].as_str().unwrap().contains("SYNTHETIC"));
    assert_eq!(t["cycles"], 8);
    assert_eq!(t["weighed"], 8);
    assert_eq!(t["unmatched_weighed"], 0);
    let rows = t["rows"].as_array().unwrap();
    let mut covered = 0;
    for ((r, c), truth) in rows.iter().zip(cycles).zip(&masses) {
        assert_eq!(r["truth_kg"].as_f64(), Some(*truth));
        assert_eq!(r["status"], "weighed");
        let m = c["payload_kg"].as_f64().unwrap();
        assert_eq!(r["payload_kg"].as_f64(), Some(m));
        assert_eq!(r["error_kg"].as_f64(), Some(m - truth));
        let pct = r["error_pct_of_reading"].as_f64().unwrap();
        assert!((pct - 100.0 * (m - truth) / m).abs() < 1e-12, "{r}");
        let u = c["payload_u_kg"].as_f64().unwrap();
        assert_eq!(r["within_2u"].as_bool(), Some((m - truth).abs() <= 2.0 * u));
        covered += usize::from((m - truth).abs() <= 2.0 * u);
    }
    assert_eq!(t["within_2u"], covered);
}

/// A log without a truth beside it has no truth table; a file of that name that is
/// not a loading truth is named in a warning and left out (the payload still runs).
#[test]
fn the_truth_table_needs_a_loading_truth_beside_the_log() {
    let dir = tempdir();
    write_log(dir.path(), "plain-synthetic", &cycle_phases(2000.0), 0.2, 3);
    let args = [
        "payload",
        "plain-synthetic.csv",
        "--out",
        "out",
        "--format",
        "json",
    ];
    let j = json(&run_expect(dir.path(), &args, 0));
    assert!(
        j.get("synthetic_truth").is_none(),
        "{}",
        j["synthetic_truth"]
    );
    std::fs::write(dir.path().join("plain-synthetic.truth.toml"), "seed = 1\n").unwrap();
    let out = run_expect(dir.path(), &args, 0);
    assert!(json(&out).get("synthetic_truth").is_none());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("plain-synthetic.truth.toml: not a loading-log truth"),
        "{err}"
    );
}

/// Issue 17 deliver 5: `payload` over two logs gives `{"logs": [...]}`, one summary
/// per log with that log's payload (3000 kg and 1500 kg, written without noise: the
/// 6-decimal rounding is the only error, far below 1 kg), one folder per log.
#[test]
fn two_logs_give_one_summary_each_with_its_own_payload() {
    let dir = tempdir();
    write_log(dir.path(), "a-synthetic", &cycle_phases(3000.0), 0.0, 1);
    write_log(dir.path(), "b-synthetic", &cycle_phases(1500.0), 0.0, 1);
    let v = json(&run_expect(
        dir.path(),
        &[
            "payload",
            "b-synthetic.csv",
            "a-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    ));
    let logs = v["logs"].as_array().expect("{\"logs\": [...]}");
    assert_eq!(logs.len(), 2);
    for (l, (name, want)) in logs
        .iter()
        .zip([("b-synthetic.csv", 1500.0), ("a-synthetic.csv", 3000.0)])
    {
        assert_eq!(l["log"], name, "in the order given");
        let w = l["cycles"][0]["payload_kg"].as_f64().unwrap();
        assert!((w - want).abs() < 0.5, "{name}: payload {w}");
        let stem = name.trim_end_matches(".csv");
        assert!(
            dir.path()
                .join("rep")
                .join(stem)
                .join("payload.json")
                .is_file()
        );
    }
    // The text through the one formatter: payload with its uncertainty, forces in kN.
    let out = run_expect(dir.path(), &["-q", "payload", "a-synthetic.csv"], 0);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains(" ± ") && text.contains(" kN"), "{text}");
    let b = text.as_bytes();
    let exponent = b
        .windows(3)
        .any(|w| w[0].is_ascii_digit() && w[1] == b'e' && (w[2] == b'-' || w[2].is_ascii_digit()));
    assert!(!exponent, "no exponent form in the text:\n{text}");
}
