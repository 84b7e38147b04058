//! What the app calls things, as a user reads them: the export dialog names the format (it
//! said "Export labels (Cvat)", the enum's name). (A labelled object's row, "#1 car  1–10",
//! with its keyframes in words on hover instead of "2 kf": `objects.rs`.)

use super::support::*;
use crate::app::labels::LabelCmd;
use crate::app::*;
use egui_kittest::kittest::Queryable;
use trafficscope::ground_truth::Format;

#[test]
fn the_export_dialog_names_its_format() {
    let dir = tempfile::tempdir().unwrap();
    let mut h = app_harness(
        (1100.0, 720.0),
        StartOptions {
            source: Some(bundled()),
            label_file: Some(dir.path().join("labels.json")),
            ..Default::default()
        },
    );
    analysed(&mut h);
    for f in [
        Format::Json,
        Format::Mot16,
        Format::MotResults,
        Format::Cvat,
    ] {
        h.state_mut()
            .command(Command::Label(LabelCmd::ExportDialog(f)));
        h.run_steps(6);
        assert!(h.state().chooser.is_some(), "{f:?}: a dialog");
        let title = format!("Export labels ({})", f.display_name());
        assert!(h.query_by_label(&title).is_some(), "{title}");
        assert!(h.query_by_label_contains(&format!("({f:?})")).is_none());
        h.state_mut().chooser = None;
        h.run_steps(2);
    }
}
