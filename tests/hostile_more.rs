//! More hostile cases (issue 18), checked by `super::run_all` like the first
//! table: the rest of the issue's numbered cases and of the tester's categories
//! (campaign paths with `..`, absolute and missing paths, read-only folders, odd
//! headers, text columns, time that runs backwards or is NaN, `--sheet` where there
//! are no sheets, a scale table naming logs inside `--out`).

use std::path::{Path, PathBuf};

use super::{Case, args, demo, edit, run_all, s};
use crate::util::root;

/// A campaign file `d/<name>` holding `body` after `schema = 1`.
fn campaign(d: &Path, name: &str, body: &str) -> String {
    let f = d.join(name);
    std::fs::write(&f, format!("schema = 1\nsynthetic = true\n{body}")).unwrap();
    s(&f)
}

fn report_of(dir: &Path, campaign: &str) -> Vec<String> {
    args(&["-q", "report", campaign, "--out", &s(&dir.join("out"))])
}

/// `inspect --format json` of `name` written with `text` in `dir`.
fn inspect_text(dir: &Path, name: &str, text: &str) -> Vec<String> {
    std::fs::write(dir.join(name), text).unwrap();
    args(&["inspect", "--format", "json", &s(&dir.join(name))])
}

/// The reference machine copied to `dir/m.toml`, edited by `f`, with a `forces` call.
fn machine_edit(dir: &Path, f: impl FnOnce(&str) -> String) -> Vec<String> {
    let m = dir.join("m.toml");
    std::fs::copy(root().join("calibrations/reference-16t.toml"), &m).unwrap();
    edit(&m, f);
    args(&[
        "--machine",
        &s(&m),
        "forces",
        "--l1ex",
        "0.44",
        "--l2ex",
        "0.37",
    ])
}

/// `payload` on the demo's lift cycle, its CSV rewritten line by line by `f`
/// (line index from 0, the header included).
fn payload_edit(dir: &Path, f: fn(usize, &str) -> String) -> Vec<String> {
    let d = demo(dir);
    let log = d.join("lift-cycle-synthetic.csv");
    edit(&log, |t| {
        t.lines()
            .enumerate()
            .map(|(i, l)| f(i, l) + "\n")
            .collect::<String>()
    });
    args(&["-q", "payload", &s(&log), "--out", &s(&dir.join("p"))])
}

/// Replaces field `col` of a CSV line.
fn field(line: &str, col: usize, value: &str) -> String {
    let mut f: Vec<&str> = line.split(',').collect();
    f[col] = value;
    f.join(",")
}

