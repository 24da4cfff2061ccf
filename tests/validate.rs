//! `loadercal validate`: steady-state windows on a built log with known holds, the
//! comparison numbers against a hand calculation, and a log with no still period.

use std::fmt::Write as _;
use std::path::Path;

use loadercal::machine::Machine;
use loadercal::model::{self, ModelKind, Options};

use crate::util::{json, root, run_expect, tempdir};

/// A tiny deterministic generator (64-bit LCG, top bits) for noise in built logs.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    /// Roughly normal (sum of 4 uniforms), standard deviation `std`.
    fn normal(&mut self, std: f64) -> f64 {
        let s: f64 = (0..4).map(|_| self.uniform()).sum::<f64>() - 2.0;
        s * std * 3f64.sqrt()
    }
}

fn quantise(v: f64, q: f64) -> f64 {
    (v / q).round() * q
}

/// One hold of the built lift test: its L1ex (m) and the first and last sample.
struct Hold {
    l1ex: f64,
    first: usize,
    last: usize,
}

/// Writes a SYNTHETIC lift test at 20 Hz with +-2 ms time-stamp jitter: L2ex held at
/// 0.37 m, L1ex a staircase 0.02, 0.12, ..., 0.72 m (4 s holds) with 0.05 m/s ramps
/// between them. Pressures are the analytical model's holding pressures (rod sides
/// at 1 bar, with the piston side raised to hold the same force), plus 6 bar of
/// "friction" on the lift piston while moving; noise 0.05 mm / 0.2 bar, quantised to
/// 0.1 mm and 0.1 bar. Returns the holds.
fn write_staircase(path: &Path) -> Vec<Hold> {
    let m = Machine::reference();
    let mut rng = Lcg(7);
    let dt = 0.05;
    let (hold_s, speed, held) = (4.0, 0.05, 0.37);
    let levels: Vec<f64> = (0..8).map(|i| 0.02 + 0.1 * f64::from(i)).collect();
    // The extension over time: hold, ramp, hold, ...
    let mut l1 = Vec::new();
    let mut moving = Vec::new();
    let mut holds = Vec::new();
    for (i, &lv) in levels.iter().enumerate() {
        let first = l1.len();
        for _ in 0..(hold_s / dt) as usize {
            l1.push(lv);
            moving.push(false);
        }
        holds.push(Hold {
            l1ex: lv,
            first,
            last: l1.len() - 1,
        });
        if let Some(&next) = levels.get(i + 1) {
            let steps = ((next - lv) / speed / dt).round() as usize;
            for k in 1..steps {
                l1.push(lv + (next - lv) * k as f64 / steps as f64);
                moving.push(true);
            }
        }
    }
    let a_lift = m.lift.piston_area();
    let ann_lift = m.lift.annulus_area();
    let a_tilt = m.tilt.piston_area();
    let ann_tilt = m.tilt.annulus_area();
    let mut s = String::from(
        "time [s],l1ex [m],l2ex [m],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar]\n",
    );
    for (k, (&x, &mv)) in l1.iter().zip(&moving).enumerate() {
        let pose = model::kinematics::forward(&m, x, held).expect("the staircase is reachable");
        let f = model::forces(
            &m,
            ModelKind::Analytical,
            Options::default(),
            &pose,
            Default::default(),
        )
        .unwrap();
        let rod = 1e5;
        let lift = f.lift_per_cylinder(&m);
        let p_lift = (lift + rod * ann_lift) / a_lift + if mv { 6e5 } else { 0.0 };
        let p_tilt = (f.tilt + rod * ann_tilt) / a_tilt;
        let t = k as f64 * dt + rng.normal(0.001).clamp(-0.002, 0.002);
        let _ = writeln!(
            s,
            "{:.4},{:.4},{:.4},{:.1},{:.1},{:.1},{:.1}",
            t,
            quantise(x + rng.normal(0.00005), 0.0001),
            quantise(held + rng.normal(0.00005), 0.0001),
            quantise(p_lift / 1e5 + rng.normal(0.2), 0.1),
            quantise(rod / 1e5 + rng.normal(0.2), 0.1),
            quantise(p_tilt / 1e5 + rng.normal(0.2), 0.1),
            quantise(rod / 1e5 + rng.normal(0.2), 0.1),
        );
    }
    std::fs::write(path, s).unwrap();
    holds
}

