//! A new user's first steps, as they type them: `init machine` (drawing <-> machine
//! file), `init spec`, `init campaign`, `inspect --write-map`, and fit-sensors then
//! validate in a folder of logs with no other flag.

use crate::util::{root, run_expect, tempdir};
use loadercal::machine::Machine;

#[test]
fn a_machine_exported_to_a_drawing_and_imported_again_is_the_same_to_1e_9_m() {
    let dir = tempdir();
    let d = dir.path();
    let reference = root().join("calibrations/reference-16t.toml");
    let r = reference.to_str().unwrap();
    run_expect(
        d,
        &[
            "init",
            "machine",
            "--to-drawing",
            r,
            "--l1ex",
            "0.3",
            "--l2ex",
            "0.25",
            "--out",
            "pins.csv",
            "--spec-out",
            "spec.toml",
        ],
        0,
    );
    let out = run_expect(
        d,
        &[
            "init",
            "machine",
            "--from-drawing",
            "pins.csv",
            "--spec",
            "spec.toml",
            "--out",
            "machine.toml",
        ],
        0,
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("L1ex 0.3000 m, L2ex 0.2500 m"), "{stdout}");
    assert!(d.join("machine-linkage-check.png").exists());
    let a = Machine::load(&reference).unwrap();
    let b = Machine::load(&d.join("machine.toml")).unwrap();
    let pts = |m: &Machine| {
        [
            m.o,
            m.a,
            m.c,
            m.boom_b,
            m.boom_e,
            m.boom_h,
            m.boom.cog,
            m.bc_d,
            m.bc_f,
            m.bellcrank.cog,
            m.bkt_g,
            m.bkt_edge,
            m.bucket.cog,
        ]
    };
    for (p, q) in pts(&a).iter().zip(pts(&b)) {
        assert!((p - q).norm() <= 1e-9, "{p:?} vs {q:?}");
    }
    assert!((a.link_length - b.link_length).abs() <= 1e-9);
    assert_eq!(a.bucket.mass, b.bucket.mass);
    assert_eq!(a.lift, b.lift);
    assert_eq!(a.tilt, b.tilt);
    assert_eq!(
        (a.dump_stop, a.rollback_stop),
        (b.dump_stop, b.rollback_stop)
    );
    // Never overwritten without --force; an input is never an output.
    let again = run_expect(
        d,
        &[
            "init",
            "machine",
            "--from-drawing",
            "pins.csv",
            "--spec",
            "spec.toml",
            "--out",
            "machine.toml",
        ],
        2,
    );
    assert!(String::from_utf8_lossy(&again.stderr).contains("--force"));
    run_expect(
        d,
        &[
            "init",
            "machine",
            "--from-drawing",
            "pins.csv",
            "--spec",
            "spec.toml",
            "--out",
            "pins.csv",
            "--force",
        ],
        2,
    );
}

#[test]
fn the_spec_and_campaign_templates_are_written_and_used() {
    let dir = tempdir();
    let d = dir.path();
    run_expect(d, &["init", "spec", "spec.toml"], 0);
    run_expect(d, &["init", "campaign", "camp"], 0);
    let text = std::fs::read_to_string(d.join("camp/campaign.toml")).unwrap();
    assert!(text.contains("# [validate]") && text.contains("# [tolerances]"));
    run_expect(d, &["init", "campaign", "camp"], 2);
    // A bad row names the file, the line and the value.
    std::fs::write(d.join("pins.csv"), "point,x [m],z [m]\nO,0,zero\n").unwrap();
    let out = run_expect(
        d,
        &[
            "init",
            "machine",
            "--from-drawing",
            "pins.csv",
            "--spec",
            "spec.toml",
            "--out",
            "m.toml",
        ],
        2,
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("pins.csv: line 2: point O: z = \"zero\""),
        "{err}"
    );
}

#[test]
fn a_drafted_channel_map_converts_a_log_as_the_hand_written_one_does() {
    // The demo's maps were written by hand (synth); the draft from the headers
    // must tie the same columns to the same roles: the converted CSVs are equal.
    let dir = tempdir();
    let d = dir.path();
    let demo = root().join("data/demo");
    let cal = demo.join("calibration.toml");
    for log in ["tilt-cycle-synthetic.lvm", "push-synthetic.tdms"] {
        let stem = log.split('.').next().unwrap();
        std::fs::copy(demo.join(log), d.join(log)).unwrap();
        let draft = format!("{stem}.draft.toml");
        run_expect(d, &["-q", "inspect", log, "--write-map", &draft], 0);
        let text = std::fs::read_to_string(d.join(&draft)).unwrap();
        assert!(text.starts_with("# DRAFT"), "{text}");
        let hand = demo.join(format!("{stem}.map.toml"));
        for (map, out) in [(d.join(&draft), "a.csv"), (hand, "b.csv")] {
            run_expect(
                d,
                &[
                    "-q",
                    "convert",
                    log,
                    "--map",
                    map.to_str().unwrap(),
                    "--to",
                    out,
                    "--calibration",
                    cal.to_str().unwrap(),
                ],
                0,
            );
        }
        let (a, b) = (
            std::fs::read(d.join("a.csv")).unwrap(),
            std::fs::read(d.join("b.csv")).unwrap(),
        );
        assert!(a == b, "{log}: the drafted map converts differently");
        std::fs::remove_file(d.join("a.csv")).unwrap();
        std::fs::remove_file(d.join("b.csv")).unwrap();
        // Not over an existing file without --force.
        run_expect(d, &["-q", "inspect", log, "--write-map", &draft], 2);
    }
}

#[test]
fn fit_sensors_then_validate_need_no_flag_and_change_no_input() {
    // A copy of data/demo without its calibration.toml: fit-sensors writes
    // calibration.toml beside the session, and validate on a log of the same folder
    // finds it; validate's JSON names the file and its SHA-256; no input changes.
    let dir = tempdir();
    let d = dir.path();
    let demo = root().join("data/demo");
    let mut before = Vec::new();
    for e in std::fs::read_dir(&demo).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_owned();
        if p.is_file() && name != "calibration.toml" {
            std::fs::copy(&p, d.join(&name)).unwrap();
            before.push((name.clone(), std::fs::read(&p).unwrap()));
        }
    }
    let out = run_expect(d, &["fit-sensors", "sensor-calibration-synthetic.xlsx"], 0);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("next: loadercal validate lift-synthetic.xlsx"),
        "{err}"
    );
    let written = std::fs::read(d.join("calibration.toml")).unwrap();
    let cal = loadercal::calibrate::Calibration::load(&d.join("calibration.toml")).unwrap();
    assert_eq!(cal.session, "sensor-calibration-synthetic.xlsx");
    let out = run_expect(
        d,
        &["validate", "lift-synthetic.xlsx", "--format", "json"],
        0,
    );
    let j = crate::util::json(&out);
    assert_eq!(j["calibration"]["file"], "calibration.toml");
    assert_eq!(
        j["calibration"]["sha256"],
        loadercal::calibrate::file::sha256_hex(&written)
    );
    for (name, bytes) in before {
        assert!(
            std::fs::read(d.join(&name)).unwrap() == bytes,
            "{name:?} changed"
        );
    }
    // A second fit-sensors does not replace the calibration without --force.
    run_expect(d, &["fit-sensors", "sensor-calibration-synthetic.xlsx"], 2);
}
