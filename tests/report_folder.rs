//! How `report` writes its folder (issue 18 cases 1 and 4): built in a temporary
//! sibling and swapped in whole, so a SIGKILL at any moment leaves the old report or
//! the new one whole (every file its manifest.json lists, with that hash, and nothing
//! else) and the next run succeeds with no cleanup; an earlier report holding a file
//! it did not write (or one changed since) is refused, and that file survives.
//! The campaign is the bundled pile step only (a few seconds in the dev profile);
//! the same on the whole demo campaign is `#[ignore]`d (minutes).

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::Instant;

use serde_json::Value as Json;
use sha2::{Digest, Sha256};

use crate::util::{root, tempdir};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_loadercal"))
}

/// `report CAMPAIGN --out OUT` with `SOURCE_DATE_EPOCH=epoch`.
fn report_cmd(campaign: &Path, out: &Path, epoch: u64) -> Command {
    let mut c = bin();
    c.args(["-q", "report"])
        .arg(campaign)
        .arg("--out")
        .arg(out)
        .env("SOURCE_DATE_EPOCH", epoch.to_string());
    c
}

fn run(campaign: &Path, out: &Path, epoch: u64, code: i32) -> Output {
    let o = report_cmd(campaign, out, epoch).output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(code),
        "report {}: {}",
        campaign.display(),
        String::from_utf8_lossy(&o.stderr)
    );
    o
}

/// A campaign of the bundled pile step only.
fn pile_campaign(dir: &Path) -> PathBuf {
    let p = dir.join("pile.toml");
    std::fs::write(&p, "schema = 1\nname = \"pile-only\"\n[pile]\n").unwrap();
    p
}

fn sha256(p: &Path) -> String {
    let bytes = std::fs::read(p).unwrap();
    Sha256::digest(&bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// Every entry under `dir`, relative, folders ending in `/`.
fn entries(dir: &Path) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            let rel = p.strip_prefix(dir).unwrap().to_string_lossy().into_owned();
            if e.file_type().unwrap().is_dir() {
                out.insert(format!("{rel}/"));
                stack.push(p);
            } else {
                out.insert(rel);
            }
        }
    }
    out
}

/// Asserts that `out` is one whole report: its manifest lists exactly the files and
/// folders there, each file with its SHA-256. Returns the manifest.
fn assert_whole(out: &Path, when: &str) -> Json {
    let m: Json = serde_json::from_slice(
        &std::fs::read(out.join("manifest.json"))
            .unwrap_or_else(|e| panic!("{when}: no manifest.json in {}: {e}", out.display())),
    )
    .unwrap_or_else(|e| panic!("{when}: manifest.json is not JSON: {e}"));
    assert_eq!(m["format"], "loadercal-report-manifest", "{when}");
    let mut listed: BTreeSet<String> = BTreeSet::from(["manifest.json".to_string()]);
    for f in m["files"].as_array().unwrap() {
        let path = f["path"].as_str().unwrap();
        assert_eq!(
            sha256(&out.join(path)),
            f["sha256"].as_str().unwrap(),
            "{when}: {path} is not the file the manifest lists"
        );
        listed.insert(path.to_string());
    }
    for d in m["folders"].as_array().unwrap() {
        listed.insert(format!("{}/", d.as_str().unwrap()));
    }
    assert_eq!(
        entries(out),
        listed,
        "{when}: the folder is not one whole report"
    );
    m
}

/// What else is in `out`'s parent (temporary siblings left behind).
fn siblings(out: &Path) -> Vec<String> {
    let name = out.file_name().unwrap();
    std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .flatten()
        .filter(|e| e.file_name() != name && e.file_name().to_string_lossy().contains(".~"))
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect()
}

