//! The one integration-test binary; each module below is one area.

mod chassis;
mod chassis_dynamics;
mod cli;
mod cycles;
mod fit_masses;
mod fit_sensors;
mod fleet;
mod hostile;
mod ingest;
mod init;
mod labels;
mod labview;
mod layout;
mod numerical;
mod payload;
mod pile;
mod properties;
mod report;
mod report_folder;
mod scale_test;
mod snapshots;
mod synth;
mod util;
mod validate;
mod vectors;
mod weigh;
