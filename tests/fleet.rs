//! The fleet path: `synth --fleet` -> `batch` -> `fleet`, on a small SYNTHETIC fleet
//! (2 machines x 2 days x 1 log of 2 loading cycles at 50 Hz). Checks what issue 19's
//! "Done when" asks: the lifts are the payload command's cycles, log by log; two
//! shards write byte-identical parts to one run; a batch killed between a log's parts
//! and its commit marker re-runs to the same dataset; new parameters replace a log's
//! parts; a bad log is a `logs` row with its error and exit 2; and an engine that is
//! not loadercal (DuckDB or PyArrow, Python) reads the same lift count and tonnes.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use crate::util::{json, run_expect, tempdir};

use super::report::tree;

/// A small fleet in `dir/fleet`; returns the manifest's path.
fn fleet(dir: &Path) -> PathBuf {
    let out = dir.join("fleet");
    let o = out.to_str().unwrap();
    run_expect(
        dir,
        &[
            "synth",
            "--fleet",
            "2",
            "--days",
            "2",
            "--logs-per-day",
            "1",
            "--cycles-per-log",
            "2",
            "--out",
            o,
        ],
        0,
    );
    out.join("manifest.toml")
}

fn batch(dir: &Path, manifest: &Path, ds: &str, extra: &[&str], status: i32) -> serde_json::Value {
    let mut args = vec![
        "batch",
        manifest.to_str().unwrap(),
        "--out",
        ds,
        "--format",
        "json",
        "-q",
    ];
    args.extend_from_slice(extra);
    json(&run_expect(dir, &args, status))
}

fn parts(tree: &BTreeMap<String, Vec<u8>>, table: &str) -> usize {
    tree.keys()
        .filter(|k| k.starts_with(&format!("{table}/")))
        .count()
}

#[test]
fn lifts_are_the_payload_cycles_of_each_log_and_fleet_counts_them() {
    let dir = tempdir();
    let man = fleet(dir.path());
    let b = batch(dir.path(), &man, "ds", &[], 0);
    assert_eq!(b["logs"], 4);
    assert_eq!(b["weighed"], 4);
    let fl = man.parent().unwrap();
    let mut total = 0;
    for o in b["outcomes"].as_array().unwrap() {
        let rel = o["log_path"].as_str().unwrap();
        let id = rel.split('/').next().unwrap();
        let machine = fl.join(format!("machines/{id}/machine.toml"));
        let map = fl.join(format!("machines/{id}/channels.map.toml"));
        let p = json(&run_expect(
            dir.path(),
            &[
                "--machine",
                machine.to_str().unwrap(),
                "payload",
                fl.join(rel).to_str().unwrap(),
                "--map",
                map.to_str().unwrap(),
                "--out",
                "payload-out",
                "--format",
                "json",
                "-q",
            ],
            0,
        ));
        // The same pipeline: the batch's lifts of the log are payload's weighed cycles.
        assert_eq!(o["lifts"], p["cycle_count"], "{rel}");
        let kg: f64 = p["cycles"]
            .as_array()
            .unwrap()
            .iter()
            .map(|c| c["payload_kg"].as_f64().unwrap())
            .sum();
        assert!(
            (o["total_kg"].as_f64().unwrap() - kg).abs() < 1e-6,
            "{rel}: {} vs {kg}",
            o["total_kg"]
        );
        total += p["cycle_count"].as_u64().unwrap();
    }
    // Each log has 2 cycles with loads above the cycle finder's 100 kg... or fewer when
    // a draw falls below it; the batch must find what payload finds, and some.
    assert!(total >= 4, "{total} lifts");
    let f = json(&run_expect(
        dir.path(),
        &["fleet", "ds", "--out", "rep", "--format", "json", "-q"],
        0,
    ));
    assert_eq!(f["lifts"].as_u64(), Some(total));
    assert_eq!(f["logs"], 4);
    // Every ticket (one per log, 60 s after its last dump) matches that log's truck.
    assert_eq!(f["tickets"].as_array().unwrap().len(), 4);
    assert!(
        f["tickets"]
            .as_array()
            .unwrap()
            .iter()
            .all(|t| t["truck"] == 1)
    );
    // A machine filter pushed down to the partitions reads only that machine's rows.
    let one = json(&run_expect(
        dir.path(),
        &[
            "fleet",
            "ds",
            "--machine-id",
            "SYN-WL-002",
            "--from",
            "2025-06-03",
            "--out",
            "rep2",
            "--format",
            "json",
            "-q",
        ],
        0,
    ));
    assert_eq!(one["logs"], 1);
    assert!(
        one["days"]
            .as_array()
            .unwrap()
            .iter()
            .all(|d| d["machine_id"] == "SYN-WL-002" && d["date"] == "2025-06-03")
    );
}

