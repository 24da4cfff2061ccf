//! `loadercal fit-masses`: a known perturbation (the default synth truth: the bucket
//! without its 120 kg cutting edge, CoG moved accordingly) is recovered from the
//! synthetic lift and tilt sweeps; a single-pose log is refused with the reason;
//! the nominal machine is never overwritten.

use std::path::Path;

use crate::util::{json, root, run_expect, tempdir};

fn campaign(dir: &Path) {
    run_expect(dir, &["synth", "--out", "camp", "--quiet"], 0);
    run_expect(
        dir,
        &[
            "fit-sensors",
            "camp/sensor-calibration-synthetic.xlsx",
            "--out",
            "camp/calibration.toml",
            "--quiet",
        ],
        0,
    );
}

#[test]
fn the_bucket_without_its_cutting_edge_is_recovered() {
    let tmp = tempdir();
    let dir = tmp.path();
    campaign(dir);
    let out = run_expect(
        dir,
        &[
            "fit-masses",
            "camp/lift-synthetic.xlsx",
            "camp/tilt-synthetic.xlsx",
            "--out",
            "corrected.toml",
            "--report-dir",
            "fm",
            "--format",
            "json",
            "--quiet",
        ],
        0,
    );
    let v = json(&out);
    // The truth synth used (its own output, not a number of this test).
    let truth =
        loadercal::machine::Machine::load(&dir.join("camp/true-machine-synthetic.toml")).unwrap();
    let p = |name: &str| {
        v["params"]
            .as_array()
            .unwrap()
            .iter()
            .find(|p| p["name"] == name)
            .unwrap()
            .clone()
    };
    let mass = p("bucket.mass");
    let (fitted, se) = (
        mass["fitted"].as_f64().unwrap(),
        mass["std_error"].as_f64().unwrap(),
    );
    // Within what the noise allows: 5 standard errors (the calibration's own error adds bias),
    // and within 1 % of the true 1180 kg.
    assert!(
        (fitted - truth.bucket.mass).abs() < (5.0 * se).max(0.01 * truth.bucket.mass),
        "mass {fitted} +- {se} vs {}",
        truth.bucket.mass
    );
    let cx = p("bucket.first_moment_x")["fitted"].as_f64().unwrap() / fitted;
    let cz = p("bucket.first_moment_z")["fitted"].as_f64().unwrap() / fitted;
    assert!(
        (cx - truth.bucket.cog.x).abs() < 0.01,
        "cog x {cx} vs {}",
        truth.bucket.cog.x
    );
    assert!(
        (cz - truth.bucket.cog.y).abs() < 0.01,
        "cog z {cz} vs {}",
        truth.bucket.cog.y
    );
    // The fit explains the data: residuals fall by an order of magnitude.
    let before = v["before"]["lift_rms_n"].as_f64().unwrap();
    let after = v["after"]["lift_rms_n"].as_f64().unwrap();
    assert!(after < before / 10.0, "lift RMS {before} -> {after}");
    // The corrected machine loads, with the fitted mass written in.
    let corrected = loadercal::machine::Machine::load(&dir.join("corrected.toml")).unwrap();
    assert!((corrected.bucket.mass - fitted).abs() < 1e-9);
    for f in [
        "residuals.png",
        "residuals.svg",
        "params.csv",
        "windows.csv",
        "summary.json",
    ] {
        assert!(dir.join("fm").join(f).is_file(), "missing {f}");
    }
    // The thesis's massless-link model (--no-minor-masses) cannot represent the
    // truth's link (82 kg) and cylinder masses: the bucket absorbs them (its fitted mass
    // more than 10 % off the truth: 1355 against 1180 kg on the demo) and the lift
    // residual stays above twice the one with them (473 against 120 N on the demo).
    let thesis = json(&run_expect(
        dir,
        &[
            "fit-masses",
            "camp/lift-synthetic.xlsx",
            "camp/tilt-synthetic.xlsx",
            "--out",
            "massless.toml",
            "--no-minor-masses",
            "--format",
            "json",
            "--quiet",
        ],
        0,
    ));
    assert_eq!(thesis["minor_masses"], false);
    assert_eq!(v["minor_masses"], true);
    let m0 = thesis["params"][0]["fitted"].as_f64().unwrap();
    assert_eq!(thesis["params"][0]["name"], "bucket.mass");
    assert!(
        (m0 - truth.bucket.mass).abs() > 0.1 * truth.bucket.mass,
        "{m0}"
    );
    let after0 = thesis["after"]["lift_rms_n"].as_f64().unwrap();
    assert!(after0 > 2.0 * after, "lift RMS {after0} vs {after}");
    let out = run_expect(
        dir,
        &[
            "fit-masses",
            "camp/lift-synthetic.xlsx",
            "--out",
            "x.toml",
            "--params",
            "bucket,minor",
            "--no-minor-masses",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--params minor with --no-minor-masses"));
    // A second run refuses to overwrite the corrected machine without --force.
    let out = run_expect(
        dir,
        &[
            "fit-masses",
            "camp/lift-synthetic.xlsx",
            "--out",
            "corrected.toml",
            "--report-dir",
            "fm",
            "--quiet",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("--force"));
}

#[test]
fn a_log_with_a_single_pose_is_refused_with_the_reason() {
    // Two still periods at the same pose: a hand-made CSV in engineering units
    // (L1ex, L2ex in m, pressures in bar), 20 Hz.
    let tmp = tempdir();
    let dir = tmp.path();
    let mut csv = String::from(
        "time [s],l1ex [m],l2ex [m],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar]\n",
    );
    for i in 0..200 {
        let t = i as f64 * 0.05;
        csv += &format!("{t},0.4,0.3,60,5,30,5\n");
    }
    std::fs::write(dir.join("one-pose.csv"), csv).unwrap();
    let out = run_expect(
        dir,
        &["fit-masses", "one-pose.csv", "--out", "c.toml", "--quiet"],
        2,
    );
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(e.contains("one pose") && e.contains("many poses"), "{e}");
    assert!(!dir.join("c.toml").exists());
}

#[test]
fn the_nominal_machine_file_is_never_the_output() {
    let tmp = tempdir();
    let dir = tmp.path();
    std::fs::copy(
        root().join("calibrations/reference-16t.toml"),
        dir.join("m.toml"),
    )
    .unwrap();
    std::fs::write(dir.join("x.csv"), "time [s],l1ex [m]\n0,0.1\n").unwrap();
    let out = run_expect(
        dir,
        &[
            "fit-masses",
            "x.csv",
            "--machine",
            "m.toml",
            "--out",
            "m.toml",
            "--force",
        ],
        2,
    );
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("m.toml: refusing to write onto an input")
    );
}