#[test]
fn the_windows_found_match_the_holds_of_a_built_staircase() {
    let dir = tempdir();
    let log = dir.path().join("staircase-synthetic.csv");
    let holds = write_staircase(&log);
    let out = run_expect(
        dir.path(),
        &[
            "validate",
            "staircase-synthetic.csv",
            "--no-minor-masses",
            "--format",
            "json",
        ],
        0,
    );
    let v = json(&out);
    let windows = v["windows"].as_array().unwrap();
    assert_eq!(windows.len(), holds.len(), "one window per hold\n{v:#}");
    assert_eq!(v["test"], "lift");
    assert_eq!(v["synthetic"], true, "the file name says synthetic");
    // The held extension is the 0.37 m the log was built with (noise 0.05 mm).
    assert!(
        (v["held_extension_m"].as_f64().unwrap() - 0.37).abs() < 1e-4,
        "{}",
        v["held_extension_m"]
    );
    for (w, h) in windows.iter().zip(&holds) {
        let first = w["first_sample"].as_u64().unwrap() as i64;
        let last = first + w["samples"].as_i64().unwrap() - 1;
        // Start and end within one sample period of the hold's first and last sample.
        assert!(
            (first - h.first as i64).abs() <= 1,
            "hold at {} m: first sample {first}, expected {}",
            h.l1ex,
            h.first
        );
        assert!(
            (last - h.last as i64).abs() <= 1,
            "hold at {} m: last sample {last}, expected {}",
            h.l1ex,
            h.last
        );
        let (t0, t1) = (w["start_s"].as_f64().unwrap(), w["end_s"].as_f64().unwrap());
        assert!(
            (t0 - h.first as f64 * 0.05).abs() <= 0.05 + 0.002,
            "start {t0} s"
        );
        assert!(
            (t1 - h.last as f64 * 0.05).abs() <= 0.05 + 0.002,
            "end {t1} s"
        );
        assert!((w["l1ex_m"].as_f64().unwrap() - h.l1ex).abs() < 1e-4);
        // The 0.02 m hold (bucket may rest on the ground) is listed, not counted.
        assert_eq!(w["in_statistics"], h.l1ex >= 0.05);
    }
    // The pressures came from the massless-link analytical model, and both models
    // run without the minor masses here (--no-minor-masses), so both match to the
    // noise: 0.2 bar on each side of 0.0154 / 0.0104 m^2 is about 0.2e5 * 0.0186 =
    // 370 N per sample, averaged over 80 samples -> tens of N.
    let a = &v["models"]["analytical"];
    let n = &v["models"]["numerical"];
    assert_eq!(a["windows"], 7);
    assert!(a["rms_n"].as_f64().unwrap() < 100.0, "{a}");
    assert!(n["rms_n"].as_f64().unwrap() < 100.0, "{n}");
    // Without the minor masses the two models are the same physics: their RMS
    // agree to round-off, so `closer` gives the documented answer on a tie.
    let (ra, rn) = (a["rms_n"].as_f64().unwrap(), n["rms_n"].as_f64().unwrap());
    assert!(
        (ra - rn).abs() <= 1e-9 * ra.max(rn),
        "analytical {ra} N, numerical {rn} N"
    );
    assert_eq!(v["closer"], "numerical");
}

