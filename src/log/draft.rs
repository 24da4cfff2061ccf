//! A draft channel map from a log's headers (`inspect LOG --write-map PATH`): each
//! role takes the channel whose name reads like it ("Boom Angle \[V\]", "P lift head",
//! "Tilt cyl rod pressure", "X_Value" for time), with the unit the file gives. It is
//! a draft: the text says so, lists the roles it found no channel for and the
//! channels it left out, and a person checks it before use. No unit is converted
//! here; units are the labels found in the file when loadercal reads them.

use std::collections::BTreeSet;

use super::map::{ChannelMap, ChannelSpec, Role, Selector, TimeSpec};
use super::{Log, split_unit};
use crate::units::Unit;

/// Words a channel name is split into (lower case, letters and digits).
fn words(name: &str) -> Vec<String> {
    let (bare, _) = split_unit(name);
    let mut out = Vec::new();
    let mut cur = String::new();
    for c in bare.chars() {
        if c.is_alphanumeric() {
            cur.extend(c.to_lowercase());
        } else if !cur.is_empty() {
            out.push(std::mem::take(&mut cur));
        }
    }
    if !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// How well the words of a name match `role` (0 = not at all).
fn score(role: &Role, w: &[String]) -> u32 {
    let has = |set: &[&str]| w.iter().any(|x| set.contains(&x.as_str()));
    let joined = w.join("_");
    if joined == role.as_str() {
        return 10;
    }
    let lift = has(&["lift", "boom", "hoist", "l1"]);
    let tilt = has(&["tilt", "bucket", "crowd", "l2"]);
    let piston = has(&[
        "piston", "head", "cap", "bottom", "base", "pist", "bore", "a",
    ]);
    let rod = has(&["rod", "annulus", "ring", "b"]);
    let pressure = has(&["p", "pressure", "press", "druck"]) || piston || rod;
    let extension = has(&[
        "ex",
        "ext",
        "extension",
        "stroke",
        "length",
        "position",
        "pos",
        "l1ex",
        "l2ex",
    ]);
    let angle = has(&["angle", "ang", "inclination", "incl", "rotation"]);
    let bellcrank =
        has(&["bellcrank", "rocker", "lever", "zbar"]) || (has(&["bell"]) && has(&["crank"]));
    match role {
        Role::Time => {
            u32::from(has(&["time", "t", "zeit", "timestamp", "x_value"]) || joined == "x_value")
                * 5
        }
        Role::BellcrankAngle => u32::from(bellcrank) * (3 + u32::from(angle)),
        Role::BoomAngle => {
            u32::from(has(&["boom", "arm"]) && !bellcrank && (angle || !pressure && !extension)) * 4
        }
        Role::PLiftPiston => u32::from(lift && piston && !rod && !extension && !angle) * 4,
        Role::PLiftRod => u32::from(lift && rod && !piston && !extension && !angle) * 4,
        Role::PTiltPiston => u32::from(tilt && piston && !rod && !extension && !angle) * 4,
        Role::PTiltRod => u32::from(tilt && rod && !piston && !extension && !angle) * 4,
        Role::L1ex => u32::from(lift && extension) * 4,
        Role::L2ex => u32::from(tilt && extension) * 4,
        Role::Extra(_) => 0,
    }
}

/// A drafted map and what it could not place.
#[derive(Debug, Clone)]
pub struct Draft {
    pub map: ChannelMap,
    /// Roles no channel matched.
    pub missing: Vec<Role>,
    /// Channels no role took: (name, unit label).
    pub unused: Vec<(String, Option<String>)>,
}

/// Drafts a map: for each fixed role the best-scoring channel not taken yet (ties:
/// the first in the file). A unit label loadercal reads is written; others are
/// left for the user (the note says which).
pub fn draft(log: &Log) -> Draft {
    let names: Vec<Vec<String>> = log.channels.iter().map(|c| words(&c.name)).collect();
    let mut taken = BTreeSet::new();
    let mut map = ChannelMap {
        time: TimeSpec::Auto,
        channels: Default::default(),
        synthetic: None,
    };
    let mut missing = Vec::new();
    for role in Role::FIXED.iter() {
        let best = (0..log.channels.len())
            .filter(|i| !taken.contains(i))
            .map(|i| (score(role, &names[i]), i))
            .filter(|(s, _)| *s > 0)
            .fold(None, |acc: Option<(u32, usize)>, (s, i)| match acc {
                Some((bs, _)) if bs >= s => acc,
                _ => Some((s, i)),
            });
        let Some((_, i)) = best else {
            if *role != Role::Time {
                missing.push(role.clone());
            }
            continue;
        };
        taken.insert(i);
        let ch = &log.channels[i];
        let spec = ChannelSpec {
            selector: Selector {
                group: ch.group.clone(),
                name: ch.name.clone(),
            },
            unit: ch.unit.as_deref().and_then(|u| u.parse::<Unit>().ok()),
        };
        if *role == Role::Time {
            map.time = TimeSpec::Column(spec);
        } else {
            map.channels.insert(role.clone(), spec);
        }
    }
    let unused = log
        .channels
        .iter()
        .enumerate()
        .filter(|(i, _)| !taken.contains(i))
        .map(|(_, c)| (c.name.clone(), c.unit.clone()))
        .collect();
    Draft {
        map,
        missing,
        unused,
    }
}

impl Draft {
    /// The map as TOML with a header saying it is a draft and comments for what
    /// is missing or unused. `source` names the log.
    pub fn to_toml(&self, source: &str) -> String {
        let mut s = format!(
            "# DRAFT channel map drafted by `loadercal inspect --write-map` from the headers of\n\
             # {source}. Check every line: the column each role reads and its unit.\n\
             # Roles: time, boom_angle, bellcrank_angle, p_lift_piston, p_lift_rod,\n\
             # p_tilt_piston, p_tilt_rod, l1ex, l2ex (sensor outputs in V or mA need a calibration).\n"
        );
        if matches!(self.map.time, TimeSpec::Auto) {
            s.push_str("# No time column found: time is the channels' own x axis, or give\n# [time] sample_rate_hz = ...\n");
        }
        for (role, spec) in &self.map.channels {
            if spec.unit.is_none() {
                s.push_str(&format!(
                    "# {role}: no unit loadercal reads in the file; add unit = \"...\"\n"
                ));
            }
        }
        s.push_str(&self.map.to_toml());
        if !self.missing.is_empty() {
            s.push_str(
                "\n# Roles no column matched (fill in, or leave out what the log does not hold):\n",
            );
            for r in &self.missing {
                s.push_str(&format!("# {r} = {{ column = \"...\", unit = \"...\" }}\n"));
            }
        }
        if !self.unused.is_empty() {
            s.push_str("\n# Columns left out (an extra role name keeps one, e.g. oil_temp = { column = ... }):\n");
            for (name, unit) in &self.unused {
                let u = unit
                    .as_deref()
                    .map(|u| format!(" [{u}]"))
                    .unwrap_or_default();
                s.push_str(&format!("#   {name:?}{u}\n"));
            }
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::log::{Channel, LogFormat, XAxis};

    fn log(names: &[(&str, &str)]) -> Log {
        Log {
            source: "t.csv".into(),
            format: LogFormat::Csv,
            channels: names
                .iter()
                .map(|(n, u)| Channel {
                    name: n.to_string(),
                    group: None,
                    unit: Some(u.to_string()),
                    values: vec![0.0],
                    x: XAxis::None,
                    properties: Default::default(),
                })
                .collect(),
            labels: Vec::new(),
            start_time: None,
            properties: Default::default(),
            warnings: Vec::new(),
        }
    }

    #[test]
    fn lab_style_headers_find_their_roles() {
        let l = log(&[
            ("Zeit", "s"),
            ("Oil temp", "degC"),
            ("P lift head", "bar"),
            ("P lift rod", "bar"),
            ("Bucket cyl cap pressure", "psi"),
            ("Bucket cyl rod pressure", "psi"),
            ("Boom angle sensor", "V"),
            ("Bell crank angle", "V"),
        ]);
        let d = draft(&l);
        let col = |r: Role| d.map.channels[&r].selector.name.clone();
        assert_eq!(col(Role::PLiftPiston), "P lift head");
        assert_eq!(col(Role::PLiftRod), "P lift rod");
        assert_eq!(col(Role::PTiltPiston), "Bucket cyl cap pressure");
        assert_eq!(col(Role::PTiltRod), "Bucket cyl rod pressure");
        assert_eq!(col(Role::BoomAngle), "Boom angle sensor");
        assert_eq!(col(Role::BellcrankAngle), "Bell crank angle");
        assert!(matches!(&d.map.time, TimeSpec::Column(s) if s.selector.name == "Zeit"));
        assert_eq!(d.missing, vec![Role::L1ex, Role::L2ex]);
        assert_eq!(d.unused.len(), 1);
        // The text is a valid map with the same roles.
        let text = d.to_toml("t.csv");
        let back = ChannelMap::from_toml(&text).unwrap();
        assert_eq!(back, d.map);
        assert!(text.contains("DRAFT") && text.contains("# l1ex = "));
    }
}