#[test]
fn two_shards_write_the_same_parts_as_one_run_and_a_rerun_changes_nothing() {
    let dir = tempdir();
    let man = fleet(dir.path());
    batch(dir.path(), &man, "one", &[], 0);
    let a = batch(dir.path(), &man, "two", &["--shard", "1/2"], 0);
    let b = batch(dir.path(), &man, "two", &["--shard", "2/2"], 0);
    assert_eq!(a["logs"].as_u64().unwrap() + b["logs"].as_u64().unwrap(), 4);
    let one = tree(&dir.path().join("one"));
    assert_eq!(parts(&one, "lifts"), 4);
    assert_eq!(parts(&one, "logs"), 4);
    // Byte-identical parts, names included: the same lifts rows in the same files.
    assert!(
        one == tree(&dir.path().join("two")),
        "the sharded dataset differs"
    );
    let again = batch(dir.path(), &man, "one", &[], 0);
    assert_eq!(again["unchanged"], 4);
    assert!(one == tree(&dir.path().join("one")));
}

#[test]
fn a_killed_batch_reruns_to_the_same_dataset_and_new_parameters_replace_parts() {
    let dir = tempdir();
    let man = fleet(dir.path());
    batch(dir.path(), &man, "ds", &[], 0);
    let ds = dir.path().join("ds");
    let before = tree(&ds);
    // A kill after a log's lifts and trucks parts, before its logs part: remove one
    // commit marker, and leave a stale lifts part a killed run of other parameters made.
    let marker = before
        .keys()
        .find(|k| k.starts_with("logs/"))
        .unwrap()
        .clone();
    std::fs::remove_file(ds.join(&marker)).unwrap();
    let lifts = before
        .keys()
        .find(|k| k.starts_with("lifts/"))
        .unwrap()
        .clone();
    let stale = ds
        .join(&lifts)
        .with_file_name(format!("part-{}.parquet", "0".repeat(64)));
    std::fs::copy(ds.join(&lifts), &stale).unwrap();
    let r = batch(dir.path(), &man, "ds", &[], 0);
    assert_eq!(
        (r["weighed"].as_u64(), r["unchanged"].as_u64()),
        (Some(1), Some(3))
    );
    assert!(
        before == tree(&ds),
        "the re-run dataset differs from the first run's"
    );
    // New parameters: every log's parts are replaced, none stays beside them.
    let r = batch(dir.path(), &man, "ds", &["--truck-gap-s", "1"], 0);
    assert_eq!(r["weighed"], 4);
    let after = tree(&ds);
    for t in ["lifts", "trucks", "logs"] {
        assert_eq!(parts(&after, t), 4, "{t}");
    }
    assert!(
        after
            .keys()
            .all(|k| !before.contains_key(k) || k.starts_with("scale_tickets/"))
    );
}

#[test]
fn a_bad_log_is_a_logs_row_with_its_error_and_exit_2() {
    let dir = tempdir();
    let man = fleet(dir.path());
    let bad = man
        .parent()
        .unwrap()
        .join("SYN-WL-001/2025-06-02/shift-9-synthetic.tdms");
    std::fs::write(&bad, b"not a TDMS file").unwrap();
    let r = batch(dir.path(), &man, "ds", &[], 2);
    assert_eq!(
        (r["weighed"].as_u64(), r["failed"].as_u64()),
        (Some(4), Some(1))
    );
    let failed = r["outcomes"]
        .as_array()
        .unwrap()
        .iter()
        .find(|o| o["status"] == "failed")
        .unwrap();
    assert_eq!(
        failed["log_path"],
        "SYN-WL-001/2025-06-02/shift-9-synthetic.tdms"
    );
    assert!(
        failed["error"]
            .as_str()
            .unwrap()
            .contains("shift-9-synthetic.tdms"),
        "{failed}"
    );
    // Recorded in `logs` (dated by its folder), so a re-run skips it and still exits 2.
    let f = json(&run_expect(
        dir.path(),
        &["fleet", "ds", "--out", "rep", "--format", "json", "-q"],
        0,
    ));
    assert_eq!(
        (f["logs"].as_u64(), f["failed_logs"].as_u64()),
        (Some(5), Some(1))
    );
    let r = batch(dir.path(), &man, "ds", &[], 2);
    assert_eq!(r["unchanged"], 5);
}

