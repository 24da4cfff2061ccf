//! Channel map: which column of a log is which role (boom angle, lift piston
//! pressure, ...), in which unit; and the [`Frame`] a map makes of a [`Log`]: one
//! column per role, values in SI (V, A, Pa, rad, m, s, kg, N), time in seconds
//! since the first sample.
//!
//! The map file is TOML, schema 1:
//! ```toml
//! schema = 1
//! [time]
//! column = "Time"          # or: sample_rate_hz = 20.0
//! unit = "s"
//! [channels]
//! boom_angle    = { column = "Boom Angle", unit = "V" }
//! p_lift_piston = { column = "Lift Piston", unit = "bar" }
//! tdms_channel  = { group = "Measured Data", channel = "Dev1/ai0", unit = "V" }
//! ```
//! A map column matches a header with or without its bracketed unit (`Lift Piston`
//! matches `Lift Piston [bar]`); where the map's unit and the header's differ the map
//! wins and a note says so.

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use anyhow::{Context, bail};
use serde::Deserialize;

mod find;
mod frame;
mod time;

#[cfg(test)]
use find::edit_distance;
pub use find::find_channel;
pub use frame::{Column, Frame, output_unit};

use super::{Channel, Log, XAxis, split_unit};
use crate::console::Note;
use crate::units::{Quantity, Unit};
use time::{auto_time, fit_to_time, time_column};

/// The gyro/IMU roles (extra roles with a unit check; `payload --dynamics` and
/// `fit-dynamics` take rates and accelerations from them): `boom_rate` and
/// `bellcrank_rate` in deg/s (or rad/s), `boom_accel` in deg/s^2 (or rad/s^2). A
/// header named after one (`boom_rate [deg/s]`) maps to it without a map.
pub const RATE_ROLES: [&str; 3] = ["boom_rate", "bellcrank_rate", "boom_accel"];

/// What a mapped channel measures for loadercal.
#[derive(Debug, Clone, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Role {
    Time,
    BoomAngle,
    BellcrankAngle,
    PLiftPiston,
    PLiftRod,
    PTiltPiston,
    PTiltRod,
    L1ex,
    L2ex,
    /// Any other named channel (kept, converted, not used by the model).
    Extra(String),
}

impl Role {
    /// The fixed roles, in order.
    pub const FIXED: [Role; 9] = [
        Role::Time,
        Role::BoomAngle,
        Role::BellcrankAngle,
        Role::PLiftPiston,
        Role::PLiftRod,
        Role::PTiltPiston,
        Role::PTiltRod,
        Role::L1ex,
        Role::L2ex,
    ];

    /// The role's name as maps and outputs spell it.
    pub fn as_str(&self) -> &str {
        match self {
            Role::Time => "time",
            Role::BoomAngle => "boom_angle",
            Role::BellcrankAngle => "bellcrank_angle",
            Role::PLiftPiston => "p_lift_piston",
            Role::PLiftRod => "p_lift_rod",
            Role::PTiltPiston => "p_tilt_piston",
            Role::PTiltRod => "p_tilt_rod",
            Role::L1ex => "l1ex",
            Role::L2ex => "l2ex",
            Role::Extra(name) => name,
        }
    }

    /// The role a name stands for (an unknown name is an extra channel).
    pub fn from_name(name: &str) -> Role {
        Role::FIXED
            .iter()
            .find(|r| r.as_str() == name)
            .cloned()
            .unwrap_or_else(|| Role::Extra(name.to_string()))
    }

    /// The quantities a channel in this role may be given in (raw sensor signals
    /// are voltages or currents until a calibration turns them into physics).
    pub fn accepts(&self, q: Quantity) -> bool {
        use Quantity::*;
        match self {
            Role::Time => q == Time,
            Role::BoomAngle | Role::BellcrankAngle => matches!(q, Voltage | Current | Angle),
            Role::PLiftPiston | Role::PLiftRod | Role::PTiltPiston | Role::PTiltRod => {
                matches!(q, Voltage | Current | Pressure)
            }
            Role::L1ex | Role::L2ex => matches!(q, Voltage | Current | Length),
            Role::Extra(n) if n == "boom_accel" => q == AngularAcceleration,
            Role::Extra(n) if RATE_ROLES.contains(&n.as_str()) => q == AngularRate,
            Role::Extra(_) => true,
        }
    }

