//! Bad inputs made on the fly in a temporary folder, for the robustness tests of the CLI
//! (tests/all/robustness.rs) and of the app (src/app/robust_tests.rs, which includes this file).

#![allow(dead_code)]

use opencv::core::{Mat, Scalar, Size, Vector, CV_8UC3};
use opencv::prelude::*;
use opencv::{imgcodecs, videoio};
use std::path::{Path, PathBuf};

/// The bundled clip (320x240, 700 frames).
pub fn highway() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/highway.mp4")
}

/// An empty file.
pub fn empty_file(dir: &Path, name: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, b"").unwrap();
    p
}

/// 8 KiB of pseudo-random bytes named `.mp4`.
pub fn random_mp4(dir: &Path) -> PathBuf {
    let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
    let bytes: Vec<u8> = (0..8192)
        .map(|_| {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            (x >> 24) as u8
        })
        .collect();
    let p = dir.join("random.mp4");
    std::fs::write(&p, bytes).unwrap();
    p
}

/// The first 40 % of the bundled MP4's bytes: its index (`moov`) is at the end, so nothing
/// of it can be decoded.
pub fn truncated_mp4(dir: &Path) -> PathBuf {
    let bytes = std::fs::read(highway()).unwrap();
    let p = dir.join("truncated.mp4");
    std::fs::write(&p, &bytes[..bytes.len() * 2 / 5]).unwrap();
    p
}

fn writer(path: &Path, w: i32, h: i32) -> videoio::VideoWriter {
    let fourcc = videoio::VideoWriter::fourcc('M', 'J', 'P', 'G').unwrap();
    let wr = videoio::VideoWriter::new_with_backend(
        path.to_str().unwrap(),
        videoio::CAP_FFMPEG,
        fourcc,
        25.0,
        Size::new(w, h),
        true,
    )
    .unwrap();
    assert!(wr.is_opened().unwrap(), "cannot write {}", path.display());
    wr
}

/// An MJPG AVI of the first `frames` frames of the bundled clip, cut to half its bytes: the
/// frames of the first half decode, then decoding stops. Returns the path.
pub fn truncated_avi(dir: &Path, frames: usize) -> PathBuf {
    let full = dir.join("full.avi");
    let mut cap =
        videoio::VideoCapture::from_file(highway().to_str().unwrap(), videoio::CAP_FFMPEG).unwrap();
    let mut wr = writer(&full, 320, 240);
    let mut m = Mat::default();
    for _ in 0..frames {
        assert!(cap.read(&mut m).unwrap());
        wr.write(&m).unwrap();
    }
    wr.release().unwrap();
    let bytes = std::fs::read(&full).unwrap();
    let p = dir.join("truncated.avi");
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    std::fs::remove_file(&full).unwrap();
    p
}

/// A video file with a header and no frame.
pub fn zero_frame_avi(dir: &Path) -> PathBuf {
    let p = dir.join("zero.avi");
    let mut wr = writer(&p, 64, 48);
    wr.release().unwrap();
    p
}

fn image(w: i32, h: i32, v: f64) -> Mat {
    Mat::new_rows_cols_with_default(h, w, CV_8UC3, Scalar::all(v)).unwrap()
}

fn write_png(path: &Path, m: &Mat) {
    assert!(imgcodecs::imwrite(path.to_str().unwrap(), m, &Vector::new()).unwrap());
}

/// An empty folder.
pub fn empty_folder(dir: &Path) -> PathBuf {
    let p = dir.join("empty_folder");
    std::fs::create_dir_all(&p).unwrap();
    p
}

/// A folder of 5 images 64x48 whose 4th is 32x24.
pub fn mixed_sizes_folder(dir: &Path) -> PathBuf {
    let p = dir.join("mixed");
    std::fs::create_dir_all(&p).unwrap();
    for k in 1..=5 {
        let m = if k == 4 {
            image(32, 24, 90.0)
        } else {
            image(64, 48, 90.0)
        };
        write_png(&p.join(format!("in{k:06}.png")), &m);
    }
    p
}

/// A folder of 5 images whose image `bad` (1-based) is not an image.
pub fn corrupt_image_folder(dir: &Path, bad: usize) -> PathBuf {
    let p = dir.join(format!("corrupt{bad}"));
    std::fs::create_dir_all(&p).unwrap();
    for k in 1..=5 {
        let f = p.join(format!("in{k:06}.png"));
        if k == bad {
            std::fs::write(&f, b"\x89PNG\r\n\x1a\n this is not really a PNG").unwrap();
        } else {
            write_png(&f, &image(64, 48, 90.0));
        }
    }
    p
}

/// A folder with one real PNG of 1x16385 pixels (one beyond the limit of 16384 per side).
pub fn over_limit_folder(dir: &Path) -> PathBuf {
    let p = dir.join("huge");
    std::fs::create_dir_all(&p).unwrap();
    write_png(&p.join("in000001.png"), &image(1, 16_385, 0.0));
    p
}

/// Text written to a file in `dir`.
pub fn text_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// The project's JSON for a clip, with the given `objects` array text.
pub fn gt_json(file_name: &str, frames: usize, w: u32, h: u32, objects: &str) -> String {
    format!(
        "{{\n  \"format\": \"trafficscope-ground-truth\",\n  \"version\": 1,\n  \"clip\": {{\"file_name\": \"{file_name}\", \"frame_count\": {frames}, \"width\": {w}, \"height\": {h}}},\n  \"objects\": [\n{objects}\n  ]\n}}\n"
    )
}

/// One object of the project's JSON with one box.
pub fn gt_object(id: u32, frame: usize, x: &str, y: &str, w: &str, h: &str) -> String {
    format!(
        "    {{\"id\": {id}, \"class\": \"car\", \"boxes\": [\n      {{\"frame\": {frame}, \"x\": {x}, \"y\": {y}, \"w\": {w}, \"h\": {h}}}\n    ]}}"
    )
}