const MORE: &[Case] = &[
    Case {
        name: "--sheet on a CSV",
        setup: |dir| {
            let d = demo(dir);
            let log = s(&d.join("lift-cycle-synthetic.csv"));
            args(&["inspect", &log, "--sheet", "Log"])
        },
        code: 2,
        says: "lift-cycle-synthetic.csv: --sheet \"Log\": a text log has no sheets or groups",
        outputs: &[],
    },
    Case {
        name: "a machine point with three coordinates",
        setup: |dir| machine_edit(dir, |t| t.replace("O = [0.0, 0.0]", "O = [0.0, 0.0, 0.0]")),
        code: 2,
        says: "m.toml: key `chassis.O` = an array of 3 numbers: expected a point [x, z]",
        outputs: &[],
    },
    Case {
        name: "a machine with mass = 1e308",
        setup: |dir| machine_edit(dir, |t| t.replace("mass = 1300.0", "mass = 1e308")),
        code: 2,
        says: "m.toml: key `bucket.mass` = 1e308",
        outputs: &[],
    },
    Case {
        name: "pile parameters with gravity_m_s2 = 1e308",
        setup: |dir| {
            let p = dir.join("p.toml");
            std::fs::write(&p, "schema = 1\ngravity_m_s2 = 1e308\n").unwrap();
            args(&[
                "-q",
                "pile",
                "--params",
                &s(&p),
                "--out",
                &s(&dir.join("pp")),
            ])
        },
        code: 2,
        says: "p.toml: key `gravity_m_s2` = 1e308: expected a finite number",
        outputs: &[],
    },
    Case {
        name: "a campaign tolerance of NaN",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| {
                t.replace(
                    "compare_models_max_abs_deg = 1e-6",
                    "compare_models_max_abs_deg = nan",
                )
            });
            report_of(dir, &s(&d.join("campaign.toml")))
        },
        code: 2,
        says: "[tolerances] compare_models_max_abs_deg = NaN: expected a number >= 0",
        outputs: &[],
    },
    Case {
        name: "a campaign listing one log twice",
        setup: |dir| {
            let d = demo(dir);
            let c = campaign(
                &d,
                "c.toml",
                "[validate]\nlogs = [\"lift-synthetic.xlsx\", \"lift-synthetic.xlsx\"]\n",
            );
            report_of(dir, &c)
        },
        code: 2,
        says: "\"lift-synthetic.xlsx\" is listed twice",
        outputs: &[],
    },
    Case {
        name: "a campaign naming a missing log",
        setup: |dir| {
            let d = demo(dir);
            let c = campaign(&d, "c.toml", "[validate]\nlogs = [\"missing.xlsx\"]\n");
            report_of(dir, &c)
        },
        code: 2,
        says: "missing.xlsx",
        outputs: &["out"],
    },
    Case {
        name: "[fit_sensors] degree = 4",
        setup: |dir| {
            let d = demo(dir);
            let c = campaign(
                &d,
                "c.toml",
                "[fit_sensors]\nsession = \"sensor-calibration-synthetic.xlsx\"\ndegree = 4\n",
            );
            report_of(dir, &c)
        },
        code: 2,
        says: "degree",
        outputs: &["out"],
    },
    Case {
        name: "campaign paths with `..` and an absolute machine path",
        setup: |dir| {
            let d = demo(dir);
            std::fs::create_dir(d.join("sub")).unwrap();
            let m = s(&d.join("true-machine-synthetic.toml"));
            let c = campaign(
                &d.join("sub"),
                "c.toml",
                &format!(
                    "machine = {m:?}\n[fit_sensors]\nsession = \"../sensor-calibration-synthetic.xlsx\"\n[compare_models]\nn = 5\n"
                ),
            );
            report_of(dir, &c)
        },
        code: 0,
        says: "",
        outputs: &["out"],
    },
    Case {
        name: "report --out a folder holding a log the scale table names",
        setup: |dir| {
            let d = demo(dir);
            std::fs::create_dir(d.join("sub")).unwrap();
            for f in [
                "scale-empty-synthetic.xlsx",
                "scale-empty-synthetic.map.toml",
            ] {
                std::fs::rename(d.join(f), d.join("sub").join(f)).unwrap();
            }
            edit(&d.join("scale-table-synthetic.csv"), |t| {
                t.replace(
                    ",scale-empty-synthetic.xlsx",
                    ",sub/scale-empty-synthetic.xlsx",
                )
            });
            let c = campaign(
                &d,
                "c.toml",
                "[scale_test]\ntable = \"scale-table-synthetic.csv\"\n",
            );
            args(&["-q", "report", &c, "--out", &s(&d.join("sub"))])
        },
        code: 2,
        says: "scale-empty-synthetic.xlsx",
        outputs: &[],
    },
    Case {
        name: "an .ods whose formulas were never calculated",
        setup: |dir| {
            // Time, P = 10 t, and P twice as a formula: cached (office:value) in
            // the rows of t = 1 and 3, never calculated (no value) for t = 2 and 4.
            let f = r#"table:formula="of:=[.B2]*2""#;
            let cell = |v: u32| {
                format!(r#"<table:table-cell office:value-type="float" office:value="{v}"/>"#)
            };
            let text = |s: &str| {
                format!(
                    r#"<table:table-cell office:value-type="string"><text:p>{s}</text:p></table:table-cell>"#
                )
            };
            let mut rows = vec![[text("Time [s]"), text("P [bar]"), text("P2 [bar]")].concat()];
            for t in 1..=4u32 {
                let twice = if t % 2 == 0 {
                    format!("<table:table-cell {f}/>")
                } else {
                    format!(
                        r#"<table:table-cell {f} office:value-type="float" office:value="{}"/>"#,
                        20 * t
                    )
                };
                rows.push([cell(t), cell(10 * t), twice].concat());
            }
            let p = dir.join("f.ods");
            write_ods(&p, &rows);
            args(&["inspect", &s(&p)])
        },
        code: 0,
        says: "f.ods: sheet \"Log\": 2 formula cell(s) without a cached value (never calculated: open and save the file in a spreadsheet program) read as blanks, the first at C3",
        outputs: &[],
    },
    Case {
        name: "convert into a read-only folder",
        setup: |dir| {
            let d = demo(dir);
            let ro = dir.join("ro");
            std::fs::create_dir(&ro).unwrap();
            read_only(&ro);
            let log = s(&d.join("lift-cycle-synthetic.csv"));
            args(&["-q", "convert", &log, "--to", &s(&ro.join("x.csv"))])
        },
        code: 2,
        says: "ro/x.csv': Permission denied (os error 13)",
        outputs: &[],
    },
    Case {
        name: "convert into a folder that is a file",
        setup: |dir| {
            let d = demo(dir);
            std::fs::write(dir.join("f"), "a file").unwrap();
            let log = s(&d.join("lift-cycle-synthetic.csv"));
            args(&["-q", "convert", &log, "--to", &s(&dir.join("f/x.csv"))])
        },
        code: 2,
        says: "f/x.csv",
        outputs: &[],
    },
    Case {
        name: "payload on a log whose time runs backwards",
        setup: |dir| {
            payload_edit(dir, |i, l| {
                if i == 40 {
                    field(l, 0, "0.5")
                } else {
                    l.into()
                }
            })
        },
        code: 2,
        says: "lift-cycle-synthetic.csv: steady-state windows: time goes backwards at sample 40",
        outputs: &["p"],
    },
    Case {
        name: "payload on a log with a NaN time",
        setup: |dir| {
            payload_edit(dir, |i, l| {
                if i == 40 {
                    field(l, 0, "NaN")
                } else {
                    l.into()
                }
            })
        },
        code: 2,
        says: "lift-cycle-synthetic.csv: steady-state windows: the time stamp of sample 40 is blank (empty or NaN",
        outputs: &["p"],
    },
    Case {
        name: "payload on a log whose lift rod channel is all blank",
        setup: |dir| payload_edit(dir, |i, l| if i > 0 { field(l, 4, "") } else { l.into() }),
        code: 2,
        says: "lift-cycle-synthetic.csv: p_lift_rod is blank in every sample",
        outputs: &["p"],
    },
];

