//! `loadercal scale-test`: the hand-worked four-point table (tests/data/scale, worked
//! out in its README and below), a table without an empty row, self-checks, and a
//! table whose model estimates come from logs built with the model.

use crate::payload::{cycle_phases, write_log};
use crate::util::{json, root, run_expect, tempdir};

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// An estimator's value on a row of the JSON: `<name>_<key>`.
fn e<'a>(row: &'a serde_json::Value, name: &str, key: &str) -> &'a serde_json::Value {
    &row[format!("{name}_{key}")]
}

fn f(v: &serde_json::Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

/// The pound of the hand calculations below (kg): the default `--kg-per-lb`.
const LB: f64 = 0.453_592_37;

/// tests/data/scale/four-point.csv, by hand (masses in kg; 1 lb = LB kg, 1 kN =
/// 1000 / 9.81 kg):
/// Tare: the row named "empty", 35000 lb. Scale payloads: 3300, 6600, 9900 lb
///   = 3300 LB, 6600 LB, 9900 LB kg (full scale = 9900 LB kg).
/// soa (lb): 20, 3250, 6700, 9800.
///   error of reading: -50/3300 = -1.515151..%, +100/6600 = +1.515151..%, -100/9900 = -1.010101..%;
///   of full scale: 20/9900 = 0.202020..%, -50/9900 = -0.505050..%, 100/9900 = 1.010101..%, -1.010101..%;
///   tared (less soa's 20 lb on the empty row): -70/3300, +80/6600, -120/9900.
/// model (kN): 0.10, 14.50, 29.10, 44.20 = 1000 x kN / 9.81 kg:
///   error of reading (14.50 - 14.6843928) / 14.6843928 = -1.255706..%,
///   (29.10 - 29.3687856) / 29.3687856 = -0.915208..%, (44.20 - 44.0531784) / 44.0531784 = +0.333283..%
///   (in kN with the thesis's 0.4536 kg/lb; with LB the model's errors shift by
///   (1 + error) x 0.4536 / LB - 1, about +0.0017 % of reading: -1.254045 %,
///   -0.913542 %, +0.334970 %).
/// Scale accuracy +-60 lb per reading, a rectangular limit: u = 60 / sqrt(3) lb per
/// reading, payload u = 60 sqrt(2/3) lb = 48.989795 lb.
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
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs().max(1.0);
    let tests = ["empty", "medium-low", "medium-high", "full"];
    let payload_lb = [0.0, 3300.0, 6600.0, 9900.0];
    let soa_lb = [20.0, 3250.0, 6700.0, 9800.0];
    let model_kn = [0.10, 14.50, 29.10, 44.20];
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
    let hand_soa_tared = [
        None,
        Some(-70.0 / 33.0),
        Some(80.0 / 66.0),
        Some(-120.0 / 99.0),
    ];
    let hand_model_pct = [
        None,
        Some(-1.254_045_0),
        Some(-0.913_541_7),
        Some(0.334_970_4),
    ];
    let full_kg = 9900.0 * LB;
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r["test"], tests[i]);
        assert!(close(f(&r["scale_payload_kg"]), payload_lb[i] * LB), "{r}");
        assert!(close(f(e(r, "soa", "payload_kg")), soa_lb[i] * LB), "{r}");
        assert!(
            close(f(e(r, "model", "payload_kg")), model_kn[i] * 1000.0 / 9.81),
            "{r}"
        );
        match hand_soa_pct[i] {
            None => assert!(
                e(r, "soa", "error_pct").is_null() && e(r, "model", "error_pct").is_null(),
                "{r}"
            ),
            Some(p) => assert!((f(e(r, "soa", "error_pct")) - p).abs() < 1e-9, "{r}"),
        }
        if let Some(p) = hand_soa_tared[i] {
            assert!((f(e(r, "soa", "tared_error_pct")) - p).abs() < 1e-9, "{r}");
        }
        if let Some(p) = hand_model_pct[i] {
            assert!((f(e(r, "model", "error_pct")) - p).abs() < 1e-6, "{r}");
        }
        assert!(
            (f(e(r, "soa", "error_pct_full")) - hand_soa_full[i]).abs() < 1e-9,
            "{r}"
        );
        let want = 100.0 * (model_kn[i] * 1000.0 / 9.81 - payload_lb[i] * LB) / full_kg;
        assert!(
            (f(e(r, "model", "error_pct_full")) - want).abs() < 1e-9,
            "{r}"
        );
        assert!(r["flags"].as_array().unwrap().is_empty(), "{r}");
        let u = if i == 0 {
            0.0
        } else {
            48.989_794_855_663_56 * LB
        };
        assert!((f(&r["scale_payload_u_kg"]) - u).abs() < 1e-9, "{r}");
    }
    let s = &v["summary"];
    assert_eq!(s["tare_test"], "empty");
    assert_eq!(s["tare_rule"], "named empty");
    assert!(close(f(&s["full_scale_payload_kg"]), full_kg));
    assert!(close(f(&s["conventions"]["kg_per_lb"]), LB));
    // soa over the loaded rows: max |error| of reading 1.5151..%.
    let soa = &s["estimators"][0];
    assert_eq!(soa["estimator"], "soa");
    assert!((f(&soa["max_abs_error_pct"]) - 1.515_151_515_151_5).abs() < 1e-9);
    // soa's line through (0, 20), (3300, 3250), (6600, 6700), (9900, 9800) lb: by hand,
    // Sxx = 2 x (4950^2 + 1650^2) = 54.45e6 lb^2, Sxy about the means (4950, 4942.5):
    // 4950 x (4922.5 + 4857.5) + 1650 x (1692.5 + 1757.5) = 54.1035e6 lb^2,
    // gain = 54.1035 / 54.45 = 0.993636.., offset = 4942.5 - gain x 4950 = 24.0 lb.
    let fit = &soa["fit"];
    assert!((f(&fit["gain"]) - 54.1035 / 54.45).abs() < 1e-12, "{fit}");
    assert!((f(&fit["offset_kg"]) - 24.0 * LB).abs() < 1e-9, "{fit}");
    // With one weighing per level and no stated u for soa, its difference from the
    // model is not resolvable.
    let k = &s["comparisons"][0];
    assert!(
        k["statement"].as_str().unwrap().contains("not resolvable with one weighing per level: the repeatability of soa and model is unknown"),
        "{k}"
    );
    for ext in ["txt", "md", "csv", "json", "png", "svg"] {
        assert!(
            dir.path().join(format!("rep/scale-test.{ext}")).is_file(),
            "scale-test.{ext} missing"
        );
    }
    let csv = std::fs::read_to_string(dir.path().join("rep/scale-test.csv")).unwrap();
    assert!(
        csv.starts_with(
            "test,level,scale reading,scale unit,scale reading [kg],scale payload [kg]"
        ),
        "{csv}"
    );
}

