//! Any text given to the campaign loader (TOML parse, then `Campaign::resolve`,
//! which checks every value and touches no file) gives Ok or Err; an Ok campaign
//! has a plain folder name.
#![no_main]

use libfuzzer_sys::fuzz_target;
use loadercal::report::campaign::{Campaign, RawCampaign};
use std::path::Path;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let Ok(raw) = loadercal::input::parse_toml::<RawCampaign>(text, "fuzz.toml") else {
        return;
    };
    if let Ok(c) = Campaign::resolve(Path::new("fuzz/campaign.toml"), raw) {
        assert!(!c.name.is_empty() && !c.name.contains('/'), "name {:?}", c.name);
    }
});
