//! `loadercal fleet DATASET`: reads the flags, summarises a batch dataset
//! (`fleet::summary`), prints the summary and writes its tables, JSON, figure and
//! page into `--out`.

use std::path::PathBuf;
use std::process::ExitCode;

use crate::cli::Global;
use crate::fleet::page;
use crate::fleet::summary::{Filter, Options, summarise};
use crate::output::{Format, print_stdout, to_json, write_atomic};

/// Summaries of a `loadercal batch` dataset with polars' lazy engine.
///
/// Tonnes moved and lifts per machine per day; each scale ticket against the
/// machine's last truck that ended within --ticket-window-s before it (the error is
/// weighed minus scale, in kg and % of the scale's net mass); the empty-bucket drift
/// per machine (each log's empty level against time, a least-squares line; a
/// recalibration warning when its change over the span exceeds the 95 % Student-t
/// bound of its standard error; lifts below --empty-kg counted); outlier lifts
/// (payload below -3 u, or u over 3x the machine's median). The --machine-id, --from
/// and --to filters are pushed down to the Hive partitions. Writes fleet.json,
/// fleet-days.csv, fleet-drift.csv, fleet-tickets.csv, fleet-outliers.csv,
/// fleet.{png,svg} and index.html into --out.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The dataset folder written by `loadercal batch`.
    pub dataset: PathBuf,
    /// Only this machine (its machine_id; --machine is the global machine file).
    #[arg(long, value_name = "ID")]
    pub machine_id: Option<String>,
    /// Only dates on or after this day (YYYY-MM-DD).
    #[arg(long, value_name = "DATE", value_parser = date)]
    pub from: Option<String>,
    /// Only dates on or before this day (YYYY-MM-DD).
    #[arg(long, value_name = "DATE", value_parser = date)]
    pub to: Option<String>,
    /// Lifts below this payload (kg) count as empty-bucket lifts.
    #[arg(long, value_name = "KG", default_value_t = 300.0, value_parser = crate::limits::finite)]
    pub empty_kg: f64,
    /// A ticket matches the machine's last truck that ended at most this long (s) before it.
    #[arg(long, value_name = "S", default_value_t = 600.0, value_parser = crate::limits::finite)]
    pub ticket_window_s: f64,
    /// Output folder. Default: reports/fleet/.
    #[arg(long, value_name = "DIR", default_value = "reports/fleet")]
    pub out: PathBuf,
    /// What stdout carries: a readable summary, or the JSON summary.
    #[arg(long, value_enum, default_value_t = Format::Text)]
    pub format: Format,
}

fn date(s: &str) -> Result<String, String> {
    if crate::fleet::manifest::date_segment(s).as_deref() == Some(s) {
        Ok(s.to_string())
    } else {
        Err(format!("{s}: expected a date YYYY-MM-DD"))
    }
}

pub fn run(args: &Args, g: &Global) -> anyhow::Result<ExitCode> {
    let f = Filter {
        machine: args.machine_id.clone(),
        from: args.from.clone(),
        to: args.to.clone(),
    };
    let o = Options {
        empty_kg: args.empty_kg,
        ticket_window_s: args.ticket_window_s,
    };
    let s = summarise(&args.dataset, &f, &o)?;
    let js = to_json(&s);
    write_atomic(&args.out.join("fleet.json"), js.as_bytes())?;
    for (name, csv) in page::csv_files(&s) {
        write_atomic(&args.out.join(name), csv.as_bytes())?;
    }
    let title = format!("Fleet: {}", args.dataset.display());
    crate::plot::render(
        &crate::plot::fleet::figure(&s, &title),
        &args.out.join("fleet"),
    )?;
    write_atomic(
        &args.out.join("index.html"),
        page::html(&s, &title).as_bytes(),
    )?;
    if !g.quiet {
        crate::message!(
            "loadercal: wrote {}/index.html, fleet.{{json,png,svg}} and fleet-*.csv",
            args.out.display()
        );
    }
    match args.format {
        Format::Json => print_stdout(&js)?,
        Format::Text => print_stdout(&page::text(&s))?,
    }
    Ok(ExitCode::SUCCESS)
}
