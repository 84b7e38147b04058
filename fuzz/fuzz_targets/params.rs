//! Parameter files (JSON).
#![no_main]
use libfuzzer_sys::fuzz_target;
use trafficscope::Params;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if let Ok(p) = Params::from_json_str(text) {
        let back = Params::from_json_str(&p.to_json_pretty()).expect("defaults-complete JSON reads back");
        assert_eq!(back, p);
    }
});
