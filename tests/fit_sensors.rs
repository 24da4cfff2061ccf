//! `loadercal fit-sensors` and applying its calibration (`convert --calibration`).
//!
//! Sessions are generated here: a grid of hand-measured poses, the model's angles at
//! them (the library's forward kinematics), and sensor voltages from a known cubic
//! curve angle = f(V) (inverted by bisection), with or without seeded noise.

use std::path::Path;

use loadercal::calibrate::Calibration;
use loadercal::machine::Machine;
use loadercal::math::deg;
use loadercal::model::kinematics;

use crate::util::{json, run_expect, tempdir};

/// The known curves: angle [deg] as a cubic in the output V (monotonic on 0-5 V).
const BOOM: [f64; 4] = [-95.0, 45.0, -1.2, 0.15];
const BELLCRANK: [f64; 4] = [110.0, -40.0, 0.8, -0.1];

fn cubic(c: &[f64; 4], v: f64) -> f64 {
    c[0] + v * (c[1] + v * (c[2] + v * c[3]))
}

/// The voltage at which the curve reads `angle` (bisection on 0-5 V).
fn volts(c: &[f64; 4], angle: f64) -> f64 {
    let (mut lo, mut hi) = (0.0, 5.0);
    let rising = cubic(c, hi) > cubic(c, lo);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if (cubic(c, mid) < angle) == rising {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

/// A small seeded normal generator (xorshift64* + Box-Muller), so the tests need no
/// random-number crate and give the same session every run.
struct Normal(u64);
impl Normal {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        ((self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn next(&mut self, std: f64) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        std * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

const MAP: &str = r#"schema = 1
[time]
column = "Time"
unit = "s"
[channels]
l1ex = { column = "L1ex", unit = "mm" }
l2ex = { column = "L2ex", unit = "mm" }
boom_angle = { column = "Boom Angle", unit = "V" }
bellcrank_angle = { column = "Bellcrank Angle", unit = "V" }
"#;

/// Writes `<dir>/<name>.csv` and `<dir>/<name>.map.toml`: `samples` rows per pose of
/// the (l1ex, l2ex) grid (m), voltage noise `noise_v` (std).
fn write_session(
    dir: &Path,
    name: &str,
    l1: &[f64],
    l2: &[f64],
    samples: usize,
    noise_v: f64,
) -> String {
    let m = Machine::reference();
    let mut rng = Normal(0x1234_5678_9ABC_DEF1);
    let mut s = String::from("Time [s],L1ex [mm],L2ex [mm],Boom Angle [V],Bellcrank Angle [V]\n");
    let mut row = 0;
    for &a in l1 {
        for &b in l2 {
            let p = kinematics::forward(&m, a, b).expect("the test poses are reachable");
            let vb = volts(&BOOM, deg(p.theta_boom));
            let vc = volts(&BELLCRANK, deg(p.bellcrank_rel()));
            for _ in 0..samples {
                s += &format!(
                    "{},{},{},{},{}\n",
                    row as f64 * 0.05,
                    a * 1e3,
                    b * 1e3,
                    vb + rng.next(noise_v),
                    vc + rng.next(noise_v)
                );
                row += 1;
            }
        }
    }
    std::fs::write(dir.join(format!("{name}.csv")), s).unwrap();
    std::fs::write(dir.join(format!("{name}.map.toml")), MAP).unwrap();
    format!("{name}.csv")
}

const L1: [f64; 6] = [0.05, 0.2, 0.35, 0.5, 0.65, 0.8];
const L2: [f64; 4] = [0.15, 0.3, 0.45, 0.6];

fn load(dir: &Path, file: &str) -> Calibration {
    Calibration::load(&dir.join(file)).unwrap()
}

#[test]
fn a_noise_free_cubic_is_recovered_to_round_off_and_leave_one_out_picks_degree_3() {
    let d = tempdir();
    let session = write_session(d.path(), "cal-session", &L1, &L2, 3, 0.0);
    let out = run_expect(d.path(), &["fit-sensors", &session, "--format", "json"], 0);
    let j = json(&out);
    assert_eq!(j["calibration_file"], "calibration.toml");
    let cal = load(d.path(), "calibration.toml");
    for (fit, truth) in [
        (cal.boom_angle.as_ref().unwrap(), BOOM),
        (cal.bellcrank_angle.as_ref().unwrap(), BELLCRANK),
    ] {
        // Degrees 1 and 2 cannot follow a cubic; 3 reproduces it exactly.
        assert_eq!(fit.degree, 3, "{:?}", fit.loo_rms_deg);
        assert!(
            fit.loo_rms_deg[1] > 1e3 * fit.loo_rms_deg[2],
            "{:?}",
            fit.loo_rms_deg
        );
        assert_eq!(fit.poses, 24);
        for i in 0..=10 {
            let v = fit.valid_min + (fit.valid_max - fit.valid_min) * i as f64 / 10.0;
            assert!(
                (fit.angle_deg(v) - cubic(&truth, v)).abs() < 1e-7,
                "at {v} V"
            );
        }
        assert!(fit.points.iter().all(|p| !p.stands_out));
    }
    // The report page and its data are written.
    let rep = d.path().join("reports/fit-sensors/cal-session");
    for f in [
        "fit-sensors.png",
        "fit-sensors.svg",
        "points.csv",
        "curve.csv",
    ] {
        assert!(rep.join(f).is_file(), "{f}");
    }
}

#[test]
fn a_noisy_cubic_is_recovered_within_its_noise() {
    let d = tempdir();
    // 1 mV of noise on 5 samples per pose: the boom curve's slope of ~45 deg/V makes
    // that about 0.045 / sqrt(5) = 0.02 deg per pose.
    let noise_v = 0.001;
    let session = write_session(d.path(), "noisy", &L1, &L2, 5, noise_v);
    run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--degree",
            "3",
            "--tape-error-mm",
            "1.5",
            "-q",
        ],
        0,
    );
    let cal = load(d.path(), "calibration.toml");
    assert_eq!(cal.tape_error_mm, 1.5);
    for (fit, truth) in [
        (cal.boom_angle.as_ref().unwrap(), BOOM),
        (cal.bellcrank_angle.as_ref().unwrap(), BELLCRANK),
    ] {
        // The fitted curve lies within 4 standard errors (from its own covariance) of the truth.
        for i in 0..=20 {
            let v = fit.valid_min + (fit.valid_max - fit.valid_min) * i as f64 / 20.0;
            let err = fit.angle_deg(v) - cubic(&truth, v);
            assert!(
                err.abs() < 4.0 * fit.angle_std_deg(v),
                "at {v} V: error {err} deg, std {}",
                fit.angle_std_deg(v)
            );
        }
        // The residual scatter matches the noise put in: per pose, slope * noise / sqrt(5).
        // With 20 degrees of freedom the ratio lies in [0.6, 1.6] but for 1 in 1000 seeds.
        let expected: f64 = (fit
            .points
            .iter()
            .map(|p| {
                let slope =
                    (cubic(&truth, p.output + 1e-6) - cubic(&truth, p.output - 1e-6)) / 2e-6;
                (slope * noise_v).powi(2) / p.samples as f64
            })
            .sum::<f64>()
            / fit.points.len() as f64)
            .sqrt();
        let ratio = fit.residual_std_deg / expected;
        assert!(
            (0.6..1.6).contains(&ratio),
            "residual std {} deg vs expected {expected} deg",
            fit.residual_std_deg
        );
        // The spread of each pose is the noise (8 samples pooled over 24 poses).
        assert!(
            (fit.output_noise / noise_v - 1.0).abs() < 0.15,
            "noise {}",
            fit.output_noise
        );
        // Tape error: 1.5 mm times the model's sensitivity, never zero here.
        assert!(
            fit.tape_angle_rms_deg > 0.0 && fit.points.iter().all(|p| p.tape_angle_std_deg > 0.0)
        );
    }
}

#[test]
fn degenerate_sessions_are_errors_that_say_why() {
    let d = tempdir();
    let one = write_session(d.path(), "one-pose", &[0.3], &[0.3], 10, 0.001);
    let out = run_expect(d.path(), &["fit-sensors", &one], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("every sample is one pose"), "{e}");

    let few = write_session(d.path(), "few", &[0.1, 0.3], &[0.2, 0.4], 2, 0.0);
    let out = run_expect(d.path(), &["fit-sensors", &few, "--degree", "3"], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("degree 3 needs at least 5 poses") && e.contains("has 4"),
        "{e}"
    );

    // The boom angle depends on L1ex only: one L1ex gives no boom fit.
    let same_l1 = write_session(d.path(), "same-l1", &[0.3], &[0.1, 0.2, 0.3, 0.4], 2, 0.0);
    let out = run_expect(d.path(), &["fit-sensors", &same_l1], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("boom_angle") && e.contains("depends on L1ex only"),
        "{e}"
    );

    // A disconnected sensor: the same output at every pose.
    let csv = std::fs::read_to_string(d.path().join("few.csv")).unwrap();
    let flat: String = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 0 {
                return format!("{l}\n");
            }
            let mut f: Vec<&str> = l.split(',').collect();
            f[3] = "0.012";
            format!("{}\n", f.join(","))
        })
        .collect();
    std::fs::write(d.path().join("flat.csv"), flat).unwrap();
    std::fs::write(d.path().join("flat.map.toml"), MAP).unwrap();
    let out = run_expect(d.path(), &["fit-sensors", "flat.csv"], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("boom_angle") && e.contains("stays at 0.012000 V"),
        "{e}"
    );
    assert!(
        !d.path().join("calibrations").exists(),
        "nothing is written on an error"
    );
}

#[test]
fn the_file_round_trips_and_is_never_overwritten_without_force() {
    let d = tempdir();
    let session = write_session(d.path(), "s", &L1, &L2, 2, 0.0005);
    run_expect(
        d.path(),
        &["fit-sensors", &session, "--out", "cal.toml", "-q"],
        0,
    );
    let path = d.path().join("cal.toml");
    let text = std::fs::read_to_string(&path).unwrap();
    let cal = Calibration::from_toml(&text, "cal.toml").unwrap();
    assert_eq!(cal.to_toml(), text, "parse then write gives the same bytes");

    let out = run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--out",
            "cal.toml",
            "--tape-error-mm",
            "5",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
    assert_eq!(
        std::fs::read_to_string(&path).unwrap(),
        text,
        "unchanged without --force"
    );
    run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--out",
            "cal.toml",
            "--tape-error-mm",
            "5",
            "--force",
            "-q",
        ],
        0,
    );
    assert_eq!(load(d.path(), "cal.toml").tape_error_mm, 5.0);
    // Same inputs, same bytes.
    run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--out",
            "cal.toml",
            "--force",
            "-q",
        ],
        0,
    );
    assert_eq!(std::fs::read_to_string(&path).unwrap(), text);
}

