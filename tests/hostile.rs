//! Hostile and odd inputs (issue 18), table-driven. Each case builds its fixtures
//! in a fresh folder (a copy of the SYNTHETIC demo campaign under `d/`, plus what
//! the case makes), runs the binary once and asserts: the exit status; a message
//! line on stderr naming the offending thing, at most 300 characters, none of its
//! quoted runs over 80 characters; no panic; every file that existed before is
//! byte-identical afterwards (unless the case lists it as an output); nothing new
//! outside the case's outputs and the folders its `--out`/`--to`/`--report-dir`
//! name; no temporary file left anywhere in the folder. The 60 s timeout is hang
//! detection only: `scripts/hostile-times.sh` runs every case with the release
//! binary (`LOADERCAL_BIN`) and prints each one's wall time.
//!
//! `HOSTILE_CASE=text` runs only the cases whose name holds `text`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::util::root;

#[path = "hostile_more.rs"]
mod more;

/// One hostile case.
struct Case {
    name: &'static str,
    /// Makes the fixtures under the folder (the demo is in `d/`) and returns the
    /// arguments.
    setup: fn(&Path) -> Vec<String>,
    /// The exit status expected.
    code: i32,
    /// Text that a line of stderr must hold (the offending file, value or key).
    says: &'static str,
    /// Files (relative to the folder) the run may change or replace.
    outputs: &'static [&'static str],
}

/// Copies the demo campaign to `dir/d`.
fn demo(dir: &Path) -> PathBuf {
    let d = dir.join("d");
    copy_dir(&root().join("data/demo"), &d);
    d
}

fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            copy_dir(&p, &to.join(e.file_name()));
        } else {
            std::fs::copy(&p, to.join(e.file_name())).unwrap();
        }
    }
}

/// Every file under `dir` (following symlinks to files): relative path -> bytes.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    let mut out = BTreeMap::new();
    walk(dir, &mut |p| {
        let meta = std::fs::metadata(p);
        if meta.map(|m| m.is_file()).unwrap_or(false) {
            let rel = p.strip_prefix(dir).unwrap().to_path_buf();
            out.insert(rel, std::fs::read(p).unwrap_or_default());
        }
    });
    out
}

fn walk(dir: &Path, f: &mut dyn FnMut(&Path)) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let t = e.file_type().unwrap();
        if t.is_dir() {
            walk(&p, f);
        } else {
            f(&p);
        }
    }
}

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn args(list: &[&str]) -> Vec<String> {
    list.iter().map(|a| a.to_string()).collect()
}

/// The binary under test: `LOADERCAL_BIN` (e.g. the release build, for
/// `scripts/hostile-times.sh`), else the one cargo built for these tests.
pub(crate) fn binary() -> assert_cmd::Command {
    match std::env::var_os("LOADERCAL_BIN") {
        Some(b) => assert_cmd::Command::new(b),
        None => crate::util::bin(),
    }
}

/// Whether `HOSTILE_CASE` (unset: every case) selects the case `name`.
fn selected(name: &str) -> bool {
    std::env::var("HOSTILE_CASE").map_or(true, |f| name.contains(&f))
}

/// Every run of text between double quotes in `line` is at most 80 characters.
fn quotes_short(line: &str) -> bool {
    line.split('"')
        .skip(1)
        .step_by(2)
        .all(|q| q.chars().count() <= 80)
}

/// The folders a run may write into: the values of `--out`, `--to`, `--report-dir`.
fn output_args(argv: &[String]) -> Vec<PathBuf> {
    argv.windows(2)
        .filter(|w| matches!(w[0].as_str(), "--out" | "--to" | "--report-dir"))
        .map(|w| PathBuf::from(&w[1]))
        .collect()
}

/// Runs every case of `cases` selected by `HOSTILE_CASE` and not `skip`ped, then
/// fails naming every case that failed (not only the first).
fn run_all(cases: &[Case], skip: impl Fn(&Case) -> bool) {
    let failed: Vec<String> = cases
        .iter()
        .filter(|c| selected(c.name) && !skip(c))
        .filter_map(|c| {
            std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| run_case(c)))
                .err()
                .map(|_| c.name.to_string())
        })
        .collect();
    assert!(failed.is_empty(), "failed hostile cases: {failed:#?}");
}

