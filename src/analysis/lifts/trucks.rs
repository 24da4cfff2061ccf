//! Trucks: the weighed lifts grouped into truck loads (docs/model.md §18), with each
//! truck's total and its uncertainty (the identification terms summed as vectors over
//! the truck's lifts: they do not average out).
//!
//! How lifts are grouped:
//! - By the log's `event` label channel when it holds truck labels, any text with the
//!   word `truck` in it (any case); `--truck-gap-s` is then not used (the operator's
//!   marks decide: a truck waiting longer than the gap is still one truck).
//!   * A truck label with a digit in it (`truck 3`, `Truck ID 0412`) names the truck:
//!     each lift belongs to the truck named last at or before its start, and a change
//!     of the name starts a new truck.
//!   * A truck label without a digit (`new truck`, `truck change`, `truck full`) is a
//!     mark: the first lift that starts after it begins a new truck (a mark anywhere
//!     after the previous weighed lift's start and up to this lift's start).
//!   * Other labels (`dump`, `start`, `fast`) do not touch the grouping.
//! - Otherwise by time: consecutive weighed lifts with no gap longer than
//!   `--truck-gap-s` (s, from one lift's end to the next one's start) are one truck.
//!
//! Rejected lifts belong to no truck. Units: kg, s.

use serde::Serialize;

use super::Lift;
use crate::calibrate::dynamics_file::DynamicsFile;
use crate::log::Labels;
use crate::math::Real;

/// A truck: consecutive weighed lifts.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Truck {
    /// The lifts (1-based, as listed).
    pub lifts: Vec<usize>,
    pub total_kg: Real,
    pub total_u_kg: Real,
    /// The truck's name from the event channel (`truck 3`), if it gave one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub label: Option<String>,
}

/// One truck label of the event channel.
#[derive(Debug, Clone, PartialEq)]
enum Mark {
    /// A new truck begins with the next lift.
    New,
    /// The truck's name from here on.
    Name(String),
}

/// The truck labels of a log's event channel, in time order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TruckEvents {
    /// The event channel's column name (for the JSON).
    pub column: String,
    marks: Vec<(Real, Mark)>,
}

fn mark_of(text: &str) -> Option<Mark> {
    let t = text.trim();
    if !t.to_lowercase().contains("truck") {
        return None;
    }
    Some(if t.chars().any(|c| c.is_ascii_digit()) {
        Mark::Name(t.to_string())
    } else {
        Mark::New
    })
}

impl TruckEvents {
    /// The truck labels of an event channel sampled at `time` (s); None when the
    /// channel holds no truck label (the gap rule applies then). A name repeated on
    /// consecutive samples is one label.
    pub fn from_labels(column: &str, time: &[Real], labels: &Labels) -> Option<TruckEvents> {
        let mut marks: Vec<(Real, Mark)> = Vec::new();
        let mut prev: Option<&str> = None;
        for (i, text) in labels.iter().enumerate() {
            let Some(t) = text else {
                prev = None;
                continue;
            };
            if prev == Some(t) {
                continue;
            }
            prev = Some(t);
            if let (Some(m), Some(&at)) = (mark_of(t), time.get(i)) {
                marks.push((at, m));
            }
        }
        (!marks.is_empty()).then(|| TruckEvents {
            column: column.to_string(),
            marks,
        })
    }

    /// The name in force at time `t` (the last name at or before it).
    fn name_at(&self, t: Real) -> Option<&str> {
        self.marks
            .iter()
            .take_while(|(at, _)| *at <= t)
            .filter_map(|(_, m)| match m {
                Mark::Name(n) => Some(n.as_str()),
                Mark::New => None,
            })
            .last()
    }

    /// Whether a mark lies in (a, b].
    fn mark_between(&self, a: Real, b: Real) -> bool {
        self.marks
            .iter()
            .any(|(at, m)| *m == Mark::New && *at > a && *at <= b)
    }
}

/// How a set of trucks was grouped, for the JSON: `event channel "Event"` or
/// `gap (--truck-gap-s 120 s)`.
pub fn grouped_by(events: Option<&TruckEvents>, gap_s: Real) -> String {
    match events {
        Some(e) => format!("event channel \"{}\" (truck labels)", e.column),
        None => format!("gap (--truck-gap-s {gap_s} s)"),
    }
}

/// The weighed lifts grouped into trucks: by the truck labels `events` when given,
/// else by the gap `gap_s` (s) (see the module doc).
pub fn trucks_by(
    lifts: &[Lift],
    d: &DynamicsFile,
    gap_s: Real,
    events: Option<&TruckEvents>,
) -> Vec<Truck> {
    let mut groups: Vec<(Vec<usize>, Option<String>)> = Vec::new();
    let mut prev: Option<&Lift> = None;
    for (i, l) in lifts.iter().enumerate() {
        if l.payload_kg.is_none() {
            continue;
        }
        let name = events
            .and_then(|e| e.name_at(l.start_s))
            .map(str::to_string);
        let same = match (prev, events) {
            (None, _) => false,
            (Some(p), Some(e)) => {
                let last = groups.last().and_then(|g| g.1.as_deref());
                !e.mark_between(p.start_s, l.start_s) && name.as_deref() == last
            }
            (Some(p), None) => l.start_s - p.end_s <= gap_s,
        };
        match groups.last_mut() {
            Some(g) if same => g.0.push(i),
            _ => groups.push((vec![i], name)),
        }
        prev = Some(l);
    }
    groups
        .into_iter()
        .map(|(g, label)| total(lifts, &g, d, label))
        .collect()
}

/// Consecutive weighed lifts with no gap longer than `gap_s` (s) are one truck.
pub fn trucks(lifts: &[Lift], d: &DynamicsFile, gap_s: Real) -> Vec<Truck> {
    trucks_by(lifts, d, gap_s, None)
}

/// One truck's total and its uncertainty: independent terms in quadrature, the
/// identification's through the summed gradient and the parameters' covariance.
fn total(lifts: &[Lift], g: &[usize], d: &DynamicsFile, label: Option<String>) -> Truck {
    let cov = &d.fit.covariance;
    let total: Real = g.iter().filter_map(|&i| lifts[i].payload_kg).sum();
    let np = cov.len();
    let mut grad = vec![0.0; np];
    let mut indep = 0.0;
    for &i in g {
        let b = &lifts[i].budget;
        indep += b.noise_kg.powi(2) + b.payload_inertia_kg.powi(2) + b.stiction_kg.powi(2);
        for (k, v) in lifts[i].gradient.iter().enumerate().take(np) {
            grad[k] += v;
        }
    }
    let mut ident = 0.0;
    for a in 0..np {
        for b in 0..np {
            ident += grad[a] * cov[a][b] * grad[b];
        }
    }
    Truck {
        lifts: g.iter().map(|i| i + 1).collect(),
        total_kg: total,
        total_u_kg: (indep + ident.max(0.0)).sqrt(),
        label,
    }
}