    fn expected(&self) -> &'static str {
        match self {
            Role::Time => "a time (s, ms)",
            Role::BoomAngle | Role::BellcrankAngle => {
                "a voltage, current or angle (V, mV, mA, deg, rad)"
            }
            Role::PLiftPiston | Role::PLiftRod | Role::PTiltPiston | Role::PTiltRod => {
                "a voltage, current or pressure (V, mV, mA, bar, mbar, psi, MPa, kPa, Pa)"
            }
            Role::L1ex | Role::L2ex => "a voltage, current or length (V, mV, mA, m, mm)",
            Role::Extra(n) if n == "boom_accel" => "an angular acceleration (deg/s^2, rad/s^2)",
            Role::Extra(n) if RATE_ROLES.contains(&n.as_str()) => "an angular rate (deg/s, rad/s)",
            Role::Extra(_) => "a unit",
        }
    }
}

impl fmt::Display for Role {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl serde::Serialize for Role {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// Which channel of a log: its name (header, LVM/TDMS channel name) and optionally
/// its group (sheet for spreadsheets, group for TDMS).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Selector {
    pub group: Option<String>,
    pub name: String,
}

impl fmt::Display for Selector {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.group {
            Some(g) => write!(f, "\"{g}/{}\"", self.name),
            None => write!(f, "\"{}\"", self.name),
        }
    }
}

/// One mapped channel: where it is and the unit the log gives it in (None: take
/// the unit from the header).
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelSpec {
    pub selector: Selector,
    pub unit: Option<Unit>,
}

/// Where time comes from.
#[derive(Debug, Clone, PartialEq)]
pub enum TimeSpec {
    /// A column of the log.
    Column(ChannelSpec),
    /// Samples at a fixed rate, the first at t = 0.
    SampleRate(f64),
    /// Not given: a column named `time`, else the channels' own x axis.
    Auto,
}

