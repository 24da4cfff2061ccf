//! fit-dynamics and payload --dynamics end to end through the binary on SYNTHETIC
//! campaigns (synth-dynamics): gyro/IMU channels used when a log has them (and said
//! so), and trucks grouped by an `Event` label column.

use crate::util::{json, run_expect, tempdir};

/// A SYNTHETIC dynamic campaign (seed 3, with gyro channels when `gyro`) fitted into
/// `dyn.toml` in a fresh folder; returns the folder and the fit's JSON.
fn campaign(gyro: bool) -> (tempfile::TempDir, serde_json::Value) {
    let tmp = tempdir();
    let dir = tmp.path();
    let mut args = vec!["synth-dynamics", "--seed", "3", "--out", "c"];
    if gyro {
        args.push("--gyro");
    }
    run_expect(dir, &args, 0);
    let fit = run_expect(
        dir,
        &[
            "fit-dynamics",
            "c/dynamics-calibration-synthetic.csv",
            "--out",
            "dyn.toml",
            "--format",
            "json",
        ],
        0,
    );
    let fit = json(&fit);
    (tmp, fit)
}

#[test]
fn gyro_channels_are_used_by_the_fit_and_the_weighing_and_said_so() {
    // synth-dynamics --gyro logs Boom Rate, Bellcrank Rate [deg/s] and Boom Accel
    // [deg/s^2] (biases +0.15, -0.10 deg/s, +0.2 deg/s^2): every calibration lift's
    // motion_source names the channels with their removed biases (within 0.02 deg/s
    // and 0.1 deg/s^2 of the synth's), and so does the weighing, whose 12 lifts meet
    // the limits against the truth (all within max(1 %, 20 kg), at least 8
    // within max(0.5 %, 10 kg), at least 11 within 2 u).
    let (tmp, fit) = campaign(true);
    let lifts = fit["calibration_lifts"].as_array().unwrap();
    assert_eq!(lifts.len(), 6);
    for l in lifts {
        let s = &l["motion_source"];
        assert_eq!(s["boom_rate"], "boom_rate", "{l}");
        assert_eq!(s["bellcrank_rate"], "bellcrank_rate", "{l}");
        assert_eq!(s["boom_accel"], "boom_accel", "{l}");
        assert_eq!(
            s["bellcrank_accel"], "savitzky_golay(bellcrank_rate)",
            "{l}"
        );
        let b = s["boom_rate_bias_deg_per_s"].as_f64().unwrap();
        assert!((b - 0.15).abs() < 0.02, "{l}");
        let b = s["boom_accel_bias_deg_per_s2"].as_f64().unwrap();
        assert!((b - 0.2).abs() < 0.1, "{l}");
    }
    let out = run_expect(
        tmp.path(),
        &[
            "payload",
            "c/dyn-loading-synthetic.csv",
            "--dynamics",
            "dyn.toml",
            "--out",
            "w",
            "--format",
            "json",
        ],
        0,
    );
    let w = json(&out);
    assert_eq!(w["motion_source"]["boom_rate"], "boom_rate", "{w}");
    let t = &w["synthetic_truth"];
    assert_eq!(t["lifts"], 12, "{t}");
    assert_eq!(t["within_1pct_20kg"], 12, "{t}");
    assert!(t["within_half_pct_10kg"].as_u64().unwrap() >= 8, "{t}");
    assert!(t["within_2u"].as_u64().unwrap() >= 11, "{t}");
}

#[test]
fn an_event_column_with_truck_labels_groups_the_lifts_into_trucks() {
    // The loading log of the campaign with an `Event` column added: `truck 1` on the
    // first sample, `Truck 2` between lifts 6 and 7 (at the start of lift 7 less 2 s),
    // `dump` now and then (not a truck label). With --truck-gap-s 1 the gap rule alone
    // would make 12 trucks (the lifts are > 1 s apart); the labels make 2: lifts 1-6
    // named `truck 1` and 7-12 named `Truck 2`, and the JSON says how.
    let (tmp, _) = campaign(false);
    let dir = tmp.path().join("c");
    let truth = std::fs::read_to_string(dir.join("dyn-loading-synthetic.truth.csv")).unwrap();
    let start7: f64 = truth
        .lines()
        .find(|l| l.starts_with("7,"))
        .and_then(|l| l.split(',').nth(1))
        .and_then(|v| v.parse().ok())
        .unwrap();
    let log = std::fs::read_to_string(dir.join("dyn-loading-synthetic.csv")).unwrap();
    let mut out = String::new();
    let mut named2 = false;
    for (i, line) in log.lines().enumerate() {
        let cell = if i == 0 {
            "Event".to_string()
        } else {
            let t: f64 = line.split(',').next().unwrap().parse().unwrap();
            if i == 1 {
                "truck 1".into()
            } else if !named2 && t >= start7 - 2.0 {
                named2 = true;
                "Truck 2".into()
            } else if i % 700 == 0 {
                "dump".into()
            } else {
                String::new()
            }
        };
        out.push_str(&format!("{line},{cell}\n"));
    }
    std::fs::write(dir.join("events-synthetic.csv"), out).unwrap();
    let map = std::fs::read_to_string(dir.join("dyn-loading-synthetic.map.toml")).unwrap();
    std::fs::write(
        dir.join("events-synthetic.map.toml"),
        format!("{map}event = {{ column = \"Event\" }}\n"),
    )
    .unwrap();
    let w = json(&run_expect(
        tmp.path(),
        &[
            "payload",
            "c/events-synthetic.csv",
            "--dynamics",
            "dyn.toml",
            "--truck-gap-s",
            "1",
            "--out",
            "w",
            "--format",
            "json",
        ],
        0,
    ));
    let trucks = w["trucks"].as_array().unwrap();
    assert_eq!(trucks.len(), 2, "{w}");
    let lifts: Vec<u64> = (1..=12).collect();
    let got: Vec<Vec<u64>> = trucks
        .iter()
        .map(|t| {
            t["lifts"]
                .as_array()
                .unwrap()
                .iter()
                .map(|v| v.as_u64().unwrap())
                .collect()
        })
        .collect();
    assert_eq!(got, vec![lifts[..6].to_vec(), lifts[6..].to_vec()], "{w}");
    assert_eq!(trucks[0]["label"], "truck 1");
    assert_eq!(trucks[1]["label"], "Truck 2");
    assert_eq!(w["trucks_by"], "event channel \"Event\" (truck labels)");
    // The same log without the column: the gap rule, one truck per lift.
    let w = json(&run_expect(
        tmp.path(),
        &[
            "payload",
            "c/dyn-loading-synthetic.csv",
            "--dynamics",
            "dyn.toml",
            "--truck-gap-s",
            "1",
            "--out",
            "w2",
            "--format",
            "json",
        ],
        0,
    ));
    assert_eq!(w["trucks"].as_array().unwrap().len(), 12, "{w}");
    assert_eq!(w["trucks_by"], "gap (--truck-gap-s 1 s)");
}
