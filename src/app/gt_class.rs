//! Ground truth that lacks what the app needs to read it — the class of a MOT15 file's objects —
//! is asked for in a small window; the answer is remembered for that file (settings) and used
//! when it is loaded again. `open --class` answers in advance.

use super::command::Command;
use super::settings::Settings;
use std::path::{Path, PathBuf};
use trafficscope::class::Class;
use trafficscope::ground_truth::{self, Format};

/// A file waiting for its class.
#[derive(Debug, Clone, PartialEq)]
pub struct ClassQuestion {
    pub path: PathBuf,
    /// Why it did not read without one.
    pub reason: String,
    pub remember: bool,
}

pub fn key(path: &Path) -> String {
    path.canonicalize()
        .unwrap_or_else(|_| path.to_path_buf())
        .display()
        .to_string()
}

/// The class to read `path` with: remembered for it, else the one given at start.
pub fn known_class(settings: &Settings, given: Option<Class>, path: &Path) -> Option<Class> {
    settings
        .gt_classes
        .get(&key(path))
        .and_then(|n| Class::from_name(n))
        .or(given)
}

/// Whether a file that did not read (`class` none) is one a class would make readable: ten
/// MOTChallenge columns, no class among them (MOT15 ground truth).
pub fn needs_class(path: &Path, class: Option<Class>) -> bool {
    class.is_none()
        && matches!(
            ground_truth::detect_format(path),
            Ok(Format::Mot15 | Format::MotResults)
        )
        && ground_truth::read_ground_truth(
            path,
            &ground_truth::ReadOptions {
                class: Some(Class::Pedestrian),
                ..Default::default()
            },
        )
        .is_ok()
}

/// The question window, while a file waits for its class.
pub fn question_ui(
    question: &mut Option<ClassQuestion>,
    ui: &mut egui::Ui,
    cmds: &mut Vec<Command>,
) {
    let Some(mut q) = question.take() else {
        return;
    };
    let mut done = false;
    let name = q
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let modal = egui::Modal::new(egui::Id::unique("gt-class")).show(ui.ctx(), |ui| {
        ui.set_max_width(460.0);
        ui.heading("Which class are its objects?");
        ui.add(
            egui::Label::new(format!(
                "{name} has no class column (MOTChallenge 2015 ground truth): every object in it \
                 gets the class you choose."
            ))
            .wrap(),
        );
        ui.add(egui::Label::new(egui::RichText::new(&q.reason).weak().small()).wrap());
        ui.checkbox(&mut q.remember, "Remember for this file");
        ui.horizontal(|ui| {
            for c in Class::ALL {
                if ui.button(c.name()).clicked() {
                    cmds.push(Command::GroundTruthClass(q.path.clone(), c, q.remember));
                    done = true;
                }
            }
            if ui.button("Cancel").clicked() {
                done = true;
            }
        });
    });
    // Closed by its buttons or Escape, not by a click beside it.
    let escape = modal.is_top_modal && ui.input(|i| i.key_pressed(egui::Key::Escape));
    if !done && !escape {
        *question = Some(q);
    }
}