/// The four-point table with its published scale payloads (kN, 2 decimals) and soa
/// errors (% of reading), the soa errors of medium-low and medium-high swapped.
const SWAPPED: &str = "test,scale [lb],soa [lb],scale_payload [kN],soa_error [%]
empty,35000,20,0.00,
medium-low,38300,3250,14.68,1.52
medium-high,41600,6700,29.37,-1.52
full,44900,9800,44.05,-1.01
";

#[test]
fn a_scale_table_with_a_swapped_cell_is_flagged() {
    // Recomputed: medium-low -50/3300 = -1.52 %, medium-high +100/6600 = +1.52 %: the
    // two cells of column 5 (rows 3 and 4 of the file) are flagged with what they
    // would be; the payloads (3300 lb = 14.684 kN, 29.369, 44.053) agree to their
    // rounding. Exit 1: a check of the table failed.
    let dir = tempdir();
    std::fs::write(dir.path().join("t.csv"), SWAPPED).unwrap();
    let out = run_expect(
        dir.path(),
        &["scale-test", "t.csv", "--format", "json", "--out", "rep"],
        1,
    );
    let v = json(&out);
    let flags = |i: usize| -> Vec<String> {
        v["rows"][i]["flags"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_str().unwrap().to_string())
            .collect()
    };
    for (i, cell, want) in [
        (1, "row 3, column 5", "it would be -1.52 %"),
        (2, "row 4, column 5", "it would be 1.52 %"),
    ] {
        let fl = flags(i);
        assert_eq!(fl.len(), 1, "{fl:?}");
        assert!(
            fl[0].starts_with(&format!("{cell} (`soa_error [%]`)")),
            "{fl:?}"
        );
        assert!(
            fl[0].contains(want) && fl[0].contains("other sign"),
            "{fl:?}"
        );
    }
    assert!(flags(0).is_empty() && flags(3).is_empty());
    assert_eq!(v["summary"]["flagged_rows"], 2);
    // The unswapped table passes.
    let fixed = SWAPPED
        .replace("3250,14.68,1.52", "3250,14.68,-1.52")
        .replace("6700,29.37,-1.52", "6700,29.37,1.52");
    std::fs::write(dir.path().join("ok.csv"), fixed).unwrap();
    run_expect(dir.path(), &["scale-test", "ok.csv", "--out", "rep2"], 0);
}

