//! Any bytes given to the .xlsx reader give Ok or Err; an Ok log has every channel
//! as long as the log's rows. The zip-bomb and shared-string bounds
//! (`log::zip_limits::check`, which `log::read` runs on a file first) are not called
//! here: at `-max_len=16384` a member inflates to at most about 17 MB.
#![no_main]

use libfuzzer_sys::fuzz_target;
use loadercal::log::LogFormat;

fuzz_target!(|data: &[u8]| {
    let opts = Default::default();
    if let Ok(log) = loadercal::log::xlsx::read(data, "fuzz.xlsx", LogFormat::Xlsx, &opts) {
        let n = log.channels.first().map_or(0, |c| c.values.len());
        for c in &log.channels {
            assert_eq!(c.values.len(), n, "channel {} has its own length", c.name);
        }
    }
});