fn run_case(c: &Case) {
    run_case_as(c, &[]);
}

/// Runs the case through `wrap` (a command line that starts the binary, e.g.
/// `setpriv` dropping root, then the binary's path; the case's arguments are
/// appended), or the binary directly when `wrap` is empty. The case's folder is
/// opened to other users (mode 755) when wrapped, as a temporary folder is private
/// to its creator.
fn run_case_as(c: &Case, wrap: &[String]) {
    let tmp = crate::util::tempdir();
    let dir = tmp.path();
    let argv = (c.setup)(dir);
    let before = snapshot(dir);
    let mut cmd = match wrap.split_first() {
        None => binary(),
        Some((program, rest)) => {
            #[cfg(unix)]
            {
                use std::os::unix::fs::PermissionsExt;
                let open = std::fs::Permissions::from_mode(0o755);
                std::fs::set_permissions(dir, open).unwrap();
            }
            let mut w = assert_cmd::Command::new(program);
            w.args(rest);
            w
        }
    };
    let started = std::time::Instant::now();
    let out = cmd
        .current_dir(dir)
        .args(&argv)
        .timeout(Duration::from_secs(60))
        .output()
        .expect("loadercal runs");
    // For scripts/hostile-times.sh (shown with --nocapture); not asserted.
    eprintln!(
        "hostile case {:>7.2} s  {}",
        started.elapsed().as_secs_f64(),
        c.name
    );
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let show = || {
        format!(
            "case `{}`: loadercal {}\nstatus {:?}\n--- stderr\n{stderr}",
            c.name,
            argv.join(" "),
            out.status.code(),
        )
    };
    assert_eq!(out.status.code(), Some(c.code), "{}", show());
    assert!(!stderr.contains("panicked"), "{}", show());
    if !c.says.is_empty() {
        let line = stderr.lines().find(|l| l.contains(c.says));
        assert!(line.is_some(), "no line says `{}`: {}", c.says, show());
        assert!(line.unwrap().len() <= 300, "a long message: {}", show());
        assert!(quotes_short(line.unwrap()), "a long quote: {}", show());
    }
    assert!(stderr.lines().count() <= 20, "a long stderr: {}", show());
    let after = snapshot(dir);
    for (p, bytes) in &before {
        if c.outputs.iter().any(|o| Path::new(o) == p) {
            continue;
        }
        assert!(
            after.get(p) == Some(bytes),
            "{} changed or vanished: {}",
            p.display(),
            show()
        );
    }
    let allowed: Vec<PathBuf> = c
        .outputs
        .iter()
        .map(|o| dir.join(o))
        .chain(output_args(&argv).into_iter().map(|o| dir.join(o)))
        .collect();
    for p in after.keys().filter(|p| !before.contains_key(*p)) {
        assert!(
            allowed.iter().any(|a| dir.join(p).starts_with(a)),
            "{} was written outside the outputs {allowed:?}: {}",
            p.display(),
            show()
        );
    }
    walk(dir, &mut |p| {
        let name = p.file_name().unwrap().to_string_lossy();
        assert!(
            !(name.ends_with(".loadercal-tmp") || name.contains(".tmp")),
            "a temporary file is left: {}: {}",
            p.display(),
            show()
        );
    });
}

/// fit-masses on the two demo sweeps with `--out OUT --force`.
fn fit_masses_to(dir: &Path, out: &str) -> Vec<String> {
    let d = demo(dir);
    args(&[
        "-q",
        "fit-masses",
        &s(&d.join("lift-synthetic.xlsx")),
        &s(&d.join("tilt-synthetic.xlsx")),
        "--out",
        &s(&d.join(out)),
        "--force",
        "--report-dir",
        &s(&dir.join("rep")),
    ])
}

/// Rewrites a text file.
fn edit(path: &Path, f: impl FnOnce(&str) -> String) {
    let t = std::fs::read_to_string(path).unwrap();
    std::fs::write(path, f(&t)).unwrap();
}

