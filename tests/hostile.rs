//! Hostile and odd inputs (issue 18), table-driven. Each case builds its fixtures
//! in a fresh folder (a copy of the SYNTHETIC demo campaign under `d/`, plus what
//! the case makes), runs the binary once and asserts: the exit status; a message
//! line on stderr naming the offending thing, at most 300 characters; no panic;
//! every file that existed before is byte-identical afterwards (unless the case
//! lists it as an output); no temporary file left anywhere in the folder. The 60 s
//! timeout is hang detection only: `tests/hostile-timing.sh` shows that no case
//! takes more than a few seconds.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Duration;

use crate::util::root;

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

fn run_case(c: &Case) {
    let tmp = crate::util::tempdir();
    let dir = tmp.path();
    let argv = (c.setup)(dir);
    let before = snapshot(dir);
    let out = crate::util::bin()
        .current_dir(dir)
        .args(&argv)
        .timeout(Duration::from_secs(60))
        .output()
        .expect("loadercal runs");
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
    let line = stderr.lines().find(|l| l.contains(c.says));
    assert!(line.is_some(), "no line says `{}`: {}", c.says, show());
    assert!(line.unwrap().len() <= 300, "a long message: {}", show());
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
];

#[test]
fn every_hostile_case_fails_cleanly() {
    for c in CASES {
        run_case(c);
    }
}
