//! Log ingest through the binary: `inspect` and `convert` on the fixtures in
//! tests/data/logs (see its README), spreadsheets written here with
//! rust_xlsxwriter, and the bad-input cases (one clear line, exit 2, nothing written).

use std::path::{Path, PathBuf};

use crate::util::{json, run_expect, tempdir};

fn fixture(name: &str) -> PathBuf {
    crate::util::root().join("tests/data/logs").join(name)
}

/// Copies fixtures into a fresh folder (so map look-up beside the log is controlled).
fn copy(dir: &Path, names: &[&str]) {
    for n in names {
        std::fs::copy(fixture(n), dir.join(n)).unwrap();
    }
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn stdout(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Files in `dir` (to show that a failed command wrote nothing).
fn listing(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

/// A workbook with a "Log" sheet (Time, Lift Piston [bar], rows from `rows`) and
/// an empty "Notes" sheet.
fn workbook(path: &Path, rows: &[(f64, &str)]) {
    let mut wb = rust_xlsxwriter::Workbook::new();
    let ws = wb.add_worksheet().set_name("Log").unwrap();
    ws.write(0, 0, "SYNTHETIC test workbook").unwrap();
    ws.write(1, 0, "Time").unwrap();
    ws.write(1, 1, "Lift Piston [bar]").unwrap();
    for (i, (t, p)) in rows.iter().enumerate() {
        let r = i as u32 + 2;
        ws.write(r, 0, *t).unwrap();
        match p.parse::<f64>() {
            Ok(v) => ws.write(r, 1, v).unwrap(),
            Err(_) if p.is_empty() => ws,
            Err(_) => ws.write(r, 1, *p).unwrap(),
        };
    }
    wb.add_worksheet().set_name("Notes").unwrap();
    wb.save(path).unwrap();
}

#[test]
fn inspect_reads_semicolons_decimal_commas_and_the_map_beside_the_log() {
    let d = tempdir();
    copy(d.path(), &["good.csv", "good.map.toml"]);
    let out = run_expect(d.path(), &["inspect", "good.csv", "--format", "json"], 0);
    let j = json(&out);
    assert_eq!(j["format"], "csv");
    assert_eq!(j["properties"]["delimiter"], ";");
    assert_eq!(j["properties"]["decimal"], "comma");
    // The log is named relative to the working folder, and so is the map beside it.
    assert_eq!(j["map"]["used"], "good.map.toml");
    assert_eq!(j["map"]["roles"]["p_lift_piston"], "Lift Piston [bar]");
    // 20 rows at 0.05 s: 20 samples, 0.95 s, 20 Hz.
    assert_eq!(j["time"]["samples"], 20);
    assert!((j["time"]["duration_s"].as_f64().unwrap() - 0.95).abs() < 1e-9);
    assert!((j["time"]["rate_hz"].as_f64().unwrap() - 20.0).abs() < 1e-6);
    // Lift Piston = 100 + 5 i for i = 0..19: min 100, max 195, mean 147.5.
    let lp = j["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "Lift Piston [bar]")
        .unwrap();
    assert_eq!(lp["min"], 100.0);
    assert_eq!(lp["max"], 195.0);
    assert!((lp["mean"].as_f64().unwrap() - 147.5).abs() < 1e-9);
    // Row 8 of the data (i = 7) has an empty Lift Rod cell: one blank at sample 7.
    let lr = j["channels"]
        .as_array()
        .unwrap()
        .iter()
        .find(|c| c["name"] == "Lift Rod [bar]")
        .unwrap();
    assert_eq!(lr["blanks"], 1);
    assert_eq!(lr["first_blank"], 7);
    // The preamble line "Test;lift 3" is kept as a property.
    assert_eq!(j["properties"]["preamble line 2"], "Test;lift 3");
}

#[test]
fn inspect_text_names_blanks_saturation_backwards_time_and_gaps_with_rows() {
    let d = tempdir();
    copy(d.path(), &["flags.csv"]);
    let out = run_expect(d.path(), &["inspect", "flags.csv"], 0);
    let text = stdout(&out);
    // boom_angle = min(2 + 0.5 i, 10): at 10 V from i = 16 to 39, 24 samples; data starts on line 2.
    assert!(
        text.contains("channel \"boom_angle [V]\": stuck at its maximum 10 V for 24 samples, longest run 24 from sample 16 (row 18)"),
        "{text}"
    );
    // Sample 25 steps back by 0.1 s; sample 30 jumps 0.5 s (10 periods of 0.05 s).
    assert!(
        text.contains("time goes backwards 1 time(s), the first at sample 25 (row 27)"),
        "{text}"
    );
    assert!(text.contains("time has 1 gap(s) longer than 3 sample periods of 0.05 s, the first at sample 30 (row 32)"), "{text}");
    assert!(text.contains("map: header names"), "{text}");
    assert!(
        stderr(&out).contains("time column \"time\" gives no unit; taking seconds"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn header_role_names_with_a_units_row_convert_to_output_units() {
    let d = tempdir();
    copy(d.path(), &["roles.tsv"]);
    let out = run_expect(d.path(), &["convert", "roles.tsv", "--to", "out.csv"], 0);
    assert!(
        stderr(&out).contains("matching header names to roles"),
        "{}",
        stderr(&out)
    );
    let csv = std::fs::read_to_string(d.path().join("out.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next().unwrap(),
        "time [s],boom_angle [deg],p_lift_piston [bar],l1ex [m]"
    );
    // Row 1: 1450.38 psi * 6894.757 Pa/psi / 1e5 Pa/bar = 100.00018 bar; 100 mm = 0.1 m.
    let row: Vec<f64> = lines
        .next()
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(row[0], 0.0);
    assert_eq!(row[1], 10.0);
    assert!(
        (row[2] - 1450.38 * 6_894.757_293_168_361 / 1e5).abs() < 1e-9,
        "{row:?}"
    );
    assert_eq!(row[3], 0.1);
}

#[test]
fn convert_to_parquet_and_csv_keeps_blanks_and_names_roles() {
    let d = tempdir();
    copy(d.path(), &["good.csv", "good.map.toml"]);
    run_expect(
        d.path(),
        &[
            "convert",
            "good.csv",
            "--map",
            "good.map.toml",
            "--to",
            "good.parquet",
        ],
        0,
    );
    let b = std::fs::read(d.path().join("good.parquet")).unwrap();
    assert_eq!(&b[..4], b"PAR1");
    // Read it back: one column per role with its unit in the name, the fixture's 20
    // samples, and the one blank (sample 7, t = 0.35 s, no Lift Rod value) a null,
    // not a number.
    {
        use polars::prelude::SerReader;
        let f = std::fs::File::open(d.path().join("good.parquet")).unwrap();
        let df = polars::prelude::ParquetReader::new(f).finish().unwrap();
        let names: Vec<String> = df
            .get_column_names()
            .iter()
            .map(|n| n.to_string())
            .collect();
        assert_eq!(
            names,
            [
                "time [s]",
                "boom_angle [V]",
                "bellcrank_angle [V]",
                "p_lift_piston [bar]",
                "p_lift_rod [bar]",
                "p_tilt_piston [bar]",
                "p_tilt_rod [bar]"
            ]
        );
        assert_eq!(df.height(), 20);
        let col = |name: &str| df.column(name).unwrap().f64().unwrap().clone();
        let rod = col("p_lift_rod [bar]");
        assert_eq!((rod.null_count(), rod.get(7)), (1, None));
        // The other columns of that row, as the fixture writes them (decimal comma).
        assert_eq!(col("time [s]").get(7), Some(0.35));
        assert_eq!(col("boom_angle [V]").get(7), Some(1.35));
        assert_eq!(col("p_lift_piston [bar]").get(7), Some(135.0));
        assert_eq!(col("p_tilt_rod [bar]").get(7), Some(5.0));
        for name in &names {
            if name != "p_lift_rod [bar]" {
                assert_eq!(col(name).null_count(), 0, "{name}");
            }
        }
    }
    run_expect(
        d.path(),
        &["convert", "good.csv", "--to", "sub/good.out.csv"],
        0,
    );
    let csv = std::fs::read_to_string(d.path().join("sub/good.out.csv")).unwrap();
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "time [s],boom_angle [V],bellcrank_angle [V],p_lift_piston [bar],p_lift_rod [bar],p_tilt_piston [bar],p_tilt_rod [bar]"
    );
    assert_eq!(lines.len(), 21);
    // Sample 7 (t = 0.35 s) has no Lift Rod value: the field stays empty.
    assert_eq!(lines[8], "0.35,1.35,2.36,135,,57,5");
    // Same inputs, same bytes.
    run_expect(d.path(), &["convert", "good.csv", "--to", "again.csv"], 0);
    assert_eq!(
        std::fs::read(d.path().join("again.csv")).unwrap(),
        csv.as_bytes()
    );
}

#[test]
fn map_unit_wins_over_the_header_with_a_warning() {
    let d = tempdir();
    copy(d.path(), &["good.csv"]);
    let map = std::fs::read_to_string(fixture("good.map.toml"))
        .unwrap()
        .replace(
            "p_lift_piston   = { column = \"Lift Piston\", unit = \"bar\" }",
            "p_lift_piston   = { column = \"Lift Piston [bar]\", unit = \"psi\" }",
        );
    std::fs::write(d.path().join("channels.toml"), map).unwrap();
    let out = run_expect(d.path(), &["convert", "good.csv", "--to", "o.csv"], 0);
    let err = stderr(&out);
    assert!(err.contains("channels.toml"), "which map: {err}");
    assert!(
        err.contains("the log says bar, the map says psi; using psi"),
        "{err}"
    );
    let csv = std::fs::read_to_string(d.path().join("o.csv")).unwrap();
    // 100 psi = 6.894757 bar.
    let first: Vec<&str> = csv.lines().nth(1).unwrap().split(',').collect();
    assert!(
        (first[3].parse::<f64>().unwrap() - 6.894_757_293_168).abs() < 1e-9,
        "{first:?}"
    );
}

#[test]
fn an_unknown_map_column_says_did_you_mean_and_lists_the_log() {
    let d = tempdir();
    copy(d.path(), &["good.csv"]);
    let map = std::fs::read_to_string(fixture("good.map.toml"))
        .unwrap()
        .replace("\"Tilt Rod\"", "\"Tilt Rood\"");
    std::fs::write(d.path().join("m.toml"), map).unwrap();
    let out = run_expect(
        d.path(),
        &["convert", "good.csv", "--map", "m.toml", "--to", "o.csv"],
        2,
    );
    let err = stderr(&out);
    assert!(
        err.contains("no channel \"Tilt Rood\"; did you mean \"Tilt Rod [bar]\"?"),
        "{err}"
    );
    assert!(
        err.contains("the log has: \"Time [s]\", \"Boom Angle [V]\""),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!d.path().join("o.csv").exists());
}

#[test]
fn a_map_with_an_unknown_key_or_unit_is_an_error_naming_the_file() {
    let d = tempdir();
    copy(d.path(), &["good.csv"]);
    std::fs::write(
        d.path().join("m.toml"),
        "schema = 1\n[channels]\nboom_angle = { column = \"Boom Angle\", unit = \"furlong\" }\n",
    )
    .unwrap();
    let out = run_expect(d.path(), &["inspect", "good.csv", "--map", "m.toml"], 2);
    let err = stderr(&out);
    assert!(
        err.contains("m.toml") && err.contains("channels.boom_angle") && err.contains("furlong"),
        "{err}"
    );
}

#[test]
fn no_header_whitespace_text_reads_as_numbered_columns() {
    let d = tempdir();
    copy(d.path(), &["noheader.txt"]);
    let out = run_expect(
        d.path(),
        &["inspect", "noheader.txt", "--format", "json"],
        0,
    );
    let j = json(&out);
    let names: Vec<&str> = j["channels"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["column 1", "column 2", "column 3"]);
    // column 2 = i^2 for i = 0..7: max 49.
    assert_eq!(j["channels"][1]["max"], 49.0);
    assert_eq!(j["properties"]["delimiter"], "spaces");
}

#[test]
fn xlsx_header_below_a_title_and_a_sheet_choice() {
    let d = tempdir();
    let p = d.path().join("run.xlsx");
    workbook(&p, &[(0.0, "100"), (0.05, ""), (0.1, "120")]);
    let out = run_expect(d.path(), &["inspect", "run.xlsx", "--format", "json"], 0);
    let j = json(&out);
    assert_eq!(j["groups"], serde_json::json!(["Log"]));
    assert_eq!(j["channels"][1]["name"], "Lift Piston [bar]");
    assert_eq!(j["channels"][1]["blanks"], 1);
    assert!(
        stderr(&out).contains("sheet \"Notes\" is empty; skipped"),
        "{}",
        stderr(&out)
    );
    // A map without a unit for the pressure takes the header's.
    let map = "schema = 1\n[time]\ncolumn = \"Time\"\nunit = \"s\"\n[channels]\n\
               p_lift_piston = { column = \"Lift Piston\" }\n";
    std::fs::write(d.path().join("run.map.toml"), map).unwrap();
    run_expect(
        d.path(),
        &["convert", "run.xlsx", "--sheet", "Log", "--to", "run.csv"],
        0,
    );
    let csv = std::fs::read_to_string(d.path().join("run.csv")).unwrap();
    assert_eq!(csv, "time [s],p_lift_piston [bar]\n0,100\n0.05,\n0.1,120\n");
}

// ---- bad input: one line, exit 2, nothing written ----

#[test]
fn bad_input_a_text_cell_in_xlsx_names_file_sheet_cell_channel_and_value() {
    let d = tempdir();
    workbook(
        &d.path().join("run03.xlsx"),
        &[(0.0, "100"), (0.05, "101"), (0.1, "n/a")],
    );
    let before = listing(d.path());
    let out = run_expect(
        d.path(),
        &["convert", "run03.xlsx", "--to", "out.parquet"],
        2,
    );
    // Data start on row 3 (title, header); the third sample is row 5, column B.
    assert_eq!(
        stderr(&out),
        "loadercal: run03.xlsx: sheet \"Log\", cell B5 (channel \"Lift Piston [bar]\"): expected a number, found \"n/a\"\n"
    );
    assert_eq!(listing(d.path()), before);
}

#[test]
fn bad_input_a_text_cell_in_csv_names_line_column_and_value() {
    let d = tempdir();
    copy(d.path(), &["bad_value.csv"]);
    let out = run_expect(d.path(), &["convert", "bad_value.csv", "--to", "o.csv"], 2);
    assert_eq!(
        stderr(&out),
        "loadercal: bad_value.csv: line 5, column 3 (\"Tilt Rod [bar]\"): expected a number, found \"n/a\"\n"
    );
    assert!(!d.path().join("o.csv").exists());
}

#[test]
fn bad_input_a_truncated_xlsx() {
    let d = tempdir();
    let p = d.path().join("cut.xlsx");
    workbook(&p, &[(0.0, "100"), (0.05, "101")]);
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let out = run_expect(d.path(), &["convert", "cut.xlsx", "--to", "o.csv"], 2);
    let err = stderr(&out);
    assert!(
        err.starts_with(
            "loadercal: cut.xlsx: not a readable xlsx workbook (corrupt or truncated?)"
        ),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(!d.path().join("o.csv").exists());
}

#[test]
fn bad_input_text_under_an_xlsx_name_and_an_unknown_extension() {
    let d = tempdir();
    copy(d.path(), &["mislabelled.xlsx"]);
    let out = run_expect(d.path(), &["inspect", "mislabelled.xlsx"], 2);
    assert!(
        stderr(&out).contains("mislabelled.xlsx: not a readable xlsx workbook"),
        "{}",
        stderr(&out)
    );
    std::fs::write(d.path().join("log.dat"), "Time,A\n0,1\n").unwrap();
    let out = run_expect(d.path(), &["inspect", "log.dat"], 2);
    assert_eq!(
        stderr(&out),
        "loadercal: log.dat: unknown log format `.dat` (expected .xlsx, .xlsm, .xls, .ods, .csv, .tsv, .txt, .lvm or .tdms)\n"
    );
    // A workbook under a .csv name is caught too.
    let mut wb = rust_xlsxwriter::Workbook::new();
    wb.add_worksheet().write(0, 0, 1.0).unwrap();
    wb.save(d.path().join("book.csv")).unwrap();
    let out = run_expect(d.path(), &["inspect", "book.csv"], 2);
    assert!(
        stderr(&out).contains("book.csv: this is a zip container (xlsx/ods), not a text log"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn bad_input_an_empty_sheet_and_a_missing_sheet() {
    let d = tempdir();
    workbook(&d.path().join("run.xlsx"), &[(0.0, "1")]);
    let out = run_expect(d.path(), &["inspect", "run.xlsx", "--sheet", "Notes"], 2);
    assert_eq!(
        stderr(&out),
        "loadercal: run.xlsx: sheet \"Notes\" is empty\n"
    );
    let out = run_expect(d.path(), &["inspect", "run.xlsx", "--sheet", "Data"], 2);
    assert_eq!(
        stderr(&out),
        "loadercal: run.xlsx: no sheet \"Data\" (the workbook has: \"Log\", \"Notes\")\n"
    );
}

#[test]
fn bad_input_a_header_without_data_a_ragged_row_and_an_empty_file() {
    let d = tempdir();
    copy(d.path(), &["header_only.csv", "ragged.csv"]);
    let out = run_expect(d.path(), &["inspect", "header_only.csv"], 2);
    assert!(
        stderr(&out).contains("header_only.csv: no numeric data rows found"),
        "{}",
        stderr(&out)
    );
    let out = run_expect(d.path(), &["inspect", "ragged.csv"], 2);
    assert!(
        stderr(&out).contains("ragged.csv: line 3 has 3 fields, the header has 2"),
        "{}",
        stderr(&out)
    );
    std::fs::write(d.path().join("empty.csv"), "").unwrap();
    let out = run_expect(d.path(), &["inspect", "empty.csv"], 2);
    assert_eq!(stderr(&out), "loadercal: empty.csv: the file is empty\n");
}

#[test]
fn convert_never_writes_into_its_input() {
    let d = tempdir();
    copy(d.path(), &["flags.csv"]);
    let before = std::fs::read(d.path().join("flags.csv")).unwrap();
    let out = run_expect(d.path(), &["convert", "flags.csv", "--to", "flags.csv"], 2);
    assert!(
        stderr(&out).contains("the output is the input log"),
        "{}",
        stderr(&out)
    );
    assert_eq!(std::fs::read(d.path().join("flags.csv")).unwrap(), before);
    let out = run_expect(d.path(), &["convert", "flags.csv", "--to", "flags.xlsx"], 2);
    assert!(
        stderr(&out).contains("must end in .csv or .parquet"),
        "{}",
        stderr(&out)
    );
}

#[test]
fn a_role_a_command_needs_but_the_map_lacks_is_named_with_the_roles_present() {
    let d = tempdir();
    copy(d.path(), &["roles.tsv"]);
    let (frame, notes) =
        loadercal::log::load_frame(&d.path().join("roles.tsv"), None, &Default::default()).unwrap();
    assert!(
        notes.iter().any(|n| n.text.contains("header names")),
        "{notes:?}"
    );
    assert_eq!(frame.len(), 10);
    let e = frame
        .require(&loadercal::log::Role::PTiltRod)
        .unwrap_err()
        .to_string();
    assert!(e.ends_with("no channel for role p_tilt_rod (map: header names); the mapped roles are: time, boom_angle, p_lift_piston, l1ex"), "{e}");
}
