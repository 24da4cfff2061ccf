//! Text columns as label channels through the binary: an `Event` column in a CSV
//! log is listed by `inspect` (not as a numeric channel), mapped to the `event`
//! role by its header, written by `convert` as a text column (CSV quoted, Parquet
//! strings read back with polars); `--sheet` on a text log is refused.

use crate::util::{json, run_expect, tempdir};

/// A SYNTHETIC lab log: time, two pressures and an Event column whose first row
/// carries a text (so that row must not become the header).
const LOG: &str = "Time [s],p_lift_piston [bar],p_lift_rod [bar],Event\n\
0,100,5,start\n\
0.02,101,5,\n\
0.04,102,6,\"dump, fast\"\n\
0.06,,6,\n";

#[test]
fn an_event_column_is_listed_mapped_and_converted_as_text() {
    let d = tempdir();
    std::fs::write(d.path().join("lab.csv"), LOG).unwrap();
    let out = run_expect(d.path(), &["inspect", "lab.csv", "--format", "json"], 0);
    let j = json(&out);
    let names: Vec<&str> = (j["channels"].as_array().unwrap().iter())
        .map(|c| c["name"].as_str().unwrap())
        .collect();
    assert_eq!(
        names,
        ["Time [s]", "p_lift_piston [bar]", "p_lift_rod [bar]"]
    );
    let l = &j["labels"][0];
    assert_eq!(
        (&l["name"], &l["samples"], &l["filled"], &l["role"]),
        (&"Event".into(), &4.into(), &2.into(), &"event".into())
    );
    assert_eq!(l["texts"], serde_json::json!(["start", "dump, fast"]));
    let text = run_expect(d.path(), &["inspect", "lab.csv"], 0);
    let text = String::from_utf8_lossy(&text.stdout);
    assert!(
        text.contains(
            "labels (text channels): 1\n  Event: 2 of 4 samples hold a text, 2 distinct: \"start\", \"dump, fast\" (role event)\n"
        ),
        "{text}"
    );

    run_expect(d.path(), &["convert", "lab.csv", "--to", "out.csv"], 0);
    let csv = std::fs::read_to_string(d.path().join("out.csv")).unwrap();
    assert_eq!(
        csv,
        "time [s],p_lift_piston [bar],p_lift_rod [bar],event\n\
         0,100,5,start\n0.02,101,5,\n0.04,102,6,\"dump, fast\"\n0.06,,6,\n"
    );

    run_expect(d.path(), &["convert", "lab.csv", "--to", "out.parquet"], 0);
    let f = std::fs::File::open(d.path().join("out.parquet")).unwrap();
    use polars::prelude::SerReader;
    let df = polars::prelude::ParquetReader::new(f).finish().unwrap();
    let ev = df.column("event").unwrap().str().unwrap();
    let ev: Vec<Option<&str>> = (0..ev.len()).map(|i| ev.get(i)).collect();
    assert_eq!(ev, [Some("start"), None, Some("dump, fast"), None]);
}

#[test]
fn a_text_column_on_a_pressure_role_and_sheet_on_a_csv_are_one_line_errors() {
    let d = tempdir();
    std::fs::write(d.path().join("lab.csv"), LOG).unwrap();
    std::fs::write(
        d.path().join("lab.map.toml"),
        "schema = 1\n[time]\ncolumn = \"Time\"\n[channels]\np_tilt_piston = { column = \"Event\" }\n",
    )
    .unwrap();
    let out = run_expect(d.path(), &["convert", "lab.csv", "--to", "o.csv"], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        e.trim_end().lines().last().unwrap_or_default(),
        "loadercal: lab.csv: channel \"Event\" (p_tilt_piston) is a text (label) column such as \"start\"; the role needs numbers",
        "{e}"
    );
    let out = run_expect(d.path(), &["inspect", "lab.csv", "--sheet", "Log"], 2);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(
        e.contains("lab.csv: --sheet \"Log\": a text log has no sheets or groups"),
        "{e}"
    );
    assert_eq!(e.trim_end().lines().count(), 1, "{e}");
}
