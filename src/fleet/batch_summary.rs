//! What `batch` prints once a run is over: every log's outcome (weighed, unchanged,
//! failed with its error) and the totals (logs, lifts, mass in kg; t in the text), as
//! JSON or as text.

use crate::fleet::batch::{Outcome, Status};

/// A run's outcomes and totals (the JSON `batch --format json` prints).
#[derive(Debug, serde::Serialize)]
pub struct Summary<'a> {
    pub manifest: String,
    pub dataset: String,
    pub shard: String,
    pub logs: usize,
    pub weighed: usize,
    pub unchanged: usize,
    pub failed: usize,
    pub lifts: usize,
    pub total_kg: f64,
    pub outcomes: Vec<OutcomeOut<'a>>,
}

/// One log's outcome as printed.
#[derive(Debug, serde::Serialize)]
pub struct OutcomeOut<'a> {
    pub log_path: &'a str,
    pub status: &'static str,
    pub lifts: Option<usize>,
    pub total_kg: Option<f64>,
    pub error: Option<&'a str>,
}

fn out_of(o: &Outcome) -> OutcomeOut<'_> {
    let (status, lifts, total_kg, error) = match &o.status {
        Status::Unchanged { error } => ("unchanged", None, None, error.as_deref()),
        Status::Weighed { lifts, total_kg } => ("weighed", Some(*lifts), Some(*total_kg), None),
        Status::Failed(e) => ("failed", None, None, Some(e.as_str())),
    };
    OutcomeOut {
        log_path: &o.rel,
        status,
        lifts,
        total_kg,
        error,
    }
}

impl<'a> Summary<'a> {
    /// The summary of `outcomes` of the run of `manifest` into `dataset`, shard
    /// (K, N). A log counts as failed when it has an error (an unchanged log whose
    /// committed run failed too).
    pub fn new(
        manifest: String,
        dataset: String,
        shard: (u32, u32),
        outcomes: &'a [Outcome],
    ) -> Summary<'a> {
        let list: Vec<OutcomeOut> = outcomes.iter().map(out_of).collect();
        let count = |s: &str| list.iter().filter(|o| o.status == s).count();
        Summary {
            manifest,
            dataset,
            shard: format!("{}/{}", shard.0, shard.1),
            logs: list.len(),
            weighed: count("weighed"),
            unchanged: count("unchanged"),
            failed: list.iter().filter(|o| o.error.is_some()).count(),
            lifts: list.iter().filter_map(|o| o.lifts).sum(),
            // + 0.0: an empty f64 sum is -0.0.
            total_kg: list.iter().filter_map(|o| o.total_kg).sum::<f64>() + 0.0,
            outcomes: list,
        }
    }

    /// The totals on one line (mass in t), then each failed log with its error.
    pub fn text(&self) -> String {
        let mut t = format!(
            "batch {} -> {} (shard {}): {} logs: {} weighed, {} unchanged (skipped), {} failed; {} lifts weighed now, {:.3} t\n",
            self.manifest,
            self.dataset,
            self.shard,
            self.logs,
            self.weighed,
            self.unchanged,
            self.failed,
            self.lifts,
            self.total_kg / 1000.0
        );
        for o in self.outcomes.iter().filter(|o| o.error.is_some()) {
            t += &format!("  failed: {}: {}\n", o.log_path, o.error.unwrap_or(""));
        }
        t
    }
}
