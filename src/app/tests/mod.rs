//! The app's kittest scenarios (the real app, driven by pointer and key events, headless).

mod app;
mod labels;
mod regions;
mod results;
mod robust;
mod rough;
mod support;
mod tune;
