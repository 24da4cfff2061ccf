//! Any bytes given to the .tdms reader give Ok or Err; an Ok log is well formed.
#![no_main]

use libfuzzer_sys::fuzz_target;
use loadercal::log::XAxis;

fuzz_target!(|data: &[u8]| {
    if let Ok(log) = loadercal::log::tdms::read_tdms(data, "fuzz.tdms") {
        for c in &log.channels {
            assert!(c.group.is_some(), "a TDMS channel without its group");
            assert!(!matches!(c.x, XAxis::Channel(_)), "TDMS has no x channels");
        }
    }
});