/// Writes an .ods (a zip of `mimetype`, the manifest and `content.xml`) of one
/// sheet "Log" whose rows are the XML of their cells.
fn write_ods(path: &Path, rows: &[String]) {
    use std::io::Write;
    let rows: String = (rows.iter())
        .map(|r| format!("<table:table-row>{r}</table:table-row>"))
        .collect();
    let content = format!(
        r#"<?xml version="1.0" encoding="UTF-8"?><office:document-content xmlns:office="urn:oasis:names:tc:opendocument:xmlns:office:1.0" xmlns:table="urn:oasis:names:tc:opendocument:xmlns:table:1.0" xmlns:text="urn:oasis:names:tc:opendocument:xmlns:text:1.0" office:version="1.2"><office:body><office:spreadsheet><table:table table:name="Log">{rows}</table:table></office:spreadsheet></office:body></office:document-content>"#
    );
    let manifest = r#"<?xml version="1.0" encoding="UTF-8"?><manifest:manifest xmlns:manifest="urn:oasis:names:tc:opendocument:xmlns:manifest:1.0" manifest:version="1.2"><manifest:file-entry manifest:full-path="/" manifest:media-type="application/vnd.oasis.opendocument.spreadsheet"/></manifest:manifest>"#;
    let mut z = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, body) in [
        ("mimetype", "application/vnd.oasis.opendocument.spreadsheet"),
        ("META-INF/manifest.xml", manifest),
        ("content.xml", content.as_str()),
    ] {
        z.start_file(name, zip::write::SimpleFileOptions::default())
            .unwrap();
        z.write_all(body.as_bytes()).unwrap();
    }
    std::fs::write(path, z.finish().unwrap().into_inner()).unwrap();
}

/// Makes `dir` read-only (mode 555).
fn read_only(dir: &Path) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(dir, std::fs::Permissions::from_mode(0o555)).unwrap();
}

/// Whether this process ignores file permissions (root): a read-only folder then
/// binds only a process that drops root.
fn permissions_bind() -> bool {
    let tmp = crate::util::tempdir();
    let ro = tmp.path().join("ro");
    std::fs::create_dir(&ro).unwrap();
    read_only(&ro);
    std::fs::write(ro.join("x"), "x").is_err()
}

