//! The app's kittest scenarios (the real app, driven by pointer and key events, headless).

mod apart;
mod app;
mod drafts;
mod follow;
mod frame_stays;
mod glyphs;
mod labels;
mod lanes;
mod last_edges;
mod names;
mod notices;
mod objects;
mod panel_edges;
mod picture;
mod project;
mod queue;
mod regions;
mod rerun_view;
mod results;
mod robust;
mod rough;
mod smaller;
mod support;
mod tags;
mod track_edits;
mod tune;
