//! The project's ground-truth JSON.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use trafficscope::ground_truth::json;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.json");
    if let Ok(gt) = json::parse(p, text) {
        // A file that reads writes out and reads back identical.
        let out = json::to_string(&gt).expect("a parsed file has a clip");
        let back = json::parse(p, &out).expect("what was written reads back");
        assert_eq!(back, gt);
    }
});