/// The command line that runs the binary as the unprivileged user `nobody` (uid
/// and gid 65534, no supplementary groups), for a process running as root:
/// util-linux's `setpriv` (Debian's essential `util-linux` package), then the
/// binary. If `nobody` cannot run the binary where it is (a checkout under a
/// private home folder), a copy in `bin_dir` (opened to others) is run. Checked by
/// running `--version` through it; None if privileges cannot be dropped.
fn unprivileged(bin_dir: &Path) -> Option<Vec<String>> {
    use std::os::unix::fs::PermissionsExt;
    let setpriv = [
        "setpriv",
        "--reuid=65534",
        "--regid=65534",
        "--clear-groups",
    ];
    let runs = |bin: &Path| {
        std::process::Command::new(setpriv[0])
            .args(&setpriv[1..])
            .arg(bin)
            .arg("--version")
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let built = PathBuf::from(super::binary().get_program());
    let bin = if runs(&built) {
        built
    } else {
        let open = std::fs::Permissions::from_mode(0o755);
        std::fs::set_permissions(bin_dir, open.clone()).ok()?;
        let copy = bin_dir.join("loadercal");
        std::fs::copy(&built, &copy).ok()?;
        std::fs::set_permissions(&copy, open).ok()?;
        runs(&copy).then_some(copy)?
    };
    let mut cmd: Vec<String> = setpriv.iter().map(|a| a.to_string()).collect();
    cmd.push(s(&bin));
    Some(cmd)
}

#[test]
fn more_hostile_cases_fail_cleanly() {
    run_all(MORE, |c| c.name.contains("read-only"));
}

/// The read-only folder case binds only a process without root's override, so as
/// root (CI runs as root) it runs as `nobody` through `setpriv`. Skipped only
/// outside CI when privileges cannot be dropped; under CI (`CI` set) that fails.
#[test]
fn read_only_folder_cases_fail_cleanly_as_an_unprivileged_user() {
    let bin_dir = crate::util::tempdir();
    let wrap = if permissions_bind() {
        Vec::new()
    } else if let Some(w) = unprivileged(bin_dir.path()) {
        w
    } else {
        assert!(
            std::env::var_os("CI").is_none(),
            "CI: running as root and `setpriv --reuid=65534` cannot run loadercal, so the read-only folder case cannot run"
        );
        eprintln!(
            "hostile: the read-only folder case is skipped (root, and setpriv cannot drop privileges)"
        );
        return;
    };
    let cases: Vec<&Case> = MORE
        .iter()
        .filter(|c| c.name.contains("read-only") && super::selected(c.name))
        .collect();
    for c in cases {
        super::run_case_as(c, &wrap);
    }
}

/// `inspect --format json` of a CSV written in a fresh folder: the channels' and
/// then the label channels' (name, unit), after the same checks as a table case (exit 0, inputs unchanged).
fn channels_of(name: &str, text: &str) -> Vec<(String, String)> {
    let tmp = crate::util::tempdir();
    let argv = inspect_text(tmp.path(), name, text);
    let out = super::binary()
        .current_dir(tmp.path())
        .args(&argv)
        .output()
        .expect("loadercal runs");
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{name}: {stderr}");
    assert_eq!(
        std::fs::read_to_string(tmp.path().join(name)).unwrap(),
        text
    );
    let js: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let labels = js["labels"].as_array().cloned().unwrap_or_default();
    js["channels"]
        .as_array()
        .unwrap()
        .iter()
        .chain(labels.iter())
        .map(|c| {
            let s = |k: &str| c[k].as_str().unwrap_or("").to_string();
            (s("name"), s("unit"))
        })
        .collect()
}

/// Issue case 7: three headers `P [bar]` became `P [bar]`, `P [bar] 1`, `P [bar] 1`
/// and lost their unit; each must keep bar and get its own name.
#[test]
fn three_duplicate_headers_keep_their_unit_and_get_distinct_names() {
    let ch = channels_of("p.csv", "t [s],P [bar],P [bar],P [bar]\n0,1,2,3\n1,1,2,3\n");
    assert_eq!(ch.len(), 4, "{ch:?}");
    let names: std::collections::BTreeSet<&str> = ch.iter().map(|c| c.0.as_str()).collect();
    assert_eq!(names.len(), 4, "distinct names: {ch:?}");
    assert!(ch[1..].iter().all(|c| c.1 == "bar"), "units kept: {ch:?}");
}

/// Issue case 8: an `Event` text column (lab logs have one) must not make the log
/// unreadable; it is kept as a label channel that inspect lists.
#[test]
fn a_text_event_column_is_listed_as_a_label_channel() {
    let ch = channels_of(
        "e.csv",
        "t [s],p [bar],Event\n0,1,\n1,2,\"dump, fast\"\n2,3,carry load\n3,4,\n",
    );
    assert!(ch.iter().any(|c| c.0 == "Event"), "{ch:?}");
    assert!(ch.iter().any(|c| c.0 == "p [bar]" || c.0 == "p"), "{ch:?}");
}
