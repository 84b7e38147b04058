//! The app's kittest scenarios (the real app, driven by pointer and key events, headless).

mod app;
mod follow;
mod labels;
mod lanes;
mod objects;
mod picture;
mod project;
mod regions;
mod rerun_view;
mod results;
mod robust;
mod rough;
mod support;
mod tune;
