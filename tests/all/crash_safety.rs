//! Crash safety of ground-truth saving: a child process saves ever-growing versions of a label
//! file in a loop and is killed (SIGKILL) at random moments, hundreds of times. After every
//! kill the file on disk must be one whole version, never older than the last one seen, and
//! the backup must read as a whole, earlier version.
//!
//! The child is this test binary itself, run with `TRAFFICSCOPE_SAVE_LOOP=<file>` on the test
//! `crash_safety::save_loop_child` (which, in a normal run, checks the same save loop without
//! kills).

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use trafficscope::geometry::BBox;
use trafficscope::ground_truth::store;
use trafficscope::ground_truth::{ClipInfo, GroundTruth, GtBox, GtObject, Label};

const ENV: &str = "TRAFFICSCOPE_SAVE_LOOP";

/// Version `v` of the labels: `provenance` says `version v`; sizes vary from 1 to 300 objects
/// of 12 boxes (about 1 KB to 300 KB of JSON), so writes take a while and differ in length.
fn version(v: u64) -> GroundTruth {
    let mut gt = GroundTruth {
        clip: Some(ClipInfo {
            file_name: "highway.mp4".into(),
            frame_count: 700,
            width: 320,
            height: 240,
        }),
        provenance: Some(format!("version {v}")),
        ..Default::default()
    };
    for id in 1..=(1 + (v * 37) % 300) as u32 {
        let mut o = GtObject::new(id, Label::Car);
        for f in 1..=12 {
            let x = (v % 97) as f64 + f as f64;
            o.boxes.push(GtBox::keyframe(
                f,
                BBox::new(x, 10.0 + id as f64, 20.0, 15.0),
            ));
        }
        gt.objects.push(o);
    }
    gt
}

fn version_of(gt: &GroundTruth) -> u64 {
    let p = gt.provenance.as_deref().unwrap_or_default();
    let v: u64 = p
        .strip_prefix("version ")
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("provenance {p:?}"));
    assert_eq!(gt, &version(v), "the file is exactly version {v}");
    v
}

/// The child's loop: from the version on disk, save the next one, forever (until killed).
fn save_forever(path: &Path) -> ! {
    let mut v = version_of(&store::load(path).unwrap().ground_truth);
    loop {
        v += 1;
        store::save(path, &version(v)).unwrap();
    }
}

/// With `TRAFFICSCOPE_SAVE_LOOP` set (by the test below, which runs this binary as its child):
/// the endless save loop. Run on its own (no variable): the same loop, 40 saves in a temporary
/// folder and no kill, where after every save the file must be exactly that version and the
/// backup exactly the one before (so the test checks what the child relies on, and can fail).
#[test]
fn save_loop_child() {
    if let Some(path) = std::env::var_os(ENV) {
        save_forever(Path::new(&path));
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("highway.json");
    store::save(&path, &version(0)).unwrap();
    assert!(
        store::load_backup(&path).is_err(),
        "no backup before a second save"
    );
    for v in 1..=40 {
        store::save(&path, &version(v)).unwrap();
        assert_eq!(version_of(&store::load(&path).unwrap().ground_truth), v);
        let bak = store::load_backup(&path).unwrap();
        assert_eq!(
            version_of(&bak.ground_truth),
            v - 1,
            "the backup after save {v}"
        );
    }
}

/// xorshift64*: enough randomness for kill times, no dependency.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
}

#[test]
fn killing_a_saving_process_never_leaves_a_broken_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("highway.json");
    store::save(&path, &version(0)).unwrap();
    let exe = std::env::current_exe().unwrap();
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap()
        .as_nanos() as u64
        | 1;
    let mut rng = Rng(seed);
    let start = Instant::now();
    let (mut kills, mut mid_write, mut advanced) = (0, 0, 0);
    let mut last = 0;
    // At least 240 kills, and on until the children have saved over 100 versions and over 10
    // kills have landed in a write: on a loaded machine a child starts and saves slower, so the
    // kill window widens as long as that has not happened (no test of speed here).
    let mut window_us: u64 = 40_000;
    while kills < 240 || last <= 100 || mid_write <= 10 {
        if kills > 0 && kills % 100 == 0 && (last <= 100 || mid_write <= 10) {
            window_us = (window_us * 2).min(2_000_000);
        }
        let mut child = Command::new(&exe)
            .args([
                "--exact",
                "crash_safety::save_loop_child",
                "--test-threads=1",
                "--quiet",
            ])
            .env(ENV, &path)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        // The child starts in a few ms; kill anywhere from before its first save to dozens in.
        std::thread::sleep(Duration::from_micros(2_000 + rng.next() % window_us));
        child.kill().unwrap(); // SIGKILL
        crate::common::run::wait_within(&mut child, Duration::from_secs(60), &"the killed child");
        kills += 1;

        let loaded =
            store::load(&path).unwrap_or_else(|e| panic!("after kill {kills} (seed {seed}): {e}"));
        let v = version_of(&loaded.ground_truth);
        assert!(
            v >= last,
            "kill {kills}: version went back from {last} to {v}"
        );
        if v > last {
            advanced += 1;
        }
        if v > 0 {
            let bak = store::load_backup(&path)
                .unwrap_or_else(|e| panic!("backup after kill {kills} (seed {seed}): {e}"));
            let b = version_of(&bak.ground_truth);
            assert!(b <= v, "kill {kills}: backup version {b}, file version {v}");
        }
        last = v;
        // A temporary file left behind means the kill landed in the middle of a write.
        for e in std::fs::read_dir(dir.path()).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "tmp") {
                mid_write += 1;
                std::fs::remove_file(p).unwrap();
            }
        }
        assert!(
            kills < 5_000,
            "{kills} kills: {last} versions saved, {mid_write} kills in a write"
        );
    }
    eprintln!(
        "{kills} kills in {:.1} s: {mid_write} in the middle of a write, {advanced} after new versions, last version {last} (seed {seed})",
        start.elapsed().as_secs_f64()
    );
}