/// A validated channel map.
#[derive(Debug, Clone, PartialEq)]
pub struct ChannelMap {
    pub time: TimeSpec,
    /// Every role except time.
    pub channels: BTreeMap<Role, ChannelSpec>,
    /// `synthetic = true | false`: whether the log is SYNTHETIC (generated, not
    /// measured), above what the log or its name says ([`super::synthetic`]).
    pub synthetic: Option<bool>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMap {
    schema: u32,
    synthetic: Option<bool>,
    time: Option<RawTime>,
    #[serde(default)]
    channels: BTreeMap<String, RawChannel>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawTime {
    column: Option<String>,
    group: Option<String>,
    sheet: Option<String>,
    channel: Option<String>,
    sample_rate_hz: Option<f64>,
    unit: Option<String>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawChannel {
    column: Option<String>,
    group: Option<String>,
    sheet: Option<String>,
    channel: Option<String>,
    unit: Option<String>,
}

fn selector(
    what: &str,
    column: Option<String>,
    group: Option<String>,
    sheet: Option<String>,
    channel: Option<String>,
) -> anyhow::Result<Selector> {
    if group.is_some() && sheet.is_some() {
        bail!("{what}: give `group` or `sheet`, not both");
    }
    let group = group.or(sheet);
    let name = match (column, channel) {
        (Some(c), None) | (None, Some(c)) => c,
        (Some(_), Some(_)) => bail!("{what}: give `column` or `channel`, not both"),
        (None, None) => bail!("{what}: missing `column` (or `group` and `channel` for TDMS)"),
    };
    if name.trim().is_empty() {
        bail!("{what}: the column name is empty");
    }
    Ok(Selector { group, name })
}

fn unit(what: &str, u: Option<String>) -> anyhow::Result<Option<Unit>> {
    u.map(|u| {
        u.parse::<Unit>()
            .with_context(|| format!("{what}: bad unit"))
    })
    .transpose()
}

impl ChannelMap {
    /// Reads and validates a map file.
    pub fn load(path: &Path) -> anyhow::Result<ChannelMap> {
        let text = crate::input::read_text(path, "the channel map")?;
        ChannelMap::from_toml(&text).with_context(|| format!("{}", path.display()))
    }

    /// Parses and validates map text (errors name the key; the caller adds the file).
    pub fn from_toml(text: &str) -> anyhow::Result<ChannelMap> {
        let raw: RawMap = crate::input::parse_toml(text, "")?;
        if raw.schema != 1 {
            bail!(
                "schema {} is not supported (expected schema = 1)",
                raw.schema
            );
        }
        let time = match raw.time {
            None => TimeSpec::Auto,
            Some(t) => {
                let has_col = t.column.is_some() || t.channel.is_some();
                match (has_col, t.sample_rate_hz) {
                    (true, Some(_)) => bail!("[time]: give `column` or `sample_rate_hz`, not both"),
                    (false, Some(hz)) => {
                        if !(hz.is_finite() && hz > 0.0) {
                            bail!(
                                "[time]: sample_rate_hz = {hz} must be a positive number of samples per second"
                            );
                        }
                        if t.group.is_some() || t.sheet.is_some() {
                            bail!("[time]: `group`/`sheet` needs a `column`");
                        }
                        TimeSpec::SampleRate(hz)
                    }
                    (_, None) => {
                        let sel = selector("[time]", t.column, t.group, t.sheet, t.channel)?;
                        let unit = unit("[time]", t.unit)?;
                        if let Some(u) = unit
                            && !Role::Time.accepts(u.quantity())
                        {
                            bail!("[time]: unit {u} is not a time (expected s or ms)");
                        }
                        TimeSpec::Column(ChannelSpec {
                            selector: sel,
                            unit,
                        })
                    }
                }
            }
        };
        let mut channels = BTreeMap::new();
        for (key, c) in raw.channels {
            let what = format!("channels.{key}");
            if key == "time" {
                bail!("{what}: time goes in the [time] table");
            }
            if !key
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || ch == '_')
            {
                bail!("{what}: a role name holds only letters, digits and `_`");
            }
            let role = Role::from_name(&key);
            let sel = selector(&what, c.column, c.group, c.sheet, c.channel)?;
            let unit = unit(&what, c.unit)?;
            if let Some(u) = unit
                && !role.accepts(u.quantity())
            {
                bail!(
                    "{what}: unit {u} does not fit the role (expected {})",
                    role.expected()
                );
            }
            channels.insert(
                role,
                ChannelSpec {
                    selector: sel,
                    unit,
                },
            );
        }
        // One column is one role: two roles on one column is a typo in the map.
        let mut used: Vec<(&Selector, String)> = Vec::new();
        if let TimeSpec::Column(c) = &time {
            used.push((&c.selector, "[time]".into()));
        }
        for (role, spec) in &channels {
            let here = format!("channels.{}", role.as_str());
            if let Some((_, first)) = used.iter().find(|(s, _)| **s == spec.selector) {
                bail!(
                    "{here}: column {} is mapped by {first} already; a column is one role",
                    spec.selector
                );
            }
            used.push((&spec.selector, here));
        }
        Ok(ChannelMap {
            time,
            channels,
            synthetic: raw.synthetic,
        })
    }

    /// A map from (role, column, unit) entries; a `Role::Time` entry is the time
    /// column (without one, time is [`TimeSpec::Auto`]).
    pub fn from_columns<'a>(
        entries: impl IntoIterator<Item = (Role, &'a str, Unit)>,
    ) -> ChannelMap {
        let mut map = ChannelMap {
            synthetic: None,
            time: TimeSpec::Auto,
            channels: BTreeMap::new(),
        };
        for (role, column, unit) in entries {
            let spec = ChannelSpec {
                selector: Selector {
                    group: None,
                    name: column.to_string(),
                },
                unit: Some(unit),
            };
            if role == Role::Time {
                map.time = TimeSpec::Column(spec);
            } else {
                map.channels.insert(role, spec);
            }
        }
        map
    }

    /// The map as schema-1 TOML text (deterministic: roles in order).
    pub fn to_toml(&self) -> String {
        fn q(s: &str) -> String {
            toml::Value::String(s.to_string()).to_string()
        }
        fn spec(s: &ChannelSpec) -> Vec<(String, String)> {
            let mut kv = Vec::new();
            match &s.selector.group {
                Some(g) => {
                    kv.push(("group".into(), q(g)));
                    kv.push(("channel".into(), q(&s.selector.name)));
                }
                None => kv.push(("column".into(), q(&s.selector.name))),
            }
            if let Some(u) = s.unit {
                kv.push(("unit".into(), q(u.label())));
            }
            kv
        }
        let mut out = String::from("schema = 1\n");
        match &self.time {
            TimeSpec::Auto => {}
            TimeSpec::SampleRate(hz) => {
                out.push_str(&format!("\n[time]\nsample_rate_hz = {hz:?}\n"))
            }
            TimeSpec::Column(s) => {
                out.push_str("\n[time]\n");
                for (k, v) in spec(s) {
                    out.push_str(&format!("{k} = {v}\n"));
                }
            }
        }
        out.push_str("\n[channels]\n");
        let width = self
            .channels
            .keys()
            .map(|r| r.as_str().len())
            .max()
            .unwrap_or(0);
        for (role, s) in &self.channels {
            let body: Vec<String> = spec(s)
                .into_iter()
                .map(|(k, v)| format!("{k} = {v}"))
                .collect();
            out.push_str(&format!(
                "{:width$} = {{ {} }}\n",
                role.as_str(),
                body.join(", ")
            ));
        }
        out
    }

    /// A map made by matching header names to role names (`p_lift_piston [bar]`,
    /// `Boom Angle (V)`, `time`), units from the headers. Notes say what was skipped.
    pub fn from_headers(log: &Log) -> (ChannelMap, Vec<Note>) {
        let mut notes = Vec::new();
        let mut map = ChannelMap {
            synthetic: None,
            time: TimeSpec::Auto,
            channels: BTreeMap::new(),
        };
        for ch in &log.channels {
            let (bare, _) = split_unit(&ch.name);
            let norm = normalise(bare);
            let rate = RATE_ROLES
                .contains(&norm.as_str())
                .then(|| Role::Extra(norm.clone()));
            let Some(role) = Role::FIXED
                .iter()
                .find(|r| r.as_str() == norm)
                .or(rate.as_ref())
            else {
                continue;
            };
            let sel = Selector {
                group: ch.group.clone(),
                name: ch.name.clone(),
            };
            if *role == Role::Time {
                if matches!(map.time, TimeSpec::Auto) {
                    map.time = TimeSpec::Column(ChannelSpec {
                        selector: sel,
                        unit: None,
                    });
                }
                continue;
            }
            if map.channels.contains_key(role) {
                notes.push(Note::info(format!(
                    "{}: column \"{}\" also matches role {role}; the first one is used",
                    log.source, ch.name
                )));
                continue;
            }
            map.channels.insert(
                role.clone(),
                ChannelSpec {
                    selector: sel,
                    unit: None,
                },
            );
        }
        super::labels::event_from_headers(log, &mut map);
        (map, notes)
    }

    /// Applies the map to a log: finds every column, converts to SI, builds time.
    /// `map_used` says where the map came from (kept in the frame for messages).
    pub fn apply(&self, log: &Log, map_used: &str) -> anyhow::Result<(Frame, Vec<Note>)> {
        self.apply_inner(log, map_used, true)
    }

    /// Like [`ChannelMap::apply`], with every check, but the role columns keep no
    /// values (`values` empty): for `inspect`, which needs only the time and the roles.
    pub fn apply_roles(&self, log: &Log, map_used: &str) -> anyhow::Result<(Frame, Vec<Note>)> {
        self.apply_inner(log, map_used, false)
    }

    fn apply_inner(
        &self,
        log: &Log,
        map_used: &str,
        with_values: bool,
    ) -> anyhow::Result<(Frame, Vec<Note>)> {
        let mut notes = Vec::new();
        let mut columns = BTreeMap::new();
        let mut lens: BTreeMap<Role, usize> = BTreeMap::new();
        let mut first_x: Option<&XAxis> = None;
        let mut label_roles = Vec::new();
        for (role, spec) in &self.channels {
            let Some(idx) = super::labels::channel_or_label(log, role, spec, &mut label_roles)?
            else {
                continue;
            };
            let ch = &log.channels[idx];
            let unit = resolve_unit(log, role, spec, ch, &mut notes)?;
            if first_x.is_none() && ch.x != XAxis::None {
                first_x = Some(&ch.x);
            }
            let f = unit.to_si();
            let values = if with_values {
                ch.values.iter().map(|v| v * f).collect()
            } else {
                Vec::new()
            };
            lens.insert(role.clone(), ch.values.len());
            columns.insert(
                role.clone(),
                Column {
                    values,
                    unit,
                    column: ch.name.clone(),
                },
            );
        }
        let mut start_time = log.start_time.clone();
        let longest = lens.values().copied().max();
        let time: Vec<f64> = match &self.time {
            TimeSpec::SampleRate(hz) => (0..longest.unwrap_or(0)).map(|i| i as f64 / hz).collect(),
            TimeSpec::Column(spec) => time_column(log, spec, &mut notes, &mut start_time)?,
            TimeSpec::Auto => {
                let time = auto_time(log, map_used, first_x, longest)?;
                notes.extend(time.notes);
                if let Some(st) = time.start_time {
                    start_time = st;
                }
                time.values
            }
        };
        let n = time.len();
        fit_to_time(&mut columns, &lens, n, log, with_values, &mut notes);
        let labels = super::labels::mapped(log, &label_roles, n, &mut notes)?;
        let frame = Frame {
            source: log.source.clone(),
            synthetic: super::synthetic::of_log(log, self.synthetic),
            time,
            start_time,
            columns,
            labels,
            map_used: map_used.to_string(),
        };
        Ok((frame, notes))
    }
}

/// Lower case, runs of spaces/dashes/dots as one `_` (header -> role name).
pub(crate) fn normalise(s: &str) -> String {
    let mut out = String::new();
    for c in s.trim().chars() {
        if c.is_alphanumeric() {
            out.extend(c.to_lowercase());
        } else if !out.ends_with('_') && !out.is_empty() {
            out.push('_');
        }
    }
    while out.ends_with('_') {
        out.pop();
    }
    out
}

fn resolve_unit(
    log: &Log,
    role: &Role,
    spec: &ChannelSpec,
    ch: &Channel,
    notes: &mut Vec<Note>,
) -> anyhow::Result<Unit> {
    let header = ch.unit.as_deref().map(str::trim).filter(|u| !u.is_empty());
    let unit = match (spec.unit, header) {
        (Some(u), Some(h)) => {
            match h.parse::<Unit>() {
                Ok(hu) if hu == u => {}
                _ => notes.push(Note::warning(format!(
                    "{}: channel \"{}\" ({role}): the log says {h}, the map says {u}; using {u}",
                    log.source, ch.name
                ))),
            }
            u
        }
        (Some(u), None) => u,
        (None, Some(h)) => h.parse::<Unit>().map_err(|e| {
            anyhow::anyhow!(
                "{}: channel \"{}\" ({role}): {e}; give `unit = ...` in the map",
                log.source,
                ch.name
            )
        })?,
        (None, None) => bail!(
            "{}: channel \"{}\" ({role}) has no unit; give `unit = ...` in the map",
            log.source,
            ch.name
        ),
    };
    if !role.accepts(unit.quantity()) {
        bail!(
            "{}: channel \"{}\" ({role}): unit {unit} does not fit the role (expected {})",
            log.source,
            ch.name,
            role.expected()
        );
    }
    Ok(unit)
}

#[cfg(test)]
mod tests {
    use super::*;

    const ISSUE_MAP: &str = r#"
schema = 1
[time]
column = "Time"
unit = "s"
[channels]
boom_angle      = { column = "Boom Angle", unit = "V" }
bellcrank_angle = { column = "Bellcrank Angle", unit = "V" }
p_lift_piston   = { column = "Lift Piston", unit = "bar" }
p_lift_rod      = { column = "Lift Rod", unit = "bar" }
p_tilt_piston   = { column = "Tilt Piston", unit = "bar" }
p_tilt_rod      = { column = "Tilt Rod", unit = "bar" }
"#;

    #[test]
    fn the_issue_map_parses_and_round_trips_through_to_toml() {
        let m = ChannelMap::from_toml(ISSUE_MAP).unwrap();
        assert_eq!(m.channels.len(), 6);
        assert_eq!(m.channels[&Role::PLiftPiston].unit, Some(Unit::Bar));
        let again = ChannelMap::from_toml(&m.to_toml()).unwrap();
        assert_eq!(again, m);
    }

    #[test]
    fn unknown_fields_and_bad_units_are_errors_naming_the_key() {
        let e = ChannelMap::from_toml("schema = 1\n[channels]\nboom_angle = { colum = \"A\" }\n")
            .unwrap_err();
        assert!(format!("{e:#}").contains("colum"), "{e:#}");
        let e = ChannelMap::from_toml(
            "schema = 1\n[channels]\nboom_angle = { column = \"A\", unit = \"kg\" }\n",
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("channels.boom_angle"), "{e:#}");
        let e = ChannelMap::from_toml(
            "schema = 1\n[channels]\nx = { column = \"A\", unit = \"furlong\" }\n",
        )
        .unwrap_err();
        assert!(format!("{e:#}").contains("furlong"), "{e:#}");
    }

    #[test]
    fn roles_order_and_names() {
        assert!(Role::Time < Role::BoomAngle && Role::L2ex < Role::Extra("a".into()));
        for r in Role::FIXED {
            assert_eq!(Role::from_name(r.as_str()), r);
        }
        assert_eq!(Role::from_name("oil_temp"), Role::Extra("oil_temp".into()));
    }

    #[test]
    fn edit_distance_counts_single_edits() {
        // "kitten" -> "sitting": k->s, e->i, +g = 3 edits.
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(normalise("Lift Piston"), "lift_piston");
        assert_eq!(normalise(" P-tilt rod "), "p_tilt_rod");
    }
}