/// `report` on the campaign in `d`, into `dir/out`.
fn report(dir: &Path, d: &Path) -> Vec<String> {
    args(&[
        "-q",
        "report",
        &s(&d.join("campaign.toml")),
        "--out",
        &s(&dir.join("out")),
    ])
}

/// Writes a zip of `members`; `declare` patches every member's declared inflated
/// size (local and central headers), as a zip bomb's headers may lie.
fn write_zip(path: &Path, members: &[(&str, &[u8])], declare: Option<u32>) {
    use std::io::Write;
    let mut w = zip::ZipWriter::new(std::io::Cursor::new(Vec::new()));
    for (name, bytes) in members {
        let opts = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        w.start_file(*name, opts).unwrap();
        w.write_all(bytes).unwrap();
    }
    let mut z = w.finish().unwrap().into_inner();
    if let Some(size) = declare {
        for (sig, at) in [(b"PK\x03\x04", 22), (b"PK\x01\x02", 24)] {
            let pos = z.windows(4).position(|w| w == sig).unwrap();
            z[pos + at..pos + at + 4].copy_from_slice(&size.to_le_bytes());
        }
    }
    std::fs::write(path, z).unwrap();
}

#[cfg(unix)]
fn symlink(target: &Path, link: &Path) {
    std::os::unix::fs::symlink(target, link).unwrap();
}

#[cfg(unix)]
fn fifo(path: &Path) {
    let st = std::process::Command::new("mkfifo").arg(path).status();
    assert!(st.unwrap().success(), "mkfifo works");
}

