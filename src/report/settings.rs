//! The settings a campaign overrides, for a run's page: each flag of the run's command
//! line that the campaign's step table set (not the report's own plumbing: inputs,
//! outputs, machine, calibration) whose value differs from the command's default, with
//! that default. The defaults are read from the command's own flag definitions (clap),
//! which take theirs from the one defaults file (src/analysis/defaults.toml) where it
//! has them, so a page says exactly what a standalone run would have used instead.

use crate::table::{Cell, Table};

/// Flags the report sets itself (where to read and write, in what form): never a
/// campaign's override.
const PLUMBING: [&str; 9] = [
    "out",
    "format",
    "quiet",
    "calibration",
    "machine",
    "report-dir",
    "force",
    "dynamics",
    "map",
];

/// One setting that differs from its default.
#[derive(Debug, Clone, PartialEq)]
pub struct Setting {
    /// The campaign key (the flag's name with `_`).
    pub key: String,
    pub default: String,
    pub campaign: String,
    pub unit: String,
}

/// The unit of a setting from its key's suffix, else the flag's value name.
fn unit_of(key: &str, value_name: &str) -> String {
    let by_suffix = [
        ("_mm", "mm"),
        ("_m", "m"),
        ("_s", "s"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_deg", "deg"),
        ("_pct", "%"),
    ];
    if let Some((_, u)) = by_suffix.iter().find(|(s, _)| key.ends_with(s)) {
        return (*u).to_string();
    }
    match value_name {
        "MM" => "mm",
        "M" => "m",
        "S" => "s",
        "KG" => "kg",
        "M/S" | "M_PER_S" => "m/s",
        "BAR/S" => "bar/s",
        "DEG" => "deg",
        _ => "",
    }
    .to_string()
}

/// A flag's default as its help states it ("Default: chosen by ...") when clap has
/// none.
fn default_from_help(help: &str) -> Option<String> {
    let lower = help.to_lowercase();
    let at = lower.find("default: ").map(|i| i + 9).or_else(|| {
        lower
            .find("default ")
            .map(|i| i + 8)
            .filter(|_| !lower.contains("default:"))
    })?;
    let rest = &help[at..];
    let end = rest.find(['.', ';', ')', '\n']).unwrap_or(rest.len());
    let d = rest[..end].trim();
    (!d.is_empty()).then(|| d.to_string())
}

/// The settings of a run's command line (`args[0]` the command, one of `root`'s
/// subcommands) that differ from the command's defaults, in the order given.
pub fn overrides(root: &clap::Command, args: &[String]) -> Vec<Setting> {
    let Some(name) = args.first() else {
        return Vec::new();
    };
    let Some(cmd) = root.find_subcommand(name) else {
        return Vec::new();
    };
    let mut out = Vec::new();
    let mut i = 1;
    while i < args.len() {
        let Some(long) = args[i].strip_prefix("--") else {
            i += 1;
            continue;
        };
        let arg = cmd.get_arguments().find(|a| a.get_long() == Some(long));
        let takes_value = arg.is_some_and(|a| a.get_action().takes_values());
        let value = takes_value.then(|| args.get(i + 1).cloned()).flatten();
        i += if value.is_some() { 2 } else { 1 };
        let Some(arg) = arg else { continue };
        if PLUMBING.contains(&long) {
            continue;
        }
        // `--no-minor-masses`: the campaign's `minor_masses = false`.
        let (key, default, campaign) = match (long.strip_prefix("no-"), &value) {
            (Some(k), None) => (k.replace('-', "_"), "true".to_string(), "false".to_string()),
            (None, None) => (long.replace('-', "_"), "false".to_string(), "true".into()),
            (_, Some(v)) => {
                let d: Vec<String> = arg
                    .get_default_values()
                    .iter()
                    .map(|x| x.to_string_lossy().into_owned())
                    .collect();
                let d = if d.is_empty() {
                    arg.get_help()
                        .and_then(|h| default_from_help(&h.to_string()))
                        .unwrap_or_else(|| "none".into())
                } else {
                    d.join(" ")
                };
                (long.replace('-', "_"), d, v.clone())
            }
        };
        let same_number = match (default.parse::<f64>(), campaign.parse::<f64>()) {
            (Ok(a), Ok(b)) => a == b,
            _ => false,
        };
        if default == campaign || same_number {
            continue;
        }
        let value_name = arg
            .get_value_names()
            .and_then(|v| v.first())
            .map(|s| s.to_string())
            .unwrap_or_default();
        let unit = unit_of(&key, &value_name);
        out.push(Setting {
            key,
            default,
            campaign,
            unit,
        });
    }
    out
}

/// The page's word on a run's settings: the table of what the campaign overrides, or
/// a line saying the run used the defaults.
pub fn html(root: &clap::Command, args: &[String]) -> String {
    let o = overrides(root, args);
    if o.is_empty() {
        return "<p class=\"note\">Settings: the defaults (the campaign overrides none of this command's defaults).</p>\n".into();
    }
    let mut t = Table::new("Settings the campaign overrides")
        .col("key", "")
        .col("default", "")
        .col("campaign value", "")
        .col("unit", "");
    for s in o {
        t.push(vec![
            Cell::text(s.key),
            Cell::text(s.default),
            Cell::text(s.campaign),
            Cell::text(s.unit),
        ]);
    }
    t.with_note("Every other setting is the command's default (src/analysis/defaults.toml, `loadercal <command> --help`).")
        .to_html()
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn root() -> clap::Command {
        crate::cli::Cli::command()
    }

    fn args(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn only_a_value_that_differs_from_the_commands_default_is_an_override() {
        // fit-sensors' --tape-error-mm defaults to 2.0 (its flag definition): 3 is
        // an override, in mm (the key's suffix); 2.0 written as "2" is not.
        let o = overrides(
            &root(),
            &args(&[
                "fit-sensors",
                "../s.xlsx",
                "--tape-error-mm",
                "3",
                "--out",
                "calibration.toml",
                "--force",
                "--format",
                "json",
                "--quiet",
            ]),
        );
        assert_eq!(
            o,
            vec![Setting {
                key: "tape_error_mm".into(),
                default: "2".into(),
                campaign: "3".into(),
                unit: "mm".into(),
            }]
        );
        assert!(
            overrides(
                &root(),
                &args(&["fit-sensors", "s.xlsx", "--tape-error-mm", "2"])
            )
            .is_empty()
        );
        // The report's plumbing (--out, --machine, ...) is never an override.
        let h = html(
            &root(),
            &args(&["pile", "--out", "pile", "--format", "json", "--quiet"]),
        );
        assert!(h.contains("Settings: the defaults"), "{h}");
    }

    #[test]
    fn a_switch_off_reads_as_the_campaign_key_false() {
        let o = overrides(&root(), &args(&["payload", "log.csv", "--no-minor-masses"]));
        assert_eq!(o.len(), 1, "{o:?}");
        assert_eq!(
            (
                o[0].key.as_str(),
                o[0].default.as_str(),
                o[0].campaign.as_str()
            ),
            ("minor_masses", "true", "false")
        );
        let h = html(&root(), &args(&["payload", "log.csv", "--no-minor-masses"]));
        assert!(
            h.contains("<h3>Settings the campaign overrides</h3>"),
            "{h}"
        );
        assert!(
            h.contains("<td>minor_masses</td><td>true</td><td>false</td>"),
            "{h}"
        );
    }
}
