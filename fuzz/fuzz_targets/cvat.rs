//! CVAT for video 1.1 XML.
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::Path;
use trafficscope::ground_truth::cvat;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let p = Path::new("fuzz.xml");
    if let Ok(gt) = cvat::parse(p, text) {
        if let Ok(xml) = cvat::to_string(&gt) {
            let again = cvat::parse(p, &xml);
            assert!(again.is_ok(), "{:?}\n{xml}", again.err());
        }
    }
});
