//! loadercal: wheel-loader field-test logs to calibrations, validated force models
//! and report pages.
//!
//! The data's path, one module per stage:
//! `log` (ingest: xlsx/csv/lvm/tdms -> one columnar [`log::Log`], channel map)
//! -> `calibrate` (sensor curves, mass/CoG corrections)
//! -> `model` (poses and forces: analytical and numerical)
//! -> `analysis` (steady-state windows, validation, scale test, payload, pile)
//! -> `plot` / `report` (figures and pages). `cmd` holds one file per subcommand
//! and is the only place that touches both files and models. Text for people goes
//! through `format` (one number formatter) and `table` (one table writer: CSV,
//! Markdown, HTML).
//!
//! The mechanics (frames, signs, units, every equation, and where we depart from
//! the thesis) are written up in `docs/model.md` in the repository; comments cite
//! it as "docs/model.md §n".

pub mod analysis;
pub mod calibrate;
pub mod cli;
pub mod cmd;
pub mod console;
pub mod fleet;
pub mod format;
pub mod input;
pub mod limits;
pub mod log;
pub mod machine;
pub mod math;
pub mod model;
pub mod output;
pub mod plot;
pub mod report;
pub mod shortest;
pub mod synth;
pub mod table;
pub mod units;

pub use cli::run;
