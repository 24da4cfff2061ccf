//! `loadercal scale-test`: the hand-worked four-point table (tests/data/scale, worked
//! out in its README and below), a table without an empty row, self-checks, and a
//! table whose model estimates come from logs built with the model.

use crate::payload::{cycle_phases, write_log};
use crate::util::{json, root, run_expect, tempdir};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// tests/data/scale/four-point.csv, by hand:
/// 1 lb = 0.4536 kg x 9.81 m/s^2 / 1000 = 0.004449816 kN.
/// Tare: the row named "empty", 35000 lb. Scale payloads: 3300, 6600, 9900 lb
///   = 14.6843928, 29.3687856, 44.0531784 kN (full scale = 44.0531784 kN).
/// soa (lb): 20, 3250, 6700, 9800 = 0.08899632, 14.461902, 29.8137672, 43.6081968 kN.
///   error of reading: -50/3300 = -1.515151..%, +100/6600 = +1.515151..%, -100/9900 = -1.010101..%;
///   of full scale: 20/9900 = 0.202020..%, -50/9900 = -0.505050..%, 100/9900 = 1.010101..%, -1.010101..%.
/// model (kN): 0.10, 14.50, 29.10, 44.20:
///   error of reading (14.50 - 14.6843928) / 14.6843928 = -1.255706..%,
///   (29.10 - 29.3687856) / 29.3687856 = -0.915208..%, (44.20 - 44.0531784) / 44.0531784 = +0.333283..%.
/// Scale accuracy 60 lb per reading: payload u = 60 sqrt(2) lb = 84.852814 lb = 0.377579 kN.
#[test]
fn the_hand_worked_four_point_table_is_reproduced() {
    let dir = tempdir();
    let table = root().join("tests/data/scale/four-point.csv");
    let out = run_expect(
        dir.path(),
        &[
            "scale-test",
            table.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    let rows = v["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 4);
    let lb = 0.4536 * 9.81 / 1000.0;
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let tests = ["empty", "medium-low", "medium-high", "full"];
    let payload_lb = [0.0, 3300.0, 6600.0, 9900.0];
    let soa_lb = [20.0, 3250.0, 6700.0, 9800.0];
    let model_kn = [0.10, 14.50, 29.10, 44.20];
    let hand_payload_kn = [0.0, 14.6843928, 29.3687856, 44.0531784];
    let hand_soa_pct = [
        None,
        Some(-1.515_151_515_151_5),
        Some(1.515_151_515_151_5),
        Some(-1.010_101_010_101_0),
    ];
    let hand_soa_full = [
        0.202_020_202_020_2,
        -0.505_050_505_050_5,
        1.010_101_010_101_0,
        -1.010_101_010_101_0,
    ];
    let hand_model_pct = [
        None,
        Some(-1.255_706_0),
        Some(-0.915_208_4),
        Some(0.333_282_6),
    ];
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["test"], tests[i]);
        assert!(close(f(&r["scale_payload_kn"]), hand_payload_kn[i]), "{r}");
        assert!(close(f(&r["scale_payload_kn"]), payload_lb[i] * lb));
        assert!(close(f(&r["soa_kn"]), soa_lb[i] * lb), "{r}");
        assert!(close(f(&r["model_kn"]), model_kn[i]), "{r}");
        match hand_soa_pct[i] {
            None => assert!(
                r["soa_error_pct"].is_null() && r["model_error_pct"].is_null(),
                "{r}"
            ),
            Some(p) => assert!((f(&r["soa_error_pct"]) - p).abs() < 1e-9, "{r}"),
        }
        if let Some(p) = hand_model_pct[i] {
            assert!((f(&r["model_error_pct"]) - p).abs() < 1e-6, "{r}");
        }
        assert!(
            (f(&r["soa_error_pct_full"]) - hand_soa_full[i]).abs() < 1e-9,
            "{r}"
        );
        // model full-scale error: (model - payload) / 44.0531784.
        let want = 100.0 * (model_kn[i] - hand_payload_kn[i]) / 44.0531784;
        assert!((f(&r["model_error_pct_full"]) - want).abs() < 1e-9, "{r}");
        assert!(r["flags"].as_array().unwrap().is_empty(), "{r}");
        let u = if i == 0 { 0.0 } else { 0.377_579_0 };
        assert!((f(&r["scale_payload_u_kn"]) - u).abs() < 1e-6, "{r}");
    }
    let s = &v["summary"];
    assert_eq!(s["tare_test"], "empty");
    assert_eq!(s["tare_rule"], "named empty");
    assert!(close(f(&s["full_scale_payload_kn"]), 44.0531784));
    assert!(close(f(&s["conventions"]["kg_per_lb"]), 0.4536));
    // soa over the loaded rows: max |error| of reading 1.5151..%.
    let soa = &s["estimators"][0];
    assert_eq!(soa["estimator"], "soa");
    assert!((f(&soa["max_abs_error_pct"]) - 1.515_151_515_151_5).abs() < 1e-9);
    for ext in ["txt", "md", "csv", "json", "png", "svg"] {
        assert!(
            dir.path().join(format!("rep/scale-test.{ext}")).is_file(),
            "scale-test.{ext} missing"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("rep/scale-test.csv")).unwrap();
    assert!(
        csv.starts_with(
            "test,level,scale reading,scale unit,scale reading [kN],scale payload [kN]"
        ),
        "{csv}"
    );
}

#[test]
fn the_conventions_are_flags() {
    // With the exact pound and standard gravity, 3300 lb = 3300 x 0.45359237 x 9.80665 / 1000 kN.
    let dir = tempdir();
    let table = root().join("tests/data/scale/four-point.csv");
    let out = run_expect(
        dir.path(),
        &[
            "scale-test",
            table.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            "rep",
            "--kg-per-lb",
            "0.45359237",
            "--g",
            "9.80665",
        ],
        0,
    );
    let v = json(&out);
    let want = 3300.0 * 0.45359237 * 9.80665 / 1000.0;
    assert!((f(&v["rows"][1]["scale_payload_kn"]) - want).abs() < 1e-9);
}

#[test]
fn a_table_without_an_empty_row_is_refused_with_the_reason() {
    let dir = tempdir();
    let table = root().join("tests/data/scale/no-empty.csv");
    let out = run_expect(
        dir.path(),
        &["scale-test", table.to_str().unwrap(), "--out", "rep"],
        2,
    );
    let e = stderr(&out);
    assert!(e.contains("no empty row"), "{e}");
    assert!(
        e.contains("medium-low") && e.contains("carries a load"),
        "{e}"
    );
    assert!(e.contains("no-empty.csv"), "{e}");
    assert!(!dir.path().join("rep").exists(), "nothing is written");
}

#[test]
fn raw_and_converted_values_that_disagree_are_flagged() {
    // Row "full": 9900 lb of payload... the kN column says 199.00 but 44900 lb is
    // 44900 x 0.004449816 = 199.7967 kN; row "medium-low" agrees (38300 lb = 170.428 kN).
    let dir = tempdir();
    std::fs::write(
        dir.path().join("t.csv"),
        "test,scale [lb],scale [kN],soa [lb]\nempty,35000,155.744,0\nmedium-low,38300,170.428,3300\nfull,44900,199.00,9900\n",
    )
    .unwrap();
    let out = run_expect(
        dir.path(),
        &["scale-test", "t.csv", "--format", "json", "--out", "rep"],
        0,
    );
    let v = json(&out);
    assert!(
        v["rows"][0]["flags"].as_array().unwrap().is_empty(),
        "{}",
        v["rows"][0]
    );
    assert!(
        v["rows"][1]["flags"].as_array().unwrap().is_empty(),
        "{}",
        v["rows"][1]
    );
    let flags = v["rows"][2]["flags"].as_array().unwrap();
    assert_eq!(flags.len(), 1, "{flags:?}");
    let msg = flags[0].as_str().unwrap();
    assert!(
        msg.contains("199.00") && msg.contains("it would be 199.80 kN"),
        "{msg}"
    );
    assert!(stderr(&out).contains("warning"), "{}", stderr(&out));
}

#[test]
fn a_repeated_level_gives_bias_and_repeatability() {
    // "full #1" and "full #2": soa errors +100 lb and -100 lb of 9900 lb payload:
    // bias 0, repeatability std = sqrt((100^2 + 100^2) / 1) lb = 141.42 lb = 0.629302 kN.
    let dir = tempdir();
    std::fs::write(
        dir.path().join("t.csv"),
        "test,scale [lb],soa [lb]\nempty,35000,0\nfull #1,44900,10000\nfull #2,44900,9800\n",
    )
    .unwrap();
    let out = run_expect(
        dir.path(),
        &["scale-test", "t.csv", "--format", "json", "--out", "rep"],
        0,
    );
    let v = json(&out);
    let levels = v["summary"]["levels"].as_array().unwrap();
    assert_eq!(levels.len(), 1, "{levels:?}");
    let l = &levels[0];
    assert_eq!(l["level"], "full");
    assert_eq!(l["n"], 2);
    let lb = 0.4536 * 9.81 / 1000.0;
    assert!(f(&l["bias_kn"]).abs() < 1e-9);
    assert!(
        (f(&l["repeatability_std_kn"]) - 200f64.sqrt() * 10.0 * lb).abs() < 1e-9,
        "{l}"
    );
    assert!((f(&l["range_kn"]) - 200.0 * lb).abs() < 1e-9);
}

#[test]
fn model_estimates_come_from_the_logs() {
    // Two logs built with the model: the empty bucket and 2000 kg. The model column is
    // the payload from each log's carry window, as a weight: 2000 kg x 9.81 m/s^2.
    let dir = tempdir();
    write_log(dir.path(), "empty-synthetic", &cycle_phases(0.0), 0.5, 11);
    write_log(dir.path(), "load-synthetic", &cycle_phases(2000.0), 0.5, 12);
    // Machine 16000 kg; 2000 kg of payload = 4409.2 lb at 0.4536 kg/lb.
    let machine_lb = 16000.0 / 0.4536;
    let load_lb = 2000.0 / 0.4536;
    std::fs::write(
        dir.path().join("scale-synthetic.csv"),
        format!(
            "test,scale [lb],log,scale_accuracy [lb]\nempty,{:.0},empty-synthetic.csv,60\nloaded,{:.0},load-synthetic.csv,60\n",
            machine_lb,
            machine_lb + load_lb
        ),
    )
    .unwrap();
    let out = run_expect(
        dir.path(),
        &[
            "scale-test",
            "scale-synthetic.csv",
            "--format",
            "json",
            "--out",
            "rep",
        ],
        0,
    );
    let v = json(&out);
    assert_eq!(v["synthetic"], true);
    assert_eq!(v["log_model"]["model"], "analytical");
    let r = &v["rows"][1];
    let (est, u) = (f(&r["model_kn"]), f(&r["model_u_kn"]));
    let want = 2000.0 * 9.81 / 1000.0;
    assert_eq!(r["model_from"], "log");
    assert!(
        u > 0.0 && (est - want).abs() <= 4.0 * u,
        "{est} +- {u} kN, expected {want}"
    );
    assert!(f(&v["rows"][0]["model_kn"]).abs() <= 4.0 * f(&v["rows"][0]["model_u_kn"]));
}

#[test]
fn a_spreadsheet_table_reads_like_the_csv() {
    // tests/data/scale/four-point.csv written as an .xlsx (numbers as numbers): the
    // same rows come out.
    let dir = tempdir();
    let csv = std::fs::read_to_string(root().join("tests/data/scale/four-point.csv")).unwrap();
    let mut wb = rust_xlsxwriter::Workbook::new();
    let ws = wb.add_worksheet();
    for (i, line) in csv.lines().enumerate() {
        for (j, cell) in line.split(',').enumerate() {
            match cell.parse::<f64>() {
                Ok(v) if i > 0 => ws.write_number(i as u32, j as u16, v).map(|_| ()).unwrap(),
                _ => ws
                    .write_string(i as u32, j as u16, cell)
                    .map(|_| ())
                    .unwrap(),
            }
        }
    }
    wb.save(dir.path().join("four-point.xlsx")).unwrap();
    let a = json(&run_expect(
        dir.path(),
        &[
            "scale-test",
            "four-point.xlsx",
            "--format",
            "json",
            "--out",
            "x",
        ],
        0,
    ));
    let table = root().join("tests/data/scale/four-point.csv");
    let b = json(&run_expect(
        dir.path(),
        &[
            "scale-test",
            table.to_str().unwrap(),
            "--format",
            "json",
            "--out",
            "c",
        ],
        0,
    ));
    assert_eq!(a["rows"], b["rows"]);
    assert_eq!(a["summary"], b["summary"]);
}

#[test]
fn a_model_value_that_disagrees_with_its_log_is_flagged() {
    // The loaded log carries 2000 kg = 19.62 kN; the table's model column says 25.00 kN
    // for it (flagged, with what it would be) and nothing for the empty row.
    let dir = tempdir();
    write_log(dir.path(), "empty-synthetic", &cycle_phases(0.0), 0.2, 21);
    write_log(dir.path(), "load-synthetic", &cycle_phases(2000.0), 0.2, 22);
    std::fs::write(
        dir.path().join("t.csv"),
        "test,scale [kg],model [kN],log\nempty,16000,,empty-synthetic.csv\nloaded,18000,25.00,load-synthetic.csv\n",
    )
    .unwrap();
    let out = run_expect(
        dir.path(),
        &["scale-test", "t.csv", "--format", "json", "--out", "rep"],
        0,
    );
    let v = json(&out);
    assert!(
        v["rows"][0]["flags"].as_array().unwrap().is_empty(),
        "{}",
        v["rows"][0]
    );
    let flags = v["rows"][1]["flags"].as_array().unwrap();
    assert_eq!(flags.len(), 1, "{flags:?}");
    let msg = flags[0].as_str().unwrap();
    assert!(
        msg.contains(
            "model [kN] 25.00 disagrees with the estimate from the log load-synthetic.csv"
        ),
        "{msg}"
    );
    assert!(msg.contains("it would be 19.6"), "{msg}");
    // The estimate used is the log's.
    assert!((f(&v["rows"][1]["model_kn"]) - 19.62).abs() < 0.1);
}