const CASES: &[Case] = &[
    // --- outputs onto inputs (issue case 2), with --force
    Case {
        name: "fit-masses --out an input log",
        setup: |dir| fit_masses_to(dir, "tilt-synthetic.xlsx"),
        code: 2,
        says: "must end in .toml",
        outputs: &[],
    },
    Case {
        name: "fit-masses --out the calibration it reads",
        setup: |dir| fit_masses_to(dir, "calibration.toml"),
        code: 2,
        says: "refusing to write onto an input",
        outputs: &[],
    },
    Case {
        name: "fit-masses --out the channel map it reads",
        setup: |dir| fit_masses_to(dir, "lift-synthetic.map.toml"),
        code: 2,
        says: "lift-synthetic.map.toml: refusing to write onto an input",
        outputs: &[],
    },
    Case {
        name: "fit-masses --out a symlink to the machine",
        setup: |dir| {
            let mut a = fit_masses_to(dir, "m-link.toml");
            let d = dir.join("d");
            symlink(
                &d.join("true-machine-synthetic.toml"),
                &d.join("m-link.toml"),
            );
            a.insert(1, "--machine".into());
            a.insert(2, s(&d.join("true-machine-synthetic.toml")));
            a
        },
        code: 2,
        says: "refusing to write onto an input",
        outputs: &[],
    },
    Case {
        name: "fit-masses with one log listed twice",
        setup: |dir| {
            let mut a = fit_masses_to(dir, "out.toml");
            a[3] = a[2].clone();
            a
        },
        code: 2,
        says: "listed twice",
        outputs: &[],
    },
    Case {
        name: "fit-sensors --out its own channel map",
        setup: |dir| {
            let d = demo(dir);
            args(&[
                "-q",
                "fit-sensors",
                &s(&d.join("sensor-calibration-synthetic.xlsx")),
                "--out",
                &s(&d.join("sensor-calibration-synthetic.map.toml")),
                "--force",
                "--report-dir",
                &s(&dir.join("rep")),
            ])
        },
        code: 2,
        says: "sensor-calibration-synthetic.map.toml: refusing to write onto an input",
        outputs: &[],
    },
    Case {
        name: "convert --to the log itself",
        setup: |dir| {
            let d = demo(dir);
            let log = s(&d.join("lift-cycle-synthetic.csv"));
            args(&["-q", "convert", &log, "--to", &log])
        },
        code: 2,
        says: "lift-cycle-synthetic.csv: the output is the input log",
        outputs: &[],
    },
    Case {
        name: "convert --to a hard link of the log",
        setup: |dir| {
            let d = demo(dir);
            let log = d.join("lift-cycle-synthetic.csv");
            std::fs::hard_link(&log, dir.join("out.csv")).unwrap();
            args(&["-q", "convert", &s(&log), "--to", &s(&dir.join("out.csv"))])
        },
        code: 2,
        says: "lift-cycle-synthetic.csv' (the same file",
        outputs: &[],
    },
    Case {
        name: "convert --to a symlink to the channel map",
        setup: |dir| {
            let d = demo(dir);
            let log = d.join("lift-cycle-synthetic.csv");
            symlink(
                &d.join("lift-cycle-synthetic.map.toml"),
                &dir.join("out.csv"),
            );
            args(&["-q", "convert", &s(&log), "--to", &s(&dir.join("out.csv"))])
        },
        code: 2,
        says: "refusing to write onto an input",
        outputs: &[],
    },
    // --- unsafe atomic write (issue case 3): a symlink at the output is replaced
    Case {
        name: "convert --to a symlink to a victim file",
        setup: |dir| {
            let d = demo(dir);
            std::fs::write(dir.join("victim.txt"), "precious").unwrap();
            symlink(&dir.join("victim.txt"), &dir.join("out.csv"));
            let log = s(&d.join("lift-cycle-synthetic.csv"));
            // --force: convert replaces an existing output only when asked.
            args(&["convert", &log, "--to", &s(&dir.join("out.csv")), "--force"])
        },
        code: 0,
        says: "out.csv",
        outputs: &["out.csv"],
    },
    // --- readers refuse what is not a regular file (issue case 6)
    Case {
        name: "inspect a symlink to /dev/zero",
        setup: |dir| {
            symlink(Path::new("/dev/zero"), &dir.join("zero.csv"));
            args(&["inspect", &s(&dir.join("zero.csv"))])
        },
        code: 2,
        says: "zero.csv: the log is a device, not a regular file",
        outputs: &[],
    },
    Case {
        name: "inspect a FIFO",
        setup: |dir| {
            fifo(&dir.join("pipe.csv"));
            args(&["inspect", &s(&dir.join("pipe.csv"))])
        },
        code: 2,
        says: "pipe.csv: the log is a FIFO",
        outputs: &[],
    },
    Case {
        name: "a machine file that is a FIFO",
        setup: |dir| {
            fifo(&dir.join("m.toml"));
            args(&[
                "--machine",
                &s(&dir.join("m.toml")),
                "pose",
                "--l1ex",
                "0.4",
                "--l2ex",
                "0.3",
            ])
        },
        code: 2,
        says: "m.toml: the machine file is a FIFO",
        outputs: &[],
    },
    Case {
        name: "a folder as the log",
        setup: |dir| {
            std::fs::create_dir(dir.join("x.csv")).unwrap();
            args(&["inspect", &s(&dir.join("x.csv"))])
        },
        code: 2,
        says: "x.csv: the log is a folder",
        outputs: &[],
    },
    Case {
        name: "a TOML syntax error is one line with line and column",
        setup: |dir| {
            std::fs::write(dir.join("m.toml"), "schema = 1\n[boom\nmass = 3\n").unwrap();
            args(&[
                "--machine",
                &s(&dir.join("m.toml")),
                "pose",
                "--l1ex",
                "0.4",
                "--l2ex",
                "0.3",
            ])
        },
        code: 2,
        says: "m.toml: line 2, column",
        outputs: &[],
    },
    // --- unbounded work (issue case 6)
    Case {
        name: "sweep --n u64::MAX",
        setup: |_| args(&["sweep", "--n", "18446744073709551615"]),
        code: 2,
        says: "--n 18446744073709551615: at most 4000 grid points per stroke",
        outputs: &[],
    },
    Case {
        name: "sweep --n 2^32",
        setup: |_| args(&["sweep", "--n", "4294967296"]),
        code: 2,
        says: "that grid would be 18446744073709551616 points",
        outputs: &[],
    },
    Case {
        name: "compare-models --n 4000",
        setup: |dir| {
            args(&[
                "compare-models",
                "--n",
                "4000",
                "--out",
                &s(&dir.join("cm")),
            ])
        },
        code: 2,
        says: "--n 4000: at most 800 grid points per stroke",
        outputs: &[],
    },
    Case {
        name: "campaign [compare_models] n = 100000000",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| {
                t.replace("n = 60", "n = 100000000")
            });
            report(dir, &d)
        },
        code: 2,
        says: "[compare_models] n = 100000000: at most 800",
        outputs: &[],
    },
    Case {
        name: "a 10 MB one-line CSV",
        setup: |dir| {
            std::fs::write(dir.join("wide.csv"), "1.0,".repeat(2_500_000)).unwrap();
            args(&["inspect", &s(&dir.join("wide.csv"))])
        },
        code: 2,
        says: "wide.csv: line 1 has 2500001 fields separated by",
        outputs: &[],
    },
    Case {
        name: "50k duplicate column names",
        setup: |dir| {
            let head = "P [bar],".repeat(50_000);
            let row = "1,".repeat(50_000);
            std::fs::write(dir.join("dup.csv"), format!("{head}\n{row}\n{row}\n")).unwrap();
            args(&["inspect", "--format", "json", &s(&dir.join("dup.csv"))])
        },
        code: 0,
        says: "",
        outputs: &[],
    },
    Case {
        name: "an xlsx with a 2 MiB shared string",
        setup: |dir| {
            let long = format!("<sst><si><t>{}</t></si></sst>", "a".repeat(2 << 20));
            write_zip(
                &dir.join("s.xlsx"),
                &[("xl/sharedStrings.xml", long.as_bytes())],
                None,
            );
            args(&["inspect", &s(&dir.join("s.xlsx"))])
        },
        code: 2,
        says: "s.xlsx: a shared string of xl/sharedStrings.xml",
        outputs: &[],
    },
    Case {
        name: "a zip bomb (a member declaring 4 GiB)",
        setup: |dir| {
            write_zip(
                &dir.join("b.xlsx"),
                &[("xl/worksheets/sheet1.xml", b"<x/>")],
                Some(0xFFFF_FFF0),
            );
            args(&["inspect", &s(&dir.join("b.xlsx"))])
        },
        code: 2,
        says: "b.xlsx: the zip member xl/worksheets/sheet1.xml declares 4294967280 bytes",
        outputs: &[],
    },
    // --- numbers at the door (issue case 7)
    Case {
        name: "forces --fx NaN",
        setup: |_| args(&["forces", "--l1ex", "0.44", "--l2ex", "0.37", "--fx", "NaN"]),
        code: 2,
        says: "NaN: expected a finite number",
        outputs: &[],
    },
    Case {
        name: "estimate --p-lift-piston inf",
        setup: |_| {
            args(&[
                "estimate",
                "--l1ex",
                "0.44",
                "--l2ex",
                "0.37",
                "--p-lift-piston",
                "inf",
                "--p-lift-rod",
                "8",
                "--p-tilt-piston",
                "45",
                "--p-tilt-rod",
                "6",
            ])
        },
        code: 2,
        says: "'--p-lift-piston <BAR>': inf: expected a finite number",
        outputs: &[],
    },
    Case {
        name: "pose --l1ex 1e308",
        setup: |_| args(&["pose", "--l1ex", "1e308", "--l2ex", "0.3"]),
        code: 2,
        says: "1e308: expected a magnitude of at most 1e12",
        outputs: &[],
    },
    Case {
        name: "fit-masses --mass-tolerance NaN",
        setup: |dir| {
            let mut a = fit_masses_to(dir, "out.toml");
            a.extend(args(&["--mass-tolerance", "NaN"]));
            a
        },
        code: 2,
        says: "--mass-tolerance <FRACTION>': NaN: expected a finite number",
        outputs: &[],
    },
    Case {
        name: "a machine with gravity = 1e308",
        setup: |dir| {
            let m = dir.join("m.toml");
            std::fs::copy(root().join("calibrations/reference-16t.toml"), &m).unwrap();
            edit(&m, |t| t.replace("gravity = 9.81", "gravity = 1e308"));
            args(&[
                "--machine",
                &s(&m),
                "forces",
                "--l1ex",
                "0.44",
                "--l2ex",
                "0.37",
            ])
        },
        code: 2,
        says: "m.toml: key `gravity` = 1e308: expected a finite number",
        outputs: &[],
    },
    Case {
        name: "a machine with mass = nan",
        setup: |dir| {
            let m = dir.join("m.toml");
            std::fs::copy(root().join("calibrations/reference-16t.toml"), &m).unwrap();
            edit(&m, |t| t.replace("mass = 1300.0", "mass = nan"));
            args(&[
                "--machine",
                &s(&m),
                "forces",
                "--l1ex",
                "0.44",
                "--l2ex",
                "0.37",
            ])
        },
        code: 2,
        says: "m.toml: key `bucket.mass` = NaN",
        outputs: &[],
    },
    Case {
        name: "a log with inf samples",
        setup: |dir| {
            std::fs::write(
                dir.join("inf.csv"),
                "t [s],p [bar]\n0,1\n1,inf\n2,-inf\n3,4\n",
            )
            .unwrap();
            args(&["inspect", &s(&dir.join("inf.csv"))])
        },
        code: 0,
        says: "channel \"p [bar]\": 2 infinite value(s) read as blanks",
        outputs: &[],
    },
    // --- the campaign validated at load (issue case 5), one line per problem
    Case {
        name: "campaign values: tape error, params, NaN, a tolerance typo",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| {
                t.replace(
                    "session = \"sensor-calibration-synthetic.xlsx\"",
                    "session = \"sensor-calibration-synthetic.xlsx\"\ntape_error_mm = -1",
                )
                .replace(
                    "params = \"bucket\"",
                    "params = \"wheels\"\nmass_tolerance = nan",
                )
                .replace("{ model = 2.5 }", "{ modle = 2.5 }")
            });
            report(dir, &d)
        },
        code: 2,
        says: "[fit_sensors] tape_error_mm = -1",
        outputs: &[],
    },
    Case {
        name: "campaign tolerance key typo { modle = 2.5 }",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| {
                t.replace("{ model = 2.5 }", "{ modle = 2.5 }")
            });
            report(dir, &d)
        },
        code: 2,
        says: "scale_test_max_abs_error_pct: unknown estimator \"modle\", expected one of",
        outputs: &[],
    },
    Case {
        name: "campaign tolerance of a step it does not run",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| t.replace("[pile]\n", ""));
            report(dir, &d)
        },
        code: 2,
        says: "pile_payload_check_rel: the campaign has no [pile] step",
        outputs: &[],
    },
    // --- report deletes nothing it did not write (issue case 1)
    Case {
        name: "report --out the campaign's own folder (notes.txt, a fake report.json)",
        setup: |dir| {
            let d = demo(dir);
            std::fs::write(d.join("fit-sensors/notes.txt"), "notes").unwrap();
            std::fs::write(d.join("report.json"), "{}").unwrap();
            args(&[
                "-q",
                "report",
                &s(&d.join("campaign.toml")),
                "--out",
                &s(&d),
            ])
        },
        code: 2,
        says: "holds the campaign's campaign file",
        outputs: &[],
    },
    Case {
        name: "report with calibration = \"calibration.toml\" into its own folder",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("campaign.toml"), |t| {
                let start = t.find("[fit_sensors]\nsession").unwrap();
                let end = t.find("[validate]\nlogs").unwrap();
                format!("{}{}", &t[..start], &t[end..])
                    .replace(
                        "schema = 1\n",
                        "schema = 1\ncalibration = \"calibration.toml\"\n",
                    )
                    .replace("sensor_fit_rms_deg = 0.5\n", "")
            });
            args(&[
                "-q",
                "report",
                &s(&d.join("campaign.toml")),
                "--out",
                &s(&d),
            ])
        },
        code: 2,
        says: "holds the campaign's campaign file",
        outputs: &[],
    },
    Case {
        name: "report --out a folder of user files",
        setup: |dir| {
            let d = demo(dir);
            std::fs::create_dir_all(dir.join("out/validate")).unwrap();
            std::fs::write(dir.join("out/validate/notes.txt"), "notes").unwrap();
            std::fs::write(dir.join("out/report.json"), "{}").unwrap();
            report(dir, &d)
        },
        code: 2,
        says: "not a loadercal report folder",
        outputs: &[],
    },
    // --- messages people read (issue case 8)
    Case {
        name: "an unterminated quote",
        setup: |dir| {
            let mut t = String::from("t [s],p [bar]\n0,1\n1,\"2\n");
            for i in 0..700 {
                t += &format!("{i},\0{i}\n");
            }
            std::fs::write(dir.join("q.csv"), t).unwrap();
            args(&["inspect", &s(&dir.join("q.csv"))])
        },
        code: 2,
        says: "q.csv: line 3: a quoted field is not closed before the line ends",
        outputs: &[],
    },
    Case {
        name: "a UTF-16 CSV",
        setup: |dir| {
            let mut b = vec![0xFF, 0xFE];
            for u in "t [s],p [bar]\n0,1\n1,2\n".encode_utf16() {
                b.extend(u.to_le_bytes());
            }
            std::fs::write(dir.join("u.csv"), b).unwrap();
            args(&["inspect", &s(&dir.join("u.csv"))])
        },
        code: 2,
        says: "u.csv: the file looks like UTF-16 text; save it as UTF-8",
        outputs: &[],
    },
    Case {
        name: "a CSV with CR-only line ends",
        setup: |dir| {
            std::fs::write(dir.join("cr.csv"), "t [s],p [bar]\r0,1\r1,2\r").unwrap();
            args(&["inspect", &s(&dir.join("cr.csv"))])
        },
        code: 2,
        says: "cr.csv: the lines end in CR only",
        outputs: &[],
    },
    Case {
        name: "two roles mapped to one column",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("lift-cycle-synthetic.map.toml"), |t| {
                t.replace("column = \"Lift Rod\"", "column = \"Lift Piston\"")
            });
            args(&["inspect", &s(&d.join("lift-cycle-synthetic.csv"))])
        },
        code: 2,
        says: "column \"Lift Piston\" is mapped by channels.p_lift_piston already",
        outputs: &[],
    },
    Case {
        name: "a machine whose lift cylinder cannot reach",
        setup: |dir| {
            let m = dir.join("m.toml");
            std::fs::copy(root().join("calibrations/reference-16t.toml"), &m).unwrap();
            edit(&m, |t| {
                t.replace("closed_length = 1.39 ", "closed_length = 9.39 ")
            });
            args(&[
                "--machine",
                &s(&m),
                "forces",
                "--l1ex",
                "0.44",
                "--l2ex",
                "0.37",
            ])
        },
        code: 2,
        says: "m.toml: key `lift_cylinder.closed_length` = 9.39",
        outputs: &[],
    },
    Case {
        name: "an xlsx TRUE cell in a pressure column",
        setup: |dir| {
            let mut wb = rust_xlsxwriter::Workbook::new();
            let ws = wb.add_worksheet();
            ws.write_string(0, 0, "t [s]").unwrap();
            ws.write_string(0, 1, "p [bar]").unwrap();
            for r in 1..5u32 {
                ws.write_number(r, 0, r as f64).unwrap();
                ws.write_number(r, 1, 10.0).unwrap();
            }
            ws.write_boolean(3, 1, true).unwrap();
            wb.save(dir.join("b.xlsx")).unwrap();
            args(&["inspect", &s(&dir.join("b.xlsx"))])
        },
        code: 0,
        says: "1 boolean cell(s) (TRUE/FALSE) in number columns read as blanks, the first at B4",
        outputs: &[],
    },
    Case {
        name: "a scale reading of 1e308",
        setup: |dir| {
            let d = demo(dir);
            edit(&d.join("scale-table-synthetic.csv"), |t| {
                t.replace("empty,35280", "empty,1e308")
            });
            args(&[
                "-q",
                "scale-test",
                &s(&d.join("scale-table-synthetic.csv")),
                "--out",
                &s(&dir.join("st")),
            ])
        },
        code: 2,
        says: "expected a finite number of magnitude at most 1e12, found \"1e308\"",
        outputs: &[],
    },
];

