//! Snapshots (insta) of every command's `--help` and of the text outputs of the
//! model commands, so that a changed flag, default, unit or table is seen in review.
//! The `.snap` files are committed under `tests/snapshots/`; a difference fails the
//! test (CI needs no `cargo insta`). After an intended change, run
//! `INSTA_UPDATE=always cargo test --test integration snapshots::` and review the diff.

use clap::CommandFactory;
use loadercal::cli::Cli;

use crate::util::run_expect;

/// The long help of `loadercal` and of each subcommand at a fixed width of 100
/// columns (the Cli's max_term_width), without colours.
fn helps() -> Vec<(String, String)> {
    let mut root = Cli::command().term_width(100);
    root.build();
    let mut out = vec![("loadercal".to_string(), root.render_long_help().to_string())];
    for sub in root.get_subcommands_mut() {
        let name = sub.get_name().to_string();
        if name == "help" {
            continue;
        }
        out.push((name, sub.render_long_help().to_string()));
    }
    out
}

#[test]
fn every_commands_help_is_snapshotted() {
    let helps = helps();
    for (name, text) in &helps {
        insta::assert_snapshot!(format!("help-{name}"), text);
    }
    // The 20 subcommands of the README's table (synth-dynamics, fit-dynamics,
    // chassis included) and the top level; a lost subcommand fails here.
    assert!(helps.len() >= 20, "{} helps", helps.len());
}

#[test]
fn the_model_commands_text_outputs_are_snapshotted() {
    let dir = tempfile::tempdir().unwrap();
    let cases: [(&str, &[&str]); 4] = [
        ("pose", &["pose", "--l1ex", "0.44", "--l2ex", "0.37"]),
        (
            "pose-from-angles",
            &["pose", "--boom-deg", "4.87", "--bellcrank-deg", "18.9"],
        ),
        (
            "forces",
            &[
                "forces", "--l1ex", "0.44", "--l2ex", "0.37", "--fx", "1000", "--fz", "-20000",
            ],
        ),
        (
            "estimate",
            &[
                "estimate",
                "--l1ex",
                "0.44",
                "--l2ex",
                "0.37",
                "--p-lift-piston",
                "120",
                "--p-lift-rod",
                "8",
                "--p-tilt-piston",
                "45",
                "--p-tilt-rod",
                "6",
            ],
        ),
    ];
    for (name, args) in cases {
        let out = run_expect(dir.path(), args, 0);
        insta::assert_snapshot!(format!("text-{name}"), String::from_utf8_lossy(&out.stdout));
    }
}

/// Copies files of the SYNTHETIC demo campaign into `dir`, so that a run there names
/// them by relative path (the outputs hold no temporary path).
fn demo_files(dir: &std::path::Path, names: &[&str]) {
    let demo = crate::util::root().join("data/demo");
    for n in names {
        std::fs::copy(demo.join(n), dir.join(n)).unwrap();
    }
}

/// stdout as text, any mention of the run's folder replaced by `<dir>` (so the
/// snapshot does not depend on where the test ran).
fn normalised(out: &std::process::Output, dir: &std::path::Path) -> String {
    let text = String::from_utf8_lossy(&out.stdout).into_owned();
    let abs = dir.canonicalize().unwrap();
    text.replace(abs.to_str().unwrap(), "<dir>")
        .replace(dir.to_str().unwrap(), "<dir>")
}

#[test]
fn validate_fit_masses_and_report_text_outputs_are_snapshotted() {
    // The demo's lift and tilt sweeps (SYNTHETIC) through validate and fit-masses, and
    // a two-step campaign through the report: their readable outputs (stdout, and the
    // summary.txt validate writes) as reviewed text. A changed number, unit, column or
    // default shows in the snapshot's diff.
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    demo_files(
        d,
        &[
            "lift-synthetic.xlsx",
            "lift-synthetic.map.toml",
            "tilt-synthetic.xlsx",
            "tilt-synthetic.map.toml",
            "calibration.toml",
        ],
    );
    let out = run_expect(d, &["validate", "lift-synthetic.xlsx", "--out", "v"], 0);
    let text = normalised(&out, d);
    assert!(text.contains("lift"), "{text}");
    insta::assert_snapshot!("text-validate", text);
    let written = std::fs::read_to_string(d.join("v/summary.txt")).unwrap();
    insta::assert_snapshot!("text-validate-summary-txt", written);

    let out = run_expect(
        d,
        &[
            "fit-masses",
            "lift-synthetic.xlsx",
            "tilt-synthetic.xlsx",
            "--params",
            "bucket",
            "--out",
            "corrected.toml",
        ],
        0,
    );
    insta::assert_snapshot!("text-fit-masses", normalised(&out, d));

    std::fs::write(
        d.join("campaign.toml"),
        "schema = 1\nname = \"snap\"\ntitle = \"snapshot campaign (SYNTHETIC)\"\nsynthetic = true\n\
         calibration = \"calibration.toml\"\n\n[validate]\nlogs = [\"lift-synthetic.xlsx\"]\n\n\
         [compare_models]\nn = 5\n",
    )
    .unwrap();
    let out = run_expect(d, &["-q", "report", "campaign.toml", "--out", "rep"], 0);
    insta::assert_snapshot!("text-report", normalised(&out, d));
}
