//! Label (text) channels: a log column of text, such as an `Event` column of
//! `dump, fast`, `start`, a truck number or TRUE/FALSE, kept beside the numeric
//! channels of a [`super::Log`] instead of making the file unreadable.
//!
//! A label channel holds one text (or a blank) per sample, interned: each distinct
//! text once, in the order it first appears, and a code per sample. It has no unit
//! and no frame or sign; analyses ignore it unless a channel map gives it a role
//! (the `event` role, see [`EVENT_ROLE`]), and then it travels in
//! [`super::Frame::labels`] sample for sample with the numeric roles.

use std::collections::{BTreeMap, HashMap};

use crate::console::Note;

/// The role name a label channel of events (dump, truck change, ...) takes in a
/// channel map (`event = { column = "Event" }`); a header named `Event` maps to it
/// without a map.
pub const EVENT_ROLE: &str = "event";

/// The code of a blank sample.
const BLANK: u32 = u32::MAX;

/// One text or a blank per sample, each distinct text stored once.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Labels {
    /// The distinct texts, in the order they first appear.
    pub texts: Vec<String>,
    /// Per sample: an index into `texts`, or `u32::MAX` for a blank.
    codes: Vec<u32>,
}

impl Labels {
    /// `n` blank samples.
    pub fn blank(n: usize) -> Labels {
        Labels {
            texts: Vec::new(),
            codes: vec![BLANK; n],
        }
    }

    /// Labels from `n` samples and the (sample, text) cells that are not blank
    /// (an empty or all-space text is a blank; a later cell for a sample wins).
    pub fn from_cells<S: AsRef<str>>(
        n: usize,
        cells: impl IntoIterator<Item = (usize, S)>,
    ) -> Labels {
        let mut b = Builder::new(n);
        for (i, t) in cells {
            b.set(i, t.as_ref());
        }
        b.finish()
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.codes.len()
    }

    pub fn is_empty(&self) -> bool {
        self.codes.is_empty()
    }

    /// The text of sample `i` (None: blank or past the end).
    pub fn get(&self, i: usize) -> Option<&str> {
        match self.codes.get(i) {
            Some(&c) if c != BLANK => Some(self.texts[c as usize].as_str()),
            _ => None,
        }
    }

    /// Samples that hold a text.
    pub fn filled(&self) -> usize {
        self.codes.iter().filter(|&&c| c != BLANK).count()
    }

    /// Pads with blanks or cuts to `n` samples (as the numeric roles of a frame).
    pub fn resize(&mut self, n: usize) {
        self.codes.resize(n, BLANK);
    }

    /// Every sample's text (None for blanks), in order.
    pub fn iter(&self) -> impl Iterator<Item = Option<&str>> + '_ {
        (0..self.len()).map(|i| self.get(i))
    }
}

/// Builds [`Labels`] sample by sample.
#[derive(Debug)]
pub struct Builder {
    index: HashMap<String, u32>,
    labels: Labels,
}

impl Builder {
    /// `n` samples, all blank until set.
    pub fn new(n: usize) -> Builder {
        Builder {
            index: HashMap::new(),
            labels: Labels::blank(n),
        }
    }

    /// Sets sample `i` (growing the samples as needed); a blank text leaves it blank.
    pub fn set(&mut self, i: usize, text: &str) {
        let t = text.trim();
        if t.is_empty() {
            return;
        }
        if i >= self.labels.codes.len() {
            self.labels.codes.resize(i + 1, BLANK);
        }
        let code = match self.index.get(t) {
            Some(&c) => c,
            None => {
                let c = self.labels.texts.len() as u32;
                self.labels.texts.push(t.to_string());
                self.index.insert(t.to_string(), c);
                c
            }
        };
        self.labels.codes[i] = code;
    }

    pub fn finish(self) -> Labels {
        self.labels
    }
}

/// A label channel of a log.
#[derive(Debug, Clone, PartialEq)]
pub struct LabelChannel {
    /// The header as the file gives it.
    pub name: String,
    /// Sheet (xlsx/ods) or None.
    pub group: Option<String>,
    pub labels: Labels,
    /// What the reader knows of it (`first_row`, `column`).
    pub properties: BTreeMap<String, String>,
}

/// A mapped label channel in a [`super::Frame`].
#[derive(Debug, Clone, PartialEq)]
pub struct LabelColumn {
    /// The log's column (channel) name.
    pub column: String,
    pub labels: Labels,
}

/// A label channel from a column's numbers (kept as text, as printed: `3`, `1.5`)
/// and its text cells (sample, text).
pub(crate) fn from_column(
    name: String,
    group: Option<String>,
    values: &[f64],
    texts: Vec<(usize, String)>,
    properties: BTreeMap<String, String>,
) -> LabelChannel {
    let numbers = values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .map(|(i, v)| (i, v.to_string()));
    LabelChannel {
        name,
        group,
        labels: Labels::from_cells(values.len(), numbers.chain(texts)),
        properties,
    }
}