#[test]
fn the_shown_unit_round_trips_to_the_kg_of_the_json() {
    // --unit t and --unit kN show the same payloads: t x 1000 = kg, kN x 1000 / g = kg.
    let dir = tempdir();
    let table = root().join("tests/data/scale/four-point.csv");
    let t = table.to_str().unwrap();
    let js = json(&run_expect(
        dir.path(),
        &["scale-test", t, "--format", "json", "--out", "j"],
        0,
    ));
    for (unit, to_kg) in [("t", 1000.0), ("kN", 1000.0 / 9.81), ("kg", 1.0)] {
        let out = run_expect(
            dir.path(),
            &[
                "scale-test",
                t,
                "--format",
                "csv",
                "--unit",
                unit,
                "--out",
                unit,
            ],
            0,
        );
        let text = String::from_utf8(out.stdout).unwrap();
        let mut lines = text.lines();
        let header: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = |h: &str| {
            header
                .iter()
                .position(|x| *x == h)
                .unwrap_or_else(|| panic!("{h} in {header:?}"))
        };
        let (cs, cm) = (
            col(&format!("scale payload [{unit}]")),
            col(&format!("model [{unit}]")),
        );
        for (i, line) in lines.enumerate() {
            let cells: Vec<&str> = line.split(',').collect();
            let back = |c: usize| cells[c].parse::<f64>().unwrap() * to_kg;
            let kg = f(&js["rows"][i]["scale_payload_kg"]);
            assert!(
                (back(cs) - kg).abs() <= 1e-9 * kg.max(1.0),
                "{unit}: {line}"
            );
            let kg = f(e(&js["rows"][i], "model", "payload_kg"));
            assert!(
                (back(cm) - kg).abs() <= 1e-9 * kg.max(1.0),
                "{unit}: {line}"
            );
        }
        let txt =
            std::fs::read_to_string(dir.path().join(format!("{unit}/scale-test.txt"))).unwrap();
        assert!(txt.contains(&format!("payload [{unit}]")), "{txt}");
    }
}