/// Runs `campaign` twice whole, then `kills` times killed (SIGKILL) after delays spread
/// over the length of the second run; after each kill the folder is one whole
/// report (the old or the new: told apart by the run date in the manifest); then a
/// last run succeeds and leaves no temporary sibling.
fn killed_at_moments(campaign: &Path, kills: u32) {
    let t = tempdir();
    let out = t.path().join("report");
    run(campaign, &out, 1, 0);
    assert_whole(&out, "after the first run");
    // Timed on the second run (a replacement, as the killed ones are; the first
    // pays for cold caches).
    let started = Instant::now();
    run(campaign, &out, 1, 0);
    let full = started.elapsed();
    let mut dates = BTreeSet::new();
    for i in 0..kills {
        let delay = full.mul_f64((f64::from(i) + 0.5) / f64::from(kills));
        let mut child = report_cmd(campaign, &out, 1000 + u64::from(i))
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        std::thread::sleep(delay);
        child.kill().ok(); // SIGKILL; an error means it had finished
        child.wait().unwrap();
        let when = format!(
            "killed after {:.2} s of a {:.2} s run",
            delay.as_secs_f64(),
            full.as_secs_f64()
        );
        let m = assert_whole(&out, &when);
        dates.insert(m["run_date_utc"].as_str().unwrap().to_string());
    }
    eprintln!(
        "{kills} kills over a {:.2} s run left these reports whole: {dates:?}",
        full.as_secs_f64()
    );
    // The next run succeeds with no cleanup, and cleans what the kills left.
    run(campaign, &out, 2_000_000_000, 0);
    let m = assert_whole(&out, "after the last run");
    assert_eq!(
        m["run_date_utc"], "2033-05-18T03:33:20Z",
        "SOURCE_DATE_EPOCH 2e9"
    );
    assert_eq!(
        siblings(&out),
        Vec::<String>::new(),
        "temporary siblings left"
    );
}

#[test]
fn a_killed_report_leaves_the_old_or_the_new_report_whole() {
    let t = tempdir();
    killed_at_moments(&pile_campaign(t.path()), 10);
}

#[test]
#[ignore = "minutes: the whole demo campaign, 10 kills"]
fn a_killed_demo_report_leaves_the_old_or_the_new_report_whole() {
    killed_at_moments(&root().join("data/demo/campaign.toml"), 10);
}

/// Issue 18 case 1 in an earlier report: a user's file in it (or a page edited since)
/// makes the report refuse the folder (exit 2, one line naming the file), and
/// nothing in it changes.
#[test]
fn an_earlier_report_holding_a_users_file_is_refused_and_the_file_survives() {
    let t = tempdir();
    let c = pile_campaign(t.path());
    let out = t.path().join("r");
    run(&c, &out, 1, 0);
    let m = assert_whole(&out, "first run");
    // The same inputs and SOURCE_DATE_EPOCH: the same manifest, byte for byte.
    let manifest = std::fs::read(out.join("manifest.json")).unwrap();
    run(&c, &out, 1, 0);
    assert_eq!(std::fs::read(out.join("manifest.json")).unwrap(), manifest);

    std::fs::write(out.join("pile/notes.txt"), "my notes").unwrap();
    let o = run(&c, &out, 2, 2);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("pile/notes.txt is not a file the earlier report wrote"),
        "{e}"
    );
    assert_eq!(e.lines().count(), 1, "{e}");
    assert_eq!(
        std::fs::read_to_string(out.join("pile/notes.txt")).unwrap(),
        "my notes"
    );
    std::fs::remove_file(out.join("pile/notes.txt")).unwrap();
    assert_eq!(assert_whole(&out, "refused"), m);

    let index = out.join("index.html");
    let mut page = std::fs::read_to_string(&index).unwrap();
    page.push_str("<!-- my note -->");
    std::fs::write(&index, &page).unwrap();
    let o = run(&c, &out, 2, 2);
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(
        e.contains("index.html was changed since the report wrote it"),
        "{e}"
    );
    assert_eq!(std::fs::read_to_string(&index).unwrap(), page);
    assert_eq!(siblings(&out), Vec::<String>::new());
}

/// Two reports into one folder at once: each exits 0, or 2 with one line naming the
/// folder (the other took it first); either way the folder is one whole report, no
/// temporary sibling stays, and a third run succeeds.
#[test]
fn two_reports_at_once_leave_one_whole_report() {
    let t = tempdir();
    let c = pile_campaign(t.path());
    let out = t.path().join("r");
    let children: Vec<_> = [1u64, 2]
        .iter()
        .map(|e| {
            report_cmd(&c, &out, *e)
                .stdout(Stdio::null())
                .stderr(Stdio::piped())
                .spawn()
                .unwrap()
        })
        .collect();
    let mut ok = 0;
    for child in children {
        let o = child.wait_with_output().unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        match o.status.code() {
            Some(0) => ok += 1,
            Some(2) => assert!(e.contains(out.to_str().unwrap()), "{e}"),
            other => panic!("exit {other:?}: {e}"),
        }
    }
    assert!(ok >= 1, "at least one of the two wrote its report");
    assert_whole(&out, "after two at once");
    assert_eq!(siblings(&out), Vec::<String>::new());
    run(&c, &out, 3, 0);
    assert_whole(&out, "after a third run");
}
