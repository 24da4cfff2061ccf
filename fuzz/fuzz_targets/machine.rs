//! Any text given to the machine-file loader gives Ok or Err; an Ok machine has
//! finite numbers and serialises to TOML that loads back to the same machine.
#![no_main]

use libfuzzer_sys::fuzz_target;
use loadercal::machine::Machine;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(m) = Machine::from_toml_str(text, "fuzz.toml") {
        assert!(m.gravity.is_finite(), "gravity {} passed the loader", m.gravity);
        let back = Machine::from_toml_str(&m.to_toml(), "back.toml")
            .expect("a loaded machine's TOML loads back");
        assert_eq!(back.to_toml(), m.to_toml(), "the TOML round trip changed it");
    }
});