#[test]
fn the_conventions_are_flags() {
    // With the thesis's pound, 3300 lb = 3300 x 0.4536 kg; with standard gravity the
    // model's 14.50 kN = 14500 / 9.80665 kg.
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
            "0.4536",
            "--g",
            "9.80665",
        ],
        0,
    );
    let v = json(&out);
    let want = 3300.0 * 0.4536;
    assert!((f(&v["rows"][1]["scale_payload_kg"]) - want).abs() < 1e-9);
    let want = 14500.0 / 9.80665;
    assert!((f(e(&v["rows"][1], "model", "payload_kg")) - want).abs() < 1e-9);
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
    // 1 lb = 0.45359237 x 9.81 / 1000 kN. Row "empty" agrees (35000 lb = 155.741 kN).
    // Row "medium-low": 38300 lb = 170.42509 kN, but the table says 170.4280, which is
    // 38300 x 0.4536 x 9.81 / 1000 = 170.42795 (the thesis's pound): off by 0.0029 kN,
    // beyond the rounding (half a digit of each: 0.00005 kN + 0.5 lb = 0.00222 kN).
    // Row "full": the kN column says 199.00 but 44900 lb is 199.7934 kN.
    let dir = tempdir();
    std::fs::write(
        dir.path().join("t.csv"),
        "test,scale [lb],scale [kN],soa [lb]\nempty,35000,155.741,0\nmedium-low,38300,170.4280,3300\nfull,44900,199.00,9900\n",
    )
    .unwrap();
    // Exit 1: a check of the table failed.
    let out = run_expect(
        dir.path(),
        &["scale-test", "t.csv", "--format", "json", "--out", "rep"],
        1,
    );
    let v = json(&out);
    let flags = |i: usize| v["rows"][i]["flags"].as_array().unwrap().clone();
    assert!(flags(0).is_empty(), "{}", v["rows"][0]);
    let f1 = flags(1);
    assert_eq!(f1.len(), 1, "{f1:?}");
    let msg = f1[0].as_str().unwrap();
    assert!(
        msg.starts_with("row 3, column 3 (`scale [kN]`): 170.4280 disagrees")
            && msg.contains("it would be 170.4251 kN")
            && msg.contains("it agrees with the thesis's pound, 0.4536 kg/lb"),
        "{msg}"
    );
    let f2 = flags(2);
    assert_eq!(f2.len(), 1, "{f2:?}");
    let msg = f2[0].as_str().unwrap();
    assert!(
        msg.starts_with("row 4, column 3 (`scale [kN]`): 199.00 disagrees with `scale [lb]` 44900")
            && msg.contains("it would be 199.79 kN"),
        "{msg}"
    );
    assert!(stderr(&out).contains("warning"), "{}", stderr(&out));
}

#[test]
fn a_repeated_level_gives_bias_and_repeatability() {
    // "full #1" and "full #2": soa errors +100 lb and -100 lb of 9900 lb payload:
    // bias 0, repeatability std = sqrt((100^2 + 100^2) / 1) lb = 141.42 lb = 141.42 LB kg.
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
    assert!(f(&l["bias_kg"]).abs() < 1e-9);
    assert!(
        (f(&l["repeatability_std_kg"]) - 200f64.sqrt() * 10.0 * LB).abs() < 1e-9,
        "{l}"
    );
    assert!((f(&l["range_kg"]) - 200.0 * LB).abs() < 1e-9);
}

#[test]
fn model_estimates_come_from_the_logs() {
    // Two logs built with the model: the empty bucket and 2000 kg. The model column is
    // CoG-independent payload from each log's carry window, in kg, with its u (k = 1).
    let dir = tempdir();
    write_log(dir.path(), "empty-synthetic", &cycle_phases(0.0), 0.5, 11);
    write_log(dir.path(), "load-synthetic", &cycle_phases(2000.0), 0.5, 12);
    // Machine 16000 kg; 2000 kg of payload = 4409.2 lb.
    let machine_lb = 16000.0 / LB;
    let load_lb = 2000.0 / LB;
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
    let (est, u) = (f(e(r, "model", "payload_kg")), f(e(r, "model", "u_kg")));
    assert_eq!(r["model_from"], "log");
    assert!(
        u > 0.0 && (est - 2000.0).abs() <= 4.0 * u,
        "{est} +- {u} kg, expected 2000"
    );
    let r0 = &v["rows"][0];
    assert!(f(e(r0, "model", "payload_kg")).abs() <= 4.0 * f(e(r0, "model", "u_kg")));
    // The logs' estimates come with their budget.
    assert!(
        v["logs"][1]["estimate"]["budget"]["noise_kg"].is_number(),
        "{}",
        v["logs"]
    );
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
    // The loaded log carries 2000 kg = 19.62 kN at 9.81 m/s^2; the table's model column says 25.00 kN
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
        1,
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
            "row 3, column 3 (`model [kN]`): 25.00 disagrees with the estimate from the log load-synthetic.csv"
        ),
        "{msg}"
    );
    assert!(msg.contains("it would be 19.6"), "{msg}");
    // The estimate used is the log's.
    assert!((f(e(&v["rows"][1], "model", "payload_kg")) - 2000.0).abs() < 10.0);
}