#[test]
fn the_machine_hash_ignores_masses_and_a_geometry_change_warns_on_apply() {
    let d = tempdir();
    let session = write_session(d.path(), "s", &L1, &L2, 2, 0.0);
    let reference = Machine::reference().to_toml();
    let mut raw: toml::Table = toml::from_str(&reference).unwrap();
    raw["bucket"]["mass"] = toml::Value::Float(1180.0);
    raw["boom"]["cog"] = toml::Value::Array(vec![1.5.into(), 0.1.into()]);
    std::fs::write(
        d.path().join("lighter.toml"),
        toml::to_string(&raw).unwrap(),
    )
    .unwrap();
    raw["boom"]["H"] = toml::Value::Array(vec![3.07.into(), 0.0.into()]);
    std::fs::write(d.path().join("moved.toml"), toml::to_string(&raw).unwrap()).unwrap();

    run_expect(
        d.path(),
        &["fit-sensors", &session, "--out", "a.toml", "-q"],
        0,
    );
    run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--out",
            "b.toml",
            "--machine",
            "lighter.toml",
            "-q",
        ],
        0,
    );
    let (a, b) = (load(d.path(), "a.toml"), load(d.path(), "b.toml"));
    assert_eq!(
        a.machine.geometry_sha256, b.machine.geometry_sha256,
        "masses and CoGs do not enter the hash"
    );

    let out = run_expect(
        d.path(),
        &[
            "convert",
            &session,
            "--calibration",
            "a.toml",
            "--machine",
            "moved.toml",
            "--to",
            "out.csv",
        ],
        0,
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("warning") && e.contains("was fitted for the machine"),
        "{e}"
    );
    let out = run_expect(
        d.path(),
        &[
            "convert",
            &session,
            "--calibration",
            "a.toml",
            "--machine",
            "lighter.toml",
            "--to",
            "out-lighter.csv",
        ],
        0,
    );
    assert!(!String::from_utf8_lossy(&out.stderr).contains("was fitted for"));
}