/// Hand calculation for tests/data/validate/two_windows.csv (reference machine,
/// lift bore 0.14 m, rod 0.08 m, 2 lift cylinders; see its README):
///   A_piston  = pi 0.14^2 / 4           = 0.015393804 m^2
///   A_annulus = A_piston - pi 0.08^2 / 4 = 0.010367256 m^2
///   window 1 (t 0 .. 2.5 s, L1ex 0.30, L2ex 0.37, 32 / 2 bar):
///     measured = 32e5 A_piston - 2e5 A_annulus   = 47186.7217 N
///   window 2 (t 3.75 .. 6.25 s, L1ex 0.50, L2ex 0.37, 34 / 1.5 bar):
///     measured = 34e5 A_piston - 1.5e5 A_annulus = 50783.8452 N
///   `loadercal forces --l1ex 0.3 --l2ex 0.37`: lift per cylinder 46911.9321 N
///   `loadercal forces --l1ex 0.5 --l2ex 0.37`: lift per cylinder 50108.8525 N
///   ... `--model numerical --minor-masses`:     50740.0987 N and 54063.4867 N
///   measured - analytical: 274.7896 N (0.5823 %), 674.9927 N (1.3291 %)
///   measured - numerical: -3553.3771 N (-7.5305 %), -3279.6414 N (-6.4580 %)
///   RMS analytical sqrt((274.79^2 + 674.99^2) / 2) = 515.3273 N, max 674.9927 N
///   RMS numerical sqrt((3553.38^2 + 3279.64^2) / 2) = 3419.2497 N, max 3553.3771 N
#[test]
fn the_comparison_numbers_equal_a_hand_calculation() {
    let dir = tempdir();
    let log = root().join("tests/data/validate/two_windows.csv");
    let outdir = dir.path().join("out");
    // The hand calculation below is of the thesis's massless-link analytical model
    // (this run, --no-minor-masses) and of the model with the minor masses (the
    // default: the second run below, checked on its numerical column).
    let args = [
        "validate",
        log.to_str().unwrap(),
        "--no-minor-masses",
        "--format",
        "json",
        "--out",
        outdir.to_str().unwrap(),
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    let close = |got: &serde_json::Value, want: f64, tol: f64| {
        let g = got
            .as_f64()
            .unwrap_or_else(|| panic!("not a number: {got}"));
        assert!((g - want).abs() <= tol, "got {g}, expected {want}");
    };
    assert_eq!(v["test"], "lift");
    assert_eq!(v["test_source"], "detected");
    close(&v["held_extension_m"], 0.37, 1e-12);
    let w = v["windows"].as_array().unwrap();
    assert_eq!(w.len(), 2);
    let expect = [
        (
            0.0, 2.5, 0.30, 47186.7217, 46911.9321, 50740.0987, 274.7896, 0.5823, -3553.3771,
            -7.5305,
        ),
        (
            3.75, 6.25, 0.50, 50783.8452, 50108.8525, 54063.4867, 674.9927, 1.3291, -3279.6414,
            -6.4580,
        ),
    ];
    for (w, e) in w.iter().zip(expect) {
        close(&w["start_s"], e.0, 1e-9);
        close(&w["end_s"], e.1, 1e-9);
        assert_eq!(w["samples"], 11);
        close(&w["l1ex_m"], e.2, 1e-12);
        close(&w["l2ex_m"], 0.37, 1e-12);
        close(&w["measured_n"], e.3, 1e-3);
        close(&w["analytical_n"], e.4, 1e-3);
        close(&w["numerical_n"], e.4, 1e-3);
        close(&w["measured_minus_analytical_n"], e.6, 1e-3);
        close(&w["measured_minus_analytical_pct"], e.7, 1e-4);
        close(&w["measured_std_n"], 0.0, 1e-9);
    }
    close(&v["models"]["analytical"]["rms_n"], 515.3273, 1e-3);
    close(&v["models"]["analytical"]["max_abs_n"], 674.9927, 1e-3);
    // The text summary (the default format) gives the forces in kN, as the pages:
    // RMS 515.33 N, largest 674.99 N, mean (274.79 + 674.99) / 2 = 474.89 N.
    let text = run_expect(
        dir.path(),
        &[
            "validate",
            log.to_str().unwrap(),
            "--no-minor-masses",
            "--out",
            dir.path().join("out-text").to_str().unwrap(),
        ],
        0,
    );
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains("RMS [kN]  max |diff| [kN]  mean [kN]") && text.contains("measured [kN]"),
        "{text}"
    );
    let row: Vec<&str> = text
        .lines()
        .find(|l| l.starts_with("analytical "))
        .unwrap_or_else(|| panic!("{text}"))
        .split_whitespace()
        .collect();
    assert_eq!(row[1..5], ["2", "0.52", "0.67", "0.47"], "{text}");
    assert!(!text.contains("[N]"), "no force in N left:\n{text}");
    // The default run: both models with the link and cylinder masses.
    let d = json(&run_expect(
        dir.path(),
        &[
            "validate",
            log.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            dir.path().join("out2").to_str().unwrap(),
        ],
        0,
    ));
    for (w, e) in d["windows"].as_array().unwrap().iter().zip(expect) {
        close(&w["numerical_n"], e.5, 1e-3);
        close(&w["analytical_n"], e.5, 1e-3);
        close(&w["measured_minus_numerical_n"], e.8, 1e-3);
        close(&w["measured_minus_numerical_pct"], e.9, 1e-4);
    }
    close(&d["models"]["numerical"]["rms_n"], 3419.2497, 1e-3);
    close(&d["models"]["numerical"]["max_abs_n"], 3553.3771, 1e-3);
    for f in [
        // Names that say what they show, with the machine's state.
        "lift-forces-nominal.png",
        "lift-forces-nominal.svg",
        "lift-log-time-series.png",
        "lift-histogram-of-differences-nominal.png",
        "windows.csv",
        "curves.csv",
        "trace.csv",
        "summary.txt",
        "summary.json",
    ] {
        assert!(outdir.join(f).is_file(), "{f} written");
    }
    // The windows CSV carries the same numbers (measured - analytical of window 2).
    let csv = std::fs::read_to_string(outdir.join("windows.csv")).unwrap();
    let row2: Vec<&str> = csv.lines().nth(2).unwrap().split(',').collect();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = head
        .iter()
        .position(|h| *h == "measured - analytical [N]")
        .unwrap();
    assert!((row2[col].parse::<f64>().unwrap() - 674.9927).abs() < 1e-3);

    // --min-l1ex 0.4 leaves window 1 (L1ex 0.30) out: the statistics are window 2's.
    let args = [
        "validate",
        log.to_str().unwrap(),
        "--format",
        "json",
        "--out",
        outdir.to_str().unwrap(),
        "--min-l1ex",
        "0.4",
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    assert_eq!(v["windows"].as_array().unwrap().len(), 2, "still listed");
    assert_eq!(v["windows"][0]["in_statistics"], false);
    // The default models carry the link and cylinder masses: window 2's -3279.64 N.
    close(&v["models"]["analytical"]["rms_n"], 3279.6414, 1e-3);
    close(&v["models"]["numerical"]["max_abs_n"], 3279.6414, 1e-3);
}

#[test]
fn a_tilt_test_is_told_by_the_moving_tilt_extension_and_test_overrides_it() {
    // The two-window log with the columns swapped in role: L2ex moves, L1ex is held.
    let dir = tempdir();
    let text = std::fs::read_to_string(root().join("tests/data/validate/two_windows.csv")).unwrap();
    let mut lines = text.lines();
    let mut s = lines
        .next()
        .unwrap()
        .replace("l1ex [m],l2ex [m]", "l2ex [m],l1ex [m]");
    s.push('\n');
    for l in lines {
        s += l;
        s.push('\n');
    }
    std::fs::write(dir.path().join("tilt.csv"), s).unwrap();
    let v = json(&run_expect(
        dir.path(),
        &["validate", "tilt.csv", "--format", "json"],
        0,
    ));
    assert_eq!(v["test"], "tilt");
    assert_eq!(v["held_extension"], "L1ex");
    assert!((v["held_extension_m"].as_f64().unwrap() - 0.37).abs() < 1e-12);
    // Tilt force from the tilt pressures of window 1 (20 / 1 bar), the tilt
    // cylinder's bore and rod from the machine file (one tilt cylinder).
    let m = Machine::reference();
    let f = m.tilt.force_from_pressures(20e5, 1e5) / f64::from(m.tilt.count);
    assert!((v["windows"][0]["measured_n"].as_f64().unwrap() - f).abs() < 1e-6);
    let v = json(&run_expect(
        dir.path(),
        &["validate", "tilt.csv", "--format", "json", "--test", "lift"],
        0,
    ));
    assert_eq!(v["test"], "lift");
    assert_eq!(v["test_source"], "given");
    assert!(
        dir.path()
            .join("reports/validate/tilt/lift-forces-nominal.png")
            .is_file(),
        "default --out"
    );
}

#[test]
fn a_log_with_no_still_period_says_so() {
    // L1ex ramps at 0.02 m/s for 10 s: never below the 0.005 m/s limit.
    let dir = tempdir();
    let mut s = String::from(
        "time [s],l1ex [m],l2ex [m],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar]\n",
    );
    for k in 0..200 {
        let t = f64::from(k) * 0.05;
        let _ = writeln!(s, "{t:.2},{:.4},0.3700,40.0,2.0,20.0,1.0", 0.1 + 0.02 * t);
    }
    std::fs::write(dir.path().join("ramp.csv"), s).unwrap();
    let out = run_expect(dir.path(), &["validate", "ramp.csv"], 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("ramp.csv") && err.contains("no still period"),
        "{err}"
    );
    assert!(
        err.contains("l1ex 100 %"),
        "says which channel moved: {err}"
    );
    assert!(out.stdout.is_empty());
    assert!(!dir.path().join("reports").exists(), "nothing written");
}

/// The demo campaign's sweep plan from data/demo/truth.toml: the held extension and
/// the levels of the swept one (from, from + step, ... below to, then to).
fn demo_plan(table: &str) -> (f64, Vec<f64>) {
    let text = std::fs::read_to_string(root().join("data/demo/truth.toml")).unwrap();
    let truth: toml::Value = toml::from_str(&text).unwrap();
    let s = &truth["campaign"][table];
    let f = |k: &str| s[k].as_float().unwrap();
    let (from, to, step) = (f("from_m"), f("to_m"), f("step_m"));
    let mut levels = Vec::new();
    let mut x = from;
    while x < to - 1e-9 {
        levels.push(x);
        x += step;
    }
    levels.push(to);
    (f("held_m"), levels)
}

#[test]
fn the_demo_lift_and_tilt_logs_validate_with_no_other_argument() {
    let dir = tempdir();
    for (name, table, test) in [
        ("lift", "lift_sweep", "lift"),
        ("tilt", "tilt_sweep", "tilt"),
    ] {
        let log = root().join(format!("data/demo/{name}-synthetic.xlsx"));
        let out = run_expect(dir.path(), &["validate", log.to_str().unwrap()], 0);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            stdout.starts_with("SYNTHETIC"),
            "the summary says the data is synthetic:\n{stdout}"
        );
        let report = dir
            .path()
            .join(format!("reports/validate/{name}-synthetic"));
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(report.join("summary.json")).unwrap()).unwrap();
        assert!(
            report.join(format!("{name}-forces-nominal.png")).is_file()
                && report.join("windows.csv").is_file()
        );
        assert_eq!(v["machine_state"], "nominal");
        // One window per planned hold, at the planned extensions (within the
        // sensor-calibration error of a few mm), the held extension as planned.
        let (held, levels) = demo_plan(table);
        assert_eq!(v["test"], test);
        assert!(
            (v["held_extension_m"].as_f64().unwrap() - held).abs() < 0.005,
            "{}",
            v["held_extension_m"]
        );
        let w = v["windows"].as_array().unwrap();
        assert_eq!(
            w.len(),
            levels.len(),
            "{name}: one window per hold of {levels:?}"
        );
        let key = if test == "lift" { "l1ex_m" } else { "l2ex_m" };
        for (w, l) in w.iter().zip(&levels) {
            assert!(
                (w[key].as_f64().unwrap() - l).abs() < 0.01,
                "{name}: window at {} m, hold at {l} m",
                w[key]
            );
        }
    }
}

