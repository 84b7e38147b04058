//! Frame sources: video files and image folders, frame-exact access.

use std::path::{Path, PathBuf};
use trafficscope::video::{self, FrameSource, VideoFileSource};

fn repo(p: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(p)
}

/// The shared data folder, which CI has and a user's clone may not.
fn shared(p: &str) -> Option<PathBuf> {
    let path = repo("../shared/data").join(p);
    if path.exists() {
        Some(path)
    } else if std::env::var_os("CI").is_some() {
        panic!("{} is missing on CI", path.display());
    } else {
        eprintln!("skipped: {} is not here", path.display());
        None
    }
}

fn hash(img: &trafficscope::image::ColorImage) -> u64 {
    xxhash_rust::xxh3::xxh3_64(&img.data)
}

#[test]
fn bundled_clip_facts() {
    let src = VideoFileSource::open(&repo("assets/highway.mp4")).unwrap();
    let info = src.info();
    assert_eq!((info.width, info.height, info.frame_count), (320, 240, 700));
    assert_eq!(info.fps, Some(25.0));
}

/// The bundled clip is H.264 with B-frames: reaching frame k by seeking gives the same pixels as
/// decoding from the start, in any order of requests.
#[test]
fn seeking_is_frame_exact_on_h264_with_b_frames() {
    let path = repo("assets/highway.mp4");
    let mut src = VideoFileSource::open(&path).unwrap();
    let mut sequential = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        sequential.push(hash(&f));
    }
    assert_eq!(sequential.len(), 700);
    // Consecutive frames differ (otherwise the test could not tell frames apart).
    assert!(sequential.windows(2).all(|w| w[0] != w[1]));
    // Backwards, far forwards, near forwards, repeats, the ends.
    let order = [
        699, 0, 350, 351, 349, 600, 120, 121, 690, 5, 480, 479, 250, 699, 1, 433, 434, 300,
    ];
    for &k in &order {
        let f = src.read_frame(k).unwrap();
        assert_eq!(
            hash(&f),
            sequential[k],
            "frame {} differs when reached by seeking",
            k + 1
        );
    }
    let stats = src.seek_stats();
    assert!(
        stats.verified_seeks >= 8,
        "the container-seek path was exercised: {stats:?}"
    );
    // Without an index (a fresh source), random access is exact too.
    let mut fresh = VideoFileSource::open(&path).unwrap();
    for &k in &[500, 20, 650] {
        assert_eq!(
            hash(&fresh.read_frame(k).unwrap()),
            sequential[k],
            "fresh source, frame {}",
            k + 1
        );
    }
    // Past the end: an error, not a panic.
    let err = src.read_frame(700).unwrap_err().to_string();
    assert!(err.contains("frame 701"), "{err}");
}

/// A whole run reads in order only: after `sequential_only` the source stops hashing frames
/// (no index grows), its frames are the same, and random access afterwards is still exact.
#[test]
fn a_sequential_run_keeps_no_index_and_stays_exact() {
    let path = repo("assets/highway.mp4");
    let mut indexed = VideoFileSource::open(&path).unwrap();
    let mut run = VideoFileSource::open(&path).unwrap();
    run.sequential_only();
    for k in 0..120 {
        let (a, b) = (indexed.next_frame().unwrap(), run.next_frame().unwrap());
        assert_eq!(hash(&a.unwrap()), hash(&b.unwrap()), "frame {}", k + 1);
    }
    assert_eq!(indexed.indexed_frames(), 120);
    // Only the first frame, decoded when the file is opened to learn its size.
    assert!(
        run.indexed_frames() <= 1,
        "a sequential run hashed its frames"
    );
    for &k in &[300, 40, 119] {
        assert_eq!(
            hash(&run.read_frame(k).unwrap()),
            hash(&indexed.read_frame(k).unwrap()),
            "frame {} after a sequential run",
            k + 1
        );
    }
}

