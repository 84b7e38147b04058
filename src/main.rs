//! The `trafficscope` binary: thin shells over the library.

#[cfg(feature = "gui")]
mod app;
mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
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
