//! The `trafficscope` binary: thin shells over the library.

#[cfg(feature = "gui")]
mod app;
mod cli;

use std::process::ExitCode;

/// Every decoded frame is a new buffer of a few MB, freed a few frames later. By default glibc
/// serves such sizes with `mmap` and gives them back at `free`, so each frame costs hundreds of
/// page faults; from the heap, with a trim threshold above a few frames' worth, freed frames
/// are reused instead (about 3 % of a run's CPU on vtest.avi).
fn tune_allocator() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only sets allocator options; called first thing, before any thread.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, 64 << 20);
        libc::mallopt(libc::M_TRIM_THRESHOLD, 128 << 20);
    }
}

fn main() -> ExitCode {
    tune_allocator();
    // OpenCV's own warnings (codec probing, GStreamer) would drown our messages.
    if std::env::var_os("OPENCV_LOG_LEVEL").is_none() {
        std::env::set_var("OPENCV_LOG_LEVEL", "ERROR");
    }
    match cli::run() {
        Ok(code) => code,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::from(1)
        }
    }
}