/// Column `name` of a CSV text as numbers (NaN for blanks).
fn column(csv: &str, name: &str) -> Vec<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = header
        .iter()
        .position(|h| *h == name)
        .unwrap_or_else(|| panic!("no column {name} in {header:?}"));
    lines
        .map(|l| l.split(',').nth(k).unwrap().parse().unwrap_or(f64::NAN))
        .collect()
}

#[test]
fn convert_applies_the_calibration_beside_the_log_and_blanks_outputs_out_of_range() {
    let d = tempdir();
    let session = write_session(d.path(), "s", &L1, &L2, 2, 0.0);
    run_expect(
        d.path(),
        &["fit-sensors", &session, "--out", "calibration.toml", "-q"],
        0,
    );
    // A log of raw voltages without extensions: two rows inside the range, one far below it.
    let m = Machine::reference();
    let p = kinematics::forward(&m, 0.42, 0.33).unwrap();
    let (vb, vc) = (
        volts(&BOOM, deg(p.theta_boom)),
        volts(&BELLCRANK, deg(p.bellcrank_rel())),
    );
    std::fs::write(
        d.path().join("run.csv"),
        format!("Time [s],Boom Angle [V],Bellcrank Angle [V]\n0,{vb},{vc}\n0.05,{vb},{vc}\n0.1,0.2,{vc}\n"),
    )
    .unwrap();
    std::fs::write(
        d.path().join("run.map.toml"),
        "schema = 1\n[time]\ncolumn = \"Time\"\nunit = \"s\"\n[channels]\nboom_angle = { column = \"Boom Angle\", unit = \"V\" }\nbellcrank_angle = { column = \"Bellcrank Angle\", unit = \"V\" }\n",
    )
    .unwrap();
    let out = run_expect(d.path(), &["convert", "run.csv", "--to", "run-cal.csv"], 0);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("found beside the log"), "{e}");
    assert!(
        e.contains("1 of 3 boom_angle samples outside the calibrated range")
            && e.contains("sample 3"),
        "{e}"
    );
    let csv = std::fs::read_to_string(d.path().join("run-cal.csv")).unwrap();
    // The pose (0.42, 0.33) comes back through the fit (exact for a cubic) and inverse kinematics.
    let l1 = column(&csv, "l1ex [m]");
    let l2 = column(&csv, "l2ex [m]");
    assert!(
        (l1[0] - 0.42).abs() < 1e-8 && (l2[1] - 0.33).abs() < 1e-8,
        "{csv}"
    );
    assert!((column(&csv, "boom_angle [deg]")[0] - deg(p.theta_boom)).abs() < 1e-7);
    assert!(
        l1[2].is_nan() && column(&csv, "boom_angle [deg]")[2].is_nan(),
        "{csv}"
    );
    // With --allow-extrapolation the row is kept.
    run_expect(
        d.path(),
        &[
            "convert",
            "run.csv",
            "--to",
            "run-x.csv",
            "--allow-extrapolation",
            "-q",
        ],
        0,
    );
    let csv = std::fs::read_to_string(d.path().join("run-x.csv")).unwrap();
    assert!(column(&csv, "boom_angle [deg]")[2].is_finite());
}

