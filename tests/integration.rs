//! The one integration-test binary; each module below is one area.

mod cli;
mod ingest;
mod labview;
mod numerical;
mod pile;
mod properties;
mod synth;
mod util;
mod vectors;
