//! Fleet scale: many machines' logs into one Hive-partitioned Parquet dataset that
//! DuckDB, Spark, Trino and Polars read directly (`loadercal batch`), and summaries
//! over it (`loadercal fleet`).
//!
//! Data path: [`manifest`] (which logs, which machine files) -> [`weigh`] (each log
//! through the existing ingest -> calibration -> payload pipeline) -> [`tables`]
//! (typed rows as columns) -> [`parquet`] (parts with units in the field metadata)
//! -> [`batch`] (parts named by the input's and the parameters' hashes, the `logs`
//! part last as the commit marker, shards, re-runs) -> [`summary`] (polars' lazy
//! engine over the partitions). Units: SI; columns name theirs (`_kg`, `_s`, `_m`,
//! `_bar`, `_n`); times are seconds from a log's first sample, or since 1970-01-01
//! in the logger's clock (`_epoch_s`, no time zone).

pub mod batch;
pub mod batch_summary;
pub mod manifest;
pub mod page;
pub mod parquet;
pub mod summary;
pub mod tables;
pub mod weigh;