#[test]
fn every_hostile_case_fails_cleanly() {
    run_all(CASES, |_| false);
}

/// A deterministic byte soup (a linear congruential generator).
fn garbage(n: usize, seed: u64) -> Vec<u8> {
    let mut x = seed;
    (0..n)
        .map(|_| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 56) as u8
        })
        .collect()
}

/// Runs `argv` in `dir` and checks it like a table case; `codes` are the exit
/// statuses allowed (a truncated TDMS may be read up to its last whole segment).
fn check(name: &str, dir: &Path, argv: &[String], codes: &[i32], says: &str) {
    let before = snapshot(dir);
    let started = std::time::Instant::now();
    let out = binary()
        .current_dir(dir)
        .args(argv)
        .timeout(Duration::from_secs(60))
        .output()
        .expect("loadercal runs");
    eprintln!(
        "hostile case {:>7.2} s  {name}",
        started.elapsed().as_secs_f64()
    );
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let show = format!("case `{name}`: status {:?}\n{stderr}", out.status.code());
    let code = out.status.code().unwrap_or(-1);
    assert!(codes.contains(&code), "{show}");
    assert!(!stderr.contains("panicked"), "{show}");
    if code == 2 {
        let line = stderr.lines().find(|l| l.contains(says));
        assert!(
            line.is_some_and(|l| l.len() <= 300 && quotes_short(l)),
            "no short line says `{says}`: {show}"
        );
    }
    assert!(stderr.lines().count() <= 20, "a long stderr: {show}");
    assert_eq!(snapshot(dir), before, "{show}");
}