/// The warning for a column blank in the first rows that holds text further down
/// (read as a label channel): the column and its first text.
pub(crate) fn late_text_warning(source: &str, name: &str, texts: &[(usize, String)]) -> String {
    let (at, text) = texts
        .iter()
        .min_by_key(|(r, _)| *r)
        .map_or((0, ""), |(r, t)| (*r, t.as_str()));
    format!(
        "{source}: column {}: blank in the first rows, then text ({} at sample {at}): read as a label (text) channel",
        crate::input::quote(name),
        crate::input::quote(text)
    )
}

/// The numeric channel a map's spec names (its index), else None with the label
/// channel of that name put in `labels`; neither is [`super::map::find_channel`]'s
/// error.
pub(crate) fn channel_or_label<'a>(
    log: &super::Log,
    role: &'a super::Role,
    spec: &'a super::map::ChannelSpec,
    labels: &mut Vec<(&'a super::Role, &'a super::map::ChannelSpec, usize)>,
) -> anyhow::Result<Option<usize>> {
    match super::map::find_channel(log, &spec.selector) {
        Ok(i) => Ok(Some(i)),
        Err(e) => match find_label(log, &spec.selector) {
            Some(j) => {
                labels.push((role, spec, j));
                Ok(None)
            }
            None => Err(e),
        },
    }
}

/// The label channel a map's selector names: the exact name, then ignoring case
/// and spacing (None: no label channel of that name).
pub fn find_label(log: &super::Log, sel: &super::map::Selector) -> Option<usize> {
    let in_group = |c: &LabelChannel| sel.group.is_none() || c.group == sel.group;
    let want = sel.name.trim();
    let norm = super::map::normalise(want);
    (0..log.labels.len())
        .find(|&i| in_group(&log.labels[i]) && log.labels[i].name.trim() == want)
        .or_else(|| {
            (0..log.labels.len()).find(|&i| {
                in_group(&log.labels[i]) && super::map::normalise(&log.labels[i].name) == norm
            })
        })
}

/// The label channels a map gives roles, as frame columns of `n` samples (notes
/// say where a channel's length differs). Only extra roles (`event`, any other
/// name) take text: a fixed role such as `p_lift_piston` on a text column, or a
/// unit on one, is an error naming the channel.
pub(crate) fn mapped(
    log: &super::Log,
    roles: &[(&super::Role, &super::map::ChannelSpec, usize)],
    n: usize,
    notes: &mut Vec<Note>,
) -> anyhow::Result<BTreeMap<super::Role, LabelColumn>> {
    let mut out = BTreeMap::new();
    for &(role, spec, j) in roles {
        let ch = &log.labels[j];
        let example = ch.labels.texts.first().map(|t| crate::input::quote(t));
        let example = example.map_or(String::new(), |t| format!(" such as {t}"));
        if !matches!(role, super::Role::Extra(_)) {
            anyhow::bail!(
                "{}: channel \"{}\" ({role}) is a text (label) column{example}; the role needs numbers",
                log.source,
                ch.name
            );
        }
        if let Some(u) = spec.unit {
            anyhow::bail!(
                "{}: channel \"{}\" ({role}) is a text (label) column{example}; it takes no unit (the map says {u})",
                log.source,
                ch.name
            );
        }
        let len = ch.labels.len();
        if len != n {
            notes.push(Note::warning(format!(
                "{}: label channel \"{}\" ({role}) has {len} samples, time has {n}; {}",
                log.source,
                ch.name,
                if len < n {
                    "the rest are blanks"
                } else {
                    "the extra ones are dropped"
                }
            )));
        }
        let mut labels = ch.labels.clone();
        labels.resize(n);
        out.insert(
            role.clone(),
            LabelColumn {
                column: ch.name.clone(),
                labels,
            },
        );
    }
    Ok(out)
}

/// A header map (no map file) gives a label channel named `Event` the event role.
pub(crate) fn event_from_headers(log: &super::Log, map: &mut super::ChannelMap) {
    let role = super::Role::Extra(EVENT_ROLE.to_string());
    if map.channels.contains_key(&role) {
        return;
    }
    if let Some(ch) = log
        .labels
        .iter()
        .find(|c| super::map::normalise(super::split_unit(&c.name).0) == EVENT_ROLE)
    {
        let selector = super::map::Selector {
            group: ch.group.clone(),
            name: ch.name.clone(),
        };
        map.channels.insert(
            role,
            super::map::ChannelSpec {
                selector,
                unit: None,
            },
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn texts_are_interned_in_order_of_first_appearance_and_blanks_stay_blank() {
        // Five samples: "dump, fast" twice, "start" once, two blanks (one of spaces).
        let l = Labels::from_cells(
            5,
            [
                (1, "dump, fast"),
                (3, " start "),
                (4, "dump, fast"),
                (2, "  "),
            ],
        );
        assert_eq!(l.texts, ["dump, fast", "start"]);
        assert_eq!(
            l.iter().collect::<Vec<_>>(),
            [
                None,
                Some("dump, fast"),
                None,
                Some("start"),
                Some("dump, fast")
            ]
        );
        assert_eq!((l.len(), l.filled()), (5, 3));
        let mut l = l;
        l.resize(7);
        assert_eq!((l.len(), l.get(6)), (7, None));
    }
}
