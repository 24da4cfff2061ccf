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