/// A Python engine that reads Parquet: DuckDB first, then PyArrow.
const READ_PY: &str = r#"
import sys
ds = sys.argv[1]
try:
    import duckdb
    n, kg = duckdb.sql(f"select count(*), sum(payload_kg) from read_parquet('{ds}/lifts/**/*.parquet', hive_partitioning=true)").fetchall()[0]
    print("duckdb", n, kg)
except ImportError:
    import pyarrow.dataset as pads
    t = pads.dataset(f"{ds}/lifts", format="parquet", partitioning="hive").to_table()
    print("pyarrow", t.num_rows, sum(v for v in t.column("payload_kg").to_pylist() if v is not None))
"#;

#[test]
fn another_engine_reads_the_same_lift_count_and_tonnes() {
    let have = std::process::Command::new("python3")
        .args(["-c", "import importlib.util as u, sys; sys.exit(0 if (u.find_spec('duckdb') or u.find_spec('pyarrow')) else 1)"])
        .status()
        .is_ok_and(|s| s.success());
    if !have {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: .ci/run must install duckdb or pyarrow (pip)"
        );
        eprintln!("skipped: neither duckdb nor pyarrow is installed for python3");
        return;
    }
    let dir = tempdir();
    let man = fleet(dir.path());
    batch(dir.path(), &man, "ds", &[], 0);
    let f = json(&run_expect(
        dir.path(),
        &["fleet", "ds", "--out", "rep", "--format", "json", "-q"],
        0,
    ));
    let out = std::process::Command::new("python3")
        .args(["-c", READ_PY, dir.path().join("ds").to_str().unwrap()])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let v: Vec<&str> = text.split_whitespace().collect();
    assert_eq!(v[1].parse::<u64>().ok(), f["lifts"].as_u64(), "{text}");
    let tonnes = v[2].parse::<f64>().unwrap() / 1000.0;
    assert!(
        (tonnes - f["tonnes"].as_f64().unwrap()).abs() < 1e-9,
        "{text} vs {}",
        f["tonnes"]
    );
}

/// The CSV form of the small fleet's `manifest.toml` (synth writes the TOML one): one
/// row per machine, its logs a glob, its machine file and map on the row.
fn csv_manifest(manifest: &Path) -> PathBuf {
    let mut s = String::from(
        "# SYNTHETIC fleet manifest, CSV form of manifest.toml\nmachine_id,log,machine,map,calibration,dynamics,scale_tickets\n",
    );
    for id in ["SYN-WL-001", "SYN-WL-002"] {
        s += &format!(
            "{id},{id}/*/*.tdms,machines/{id}/machine.toml,machines/{id}/channels.map.toml,,,scale_tickets-synthetic.csv\n"
        );
    }
    let p = manifest.with_file_name("manifest.csv");
    std::fs::write(&p, s).unwrap();
    p
}

#[test]
fn a_csv_manifest_writes_the_same_dataset_as_the_toml_one() {
    // The same machines, files and logs: the same parts byte for byte (part names are
    // hashes of the inputs and the parameters' file bytes, not of the manifest).
    let dir = tempdir();
    let man = fleet(dir.path());
    let csv = csv_manifest(&man);
    let a = batch(dir.path(), &man, "from-toml", &[], 0);
    let b = batch(dir.path(), &csv, "from-csv", &[], 0);
    assert_eq!(
        (a["weighed"].as_u64(), b["weighed"].as_u64()),
        (Some(4), Some(4))
    );
    let (t, c) = (
        tree(&dir.path().join("from-toml")),
        tree(&dir.path().join("from-csv")),
    );
    for table in ["lifts", "trucks", "logs", "scale_tickets"] {
        assert!(parts(&t, table) > 0, "{table}");
    }
    assert!(
        t == c,
        "the CSV manifest's dataset differs from the TOML one's"
    );
}

