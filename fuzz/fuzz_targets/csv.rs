//! Any bytes given to the CSV/TSV/TXT reader give Ok or Err; an Ok log has every
//! channel as long as the log's rows.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(log) = loadercal::log::csv::read(data, "fuzz.csv", &Default::default()) {
        let n = log.channels.first().map_or(0, |c| c.values.len());
        for c in &log.channels {
            assert_eq!(c.values.len(), n, "channel {} has its own length", c.name);
        }
    }
});