#[test]
fn a_mismeasured_pose_stands_out_by_its_studentized_residual() {
    let d = tempdir();
    let session = write_session(d.path(), "s", &L1, &L2, 4, 0.0005);
    // Shift every bellcrank output of the 10th pose (rows 37-40) by 40 mV: about
    // 1.6 deg, far beyond the 0.01 deg scatter of the others.
    let csv = std::fs::read_to_string(d.path().join(&session)).unwrap();
    let edited: String = csv
        .lines()
        .enumerate()
        .map(|(i, l)| {
            let mut f: Vec<String> = l.split(',').map(str::to_string).collect();
            if (37..=40).contains(&i) {
                f[4] = (f[4].parse::<f64>().unwrap() + 0.04).to_string();
            }
            format!("{}\n", f.join(","))
        })
        .collect();
    std::fs::write(d.path().join(&session), edited).unwrap();
    let out = run_expect(d.path(), &["fit-sensors", &session, "--degree", "3"], 0);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("bellcrank_angle: the pose at sample 37") && e.contains("stands out"),
        "{e}"
    );
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("pose 10 (sample 37"), "{text}");
    let cal = load(d.path(), "calibration.toml");
    let flagged: Vec<usize> = cal
        .bellcrank_angle
        .as_ref()
        .unwrap()
        .points
        .iter()
        .enumerate()
        .filter(|(_, p)| p.stands_out)
        .map(|(i, _)| i)
        .collect();
    assert_eq!(flagged, vec![9]);
    assert!(
        cal.boom_angle
            .as_ref()
            .unwrap()
            .points
            .iter()
            .all(|p| !p.stands_out)
    );
}