#[test]
fn no_progress_bar_without_a_terminal_or_with_q() {
    // stderr is a pipe here: only the one summary line, no bar (no carriage return,
    // no "[===" bar); with -q not even that line.
    let dir = tempdir();
    let man = fleet(dir.path());
    let m = man.to_str().unwrap();
    let out = run_expect(dir.path(), &["batch", m, "--out", "ds"], 0);
    let e = String::from_utf8_lossy(&out.stderr);
    assert!(!e.contains('\r') && !e.contains("batch ["), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(
        e.starts_with("loadercal: batch: 4 logs,") && e.contains("logs/s"),
        "{e}"
    );
    let out = run_expect(dir.path(), &["batch", m, "--out", "ds2", "-q"], 0);
    assert!(
        out.stderr.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_terminal_shows_the_progress_bar_with_logs_and_mb_per_second() {
    // util-linux `script` runs the batch on a pseudo-terminal; skipped where it is missing.
    let have = std::process::Command::new("script")
        .arg("--version")
        .output()
        .is_ok_and(|o| o.status.success());
    if !have {
        eprintln!("skipped: no `script` (util-linux) to run a pseudo-terminal");
        return;
    }
    let dir = tempdir();
    let man = fleet(dir.path());
    let cmd = format!(
        "{} batch {} --out {}",
        env!("CARGO_BIN_EXE_loadercal"),
        man.display(),
        dir.path().join("ds").display()
    );
    let out = std::process::Command::new("script")
        .args(["-qec", &cmd, "/dev/null"])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{out:?}");
    let tty = String::from_utf8_lossy(&out.stdout);
    // The bar's line: "batch [====>  ] 2/4 logs 12.3 logs/s, 1.2 MB/s".
    assert!(tty.contains("batch ["), "{tty}");
    assert!(tty.contains("/4 logs") && tty.contains("MB/s"), "{tty}");
}

/// (log_path, lift, payload_kg, method) of every `lifts` row of a dataset, sorted.
fn lift_rows(ds: &Path) -> Vec<(String, i64, f64, String)> {
    use polars::prelude::SerReader;
    let mut rows = Vec::new();
    for (rel, _) in tree(&ds.join("lifts")) {
        let f = std::fs::File::open(ds.join("lifts").join(&rel)).unwrap();
        let df = polars::prelude::ParquetReader::new(f).finish().unwrap();
        let path = df.column("log_path").unwrap().str().unwrap().clone();
        let lift = df.column("lift").unwrap().i64().unwrap().clone();
        let kg = df.column("payload_kg").unwrap().f64().unwrap().clone();
        let method = df.column("method").unwrap().str().unwrap().clone();
        for i in 0..df.height() {
            rows.push((
                path.get(i).unwrap().to_string(),
                lift.get(i).unwrap(),
                kg.get(i).unwrap(),
                method.get(i).unwrap().to_string(),
            ));
        }
    }
    rows.sort_by(|a, b| (&a.0, a.1).cmp(&(&b.0, b.1)));
    rows
}

#[test]
fn in_motion_batch_lifts_are_payload_dynamics_lifts_of_each_log() {
    // The demo's SYNTHETIC dynamic campaign: fit-dynamics on its calibration lifts,
    // then a manifest of one machine with that dynamics file over two of its logs (the
    // 12-lift loading log and a 3000 kg calibration lift). Every weighed lift of the
    // batch must be payload --dynamics's lift of the same number with the same mass,
    // log by log, and no other (the same pipeline, analysis::lifts).
    let dir = tempdir();
    let demo = crate::util::root().join("data/demo");
    let fl = dir.path().join("dynfleet");
    let day = fl.join("DYN-1/2025-06-02");
    std::fs::create_dir_all(&day).unwrap();
    let logs = ["dyn-loading-synthetic", "dyn-cal-3000kg-5s-synthetic"];
    for stem in logs {
        for ext in ["csv", "map.toml"] {
            let name = format!("{stem}.{ext}");
            std::fs::copy(demo.join("dynamics").join(&name), day.join(&name)).unwrap();
        }
    }
    let machine = demo.join("true-machine-synthetic.toml");
    std::fs::copy(&machine, fl.join("machine.toml")).unwrap();
    let machine = fl.join("machine.toml");
    run_expect(
        dir.path(),
        &[
            "--machine",
            machine.to_str().unwrap(),
            "fit-dynamics",
            demo.join("dynamics/dynamics-calibration-synthetic.csv")
                .to_str()
                .unwrap(),
            "--out",
            fl.join("dynamics.toml").to_str().unwrap(),
            "-q",
        ],
        0,
    );
    std::fs::write(
        fl.join("manifest.csv"),
        "machine_id,log,machine,dynamics\nDYN-1,,machine.toml,dynamics.toml\n",
    )
    .unwrap();
    let b = batch(dir.path(), &fl.join("manifest.csv"), "ds", &[], 0);
    assert_eq!(b["weighed"], 2, "{b}");
    let rows = lift_rows(&dir.path().join("ds"));
    assert!(rows.iter().all(|r| r.3 == "in_motion"), "{rows:?}");
    let mut expected = 0;
    for stem in logs {
        let rel = format!("DYN-1/2025-06-02/{stem}.csv");
        let p = json(&run_expect(
            dir.path(),
            &[
                "--machine",
                machine.to_str().unwrap(),
                "payload",
                fl.join(&rel).to_str().unwrap(),
                "--dynamics",
                fl.join("dynamics.toml").to_str().unwrap(),
                "--out",
                "payload-out",
                "--format",
                "json",
                "-q",
            ],
            0,
        ));
        let want: Vec<(i64, f64)> = p["lifts"]
            .as_array()
            .unwrap()
            .iter()
            .enumerate()
            .filter_map(|(k, l)| l["payload_kg"].as_f64().map(|kg| (k as i64 + 1, kg)))
            .collect();
        let got: Vec<(i64, f64)> = rows
            .iter()
            .filter(|r| r.0 == rel)
            .map(|r| (r.1, r.2))
            .collect();
        assert_eq!(got.len(), want.len(), "{rel}: {got:?} vs {want:?}");
        for ((gl, gkg), (wl, wkg)) in got.iter().zip(&want) {
            assert_eq!(gl, wl, "{rel}");
            assert!(
                (gkg - wkg).abs() < 1e-9,
                "{rel} lift {gl}: {gkg} vs {wkg} kg"
            );
        }
        expected += want.len();
    }
    // The loading log holds 12 lifts (its truth); at least those are weighed.
    assert_eq!(rows.len(), expected);
    assert!(expected >= 12, "{expected} lifts");
}

#[test]
fn the_drift_warning_fires_on_the_drifting_machine_only() {
    // synth's fleet truth names the machine whose lift piston sensor drifts (the last
    // one); a pressure that reads high reads as a heavier empty bucket, so its empty
    // level must rise over the days, beyond its uncertainty (the warning), and the
    // machines without a drift must not warn.
    let dir = tempdir();
    let out = dir.path().join("fleet");
    run_expect(
        dir.path(),
        &[
            "synth",
            "--fleet",
            "3",
            "--days",
            "5",
            "--logs-per-day",
            "2",
            "--cycles-per-log",
            "2",
            "--out",
            out.to_str().unwrap(),
        ],
        0,
    );
    let truth: toml::Table =
        toml::from_str(&std::fs::read_to_string(out.join("fleet-truth-synthetic.toml")).unwrap())
            .unwrap();
    let drifting: Vec<String> = truth["machine"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|m| {
            // toml writes a drift of 0.0 as the integer 0.
            let v = &m["lift_piston_drift_bar_per_day"];
            v.as_float().or(v.as_integer().map(|i| i as f64)) != Some(0.0)
        })
        .map(|m| m["machine_id"].as_str().unwrap().to_string())
        .collect();
    assert_eq!(drifting, ["SYN-WL-003"]);
    batch(dir.path(), &out.join("manifest.toml"), "ds", &[], 0);
    let f = json(&run_expect(
        dir.path(),
        &["fleet", "ds", "--out", "rep", "--format", "json", "-q"],
        0,
    ));
    let drift = f["drift"].as_array().unwrap();
    assert_eq!(drift.len(), 3);
    for d in drift {
        let id = d["machine_id"].as_str().unwrap();
        let (c, u) = (
            d["change_kg"].as_f64().unwrap(),
            d["change_u_kg"].as_f64().unwrap(),
        );
        if drifting.iter().any(|m| m == id) {
            assert!(d["warning"].is_string(), "{id}: {d}");
            assert!(c > 0.0, "{id}: the empty level fell by {c} kg");
        } else {
            assert!(d["warning"].is_null(), "{id}: {d}");
            assert!(c.abs() < 3.2 * u, "{id}: {c} +- {u} kg");
        }
    }
}

/// `batch --samples`: every log's `samples` part holds as many rows as its `logs` row
/// says, every column has its unit, and the per-sample payload is the payload
/// command's own per-sample column for that log (the same pipeline, written twice:
/// Parquet doubles here vs payload.csv's shortest round-trip decimals, so equal bits).
#[test]
fn the_samples_table_is_every_sample_as_the_payload_command_weighs_it() {
    use polars::prelude::SerReader;
    let dir = tempdir();
    let man = fleet(dir.path());
    let b = batch(dir.path(), &man, "ds", &["--samples"], 0);
    assert_eq!(b["weighed"], 4);
    let ds = dir.path().join("ds");
    let read = |table: &str, rel: &str| {
        let f = std::fs::File::open(ds.join(table).join(rel)).unwrap();
        polars::prelude::ParquetReader::new(f).finish().unwrap()
    };
    let fl = man.parent().unwrap();
    let logs = tree(&ds.join("logs"));
    assert_eq!(logs.len(), 4);
    assert_eq!(tree(&ds.join("samples")).len(), 4);
    let mut checked = 0;
    for (rel, _) in logs {
        let row = read("logs", &rel);
        let n = row
            .column("samples")
            .unwrap()
            .i64()
            .unwrap()
            .get(0)
            .unwrap();
        let log = row
            .column("log_path")
            .unwrap()
            .str()
            .unwrap()
            .get(0)
            .unwrap()
            .to_string();
        let s = read("samples", &rel);
        assert_eq!(s.height() as i64, n, "{log}");
        let kv = loadercal::fleet::parquet::key_values(&ds.join("samples").join(&rel)).unwrap();
        let units = &kv.iter().find(|(k, _)| k == "loadercal:units").unwrap().1;
        let units: serde_json::Value = serde_json::from_str(units).unwrap();
        for (c, u) in [
            ("time_s", "s"),
            ("l1ex_m", "m"),
            ("p_lift_piston_bar", "bar"),
            ("lift_force_total_n", "N"),
            ("payload_kg", "kg"),
        ] {
            assert_eq!(units[c], u, "{log}: {c}");
        }
        let id = log.split('/').next().unwrap();
        let out = format!("p-{checked}");
        run_expect(
            dir.path(),
            &[
                "--machine",
                fl.join(format!("machines/{id}/machine.toml"))
                    .to_str()
                    .unwrap(),
                "payload",
                fl.join(&log).to_str().unwrap(),
                "--map",
                fl.join(format!("machines/{id}/channels.map.toml"))
                    .to_str()
                    .unwrap(),
                "--out",
                &out,
                "-q",
            ],
            0,
        );
        let csv = std::fs::read_to_string(dir.path().join(&out).join("payload.csv")).unwrap();
        let mut lines = csv.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = head.iter().position(|h| *h == "payload [kg]").unwrap();
        let tcol = head.iter().position(|h| *h == "time [s]").unwrap();
        let want: Vec<(Option<f64>, Option<f64>)> = lines
            .map(|l| {
                let f: Vec<&str> = l.split(',').collect();
                (f[tcol].parse().ok(), f[col].parse().ok())
            })
            .collect();
        let kg = s.column("payload_kg").unwrap().f64().unwrap().clone();
        let t = s.column("time_s").unwrap().f64().unwrap().clone();
        assert_eq!(want.len(), s.height(), "{log}");
        for (i, (wt, wk)) in want.iter().enumerate() {
            assert_eq!((t.get(i), kg.get(i)), (*wt, *wk), "{log}: sample {i}");
        }
        // A static batch weighs at the carry: some samples carry a payload.
        assert!(
            (0..kg.len()).any(|i| kg.get(i).is_some_and(|v| v > 100.0)),
            "{log}"
        );
        checked += 1;
    }
    assert_eq!(checked, 4);
}
