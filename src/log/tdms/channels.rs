//! The log a TDMS file's objects make: one channel per `/'group'/'channel'` object
//! (values scaled by their `NI_Scale` properties, unit as written, x axis in s),
//! the file's and groups' properties, and the start time (ISO 8601, UTC).

use std::collections::{BTreeMap, HashMap};

use super::meta::{Object, Prop, Ty};
use super::scale::{first_scaler, iso_time, number_of_scales, prop_text, scale};
use super::{Reader, show, split_path};
use crate::log::{Channel, Log, LogFormat, XAxis};

impl Reader<'_> {
    /// The file's and groups' properties (a group's as `[group] name`), the root
    /// object and each group's object.
    fn file_properties(
        &self,
    ) -> (
        BTreeMap<String, String>,
        Option<usize>,
        HashMap<String, usize>,
    ) {
        let mut properties = BTreeMap::new();
        let mut group_props: HashMap<String, usize> = HashMap::new();
        let mut root = None;
        for (i, o) in self.objects.iter().enumerate() {
            match split_path(&o.path).as_deref() {
                Some([]) => root = Some(i),
                Some([g]) => {
                    group_props.insert(g.clone(), i);
                }
                _ => {}
            }
        }
        if let Some(r) = root {
            for (k, v) in &self.objects[r].props {
                properties.insert(k.clone(), prop_text(v));
            }
        }
        for o in &self.objects {
            if let Some([g]) = split_path(&o.path).as_deref() {
                for (k, v) in &o.props {
                    properties.insert(format!("[{g}] {k}"), prop_text(v));
                }
            }
        }
        (properties, root, group_props)
    }

    /// The log of everything read (notes as warnings, each kind once).
    pub(super) fn into_log(mut self) -> Log {
        let (properties, root, group_props) = self.file_properties();
        let mut channels = Vec::new();
        let mut start_time: Option<String> = None;
        let mut first_t0: Option<String> = None;
        let mut notes: Vec<(String, String)> = Vec::new();
        for i in 0..self.objects.len() {
            let parts = split_path(&self.objects[i].path);
            let (group, name) = match parts.as_deref() {
                Some([g, c]) => (g.clone(), c.clone()),
                Some([] | [_]) => continue,
                _ => {
                    notes.push((
                        "path".into(),
                        format!(
                            "object path {} is not /'group'/'channel'; left out",
                            show(&self.objects[i].path)
                        ),
                    ));
                    continue;
                }
            };
            let ty = self.objects[i].ty;
            if let Some(t) = ty
                && !t.numeric()
                && t != Ty::DaqmxRaw
            {
                notes.push((
                    format!("type {}", t.name()),
                    format!(
                        "channel {group}/{name} holds {} values; left out of the numeric channels",
                        t.name()
                    ),
                ));
                continue;
            }
            let chain: Vec<usize> = [Some(i), group_props.get(&group).copied(), root]
                .into_iter()
                .flatten()
                .collect();
            let raw_values = std::mem::take(&mut self.objects[i].values);
            let channel = format!("{group}/{name}");
            let values = channel_values(&self.objects, &chain, raw_values, &channel, &mut notes);
            let o = &mut self.objects[i];
            o.scaled = Vec::new();
            // A zero time is LabVIEW's "not set" (1904-01-01 00:00 UTC).
            if start_time.is_none()
                && let Some(Prop::Time(s, f)) = o.prop("wf_start_time")
                && (*s, *f) != (0, 0)
            {
                start_time = Some(iso_time(*s, *f));
            }
            let mut props: BTreeMap<String, String> = o
                .props
                .iter()
                .map(|(k, v)| (k.clone(), prop_text(v)))
                .collect();
            if let Some((s, f)) = o.t0 {
                let t = iso_time(s, f);
                if first_t0.is_none() {
                    first_t0 = Some(t.clone());
                }
                props.insert("t0".into(), t);
            }
            let (unit, x) = unit_and_axis(o);
            channels.push(Channel {
                name,
                group: Some(group),
                unit,
                values,
                x,
                properties: props,
            });
        }
        for (kind, text) in notes {
            self.warn(&kind, text);
        }
        Log {
            source: self.file.to_string(),
            format: LogFormat::Tdms,
            channels,
            labels: Vec::new(),
            start_time: start_time.or(first_t0),
            properties,
            warnings: self.warnings,
        }
    }
}

/// A channel's values: DAQmx raw data scaled by the first `NI_Scale` properties
/// along `chain` (the channel, its group, the file), plain values scaled too
/// unless already `scaled`; a failed scaling keeps the values, with a note.
fn channel_values(
    objs: &[Object],
    chain: &[usize],
    raw_values: Vec<f64>,
    channel: &str,
    notes: &mut Vec<(String, String)>,
) -> Vec<f64> {
    let o = &objs[chain[0]];
    let scaling_props = chain
        .iter()
        .map(|&k| &objs[k])
        .find(|k| number_of_scales(k).is_some_and(|n| n > 0));
    let already_scaled = o
        .prop("NI_Scaling_Status")
        .is_some_and(|p| matches!(p, Prop::Text(t) if t == "scaled"));
    if o.ty == Some(Ty::DaqmxRaw) {
        let Some(sp) = scaling_props else {
            notes.push((
                "noscale".into(),
                format!(
                    "channel {channel}: DAQmx raw data without NI_Scale properties; raw values kept"
                ),
            ));
            return first_scaler(&o.scaled);
        };
        return scale(sp, None, &o.scaled).unwrap_or_else(|e| {
            notes.push((
                "scale".into(),
                format!("channel {channel}: {e}; raw DAQmx values kept"),
            ));
            first_scaler(&o.scaled)
        });
    }
    match scaling_props {
        Some(sp) if !already_scaled => match scale(sp, Some(&raw_values), &o.scaled) {
            Ok(v) => v,
            Err(e) => {
                notes.push((
                    "scale".into(),
                    format!("channel {channel}: {e}; values kept unscaled"),
                ));
                raw_values
            }
        },
        _ => raw_values,
    }
}

/// A channel's unit (`unit_string`, as written) and x axis (`wf_increment`,
/// `wf_start_offset`, s).
fn unit_and_axis(o: &Object) -> (Option<String>, XAxis) {
    let unit = match o.prop("unit_string") {
        Some(Prop::Text(u)) if !u.is_empty() => Some(u.clone()),
        _ => None,
    };
    let x = match o.prop("wf_increment").and_then(Prop::as_f64) {
        Some(dx) => XAxis::Uniform {
            x0: o
                .prop("wf_start_offset")
                .and_then(Prop::as_f64)
                .unwrap_or(0.0),
            dx,
        },
        None => XAxis::None,
    };
    (unit, x)
}