#[test]
fn a_pressure_spec_with_a_zero_reading_maps_logged_currents() {
    let d = tempdir();
    let session = write_session(d.path(), "s", &L1, &L2, 2, 0.0);
    std::fs::write(
        d.path().join("spec.toml"),
        "schema = 1\n[default]\noutput = [4.0, 20.0]\noutput_unit = \"mA\"\npressure = [0.0, 400.0]\npressure_unit = \"bar\"\nmargin = 0.0\n[sensors.p_lift_piston]\nzero_reading = 4.2\n",
    )
    .unwrap();
    run_expect(
        d.path(),
        &[
            "fit-sensors",
            &session,
            "--pressure-spec",
            "spec.toml",
            "--out",
            "cal.toml",
            "-q",
        ],
        0,
    );
    let cal = load(d.path(), "cal.toml");
    let m = &cal.pressure["p_lift_piston"];
    // 400 bar over 16 mA = 25 bar/mA; the zero reading 4.2 mA is 0 bar, so the offset
    // is -105 bar instead of the spec's -100 bar.
    assert!((m.gain_bar_per_unit - 25.0).abs() < 1e-12 && (m.offset_bar + 105.0).abs() < 1e-9);
    assert!((cal.pressure["p_tilt_rod"].offset_bar + 100.0).abs() < 1e-9);
    // A log with the lift piston in mA and extensions in mm: 12.2 mA is 200 bar; 3 mA
    // lies below the 4-20 mA range (margin 0) and is left blank.
    std::fs::write(
        d.path().join("p.csv"),
        "Time [s],L1ex [mm],L2ex [mm],Lift Piston [mA]\n0,400,300,12.2\n0.05,400,300,3\n",
    )
    .unwrap();
    std::fs::write(
        d.path().join("p.map.toml"),
        "schema = 1\n[time]\ncolumn = \"Time\"\nunit = \"s\"\n[channels]\nl1ex = { column = \"L1ex\", unit = \"mm\" }\nl2ex = { column = \"L2ex\", unit = \"mm\" }\np_lift_piston = { column = \"Lift Piston\", unit = \"mA\" }\n",
    )
    .unwrap();
    let out = run_expect(
        d.path(),
        &[
            "convert",
            "p.csv",
            "--calibration",
            "cal.toml",
            "--to",
            "p-out.csv",
        ],
        0,
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("1 of 2 p_lift_piston samples outside"), "{e}");
    let csv = std::fs::read_to_string(d.path().join("p-out.csv")).unwrap();
    let p = column(&csv, "p_lift_piston [bar]");
    assert!((p[0] - 200.0).abs() < 1e-9 && p[1].is_nan(), "{csv}");
    // Extensions taken from the log; angles by forward kinematics.
    let m = Machine::reference();
    let pose = kinematics::forward(&m, 0.4, 0.3).unwrap();
    assert!((column(&csv, "boom_angle [deg]")[0] - deg(pose.theta_boom)).abs() < 1e-9);
    assert_eq!(column(&csv, "l1ex [m]")[1], 0.4);
}