#[test]
fn empty_garbage_and_truncated_logs_under_every_extension_fail_cleanly() {
    let tmp = crate::util::tempdir();
    let dir = tmp.path();
    let d = demo(dir);
    for ext in [
        "xlsx", "xlsm", "xls", "ods", "csv", "tsv", "txt", "lvm", "tdms",
    ] {
        let empty = dir.join(format!("empty.{ext}"));
        std::fs::write(&empty, b"").unwrap();
        check(
            &format!("empty .{ext}"),
            dir,
            &args(&["inspect", &s(&empty)]),
            &[2],
            "the file is empty",
        );
        for seed in 1..4 {
            let g = dir.join(format!("garbage{seed}.{ext}"));
            std::fs::write(&g, garbage(4096, seed)).unwrap();
            let name = format!("garbage{seed}.{ext}");
            check(&name, dir, &args(&["inspect", &s(&g)]), &[2], &name);
        }
    }
    for (log, codes) in [
        ("lift-synthetic.xlsx", &[2][..]),
        ("push-synthetic.tdms", &[0, 2][..]),
        ("tilt-cycle-synthetic.lvm", &[0, 2][..]),
        ("lift-cycle-synthetic.csv", &[0, 2][..]),
    ] {
        let bytes = std::fs::read(d.join(log)).unwrap();
        for pct in [10, 50, 99] {
            let name = format!("cut{pct}-{log}");
            std::fs::write(dir.join(&name), &bytes[..bytes.len() * pct / 100]).unwrap();
            check(
                &name,
                dir,
                &args(&["inspect", &s(&dir.join(&name))]),
                codes,
                &name,
            );
        }
    }
}

#[test]
fn odd_but_readable_text_logs_are_read() {
    let tmp = crate::util::tempdir();
    let dir = tmp.path();
    let cases: [(&str, &[u8], i32, &str); 5] = [
        (
            "header-only.csv",
            b"t [s],p [bar]\n",
            2,
            "header-only.csv: no numeric data rows",
        ),
        ("bom.csv", b"\xEF\xBB\xBFt [s],p [bar]\n0,1\n1,2\n", 0, ""),
        ("comma.csv", b"t [s];p [bar]\n0,0;1,5\n0,5;2,5\n", 0, ""),
        (
            "backwards.csv",
            b"t [s],p [bar]\n0,1\n2,2\n1,3\n3,4\n",
            0,
            "",
        ),
        ("nan.csv", b"t [s],p [bar]\n0,NaN\n1,nan\n2,3\n", 0, ""),
    ];
    for (name, bytes, code, says) in cases {
        std::fs::write(dir.join(name), bytes).unwrap();
        check(
            name,
            dir,
            &args(&["inspect", &s(&dir.join(name))]),
            &[code],
            says,
        );
    }
}