#[test]
fn with_the_true_machine_the_numerical_model_matches_the_demo_log() {
    // synth made the demo logs from the numerical model with minor masses on the true
    // machine (true-machine-synthetic.toml): validated against that machine, the
    // numerical model must agree to the noise (lift: 0.35 bar on 0.0154 m^2 is about
    // 540 N per sample, averaged over about 100 samples), friction excluded because
    // the windows are still. The nominal machine misses the bucket's cutting edge.
    let dir = tempdir();
    let log = root().join("data/demo/lift-synthetic.xlsx");
    let machine = root().join("data/demo/true-machine-synthetic.toml");
    let args = [
        "validate",
        log.to_str().unwrap(),
        "--machine",
        machine.to_str().unwrap(),
        "--format",
        "json",
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    let n = v["models"]["numerical"]["rms_n"].as_f64().unwrap();
    let a = v["models"]["analytical"]["rms_n"].as_f64().unwrap();
    assert!(n < 300.0, "numerical RMS {n} N with the true machine");
    // Both models carry the link and cylinder masses by default: the same physics.
    assert!((a - n).abs() < 1.0, "analytical {a} N vs numerical {n} N");
    // The thesis's massless links (--no-minor-masses) miss them by kN.
    let mut thesis = args.to_vec();
    thesis.push("--no-minor-masses");
    let v = json(&run_expect(dir.path(), &thesis, 0));
    let a = v["models"]["analytical"]["rms_n"].as_f64().unwrap();
    assert!(
        a > 2000.0,
        "the massless-link model leaves out the minor masses: RMS {a} N"
    );
    assert_eq!(v["closer"], "numerical");
}

/// Issue 17 deliver 5: several logs and a glob in one `validate`; one summary per
/// log, in the order of the logs, each the same as the log validated alone.
#[test]
fn several_logs_and_a_glob_give_one_summary_each() {
    let dir = tempdir();
    let d = dir.path();
    let src = root().join("tests/data/validate/two_windows.csv");
    for n in ["b-run.csv", "a-run.csv"] {
        std::fs::copy(&src, d.join(n)).unwrap();
    }
    let alone = json(&run_expect(
        d,
        &[
            "-q",
            "validate",
            "a-run.csv",
            "--format",
            "json",
            "--out",
            "alone",
        ],
        0,
    ));
    // The glob, quoted as a shell that does not expand it passes it on.
    let both = json(&run_expect(
        d,
        &[
            "-q",
            "validate",
            "*-run.csv",
            "--format",
            "json",
            "--out",
            "many",
        ],
        0,
    ));
    let logs = both["logs"].as_array().expect("{\"logs\": [...]}");
    let sources: Vec<&str> = logs.iter().map(|l| l["source"].as_str().unwrap()).collect();
    assert_eq!(sources, ["a-run.csv", "b-run.csv"], "sorted");
    // The same log gives the same numbers alone and among others.
    assert_eq!(logs[0]["windows"], alone["windows"]);
    assert_eq!(logs[0]["models"], alone["models"]);
    // One folder per log, by its stem.
    for stem in ["a-run", "b-run"] {
        assert!(
            d.join("many").join(stem).join("summary.json").is_file(),
            "{stem}"
        );
    }
    // A pattern that matches nothing is an error naming it.
    let out = run_expect(d, &["validate", "*.tdms"], 2);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("*.tdms: no file matches"), "{err}");
}