/// Every frame of `path` as `VideoFileSource` decodes it (into the image's own pixels, in
/// place) against OpenCV's plain `VideoCapture::read` into a fresh `Mat`, byte for byte, and the
/// same number of frames. Returns the number of frames.
fn decodes_as_opencv_reads(path: &Path) -> usize {
    use opencv::prelude::*;
    use opencv::videoio::{VideoCapture, CAP_FFMPEG};
    let mut ours = VideoFileSource::open(path).unwrap();
    let mut cap = VideoCapture::from_file(path.to_str().unwrap(), CAP_FFMPEG).unwrap();
    assert!(cap.is_opened().unwrap());
    let mut k = 0;
    loop {
        let mut m = opencv::core::Mat::default();
        let read = cap.read(&mut m).unwrap() && !m.empty();
        match (ours.next_frame().unwrap(), read) {
            (None, false) => break,
            (Some(f), true) => {
                assert_eq!(m.typ(), opencv::core::CV_8UC3, "frame {}", k + 1);
                assert_eq!(
                    (f.width, f.height),
                    (m.cols() as usize, m.rows() as usize),
                    "frame {}",
                    k + 1
                );
                let plain = m.data_bytes().unwrap();
                assert!(
                    f.data == plain,
                    "frame {} differs from OpenCV's read",
                    k + 1
                );
            }
            (ours, read) => panic!(
                "frame {}: the source {} a frame, OpenCV's read {}",
                k + 1,
                if ours.is_some() { "gave" } else { "gave no" },
                if read { "one" } else { "none" }
            ),
        }
        k += 1;
    }
    let stats = ours.seek_stats();
    // Every frame in place (the frame decoded at opening, before the size was known, is not
    // counted: the source reopens the file after it): the path under test was taken, not
    // the copy.
    assert!(stats.in_place_frames == k && k > 1, "{k} frames, {stats:?}");
    k
}

#[test]
fn the_in_place_decode_is_opencvs_read_on_the_bundled_clip() {
    assert_eq!(decodes_as_opencv_reads(&repo("assets/highway.mp4")), 700);
}

#[test]
fn the_in_place_decode_is_opencvs_read_on_vtest() {
    let Some(path) = shared("pets2009-s2l1/vtest.avi") else {
        return;
    };
    assert_eq!(decodes_as_opencv_reads(&path), 795);
}

#[test]
fn image_folder_in_numeric_order() {
    let dir = tempfile::tempdir().unwrap();
    // Written out of order and with names that sort wrongly as text.
    for k in [10usize, 9, 1, 2, 100] {
        let mut img = trafficscope::image::ColorImage::new(8, 6);
        img.set_pixel(0, 0, [k as u8, 0, 0]);
        let m = img.as_mat().unwrap();
        let name = dir.path().join(format!("in{k}.png"));
        opencv::imgcodecs::imwrite(name.to_str().unwrap(), &m, &opencv::core::Vector::new())
            .unwrap();
    }
    std::fs::write(dir.path().join("notes.txt"), "not an image").unwrap();
    let mut src = video::open(dir.path()).unwrap();
    assert_eq!(src.info().frame_count, 5);
    assert_eq!(src.info().fps, None);
    let mut seen = Vec::new();
    while let Some(f) = src.next_frame().unwrap() {
        seen.push(f.pixel(0, 0)[0]);
    }
    assert_eq!(seen, vec![1, 2, 9, 10, 100]);
    assert_eq!(src.read_frame(2).unwrap().pixel(0, 0)[0], 9);
}

#[test]
fn cdnet_folder_and_pets_video_open() {
    if let Some(dir) = shared("cdnet-highway/input") {
        let src = video::open(&dir).unwrap();
        assert_eq!(
            (src.info().width, src.info().height, src.info().frame_count),
            (320, 240, 700)
        );
    }
    if let Some(file) = shared("pets2009-s2l1/vtest.avi") {
        let src = video::open(&file).unwrap();
        assert_eq!(
            (src.info().width, src.info().height, src.info().frame_count),
            (768, 576, 795)
        );
    }
}

#[test]
fn bad_sources_give_clear_errors() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.mp4");
    let e = video::open(&missing).err().unwrap().to_string();
    assert!(e.contains("no such file") && e.contains("nope.mp4"), "{e}");

    let junk = dir.path().join("junk.mp4");
    std::fs::write(
        &junk,
        (0..5000u32)
            .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let e = video::open(&junk).err().unwrap().to_string();
    assert!(e.contains("junk.mp4"), "{e}");

    let empty = dir.path().join("empty.avi");
    std::fs::write(&empty, b"").unwrap();
    assert!(video::open(&empty).is_err());

    let empty_dir = dir.path().join("frames");
    std::fs::create_dir(&empty_dir).unwrap();
    let e = video::open(&empty_dir).err().unwrap().to_string();
    assert!(e.contains("no images"), "{e}");

    std::fs::write(empty_dir.join("in000001.jpg"), b"garbage").unwrap();
    let e = video::open(&empty_dir).err().unwrap().to_string();
    assert!(
        e.contains("in000001.jpg") && e.contains("not a readable image"),
        "{e}"
    );
}
