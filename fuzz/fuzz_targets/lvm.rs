//! Any bytes given to the .lvm reader give Ok or Err; an Ok log is well formed.
#![no_main]

use libfuzzer_sys::fuzz_target;
use loadercal::log::XAxis;

fuzz_target!(|data: &[u8]| {
    if let Ok(log) = loadercal::log::lvm::read_lvm(data, "fuzz.lvm") {
        for c in &log.channels {
            if let XAxis::Channel(i) = c.x {
                assert!(i < log.channels.len(), "x channel {i} out of range");
            }
        }
    }
});
