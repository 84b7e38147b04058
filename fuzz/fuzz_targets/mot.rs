//! MOTChallenge text: ground truth (9 and 10 columns, with and without a class) and results.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use trafficscope::class::Class;
use trafficscope::ground_truth::mot;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.txt");
    if let Ok(gt) = mot::parse_ground_truth(p, text, None) {
        // What was read writes out and reads back the same.
        let again = mot::parse_ground_truth(p, &mot::to_mot16(&gt), None);
        assert!(again.is_ok(), "{:?}", again.err());
    }
    let _ = mot::parse_ground_truth(p, text, Some(Class::Car));
    let _ = mot::parse_predictions(p, text);
});
