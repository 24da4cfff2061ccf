//! The command line: exit codes, messages for bad input, JSON keys of pose, forces
//! and estimate (expected values from tests/data/vectors, the independent vectors).

use crate::util::{json, root, run_expect, tempdir};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn pose_json_has_every_key_and_the_vector_values() {
    let dir = tempdir();
    let out = run_expect(
        dir.path(),
        &[
            "pose", "--l1ex", "0.3", "--l2ex", "0.32", "--format", "json",
        ],
        0,
    );
    let v = json(&out);
    // Vector case l1ex=0.3, l2ex=0.32: theta_boom -7.335359176790619 deg.
    assert!((v["theta_boom_deg"].as_f64().unwrap() - -7.335359176790619).abs() < 1e-9);
    for k in [
        "l1ex_m",
        "l2ex_m",
        "theta_bkt_deg",
        "bellcrank_rel_deg",
        "bucket_rel_deg",
    ] {
        assert!(v[k].is_number(), "missing {k}");
    }
    assert_eq!(v["points"].as_object().unwrap().len(), 12);
    assert!(out.stderr.is_empty(), "stderr: {}", stderr(&out));
}

#[test]
fn inverse_pose_from_the_sensor_angles() {
    // Vector case l1ex=0.3, l2ex=0.32: theta_boom -7.335359176790619, bellcrank_rel 16.32349412311589.
    let dir = tempdir();
    let args = [
        "pose",
        "--boom-deg",
        "-7.335359176790619",
        "--bellcrank-deg",
        "16.32349412311589",
        "--format",
        "json",
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    assert!((v["l1ex_m"].as_f64().unwrap() - 0.3).abs() < 1e-9);
    assert!((v["l2ex_m"].as_f64().unwrap() - 0.32).abs() < 1e-9);
}

#[test]
fn forces_json_matches_the_vector_case_with_a_load() {
    // Vector case l1ex=0.03, l2ex=0.08, fz=-44000: lift_total_n 259436.42319742887
    // (the vectors are of the thesis's massless-link model: --no-minor-masses).
    let dir = tempdir();
    let args = [
        "forces",
        "--l1ex",
        "0.03",
        "--l2ex",
        "0.08",
        "--fz",
        "-44000",
        "--no-minor-masses",
        "--format",
        "json",
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    assert!((v["lift_total_n"].as_f64().unwrap() - 259436.42319742887).abs() < 1e-3);
    assert!((v["tilt_n"].as_f64().unwrap() - 95729.09828728272).abs() < 1e-3);
    assert!(v["lift_per_cylinder_n"].is_number());
    assert_eq!(v["reactions"].as_object().unwrap().len(), 9);
    assert!(
        v["pressures_bar"]["lift_piston"].is_number()
            && v["pressures_bar"]["tilt_piston"].is_number()
    );
}

#[test]
fn estimate_from_pressures_matches_the_pressure_case() {
    // Pressure case 1 of the vectors: fx 5095.68170625034 N, payload 5287.541060374684 kg
    // (the massless-link model of the vectors: --no-minor-masses).
    let dir = tempdir();
    let args = [
        "estimate",
        "--no-minor-masses",
        "--l1ex",
        "0.44",
        "--l2ex",
        "0.37",
        "--p-lift-piston",
        "120",
        "--p-lift-rod",
        "8",
        "--p-tilt-piston",
        "45",
        "--p-tilt-rod",
        "6",
        "--format",
        "json",
    ];
    let v = json(&run_expect(dir.path(), &args, 0));
    assert!((v["fx_n"].as_f64().unwrap() - 5095.68170625034).abs() < 1e-3);
    assert!((v["payload_kg"].as_f64().unwrap() - 5287.541060374684).abs() < 1e-6);
    assert!(v["obs"].is_number());
    assert_eq!(v["reactions"].as_object().unwrap().len(), 9);
}

#[test]
fn estimate_near_the_singular_curve_warns_but_succeeds() {
    // Vector case l1ex=0.12, l2ex=0.16 sits at bucket_rel -29.05 deg, near the singular
    // curve (-29.25 deg); its obs is -0.0034 by the vectors.
    let dir = tempdir();
    let args = [
        "estimate",
        "--l1ex",
        "0.12",
        "--l2ex",
        "0.16",
        "--lift-force",
        "87501.97",
        "--tilt-force",
        "25729.39",
    ];
    let out = run_expect(dir.path(), &args, 0);
    assert!(stderr(&out).contains("ill-conditioned"), "{}", stderr(&out));
}

#[test]
fn unreachable_pose_exits_2_with_every_condition_in_order() {
    let dir = tempdir();
    let out = run_expect(dir.path(), &["forces", "--l1ex", "0.7", "--l2ex", "0"], 2);
    assert_eq!(
        stderr(&out).trim(),
        "loadercal: pose unreachable: bucket angle relative to the boom -90.315 deg is below the dump stop -84.64 deg"
    );
    assert!(out.stdout.is_empty());
    let out = run_expect(dir.path(), &["pose", "--l1ex", "0.9", "--l2ex", "-0.01"], 2);
    let e = stderr(&out);
    let (a, b) = (
        e.find("lift extension 0.9000 m").unwrap(),
        e.find("tilt extension -0.0100 m").unwrap(),
    );
    assert!(a < b && e.contains("; "), "{e}");
}

#[test]
fn bad_machine_file_names_file_key_and_value() {
    let dir = tempdir();
    let text = std::fs::read_to_string(root().join("calibrations/reference-16t.toml")).unwrap();
    let bad = dir.path().join("bad.toml");
    std::fs::write(&bad, text.replace("stroke = 0.828", "stroke = -0.2")).unwrap();
    let out = run_expect(
        dir.path(),
        &[
            "pose",
            "--l1ex",
            "0.1",
            "--l2ex",
            "0.1",
            "--machine",
            "bad.toml",
        ],
        2,
    );
    let e = stderr(&out);
    assert!(
        e.contains("bad.toml") && e.contains("lift_cylinder.stroke") && e.contains("-0.2"),
        "{e}"
    );
    std::fs::write(&bad, text.replace("[boom]", "[boom]\nmas = 3")).unwrap();
    let e = stderr(&run_expect(
        dir.path(),
        &[
            "pose",
            "--l1ex",
            "0.1",
            "--l2ex",
            "0.1",
            "--machine",
            "bad.toml",
        ],
        2,
    ));
    assert!(
        e.contains("bad.toml") && e.contains("unknown field `mas`"),
        "{e}"
    );
    let e = stderr(&run_expect(
        dir.path(),
        &[
            "pose",
            "--l1ex",
            "0.1",
            "--l2ex",
            "0.1",
            "--machine",
            "missing.toml",
        ],
        2,
    ));
    assert!(e.contains("missing.toml"), "{e}");
}

#[test]
fn missing_arguments_are_a_usage_error() {
    let dir = tempdir();
    let out = run_expect(
        dir.path(),
        &["estimate", "--l1ex", "0.1", "--l2ex", "0.1"],
        2,
    );
    assert!(!out.stderr.is_empty());
    run_expect(dir.path(), &["forces", "--help"], 0);
}

/// Regression: `inspect -q` hid the reader's warnings although `--quiet` promises
/// that warnings still show. A NaN sample is read as a blank with a warning.
#[test]
fn inspect_quiet_still_shows_the_readers_warnings() {
    let d = crate::util::tempdir();
    std::fs::write(
        d.path().join("nan.csv"),
        "t [s],p_lift_piston [bar]\n0,1\n0.1,NaN\n0.2,3\n",
    )
    .unwrap();
    let warning =
        "nan.csv: channel \"p_lift_piston [bar]\": 1 NaN (not-a-number) value(s) read as blanks";
    for quiet in [false, true] {
        let mut args = vec!["inspect", "nan.csv"];
        if quiet {
            args.insert(0, "-q");
        }
        let out = crate::util::run_expect(d.path(), &args, 0);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains(warning), "quiet {quiet}: {stderr}");
    }
}
